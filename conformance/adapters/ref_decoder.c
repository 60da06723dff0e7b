/*
 * ref_decoder - the C reference (libsvdag) speaking the conformance
 * protocol (conformance/PROTOCOL.md).
 *
 *   ref_decoder --profiles
 *   ref_decoder FILE QUERIES OUT
 *
 * It answers every query with the public API only, so it is also a worked
 * example of that API for each query kind.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "class_tokens.h"
#include "svdag.h"

#define MAX_TOKENS 16
#define MAX_CHANNELS 16

/* Profiles this decoder implements. The colour codecs are those of
 * libsvdag's stream decoder (svdag_reader_attribute decodes every codec);
 * a build without one answers `unsupported` for its streams. */
static const char *const profiles[] = {
    "geometry", "counters-per-node", "counters-per-pointer", "lod",       "parts",
    "zstd",     "streaming",         "validation",           "limits",    "nodes",
    "metadata", "raw",               "legacy-ib",            "fixed-ia",  "native",
    "coded-geometry",
};

typedef struct decoder {
    const uint8_t *file;
    size_t file_size;
    svdag_read_options options;
    svdag_reader *reader;        /* the current reader, or NULL */
    int reader_failed;
    FILE *out;
} decoder;

static void print_error(decoder *d, svdag_result r, const svdag_error *e) {
    const char *rule = e && e->rule[0] ? e->rule : "-";
    fprintf(d->out, "error %s %s\n", conformance_class_token(r), rule);
}

/* Answers for results that are not errors of the file (PROTOCOL.md 4.2). */
static int print_query_failure(decoder *d, svdag_result r) {
    switch (r) {
    case SVDAG_ERR_NOT_FOUND: fprintf(d->out, "none\n"); return 1;
    case SVDAG_ERR_NOT_AVAILABLE: fprintf(d->out, "not_available\n"); return 1;
    case SVDAG_ERR_NO_ATTRIBUTES: fprintf(d->out, "no_attributes\n"); return 1;
    default: print_error(d, r, NULL); return 1;
    }
}

static void close_reader(decoder *d) {
    svdag_reader_close(d->reader);
    d->reader = NULL;
    d->reader_failed = 0;
}

/* ---- argument parsing ---------------------------------------------------- */

static int parse_u64(const char *s, uint64_t *out) {
    if (!s || !*s || *s == '-' || *s == '+') return 0;
    char *end = NULL;
    errno = 0;
    unsigned long long v = strtoull(s, &end, 10);
    if (errno || *end) return 0;
    *out = v;
    return 1;
}

static int parse_u32(const char *s, uint32_t *out) {
    uint64_t v = 0;
    if (!parse_u64(s, &v) || v > UINT32_MAX) return 0;
    *out = (uint32_t)v;
    return 1;
}

/* P X Y Z [L] starting at tok[1]. */
static int parse_point(char **tok, int n, int with_level, uint32_t v[5]) {
    int need = with_level ? 5 : 4;
    if (n < need) return 0;
    for (int i = 0; i < need; i++)
        if (!parse_u32(tok[i], &v[i])) return 0;
    return 1;
}

/* ---- attribute streams --------------------------------------------------- */

/* A STREAM token names a section type and param (PROTOCOL.md 3): "raw",
 * "legacy-ib", "fixed-ia" or "native", a colon, the param. */
typedef struct stream_ref {
    svdag_color_codec codec;
    uint32_t param;
} stream_ref;

static int parse_stream(const char *s, stream_ref *out) {
    static const struct {
        const char *name;
        svdag_color_codec codec;
    } names[] = {{"raw", SVDAG_COLOR_RAW},
                 {"legacy-ib", SVDAG_COLOR_LEGACY_IB},
                 {"fixed-ia", SVDAG_COLOR_FIXED_IA},
                 {"native", SVDAG_COLOR_NATIVE}};
    const char *colon = strchr(s, ':');
    if (!colon || !parse_u32(colon + 1, &out->param)) return 0;
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        if (strlen(names[i].name) == (size_t)(colon - s) && !strncmp(s, names[i].name, (size_t)(colon - s))) {
            out->codec = names[i].codec;
            return 1;
        }
    }
    return 0;
}

