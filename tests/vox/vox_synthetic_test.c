/* .vox importer on files built in memory, with expectations worked out by
 * hand in the comments. */
#include "svdag_vox.h"
#include "svdag_testing.h"
#include "testing_vox.h"

#include <stdlib.h>
#include <string.h>

static svdag_error err_error;
static char *const err = err_error.message;

static svdag_vox_scene *load(const vt_buf *buf, const svdag_vox_options *opts,
                             svdag_result expected) {
    svdag_vox_scene *scene = NULL;
    svdag_result r = svdag_vox_load_memory(buf->data, buf->size, opts, &scene, &err_error);
    if (r != expected) {
        fprintf(stderr, "  load returned %d (%s: %s), expected %d\n", (int)r,
                svdag_result_string(r), err, (int)expected);
        test_failures++;
    }
    if (r != SVDAG_OK) CHECK(scene == NULL && err[0] != '\0');
    return scene;
}

/* Index of the voxel at (x, y, z), or -1. */
static long find_voxel(const svdag_vox_scene *s, int32_t x, int32_t y, int32_t z) {
    for (size_t k = 0; k < s->voxel_count; k++)
        if (s->x[k] == x && s->y[k] == y && s->z[k] == z) return (long)k;
    return -1;
}

static void check_voxel(const svdag_vox_scene *s, int32_t x, int32_t y, int32_t z,
                        int palette_index, int line) {
    long k = find_voxel(s, x, y, z);
    if (k < 0) {
        fprintf(stderr, "line %d: no voxel at %d %d %d\n", line, (int)x, (int)y, (int)z);
        test_failures++;
        return;
    }
    if (s->palette_index[k] != palette_index) {
        fprintf(stderr, "line %d: voxel %d %d %d has index %d, expected %d\n", line, (int)x, (int)y,
                (int)z, s->palette_index[k], palette_index);
        test_failures++;
    }
    const uint8_t *rgba = s->palette[s->palette_index[k]];
    CHECK(s->r[k] == rgba[0] && s->g[k] == rgba[1] && s->b[k] == rgba[2] && s->a[k] == rgba[3]);
}
#define CHECK_VOXEL(s, x, y, z, index) check_voxel(s, x, y, z, index, __LINE__)

static void check_bbox(const svdag_vox_scene *s, int32_t x0, int32_t y0, int32_t z0, int32_t x1,
                       int32_t y1, int32_t z1) {
    CHECK_EQ_I64(s->bbox_min[0], x0);
    CHECK_EQ_I64(s->bbox_min[1], y0);
    CHECK_EQ_I64(s->bbox_min[2], z0);
    CHECK_EQ_I64(s->bbox_max[0], x1);
    CHECK_EQ_I64(s->bbox_max[1], y1);
    CHECK_EQ_I64(s->bbox_max[2], z1);
}

static int contains(const char *text, const char *part) {
    if (!strstr(text, part)) {
        fprintf(stderr, "  message \"%s\" lacks \"%s\"\n", text, part);
        return 0;
    }
    return 1;
}

/* ------------------------------------------------------------------ */

static void default_palette_follows_its_structure(void) {
    uint8_t expected[256][4];
    vt_default_palette_by_rule(expected);
    CHECK(memcmp(expected, svdag_vox_default_palette, sizeof(expected)) == 0);
    /* A few entries known by heart. */
    static const uint8_t white[4] = {255, 255, 255, 255}, empty[4] = {0, 0, 0, 0};
    static const uint8_t e8[4] = {0xff, 0xcc, 0xcc, 0xff}, e216[4] = {0xee, 0, 0, 0xff};
    static const uint8_t e255[4] = {0x11, 0x11, 0x11, 0xff};
    CHECK(memcmp(svdag_vox_default_palette[0], empty, 4) == 0);
    CHECK(memcmp(svdag_vox_default_palette[1], white, 4) == 0);
    CHECK(memcmp(svdag_vox_default_palette[8], e8, 4) == 0);
    CHECK(memcmp(svdag_vox_default_palette[216], e216, 4) == 0);
    CHECK(memcmp(svdag_vox_default_palette[255], e255, 4) == 0);
}

static void model_without_rgba_uses_default_palette(void) {
    vt_buf buf = {0};
    vt_begin_main(&buf, 150);
    static const uint8_t voxels[] = {
        0, 0, 0, 1,   /* white */
        2, 1, 0, 8,   /* ff cc cc */
        1, 0, 0, 216, /* ee 00 00 */
        1, 1, 0, 255, /* 11 11 11 */
        2, 0, 0, 0,   /* index 0: empty, dropped */
    };
    vt_put_model(&buf, 3, 2, 1, voxels, 5);
    vt_end_main(&buf);

    svdag_vox_scene *s = load(&buf, NULL, SVDAG_OK);
    if (s) {
        CHECK_EQ_I64(s->voxel_count, 4);
        CHECK_EQ_I64(s->model_count, 1);
        CHECK_EQ_I64(s->instance_count, 1);
        CHECK_EQ_I64(s->has_palette_chunk, 0);
        CHECK_EQ_I64(s->version, 150);
        /* No scene graph: raw model coordinates. */
        CHECK_VOXEL(s, 0, 0, 0, 1);
        CHECK_VOXEL(s, 2, 1, 0, 8);
        CHECK_VOXEL(s, 1, 0, 0, 216);
        CHECK_VOXEL(s, 1, 1, 0, 255);
        CHECK(find_voxel(s, 2, 0, 0) < 0);
        long k = find_voxel(s, 2, 1, 0);
        if (k >= 0) CHECK(s->r[k] == 0xff && s->g[k] == 0xcc && s->b[k] == 0xcc && s->a[k] == 0xff);
        k = find_voxel(s, 1, 0, 0);
        if (k >= 0) CHECK(s->r[k] == 0xee && s->g[k] == 0 && s->b[k] == 0);
        check_bbox(s, 0, 0, 0, 2, 1, 0);
    }
    svdag_vox_scene_destroy(s);
    vt_buf_free(&buf);
}

