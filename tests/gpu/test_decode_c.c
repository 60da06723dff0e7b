/* The shared decode header (shaders/svdag_decode.h) compiled as C against
 * libsvdag: every node query at every level for every voxel, random points
 * in and around the grid, and every attribute element, on random scenes in
 * each counter and attribute mode (several parts, zstd sections), the
 * hand-made solid cube whose counters overflow in both modes, and every
 * .vox file of the shared data. */
#include "file_patch.h"
#include "svdag_decode.h"
#include "svdag_gpu_image.h"
#include "svdag_testing.h"
#include "svdag_vox.h"

#include <dirent.h>

typedef struct collected {
    uint32_t *xyz;
    size_t n, cap, limit; /* enumeration stops at limit voxels */
} collected;

static int collect(void *user, const uint32_t *xyz, const uint64_t *index, size_t count) {
    (void)index;
    collected *c = user;
    if (c->n + count > c->cap) {
        c->cap = (c->n + count) * 2;
        c->xyz = realloc(c->xyz, c->cap * 12);
    }
    memcpy(c->xyz + 3 * c->n, xyz, count * 12);
    c->n += count;
    return c->n >= c->limit;
}

static long long node_mismatches;
static uint64_t codec_elements[8]; /* elements compared, per stream kind */
static int chunked_streams;

/* One node query both ways. */
static void compare_node(const svdag_reader *r, svdag_buf buf, const svdag_dag *dag,
                         const svdag_part *part, uint32_t p, uint32_t x, uint32_t y, uint32_t z,
                         uint32_t level, int with_index) {
    svdag_node_ref ref;
    svdag_result res = svdag_reader_node_at(r, p, x, y, z, level, &ref);
    svdag_node got = svdag_node_at(buf, dag, part, x, y, z, level, (uint32_t)with_index);
    int ok = (res == SVDAG_OK) == (got.found == 1u);
    if (ok && res == SVDAG_OK) {
        ok = ref.file_level == got.file_level && ref.offset == got.offset &&
             ref.child_mask == got.child_mask;
        if (with_index)
            ok = ok && ref.attribute_index == got.index && ref.attribute_count == got.count;
    }
    if (!ok) {
        if (node_mismatches++ < 10)
            fprintf(stderr,
                    "part %u (%u,%u,%u) level %u: libsvdag %s file_level %u offset %llu mask %u "
                    "index %llu count %llu; header found %u file_level %u offset %llu mask %u "
                    "index %llu count %llu\n",
                    p, x, y, z, level, svdag_result_string(res), ref.file_level,
                    (unsigned long long)ref.offset, ref.child_mask,
                    (unsigned long long)ref.attribute_index,
                    (unsigned long long)ref.attribute_count, got.found, got.file_level,
                    (unsigned long long)got.offset, got.child_mask, (unsigned long long)got.index,
                    (unsigned long long)got.count);
        test_failures++;
    }
    if (level == part->depth) {
        uint8_t found = 0;
        svdag_reader_contains(r, p, x, y, z, &found);
        CHECK(found == (int)got.found);
    }
}