/* The reader's stream index of the stream a STREAM token names: the one
 * stored with that codec whose index is the param ([RAW-004] numbers
 * streams 0, 1, 2 in directory order). */
static svdag_result find_stream(decoder *d, const stream_ref *s, svdag_attribute_stream_info *out) {
    svdag_info info;
    svdag_result r = svdag_reader_info(d->reader, &info);
    if (r) return r;
    for (uint32_t i = 0; i < info.attribute_stream_count; i++) {
        r = svdag_reader_attribute_stream(d->reader, i, out);
        if (r == SVDAG_ERR_NOT_AVAILABLE) return r;
        if (r) continue;
        if (out->stream == s->param && out->color_codec == s->codec) return SVDAG_OK;
    }
    return SVDAG_ERR_NOT_FOUND;
}

static uint32_t get_le(const uint8_t *p, unsigned n) {
    uint32_t v = 0;
    for (unsigned i = 0; i < n; i++) v |= (uint32_t)p[i] << (8 * i);
    return v;
}

/* Prints element `index` of the stream, or the reason there is none. */
static void print_element(decoder *d, const stream_ref *s, uint64_t index) {
    svdag_attribute_stream_info info;
    svdag_result r = find_stream(d, s, &info);
    if (r == SVDAG_ERR_NOT_FOUND) {
        fprintf(d->out, "no_stream\n");
        return;
    }
    if (r) {
        print_query_failure(d, r);
        return;
    }
    if (index >= info.element_count) {
        fprintf(d->out, "none\n");
        return;
    }
    uint8_t element[MAX_CHANNELS * 4];
    r = svdag_reader_attribute(d->reader, info.stream, index, element, sizeof element);
    if (r == SVDAG_ERR_UNSUPPORTED_CODEC) {
        fprintf(d->out, "unsupported\n");
        return;
    }
    if (r) {
        print_query_failure(d, r);
        return;
    }
    unsigned size = info.channel_type == SVDAG_CHANNEL_U8 ? 1u : info.channel_type == SVDAG_CHANNEL_U16 ? 2u : 4u;
    for (uint32_t c = 0; c < info.channel_count; c++) {
        uint32_t v = get_le(element + c * size, size);
        if (c) fputc(' ', d->out);
        if (info.channel_type == SVDAG_CHANNEL_F32) {
            float f;
            memcpy(&f, &v, sizeof f);
            fprintf(d->out, "%.9g", (double)f);
        } else {
            fprintf(d->out, "%" PRIu32, v);
        }
    }
    fputc('\n', d->out);
}

/* ---- queries -------------------------------------------------------------- */

static void query_open(decoder *d) {
    close_reader(d);
    svdag_error e;
    memset(&e, 0, sizeof e);
    svdag_result r = svdag_reader_open_memory(d->file, d->file_size, &d->options, &d->reader, &e);
    if (r) {
        print_error(d, r, &e);
        d->reader = NULL;
        d->reader_failed = 1;
        return;
    }
    fprintf(d->out, "ok\n");
}

/* Feeds the prefix in pieces of growing size, so that sections complete
 * both inside a piece and at its end. */
static void query_prefix(decoder *d, uint64_t n) {
    close_reader(d);
    if (n > d->file_size) n = d->file_size;
    svdag_result r = svdag_reader_open_prefix(&d->options, &d->reader);
    if (r) {
        print_error(d, r, NULL);
        d->reader_failed = 1;
        return;
    }
    svdag_error e;
    memset(&e, 0, sizeof e);
    size_t at = 0, piece = 1;
    while (at < n && !r) {
        size_t take = n - at < piece ? (size_t)(n - at) : piece;
        r = svdag_reader_append(d->reader, d->file + at, take, &e);
        at += take;
        piece = piece * 3 + 1;
    }
    if (r) {
        print_error(d, r, &e);
        d->reader_failed = 1;
        return;
    }
    fprintf(d->out, "prefix levels %" PRIu32 " complete %d\n", svdag_reader_available_levels(d->reader),
            svdag_reader_is_complete(d->reader) ? 1 : 0);
}

