/* The light-field pipeline of converters/sg on the shared data at tiny sizes:
 * environment maps and their bad forms, the material check, deterministic
 * bakes, the light-field and side files and their damage, lobe ordering
 * measured between neighbours, LOD elements against the .svdag LOD index,
 * view dependence, and the mesh importer's metallic-roughness surfaces.
 * Cases needing ../shared/data exit 77 (skipped) when it is absent. */
#include <math.h>
#include <sys/stat.h>
#include <unistd.h>

#include "svdag_sg_pipeline.h"
#include "svdag_testing.h"

#define DATA SVDAG_SHARED_DATA
#define SPOT DATA "/mesh_textured/spot/spot_triangulated.obj"
#define SPOT_TEXTURE DATA "/mesh_textured/spot/spot_texture.png"
#define TEA DATA "/mesh_textured/tea_set_01/tea_set_01_1k.gltf"
#define POTSDAM DATA "/env/potsdamer_platz_1k.hdr"
#define FOREST DATA "/env/forest.exr"
#define KERNER DATA "/env/KernerEnvLatLong.exr"

static int have_data(void) {
    struct stat st;
    return stat(SPOT, &st) == 0 && stat(POTSDAM, &st) == 0;
}

static void *read_all(const char *path, size_t *size) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    void *data = malloc(n > 0 ? (size_t)n : 1);
    *size = fread(data, 1, (size_t)n, f);
    fclose(f);
    return data;
}

static void write_all(const char *path, const void *data, size_t size) {
    FILE *f = fopen(path, "wb");
    CHECK(f != NULL);
    if (!f) return;
    CHECK(fwrite(data, 1, size, f) == size);
    fclose(f);
}

static svdag_mesh_scene *load_spot(void) {
    svdag_mesh_load_options o;
    svdag_mesh_load_options_init(&o);
    o.texture_override = SPOT_TEXTURE;
    svdag_mesh_scene *scene = NULL;
    svdag_error e;
    CHECK_RESULT(svdag_mesh_load(SPOT, &o, &scene, &e), SVDAG_OK);
    return scene;
}

static svdag_sg_env *load_env(const char *path) {
    svdag_sg_env *env = NULL;
    svdag_error e;
    CHECK_RESULT(svdag_sg_env_load(path, NULL, &env, &e), SVDAG_OK);
    return env;
}

/* A tiny bake: spot at 16^3, 4x4 directions, a glossy material. */
static svdag_sg_bake_options tiny_bake(uint32_t threads, uint64_t seed) {
    svdag_sg_bake_options o;
    svdag_sg_bake_options_init(&o);
    o.depth = 4;
    o.directions = 4;
    o.samples = 1;
    o.diffuse_samples = 4;
    o.visibility_samples = 64;
    o.seed = seed;
    o.thread_count = threads;
    o.override_roughness = 1;
    o.roughness = 0.3f;
    return o;
}

static void environment_maps_of_the_shared_set_load(void) {
    const char *paths[3] = {POTSDAM, FOREST, KERNER};
    for (int i = 0; i < 3; i++) {
        svdag_sg_env *env = load_env(paths[i]);
        if (!env) continue;
        svdag_sg_env_info info;
        svdag_sg_env_get_info(env, &info);
        CHECK(info.width == 2 * info.height && info.height >= 256);
        CHECK(info.mean[0] > 0 && info.mean[1] > 0 && info.mean[2] > 0 &&
              info.max_luminance > info.mean[1]);
        /* Up is brighter than down outdoors; radiance is finite everywhere. */
        float up[3] = {0, 1, 0}, down[3] = {0, -1, 0}, a[3], b[3];
        svdag_sg_env_radiance(env, up, a);
        svdag_sg_env_radiance(env, down, b);
        CHECK(a[1] > b[1]);
        svdag_sg_env_destroy(env);
    }
}