static void rgba_entry_before_the_index_gives_the_colour(void) {
    uint8_t entries[256][4];
    for (int k = 0; k < 256; k++) {
        entries[k][0] = (uint8_t)k;
        entries[k][1] = (uint8_t)(255 - k);
        entries[k][2] = (uint8_t)(k ^ 0x55);
        entries[k][3] = 200;
    }
    vt_buf buf = {0};
    vt_begin_main(&buf, 150);
    static const uint8_t voxels[] = {0, 0, 0, 1, 1, 0, 0, 255, 2, 0, 0, 100};
    vt_put_model(&buf, 3, 1, 1, voxels, 3);
    vt_put_rgba(&buf, (const uint8_t(*)[4])entries);
    vt_end_main(&buf);

    svdag_vox_scene *s = load(&buf, NULL, SVDAG_OK);
    if (s) {
        CHECK_EQ_I64(s->has_palette_chunk, 1);
        long k = find_voxel(s, 0, 0, 0); /* index 1 -> entry 0 */
        CHECK(k >= 0 && s->r[k] == 0 && s->g[k] == 255 && s->b[k] == 0x55 && s->a[k] == 200);
        k = find_voxel(s, 1, 0, 0); /* index 255 -> entry 254 */
        CHECK(k >= 0 && s->r[k] == 254 && s->g[k] == 1 && s->b[k] == (254 ^ 0x55));
        k = find_voxel(s, 2, 0, 0); /* index 100 -> entry 99 */
        CHECK(k >= 0 && s->r[k] == 99 && s->palette_index[k] == 100);
        static const uint8_t empty[4] = {0, 0, 0, 0};
        CHECK(memcmp(s->palette[0], empty, 4) == 0);
        for (int i = 1; i < 256; i++) CHECK(memcmp(s->palette[i], entries[i - 1], 4) == 0);
    }
    svdag_vox_scene_destroy(s);
    vt_buf_free(&buf);
}

/* Model 0 is 3x3x1 (pivot 1 1 0), model 1 is 4x2x2 (pivot 2 1 1). */
static void put_two_models(vt_buf *buf) {
    static const uint8_t m0[] = {0, 0, 0, 10, 2, 0, 0, 11, 0, 2, 0, 12};
    static const uint8_t m1[] = {0, 0, 0, 20, 3, 1, 1, 21, 1, 0, 1, 22};
    vt_put_model(buf, 3, 3, 1, m0, 3);
    vt_put_model(buf, 4, 2, 2, m1, 3);
}

static void two_model_scene_applies_rotation_and_translation(void) {
    /* T0 -> G1 -> { T2 (t 10 20 30) -> S3 (model 0),
     *               T4 (_r 17, t -5 0 7) -> S5 (model 1) }
     * _r 17: row 0 uses column 1 negated, row 1 column 0, row 2 column 2:
     * world = (-y, x, z), a quarter turn about z. */
    vt_buf buf = {0};
    vt_begin_main(&buf, 150);
    put_two_models(&buf);
    vt_put_transform(&buf, 0, 1, -1, NULL, NULL, 0);
    static const int32_t children[] = {2, 4};
    vt_put_group(&buf, 1, children, 2);
    vt_put_transform(&buf, 2, 3, 0, NULL, "10 20 30", 0);
    vt_put_shape(&buf, 3, 0);
    vt_put_transform(&buf, 4, 5, 0, "17", "-5 0 7", 0);
    vt_put_shape(&buf, 5, 1);
    vt_put_layer(&buf, 0, 0);
    vt_end_main(&buf);

    svdag_vox_scene *s = load(&buf, NULL, SVDAG_OK);
    if (s) {
        CHECK_EQ_I64(s->model_count, 2);
        CHECK_EQ_I64(s->instance_count, 2);
        CHECK_EQ_I64(s->voxel_count, 6);
        /* Unrotated: v - pivot + t with pivot (1,1,0). */
        CHECK_VOXEL(s, 9, 19, 30, 10);  /* (0,0,0) */
        CHECK_VOXEL(s, 11, 19, 30, 11); /* (2,0,0) */
        CHECK_VOXEL(s, 9, 21, 30, 12);  /* (0,2,0) */
        /* Rotated, pivot (2,1,1). x = negated local y: pivot_y - y - 1 + t_x
         * = -y - 5; y = local x - 2 + 0; z = local z - 1 + 7. */
        CHECK_VOXEL(s, -5, -2, 6, 20); /* (0,0,0) */
        CHECK_VOXEL(s, -6, 1, 7, 21);  /* (3,1,1) */
        CHECK_VOXEL(s, -5, -1, 7, 22); /* (1,0,1) */
        check_bbox(s, -6, -2, 6, 11, 21, 30);
    }
    svdag_vox_scene_destroy(s);
    vt_buf_free(&buf);
}