/* Every check of the header on one file; returns the number of queries. */
static uint64_t check_file(const void *data, size_t size, uint64_t seed, size_t max_voxels) {
    svdag_reader *r = NULL;
    svdag_error e;
    svdag_result res = svdag_reader_open_memory(data, size, NULL, &r, &e);
    CHECK_RESULT(res, SVDAG_OK);
    if (res) return 0;
    svdag_gpu_image image;
    CHECK_RESULT(svdag_gpu_image_build(r, data, size, &image, &e), SVDAG_OK);
    svdag_buf buf = image.data;
    svdag_dag dag = svdag_dag_load(buf);
    CHECK_EQ_U64(dag.status, SVDAG_DEC_OK);
    svdag_info info = {.struct_size = sizeof info};
    svdag_reader_info(r, &info);
    CHECK_EQ_U64(dag.depth, info.depth);
    CHECK_EQ_U64(dag.levels_available, info.level_count);
    CHECK_EQ_U64(dag.counter_mode, (uint32_t)info.counters);
    CHECK_EQ_U64(dag.attribute_mode, (uint32_t)info.attribute_mode);
    CHECK_EQ_U64(dag.part_count, info.part_count);
    int with_index = info.counters != SVDAG_COUNTERS_NONE;
    uint64_t queries = 0;
    for (uint32_t p = 0; p < info.part_count; p++) {
        svdag_part_info pi = {.struct_size = sizeof pi};
        svdag_reader_part(r, p, &pi);
        svdag_part part = svdag_part_load(buf, &dag, p);
        CHECK(part.valid == 1u);
        CHECK_EQ_U64(part.root_level, pi.root_level);
        CHECK_EQ_U64(part.root, pi.root);
        CHECK_EQ_U64(part.depth, pi.depth);
        CHECK_EQ_U64(part.attribute_base, pi.attribute_base);
        CHECK_EQ_U64(part.attribute_count, pi.attribute_count);
        collected c = {NULL, 0, 0, max_voxels < SIZE_MAX / 4 ? 4 * max_voxels : SIZE_MAX};
        svdag_reader_foreach_voxel(r, p, collect, &c);
        if (c.n < c.limit) CHECK_EQ_U64(c.n, pi.voxel_count);
        /* Every voxel at every level (a sample of them when there are many). */
        size_t stride = c.n > max_voxels ? c.n / max_voxels : 1;
        for (size_t i = 0; i < c.n; i += stride) {
            for (uint32_t level = 0; level <= pi.depth; level++) {
                compare_node(r, buf, &dag, &part, p, c.xyz[3 * i], c.xyz[3 * i + 1],
                             c.xyz[3 * i + 2], level, with_index);
                queries++;
            }
        }
        /* Random points, mostly empty, some outside the part's grid. */
        uint32_t extent = 1u << pi.depth;
        for (int i = 0; i < 20000; i++) {
            uint32_t x = (uint32_t)(test_rand(&seed) % (extent + 2));
            uint32_t y = (uint32_t)(test_rand(&seed) % (extent + 2));
            uint32_t z = (uint32_t)(test_rand(&seed) % (extent + 2));
            uint32_t level = (uint32_t)(test_rand(&seed) % (pi.depth + 1));
            compare_node(r, buf, &dag, &part, p, x, y, z, pi.depth, with_index);
            compare_node(r, buf, &dag, &part, p, x, y, z, level, with_index);
            queries += 2;
        }
        free(c.xyz);
    }
    /* Every element of every raw stream, and one past the end [ATTR-001]. */
    for (uint32_t k = 0; k < info.attribute_stream_count; k++) {
        svdag_attribute_stream_info si = {.struct_size = sizeof si};
        svdag_reader_attribute_stream(r, k, &si);
        uint32_t kind = si.color_codec == SVDAG_COLOR_LEGACY_IB  ? SVDAG_DEC_STREAM_LEGACY_IB
                        : si.color_codec == SVDAG_COLOR_FIXED_IA ? SVDAG_DEC_STREAM_FIXED_IA
                        : si.color_codec == SVDAG_COLOR_NATIVE   ? SVDAG_DEC_STREAM_NATIVE
                                                                 : SVDAG_DEC_STREAM_RAW;
        svdag_stream s = svdag_stream_find(buf, &dag, kind, si.stream);
        CHECK_EQ_U64(s.kind, kind);
        codec_elements[kind] += si.element_count;
        if (s.chunk_count) chunked_streams++;
        CHECK_EQ_U64(s.element_count, si.element_count);
        CHECK_EQ_U64(s.channel_count, si.channel_count);
        unsigned char element[64];
        for (uint64_t i = 0; i < si.element_count; i++) {
            svdag_value v = svdag_stream_decode(buf, &s, i);
            svdag_reader_attribute(r, si.stream, i, element, sizeof element);
            int ok = v.ok == 1u;
            uint32_t size_of = si.element_size / si.channel_count;
            for (uint32_t ch = 0; ch < 4 && ch < si.channel_count; ch++) {
                uint32_t want = 0;
                memcpy(&want, element + ch * size_of, size_of); /* little-endian host */
                ok = ok && v.c[ch] == want;
            }
            if (!ok && test_failures++ < 10)
                fprintf(stderr, "stream %u element %llu differs\n", k, (unsigned long long)i);
            queries++;
        }
        CHECK(svdag_stream_decode(buf, &s, si.element_count).ok == 0u);
    }
    CHECK(svdag_stream_find(buf, &dag, SVDAG_DEC_STREAM_RAW, 99).kind == SVDAG_DEC_STREAM_NONE);
    svdag_gpu_image_free(&image);
    svdag_reader_close(r);
    return queries;
}

