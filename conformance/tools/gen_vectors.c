/*
 * gen_vectors - the C half of the conformance vector generator; the
 * Python half (conformance/generate.py) decides what to make and writes the
 * queries and the expected answers.
 *
 *   gen_vectors malformed OUTDIR
 *       every malicious file of the catalogue (malformed_catalogue.h) as
 *       OUTDIR/NAME.svdag, and OUTDIR/malformed.tsv with one line per file:
 *       NAME, the class token and rule the reference reports, the same two
 *       for its streaming reader, and the read limits the case needs ("-"
 *       or k=v,k=v).
 *   gen_vectors build OUT [--depth D] [--counters per-node|per-pointer|none]
 *       [--lod] [--zstd] [--transport] [--channels N --type u8|u16|f32 --semantic S]
 *       [--meta KEY=VALUE]... [--origin X,Y,Z]
 *       [--color-codec raw|legacy-ib|fixed-ia|native [--max-error E]
 *        [--bpw N] [--chunk-elements N] [--chunk-zstd LEVEL]]
 *       --part DEPTH:POINTS [--part DEPTH:POINTS | --part DEPTH:-]...
 *       builds a file through the public builder API. POINTS is a binary
 *       file of records (u32 x, y, z, then the element bytes), "-" an
 *       empty part.
 *   gen_vectors cube OUT DEPTH per-node|per-pointer
 *       the hand-made solid cube whose counters overflow (file_patch.h).
 *   gen_vectors vox IN.vox OUT.points
 *       the voxels of a MagicaVoxel file (svdag_vox importer, shifted to the
 *       bounding-box minimum) as records of u32 x, y, z and u8 r, g, b, the
 *       format --part reads; absent in a build without the importer.
 *   gen_vectors replace-stream IN TYPE PAYLOAD OUT
 *       IN with its attribute stream 0 replaced by a section of TYPE
 *       (e.g. 0x30) whose bytes are the file PAYLOAD (a whole stream
 *       section: header and payload), e.g. a worked example of the spec.
 *   gen_vectors set IN OUT TYPE PARAM OFFSET WIDTH VALUE
 *       IN with the WIDTH-byte little-endian field at OFFSET of the stored
 *       bytes of section (TYPE, PARAM) set to VALUE, every checksum
 *       repaired: one field of a valid file broken, for negative vectors.
 *   gen_vectors compress IN OUT TYPE PARAM LEVEL
 *       IN with section (TYPE, PARAM) stored as one zstd frame of that
 *       level (section codec 1), every checksum repaired.
 *   gen_vectors tweak KIND IN OUT
 *       a valid file that a reader must accept although it is unusual;
 *       KIND is one of the names in tweaks[] below.
 *
 * The malicious files come from the catalogue the unit test uses
 * (conformance/catalogue/malformed_catalogue.h), so that the suite and the unit test
 * can never disagree on what a file is.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <zstd.h>

#include "file_patch.h"
#include "malformed_catalogue.h"
#include "protocol.h"
#ifdef SVDAG_CONFORMANCE_HAVE_VOX
#include "svdag_vox.h"
#endif

static int write_bytes(const char *path, const uint8_t *d, size_t size) {
    FILE *f = fopen(path, "wb");
    if (!f) {
        fprintf(stderr, "gen_vectors: cannot write %s: %s\n", path, strerror(errno));
        return 0;
    }
    size_t put = fwrite(d, 1, size, f);
    int ok = put == size && fclose(f) == 0;
    if (put != size) fclose(f);
    if (!ok) fprintf(stderr, "gen_vectors: writing %s failed\n", path);
    return ok;
}

static uint8_t *read_bytes(const char *path, size_t *out_size) {
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "gen_vectors: cannot read %s: %s\n", path, strerror(errno));
        return NULL;
    }
    struct stat st;
    if (fstat(fileno(f), &st) != 0 || st.st_size < 0) {
        fclose(f);
        return NULL;
    }
    size_t size = (size_t)st.st_size;
    uint8_t *d = malloc(size ? size : 1);
    if (d && fread(d, 1, size, f) != size) {
        free(d);
        d = NULL;
    }
    fclose(f);
    *out_size = size;
    return d;
}

/* ---- malformed ------------------------------------------------------------ */