static void nested_group_transforms_compose(void) {
    /* T0 -> G1 -> T2 (_r 52, t 100 0 0) -> G3 -> T4 (t 1 2 3) -> S5 (model 0)
     * _r 52 = 4 + 16 + 32: rows (-x, -y, z), a half turn about z.
     * Composed: R = half turn, t = R (1,2,3) + (100,0,0) = (99,-2,3).
     * Model 0 is 2x1x1 (pivot 1 0 0) with voxels at x = 0 and x = 1.
     * x: negated: 1 - x - 1 + 99 = 99 - x; y: negated: 0 - 0 - 1 - 2 = -3;
     * z: 0 - 0 + 3 = 3. */
    vt_buf buf = {0};
    vt_begin_main(&buf, 150);
    static const uint8_t m0[] = {0, 0, 0, 1, 1, 0, 0, 2};
    vt_put_model(&buf, 2, 1, 1, m0, 2);
    vt_put_transform(&buf, 0, 1, -1, NULL, NULL, 0);
    static const int32_t g1[] = {2};
    vt_put_group(&buf, 1, g1, 1);
    vt_put_transform(&buf, 2, 3, -1, "52", "100 0 0", 0);
    static const int32_t g3[] = {4};
    vt_put_group(&buf, 3, g3, 1);
    vt_put_transform(&buf, 4, 5, 0, NULL, "1 2 3", 0);
    vt_put_shape(&buf, 5, 0);
    vt_end_main(&buf);

    svdag_vox_scene *s = load(&buf, NULL, SVDAG_OK);
    if (s) {
        CHECK_EQ_I64(s->voxel_count, 2);
        CHECK_VOXEL(s, 99, -3, 3, 1);
        CHECK_VOXEL(s, 98, -3, 3, 2);
    }
    svdag_vox_scene_destroy(s);
    vt_buf_free(&buf);
}

static void mirror_rotation_flips_one_axis(void) {
    /* _r 68 = 4 + 64: identity rows with row 2 negated (a mirror in z).
     * Model 1x1x3 (pivot 0 0 1), voxels at z = 0, 1, 2, t = 0 0 0:
     * z' = 1 - z - 1 = -z. */
    vt_buf buf = {0};
    vt_begin_main(&buf, 200);
    static const uint8_t m0[] = {0, 0, 0, 1, 0, 0, 1, 2, 0, 0, 2, 3};
    vt_put_model(&buf, 1, 1, 3, m0, 3);
    vt_put_transform(&buf, 0, 1, -1, NULL, NULL, 0);
    static const int32_t g1[] = {2};
    vt_put_group(&buf, 1, g1, 1);
    vt_put_transform(&buf, 2, 3, 0, "68", NULL, 0);
    vt_put_shape(&buf, 3, 0);
    vt_end_main(&buf);

    svdag_vox_scene *s = load(&buf, NULL, SVDAG_OK);
    if (s) {
        CHECK_EQ_I64(s->version, 200);
        CHECK_VOXEL(s, 0, 0, 0, 1);
        CHECK_VOXEL(s, 0, 0, -1, 2);
        CHECK_VOXEL(s, 0, 0, -2, 3);
    }
    svdag_vox_scene_destroy(s);
    vt_buf_free(&buf);
}

static void put_hidden_scene(vt_buf *buf) {
    /* T0 -> G1 -> { T2 hidden (x 0), T3 on hidden layer 1 (x 10),
     *               T4 on visible layer 0 (x 20) }, each -> S5 (model 0, 1^3) */
    vt_begin_main(buf, 150);
    static const uint8_t m0[] = {0, 0, 0, 7};
    vt_put_model(buf, 1, 1, 1, m0, 1);
    vt_put_transform(buf, 0, 1, -1, NULL, NULL, 0);
    static const int32_t g1[] = {2, 3, 4};
    vt_put_group(buf, 1, g1, 3);
    vt_put_transform(buf, 2, 5, 0, NULL, "0 0 0", 1);
    vt_put_transform(buf, 3, 5, 1, NULL, "10 0 0", 0);
    vt_put_transform(buf, 4, 5, 0, NULL, "20 0 0", 0);
    vt_put_shape(buf, 5, 0);
    vt_put_layer(buf, 0, 0);
    vt_put_layer(buf, 1, 1);
    vt_end_main(buf);
}

static void hidden_nodes_and_layers_are_skipped_by_default(void) {
    vt_buf buf = {0};
    put_hidden_scene(&buf);
    svdag_vox_scene *s = load(&buf, NULL, SVDAG_OK);
    if (s) {
        CHECK_EQ_I64(s->instance_count, 1);
        CHECK_EQ_I64(s->voxel_count, 1);
        CHECK_VOXEL(s, 20, 0, 0, 7);
    }
    svdag_vox_scene_destroy(s);

    svdag_vox_options opts;
    svdag_vox_options_init(&opts);
    opts.include_hidden = 1;
    s = load(&buf, &opts, SVDAG_OK);
    if (s) {
        CHECK_EQ_I64(s->instance_count, 3);
        CHECK_VOXEL(s, 0, 0, 0, 7);
        CHECK_VOXEL(s, 10, 0, 0, 7);
        CHECK_VOXEL(s, 20, 0, 0, 7);
    }
    svdag_vox_scene_destroy(s);
    vt_buf_free(&buf);
}

static void later_instance_wins_an_overlap(void) {
    /* Two 1^3 models with indices 5 and 9 placed at the same spot; model 2
     * holds the same coordinate twice (3 then 4). */
    vt_buf buf = {0};
    vt_begin_main(&buf, 150);
    static const uint8_t m0[] = {0, 0, 0, 5};
    static const uint8_t m1[] = {0, 0, 0, 9};
    static const uint8_t m2[] = {0, 0, 0, 3, 0, 0, 0, 4};
    vt_put_model(&buf, 1, 1, 1, m0, 1);
    vt_put_model(&buf, 1, 1, 1, m1, 1);
    vt_put_model(&buf, 1, 1, 1, m2, 2);
    vt_put_transform(&buf, 0, 1, -1, NULL, NULL, 0);
    static const int32_t g1[] = {2, 3, 6};
    vt_put_group(&buf, 1, g1, 3);
    vt_put_transform(&buf, 2, 4, 0, NULL, "1 1 1", 0);
    vt_put_transform(&buf, 3, 5, 0, NULL, "1 1 1", 0);
    vt_put_shape(&buf, 4, 0);
    vt_put_shape(&buf, 5, 1);
    vt_put_transform(&buf, 6, 7, 0, NULL, "50 0 0", 0);
    vt_put_shape(&buf, 7, 2);
    vt_end_main(&buf);

    svdag_vox_scene *s = load(&buf, NULL, SVDAG_OK);
    if (s) {
        CHECK_EQ_I64(s->voxel_count, 2);
        CHECK_EQ_I64(s->placed_voxel_count, 4);
        CHECK_VOXEL(s, 1, 1, 1, 9);
        CHECK_VOXEL(s, 50, 0, 0, 4);
    }
    svdag_vox_scene_destroy(s);
    vt_buf_free(&buf);
}