/* Clustered random voxels: dense blobs (shared subtrees, full bricks) plus
 * scattered single voxels. */
static size_t random_scene(uint64_t *seed, uint32_t depth, size_t n, uint32_t *xyz, uint8_t *rgb) {
    uint32_t extent = 1u << depth;
    size_t k = 0;
    while (k < n) {
        uint32_t cx = (uint32_t)(test_rand(seed) % extent),
                 cy = (uint32_t)(test_rand(seed) % extent),
                 cz = (uint32_t)(test_rand(seed) % extent);
        uint32_t radius = (uint32_t)(test_rand(seed) % 6);
        for (uint32_t dz = 0; dz <= radius && k < n; dz++)
            for (uint32_t dy = 0; dy <= radius && k < n; dy++)
                for (uint32_t dx = 0; dx <= radius && k < n; dx++) {
                    if (radius > 2 && test_rand(seed) % 3 == 0) continue;
                    xyz[3 * k] = (cx + dx) % extent;
                    xyz[3 * k + 1] = (cy + dy) % extent;
                    xyz[3 * k + 2] = (cz + dz) % extent;
                    uint64_t c = test_rand(seed);
                    rgb[3 * k] = (uint8_t)c;
                    rgb[3 * k + 1] = (uint8_t)(c >> 8);
                    rgb[3 * k + 2] = (uint8_t)(c >> 16);
                    k++;
                }
    }
    return k;
}

static void header_matches_libsvdag_on_random_scenes(void) {
    static const int modes[][2] = {
        {SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LEAF},
        {SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LOD},
        {SVDAG_COUNTERS_PER_POINTER, SVDAG_ATTRIBUTES_LEAF},
        {SVDAG_COUNTERS_PER_POINTER, SVDAG_ATTRIBUTES_LOD},
        {SVDAG_COUNTERS_NONE, SVDAG_ATTRIBUTES_LEAF},
    };
    uint64_t seed = 11;
    uint64_t queries = 0;
    for (size_t m = 0; m < sizeof modes / sizeof *modes; m++) {
        for (uint32_t depth = 2; depth <= 9; depth += (depth < 4 ? 1 : 5)) {
            for (int zstd = 0; zstd < 2; zstd++) {
                svdag_builder_options o = {.struct_size = sizeof o};
                svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
                o.color = &o_color;
                o.depth = depth;
                o.counters = (svdag_counter_mode)modes[m][0];
                o.attribute_mode = (svdag_attribute_mode)modes[m][1];
                if (o.counters != SVDAG_COUNTERS_NONE) {
                    o.attribute.channel_count = 3;
                    o.attribute.channel_type = SVDAG_CHANNEL_U8;
                    o.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
                }
                svdag_builder *b = NULL;
                CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
                /* Parts: the full grid, one rooted two levels down (when
                 * deep enough), and an empty one. */
                uint32_t part_depths[3] = {depth, depth > 3 ? depth - 2 : depth, depth};
                for (int p = 0; p < 3; p++) {
                    uint32_t id = 0;
                    CHECK_RESULT(svdag_builder_add_part(b, part_depths[p], &id), SVDAG_OK);
                    if (p == 2) continue;
                    size_t n = depth < 4 ? 20 : 3000;
                    uint32_t *xyz = malloc(n * 12);
                    uint8_t *rgb = malloc(n * 3);
                    size_t got = random_scene(&seed, part_depths[p], n, xyz, rgb);
                    CHECK_RESULT(svdag_builder_add_voxels(
                                     b, id, xyz, o.attribute.channel_count ? rgb : NULL, got),
                                 SVDAG_OK);
                    free(xyz);
                    free(rgb);
                }
                svdag_write_options w = {.struct_size = sizeof w,
                                         .codec = zstd ? SVDAG_CODEC_ZSTD : SVDAG_CODEC_NONE,
                                         .zstd_level = 3};
                void *data = NULL;
                size_t size = 0;
                CHECK_RESULT(svdag_builder_write_memory(b, &w, &data, &size, NULL), SVDAG_OK);
                svdag_builder_destroy(b);
                queries += check_file(data, size, seed, 1u << 20);
                free(data);
            }
        }
    }
    printf("     %llu queries compared\n", (unsigned long long)queries);
    CHECK(node_mismatches == 0);
}