static void query_finish(decoder *d) {
    if (!d->reader) {
        fprintf(d->out, "no_reader\n");
        return;
    }
    svdag_error e;
    memset(&e, 0, sizeof e);
    svdag_result r = svdag_reader_finish(d->reader, &e);
    if (r) print_error(d, r, &e);
    else fprintf(d->out, "ok\n");
}

static const char *counter_name(svdag_counter_mode m) {
    return m == SVDAG_COUNTERS_PER_NODE ? "per-node" : m == SVDAG_COUNTERS_PER_POINTER ? "per-pointer" : "none";
}

static void query_info(decoder *d) {
    svdag_info i;
    svdag_result r = svdag_reader_info(d->reader, &i);
    if (r) {
        print_query_failure(d, r);
        return;
    }
    fprintf(d->out,
            "info depth %" PRIu32 " level_count %" PRIu32 " counters %s attribute_mode %s voxels %" PRIu64
            " attributes %" PRIu64 " parts %" PRIu32 " origin %" PRId32 " %" PRId32 " %" PRId32 "\n",
            i.depth, i.level_count, counter_name(i.counters),
            i.attribute_mode == SVDAG_ATTRIBUTES_LOD ? "lod" : "leaf", i.voxel_count, i.attribute_count,
            i.part_count, i.origin[0], i.origin[1], i.origin[2]);
}

static void query_part(decoder *d, uint32_t p) {
    svdag_part_info pi;
    svdag_result r = svdag_reader_part(d->reader, p, &pi);
    if (r) {
        print_query_failure(d, r);
        return;
    }
    fprintf(d->out,
            "part root_level %" PRIu32 " depth %" PRIu32 " root %" PRIu32 " voxels %" PRIu64
            " attribute_base %" PRIu64 " attribute_count %" PRIu64 "\n",
            pi.root_level, pi.depth, pi.root, pi.voxel_count, pi.attribute_base, pi.attribute_count);
}

static int has_counters(decoder *d) {
    svdag_info i;
    return svdag_reader_info(d->reader, &i) == SVDAG_OK && i.counters != SVDAG_COUNTERS_NONE;
}

static void query_contains(decoder *d, const uint32_t *v) {
    int found = 0;
    svdag_result r = svdag_reader_contains(d->reader, v[0], v[1], v[2], v[3], &found);
    if (r) print_query_failure(d, r);
    else fprintf(d->out, "%d\n", found ? 1 : 0);
}

static svdag_result voxel_index(decoder *d, const uint32_t *v, uint64_t *out) {
    return svdag_reader_attribute_index(d->reader, v[0], v[1], v[2], v[3], out);
}

static void query_index(decoder *d, const uint32_t *v) {
    uint64_t index = 0;
    svdag_result r = voxel_index(d, v, &index);
    if (r) print_query_failure(d, r);
    else fprintf(d->out, "%" PRIu64 "\n", index);
}

static void query_node(decoder *d, const uint32_t *v) {
    svdag_node_ref n;
    svdag_result r = svdag_reader_node_at(d->reader, v[0], v[1], v[2], v[3], v[4], &n);
    if (r == SVDAG_ERR_INVALID_ARGUMENT) {
        /* A level below the voxel: no node there. */
        fprintf(d->out, "none\n");
        return;
    }
    if (r) {
        print_query_failure(d, r);
        return;
    }
    fprintf(d->out, "node file_level %" PRIu32 " offset %" PRIu64 " mask %" PRIu32, n.file_level, n.offset,
            n.child_mask);
    if (has_counters(d))
        fprintf(d->out, " index %" PRIu64 " count %" PRIu64 "\n", n.attribute_index, n.attribute_count);
    else
        fprintf(d->out, " index - count -\n");
}