static void print_limits(FILE *f, const svdag_read_options *l) {
    int any = 0;
#define LIMIT(field)                                                                               \
    if (l->field) {                                                                                \
        fprintf(f, "%s%s=%llu", any ? "," : "", #field, (unsigned long long)l->field);             \
        any = 1;                                                                                   \
    }
    LIMIT(max_file_size)
    LIMIT(max_decoded_section)
    LIMIT(max_total_memory)
    LIMIT(max_depth)
    LIMIT(max_sections)
    LIMIT(max_parts)
    LIMIT(max_metadata_entries)
#undef LIMIT
    if (!any) fputc('-', f);
}

static int cmd_malformed(const char *dir) {
    mkdir(dir, 0777);
    char path[4096];
    snprintf(path, sizeof path, "%s/malformed.tsv", dir);
    FILE *tsv = fopen(path, "w");
    if (!tsv) {
        fprintf(stderr, "gen_vectors: cannot write %s: %s\n", path, strerror(errno));
        return 2;
    }
    for (size_t i = 0; i < svdag_malformed_count(); i++) {
        const svdag_malformed_case *c = svdag_malformed_at(i);
        svdag_read_options limits;
        size_t size = 0;
        uint8_t *d = svdag_malformed_make(c, &size, &limits);
        snprintf(path, sizeof path, "%s/%s.svdag", dir, c->name);
        if (!d || !write_bytes(path, d, size)) {
            free(d);
            fclose(tsv);
            return 2;
        }
        free(d);
        const char *stream_rule = c->stream_rule ? c->stream_rule : c->rule;
        svdag_result stream_result = c->stream_rule ? c->stream_result : c->result;
        fprintf(tsv, "%s\t%s\t%s\t%s\t%s\t", c->name, conformance_class_token(c->result),
                c->rule[0] ? c->rule : "-", conformance_class_token(stream_result),
                stream_rule[0] ? stream_rule : "-");
        print_limits(tsv, &limits);
        fputc('\n', tsv);
    }
    return fclose(tsv) == 0 ? 0 : 2;
}

/* ---- build ---------------------------------------------------------------- */

typedef struct part_spec {
    uint32_t depth;
    const char *points; /* NULL: empty part */
} part_spec;

static int parse_counters(const char *s, svdag_counter_mode *out) {
    if (!strcmp(s, "per-node"))
        *out = SVDAG_COUNTERS_PER_NODE;
    else if (!strcmp(s, "per-pointer"))
        *out = SVDAG_COUNTERS_PER_POINTER;
    else if (!strcmp(s, "none"))
        *out = SVDAG_COUNTERS_NONE;
    else
        return 0;
    return 1;
}

static size_t channel_size(svdag_channel_type t) {
    return t == SVDAG_CHANNEL_U8 ? 1 : t == SVDAG_CHANNEL_U16 ? 2 : 4;
}

static int add_part_points(svdag_builder *b, uint32_t part, const char *path, size_t element_size) {
    size_t size = 0;
    uint8_t *d = read_bytes(path, &size);
    if (!d) return 0;
    size_t record = 12 + element_size;
    if (size % record) {
        fprintf(stderr, "gen_vectors: %s: %zu bytes is not a whole number of %zu-byte records\n",
                path, size, record);
        free(d);
        return 0;
    }
    size_t n = size / record;
    uint32_t *xyz = malloc(n * 12 + 1);
    uint8_t *attributes = malloc(n * element_size + 1);
    for (size_t i = 0; i < n; i++) {
        const uint8_t *r = d + i * record;
        for (int a = 0; a < 3; a++) xyz[3 * i + a] = patch_get32(r + 4 * a);
        memcpy(attributes + i * element_size, r + 12, element_size);
    }
    svdag_result res = svdag_builder_add_voxels(b, part, xyz, element_size ? attributes : NULL, n);
    if (res)
        fprintf(stderr, "gen_vectors: %s: adding voxels: %s\n", path, svdag_result_string(res));
    free(xyz);
    free(attributes);
    free(d);
    return res == SVDAG_OK;
}

static int cmd_build(int argc, char **argv) {
    if (argc < 1) return 1;
    const char *out = argv[0];
    svdag_builder_options o = {.struct_size = sizeof o};
    svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
    o.color = &o_color;
    o.depth = 0;
    svdag_write_options w = {.struct_size = sizeof w};
    part_spec parts[64];
    size_t part_count = 0;
    const char *meta[64];
    size_t meta_count = 0;
    int32_t origin[3] = {0, 0, 0};
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--depth") && v) {
            o.depth = (uint32_t)strtoul(v, NULL, 10);
            i++;
        } else if (!strcmp(a, "--counters") && v && parse_counters(v, &o.counters)) {
            i++;
        } else if (!strcmp(a, "--lod")) {
            o.attribute_mode = SVDAG_ATTRIBUTES_LOD;
        } else if (!strcmp(a, "--zstd")) {
            w.codec = SVDAG_CODEC_ZSTD;
        } else if (!strcmp(a, "--transport")) {
            w.geometry = SVDAG_GEOMETRY_TRANSPORT;
        } else if (!strcmp(a, "--channels") && v) {
            o.attribute.channel_count = (uint32_t)strtoul(v, NULL, 10);
            i++;
        } else if (!strcmp(a, "--type") && v) {
            if (!strcmp(v, "u8"))
                o.attribute.channel_type = SVDAG_CHANNEL_U8;
            else if (!strcmp(v, "u16"))
                o.attribute.channel_type = SVDAG_CHANNEL_U16;
            else if (!strcmp(v, "f32"))
                o.attribute.channel_type = SVDAG_CHANNEL_F32;
            else
                return 1;
            i++;
        } else if (!strcmp(a, "--semantic") && v) {
            o.attribute.semantic = (svdag_semantic)strtoul(v, NULL, 10);
            i++;
        } else if (!strcmp(a, "--meta") && v && meta_count < 64 && strchr(v, '=')) {
            meta[meta_count++] = v;
            i++;
        } else if (!strcmp(a, "--origin") && v &&
                   sscanf(v, "%" SCNd32 ",%" SCNd32 ",%" SCNd32, &origin[0], &origin[1],
                          &origin[2]) == 3) {
            i++;
        } else if (!strcmp(a, "--color-codec") && v) {
            if (!strcmp(v, "raw"))
                o_color.codec = SVDAG_COLOR_RAW;
            else if (!strcmp(v, "legacy-ib"))
                o_color.codec = SVDAG_COLOR_LEGACY_IB;
            else if (!strcmp(v, "fixed-ia"))
                o_color.codec = SVDAG_COLOR_FIXED_IA;
            else if (!strcmp(v, "native"))
                o_color.codec = SVDAG_COLOR_NATIVE;
            else
                return 1;
            i++;
        } else if (!strcmp(a, "--max-error") && v) {
            o_color.max_error = strtod(v, NULL);
            i++;
        } else if (!strcmp(a, "--bpw") && v) {
            o_color.bits_per_weight = (uint32_t)strtoul(v, NULL, 10);
            i++;
        } else if (!strcmp(a, "--chunk-elements") && v) {
            o_color.chunk_elements = strtoull(v, NULL, 10);
            i++;
        } else if (!strcmp(a, "--chunk-zstd") && v) {
            o_color.chunk_zstd_level = (int)strtol(v, NULL, 10);
            i++;
        } else if (!strcmp(a, "--part") && v && part_count < 64 && strchr(v, ':')) {
            parts[part_count].depth = (uint32_t)strtoul(v, NULL, 10);
            const char *p = strchr(v, ':') + 1;
            parts[part_count++].points = strcmp(p, "-") ? p : NULL;
            i++;
        } else {
            fprintf(stderr, "gen_vectors build: bad argument %s\n", a);
            return 1;
        }
    }
    if (!part_count) {
        fprintf(stderr, "gen_vectors build: no --part\n");
        return 1;
    }
    svdag_builder *b = NULL;
    svdag_result res = svdag_builder_create(&o, &b);
    size_t element_size = o.attribute.channel_count * channel_size(o.attribute.channel_type);
    int ok = res == SVDAG_OK;
    if (!ok) {
        fprintf(stderr, "gen_vectors build: create: %s\n", svdag_result_string(res));
        /* A codec this library does not implement: "unsupported", so that
         * generate.py reports it as not generated. */
        return o_color.codec != SVDAG_COLOR_RAW ? 5 : 3;
    }
    for (size_t p = 0; ok && p < part_count; p++) {
        uint32_t index = 0;
        res = svdag_builder_add_part(b, parts[p].depth, &index);
        if (res) {
            fprintf(stderr, "gen_vectors build: part of depth %u: %s\n", parts[p].depth,
                    svdag_result_string(res));
            ok = 0;
            break;
        }
        if (parts[p].points) ok = add_part_points(b, index, parts[p].points, element_size);
    }
    for (size_t m = 0; ok && m < meta_count; m++) {
        char key[1100];
        const char *eq = strchr(meta[m], '=');
        snprintf(key, sizeof key, "%.*s", (int)(eq - meta[m]), meta[m]);
        res = svdag_builder_set_metadata(b, key, eq + 1);
        if (res) {
            fprintf(stderr, "gen_vectors build: metadata %s: %s\n", key, svdag_result_string(res));
            ok = 0;
        }
    }
    if (ok && (origin[0] || origin[1] || origin[2]))
        ok = svdag_builder_set_origin(b, origin[0], origin[1], origin[2]) == SVDAG_OK;
    if (ok) {
        svdag_error e;
        memset(&e, 0, sizeof e);
        res = svdag_builder_write_file(b, &w, out, &e);
        if (res) {
            fprintf(stderr, "gen_vectors build: write %s: %s %s\n", out, svdag_result_string(res),
                    e.message);
            ok = 0;
        }
    }
    svdag_builder_destroy(b);
    if (!ok && o_color.codec != SVDAG_COLOR_RAW &&
        (res == SVDAG_ERR_UNSUPPORTED_CODEC || res == SVDAG_ERR_INVALID_ARGUMENT))
        return 5;
    return ok ? 0 : 3;
}