static void header_handles_counter_overflow_tables(void) {
    for (int pointer = 0; pointer < 2; pointer++) {
        size_t size = 0;
        uint8_t *d = patch_solid_cube(12, pointer, &size);
        /* A solid cube has 2^36 voxels: sample them. */
        uint64_t queries = check_file(d, size, 5, 2000);
        CHECK(queries > 0);
        free(d);
    }
    CHECK(node_mismatches == 0);
}

/* Every colour codec (and chunked streams, with and without zstd chunks):
 * every element decoded by the header equals libsvdag's. */
static void header_decodes_every_codec_like_libsvdag(void) {
    static const svdag_color_codec codecs[] = {SVDAG_COLOR_LEGACY_IB, SVDAG_COLOR_FIXED_IA,
                                               SVDAG_COLOR_NATIVE};
    uint64_t seed = 21;
    memset(codec_elements, 0, sizeof codec_elements);
    for (size_t c = 0; c < sizeof codecs / sizeof *codecs; c++) {
        for (int variant = 0; variant < 4; variant++) {
            svdag_builder_options o = {.struct_size = sizeof o};
            svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
            o.color = &o_color;
            o.depth = 8;
            o.counters = variant & 1 ? SVDAG_COUNTERS_PER_POINTER : SVDAG_COUNTERS_PER_NODE;
            o.attribute_mode = variant & 1 ? SVDAG_ATTRIBUTES_LOD : SVDAG_ATTRIBUTES_LEAF;
            o.attribute.channel_count = 3;
            o.attribute.channel_type = SVDAG_CHANNEL_U8;
            o.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
            o_color.codec = codecs[c];
            o_color.max_error = variant == 3 ? 0.0 : 0.05;
            o_color.bits_per_weight = (uint32_t)(variant + 1);
            if (variant >= 2) {
                o_color.chunk_elements = 16384;
                o_color.chunk_zstd_level = variant == 2 ? 3 : 0;
            }
            size_t n = 40000;
            uint32_t *xyz = malloc(n * 12);
            uint8_t *rgb = malloc(n * 3);
            size_t got = random_scene(&seed, o.depth, n, xyz, rgb);
            /* Smooth colours along x so that blocks of several colours form. */
            for (size_t i = 0; i < got; i++) {
                rgb[3 * i] = (uint8_t)(xyz[3 * i] * 3);
                rgb[3 * i + 1] = (uint8_t)(xyz[3 * i + 1] + (i % 7));
            }
            size_t size = 0;
            void *data = test_build_file(&o, xyz, rgb, got, &size);
            CHECK(data != NULL);
            if (data) check_file(data, size, seed, 20000);
            free(data);
            free(xyz);
            free(rgb);
        }
    }
    printf(
        "     %d chunked streams; legacy-ib %llu, fixed-ia %llu, native %llu elements compared\n",
        chunked_streams, (unsigned long long)codec_elements[SVDAG_DEC_STREAM_LEGACY_IB],
        (unsigned long long)codec_elements[SVDAG_DEC_STREAM_FIXED_IA],
        (unsigned long long)codec_elements[SVDAG_DEC_STREAM_NATIVE]);
    CHECK(codec_elements[SVDAG_DEC_STREAM_LEGACY_IB] > 0);
    CHECK(codec_elements[SVDAG_DEC_STREAM_FIXED_IA] > 0);
    CHECK(codec_elements[SVDAG_DEC_STREAM_NATIVE] > 0);
    CHECK(chunked_streams >= 6);
}

