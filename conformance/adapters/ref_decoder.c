/*
 * ref_decoder - the C reference (libsvdag) speaking the conformance
 * protocol (conformance/PROTOCOL.md).
 *
 *   ref_decoder --profiles
 *   ref_decoder FILE QUERIES OUT
 *
 * It answers every query with the public API only, so it is also a worked
 * example of that API for each query kind. The protocol's tokens and
 * parsing are shared with the other C adapters (protocol.h).
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "protocol.h"
#include "svdag.h"

#define MAX_CHANNELS 16

/* Profiles this decoder implements. The colour codecs are those of
 * libsvdag's stream decoder (svdag_reader_attribute decodes every codec);
 * a build without one answers `unsupported` for its streams. */
static const char *const profiles[] = {
    "geometry",
    "counters-per-node",
    "counters-per-pointer",
    "lod",
    "parts",
    "zstd",
    "streaming",
    "validation",
    "limits",
    "nodes",
    "metadata",
    "raw",
    "legacy-ib",
    "fixed-ia",
    "native",
    "coded-geometry",
};

typedef struct decoder {
    const uint8_t *file;
    size_t file_size;
    svdag_read_options options;
    svdag_reader *reader; /* the current reader, or NULL */
    int reader_failed;
    FILE *out;
} decoder;

static void print_error(decoder *d, svdag_result r, const svdag_error *e) {
    const char *rule = e && e->rule[0] ? e->rule : "-";
    fprintf(d->out, "error %s %s\n", conformance_class_token(r), rule);
}

/* Answers for results that are not errors of the file (PROTOCOL.md 4.2). */
static void print_query_failure(decoder *d, svdag_result r) {
    const char *a = conformance_failure_answer(r);
    if (a)
        fprintf(d->out, "%s\n", a);
    else
        print_error(d, r, NULL);
}

static void close_reader(decoder *d) {
    svdag_reader_close(d->reader);
    d->reader = NULL;
    d->reader_failed = 0;
}

static int has_counters(decoder *d) {
    svdag_info i = {.struct_size = sizeof i};
    return svdag_reader_info(d->reader, &i) == SVDAG_OK && i.counters != SVDAG_COUNTERS_NONE;
}

/* ---- attribute streams --------------------------------------------------- */

/* The reader's stream index of the stream a STREAM token names: the one
 * stored with that codec whose index is the param ([RAW-004] numbers
 * streams 0, 1, 2 in directory order). */
static svdag_result find_stream(decoder *d, const conformance_stream *s,
                                svdag_attribute_stream_info *out) {
    /* Found by its section, whose directory entry the reader keeps: the
     * stream itself is decoded (and checked, spec 12.4) by
     * svdag_reader_attribute_stream, whose failure is the answer. */
    svdag_info info = {.struct_size = sizeof info};
    svdag_result r = svdag_reader_info(d->reader, &info);
    if (r) return r;
    static const struct {
        uint32_t type;
        svdag_color_codec codec;
    } types[] = {{0x0020, SVDAG_COLOR_RAW},
                 {0x0030, SVDAG_COLOR_LEGACY_IB},
                 {0x0031, SVDAG_COLOR_FIXED_IA},
                 {0x0032, SVDAG_COLOR_NATIVE}};
    for (uint32_t i = 0; i < info.section_count; i++) {
        svdag_section_info section = {.struct_size = sizeof section};
        if (svdag_reader_section(d->reader, i, &section) != SVDAG_OK) continue;
        for (size_t t = 0; t < sizeof types / sizeof *types; t++) {
            if (section.type != types[t].type || types[t].codec != s->codec ||
                section.param != s->param)
                continue;
            /* [RAW-004] a stream's index is its section's param. */
            out->struct_size = sizeof *out;
            return svdag_reader_attribute_stream(d->reader, section.param, out);
        }
    }
    return SVDAG_ERR_NOT_FOUND;
}

static uint32_t get_le(const uint8_t *p, unsigned n) {
    uint32_t v = 0;
    for (unsigned i = 0; i < n; i++) v |= (uint32_t)p[i] << (8 * i);
    return v;
}