/* ---- replace-stream --------------------------------------------------------- */

static int cmd_replace_stream(int argc, char **argv) {
    if (argc != 4) return 1;
    size_t size = 0, payload_size = 0;
    uint8_t *d = read_bytes(argv[0], &size);
    uint8_t *payload = read_bytes(argv[2], &payload_size);
    uint32_t type = (uint32_t)strtoul(argv[1], NULL, 0);
    patch_file f;
    int ok = d && payload && patch_parse(&f, d, size) == 0;
    free(d);
    if (!ok) {
        free(payload);
        return 3;
    }
    int at = patch_find(&f, PATCH_ATTRIBUTE_RAW, 0);
    if (at < 0) {
        fprintf(stderr, "gen_vectors replace-stream: %s has no raw stream 0\n", argv[0]);
        patch_free(&f);
        free(payload);
        return 3;
    }
    patch_remove(&f, (uint32_t)at);
    patch_insert(&f, (uint32_t)at, type, 0, 0, payload, payload_size);
    free(payload);
    uint8_t *out = patch_serialize(&f, &size);
    patch_free(&f);
    ok = out && write_bytes(argv[3], out, size);
    free(out);
    return ok ? 0 : 2;
}

/* ---- cube ----------------------------------------------------------------- */

static int cmd_cube(int argc, char **argv) {
    if (argc != 3) return 1;
    uint32_t depth = (uint32_t)strtoul(argv[1], NULL, 10);
    int pointer = !strcmp(argv[2], "per-pointer");
    size_t size = 0;
    uint8_t *d = patch_solid_cube(depth, pointer, &size);
    int ok = d && write_bytes(argv[0], d, size);
    free(d);
    return ok ? 0 : 2;
}