/* Images of streamed prefixes: the levels that have arrived are the
 * decoder's levels_available, node queries on them agree with libsvdag's
 * prefix reader, deeper ones report not_available, and the sections that
 * have not arrived are invisible (no stream, whatever the kind asked). */
static void header_reads_images_of_streamed_prefixes(void) {
    uint64_t seed = 31;
    svdag_builder_options o = {.struct_size = sizeof o};
    svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
    o.color = &o_color;
    o.depth = 8;
    o.attribute_mode = SVDAG_ATTRIBUTES_LOD;
    o.attribute.channel_count = 3;
    o.attribute.channel_type = SVDAG_CHANNEL_U8;
    o.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
    size_t n = 3000;
    uint32_t *xyz = malloc(n * 12);
    uint8_t *rgb = malloc(n * 3);
    size_t got = random_scene(&seed, o.depth, n, xyz, rgb);
    for (int zstd = 0; zstd < 2; zstd++) {
        svdag_builder *b = NULL;
        CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
        CHECK_RESULT(svdag_builder_add_voxels(b, 0, xyz, rgb, got), SVDAG_OK);
        svdag_write_options w = {.struct_size = sizeof w,
                                 .codec = zstd ? SVDAG_CODEC_ZSTD : SVDAG_CODEC_NONE,
                                 .zstd_level = 3};
        void *data = NULL;
        size_t size = 0;
        CHECK_RESULT(svdag_builder_write_memory(b, &w, &data, &size, NULL), SVDAG_OK);
        svdag_builder_destroy(b);
        int prefixes = 0;
        for (size_t cut = 64; data && cut <= size;
             cut += cut < size && cut + 97 > size ? size - cut : 97) {
            svdag_reader *r = NULL;
            CHECK_RESULT(svdag_reader_open_prefix(NULL, &r), SVDAG_OK);
            svdag_error e;
            CHECK_RESULT(svdag_reader_append(r, data, cut, &e), SVDAG_OK);
            svdag_info info = {.struct_size = sizeof info};
            svdag_part_info pi = {.struct_size = sizeof pi};
            if (svdag_reader_info(r, &info) != SVDAG_OK ||
                svdag_reader_part(r, 0, &pi) != SVDAG_OK) {
                svdag_reader_close(r);
                if (cut == size) break;
                continue;
            }
            svdag_gpu_image image;
            CHECK_RESULT(svdag_gpu_image_build(r, data, cut, &image, &e), SVDAG_OK);
            svdag_dag dag = svdag_dag_load(image.data);
            CHECK_EQ_U64(dag.status, SVDAG_DEC_OK);
            uint32_t available = svdag_reader_available_levels(r);
            CHECK_EQ_U64(dag.levels_available, available);
            svdag_part part = svdag_part_load(image.data, &dag, 0);
            for (size_t i = 0; i < got; i += 7)
                for (uint32_t level = 0; level <= pi.depth; level++) {
                    uint32_t x = xyz[3 * i], y = xyz[3 * i + 1], z = xyz[3 * i + 2];
                    svdag_node_ref ref;
                    svdag_result res = svdag_reader_node_at(r, 0, x, y, z, level, &ref);
                    svdag_node nd = svdag_node_at(image.data, &dag, &part, x, y, z, level, 1);
                    if (res == SVDAG_ERR_NOT_AVAILABLE) {
                        CHECK(nd.found == 0u);
                        continue;
                    }
                    CHECK(nd.not_available == 0u);
                    CHECK((res == SVDAG_OK) == (nd.found == 1u));
                    if (res == SVDAG_OK && nd.found)
                        CHECK(ref.offset == nd.offset && ref.attribute_index == nd.index &&
                              ref.attribute_count == nd.count && ref.child_mask == nd.child_mask);
                }
            svdag_stream none = svdag_stream_find(image.data, &dag, SVDAG_DEC_STREAM_NONE, 0);
            CHECK(none.kind == SVDAG_DEC_STREAM_NONE);
            svdag_stream raw = svdag_stream_find(image.data, &dag, SVDAG_DEC_STREAM_RAW, 0);
            CHECK((raw.kind == SVDAG_DEC_STREAM_RAW) == (cut == size));
            svdag_gpu_image_free(&image);
            svdag_reader_close(r);
            prefixes++;
            if (cut == size) break;
        }
        CHECK(prefixes > 3);
        free(data);
    }
    free(xyz);
    free(rgb);
}