static void query_voxel_attr(decoder *d, const stream_ref *s, const uint32_t *v) {
    uint64_t index = 0;
    svdag_result r = voxel_index(d, v, &index);
    if (r) {
        print_query_failure(d, r);
        return;
    }
    print_element(d, s, index);
}

static void query_node_attr(decoder *d, const stream_ref *s, const uint32_t *v) {
    svdag_node_ref n;
    svdag_result r = svdag_reader_node_at(d->reader, v[0], v[1], v[2], v[3], v[4], &n);
    if (r == SVDAG_ERR_INVALID_ARGUMENT) r = SVDAG_ERR_NOT_FOUND;
    if (r) {
        print_query_failure(d, r);
        return;
    }
    print_element(d, s, n.attribute_index);
}

static void query_meta(decoder *d, const char *key) {
    const char *value = NULL;
    size_t length = 0;
    svdag_result r = svdag_reader_metadata_get(d->reader, key, &value, &length);
    if (r) {
        print_query_failure(d, r);
        return;
    }
    fprintf(d->out, "value %zu ", length);
    if (!length) fputc('-', d->out);
    for (size_t i = 0; i < length; i++) fprintf(d->out, "%02x", (unsigned)(uint8_t)value[i]);
    fputc('\n', d->out);
}

static int set_limit(decoder *d, const char *name, const char *value) {
    uint64_t v = 0;
    if (!parse_u64(value, &v)) return 0;
    svdag_read_limits *l = &d->options.limits;
    uint32_t v32 = v > UINT32_MAX ? UINT32_MAX : (uint32_t)v;
    if (!strcmp(name, "max_file_size")) l->max_file_size = v;
    else if (!strcmp(name, "max_decoded_section")) l->max_decoded_section = v;
    else if (!strcmp(name, "max_total_memory")) l->max_total_memory = v;
    else if (!strcmp(name, "max_depth")) l->max_depth = v32;
    else if (!strcmp(name, "max_sections")) l->max_sections = v32;
    else if (!strcmp(name, "max_parts")) l->max_parts = v32;
    else if (!strcmp(name, "max_metadata_entries")) l->max_metadata_entries = v32;
    else return 0;
    return 1;
}

/* Runs one query line; returns 0 when the line cannot be parsed. */
static int run_query(decoder *d, char **tok, int n) {
    const char *cmd = tok[0];
    if (!strcmp(cmd, "limit")) {
        if (n != 3 || !set_limit(d, tok[1], tok[2])) return 0;
        fprintf(d->out, "ok\n");
        return 1;
    }
    if (!strcmp(cmd, "open")) {
        query_open(d);
        return 1;
    }
    if (!strcmp(cmd, "prefix")) {
        uint64_t bytes = 0;
        if (n != 2 || !parse_u64(tok[1], &bytes)) return 0;
        query_prefix(d, bytes);
        return 1;
    }
    if (!strcmp(cmd, "finish")) {
        query_finish(d);
        return 1;
    }
    if (!d->reader || d->reader_failed) {
        fprintf(d->out, "no_reader\n");
        return 1;
    }
    uint32_t v[5];
    stream_ref s;
    uint64_t index = 0;
    if (!strcmp(cmd, "info") && n == 1) query_info(d);
    else if (!strcmp(cmd, "part") && n == 2 && parse_u32(tok[1], &v[0])) query_part(d, v[0]);
    else if (!strcmp(cmd, "contains") && n == 5 && parse_point(tok + 1, n - 1, 0, v)) query_contains(d, v);
    else if (!strcmp(cmd, "index") && n == 5 && parse_point(tok + 1, n - 1, 0, v)) query_index(d, v);
    else if (!strcmp(cmd, "node") && n == 6 && parse_point(tok + 1, n - 1, 1, v)) query_node(d, v);
    else if (!strcmp(cmd, "attr") && n == 3 && parse_stream(tok[1], &s) && parse_u64(tok[2], &index))
        print_element(d, &s, index);
    else if (!strcmp(cmd, "voxel_attr") && n == 6 && parse_stream(tok[1], &s) &&
             parse_point(tok + 2, n - 2, 0, v))
        query_voxel_attr(d, &s, v);
    else if (!strcmp(cmd, "node_attr") && n == 7 && parse_stream(tok[1], &s) &&
             parse_point(tok + 2, n - 2, 1, v))
        query_node_attr(d, &s, v);
    else if (!strcmp(cmd, "meta") && n == 2) query_meta(d, tok[1]);
    else if (!strcmp(cmd, "meta_count") && n == 1)
        fprintf(d->out, "%" PRIu32 "\n", svdag_reader_metadata_count(d->reader));
    else return 0;
    return 1;
}

