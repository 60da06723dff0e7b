/* The shared parts of the conformance protocol's C adapters (protocol.h). */
#define _POSIX_C_SOURCE 200809L

#include "protocol.h"

#include <errno.h>
#include <inttypes.h>
#include <stdlib.h>
#include <string.h>

const char *conformance_class_token(svdag_result r) {
    switch (r) {
    case SVDAG_OK: return "ok";
    case SVDAG_ERR_INVALID_ARGUMENT: return "invalid_argument";
    case SVDAG_ERR_OUT_OF_MEMORY: return "out_of_memory";
    case SVDAG_ERR_IO: return "io";
    case SVDAG_ERR_NOT_SVDAG: return "not_svdag";
    case SVDAG_ERR_TRANSFER_DAMAGE: return "transfer_damage";
    case SVDAG_ERR_UNSUPPORTED_VERSION: return "unsupported_version";
    case SVDAG_ERR_UNSUPPORTED_FEATURE: return "unsupported_feature";
    case SVDAG_ERR_UNKNOWN_REQUIRED_SECTION: return "unknown_required_section";
    case SVDAG_ERR_TRUNCATED: return "truncated";
    case SVDAG_ERR_CHECKSUM: return "checksum";
    case SVDAG_ERR_OUT_OF_BOUNDS: return "out_of_bounds";
    case SVDAG_ERR_LIMIT_EXCEEDED: return "limit_exceeded";
    case SVDAG_ERR_MALFORMED: return "malformed";
    case SVDAG_ERR_BAD_POINTER: return "bad_pointer";
    case SVDAG_ERR_EMPTY_NODE: return "empty_node";
    case SVDAG_ERR_COUNTER_MISMATCH: return "counter_mismatch";
    case SVDAG_ERR_CODEC: return "codec";
    case SVDAG_ERR_UNSUPPORTED_CODEC: return "unsupported_codec";
    case SVDAG_ERR_NOT_AVAILABLE: return "not_available";
    case SVDAG_ERR_NOT_FOUND: return "not_found";
    case SVDAG_ERR_METADATA: return "metadata";
    case SVDAG_ERR_NO_ATTRIBUTES: return "no_attributes";
    default: return "unknown";
    }
}

const char *conformance_failure_answer(svdag_result r) {
    switch (r) {
    case SVDAG_ERR_NOT_FOUND: return "none";
    case SVDAG_ERR_NOT_AVAILABLE: return "not_available";
    case SVDAG_ERR_NO_ATTRIBUTES: return "no_attributes";
    default: return NULL;
    }
}

int conformance_parse_u64(const char *s, uint64_t *out) {
    if (!s || !*s || *s == '-' || *s == '+' || *s == ' ') return 0;
    char *end = NULL;
    errno = 0;
    unsigned long long v = strtoull(s, &end, 10);
    if (errno || *end) return 0;
    *out = v;
    return 1;
}

int conformance_parse_u32(const char *s, uint32_t *out) {
    uint64_t v = 0;
    if (!conformance_parse_u64(s, &v) || v > UINT32_MAX) return 0;
    *out = (uint32_t)v;
    return 1;
}

int conformance_parse_values(char **tok, int count, uint32_t *out) {
    for (int i = 0; i < count; i++)
        if (!conformance_parse_u32(tok[i], &out[i])) return 0;
    return 1;
}

int conformance_parse_stream(const char *s, conformance_stream *out) {
    static const struct {
        const char *name;
        svdag_color_codec codec;
    } names[] = {{"raw", SVDAG_COLOR_RAW},
                 {"legacy-ib", SVDAG_COLOR_LEGACY_IB},
                 {"fixed-ia", SVDAG_COLOR_FIXED_IA},
                 {"native", SVDAG_COLOR_NATIVE}};
    const char *colon = strchr(s, ':');
    if (!colon || !conformance_parse_u32(colon + 1, &out->param)) return 0;
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        if (strlen(names[i].name) == (size_t)(colon - s) &&
            !strncmp(s, names[i].name, (size_t)(colon - s))) {
            out->codec = names[i].codec;
            return 1;
        }
    }
    return 0;
}

int conformance_set_limit(svdag_read_options *l, const char *name, const char *value) {
    uint64_t v = 0;
    if (!conformance_parse_u64(value, &v)) return 0;
    uint32_t v32 = v > UINT32_MAX ? UINT32_MAX : (uint32_t)v;
    if (!strcmp(name, "max_file_size"))
        l->max_file_size = v;
    else if (!strcmp(name, "max_decoded_section"))
        l->max_decoded_section = v;
    else if (!strcmp(name, "max_total_memory"))
        l->max_total_memory = v;
    else if (!strcmp(name, "max_depth"))
        l->max_depth = v32;
    else if (!strcmp(name, "max_sections"))
        l->max_sections = v32;
    else if (!strcmp(name, "max_parts"))
        l->max_parts = v32;
    else if (!strcmp(name, "max_metadata_entries"))
        l->max_metadata_entries = v32;
    else
        return 0;
    return 1;
}