static void models_without_scene_graph_sit_at_the_origin(void) {
    vt_buf buf = {0};
    vt_begin_main(&buf, 150);
    size_t pack = vt_begin_chunk(&buf, "PACK");
    vt_put_u32(&buf, 2);
    vt_end_chunk(&buf, pack);
    static const uint8_t m0[] = {0, 0, 0, 1, 1, 0, 0, 2};
    static const uint8_t m1[] = {1, 0, 0, 7, 0, 1, 0, 8};
    vt_put_model(&buf, 3, 1, 1, m0, 2);
    vt_put_model(&buf, 2, 2, 1, m1, 2);
    vt_end_main(&buf);

    svdag_vox_scene *s = load(&buf, NULL, SVDAG_OK);
    if (s) {
        CHECK_EQ_I64(s->model_count, 2);
        CHECK_EQ_I64(s->instance_count, 2);
        CHECK_EQ_I64(s->voxel_count, 3);
        CHECK_VOXEL(s, 0, 0, 0, 1);
        CHECK_VOXEL(s, 1, 0, 0, 7); /* model 1 comes later in the file */
        CHECK_VOXEL(s, 0, 1, 0, 8);
    }
    svdag_vox_scene_destroy(s);
    vt_buf_free(&buf);
}

static void unknown_and_metadata_chunks_are_skipped(void) {
    vt_buf buf = {0};
    vt_begin_main(&buf, 150);
    size_t c = vt_begin_chunk(&buf, "ZZZZ");
    vt_put_bytes(&buf, "\xff\xff\xff\xff garbage", 12);
    vt_end_chunk(&buf, c);
    static const uint8_t m0[] = {0, 0, 0, 1};
    vt_put_model(&buf, 1, 1, 1, m0, 1);
    c = vt_begin_chunk(&buf, "MATL");
    vt_put_i32(&buf, 1);
    const char *matl[] = {"_type", "_metal", "_rough", "0.5"};
    vt_put_dict(&buf, matl, 2);
    vt_end_chunk(&buf, c);
    c = vt_begin_chunk(&buf, "rOBJ");
    const char *robj[] = {"_type", "_inf"};
    vt_put_dict(&buf, robj, 1);
    vt_end_chunk(&buf, c);
    c = vt_begin_chunk(&buf, "rCAM");
    vt_put_i32(&buf, 0);
    const char *rcam[] = {"_mode", "pers"};
    vt_put_dict(&buf, rcam, 1);
    vt_end_chunk(&buf, c);
    c = vt_begin_chunk(&buf, "NOTE");
    vt_put_i32(&buf, 2);
    vt_put_string(&buf, "row one");
    vt_put_string(&buf, "");
    vt_end_chunk(&buf, c);
    c = vt_begin_chunk(&buf, "IMAP");
    for (int i = 0; i < 256; i++) {
        uint8_t v = (uint8_t)(255 - i);
        vt_put_bytes(&buf, &v, 1);
    }
    vt_end_chunk(&buf, c);
    /* A chunk with children: they are skipped with it. */
    c = vt_begin_chunk(&buf, "YYYY");
    vt_end_chunk(&buf, c);
    size_t child = vt_begin_chunk(&buf, "SIZE");
    vt_put_u32(&buf, 0); /* invalid if it were parsed */
    vt_end_chunk(&buf, child);
    uint32_t children_size = (uint32_t)(buf.size - c - 12);
    uint8_t le[4] = {(uint8_t)children_size, (uint8_t)(children_size >> 8), 0, 0};
    memcpy(buf.data + c + 8, le, 4);
    vt_end_main(&buf);

    svdag_vox_scene *s = load(&buf, NULL, SVDAG_OK);
    if (s) {
        CHECK_EQ_I64(s->voxel_count, 1);
        CHECK_VOXEL(s, 0, 0, 0, 1); /* IMAP does not change colour index 1 */
        long k = find_voxel(s, 0, 0, 0);
        CHECK(k >= 0 && s->r[k] == 255 && s->g[k] == 255 && s->b[k] == 255);
    }
    svdag_vox_scene_destroy(s);
    vt_buf_free(&buf);
}

static void empty_scene_has_an_empty_bbox(void) {
    vt_buf buf = {0};
    vt_begin_main(&buf, 150);
    static const uint8_t m0[] = {0, 0, 0, 0};
    vt_put_model(&buf, 1, 1, 1, m0, 1);
    vt_end_main(&buf);
    svdag_vox_scene *s = load(&buf, NULL, SVDAG_OK);
    if (s) {
        CHECK_EQ_I64(s->voxel_count, 0);
        CHECK(s->x == NULL && s->r == NULL && s->palette_index == NULL);
        check_bbox(s, 0, 0, 0, -1, -1, -1);
        uint32_t xyz[3];
        CHECK_EQ_I64(svdag_vox_scene_pack(s, xyz, NULL), SVDAG_OK);
    }
    svdag_vox_scene_destroy(s);
    vt_buf_free(&buf);
}