/* ---- main ----------------------------------------------------------------- */

static uint8_t *read_file(const char *path, size_t *out_size) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 1 << 16, size = 0;
    uint8_t *data = malloc(cap);
    for (;;) {
        if (!data) break;
        size_t got = fread(data + size, 1, cap - size, f);
        size += got;
        if (size < cap) break;
        uint8_t *bigger = realloc(data, cap * 2);
        if (!bigger) {
            free(data);
            data = NULL;
            break;
        }
        data = bigger;
        cap *= 2;
    }
    int failed = ferror(f);
    fclose(f);
    if (failed) {
        free(data);
        return NULL;
    }
    *out_size = size;
    return data;
}

int main(int argc, char **argv) {
    if (argc == 2 && !strcmp(argv[1], "--profiles")) {
        for (size_t i = 0; i < sizeof profiles / sizeof profiles[0]; i++) printf("%s\n", profiles[i]);
        return 0;
    }
    if (argc != 4) {
        fprintf(stderr, "usage: ref_decoder --profiles | ref_decoder FILE QUERIES OUT\n");
        return 1;
    }
    decoder d;
    memset(&d, 0, sizeof d);
    uint8_t *file = read_file(argv[1], &d.file_size);
    if (!file) {
        fprintf(stderr, "ref_decoder: cannot read %s: %s\n", argv[1], strerror(errno));
        return 2;
    }
    d.file = file;
    FILE *queries = fopen(argv[2], "r");
    if (!queries) {
        fprintf(stderr, "ref_decoder: cannot read %s: %s\n", argv[2], strerror(errno));
        free(file);
        return 2;
    }
    d.out = fopen(argv[3], "w");
    if (!d.out) {
        fprintf(stderr, "ref_decoder: cannot write %s: %s\n", argv[3], strerror(errno));
        fclose(queries);
        free(file);
        return 2;
    }
    fprintf(d.out, "svdag-conformance-results 1\n");
    char line[4096];
    int status = 0, first = 1;
    unsigned long number = 0;
    while (fgets(line, sizeof line, queries)) {
        number++;
        size_t len = strlen(line);
        while (len && (line[len - 1] == '\n' || line[len - 1] == '\r')) line[--len] = 0;
        if (first) {
            first = 0;
            if (strcmp(line, "svdag-conformance-queries 1") != 0) {
                fprintf(stderr, "ref_decoder: %s is not a version 1 query file\n", argv[2]);
                status = 1;
                break;
            }
            continue;
        }
        if (!len || line[0] == '#') continue;
        char *tok[MAX_TOKENS];
        int n = 0;
        for (char *save = NULL, *t = strtok_r(line, " ", &save); t && n < MAX_TOKENS;
             t = strtok_r(NULL, " ", &save))
            tok[n++] = t;
        if (!n || !run_query(&d, tok, n)) {
            fprintf(stderr, "ref_decoder: %s:%lu: cannot parse the query\n", argv[2], number);
            status = 1;
            break;
        }
    }
    close_reader(&d);
    fclose(queries);
    if (fclose(d.out) != 0) status = 2;
    free(file);
    return status;
}