static const char *counter_name(svdag_counter_mode m) {
    return m == SVDAG_COUNTERS_PER_NODE      ? "per-node"
           : m == SVDAG_COUNTERS_PER_POINTER ? "per-pointer"
                                             : "none";
}

void conformance_info_answer(const svdag_info *i, char *buf, size_t size) {
    snprintf(buf, size,
             "info depth %" PRIu32 " level_count %" PRIu32
             " counters %s attribute_mode %s voxels %" PRIu64 " attributes %" PRIu64
             " parts %" PRIu32 " origin %" PRId32 " %" PRId32 " %" PRId32,
             i->depth, i->level_count, counter_name(i->counters),
             i->attribute_mode == SVDAG_ATTRIBUTES_LOD ? "lod" : "leaf", i->voxel_count,
             i->attribute_count, i->part_count, i->origin[0], i->origin[1], i->origin[2]);
}

void conformance_part_answer(const svdag_part_info *p, char *buf, size_t size) {
    snprintf(buf, size,
             "part root_level %" PRIu32 " depth %" PRIu32 " root %" PRIu32 " voxels %" PRIu64
             " attribute_base %" PRIu64 " attribute_count %" PRIu64,
             p->root_level, p->depth, p->root, p->voxel_count, p->attribute_base,
             p->attribute_count);
}

char *conformance_meta_answer(const char *value, size_t length) {
    char head[40];
    int n = snprintf(head, sizeof head, "value %zu ", length);
    size_t hex = length ? 2 * length : 1;
    char *line = malloc((size_t)n + hex + 1);
    if (!line) return NULL;
    memcpy(line, head, (size_t)n);
    if (!length) line[n] = '-';
    static const char digits[] = "0123456789abcdef";
    for (size_t i = 0; i < length; i++) {
        line[n + 2 * i] = digits[(uint8_t)value[i] >> 4];
        line[n + 2 * i + 1] = digits[(uint8_t)value[i] & 15];
    }
    line[(size_t)n + hex] = 0;
    return line;
}

svdag_result conformance_feed_prefix(svdag_reader *r, const uint8_t *file, uint64_t n,
                                     svdag_error *e) {
    svdag_result res = SVDAG_OK;
    uint64_t at = 0, piece = 1;
    while (at < n && !res) {
        uint64_t take = n - at < piece ? n - at : piece;
        res = svdag_reader_append(r, file + at, (size_t)take, e);
        at += take;
        piece = piece * 3 + 1;
    }
    return res;
}

int conformance_read_queries(const char *path, int (*run)(void *user, char **tok, int n),
                             void *user, char *message, size_t message_size) {
    FILE *f = fopen(path, "r");
    if (!f) {
        snprintf(message, message_size, "cannot read %s: %s", path, strerror(errno));
        return 2;
    }
    char line[4096];
    int status = 0, first = 1;
    unsigned long number = 0;
    while (!status && fgets(line, sizeof line, f)) {
        number++;
        size_t len = strlen(line);
        while (len && (line[len - 1] == '\n' || line[len - 1] == '\r')) line[--len] = 0;
        if (first) {
            first = 0;
            if (strcmp(line, CONFORMANCE_QUERIES_HEADER) != 0) {
                snprintf(message, message_size, "%s is not a version 1 query file", path);
                status = 1;
            }
            continue;
        }
        if (!len || line[0] == '#') continue;
        char *tok[CONFORMANCE_MAX_TOKENS];
        int n = 0;
        for (char *save = NULL, *t = strtok_r(line, " ", &save); t && n < CONFORMANCE_MAX_TOKENS;
             t = strtok_r(NULL, " ", &save))
            tok[n++] = t;
        int r = n ? run(user, tok, n) : 0;
        if (r == 0) {
            snprintf(message, message_size, "%s:%lu: cannot parse the query", path, number);
            status = 1;
        } else if (r < 0) {
            status = r;
        }
    }
    if (!status && ferror(f)) {
        snprintf(message, message_size, "cannot read %s", path);
        status = 2;
    }
    fclose(f);
    return status;
}

uint8_t *conformance_read_file(const char *path, size_t *out_size) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 1 << 16, size = 0;
    uint8_t *data = malloc(cap);
    while (data) {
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