/* ---- tweaks --------------------------------------------------------------- */

/* Builds a metadata section from key/value pairs given in sorted order
 * ([META-003]). */
static uint8_t *metadata_bytes(const char *const *kv, size_t pairs, size_t *out_length) {
    size_t length = 8;
    for (size_t i = 0; i < pairs; i++) length += 8 + strlen(kv[2 * i]) + strlen(kv[2 * i + 1]);
    uint8_t *s = calloc(1, length);
    patch_put32(s, (uint32_t)pairs);
    size_t at = 8;
    for (size_t i = 0; i < pairs; i++) {
        size_t kl = strlen(kv[2 * i]), vl = strlen(kv[2 * i + 1]);
        patch_put32(s + at, (uint32_t)kl);
        patch_put32(s + at + 4, (uint32_t)vl);
        memcpy(s + at + 8, kv[2 * i], kl);
        memcpy(s + at + 8 + kl, kv[2 * i + 1], vl);
        at += 8 + kl + vl;
    }
    *out_length = length;
    return s;
}

static int replace_metadata(patch_file *f, const char *const *kv, size_t pairs) {
    size_t length = 0;
    uint8_t *bytes = metadata_bytes(kv, pairs, &length);
    int at = patch_find(f, PATCH_METADATA, 0);
    if (at >= 0) patch_remove(f, (uint32_t)at);
    /* Metadata comes first ([DIR-010]). */
    patch_insert(f, 0, PATCH_METADATA, 0, 0, bytes, length);
    free(bytes);
    return 1;
}