static void pack_shifts_by_the_bbox_minimum(void) {
    vt_buf buf = {0};
    vt_begin_main(&buf, 150);
    put_two_models(&buf);
    vt_put_transform(&buf, 0, 1, -1, NULL, NULL, 0);
    static const int32_t children[] = {2, 4};
    vt_put_group(&buf, 1, children, 2);
    vt_put_transform(&buf, 2, 3, 0, NULL, "10 20 30", 0);
    vt_put_shape(&buf, 3, 0);
    vt_put_transform(&buf, 4, 5, 0, "17", "-5 0 7", 0);
    vt_put_shape(&buf, 5, 1);
    vt_end_main(&buf);
    svdag_vox_scene *s = load(&buf, NULL, SVDAG_OK);
    if (s) {
        uint32_t *xyz = malloc(s->voxel_count * 3 * sizeof(uint32_t));
        uint8_t *rgba = malloc(s->voxel_count * 4);
        CHECK_EQ_I64(svdag_vox_scene_pack(s, xyz, rgba), SVDAG_OK);
        for (size_t k = 0; k < s->voxel_count; k++) {
            /* bbox min is (-6,-2,6) (see the rotation test) */
            CHECK_EQ_I64(xyz[3 * k + 0], s->x[k] + 6);
            CHECK_EQ_I64(xyz[3 * k + 1], s->y[k] + 2);
            CHECK_EQ_I64(xyz[3 * k + 2], s->z[k] - 6);
            CHECK(rgba[4 * k] == s->r[k] && rgba[4 * k + 1] == s->g[k] &&
                  rgba[4 * k + 2] == s->b[k] && rgba[4 * k + 3] == s->a[k]);
        }
        CHECK_EQ_I64(svdag_vox_scene_pack(s, NULL, rgba), SVDAG_ERR_INVALID_ARGUMENT);
        free(xyz);
        free(rgba);
    }
    svdag_vox_scene_destroy(s);
    vt_buf_free(&buf);
}

/* ---- rejected input ---- */

static void expect_error(const vt_buf *buf, const svdag_vox_options *opts, svdag_result expected,
                         const char *message_part, int line) {
    int before = test_failures;
    svdag_vox_scene *s = load(buf, opts, expected);
    svdag_vox_scene_destroy(s);
    if (message_part && !contains(err, message_part)) test_failures++;
    if (test_failures != before) fprintf(stderr, "  (expect_error at line %d)\n", line);
}
#define EXPECT_ERROR(buf, opts, result, part) expect_error(buf, opts, result, part, __LINE__)

static void header_errors_are_reported(void) {
    vt_buf buf = {0};
    vt_put_bytes(&buf, "VOXX", 4);
    vt_put_u32(&buf, 150);
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "magic");
    vt_buf_free(&buf);

    vt_begin_main(&buf, 151);
    vt_end_main(&buf);
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_UNSUPPORTED_VERSION, "151");
    vt_buf_free(&buf);

    vt_put_bytes(&buf, "VOX ", 4);
    vt_put_u32(&buf, 150);
    size_t c = vt_begin_chunk(&buf, "SIZE");
    vt_end_chunk(&buf, c);
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "MAIN");
    vt_buf_free(&buf);

    svdag_vox_scene *s = (svdag_vox_scene *)&buf; /* must be overwritten */
    CHECK_EQ_I64(svdag_vox_load_memory(NULL, 10, NULL, &s, &err_error), SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(s == NULL);
    CHECK_EQ_I64(svdag_vox_load_memory("VOX ", 4, NULL, NULL, NULL), SVDAG_ERR_INVALID_ARGUMENT);
    CHECK_EQ_I64(svdag_vox_load_memory(NULL, 0, NULL, &s, NULL), SVDAG_ERR_TRUNCATED);
}

static void every_truncation_is_rejected(void) {
    vt_buf buf = {0};
    vt_begin_main(&buf, 150);
    put_two_models(&buf);
    vt_put_transform(&buf, 0, 1, -1, NULL, NULL, 0);
    static const int32_t children[] = {2, 4};
    vt_put_group(&buf, 1, children, 2);
    vt_put_transform(&buf, 2, 3, 0, NULL, "10 20 30", 0);
    vt_put_shape(&buf, 3, 0);
    vt_put_transform(&buf, 4, 5, 0, "17", "-5 0 7", 0);
    vt_put_shape(&buf, 5, 1);
    vt_end_main(&buf);
    for (size_t n = 0; n < buf.size; n++) {
        svdag_vox_scene *s = NULL;
        svdag_result r = svdag_vox_load_memory(buf.data, n, NULL, &s, &err_error);
        if (r != SVDAG_ERR_TRUNCATED) {
            fprintf(stderr, "  prefix of %zu bytes: %d (%s)\n", n, (int)r, err);
            test_failures++;
        }
        svdag_vox_scene_destroy(s);
    }
    vt_buf_free(&buf);
}

