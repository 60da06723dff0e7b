/*
 * vulkan_decoder - the GLSL decoders (shaders/) through Vulkan as a decoder
 * of the conformance protocol (conformance/PROTOCOL.md).
 *
 *   vulkan_decoder [--device any|lavapipe] [--validation] --profiles
 *   vulkan_decoder [--device any|lavapipe] [--validation] FILE QUERIES OUT
 *
 * Every geometry and attribute query (contains, index, node, attr,
 * voxel_attr, node_attr) runs in the query compute shader over the uploaded
 * image; the container queries (open, prefix, finish, info, part, meta,
 * limit) use libsvdag on the host, which validates every file before
 * anything reaches the GPU (a GPU decoder trusts validated input).
 *
 * Queries between two open/prefix lines form a segment over one reader:
 * its GPU queries run as one dispatch per attribute stream they name, and
 * the answers are written in query order.
 *
 * --profiles checks that a device is usable and exits 77 when none is (the
 * harness then reports the decoder unavailable). --device picks the device
 * (default any: the best one present; lavapipe: Mesa's CPU device),
 * --validation enables the Khronos validation layer, any message of which
 * fails the run. Exit status: 0 answered; 1 usage or a query that cannot be
 * parsed; 2 I/O error; 4 a Vulkan failure or a validation-layer message;
 * 5 no usable device.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "protocol.h"
#include "svdag_decode.h"
#include "svdag_gpu.h"
#include "svdag_gpu_image.h"

/* The colour codecs are those the shaders decode (svdag_gpu_codec_supported). */
static const char *const gpu_profiles[] = {
    "geometry", "counters-per-node", "counters-per-pointer", "lod", "parts", "zstd", "metadata",
    "raw", "streaming", "validation", "limits", "nodes", "legacy-ib", "fixed-ia", "native",
    /* The host decodes coded geometry into the DAG the shaders read. */
    "coded-geometry"};

typedef enum query_kind {
    Q_CONTAINS,
    Q_INDEX,
    Q_NODE,
    Q_ATTR,
    Q_VOXEL_ATTR,
    Q_NODE_ATTR
} query_kind;

/* A query waiting for the GPU. */
typedef struct pending {
    size_t line; /* answer slot */
    query_kind kind;
    svdag_gpu_query q;
    svdag_gpu_stream stream; /* kind 0: none */
    /* Attribute queries: the host's answer when the stream cannot be read
     * (no_stream, not_available, unsupported), NULL when it can. */
    char stream_answer[80];
    uint64_t element_count;
    uint32_t channel_type;
    int counters;
} pending;

typedef struct protocol {
    svdag_gpu *gpu;
    const svdag_gpu_options *options;
    const uint8_t *file;
    size_t file_size;
    svdag_read_options read_options;
    svdag_reader *reader;
    int reader_failed;
    size_t reader_bytes; /* bytes the reader holds */
    char **answers;
    size_t answer_count, answer_cap;
    pending *pend;
    size_t pend_count, pend_cap;
    char message[512];
    int gpu_failed;
} protocol;

