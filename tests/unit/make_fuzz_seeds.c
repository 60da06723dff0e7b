/* Writes the seed corpus of fuzz/fuzz_reader.c: small valid files that
 * between them use every section type, counter mode, attribute mode,
 * codec, channel type and the parts feature, so the fuzzer starts inside
 * every branch of the reader instead of having to discover a valid file.
 *
 *   make_fuzz_seeds fuzz/corpus/fuzz_reader
 *
 * The seeds are committed; test_malformed's fuzz_seed_corpus_files_open
 * checks that they still open after a format change. */
#include "file_patch.h"
#include "svdag.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct seed_spec {
    const char *name;
    uint32_t depth;
    svdag_counter_mode counters;
    svdag_attribute_mode attribute_mode;
    svdag_attribute_format attribute;
    svdag_codec codec;
    size_t voxels;
    int two_parts, metadata;
    svdag_geometry_form geometry;
} seed_spec;

static const seed_spec seeds[] = {
    {"rgb_per_node_metadata.svdag",
     5,
     SVDAG_COUNTERS_PER_NODE,
     SVDAG_ATTRIBUTES_LEAF,
     {3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB},
     SVDAG_CODEC_NONE,
     60,
     0,
     1,
     SVDAG_GEOMETRY_DAG},
    {"rgb_per_node_zstd.svdag",
     5,
     SVDAG_COUNTERS_PER_NODE,
     SVDAG_ATTRIBUTES_LEAF,
     {3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB},
     SVDAG_CODEC_ZSTD,
     120,
     0,
     0,
     SVDAG_GEOMETRY_DAG},
    {"per_pointer_lod.svdag",
     5,
     SVDAG_COUNTERS_PER_POINTER,
     SVDAG_ATTRIBUTES_LOD,
     {3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_LINEAR},
     SVDAG_CODEC_NONE,
     60,
     0,
     0,
     SVDAG_GEOMETRY_DAG},
    {"two_parts.svdag",
     5,
     SVDAG_COUNTERS_PER_NODE,
     SVDAG_ATTRIBUTES_LEAF,
     {1, SVDAG_CHANNEL_U16, SVDAG_SEMANTIC_SCALAR},
     SVDAG_CODEC_NONE,
     60,
     1,
     0,
     SVDAG_GEOMETRY_DAG},
    {"no_counters.svdag",
     4,
     SVDAG_COUNTERS_NONE,
     SVDAG_ATTRIBUTES_LEAF,
     {0, 0, 0},
     SVDAG_CODEC_NONE,
     40,
     0,
     0,
     SVDAG_GEOMETRY_DAG},
    {"normals_f32_lod_zstd.svdag",
     4,
     SVDAG_COUNTERS_PER_NODE,
     SVDAG_ATTRIBUTES_LOD,
     {3, SVDAG_CHANNEL_F32, SVDAG_SEMANTIC_NORMAL},
     SVDAG_CODEC_ZSTD,
     40,
     0,
     1,
     SVDAG_GEOMETRY_DAG},
    {"single_voxel_depth_2.svdag",
     2,
     SVDAG_COUNTERS_PER_NODE,
     SVDAG_ATTRIBUTES_LEAF,
     {4, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB},
     SVDAG_CODEC_NONE,
     1,
     0,
     0,
     SVDAG_GEOMETRY_DAG},
    {"coded_geometry_rgb.svdag",
     5,
     SVDAG_COUNTERS_PER_NODE,
     SVDAG_ATTRIBUTES_LEAF,
     {3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB},
     SVDAG_CODEC_NONE,
     120,
     0,
     0,
     SVDAG_GEOMETRY_TRANSPORT},
    {"coded_geometry_two_parts_lod.svdag",
     6,
     SVDAG_COUNTERS_PER_POINTER,
     SVDAG_ATTRIBUTES_LOD,
     {0, 0, 0},
     SVDAG_CODEC_NONE,
     150,
     1,
     0,
     SVDAG_GEOMETRY_TRANSPORT},
};

static int write_file(const char *dir, const char *name, const void *data, size_t size) {
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(data, 1, size, f) != size || fclose(f) != 0) {
        fprintf(stderr, "cannot write %s\n", path);
        return 1;
    }
    printf("%s %zu bytes\n", path, size);
    return 0;
}

static int make_seed(const char *dir, const seed_spec *s) {
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = s->depth;
    o.counters = s->counters;
    o.attribute_mode = s->attribute_mode;
    o.attribute = s->attribute;
    svdag_builder *b = NULL;
    if (svdag_builder_create(&o, &b) != SVDAG_OK) return 1;
    uint32_t part[2] = {0, 0};
    if (s->two_parts) {
        svdag_builder_add_part(b, s->depth, &part[0]);
        svdag_builder_add_part(b, s->depth - 2, &part[1]);
    }
    uint64_t state = 12345;
    uint8_t element[64] = {0};
    svdag_result res = SVDAG_OK;
    for (size_t i = 0; i < s->voxels && !res; i++) {
        uint32_t p = s->two_parts ? (uint32_t)(i & 1) : 0;
        uint32_t size = 1u << (s->two_parts && p ? s->depth - 2 : s->depth);
        uint32_t xyz[3];
        for (int a = 0; a < 3; a++) {
            state = state * 6364136223846793005ull + 1442695040888963407ull;
            /* A small blob: shared subtrees and multi-child nodes. */
            xyz[a] = (uint32_t)(state >> 33) % (size < 6 ? size : 6);
            element[a * 4] = (uint8_t)(state >> 40);
        }
        res = svdag_builder_add_voxels(b, part[p], xyz, s->attribute.channel_count ? element : NULL,
                                       1);
    }
    if (!res && s->metadata) {
        res = svdag_builder_set_metadata(b, "svdag.generator", "make_fuzz_seeds");
        if (!res) res = svdag_builder_set_metadata(b, "svdag.grid_name", "d\xC3\xA9j\xC3\xA0 vu");
    }
    svdag_write_options w = {.struct_size = sizeof w};
    w.codec = s->codec;
    w.geometry = s->geometry;
    void *data = NULL;
    size_t size = 0;
    if (!res) res = svdag_builder_write_memory(b, &w, &data, &size, NULL);
    int failed = res != SVDAG_OK;
    if (!failed)
        failed = write_file(dir, s->name, data, size);
    else
        fprintf(stderr, "%s: %s\n", s->name, svdag_result_string(res));
    svdag_buffer_free(NULL, data, size);
    svdag_builder_destroy(b);
    return failed;
}

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: %s <output folder>\n", argv[0]);
        return 1;
    }
    int failed = 0;
    for (size_t i = 0; i < sizeof seeds / sizeof seeds[0]; i++)
        failed |= make_seed(argv[1], &seeds[i]);
    /* Real counter overflow tables, which only a hand-made file has. */
    for (int pointer = 0; pointer < 2; pointer++) {
        size_t size = 0;
        uint8_t *cube = patch_solid_cube(12, pointer, &size);
        failed |= write_file(argv[1],
                             pointer ? "solid_cube_overflow_per_pointer.svdag"
                                     : "solid_cube_overflow_per_node.svdag",
                             cube, size);
        free(cube);
    }
    return failed;
}