static void chunk_errors_name_the_chunk_and_offset(void) {
    vt_buf buf = {0};

    /* XYZI claims more voxels than it holds. SIZE is at 20, XYZI at 44. */
    vt_begin_main(&buf, 150);
    size_t c = vt_begin_chunk(&buf, "SIZE");
    vt_put_i32(&buf, 2);
    vt_put_i32(&buf, 2);
    vt_put_i32(&buf, 2);
    vt_end_chunk(&buf, c);
    c = vt_begin_chunk(&buf, "XYZI");
    vt_put_u32(&buf, 1000);
    vt_put_bytes(&buf, "\0\0\0\1", 4);
    vt_end_chunk(&buf, c);
    vt_end_main(&buf);
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "XYZI chunk at offset 44");
    vt_buf_free(&buf);

    /* A voxel outside its model size. */
    vt_begin_main(&buf, 150);
    static const uint8_t outside[] = {0, 0, 0, 1, 0, 3, 0, 1};
    vt_put_model(&buf, 2, 3, 1, outside, 2);
    vt_end_main(&buf);
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "outside the model size");
    vt_buf_free(&buf);

    /* XYZI without SIZE. */
    vt_begin_main(&buf, 150);
    c = vt_begin_chunk(&buf, "XYZI");
    vt_put_u32(&buf, 0);
    vt_end_chunk(&buf, c);
    vt_end_main(&buf);
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "no SIZE chunk");
    vt_buf_free(&buf);

    /* SIZE without XYZI, and a zero size. */
    vt_begin_main(&buf, 150);
    c = vt_begin_chunk(&buf, "SIZE");
    vt_put_i32(&buf, 2);
    vt_put_i32(&buf, 2);
    vt_put_i32(&buf, 2);
    vt_end_chunk(&buf, c);
    vt_end_main(&buf);
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "SIZE chunk at offset 20");
    vt_buf_free(&buf);
    vt_begin_main(&buf, 150);
    vt_put_model(&buf, 2, 0, 2, NULL, 0);
    vt_end_main(&buf);
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "not positive");
    vt_buf_free(&buf);

    /* RGBA too short. */
    vt_begin_main(&buf, 150);
    c = vt_begin_chunk(&buf, "RGBA");
    vt_put_bytes(&buf, "\1\2\3\4", 4);
    vt_end_chunk(&buf, c);
    vt_end_main(&buf);
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "RGBA chunk at offset 20");
    vt_buf_free(&buf);

    /* A child chunk larger than what MAIN declares, though the bytes exist:
     * an inconsistent size rather than a truncation. */
    vt_begin_main(&buf, 150);
    static const uint8_t one[] = {0, 0, 0, 1};
    vt_put_model(&buf, 1, 1, 1, one, 1);
    vt_end_main(&buf);
    vt_put_bytes(&buf, "trailing bytes after MAIN", 25);
    buf.data[24] = 40; /* SIZE content 12 -> 40: runs into XYZI, past MAIN */
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "SIZE chunk at offset 20");
    vt_buf_free(&buf);

    /* A dictionary with an absurd entry count. */
    vt_begin_main(&buf, 150);
    c = vt_begin_chunk(&buf, "rOBJ");
    vt_put_i32(&buf, 0x7fffffff);
    vt_end_chunk(&buf, c);
    vt_end_main(&buf);
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "rOBJ chunk at offset 20");
    vt_buf_free(&buf);

    /* A string longer than its chunk. */
    vt_begin_main(&buf, 150);
    c = vt_begin_chunk(&buf, "NOTE");
    vt_put_i32(&buf, 1);
    vt_put_i32(&buf, 100);
    vt_put_bytes(&buf, "abc", 3);
    vt_end_chunk(&buf, c);
    vt_end_main(&buf);
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "NOTE chunk at offset 20");
    vt_buf_free(&buf);
}

/* One model, then a graph built by the caller, then MAIN closed. */
static void begin_graph(vt_buf *buf) {
    static const uint8_t one[] = {0, 0, 0, 1};
    vt_begin_main(buf, 150);
    vt_put_model(buf, 1, 1, 1, one, 1);
}

static void scene_graph_errors_are_reported(void) {
    vt_buf buf = {0};
    static const int32_t to2[] = {2};

    /* nSHP using a model that does not exist. */
    begin_graph(&buf);
    vt_put_transform(&buf, 0, 1, -1, NULL, NULL, 0);
    vt_put_shape(&buf, 1, 3);
    vt_end_main(&buf);
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "uses model 3");
    vt_buf_free(&buf);

    /* A child node that does not exist. */
    begin_graph(&buf);
    vt_put_transform(&buf, 0, 9, -1, NULL, NULL, 0);
    vt_end_main(&buf);
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "node 9");
    vt_buf_free(&buf);

    /* A cycle: T0 -> G1 -> T2 -> G1. */
    begin_graph(&buf);
    vt_put_transform(&buf, 0, 1, -1, NULL, NULL, 0);
    vt_put_group(&buf, 1, to2, 1);
    vt_put_transform(&buf, 2, 1, -1, NULL, NULL, 0);
    vt_end_main(&buf);
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "cycle");
    vt_buf_free(&buf);

    /* No node 0. */
    begin_graph(&buf);
    vt_put_transform(&buf, 1, 2, -1, NULL, NULL, 0);
    vt_put_shape(&buf, 2, 0);
    vt_end_main(&buf);
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "root");
    vt_buf_free(&buf);

    /* Two nodes with id 1. */
    begin_graph(&buf);
    vt_put_transform(&buf, 0, 1, -1, NULL, NULL, 0);
    vt_put_shape(&buf, 1, 0);
    vt_put_shape(&buf, 1, 0);
    vt_end_main(&buf);
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "already used");
    vt_buf_free(&buf);

    /* Invalid rotations: row 0 column 3, and rows 0 and 1 sharing column 1. */
    static const char *const bad_rotations[] = {"3", "5", "x", "256", "-4", ""};
    for (size_t i = 0; i < sizeof(bad_rotations) / sizeof(bad_rotations[0]); i++) {
        begin_graph(&buf);
        vt_put_transform(&buf, 0, 1, -1, bad_rotations[i], NULL, 0);
        vt_put_shape(&buf, 1, 0);
        vt_end_main(&buf);
        EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "nTRN chunk at offset 64");
        vt_buf_free(&buf);
    }
    static const char *const bad_translations[] = {"1 2", "1 2 3 4", "1 2 x", "3000000000 0 0",
                                                   "1,2,3"};
    for (size_t i = 0; i < sizeof(bad_translations) / sizeof(bad_translations[0]); i++) {
        begin_graph(&buf);
        vt_put_transform(&buf, 0, 1, -1, NULL, bad_translations[i], 0);
        vt_put_shape(&buf, 1, 0);
        vt_end_main(&buf);
        EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "translation");
        vt_buf_free(&buf);
    }

    /* Translations that add up beyond 32 bits. */
    begin_graph(&buf);
    vt_put_transform(&buf, 0, 1, -1, NULL, "2000000000 0 0", 0);
    vt_put_group(&buf, 1, to2, 1);
    vt_put_transform(&buf, 2, 3, -1, NULL, "2000000000 0 0", 0);
    vt_put_shape(&buf, 3, 0);
    vt_end_main(&buf);
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_MALFORMED, "32-bit");
    vt_buf_free(&buf);
}