/* [META-007]: keys of later versions and values in another syntax are
 * ignored, not fatal. */
static int tweak_unknown_metadata(patch_file *f) {
    static const char *const kv[] = {
        "svdag.future.key", "a key a later version might define",
        "svdag.generator",  "conformance gen_vectors",
        "svdag.units",      "m",
        "svdag.voxel_size", "not a number",
        "vendor.note",      "caf\xc3\xa9 \xe2\x82\xac",
    };
    return replace_metadata(f, kv, 5);
}

/* [RAW-005]: an unknown semantic reads as generic data. */
static int tweak_unknown_semantic(patch_file *f) {
    int at = patch_find(f, PATCH_ATTRIBUTE_RAW, 0);
    if (at < 0) return 0;
    patch_put32(f->sections[at].bytes + 8, 77);
    return 1;
}

static patch_section *leaf_level(patch_file *f) {
    int gi = patch_find(f, PATCH_GEOMETRY_INFO, 0);
    if (gi < 0) return NULL;
    uint32_t level_count = patch_get32(f->sections[gi].bytes + 4);
    int at = patch_find(f, PATCH_GEOMETRY_LEVEL, level_count - 1);
    return at < 0 ? NULL : &f->sections[at];
}

/* [GEOM-026]: a leaf no pointer reaches. */
static int tweak_unreachable_leaf(patch_file *f) {
    patch_section *s = leaf_level(f);
    if (!s || s->codec) return 0;
    uint64_t items = patch_get64(s->bytes);
    if (patch_get64(s->bytes + 8)) return 0;
    patch_resize(s, s->length + 8);
    patch_put64(s->bytes + 16 + 8 * items, 0x8000000000000001ull);
    patch_put64(s->bytes, items + 1);
    return 1;
}

/* [GEOM-025]: a subtree stored twice (not shared) and a level not in
 * first-use order: the last pointer to leaf 0 of the file's first node
 * level above the leaves is redirected to a copy of leaf 0 appended at the
 * end. Counters do not change, the copy has the same mask. */
static int tweak_unshared_leaf(patch_file *f) {
    int gi = patch_find(f, PATCH_GEOMETRY_INFO, 0);
    if (gi < 0) return 0;
    const uint8_t *g = f->sections[gi].bytes;
    uint32_t level_count = patch_get32(g + 4), counters = patch_get32(g + 8);
    if (level_count < 2) return 0;
    patch_section *leaves = leaf_level(f);
    int pi = patch_find(f, PATCH_GEOMETRY_LEVEL, level_count - 2);
    if (!leaves || pi < 0 || leaves->codec || f->sections[pi].codec) return 0;
    patch_section *parent = &f->sections[pi];
    uint64_t items = patch_get64(leaves->bytes);
    uint64_t words = patch_get64(parent->bytes);
    uint64_t target = UINT64_MAX;
    for (uint64_t w = 0; w < words;) {
        uint32_t h = patch_get32(parent->bytes + 16 + 4 * w);
        uint32_t n = (uint32_t)__builtin_popcount(h & 0xFFu);
        for (uint32_t k = 0; k < n; k++)
            if (patch_get32(parent->bytes + 16 + 4 * (w + 1 + k)) == 0) target = w + 1 + k;
        w += 1 + (counters == 1 ? 2u * n : n);
    }
    if (target == UINT64_MAX || items >= UINT32_MAX) return 0;
    uint64_t leaf0 = patch_get64(leaves->bytes + 16);
    patch_resize(leaves, leaves->length + 8);
    patch_put64(leaves->bytes + 16 + 8 * items, leaf0);
    patch_put64(leaves->bytes, items + 1);
    patch_put32(parent->bytes + 16 + 4 * target, (uint32_t)items);
    return 1;
}

typedef struct tweak {
    const char *name;
    int (*apply)(patch_file *f);
} tweak;

