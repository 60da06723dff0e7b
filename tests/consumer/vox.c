/* svdag::vox from the install: parses a .vox made here (one 2x2x1 model,
 * default palette) and checks every voxel, then, when given, a real file
 * (e.g. ../shared/data/vox/chr_mayor.vox) and builds a DAG from it. */
#include "consumer_util.h"

#include <svdag_vox.h>

static void put_u32(uint8_t **p, uint32_t v) {
    for (int i = 0; i < 4; ++i) { *(*p)++ = (uint8_t)(v >> (8 * i)); }
}

static void put_id(uint8_t **p, const char *id) {
    memcpy(*p, id, 4);
    *p += 4;
}

/* "VOX " 150, MAIN { SIZE 2 2 1, XYZI of 3 voxels with colour indices }. */
static size_t make_vox(uint8_t *out) {
    static const uint8_t voxels[3][4] = {{0, 0, 0, 1}, {1, 0, 0, 79}, {1, 1, 0, 200}};
    uint8_t *p = out;
    put_id(&p, "VOX ");
    put_u32(&p, 150);
    put_id(&p, "MAIN");
    put_u32(&p, 0);
    put_u32(&p, (12 + 12) + (12 + 4 + sizeof voxels));
    put_id(&p, "SIZE");
    put_u32(&p, 12);
    put_u32(&p, 0);
    put_u32(&p, 2);
    put_u32(&p, 2);
    put_u32(&p, 1);
    put_id(&p, "XYZI");
    put_u32(&p, 4 + sizeof voxels);
    put_u32(&p, 0);
    put_u32(&p, 3);
    memcpy(p, voxels, sizeof voxels);
    p += sizeof voxels;
    return (size_t)(p - out);
}

static int check_made_file(void) {
    uint8_t data[128];
    size_t size = make_vox(data);
    svdag_vox_scene *scene = NULL;
    svdag_error error = {0};
    /* Options sized by this program's header (svdag_vox_options_init). */
    svdag_vox_options options;
    svdag_vox_options_init(&options);
    options.max_voxels = 16;
    svdag_result result = svdag_vox_load_memory(data, size, &options, &scene, &error);
    if (result != SVDAG_OK) { return consumer_report("svdag_vox_load_memory", result, &error); }
    int failed = scene->voxel_count != 3 || scene->has_palette_chunk;
    for (size_t i = 0; i < scene->voxel_count && !failed; ++i) {
        const uint8_t *rgba = svdag_vox_default_palette[scene->palette_index[i]];
        failed = scene->r[i] != rgba[0] || scene->g[i] != rgba[1] || scene->b[i] != rgba[2];
    }
    if (failed) {
        fprintf(stderr, "the made .vox did not read back as 3 voxels of the default palette\n");
    }
    svdag_vox_scene_destroy(scene);
    return failed;
}

/* A real file to a DAG of its voxels and colors, as `svdag build` does. */
static int check_file(const char *path) {
    svdag_vox_scene *scene = NULL;
    svdag_error error = {0};
    svdag_result result = svdag_vox_load_file(path, NULL, &scene, &error);
    if (result != SVDAG_OK) { return consumer_report(path, result, &error); }
    size_t count = scene->voxel_count;
    uint32_t *xyz = malloc(count * 3 * sizeof *xyz + 1);
    uint8_t *rgba = malloc(count * 4 + 1);
    uint8_t *rgb = malloc(count * 3 + 1);
    uint32_t depth = 1;
    for (int axis = 0; axis < 3; ++axis) {
        while ((int64_t)scene->bbox_max[axis] - scene->bbox_min[axis] >= ((int64_t)1 << depth)) {
            ++depth;
        }
    }
    int failed = !xyz || !rgba || !rgb || count == 0;
    if (!failed && svdag_vox_scene_pack(scene, xyz, rgba) != SVDAG_OK) { failed = 1; }
    for (size_t i = 0; i < count && !failed; ++i) { memcpy(&rgb[3 * i], &rgba[4 * i], 3); }
    svdag_builder_options options = {.struct_size = sizeof options};
    options.depth = depth;
    options.attribute.channel_count = 3;
    options.attribute.channel_type = SVDAG_CHANNEL_U8;
    options.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
    svdag_builder *builder = NULL;
    void *data = NULL;
    size_t size = 0;
    if (!failed) {
        result = svdag_builder_create(&options, &builder);
        if (result == SVDAG_OK) { result = svdag_builder_add_voxels(builder, 0, xyz, rgb, count); }
        if (result == SVDAG_OK) {
            result = svdag_builder_write_memory(builder, NULL, &data, &size, &error);
        }
        failed = result != SVDAG_OK && consumer_report("building the DAG", result, &error);
    }
    if (!failed) {
        printf("  %s: %zu voxels in a %u^3 grid, %zu bytes as a DAG\n", path, count, 1u << depth,
               size);
    }
    svdag_buffer_free(&options.allocator, data, size);
    svdag_builder_destroy(builder);
    free(rgb);
    free(rgba);
    free(xyz);
    svdag_vox_scene_destroy(scene);
    return failed;
}

int main(int argc, char **argv) {
    int failed = check_made_file();
    for (int i = 1; i < argc && !failed; ++i) { failed = check_file(argv[i]); }
    printf("svdag vox consumer: %s\n", failed ? "FAILED" : "ok");
    return failed;
}