/* Prints element `index` of the stream, or the reason there is none. */
static void print_element(decoder *d, const conformance_stream *s, uint64_t index) {
    svdag_attribute_stream_info info = {.struct_size = sizeof info};
    svdag_result r = find_stream(d, s, &info);
    if (r == SVDAG_ERR_NOT_FOUND) {
        fprintf(d->out, "no_stream\n");
        return;
    }
    if (r && !conformance_failure_answer(r)) {
        /* The stream failed its checks at its first decode (spec 12.4):
         * the rule is in the reader's account of it. */
        svdag_error e;
        svdag_reader_check_stream(d->reader, s->param, &e);
        print_error(d, r, e.result == r ? &e : NULL);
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
    unsigned size = info.channel_type == SVDAG_CHANNEL_U8    ? 1u
                    : info.channel_type == SVDAG_CHANNEL_U16 ? 2u
                                                             : 4u;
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
    r = conformance_feed_prefix(d->reader, d->file, n, &e);
    if (r) {
        print_error(d, r, &e);
        d->reader_failed = 1;
        return;
    }
    fprintf(d->out, "prefix levels %" PRIu32 " complete %d\n",
            svdag_reader_available_levels(d->reader), svdag_reader_is_complete(d->reader) ? 1 : 0);
}

static void query_finish(decoder *d) {
    if (!d->reader) {
        fprintf(d->out, "no_reader\n");
        return;
    }
    svdag_error e;
    memset(&e, 0, sizeof e);
    svdag_result r = svdag_reader_end_of_input(d->reader, &e);
    if (r)
        print_error(d, r, &e);
    else
        fprintf(d->out, "ok\n");
}

static void query_info(decoder *d) {
    svdag_info i = {.struct_size = sizeof i};
    svdag_result r = svdag_reader_info(d->reader, &i);
    if (r) {
        print_query_failure(d, r);
        return;
    }
    char line[512];
    conformance_info_answer(&i, line, sizeof line);
    fprintf(d->out, "%s\n", line);
}

static void query_part(decoder *d, uint32_t p) {
    svdag_part_info pi = {.struct_size = sizeof pi};
    svdag_result r = svdag_reader_part(d->reader, p, &pi);
    if (r) {
        print_query_failure(d, r);
        return;
    }
    char line[512];
    conformance_part_answer(&pi, line, sizeof line);
    fprintf(d->out, "%s\n", line);
}

static void query_contains(decoder *d, const uint32_t *v) {
    uint8_t found = 0;
    svdag_result r = svdag_reader_contains(d->reader, v[0], v[1], v[2], v[3], &found);
    if (r)
        print_query_failure(d, r);
    else
        fprintf(d->out, "%d\n", found ? 1 : 0);
}

static svdag_result voxel_index(decoder *d, const uint32_t *v, uint64_t *out) {
    return svdag_reader_attribute_index(d->reader, v[0], v[1], v[2], v[3], out);
}

static void query_index(decoder *d, const uint32_t *v) {
    uint64_t index = 0;
    svdag_result r = voxel_index(d, v, &index);
    if (r)
        print_query_failure(d, r);
    else
        fprintf(d->out, "%" PRIu64 "\n", index);
}

/* The node at level v[4] around voxel v[1..3] of part v[0]; a level past
 * the part's voxels has no node (PROTOCOL.md 4.1). */
static svdag_result node_at(decoder *d, const uint32_t *v, svdag_node_ref *n) {
    svdag_result r = svdag_reader_node_at(d->reader, v[0], v[1], v[2], v[3], v[4], n);
    return r == SVDAG_ERR_INVALID_ARGUMENT ? SVDAG_ERR_NOT_FOUND : r;
}

static void query_node(decoder *d, const uint32_t *v) {
    svdag_node_ref n;
    svdag_result r = node_at(d, v, &n);
    if (r) {
        print_query_failure(d, r);
        return;
    }
    fprintf(d->out, "node file_level %" PRIu32 " offset %" PRIu64 " mask %" PRIu32, n.file_level,
            n.offset, n.child_mask);
    if (has_counters(d))
        fprintf(d->out, " index %" PRIu64 " count %" PRIu64 "\n", n.attribute_index,
                n.attribute_count);
    else
        fprintf(d->out, " index - count -\n");
}

/* voxel_attr and node_attr: no_attributes without counters, then none for
 * an empty voxel or node, then no_stream (PROTOCOL.md 4.2). */
static void query_voxel_attr(decoder *d, const conformance_stream *s, const uint32_t *v) {
    uint64_t index = 0;
    svdag_result r = voxel_index(d, v, &index);
    if (r) {
        print_query_failure(d, r);
        return;
    }
    print_element(d, s, index);
}

static void query_node_attr(decoder *d, const conformance_stream *s, const uint32_t *v) {
    if (!has_counters(d)) {
        fprintf(d->out, "no_attributes\n");
        return;
    }
    svdag_node_ref n;
    svdag_result r = node_at(d, v, &n);
    if (r) {
        print_query_failure(d, r);
        return;
    }
    print_element(d, s, n.attribute_index);
}

static void query_meta_count(decoder *d) {
    uint32_t count = 0;
    svdag_result r = svdag_reader_metadata_count(d->reader, &count);
    if (r) {
        print_query_failure(d, r);
        return;
    }
    fprintf(d->out, "%" PRIu32 "\n", count);
}

static void query_meta(decoder *d, const char *key) {
    const char *value = NULL;
    size_t length = 0;
    svdag_result r = svdag_reader_metadata_get(d->reader, key, &value, &length);
    if (r) {
        print_query_failure(d, r);
        return;
    }
    char *line = conformance_meta_answer(value, length);
    fprintf(d->out, "%s\n", line ? line : "error out_of_memory -");
    free(line);
}

/* Runs one query line; returns 0 when the line cannot be parsed. */
static int run_query(void *user, char **tok, int n) {
    decoder *d = user;
    const char *cmd = tok[0];
    if (!strcmp(cmd, "limit")) {
        if (n != 3 || !conformance_set_limit(&d->options, tok[1], tok[2])) return 0;
        fprintf(d->out, "ok\n");
        return 1;
    }
    if (!strcmp(cmd, "open")) {
        if (n != 1) return 0;
        query_open(d);
        return 1;
    }
    if (!strcmp(cmd, "prefix")) {
        uint64_t bytes = 0;
        if (n != 2 || !conformance_parse_u64(tok[1], &bytes)) return 0;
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
    conformance_stream s;
    uint64_t index = 0;
    if (!strcmp(cmd, "info") && n == 1)
        query_info(d);
    else if (!strcmp(cmd, "part") && n == 2 && conformance_parse_u32(tok[1], &v[0]))
        query_part(d, v[0]);
    else if (!strcmp(cmd, "contains") && n == 5 && conformance_parse_values(tok + 1, 4, v))
        query_contains(d, v);
    else if (!strcmp(cmd, "index") && n == 5 && conformance_parse_values(tok + 1, 4, v))
        query_index(d, v);
    else if (!strcmp(cmd, "node") && n == 6 && conformance_parse_values(tok + 1, 5, v))
        query_node(d, v);
    else if (!strcmp(cmd, "attr") && n == 3 && conformance_parse_stream(tok[1], &s) &&
             conformance_parse_u64(tok[2], &index))
        print_element(d, &s, index);
    else if (!strcmp(cmd, "voxel_attr") && n == 6 && conformance_parse_stream(tok[1], &s) &&
             conformance_parse_values(tok + 2, 4, v))
        query_voxel_attr(d, &s, v);
    else if (!strcmp(cmd, "node_attr") && n == 7 && conformance_parse_stream(tok[1], &s) &&
             conformance_parse_values(tok + 2, 5, v))
        query_node_attr(d, &s, v);
    else if (!strcmp(cmd, "meta") && n == 2)
        query_meta(d, tok[1]);
    else if (!strcmp(cmd, "meta_count") && n == 1)
        query_meta_count(d);
    else
        return 0;
    return 1;
}

int main(int argc, char **argv) {
    if (argc == 2 && !strcmp(argv[1], "--profiles")) {
        for (size_t i = 0; i < sizeof profiles / sizeof profiles[0]; i++)
            printf("%s\n", profiles[i]);
        return 0;
    }
    if (argc != 4) {
        fprintf(stderr, "usage: ref_decoder --profiles | ref_decoder FILE QUERIES OUT\n");
        return 1;
    }
    decoder d;
    memset(&d, 0, sizeof d);
    d.options.struct_size = sizeof d.options;
    uint8_t *file = conformance_read_file(argv[1], &d.file_size);
    if (!file) {
        fprintf(stderr, "ref_decoder: cannot read %s: %s\n", argv[1], strerror(errno));
        return 2;
    }
    d.file = file;
    d.out = fopen(argv[3], "w");
    if (!d.out) {
        fprintf(stderr, "ref_decoder: cannot write %s: %s\n", argv[3], strerror(errno));
        free(file);
        return 2;
    }
    fprintf(d.out, CONFORMANCE_RESULTS_HEADER "\n");
    char message[600] = "";
    int status = conformance_read_queries(argv[2], run_query, &d, message, sizeof message);
    if (status) fprintf(stderr, "ref_decoder: %s\n", message);
    close_reader(&d);
    if (fclose(d.out) != 0) status = 2;
    free(file);
    return status;
}