/* svdag_vox_options grows as svdag.h's options do: an unsized struct is
 * refused, a later header's larger struct is read when its extra bytes are
 * zero and refused when it sets options this library lacks. */
static void options_are_sized_by_the_caller(void) {
    vt_buf buf = {0};
    static const uint8_t one[] = {0, 0, 0, 1};
    vt_begin_main(&buf, 150);
    vt_put_model(&buf, 1, 1, 1, one, 1);
    vt_end_main(&buf);
    svdag_vox_options zeroed;
    memset(&zeroed, 0, sizeof zeroed);
    EXPECT_ERROR(&buf, &zeroed, SVDAG_ERR_INVALID_ARGUMENT, "struct_size");
    struct {
        svdag_vox_options options;
        uint64_t later_option;
    } grown;
    memset(&grown, 0, sizeof grown);
    svdag_vox_options_init(&grown.options);
    grown.options.struct_size = (uint32_t)sizeof grown;
    EXPECT_ERROR(&buf, &grown.options, SVDAG_OK, NULL);
    grown.later_option = 1;
    EXPECT_ERROR(&buf, &grown.options, SVDAG_ERR_UNSUPPORTED_FEATURE, "later version");
    vt_buf_free(&buf);
}

static void limits_are_enforced(void) {
    vt_buf buf = {0};
    static const uint8_t four[] = {0, 0, 0, 1, 1, 0, 0, 1, 0, 1, 0, 1, 1, 1, 0, 1};
    vt_begin_main(&buf, 150);
    vt_put_model(&buf, 2, 2, 1, four, 4);
    vt_end_main(&buf);
    svdag_vox_options opts;
    svdag_vox_options_init(&opts);
    opts.max_voxels = 3;
    EXPECT_ERROR(&buf, &opts, SVDAG_ERR_LIMIT_EXCEEDED, "max_voxels");
    opts.max_voxels = 4;
    EXPECT_ERROR(&buf, &opts, SVDAG_OK, NULL);
    vt_buf_free(&buf);

    /* Groups shared by both children of the level above: 2^levels paths. */
    enum {
        levels = 40
    };
    begin_graph(&buf);
    vt_put_transform(&buf, 0, 1, -1, NULL, NULL, 0);
    for (int32_t level = 0; level < levels; level++) {
        int32_t group = 1 + 3 * level;
        int32_t children[2] = {group + 1, group + 2};
        vt_put_group(&buf, group, children, 2);
        vt_put_transform(&buf, group + 1, group + 3, -1, NULL, "1 0 0", 0);
        vt_put_transform(&buf, group + 2, group + 3, -1, NULL, "0 1 0", 0);
    }
    vt_put_shape(&buf, 1 + 3 * levels, 0);
    vt_end_main(&buf);
    svdag_vox_options_init(&opts);
    opts.max_instances = 1000;
    EXPECT_ERROR(&buf, &opts, SVDAG_ERR_LIMIT_EXCEEDED, "max_instances");
    /* With the default limits it still ends, by the instance or visit bound. */
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_LIMIT_EXCEEDED, NULL);
    vt_buf_free(&buf);

    /* Nesting deeper than the traversal allows. */
    begin_graph(&buf);
    for (int32_t id = 0; id < 600; id++) vt_put_transform(&buf, id, id + 1, -1, NULL, NULL, 0);
    vt_put_shape(&buf, 600, 0);
    vt_end_main(&buf);
    EXPECT_ERROR(&buf, NULL, SVDAG_ERR_LIMIT_EXCEEDED, "deeper");
    vt_buf_free(&buf);
}

static void errors_fill_the_svdag_error(void) {
    vt_buf buf = {0};
    vt_begin_main(&buf, 150);
    size_t c = vt_begin_chunk(&buf, "XYZI");
    vt_put_u32(&buf, 0);
    vt_end_chunk(&buf, c);
    vt_end_main(&buf);
    svdag_error error;
    memset(&error, 'x', sizeof(error));
    svdag_vox_scene *s = NULL;
    CHECK_EQ_I64(svdag_vox_load_memory(buf.data, buf.size, NULL, &s, &error), SVDAG_ERR_MALFORMED);
    CHECK_EQ_I64(error.result, SVDAG_ERR_MALFORMED);
    CHECK(memchr(error.message, '\0', sizeof(error.message)) != NULL);
    CHECK(strncmp(error.message, "XYZI chunk at offset", 20) == 0);
    CHECK(error.rule[0] == '\0' && error.offset == UINT64_MAX);
    /* The error is optional. */
    CHECK_EQ_I64(svdag_vox_load_memory(buf.data, buf.size, NULL, &s, NULL), SVDAG_ERR_MALFORMED);
    vt_buf_free(&buf);
}