static const tweak tweaks[] = {
    {"unknown-metadata", tweak_unknown_metadata},
    {"unknown-semantic", tweak_unknown_semantic},
    {"unreachable-leaf", tweak_unreachable_leaf},
    {"unshared-leaf", tweak_unshared_leaf},
};

/* [CONT-004], [CONT-005]: readers accept any larger zero gap before a
 * section; done on the bytes, since patch_serialize lays out canonically. */
static uint8_t *widen_last_gap(uint8_t *d, size_t *size) {
    uint32_t count = patch_get32(d + PATCH_HDR_SECTION_COUNT);
    if (!count) return d;
    uint8_t *e = patch_entry(d, count - 1);
    uint64_t offset = patch_get64(e + PATCH_DIR_OFFSET);
    uint8_t *bigger = realloc(d, *size + 128);
    if (!bigger) return d;
    d = bigger;
    memmove(d + offset + 128, d + offset, *size - offset);
    memset(d + offset, 0, 128);
    *size += 128;
    e = patch_entry(d, count - 1);
    patch_put64(e + PATCH_DIR_OFFSET, offset + 128);
    patch_put64(d + PATCH_HDR_FILE_SIZE, *size);
    patch_fix_directory_checksum(d, *size);
    patch_fix_header_checksum(d);
    return d;
}

static int cmd_tweak(int argc, char **argv) {
    if (argc != 3) return 1;
    size_t size = 0;
    uint8_t *d = read_bytes(argv[1], &size);
    if (!d) return 2;
    if (!strcmp(argv[0], "wide-gap")) {
        d = widen_last_gap(d, &size);
        int ok = write_bytes(argv[2], d, size);
        free(d);
        return ok ? 0 : 2;
    }
    const tweak *t = NULL;
    for (size_t i = 0; i < sizeof tweaks / sizeof tweaks[0]; i++)
        if (!strcmp(tweaks[i].name, argv[0])) t = &tweaks[i];
    if (!t) {
        fprintf(stderr, "gen_vectors tweak: unknown kind %s\n", argv[0]);
        free(d);
        return 1;
    }
    patch_file f;
    if (patch_parse(&f, d, size) != 0) {
        fprintf(stderr, "gen_vectors tweak: %s is not a file it can take apart\n", argv[1]);
        free(d);
        return 3;
    }
    free(d);
    if (!t->apply(&f)) {
        fprintf(stderr, "gen_vectors tweak: %s does not apply to %s\n", argv[0], argv[1]);
        patch_free(&f);
        return 3;
    }
    uint8_t *out = patch_serialize(&f, &size);
    patch_free(&f);
    int ok = out && write_bytes(argv[2], out, size);
    free(out);
    return ok ? 0 : 2;
}

/* ---- set ------------------------------------------------------------------ */

static int cmd_set(int argc, char **argv) {
    if (argc != 7) return 1;
    uint32_t type = (uint32_t)strtoul(argv[2], NULL, 0),
             param = (uint32_t)strtoul(argv[3], NULL, 0);
    uint64_t offset = strtoull(argv[4], NULL, 0), width = strtoull(argv[5], NULL, 0);
    uint64_t value = strtoull(argv[6], NULL, 0);
    size_t size = 0;
    uint8_t *d = read_bytes(argv[0], &size);
    patch_file f;
    if (!d || patch_parse(&f, d, size) != 0) {
        free(d);
        return 3;
    }
    free(d);
    int at = patch_find(&f, type, param);
    if (at < 0 || width < 1 || width > 8 || offset + width > f.sections[at].length) {
        fprintf(stderr,
                "gen_vectors set: no %" PRIu64 "-byte field at %" PRIu64 " of section 0x%x/%u\n",
                width, offset, type, param);
        patch_free(&f);
        return 3;
    }
    for (uint64_t i = 0; i < width; i++)
        f.sections[at].bytes[offset + i] = (uint8_t)(value >> (8 * i));
    uint8_t *out = patch_serialize(&f, &size);
    patch_free(&f);
    int ok = out && write_bytes(argv[1], out, size);
    free(out);
    return ok ? 0 : 2;
}

/* ---- compress --------------------------------------------------------------- */

/* IN with section (TYPE, PARAM) stored as one zstd frame (section codec 1),
 * every offset and checksum repaired: for files whose layout rules forbid
 * a compressed section ([CHK-005]). */