static int add_answer(protocol *p, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static int add_answer(protocol *p, const char *format, ...) {
    if (p->answer_count == p->answer_cap) {
        size_t cap = p->answer_cap ? p->answer_cap * 2 : 256;
        char **a = realloc(p->answers, cap * sizeof *a);
        if (!a) return -1;
        p->answers = a;
        p->answer_cap = cap;
    }
    char buf[1024];
    va_list ap;
    va_start(ap, format);
    vsnprintf(buf, sizeof buf, format, ap);
    va_end(ap);
    p->answers[p->answer_count] = strdup(buf);
    if (!p->answers[p->answer_count]) return -1;
    p->answer_count++;
    return 0;
}

static void set_answer(protocol *p, size_t line, const char *text) {
    char *t = strdup(text);
    if (!t) return;
    free(p->answers[line]);
    p->answers[line] = t;
}

static int add_error(protocol *p, svdag_result r, const svdag_error *e) {
    return add_answer(p, "error %s %s", conformance_class_token(r),
                      e && e->rule[0] ? e->rule : "-");
}

static int add_failure(protocol *p, svdag_result r) {
    const char *a = conformance_failure_answer(r);
    return a ? add_answer(p, "%s", a) : add_error(p, r, NULL);
}

/* The decoder's stream kind of a codec (svdag_decode.h). */
static uint32_t stream_kind(svdag_color_codec c) {
    switch (c) {
    case SVDAG_COLOR_RAW: return SVDAG_DEC_STREAM_RAW;
    case SVDAG_COLOR_LEGACY_IB: return SVDAG_DEC_STREAM_LEGACY_IB;
    case SVDAG_COLOR_FIXED_IA: return SVDAG_DEC_STREAM_FIXED_IA;
    case SVDAG_COLOR_NATIVE: return SVDAG_DEC_STREAM_NATIVE;
    default: return SVDAG_DEC_STREAM_NONE;
    }
}

/* ---- the current reader -------------------------------------------------- */

static void close_reader(protocol *p) {
    svdag_reader_close(p->reader);
    p->reader = NULL;
    p->reader_failed = 0;
}

static void query_open(protocol *p) {
    close_reader(p);
    svdag_error e;
    memset(&e, 0, sizeof e);
    svdag_result r =
        svdag_reader_open_memory(p->file, p->file_size, &p->read_options, &p->reader, &e);
    if (r) {
        add_error(p, r, &e);
        p->reader = NULL;
        p->reader_failed = 1;
        return;
    }
    p->reader_bytes = p->file_size;
    add_answer(p, "ok");
}

/* Pieces of growing size, so that sections complete both inside a piece
 * and at its end (as the reference adapter feeds them). */
static void query_prefix(protocol *p, uint64_t n) {
    close_reader(p);
    if (n > p->file_size) n = p->file_size;
    svdag_result r = svdag_reader_open_prefix(&p->read_options, &p->reader);
    if (r) {
        add_error(p, r, NULL);
        p->reader_failed = 1;
        return;
    }
    svdag_error e;
    memset(&e, 0, sizeof e);
    r = conformance_feed_prefix(p->reader, p->file, n, &e);
    if (r) {
        add_error(p, r, &e);
        p->reader_failed = 1;
        return;
    }
    p->reader_bytes = (size_t)n;
    add_answer(p, "prefix levels %" PRIu32 " complete %d", svdag_reader_available_levels(p->reader),
               svdag_reader_is_complete(p->reader) ? 1 : 0);
}

static void query_info(protocol *p) {
    svdag_info i = {.struct_size = sizeof i};
    svdag_result r = svdag_reader_info(p->reader, &i);
    if (r) {
        add_failure(p, r);
        return;
    }
    char line[512];
    conformance_info_answer(&i, line, sizeof line);
    add_answer(p, "%s", line);
}

static void query_part(protocol *p, uint32_t part) {
    svdag_part_info pi = {.struct_size = sizeof pi};
    svdag_result r = svdag_reader_part(p->reader, part, &pi);
    if (r) {
        add_failure(p, r);
        return;
    }
    char line[512];
    conformance_part_answer(&pi, line, sizeof line);
    add_answer(p, "%s", line);
}

/* Values can be long: the answer is added whole, not formatted. */
static void query_meta_count(protocol *p) {
    uint32_t count = 0;
    svdag_result r = svdag_reader_metadata_count(p->reader, &count);
    if (r)
        add_failure(p, r);
    else
        add_answer(p, "%" PRIu32, count);
}

static void query_meta(protocol *p, const char *key) {
    const char *value = NULL;
    size_t length = 0;
    svdag_result r = svdag_reader_metadata_get(p->reader, key, &value, &length);
    if (r) {
        add_failure(p, r);
        return;
    }
    char *line = conformance_meta_answer(value, length);
    if (!line || add_answer(p, "%s", "") != 0) {
        free(line);
        return;
    }
    free(p->answers[p->answer_count - 1]);
    p->answers[p->answer_count - 1] = line;
}

/* ---- GPU queries ---------------------------------------------------------- */

/* What the reference reader would refuse before descending (its walker's
 * checks, in its order), so that the GPU answers exactly the queries the
 * reference answers from the geometry. levels_below_root: how deep the
 * query goes (UINT32_MAX: to the voxel). */
static svdag_result precheck(protocol *p, uint32_t part, uint32_t levels_below_root, int want_index,
                             svdag_part_info *out_part) {
    svdag_info info = {.struct_size = sizeof info};
    svdag_result r = svdag_reader_info(p->reader, &info);
    if (r) return r;
    out_part->struct_size = sizeof *out_part;
    r = svdag_reader_part(p->reader, part, out_part);
    if (r) return r;
    if (want_index && info.counters == SVDAG_COUNTERS_NONE) return SVDAG_ERR_NO_ATTRIBUTES;
    uint64_t last = (uint64_t)out_part->root_level + levels_below_root;
    if (last > info.level_count - 1) last = info.level_count - 1;
    if (last >= svdag_reader_available_levels(p->reader)) return SVDAG_ERR_NOT_AVAILABLE;
    return SVDAG_OK;
}

/* The host's view of a stream: NULL when the GPU can decode it, else the
 * answer to give ("no_stream", "not_available", "unsupported"). */
/* The host's answer when stream s cannot be read, written into answer
 * (empty when it can). The stream is found by its section, whose directory
 * entry the reader keeps; the stream itself is decoded and checked at its
 * first use (spec 12.4), and a failure there is the answer. */
static void stream_status(protocol *p, const conformance_stream *s,
                          svdag_attribute_stream_info *out, char *answer, size_t answer_size) {
    answer[0] = 0;
    svdag_info info = {.struct_size = sizeof info};
    svdag_result r = svdag_reader_info(p->reader, &info);
    if (r) {
        const char *a = conformance_failure_answer(r);
        snprintf(answer, answer_size, "%s", a ? a : "not_available");
        return;
    }
    static const struct {
        uint32_t type;
        svdag_color_codec codec;
    } types[] = {{0x0020, SVDAG_COLOR_RAW},
                 {0x0030, SVDAG_COLOR_LEGACY_IB},
                 {0x0031, SVDAG_COLOR_FIXED_IA},
                 {0x0032, SVDAG_COLOR_NATIVE}};
    for (uint32_t i = 0; i < info.section_count; i++) {
        svdag_section_info section = {.struct_size = sizeof section};
        if (svdag_reader_section(p->reader, i, &section) != SVDAG_OK) continue;
        for (size_t t = 0; t < sizeof types / sizeof *types; t++) {
            if (section.type != types[t].type || types[t].codec != s->codec ||
                section.param != s->param)
                continue;
            /* [RAW-004] a stream's index is its section's param. */
            out->struct_size = sizeof *out;
            r = svdag_reader_attribute_stream(p->reader, section.param, out);
            if (r == SVDAG_OK) {
                if (!svdag_gpu_codec_supported(stream_kind(s->codec)))
                    snprintf(answer, answer_size, "unsupported");
                return;
            }
            const char *a = conformance_failure_answer(r);
            if (a) {
                snprintf(answer, answer_size, "%s", a);
                return;
            }
            svdag_error e;
            memset(&e, 0, sizeof e);
            svdag_reader_check_stream(p->reader, s->param, &e);
            snprintf(answer, answer_size, "error %s %s", conformance_class_token(r),
                     e.result == r && e.rule[0] ? e.rule : "-");
            return;
        }
    }
    snprintf(answer, answer_size, "no_stream");
}

static pending *add_pending(protocol *p, query_kind kind) {
    if (p->pend_count == p->pend_cap) {
        size_t cap = p->pend_cap ? p->pend_cap * 2 : 256;
        pending *a = realloc(p->pend, cap * sizeof *a);
        if (!a) return NULL;
        p->pend = a;
        p->pend_cap = cap;
    }
    pending *q = &p->pend[p->pend_count++];
    memset(q, 0, sizeof *q);
    q->line = p->answer_count;
    q->kind = kind;
    add_answer(p, "unanswered");
    return q;
}

static void set_stream(protocol *p, pending *q, const conformance_stream *s) {
    svdag_attribute_stream_info si = {.struct_size = sizeof si};
    stream_status(p, s, &si, q->stream_answer, sizeof q->stream_answer);
    if (!q->stream_answer[0]) {
        q->stream.kind = stream_kind(s->codec);
        q->stream.param = s->param;
        q->element_count = si.element_count;
        q->channel_type = (uint32_t)si.channel_type;
    }
}

/* contains / index / node / voxel_attr / node_attr: v = P X Y Z [L]. */
static void query_point(protocol *p, query_kind kind, const uint32_t *v,
                        const conformance_stream *s) {
    int with_level = kind == Q_NODE || kind == Q_NODE_ATTR;
    int want_index = kind == Q_INDEX || kind == Q_VOXEL_ATTR || kind == Q_NODE_ATTR;
    svdag_part_info pi = {.struct_size = sizeof pi};
    svdag_result r = precheck(p, v[0], with_level ? v[4] : UINT32_MAX, want_index, &pi);
    if (r) {
        add_failure(p, r);
        return;
    }
    if (with_level && v[4] > pi.depth) {
        add_answer(p, "none");
        return;
    }
    svdag_info info = {.struct_size = sizeof info};
    svdag_reader_info(p->reader, &info);
    pending *q = add_pending(p, kind);
    if (!q) return;
    q->q.x = v[1];
    q->q.y = v[2];
    q->q.z = v[3];
    q->q.part_level = v[0] | (with_level ? v[4] : SVDAG_GPU_LEVEL_VOXEL) << 24;
    q->counters = info.counters != SVDAG_COUNTERS_NONE;
    if (s) set_stream(p, q, s);
}

static void query_attr(protocol *p, const conformance_stream *s, uint64_t index) {
    svdag_attribute_stream_info si = {.struct_size = sizeof si};
    char a[80];
    stream_status(p, s, &si, a, sizeof a);
    if (a[0]) {
        add_answer(p, "%s", a);
        return;
    }
    if (index >= si.element_count) {
        add_answer(p, "none");
        return;
    }
    pending *q = add_pending(p, Q_ATTR);
    if (!q) return;
    q->q.x = (uint32_t)index;
    q->q.y = (uint32_t)(index >> 32);
    q->q.part_level = SVDAG_GPU_LEVEL_ELEMENT << 24;
    set_stream(p, q, s);
}

static void format_values(const svdag_gpu_query_result *res, uint32_t channel_type, char *out,
                          size_t size) {
    size_t at = 0;
    out[0] = 0;
    for (uint32_t c = 0; c < res->channel_count && c < 16 && at < size; c++) {
        if (channel_type == SVDAG_CHANNEL_F32) {
            float f;
            memcpy(&f, &res->c[c], sizeof f);
            at += (size_t)snprintf(out + at, size - at, "%s%.9g", c ? " " : "", (double)f);
        } else {
            at += (size_t)snprintf(out + at, size - at, "%s%" PRIu32, c ? " " : "", res->c[c]);
        }
    }
}

static void answer(protocol *p, const pending *q, const svdag_gpu_query_result *res) {
    char text[1024];
    int found = (res->flags & SVDAG_GPU_FOUND) != 0;
    switch (q->kind) {
    case Q_CONTAINS: set_answer(p, q->line, found ? "1" : "0"); return;
    case Q_INDEX:
        if (!found)
            set_answer(p, q->line, "none");
        else {
            snprintf(text, sizeof text, "%" PRIu64, res->index);
            set_answer(p, q->line, text);
        }
        return;
    case Q_NODE:
        if (!found) {
            set_answer(p, q->line, "none");
        } else if (q->counters) {
            snprintf(text, sizeof text,
                     "node file_level %" PRIu32 " offset %" PRIu64 " mask %" PRIu32
                     " index %" PRIu64 " count %" PRIu64,
                     res->file_level, res->offset, res->child_mask, res->index, res->count);
            set_answer(p, q->line, text);
        } else {
            snprintf(text, sizeof text,
                     "node file_level %" PRIu32 " offset %" PRIu64 " mask %" PRIu32
                     " index - count -",
                     res->file_level, res->offset, res->child_mask);
            set_answer(p, q->line, text);
        }
        return;
    case Q_ATTR:
    case Q_VOXEL_ATTR:
    case Q_NODE_ATTR:
        if (!found)
            set_answer(p, q->line, "none");
        else if (q->stream_answer[0])
            set_answer(p, q->line, q->stream_answer);
        else if (!(res->flags & SVDAG_GPU_VALUE))
            set_answer(p, q->line, "none");
        else {
            format_values(res, q->channel_type, text, sizeof text);
            set_answer(p, q->line, text);
        }
        return;
    }
}

/* Runs the pending queries of the segment. */
static int flush(protocol *p) {
    if (p->pend_count == 0) return 0;
    int status = 0;
    svdag_gpu_image image;
    svdag_error e;
    memset(&image, 0, sizeof image);
    svdag_gpu_buffer *buffer = NULL;
    svdag_gpu_query *qs = malloc(p->pend_count * sizeof *qs);
    svdag_gpu_query_result *rs = malloc(p->pend_count * sizeof *rs);
    size_t *which = malloc(p->pend_count * sizeof *which);
    int *done = calloc(p->pend_count, sizeof *done);
    if (!qs || !rs || !which || !done) {
        snprintf(p->message, sizeof p->message, "out of memory");
        status = -1;
    }
    if (!status && !p->gpu) {
        svdag_result gs = svdag_gpu_create(p->options, &p->gpu, p->message, sizeof p->message);
        if (gs)
            status = gs == SVDAG_GPU_ERR_NO_DEVICE || gs == SVDAG_GPU_ERR_NO_FEATURE ||
                             gs == SVDAG_GPU_ERR_NO_LAYER
                         ? -5
                         : -1;
    }
    if (!status && svdag_gpu_image_build(p->reader, p->file, p->reader_bytes, &image, &e)) {
        snprintf(p->message, sizeof p->message, "building the decoder image: %s", e.message);
        status = -1;
    }
    if (!status && svdag_gpu_upload(p->gpu, image.data, image.size, &buffer)) {
        snprintf(p->message, sizeof p->message, "%s", svdag_gpu_message(p->gpu));
        status = -1;
    }
    /* One dispatch per distinct stream. */
    for (size_t first = 0; !status && first < p->pend_count; first++) {
        if (done[first]) continue;
        svdag_gpu_stream s = p->pend[first].stream;
        size_t n = 0;
        for (size_t i = first; i < p->pend_count; i++)
            if (!done[i] && p->pend[i].stream.kind == s.kind &&
                p->pend[i].stream.param == s.param) {
                qs[n] = p->pend[i].q;
                which[n++] = i;
                done[i] = 1;
            }
        if (svdag_gpu_run_queries(p->gpu, buffer, s, qs, n, rs, NULL)) {
            snprintf(p->message, sizeof p->message, "%s", svdag_gpu_message(p->gpu));
            status = -1;
            break;
        }
        for (size_t k = 0; k < n; k++) answer(p, &p->pend[which[k]], &rs[k]);
    }
    svdag_gpu_buffer_destroy(buffer);
    svdag_gpu_image_free(&image);
    free(qs);
    free(rs);
    free(which);
    free(done);
    p->pend_count = 0;
    return status;
}

/* Runs one query line; 0 when it cannot be parsed, -1/-5 on a GPU failure. */
static int run_query(protocol *p, char **tok, int n) {
    const char *cmd = tok[0];
    if (!strcmp(cmd, "limit")) {
        if (n != 3 || !conformance_set_limit(&p->read_options, tok[1], tok[2])) return 0;
        add_answer(p, "ok");
        return 1;
    }
    if (!strcmp(cmd, "open") || !strcmp(cmd, "prefix")) {
        /* A new reader: the queries of the old one run first. */
        int f = flush(p);
        if (f) return f;
        uint64_t bytes = 0;
        if (!strcmp(cmd, "open")) {
            if (n != 1) return 0;
            query_open(p);
        } else {
            if (n != 2 || !conformance_parse_u64(tok[1], &bytes)) return 0;
            query_prefix(p, bytes);
        }
        return 1;
    }
    if (!strcmp(cmd, "finish")) {
        if (!p->reader) {
            add_answer(p, "no_reader");
            return 1;
        }
        svdag_error e;
        memset(&e, 0, sizeof e);
        svdag_result r = svdag_reader_end_of_input(p->reader, &e);
        if (r)
            add_error(p, r, &e);
        else
            add_answer(p, "ok");
        return 1;
    }
    if (!p->reader || p->reader_failed) {
        add_answer(p, "no_reader");
        return 1;
    }
    uint32_t v[5];
    conformance_stream s;
    uint64_t index = 0;
    if (!strcmp(cmd, "info") && n == 1)
        query_info(p);
    else if (!strcmp(cmd, "part") && n == 2 && conformance_parse_u32(tok[1], &v[0]))
        query_part(p, v[0]);
    else if (!strcmp(cmd, "contains") && n == 5 && conformance_parse_values(tok + 1, 4, v))
        query_point(p, Q_CONTAINS, v, NULL);
    else if (!strcmp(cmd, "index") && n == 5 && conformance_parse_values(tok + 1, 4, v))
        query_point(p, Q_INDEX, v, NULL);
    else if (!strcmp(cmd, "node") && n == 6 && conformance_parse_values(tok + 1, 5, v))
        query_point(p, Q_NODE, v, NULL);
    else if (!strcmp(cmd, "attr") && n == 3 && conformance_parse_stream(tok[1], &s) &&
             conformance_parse_u64(tok[2], &index))
        query_attr(p, &s, index);
    else if (!strcmp(cmd, "voxel_attr") && n == 6 && conformance_parse_stream(tok[1], &s) &&
             conformance_parse_values(tok + 2, 4, v))
        query_point(p, Q_VOXEL_ATTR, v, &s);
    else if (!strcmp(cmd, "node_attr") && n == 7 && conformance_parse_stream(tok[1], &s) &&
             conformance_parse_values(tok + 2, 5, v))
        query_point(p, Q_NODE_ATTR, v, &s);
    else if (!strcmp(cmd, "meta") && n == 2)
        query_meta(p, tok[1]);
    else if (!strcmp(cmd, "meta_count") && n == 1)
        query_meta_count(p);
    else
        return 0;
    return 1;
}

static int run_line(void *user, char **tok, int n) { return run_query(user, tok, n); }

static int answer_queries(const svdag_gpu_options *options, const char *file_path,
                          const char *queries_path, const char *out_path, char *message,
                          size_t message_size) {
    protocol p;
    memset(&p, 0, sizeof p);
    p.read_options.struct_size = sizeof p.read_options;
    p.options = options;
    uint8_t *file = conformance_read_file(file_path, &p.file_size);
    if (!file) {
        snprintf(message, message_size, "cannot read %s: %s", file_path, strerror(errno));
        return 2;
    }
    p.file = file;
    int status = conformance_read_queries(queries_path, run_line, &p, message, message_size);
    if (status < 0) {
        snprintf(message, message_size, "%s", p.message);
        status = status == -5 ? 5 : 4;
    }
    if (!status) {
        int r = flush(&p);
        if (r) {
            snprintf(message, message_size, "%s", p.message);
            status = r == -5 ? 5 : 4;
        }
    }
    if (!status && p.gpu && svdag_gpu_validation_count(p.gpu)) {
        snprintf(message, message_size, "the validation layer reported %u messages",
                 svdag_gpu_validation_count(p.gpu));
        status = 4;
    }
    if (!status) {
        FILE *out = fopen(out_path, "w");
        if (!out) {
            snprintf(message, message_size, "cannot write %s: %s", out_path, strerror(errno));
            status = 2;
        } else {
            fprintf(out, CONFORMANCE_RESULTS_HEADER "\n");
            for (size_t i = 0; i < p.answer_count; i++) fprintf(out, "%s\n", p.answers[i]);
            if (fclose(out) != 0) status = 2;
        }
    }
    close_reader(&p);
    for (size_t i = 0; i < p.answer_count; i++) free(p.answers[i]);
    free(p.answers);
    free(p.pend);
    svdag_gpu_destroy(p.gpu);
    free(file);
    return status;
}

/* --profiles: the profiles, when a device can be used at all. */
static int print_profiles(const svdag_gpu_options *options) {
    char message[512];
    svdag_gpu *gpu = NULL;
    svdag_result s = svdag_gpu_create(options, &gpu, message, sizeof message);
    if (s) {
        fprintf(stderr, "vulkan_decoder: no usable Vulkan device: %s: %s\n", svdag_result_string(s),
                message);
        return 77;
    }
    svdag_gpu_destroy(gpu);
    for (size_t i = 0; i < sizeof gpu_profiles / sizeof *gpu_profiles; i++)
        printf("%s\n", gpu_profiles[i]);
    return 0;
}

int main(int argc, char **argv) {
    svdag_gpu_options o;
    svdag_gpu_options_init(&o);
    const char *pos[3];
    int npos = 0, profiles = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--profiles")) {
            profiles = 1;
        } else if (!strcmp(argv[i], "--validation")) {
            o.validation = 1;
        } else if (!strcmp(argv[i], "--device") && i + 1 < argc &&
                   (!strcmp(argv[i + 1], "any") || !strcmp(argv[i + 1], "lavapipe"))) {
            o.device = !strcmp(argv[++i], "any") ? SVDAG_GPU_DEVICE_ANY : SVDAG_GPU_DEVICE_LAVAPIPE;
        } else if (argv[i][0] != '-' && npos < 3) {
            pos[npos++] = argv[i];
        } else {
            npos = -1;
            break;
        }
    }
    if (profiles && npos == 0) return print_profiles(&o);
    if (npos != 3) {
        fprintf(stderr, "usage: vulkan_decoder [--device any|lavapipe] [--validation] "
                        "(--profiles | FILE QUERIES OUT)\n");
        return 1;
    }
    char message[600] = "";
    int status = answer_queries(&o, pos[0], pos[1], pos[2], message, sizeof message);
    if (status) fprintf(stderr, "vulkan_decoder: %s\n", message);
    return status;
}