static void bad_environment_maps_are_refused(void) {
    svdag_sg_env *env = NULL;
    svdag_error e;
    memset(&e, 0, sizeof e);
    CHECK_RESULT(svdag_sg_env_load(SVDAG_TEST_WORK "/missing.hdr", NULL, &env, &e), SVDAG_ERR_IO);
    CHECK(strstr(e.message, "missing.hdr") != NULL);
    CHECK_RESULT(svdag_sg_env_load(SPOT_TEXTURE, NULL, &env, &e), SVDAG_ERR_UNSUPPORTED_FEATURE);
    size_t size = 0;
    uint8_t *hdr = read_all(POTSDAM, &size);
    CHECK(hdr != NULL);
    if (hdr) {
        /* Cut in the middle of the pixels: stb_image would pad with zeros. */
        write_all(SVDAG_TEST_WORK "/cut.hdr", hdr, size / 2);
        CHECK_RESULT(svdag_sg_env_load(SVDAG_TEST_WORK "/cut.hdr", NULL, &env, &e),
                     SVDAG_ERR_TRUNCATED);
        CHECK(strstr(e.message, "ends before") != NULL);
        /* Cut in the header. */
        write_all(SVDAG_TEST_WORK "/header.hdr", hdr, 20);
        CHECK_RESULT(svdag_sg_env_load(SVDAG_TEST_WORK "/header.hdr", NULL, &env, &e),
                     SVDAG_ERR_TRUNCATED);
        /* A run of length zero in the first scanline: stb_image's decoder
         * would loop forever on it (regression). */
        const uint8_t *blank = (const uint8_t *)strstr((const char *)hdr, "\n\n");
        CHECK(blank != NULL);
        if (blank) {
            const uint8_t *resolution_end = (const uint8_t *)strchr((const char *)blank + 2, '\n');
            size_t first = (size_t)(resolution_end - hdr) + 1;
            CHECK(hdr[first] == 2 && hdr[first + 1] == 2);
            hdr[first + 4] = 0;
            write_all(SVDAG_TEST_WORK "/zero_run.hdr", hdr, size);
            CHECK_RESULT(svdag_sg_env_load(SVDAG_TEST_WORK "/zero_run.hdr", NULL, &env, &e),
                         SVDAG_ERR_MALFORMED);
            CHECK(strstr(e.message, "length zero") != NULL);
        }
        free(hdr);
    }
    /* A PNG under an .hdr name, an EXR cut short. */
    uint8_t *png = read_all(SPOT_TEXTURE, &size);
    if (png) {
        write_all(SVDAG_TEST_WORK "/png.hdr", png, size);
        CHECK_RESULT(svdag_sg_env_load(SVDAG_TEST_WORK "/png.hdr", NULL, &env, &e),
                     SVDAG_ERR_MALFORMED);
        free(png);
    }
    uint8_t *exr = read_all(FOREST, &size);
    if (exr) {
        write_all(SVDAG_TEST_WORK "/cut.exr", exr, size / 3);
        CHECK_RESULT(svdag_sg_env_load(SVDAG_TEST_WORK "/cut.exr", NULL, &env, &e),
                     SVDAG_ERR_MALFORMED);
        CHECK(strstr(e.message, "cut.exr") != NULL);
        free(exr);
    }
    /* From memory: not 2:1, black, non-finite. */
    float pixels[8 * 4 * 3];
    for (int i = 0; i < 8 * 4 * 3; i++) pixels[i] = 1.0f;
    CHECK_RESULT(svdag_sg_env_create(8, 3, pixels, NULL, &env, &e), SVDAG_ERR_INVALID_ARGUMENT);
    CHECK_RESULT(svdag_sg_env_create(8, 4, pixels, NULL, &env, &e), SVDAG_OK);
    svdag_sg_env_destroy(env);
    pixels[5] = NAN;
    CHECK_RESULT(svdag_sg_env_create(8, 4, pixels, NULL, &env, &e), SVDAG_ERR_INVALID_ARGUMENT);
    memset(pixels, 0, sizeof pixels);
    CHECK_RESULT(svdag_sg_env_create(8, 4, pixels, NULL, &env, &e), SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(strstr(e.message, "black") != NULL);
}

static void a_mesh_without_materials_is_refused(void) {
    svdag_mesh_scene *scene = load_spot();
    svdag_sg_env *env = load_env(POTSDAM);
    if (!scene || !env) return;
    svdag_sg_bake_options o = tiny_bake(1, 1);
    o.override_roughness = 0;
    svdag_sg_light_field *lf = NULL;
    svdag_error e;
    CHECK_RESULT(svdag_sg_bake(scene, env, &o, &lf, NULL, &e), SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(strstr(e.message, "no materials") != NULL);
    CHECK(lf == NULL);
    svdag_sg_tracer *t = NULL;
    CHECK_RESULT(svdag_sg_tracer_create(scene, env, &o, 0, &t, &e), SVDAG_ERR_INVALID_ARGUMENT);
    svdag_sg_env_destroy(env);
    svdag_mesh_scene_destroy(scene);
}

static int same_light_fields(const svdag_sg_light_field *a, const svdag_sg_light_field *b) {
    svdag_sg_light_field_info ia, ib;
    svdag_sg_light_field_get_info(a, &ia);
    svdag_sg_light_field_get_info(b, &ib);
    if (ia.voxel_count != ib.voxel_count || ia.directions != ib.directions) return 0;
    size_t n = (size_t)ia.voxel_count * ia.directions * ia.directions;
    if (memcmp(svdag_sg_light_field_radiance(a), svdag_sg_light_field_radiance(b),
               n * 3 * sizeof(float)) != 0)
        return 0;
    if (ia.has_visibility != ib.has_visibility) return 0;
    if (ia.has_visibility && memcmp(svdag_sg_light_field_visibility(a),
                                    svdag_sg_light_field_visibility(b), n * sizeof(float)) != 0)
        return 0;
    return memcmp(svdag_sg_light_field_voxels(a), svdag_sg_light_field_voxels(b),
                  (size_t)ia.voxel_count * 12) == 0;
}

static void bake_is_deterministic_for_a_seed_and_any_thread_count(void) {
    svdag_mesh_scene *scene = load_spot();
    svdag_sg_env *env = load_env(POTSDAM);
    if (!scene || !env) return;
    svdag_sg_light_field *a = NULL, *b = NULL, *c = NULL;
    svdag_error e;
    svdag_sg_bake_options o1 = tiny_bake(1, 5), o3 = tiny_bake(3, 5), other = tiny_bake(2, 6);
    svdag_sg_bake_stats stats;
    CHECK_RESULT(svdag_sg_bake(scene, env, &o1, &a, &stats, &e), SVDAG_OK);
    CHECK_RESULT(svdag_sg_bake(scene, env, &o3, &b, NULL, &e), SVDAG_OK);
    CHECK_RESULT(svdag_sg_bake(scene, env, &other, &c, NULL, &e), SVDAG_OK);
    if (a && b && c) {
        CHECK(same_light_fields(a, b));
        CHECK(!same_light_fields(a, c));
        CHECK(stats.voxel_count > 100 && stats.passes == 1 && stats.rays > stats.voxel_count);
        /* Radiance is finite, non-negative and not all zero. */
        svdag_sg_light_field_info info;
        svdag_sg_light_field_get_info(a, &info);
        const float *r = svdag_sg_light_field_radiance(a);
        double sum = 0;
        int bad = 0;
        for (size_t i = 0; i < (size_t)info.voxel_count * 16 * 3; i++) {
            bad += !(r[i] >= 0 && isfinite(r[i]));
            sum += r[i];
        }
        CHECK_EQ_U64(bad, 0);
        CHECK(sum > 0);
        /* The same voxels as the importer sets at this depth. */
        svdag_mesh_voxelize_options vo;
        svdag_mesh_voxelize_options_init(&vo);
        vo.depth = 4;
        vo.geometry_only = 1;
        svdag_builder *builder = NULL;
        svdag_mesh_stats ms;
        CHECK_RESULT(svdag_mesh_build(scene, &vo, NULL, NULL, &builder, &ms, &e), SVDAG_OK);
        CHECK_EQ_U64(ms.voxel_count, info.voxel_count);
        svdag_builder_destroy(builder);
    }
    svdag_sg_light_field_destroy(a);
    svdag_sg_light_field_destroy(b);
    svdag_sg_light_field_destroy(c);
    svdag_sg_env_destroy(env);
    svdag_mesh_scene_destroy(scene);
}

static void light_field_files_round_trip_and_reject_damage(void) {
    svdag_mesh_scene *scene = load_spot();
    svdag_sg_env *env = load_env(POTSDAM);
    if (!scene || !env) return;
    svdag_sg_light_field *lf = NULL, *back = NULL;
    svdag_error e;
    svdag_sg_bake_options o = tiny_bake(2, 1);
    CHECK_RESULT(svdag_sg_bake(scene, env, &o, &lf, NULL, &e), SVDAG_OK);
    const char *path = SVDAG_TEST_WORK "/tiny.svlf";
    CHECK_RESULT(svdag_sg_light_field_write(lf, path, &e), SVDAG_OK);
    CHECK_RESULT(svdag_sg_light_field_read(path, &back, &e), SVDAG_OK);
    if (lf && back) CHECK(same_light_fields(lf, back));
    svdag_sg_light_field_destroy(back);
    size_t size = 0;
    uint8_t *bytes = read_all(path, &size);
    const char *damaged = SVDAG_TEST_WORK "/damaged.svlf";
    /* Every cut short of the whole file, and a flipped byte in each header
     * field, is refused with an error, never accepted or crashing. */
    for (size_t cut = 0; bytes && cut < size; cut += cut < 128 ? 1 : 997) {
        write_all(damaged, bytes, cut);
        back = NULL;
        svdag_result r = svdag_sg_light_field_read(damaged, &back, &e);
        CHECK(r != SVDAG_OK && back == NULL);
    }
    /* The structural fields (magic, version, depth, directions, voxel
     * count, flags) and the signs of the voxel size and the visibility
     * kernel; the other fields may hold any finite value. */
    size_t fields[30], field_count = 0;
    for (size_t at = 0; at < 28; at++) fields[field_count++] = at;
    fields[field_count++] = 87;
    fields[field_count++] = 91;
    for (size_t f = 0; bytes && f < field_count; f++) {
        size_t at = fields[f];
        uint8_t saved = bytes[at];
        bytes[at] ^= 0x80;
        write_all(damaged, bytes, size);
        back = NULL;
        svdag_result r = svdag_sg_light_field_read(damaged, &back, &e);
        if (r == SVDAG_OK) {
            fprintf(stderr, "header byte %zu flipped was accepted\n", at);
            test_failures++;
            svdag_sg_light_field_destroy(back);
        }
        bytes[at] = saved;
    }
    free(bytes);
    svdag_sg_light_field_destroy(lf);
    svdag_sg_env_destroy(env);
    svdag_mesh_scene_destroy(scene);
}

/* Lobes are consistently ordered when lobe k of neighbours is the same
 * lobe: measured as the angle between their axes and as the error of
 * lobes interpolated between neighbours against blending the radiance. */
static void consistent_fit_orders_lobes_between_neighbours(void) {
    svdag_mesh_scene *scene = load_spot();
    svdag_sg_env *env = load_env(POTSDAM);
    if (!scene || !env) return;
    svdag_sg_light_field *lf = NULL;
    svdag_error e;
    svdag_sg_bake_options o = tiny_bake(0, 3);
    o.depth = 5;
    o.directions = 8;
    o.diffuse_samples = 16;
    o.no_visibility = 1;
    CHECK_RESULT(svdag_sg_bake(scene, env, &o, &lf, NULL, &e), SVDAG_OK);
    svdag_sg_filter_stats f[2];
    double rmse[2];
    for (int ordering = 0; ordering < 2 && lf; ordering++) {
        svdag_sg_fit_options fo;
        svdag_sg_fit_options_init(&fo);
        fo.lobe_count = 4;
        fo.ordering = ordering ? SVDAG_SG_ORDER_INDEPENDENT : SVDAG_SG_ORDER_CONSISTENT;
        fo.iterations = 3;
        fo.sweeps = 2;
        svdag_sg_stream *s = NULL;
        svdag_sg_fit_stats fs;
        CHECK_RESULT(svdag_sg_fit(lf, &fo, &s, NULL, &fs, &e), SVDAG_OK);
        CHECK_RESULT(svdag_sg_stream_filterability(s, lf, &f[ordering]), SVDAG_OK);
        rmse[ordering] = fs.relative_rmse;
        printf("  %s: fit %.2f%%, interpolated %.2f%%, blended %.2f%%, axes %.1f degrees apart\n",
               ordering ? "independent" : "consistent", fs.relative_rmse,
               f[ordering].interpolated_rmse, f[ordering].blended_rmse,
               f[ordering].mean_axis_angle);
        svdag_sg_stream_destroy(s);
    }
    if (lf) {
        CHECK(f[0].pairs > 1000 && f[0].pairs == f[1].pairs);
        /* Neighbours' lobes point the same way when consistent, not when
         * fitted one by one; interpolating them costs little over blending
         * when consistent and much when not. */
        CHECK(f[0].mean_axis_angle < 0.5 * f[1].mean_axis_angle);
        /* (1.78x and 4.35x here at the default smoothness 0.002, which trades
         * a little interpolation error for a lower per-voxel fit error than
         * the 0.005 this bound of 1.6x was set at.) */
        CHECK(f[0].interpolated_rmse < 2.0 * f[0].blended_rmse);
        CHECK(f[1].interpolated_rmse > 2.5 * f[1].blended_rmse);
        CHECK(f[0].interpolated_rmse < 0.6 * f[1].interpolated_rmse);
        /* And the per-voxel fit is not much worse for it. */
        CHECK(rmse[0] < 1.5 * rmse[1]);
    }
    svdag_sg_light_field_destroy(lf);
    svdag_sg_env_destroy(env);
    svdag_mesh_scene_destroy(scene);
}

static int same_streams(const svdag_sg_stream *a, const svdag_sg_stream *b) {
    svdag_sg_stream_info ia, ib;
    svdag_sg_stream_get_info(a, &ia);
    svdag_sg_stream_get_info(b, &ib);
    if (memcmp(&ia, &ib, sizeof ia) != 0) return 0;
    return memcmp(svdag_sg_stream_data(a), svdag_sg_stream_data(b),
                  (size_t)(ia.element_count * ia.element_bytes)) == 0;
}

static void side_files_round_trip_every_codec_and_reject_damage(void) {
    svdag_mesh_scene *scene = load_spot();
    svdag_sg_env *env = load_env(POTSDAM);
    if (!scene || !env) return;
    svdag_sg_light_field *lf = NULL;
    svdag_error e;
    svdag_sg_bake_options o = tiny_bake(0, 2);
    CHECK_RESULT(svdag_sg_bake(scene, env, &o, &lf, NULL, &e), SVDAG_OK);
    if (!lf) return;
    svdag_sg_fit_options fo;
    svdag_sg_fit_options_init(&fo);
    fo.lobe_count = 3;
    fo.visibility_lobe_count = 2;
    fo.iterations = 2;
    fo.sweeps = 1;
    svdag_sg_stream *streams[3] = {NULL, NULL, NULL};
    CHECK_RESULT(svdag_sg_fit(lf, &fo, &streams[0], &streams[1], NULL, &e), SVDAG_OK);
    fo.basis = SVDAG_SG_BASIS_FIXED;
    fo.lobe_count = 5;
    fo.visibility_lobe_count = 0;
    CHECK_RESULT(svdag_sg_fit(lf, &fo, &streams[2], NULL, NULL, &e), SVDAG_OK);
    svdag_sg_light_field_info placement;
    svdag_sg_light_field_get_info(lf, &placement);
    const char *path = SVDAG_TEST_WORK "/tiny.svsg";
    const svdag_sg_stream *all[3] = {streams[0], streams[1], streams[2]};
    for (int codec = 0; codec < 3; codec++) {
        svdag_sg_write_options wo;
        svdag_sg_write_options_init(&wo);
        wo.raw = codec == 0;
        wo.no_shuffle = codec == 1;
        wo.chunk_elements = 100; /* several chunks, the last one partial */
        wo.zstd_level = 3;
        CHECK_RESULT(svdag_sg_file_write(path, all, 3, &placement, "tiny", &wo, NULL, &e),
                     SVDAG_OK);
        svdag_sg_file *file = NULL;
        CHECK_RESULT(svdag_sg_file_read(path, &file, &e), SVDAG_OK);
        if (!file) continue;
        CHECK_EQ_U64(svdag_sg_file_stream_count(file), 3);
        for (uint32_t i = 0; i < 3; i++) CHECK(same_streams(all[i], svdag_sg_file_stream(file, i)));
        CHECK(svdag_sg_file_find(file, SVDAG_SG_SEMANTIC_VISIBILITY) ==
              svdag_sg_file_stream(file, 1));
        CHECK(strcmp(svdag_sg_file_source(file), "tiny") == 0);
        /* Evaluation from the file equals evaluation of the fitted stream. */
        float v[3] = {0.3f, 0.8f, -0.52f}, a[3], b[3];
        svdag_sg_stream_eval(streams[2], 7, v, a);
        svdag_sg_stream_eval(svdag_sg_file_stream(file, 2), 7, v, b);
        CHECK(memcmp(a, b, sizeof a) == 0);
        svdag_sg_file_destroy(file);
    }
    /* Damage: every cut, and edits of each descriptor field, each refused
     * with the rule it breaks. */
    size_t size = 0;
    uint8_t *bytes = read_all(path, &size);
    for (size_t cut = 0; bytes && cut < size; cut += cut < 300 ? 1 : 401) {
        svdag_sg_file *file = NULL;
        svdag_result r = svdag_sg_file_read_memory(bytes, cut, &file, &e);
        CHECK(r != SVDAG_OK && file == NULL);
    }
    struct {
        size_t at;
        uint32_t value;
        const char *rule;
    } edits[] = {
        {8, 0, "SG-101"},        {8, 9, "SG-101"},        {12, 1, "SG-101"},
        {64 + 0, 7, "SG-001"},   {64 + 4, 3, "SG-002"},   {64 + 8, 17, "SG-006"},
        {64 + 12, 1, "SG-006"},  {64 + 16, 9, "SG-006"},  {64 + 20, 2, "SG-005"},
        {64 + 24, 5, "SG-007"},  {64 + 32, 25, "SG-006"}, {64 + 36, 0, "SG-020"},
        {64 + 40, 1, "SG-020"},  {64 + 44, 3, "SG-022"},  {128 + 52, 0, "SG-006"},
        {192 + 8, 65, "SG-003"},
    };
    for (size_t i = 0; bytes && i < sizeof edits / sizeof edits[0]; i++) {
        uint8_t *copy = malloc(size);
        memcpy(copy, bytes, size);
        for (int k = 0; k < 4; k++) copy[edits[i].at + k] = (uint8_t)(edits[i].value >> (8 * k));
        svdag_sg_file *file = NULL;
        memset(&e, 0, sizeof e);
        svdag_result r = svdag_sg_file_read_memory(copy, size, &file, &e);
        if (r == SVDAG_OK || strcmp(e.rule, edits[i].rule) != 0) {
            fprintf(stderr, "edit at %zu to %u: result %d rule '%s' (%s), expected %s\n",
                    edits[i].at, edits[i].value, (int)r, e.rule, e.message, edits[i].rule);
            test_failures++;
            svdag_sg_file_destroy(file);
        }
        free(copy);
    }
    free(bytes);
    for (int i = 0; i < 3; i++) svdag_sg_stream_destroy(streams[i]);
    svdag_sg_light_field_destroy(lf);
    svdag_sg_env_destroy(env);
    svdag_mesh_scene_destroy(scene);
}

/* The LOD layout's element of a node is the attribute index the .svdag of
 * the same voxels gives that node with LOD attributes (spec 7.4). */
static void lod_elements_are_the_svdag_lod_attribute_indices(void) {
    svdag_mesh_scene *scene = load_spot();
    svdag_sg_env *env = load_env(POTSDAM);
    if (!scene || !env) return;
    svdag_sg_light_field *lf = NULL;
    svdag_error e;
    svdag_sg_bake_options o = tiny_bake(0, 4);
    o.no_visibility = 1;
    CHECK_RESULT(svdag_sg_bake(scene, env, &o, &lf, NULL, &e), SVDAG_OK);
    svdag_sg_fit_options fo;
    svdag_sg_fit_options_init(&fo);
    fo.lobe_count = 2;
    fo.layout = SVDAG_SG_LAYOUT_LOD;
    fo.iterations = 1;
    fo.sweeps = 1;
    svdag_sg_stream *s = NULL;
    CHECK_RESULT(svdag_sg_fit(lf, &fo, &s, NULL, NULL, &e), SVDAG_OK);
    svdag_mesh_voxelize_options vo;
    svdag_mesh_voxelize_options_init(&vo);
    vo.depth = 4;
    svdag_builder_options bo = {.struct_size = sizeof bo};
    bo.attribute_mode = SVDAG_ATTRIBUTES_LOD;
    svdag_builder *builder = NULL;
    CHECK_RESULT(svdag_mesh_build(scene, &vo, &bo, NULL, &builder, NULL, &e), SVDAG_OK);
    void *data = NULL;
    size_t size = 0;
    if (builder)
        CHECK_RESULT(svdag_builder_write_memory(builder, NULL, &data, &size, NULL), SVDAG_OK);
    svdag_reader *reader = NULL;
    if (data) CHECK_RESULT(svdag_reader_open_memory(data, size, NULL, &reader, &e), SVDAG_OK);
    if (reader && s && lf) {
        svdag_sg_stream_info si;
        svdag_sg_stream_get_info(s, &si);
        svdag_part_info part = {.struct_size = sizeof part};
        svdag_reader_part(reader, 0, &part);
        CHECK_EQ_U64(si.element_count, part.attribute_count);
        svdag_sg_light_field_info info;
        svdag_sg_light_field_get_info(lf, &info);
        const uint32_t *xyz = svdag_sg_light_field_voxels(lf);
        int bad = 0;
        for (uint64_t v = 0; v < info.voxel_count; v += 7)
            for (uint32_t level = 0; level <= 4; level++) {
                svdag_node_ref ref;
                if (svdag_reader_node_at(reader, 0, xyz[v * 3], xyz[v * 3 + 1], xyz[v * 3 + 2],
                                         level, &ref) != SVDAG_OK ||
                    ref.attribute_index != svdag_sg_stream_element_of(s, v, level))
                    bad++;
            }
        CHECK_EQ_U64(bad, 0);
    }
    svdag_reader_close(reader);
    svdag_buffer_free(NULL, data, size);
    svdag_builder_destroy(builder);
    svdag_sg_stream_destroy(s);
    svdag_sg_light_field_destroy(lf);
    svdag_sg_env_destroy(env);
    svdag_mesh_scene_destroy(scene);
}

/* A glossy metal: the lobes' radiance toward two views of the same voxel
 * differ, as the baked light field does there. */
static void lobes_follow_the_view_on_a_glossy_surface(void) {
    svdag_mesh_scene *scene = load_spot();
    svdag_sg_env *env = load_env(FOREST);
    if (!scene || !env) return;
    svdag_sg_light_field *lf = NULL;
    svdag_error e;
    svdag_sg_bake_options o = tiny_bake(0, 8);
    o.directions = 8;
    o.samples = 4;
    o.roughness = 0.15f;
    o.override_metallic = 1;
    o.metallic = 1;
    o.no_visibility = 1;
    CHECK_RESULT(svdag_sg_bake(scene, env, &o, &lf, NULL, &e), SVDAG_OK);
    svdag_sg_fit_options fo;
    svdag_sg_fit_options_init(&fo);
    fo.lobe_count = 6;
    svdag_sg_stream *s = NULL;
    CHECK_RESULT(svdag_sg_fit(lf, &fo, &s, NULL, NULL, &e), SVDAG_OK);
    if (!lf || !s) return;
    svdag_sg_light_field_info info;
    svdag_sg_light_field_get_info(lf, &info);
    uint64_t varied = 0, agree = 0, checked = 0;
    for (uint64_t v = 0; v < info.voxel_count; v += 3) {
        svdag_sg_surface surface;
        svdag_sg_light_field_surface(lf, v, &surface);
        /* Two views 60 degrees apart around the normal's tangent. */
        float n[3] = {surface.normal[0], surface.normal[1], surface.normal[2]};
        float t[3] = {n[1], -n[0], 0};
        if (fabsf(n[2]) > 0.9f) {
            t[0] = 0;
            t[1] = n[2];
            t[2] = -n[1];
        }
        float lt = sqrtf(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
        float a[3], b[3];
        for (int k = 0; k < 3; k++) {
            a[k] = 0.8660f * n[k] + 0.5f * t[k] / lt;
            b[k] = 0.8660f * n[k] - 0.5f * t[k] / lt;
        }
        float sa[3], sb[3], la[3], lb[3];
        svdag_sg_stream_eval(s, v, a, sa);
        svdag_sg_stream_eval(s, v, b, sb);
        svdag_sg_light_field_lookup(lf, v, a, la);
        svdag_sg_light_field_lookup(lf, v, b, lb);
        double ds = fabs((double)sa[1] - sb[1]), dl = fabs((double)la[1] - lb[1]);
        double mean = 0.25 * (sa[1] + sb[1] + la[1] + lb[1]);
        if (!(mean > 0)) continue;
        checked++;
        if (dl > 0.3 * mean) {
            varied++;
            /* The lobes change the same way the light field does. */
            if (ds > 0.3 * dl && (sa[1] - sb[1]) * (la[1] - lb[1]) > 0) agree++;
        }
    }
    printf("  %llu voxels, %llu with view-dependent light, lobes agree on %llu\n",
           (unsigned long long)checked, (unsigned long long)varied, (unsigned long long)agree);
    CHECK(varied > checked / 4);
    CHECK(agree > varied * 3 / 4);
    svdag_sg_stream_destroy(s);
    svdag_sg_light_field_destroy(lf);
    svdag_sg_env_destroy(env);
    svdag_mesh_scene_destroy(scene);
}

/* The importer's surface entry point reads glTF's metallic-roughness
 * texture (the tea set's ARM map: roughness in G, metallic in B). */
static void mesh_surfaces_read_metallic_roughness_textures(void) {
    svdag_mesh_scene *scene = NULL;
    svdag_error e;
    CHECK_RESULT(svdag_mesh_load(TEA, NULL, &scene, &e), SVDAG_OK);
    if (!scene) return;
    svdag_mesh_scene_info info;
    svdag_mesh_scene_get_info(scene, &info);
    int textured = 0;
    float lo = 1, hi = 0;
    uint64_t state = 3;
    for (uint32_t m = 0; m < info.mesh_count; m++) {
        svdag_mesh_geometry g;
        svdag_mesh_material_info mat;
        CHECK_RESULT(svdag_mesh_get_geometry(scene, m, &g), SVDAG_OK);
        CHECK_RESULT(svdag_mesh_get_material(scene, g.material, &mat), SVDAG_OK);
        CHECK(mat.pbr && mat.from_source);
        textured += mat.has_metal_rough_texture;
        for (int i = 0; i < 200; i++) {
            uint32_t t = (uint32_t)(test_rand(&state) % g.triangle_count);
            svdag_mesh_surface s;
            CHECK_RESULT(svdag_mesh_surface_at(scene, m, t, 0.25f, 0.25f, 0, &s), SVDAG_OK);
            CHECK(s.roughness >= 0 && s.roughness <= 1 && s.metallic >= 0 && s.metallic <= 1);
            CHECK(fabsf(s.normal[0] * s.normal[0] + s.normal[1] * s.normal[1] +
                        s.normal[2] * s.normal[2] - 1) < 1e-4f);
            if (s.roughness < lo) lo = s.roughness;
            if (s.roughness > hi) hi = s.roughness;
        }
        svdag_mesh_surface s;
        CHECK_RESULT(svdag_mesh_surface_at(scene, m, g.triangle_count, 0, 0, 0, &s),
                     SVDAG_ERR_OUT_OF_BOUNDS);
    }
    CHECK(textured > 0);
    /* The factor is 1: the variation comes from the texture. */
    CHECK(hi - lo > 0.05f);
    svdag_mesh_geometry g;
    CHECK_RESULT(svdag_mesh_get_geometry(scene, info.mesh_count, &g), SVDAG_ERR_OUT_OF_BOUNDS);
    svdag_mesh_scene_destroy(scene);
    /* An OBJ without MTL has only the placeholder material. */
    scene = load_spot();
    if (scene) {
        svdag_mesh_material_info mat;
        CHECK_RESULT(svdag_mesh_get_material(scene, 0, &mat), SVDAG_OK);
        CHECK(!mat.from_source && !mat.pbr);
        svdag_mesh_scene_destroy(scene);
    }
}

/* The options structs grow as svdag.h's do ("Growable structs"): a struct
 * zeroed but not sized is refused with SVDAG_ERR_INVALID_ARGUMENT before
 * any work, a newer caller's larger struct whose extra bytes are zero is
 * read as this library's, and one that sets an option this library lacks
 * is refused. Every options struct of svdag_sg_pipeline.h, each through a
 * function that takes it. */
#define GROWN(type)                                                                                \
    struct {                                                                                       \
        type options;                                                                              \
        uint64_t later_option;                                                                     \
    }
static void options_are_sized_by_the_caller(void) {
    svdag_error e;
    memset(&e, 0, sizeof e);
    float pixels[8 * 4 * 3];
    for (int i = 0; i < 8 * 4 * 3; i++) pixels[i] = 1.0f;
    svdag_sg_env *env = NULL;
    svdag_sg_env_options env_zeroed;
    memset(&env_zeroed, 0, sizeof env_zeroed);
    CHECK_RESULT(svdag_sg_env_create(8, 4, pixels, &env_zeroed, &env, &e),
                 SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(env == NULL && strstr(e.message, "svdag_sg_env_options.struct_size") != NULL);
    CHECK_RESULT(svdag_sg_env_load(POTSDAM, &env_zeroed, &env, &e), SVDAG_ERR_INVALID_ARGUMENT);
    GROWN(svdag_sg_env_options) env_grown;
    memset(&env_grown, 0, sizeof env_grown);
    svdag_sg_env_options_init(&env_grown.options);
    env_grown.options.struct_size = (uint32_t)sizeof env_grown;
    env_grown.options.intensity = 2.0f;
    env_grown.later_option = 1;
    CHECK_RESULT(svdag_sg_env_create(8, 4, pixels, &env_grown.options, &env, &e),
                 SVDAG_ERR_UNSUPPORTED_FEATURE);
    env_grown.later_option = 0;
    CHECK_RESULT(svdag_sg_env_create(8, 4, pixels, &env_grown.options, &env, &e), SVDAG_OK);
    if (env) {
        /* The known fields of the larger struct are read: intensity 2. */
        svdag_sg_env_info info;
        svdag_sg_env_get_info(env, &info);
        CHECK(fabsf(info.mean[0] - 2.0f) < 1e-3f);
        svdag_sg_env_destroy(env);
        env = NULL;
    }

    svdag_mesh_scene *scene = load_spot();
    env = load_env(POTSDAM);
    if (!scene || !env) {
        svdag_mesh_scene_destroy(scene);
        svdag_sg_env_destroy(env);
        return;
    }
    svdag_sg_light_field *lf = NULL;
    svdag_sg_bake_options bake_zeroed;
    memset(&bake_zeroed, 0, sizeof bake_zeroed);
    CHECK_RESULT(svdag_sg_bake(scene, env, &bake_zeroed, &lf, NULL, &e),
                 SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(lf == NULL && strstr(e.message, "svdag_sg_bake_options.struct_size") != NULL);
    svdag_sg_tracer *tracer = NULL;
    CHECK_RESULT(svdag_sg_tracer_create(scene, env, &bake_zeroed, 0, &tracer, &e),
                 SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(tracer == NULL);
    GROWN(svdag_sg_bake_options) bake_grown;
    memset(&bake_grown, 0, sizeof bake_grown);
    bake_grown.options = tiny_bake(1, 1);
    bake_grown.options.depth = 3;
    bake_grown.options.struct_size = (uint32_t)sizeof bake_grown;
    bake_grown.later_option = 1;
    CHECK_RESULT(svdag_sg_bake(scene, env, &bake_grown.options, &lf, NULL, &e),
                 SVDAG_ERR_UNSUPPORTED_FEATURE);
    bake_grown.later_option = 0;
    CHECK_RESULT(svdag_sg_bake(scene, env, &bake_grown.options, &lf, NULL, &e), SVDAG_OK);
    svdag_sg_env_destroy(env);
    svdag_mesh_scene_destroy(scene);
    if (!lf) return;
    svdag_sg_light_field_info li;
    svdag_sg_light_field_get_info(lf, &li);
    CHECK(li.depth == 3 && li.directions == 4);

    svdag_sg_stream *stream = NULL;
    svdag_sg_fit_options fit_zeroed;
    memset(&fit_zeroed, 0, sizeof fit_zeroed);
    CHECK_RESULT(svdag_sg_fit(lf, &fit_zeroed, &stream, NULL, NULL, &e),
                 SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(stream == NULL && strstr(e.message, "svdag_sg_fit_options.struct_size") != NULL);
    GROWN(svdag_sg_fit_options) fit_grown;
    memset(&fit_grown, 0, sizeof fit_grown);
    svdag_sg_fit_options_init(&fit_grown.options);
    fit_grown.options.struct_size = (uint32_t)sizeof fit_grown;
    fit_grown.options.lobe_count = 2;
    fit_grown.later_option = 1;
    CHECK_RESULT(svdag_sg_fit(lf, &fit_grown.options, &stream, NULL, NULL, &e),
                 SVDAG_ERR_UNSUPPORTED_FEATURE);
    fit_grown.later_option = 0;
    CHECK_RESULT(svdag_sg_fit(lf, &fit_grown.options, &stream, NULL, NULL, &e), SVDAG_OK);
    if (stream) {
        svdag_sg_stream_info si;
        svdag_sg_stream_get_info(stream, &si);
        CHECK(si.lobe_count == 2);
        const char *path = SVDAG_TEST_WORK "/sized.svsg";
        svdag_sg_write_options write_zeroed;
        memset(&write_zeroed, 0, sizeof write_zeroed);
        const svdag_sg_stream *streams[1] = {stream};
        unlink(path);
        CHECK_RESULT(svdag_sg_file_write(path, streams, 1, &li, NULL, &write_zeroed, NULL, &e),
                     SVDAG_ERR_INVALID_ARGUMENT);
        CHECK(strstr(e.message, "svdag_sg_write_options.struct_size") != NULL);
        CHECK(access(path, F_OK) != 0);
        GROWN(svdag_sg_write_options) write_grown;
        memset(&write_grown, 0, sizeof write_grown);
        svdag_sg_write_options_init(&write_grown.options);
        write_grown.options.struct_size = (uint32_t)sizeof write_grown;
        write_grown.options.raw = 1;
        write_grown.later_option = 1;
        CHECK_RESULT(
            svdag_sg_file_write(path, streams, 1, &li, NULL, &write_grown.options, NULL, &e),
            SVDAG_ERR_UNSUPPORTED_FEATURE);
        write_grown.later_option = 0;
        CHECK_RESULT(
            svdag_sg_file_write(path, streams, 1, &li, NULL, &write_grown.options, NULL, &e),
            SVDAG_OK);
        svdag_sg_file *file = NULL;
        CHECK_RESULT(svdag_sg_file_read(path, &file, &e), SVDAG_OK);
        CHECK(file && svdag_sg_file_stream_count(file) == 1);
        svdag_sg_file_destroy(file);
        unlink(path);
        svdag_sg_stream_destroy(stream);
    }
    svdag_sg_light_field_destroy(lf);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"environment_maps_of_the_shared_set_load", environment_maps_of_the_shared_set_load},
        {"bad_environment_maps_are_refused", bad_environment_maps_are_refused},
        {"a_mesh_without_materials_is_refused", a_mesh_without_materials_is_refused},
        {"bake_is_deterministic_for_a_seed_and_any_thread_count",
         bake_is_deterministic_for_a_seed_and_any_thread_count},
        {"light_field_files_round_trip_and_reject_damage",
         light_field_files_round_trip_and_reject_damage},
        {"consistent_fit_orders_lobes_between_neighbours",
         consistent_fit_orders_lobes_between_neighbours},
        {"side_files_round_trip_every_codec_and_reject_damage",
         side_files_round_trip_every_codec_and_reject_damage},
        {"lod_elements_are_the_svdag_lod_attribute_indices",
         lod_elements_are_the_svdag_lod_attribute_indices},
        {"lobes_follow_the_view_on_a_glossy_surface", lobes_follow_the_view_on_a_glossy_surface},
        {"mesh_surfaces_read_metallic_roughness_textures",
         mesh_surfaces_read_metallic_roughness_textures},
        {"options_are_sized_by_the_caller", options_are_sized_by_the_caller},
    };
    if (!have_data()) {
        printf("SKIP: %s is absent\n", DATA);
        return 77;
    }
    return test_main(argc, argv, tests, sizeof tests / sizeof *tests);
}