static int cmd_compress(int argc, char **argv) {
    if (argc != 5) return 1;
    uint32_t type = (uint32_t)strtoul(argv[2], NULL, 0),
             param = (uint32_t)strtoul(argv[3], NULL, 0);
    int level = (int)strtol(argv[4], NULL, 10);
    size_t size = 0;
    uint8_t *d = read_bytes(argv[0], &size);
    patch_file f;
    if (!d || patch_parse(&f, d, size) != 0) {
        free(d);
        return 3;
    }
    free(d);
    int at = patch_find(&f, type, param);
    if (at < 0 || f.sections[at].codec != 0) {
        fprintf(stderr, "gen_vectors compress: no uncompressed section 0x%x/%u\n", type, param);
        patch_free(&f);
        return 3;
    }
    patch_section *s = &f.sections[at];
    size_t bound = ZSTD_compressBound(s->length);
    uint8_t *frame = malloc(bound);
    size_t n = frame ? ZSTD_compress(frame, bound, s->bytes, s->length, level) : 0;
    if (!frame || ZSTD_isError(n)) {
        free(frame);
        patch_free(&f);
        return 4;
    }
    s->decoded_length = s->length;
    s->codec = 1;
    patch_resize(s, n);
    memcpy(s->bytes, frame, n);
    free(frame);
    uint8_t *out = patch_serialize(&f, &size);
    patch_free(&f);
    int ok = out && write_bytes(argv[1], out, size);
    free(out);
    return ok ? 0 : 2;
}

/* ---- vox ------------------------------------------------------------------ */

static int cmd_vox(int argc, char **argv) {
    if (argc != 2) return 1;
#ifdef SVDAG_CONFORMANCE_HAVE_VOX
    svdag_vox_scene *scene = NULL;
    svdag_error err_error;
    char *err = err_error.message;
    svdag_result res = svdag_vox_load_file(argv[0], NULL, &scene, &err_error);
    if (res != SVDAG_OK) {
        fprintf(stderr, "gen_vectors vox: %s: %s %s\n", argv[0], svdag_result_string(res), err);
        return 3;
    }
    size_t n = scene->voxel_count;
    uint32_t *xyz = malloc(12 * n + 1);
    uint8_t *rgba = malloc(4 * n + 1);
    uint8_t *records = malloc(15 * n + 1);
    int ok = xyz && rgba && records && svdag_vox_scene_pack(scene, xyz, rgba) == SVDAG_OK;
    for (size_t i = 0; ok && i < n; i++) {
        for (int a = 0; a < 3; a++) patch_put32(records + 15 * i + 4 * a, xyz[3 * i + a]);
        memcpy(records + 15 * i + 12, rgba + 4 * i, 3);
    }
    if (ok) ok = write_bytes(argv[1], records, 15 * n);
    free(xyz);
    free(rgba);
    free(records);
    svdag_vox_scene_destroy(scene);
    return ok ? 0 : 2;
#else
    (void)argv;
    fprintf(stderr, "gen_vectors vox: built without the .vox importer\n");
    return 5;
#endif
}

int main(int argc, char **argv) {
    int status = 1;
    if (argc >= 3 && !strcmp(argv[1], "malformed"))
        status = cmd_malformed(argv[2]);
    else if (argc >= 3 && !strcmp(argv[1], "build"))
        status = cmd_build(argc - 2, argv + 2);
    else if (argc >= 3 && !strcmp(argv[1], "cube"))
        status = cmd_cube(argc - 2, argv + 2);
    else if (argc >= 3 && !strcmp(argv[1], "replace-stream"))
        status = cmd_replace_stream(argc - 2, argv + 2);
    else if (argc >= 3 && !strcmp(argv[1], "set"))
        status = cmd_set(argc - 2, argv + 2);
    else if (argc >= 3 && !strcmp(argv[1], "compress"))
        status = cmd_compress(argc - 2, argv + 2);
    else if (argc >= 3 && !strcmp(argv[1], "vox"))
        status = cmd_vox(argc - 2, argv + 2);
    else if (argc >= 3 && !strcmp(argv[1], "tweak"))
        status = cmd_tweak(argc - 2, argv + 2);
    if (status == 1)
        fprintf(stderr,
                "usage: gen_vectors malformed DIR | build OUT OPTIONS | cube OUT DEPTH MODE | "
                "tweak KIND IN OUT\n");
    return status;
}