static int vox_files;

static void header_matches_libsvdag_on_every_shared_vox_file(void) {
    const char *dir_path = SVDAG_SHARED_DATA "/vox";
    DIR *dir = opendir(dir_path);
    if (!dir) return;
    struct dirent *ent;
    uint64_t queries = 0;
    while ((ent = readdir(dir))) {
        size_t len = strlen(ent->d_name);
        if (len < 5 || strcmp(ent->d_name + len - 4, ".vox") != 0) continue;
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", dir_path, ent->d_name);
        svdag_error err_error;
        char *err = err_error.message;
        svdag_vox_scene *scene = NULL;
        if (svdag_vox_load_file(path, NULL, &scene, &err_error) != SVDAG_OK) {
            fprintf(stderr, "%s: %s\n", path, err);
            test_failures++;
            continue;
        }
        size_t n = scene->voxel_count;
        uint32_t *xyz = malloc((n ? n : 1) * 12);
        uint8_t *rgba = malloc((n ? n : 1) * 4);
        uint8_t *rgb = malloc((n ? n : 1) * 3);
        svdag_vox_scene_pack(scene, xyz, rgba);
        uint32_t extent = 0;
        for (size_t i = 0; i < 3 * n; i++) extent = xyz[i] > extent ? xyz[i] : extent;
        uint32_t depth = 2;
        while ((1u << depth) <= extent) depth++;
        for (size_t i = 0; i < n; i++) memcpy(rgb + 3 * i, rgba + 4 * i, 3);
        static const int modes[][2] = {{SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LEAF},
                                       {SVDAG_COUNTERS_PER_POINTER, SVDAG_ATTRIBUTES_LOD}};
        for (int m = 0; m < 2; m++) {
            svdag_builder_options o = {.struct_size = sizeof o};
            svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
            o.color = &o_color;
            o.depth = depth;
            o.counters = (svdag_counter_mode)modes[m][0];
            o.attribute_mode = (svdag_attribute_mode)modes[m][1];
            o.attribute.channel_count = 3;
            o.attribute.channel_type = SVDAG_CHANNEL_U8;
            o.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
            size_t size = 0;
            void *data = test_build_file(&o, xyz, rgb, n, &size);
            CHECK(data != NULL);
            if (data) queries += check_file(data, size, 7, SIZE_MAX);
            free(data);
        }
        vox_files++;
        svdag_vox_scene_destroy(scene);
        free(xyz);
        free(rgba);
        free(rgb);
    }
    closedir(dir);
    printf("     %d files, %llu queries compared\n", vox_files, (unsigned long long)queries);
    CHECK(vox_files >= 1);
    CHECK(node_mismatches == 0);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"header_matches_libsvdag_on_random_scenes", header_matches_libsvdag_on_random_scenes},
        {"header_handles_counter_overflow_tables", header_handles_counter_overflow_tables},
        {"header_decodes_every_codec_like_libsvdag", header_decodes_every_codec_like_libsvdag},
        {"header_reads_images_of_streamed_prefixes", header_reads_images_of_streamed_prefixes},
        {"header_matches_libsvdag_on_every_shared_vox_file",
         header_matches_libsvdag_on_every_shared_vox_file},
    };
    if (argc > 1 && strcmp(argv[1], "header_matches_libsvdag_on_every_shared_vox_file") == 0) {
        int skip = test_skip_without_shared_data(SVDAG_SHARED_DATA "/vox");
        if (skip) return skip;
    }
    return test_main(argc, argv, tests, sizeof tests / sizeof *tests);
}