/* ---- files and allocators ---- */

static void load_file_reads_and_reports_io_errors(void) {
    vt_buf buf = {0};
    vt_begin_main(&buf, 150);
    static const uint8_t one[] = {1, 2, 3, 4};
    vt_put_model(&buf, 4, 4, 4, one, 1);
    vt_end_main(&buf);
    char path[] = "vox_synthetic_test_tmp.vox";
    FILE *f = fopen(path, "wb");
    CHECK(f != NULL);
    if (f) {
        CHECK(fwrite(buf.data, 1, buf.size, f) == buf.size);
        fclose(f);
        svdag_vox_scene *s = NULL;
        CHECK_EQ_I64(svdag_vox_load_file(path, NULL, &s, &err_error), SVDAG_OK);
        if (s) CHECK_VOXEL(s, 1, 2, 3, 4);
        svdag_vox_scene_destroy(s);
        svdag_vox_options opts;
        svdag_vox_options_init(&opts);
        opts.max_file_size = 10;
        CHECK_EQ_I64(svdag_vox_load_file(path, &opts, &s, &err_error), SVDAG_ERR_LIMIT_EXCEEDED);
        remove(path);
    }
    svdag_vox_scene *s = NULL;
    CHECK_EQ_I64(svdag_vox_load_file("no/such/file.vox", NULL, &s, &err_error), SVDAG_ERR_IO);
    CHECK(s == NULL && contains(err, "no/such/file.vox"));
    vt_buf_free(&buf);
}

typedef struct counting_allocator {
    long live_blocks;
    long long live_bytes;
    long calls;
    long fail_at; /* the call with this number fails; -1 never */
} counting_allocator;

static void *counting_alloc(void *user, size_t size) {
    counting_allocator *a = user;
    if (a->calls++ == a->fail_at) return NULL;
    void *p = malloc(size);
    if (p) {
        a->live_blocks++;
        a->live_bytes += (long long)size;
    }
    return p;
}

static void counting_free(void *user, void *ptr, size_t size) {
    counting_allocator *a = user;
    a->live_blocks--;
    a->live_bytes -= (long long)size;
    free(ptr);
}

static void allocator_is_used_and_failures_are_clean(void) {
    vt_buf buf = {0};
    put_hidden_scene(&buf);
    counting_allocator a = {0, 0, 0, -1};
    svdag_vox_options opts;
    svdag_vox_options_init(&opts);
    opts.allocator.alloc = counting_alloc;
    opts.allocator.free = counting_free;
    opts.allocator.user = &a;
    svdag_vox_scene *s = NULL;
    CHECK_EQ_I64(svdag_vox_load_memory(buf.data, buf.size, &opts, &s, &err_error), SVDAG_OK);
    CHECK(a.live_blocks > 0);
    svdag_vox_scene_destroy(s);
    CHECK_EQ_I64(a.live_blocks, 0);
    CHECK_EQ_I64(a.live_bytes, 0);
    long total_calls = a.calls;
    CHECK(total_calls > 2);
    for (long n = 0; n < total_calls; n++) {
        counting_allocator failing = {0, 0, 0, n};
        opts.allocator.user = &failing;
        s = NULL;
        svdag_result r = svdag_vox_load_memory(buf.data, buf.size, &opts, &s, &err_error);
        CHECK_EQ_I64(r, SVDAG_ERR_OUT_OF_MEMORY);
        CHECK(s == NULL);
        CHECK_EQ_I64(failing.live_blocks, 0);
    }
    vt_buf_free(&buf);
}

int main(void) {
    static const test_case tests[] = {
        {"default_palette_follows_its_structure", default_palette_follows_its_structure},
        {"model_without_rgba_uses_default_palette", model_without_rgba_uses_default_palette},
        {"rgba_entry_before_the_index_gives_the_colour",
         rgba_entry_before_the_index_gives_the_colour},
        {"two_model_scene_applies_rotation_and_translation",
         two_model_scene_applies_rotation_and_translation},
        {"nested_group_transforms_compose", nested_group_transforms_compose},
        {"mirror_rotation_flips_one_axis", mirror_rotation_flips_one_axis},
        {"hidden_nodes_and_layers_are_skipped_by_default",
         hidden_nodes_and_layers_are_skipped_by_default},
        {"later_instance_wins_an_overlap", later_instance_wins_an_overlap},
        {"models_without_scene_graph_sit_at_the_origin",
         models_without_scene_graph_sit_at_the_origin},
        {"unknown_and_metadata_chunks_are_skipped", unknown_and_metadata_chunks_are_skipped},
        {"empty_scene_has_an_empty_bbox", empty_scene_has_an_empty_bbox},
        {"pack_shifts_by_the_bbox_minimum", pack_shifts_by_the_bbox_minimum},
        {"header_errors_are_reported", header_errors_are_reported},
        {"every_truncation_is_rejected", every_truncation_is_rejected},
        {"chunk_errors_name_the_chunk_and_offset", chunk_errors_name_the_chunk_and_offset},
        {"scene_graph_errors_are_reported", scene_graph_errors_are_reported},
        {"limits_are_enforced", limits_are_enforced},
        {"options_are_sized_by_the_caller", options_are_sized_by_the_caller},
        {"errors_fill_the_svdag_error", errors_fill_the_svdag_error},
        {"load_file_reads_and_reports_io_errors", load_file_reads_and_reports_io_errors},
        {"allocator_is_used_and_failures_are_clean", allocator_is_used_and_failures_are_clean},
    };
    return test_run_all(tests, sizeof(tests) / sizeof(tests[0]));
}
