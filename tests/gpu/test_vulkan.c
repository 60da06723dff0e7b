/* The Vulkan decoders (the compute shaders of shaders/, run by gpu/svdag_gpu.c) against
 * libsvdag, on the device the environment pins (lavapipe under CTest) with
 * the validation layer on: every answer must be exactly libsvdag's, and the
 * layer must report nothing. Exits 77 when no Vulkan device exists. */
#include "gpu_output.h"
#include "svdag_decode.h"
#include "svdag_gpu.h"
#include "svdag_gpu_image.h"
#include "svdag_vox.h"
#include "testing_vulkan.h"

#include <dirent.h>
#include <math.h>

static svdag_gpu *gpu;

static svdag_gpu_stream stream_of(const svdag_attribute_stream_info *si) {
    svdag_gpu_stream s = {SVDAG_DEC_STREAM_RAW, si->stream};
    if (si->color_codec == SVDAG_COLOR_LEGACY_IB) s.kind = SVDAG_DEC_STREAM_LEGACY_IB;
    if (si->color_codec == SVDAG_COLOR_FIXED_IA) s.kind = SVDAG_DEC_STREAM_FIXED_IA;
    if (si->color_codec == SVDAG_COLOR_NATIVE) s.kind = SVDAG_DEC_STREAM_NATIVE;
    return s;
}

/* An opened file, its image on the device and its first stream. */
typedef struct gpu_file {
    svdag_reader *reader;
    svdag_gpu_image image;
    svdag_gpu_buffer *buffer;
    svdag_info info;
    svdag_attribute_stream_info stream_info;
    svdag_gpu_stream stream;
} gpu_file;

static int gpu_file_open(gpu_file *f, const void *data, size_t size) {
    memset(f, 0, sizeof *f);
    svdag_error e;
    CHECK_RESULT(svdag_reader_open_memory(data, size, NULL, &f->reader, &e), SVDAG_OK);
    if (!f->reader) return 0;
    CHECK_RESULT(svdag_gpu_image_build(f->reader, data, size, &f->image, &e), SVDAG_OK);
    svdag_result s = svdag_gpu_upload(gpu, f->image.data, f->image.size, &f->buffer);
    CHECK(s == SVDAG_OK);
    f->info.struct_size = sizeof f->info;
    f->stream_info.struct_size = sizeof f->stream_info;
    svdag_reader_info(f->reader, &f->info);
    if (f->info.attribute_stream_count) {
        svdag_reader_attribute_stream(f->reader, 0, &f->stream_info);
        f->stream = stream_of(&f->stream_info);
    }
    return s == SVDAG_OK;
}

static void gpu_file_close(gpu_file *f) {
    svdag_gpu_buffer_destroy(f->buffer);
    svdag_gpu_image_free(&f->image);
    svdag_reader_close(f->reader);
}

static long long mismatches;

static void report(const char *what, const svdag_gpu_query *q, const char *detail) {
    if (mismatches++ < 10)
        fprintf(stderr, "%s: part %u (%u,%u,%u) level %u: %s\n", what, q->part_level & 0xFFFFFFu,
                q->x, q->y, q->z, q->part_level >> 24, detail);
    test_failures++;
}

/* Runs the queries on the device and checks each against libsvdag. */
static void run_and_compare(gpu_file *f, const svdag_gpu_query *qs, size_t n) {
    svdag_gpu_query_result *rs = malloc((n ? n : 1) * sizeof *rs);
    CHECK(svdag_gpu_run_queries(gpu, f->buffer, f->stream, qs, n, rs, NULL) == SVDAG_OK);
    int counters = f->info.counters != SVDAG_COUNTERS_NONE;
    uint8_t element[64];
    for (size_t i = 0; i < n; i++) {
        const svdag_gpu_query *q = &qs[i];
        uint32_t part = q->part_level & 0xFFFFFFu, level = q->part_level >> 24;
        svdag_part_info pi = {.struct_size = sizeof pi};
        svdag_reader_part(f->reader, part, &pi);
        if (level == SVDAG_GPU_LEVEL_VOXEL) level = pi.depth;
        svdag_node_ref ref;
        svdag_result r = svdag_reader_node_at(f->reader, part, q->x, q->y, q->z, level, &ref);
        const svdag_gpu_query_result *g = &rs[i];
        int found = (g->flags & SVDAG_GPU_FOUND) != 0;
        if ((r == SVDAG_OK) != found) {
            report("found", q,
                   r == SVDAG_OK ? "libsvdag found it, the GPU did not"
                                 : "the GPU found a node libsvdag did not");
            continue;
        }
        if (!found) continue;
        if (ref.file_level != g->file_level || ref.offset != g->offset ||
            ref.child_mask != g->child_mask ||
            (counters && (ref.attribute_index != g->index || ref.attribute_count != g->count))) {
            report("node", q, "location, mask, index or count differ");
            continue;
        }
        if (!counters || !f->info.attribute_stream_count) continue;
        if (ref.attribute_index >= f->stream_info.element_count) {
            if (g->flags & SVDAG_GPU_VALUE) report("value", q, "a value past the element count");
            continue;
        }
        svdag_reader_attribute(f->reader, f->stream_info.stream, ref.attribute_index, element,
                               sizeof element);
        int ok = (g->flags & SVDAG_GPU_VALUE) && g->channel_count == f->stream_info.channel_count;
        uint32_t size = f->stream_info.element_size / f->stream_info.channel_count;
        for (uint32_t c = 0; ok && c < f->stream_info.channel_count; c++) {
            uint32_t want = 0;
            memcpy(&want, element + c * size, size);
            ok = g->c[c] == want;
        }
        if (!ok) report("value", q, "the decoded element differs");
    }
    free(rs);
}

typedef struct collected {
    uint32_t *xyz;
    size_t n, cap;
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
    return 0;
}

/* Every voxel of every part at the voxel level, every level_stride-th one
 * at every level too (0: none), and random points in and around each
 * part's grid, in batches. */
static size_t check_queries(gpu_file *f, size_t level_stride, uint64_t seed) {
    size_t cap = 1 << 20, n = 0, total = 0;
    svdag_gpu_query *qs = malloc(cap * sizeof *qs);
    for (uint32_t p = 0; p < f->info.part_count; p++) {
        svdag_part_info pi = {.struct_size = sizeof pi};
        svdag_reader_part(f->reader, p, &pi);
        collected c = {0};
        svdag_reader_foreach_voxel(f->reader, p, collect, &c);
        for (size_t i = 0; i < c.n + 4000; i++) {
            uint32_t lo = level_stride && i % level_stride == 0 ? 0 : pi.depth;
            for (uint32_t level = lo; level <= pi.depth; level++) {
                svdag_gpu_query *q = &qs[n++];
                if (i < c.n) {
                    q->x = c.xyz[3 * i];
                    q->y = c.xyz[3 * i + 1];
                    q->z = c.xyz[3 * i + 2];
                } else {
                    uint32_t extent = (1u << pi.depth) + 2;
                    q->x = (uint32_t)(test_rand(&seed) % extent);
                    q->y = (uint32_t)(test_rand(&seed) % extent);
                    q->z = (uint32_t)(test_rand(&seed) % extent);
                }
                q->part_level = p | (level == pi.depth ? SVDAG_GPU_LEVEL_VOXEL : level) << 24;
                if (n == cap) {
                    run_and_compare(f, qs, n);
                    total += n;
                    n = 0;
                }
            }
        }
        free(c.xyz);
    }
    run_and_compare(f, qs, n);
    total += n;
    free(qs);
    return total;
}

/* Every element of the first stream decoded on the device. */
static size_t check_decode(gpu_file *f) {
    if (!f->info.attribute_stream_count) return 0;
    uint64_t n = f->stream_info.element_count;
    uint32_t ch = f->stream_info.channel_count;
    uint32_t *values = malloc((size_t)(n + 1) * ch * 4);
    uint32_t *ok = malloc((size_t)(n + 1) * 4);
    /* One past the end must come back as absent [ATTR-001]. */
    CHECK(svdag_gpu_run_decode(gpu, f->buffer, f->stream, 0, n + 1, ch, values, ok, NULL) ==
          SVDAG_OK);
    uint8_t *all = malloc((size_t)(n ? n : 1) * f->stream_info.element_size);
    CHECK_RESULT(svdag_reader_attribute_range(f->reader, f->stream_info.stream, 0, n, all,
                                              (size_t)n * f->stream_info.element_size),
                 SVDAG_OK);
    uint32_t size = f->stream_info.element_size / ch;
    long long bad = 0;
    for (uint64_t i = 0; i < n; i++) {
        int same = ok[i] == 1;
        for (uint32_t c = 0; c < ch; c++) {
            uint32_t want = 0;
            memcpy(&want, all + i * f->stream_info.element_size + c * size, size);
            same = same && values[i * ch + c] == want;
        }
        if (!same && bad++ < 5) {
            uint32_t want[3] = {0, 0, 0};
            for (uint32_t c = 0; c < ch && c < 3; c++)
                memcpy(&want[c], all + i * f->stream_info.element_size + c * size, size);
            fprintf(stderr,
                    "stream kind %u element %llu: device %u %u %u (ok %u), libsvdag %u %u %u\n",
                    f->stream.kind, (unsigned long long)i, values[i * ch],
                    ch > 1 ? values[i * ch + 1] : 0, ch > 2 ? values[i * ch + 2] : 0, ok[i],
                    want[0], want[1], want[2]);
        }
    }
    CHECK(bad == 0);
    CHECK(ok[n] == 0);
    free(values);
    free(ok);
    free(all);
    return (size_t)n;
}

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
                    rgb[3 * k] = (uint8_t)(xyz[3 * k] * 5);
                    rgb[3 * k + 1] = (uint8_t)(xyz[3 * k + 1] * 3 + (k % 5));
                    rgb[3 * k + 2] = (uint8_t)test_rand(seed);
                    k++;
                }
    }
    return k;
}

static void *build(svdag_builder_options *o, uint64_t *seed, int parts, int zstd,
                   size_t *out_size) {
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(o, &b), SVDAG_OK);
    if (!b) return NULL;
    for (int p = 0; p < parts; p++) {
        uint32_t depth = p == 1 && o->depth > 4 ? o->depth - 2 : o->depth, id = 0;
        CHECK_RESULT(svdag_builder_add_part(b, depth, &id), SVDAG_OK);
        if (p == 2) continue; /* an empty part */
        size_t n = 3000;
        uint32_t *xyz = malloc(n * 12);
        uint8_t *rgb = malloc(n * 3);
        size_t got = random_scene(seed, depth, n, xyz, rgb);
        CHECK_RESULT(
            svdag_builder_add_voxels(b, id, xyz, o->attribute.channel_count ? rgb : NULL, got),
            SVDAG_OK);
        free(xyz);
        free(rgb);
    }
    svdag_write_options w = {.struct_size = sizeof w,
                             .codec = zstd ? SVDAG_CODEC_ZSTD : SVDAG_CODEC_NONE,
                             .zstd_level = 3};
    void *data = NULL;
    CHECK_RESULT(svdag_builder_write_memory(b, &w, &data, out_size, NULL), SVDAG_OK);
    svdag_builder_destroy(b);
    return data;
}

static void rgb_format(svdag_builder_options *o) {
    o->attribute.channel_count = 3;
    o->attribute.channel_type = SVDAG_CHANNEL_U8;
    o->attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
}

static void vulkan_queries_match_libsvdag_in_every_mode(void) {
    static const int modes[][2] = {{SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LEAF},
                                   {SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LOD},
                                   {SVDAG_COUNTERS_PER_POINTER, SVDAG_ATTRIBUTES_LEAF},
                                   {SVDAG_COUNTERS_PER_POINTER, SVDAG_ATTRIBUTES_LOD},
                                   {SVDAG_COUNTERS_NONE, SVDAG_ATTRIBUTES_LEAF}};
    uint64_t seed = 41;
    size_t queries = 0;
    for (size_t m = 0; m < sizeof modes / sizeof *modes; m++)
        for (int zstd = 0; zstd < 2; zstd++) {
            svdag_builder_options o = {.struct_size = sizeof o};
            svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
            o.color = &o_color;
            o.depth = m == 0 && zstd ? 3 : 9;
            o.counters = (svdag_counter_mode)modes[m][0];
            o.attribute_mode = (svdag_attribute_mode)modes[m][1];
            if (o.counters != SVDAG_COUNTERS_NONE) rgb_format(&o);
            size_t size = 0;
            void *data = build(&o, &seed, 3, zstd, &size);
            gpu_file f;
            if (data && gpu_file_open(&f, data, size)) {
                queries += check_queries(&f, 1, seed);
                gpu_file_close(&f);
            }
            free(data);
        }
    printf("     %zu queries agree with libsvdag on %s\n", queries, svdag_gpu_device_name(gpu));
    CHECK(mismatches == 0);
}

static void vulkan_decodes_every_codec_like_libsvdag(void) {
    static const svdag_color_codec codecs[] = {SVDAG_COLOR_RAW, SVDAG_COLOR_LEGACY_IB,
                                               SVDAG_COLOR_FIXED_IA, SVDAG_COLOR_NATIVE};
    uint64_t seed = 43;
    size_t elements = 0;
    for (size_t c = 0; c < sizeof codecs / sizeof *codecs; c++)
        for (int variant = 0; variant < 3; variant++) {
            svdag_builder_options o = {.struct_size = sizeof o};
            svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
            o.color = &o_color;
            o.depth = 8;
            o.counters = variant == 1 ? SVDAG_COUNTERS_PER_POINTER : SVDAG_COUNTERS_PER_NODE;
            o.attribute_mode = variant == 1 ? SVDAG_ATTRIBUTES_LOD : SVDAG_ATTRIBUTES_LEAF;
            rgb_format(&o);
            o_color.codec = codecs[c];
            o_color.max_error = 0.04;
            o_color.bits_per_weight = (uint32_t)(variant + 2);
            if (variant == 2 && codecs[c] != SVDAG_COLOR_RAW) {
                o_color.chunk_elements = 16384;
                o_color.chunk_zstd_level = 3;
            }
            size_t size = 0;
            void *data = build(&o, &seed, 1, variant == 1, &size);
            gpu_file f;
            if (data && gpu_file_open(&f, data, size)) {
                elements += check_decode(&f);
                check_queries(&f, 0, seed);
                gpu_file_close(&f);
            }
            free(data);
        }
    printf("     %zu elements of raw, legacy-ib, fixed-ia and native streams agree\n", elements);
    CHECK(mismatches == 0);
}

static void vulkan_matches_libsvdag_on_shared_vox_files(void) {
    DIR *dir = opendir(SVDAG_SHARED_DATA "/vox");
    if (!dir) return;
    struct dirent *ent;
    int files = 0;
    size_t queries = 0;
    while ((ent = readdir(dir))) {
        size_t len = strlen(ent->d_name);
        if (len < 5 || strcmp(ent->d_name + len - 4, ".vox") != 0) continue;
        char path[1024];
        svdag_error err_error;
        snprintf(path, sizeof path, "%s/vox/%s", SVDAG_SHARED_DATA, ent->d_name);
        svdag_vox_scene *scene = NULL;
        if (svdag_vox_load_file(path, NULL, &scene, &err_error) != SVDAG_OK) continue;
        size_t n = scene->voxel_count;
        uint32_t *xyz = malloc((n ? n : 1) * 12);
        uint8_t *rgba = malloc((n ? n : 1) * 4), *rgb = malloc((n ? n : 1) * 3);
        svdag_vox_scene_pack(scene, xyz, rgba);
        uint32_t extent = 0, depth = 2;
        for (size_t i = 0; i < 3 * n; i++) extent = xyz[i] > extent ? xyz[i] : extent;
        while ((1u << depth) <= extent) depth++;
        for (size_t i = 0; i < n; i++) memcpy(rgb + 3 * i, rgba + 4 * i, 3);
        svdag_builder_options o = {.struct_size = sizeof o};
        svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
        o.color = &o_color;
        o.depth = depth;
        o.counters = files % 2 ? SVDAG_COUNTERS_PER_POINTER : SVDAG_COUNTERS_PER_NODE;
        o.attribute_mode = files % 2 ? SVDAG_ATTRIBUTES_LOD : SVDAG_ATTRIBUTES_LEAF;
        rgb_format(&o);
        size_t size = 0;
        void *data = test_build_file(&o, xyz, rgb, n, &size);
        gpu_file f;
        if (data && gpu_file_open(&f, data, size)) {
            queries += check_queries(&f, 8, 7);
            gpu_file_close(&f);
        }
        files++;
        free(data);
        free(xyz);
        free(rgba);
        free(rgb);
        svdag_vox_scene_destroy(scene);
    }
    closedir(dir);
    printf("     %d files, %zu queries agree\n", files, queries);
    CHECK(files > 0);
    CHECK(mismatches == 0);
}

/* The device's image and the C build of the same ray caster: the attribute
 * index hit per pixel agrees almost everywhere (float rounding may differ
 * at silhouettes and voxel edges between compilers), and where both hit the
 * same voxel the colour is within 1 of 255. */
static void vulkan_render_matches_the_c_ray_caster(void) {
    uint64_t seed = 45;
    svdag_builder_options o = {.struct_size = sizeof o};
    svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
    o.color = &o_color;
    o.depth = 7;
    rgb_format(&o);
    size_t size = 0;
    void *data = build(&o, &seed, 1, 0, &size);
    gpu_file f;
    if (!data || !gpu_file_open(&f, data, size)) {
        free(data);
        return;
    }
    uint32_t w = 96, h = 80;
    svdag_gpu_camera cam;
    gpu_orbit_camera(o.depth, 30, 20, 1.5f, 45, 1, w, h, &cam);
    uint8_t *rgba8 = malloc((size_t)w * h * 4);
    float *rgbaf = malloc((size_t)w * h * 16);
    uint64_t *index = malloc((size_t)w * h * 8);
    CHECK(svdag_gpu_render(gpu, f.buffer, 0, f.stream, &cam, rgbaf, rgba8, index, NULL) ==
          SVDAG_OK);
    svdag_dag dag = svdag_dag_load(f.image.data);
    svdag_part part = svdag_part_load(f.image.data, &dag, 0);
    svdag_stream s = svdag_stream_find(f.image.data, &dag, f.stream.kind, f.stream.param);
    svdag_camera c;
    memcpy(c.eye, cam.eye, sizeof c.eye);
    memcpy(c.forward, cam.forward, sizeof c.forward);
    memcpy(c.right, cam.right, sizeof c.right);
    memcpy(c.up, cam.up, sizeof c.up);
    memcpy(c.light, cam.light, sizeof c.light);
    c.width = w;
    c.height = h;
    c.max_steps = cam.max_steps;
    size_t same = 0, hits = 0, colour_off = 0;
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++) {
            svdag_pixel p = svdag_render_pixel(f.image.data, &dag, &part, &s, &c, x, y);
            size_t at = (size_t)y * w + x;
            uint64_t want = p.hit ? p.index : UINT64_MAX;
            hits += p.hit;
            if (want == index[at]) {
                same++;
                for (int k = 0; k < 3; k++) {
                    int d = (int)((p.rgba8 >> (8 * k)) & 255u) - (int)rgba8[4 * at + (size_t)k];
                    if (d > 1 || d < -1) colour_off++;
                }
            }
        }
    printf("     %ux%u: %zu pixels hit, %zu of %u agree, %zu channels off by more than 1\n", w, h,
           hits, same, w * h, colour_off);
    CHECK(hits > w * h / 20);
    CHECK(same >= (size_t)w * h * 99 / 100);
    CHECK(colour_off <= (size_t)w * h / 100);
    free(rgba8);
    free(rgbaf);
    free(index);
    gpu_file_close(&f);
    free(data);
}

/* A raw stream of 16 f32 channels over 2.2 M voxels is a 141 MB section:
 * beyond one storage-buffer binding on lavapipe (128 MiB), so it only
 * decodes right if the shaders address it as a whole (device addresses). */
/* svdag_gpu_options grows as svdag.h's options do: an unsized struct is
 * refused before any device is touched, a later header's larger struct is
 * read when its extra bytes are zero and refused when it sets options this
 * runner lacks. */
static void vulkan_options_are_sized_by_the_caller(void) {
    char message[512] = "";
    svdag_gpu *other = (svdag_gpu *)message; /* must be overwritten */
    svdag_gpu_options zeroed;
    memset(&zeroed, 0, sizeof zeroed);
    CHECK(svdag_gpu_create(&zeroed, &other, message, sizeof message) == SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(other == NULL);
    CHECK(strstr(message, "struct_size") != NULL);
    struct {
        svdag_gpu_options options;
        uint64_t later_option;
    } grown;
    memset(&grown, 0, sizeof grown);
    svdag_gpu_options_init(&grown.options);
    grown.options.struct_size = (uint32_t)sizeof grown;
    grown.later_option = 1;
    CHECK(svdag_gpu_create(&grown.options, &other, message, sizeof message) ==
          SVDAG_GPU_ERR_NO_FEATURE);
    CHECK(other == NULL);
    grown.later_option = 0;
    grown.options.validation = 1;
    CHECK(svdag_gpu_create(&grown.options, &other, message, sizeof message) == SVDAG_OK);
    svdag_gpu_destroy(other);
}

static void vulkan_reads_a_section_beyond_128_mib(void) {
    const size_t n = 2200000;
    svdag_builder_options o = {.struct_size = sizeof o};
    svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
    o.color = &o_color;
    o.depth = 8;
    o.attribute.channel_count = 16;
    o.attribute.channel_type = SVDAG_CHANNEL_F32;
    o.attribute.semantic = SVDAG_SEMANTIC_GENERIC;
    uint32_t *xyz = malloc(n * 12);
    float *attr = malloc(n * 64);
    /* A dense block of the 256^3 grid in Morton order, so the builder's
     * sort is cheap; each voxel's channels encode its position. */
    for (size_t i = 0; i < n; i++) {
        uint32_t x, y, z;
        svdag_morton_decode(i, &x, &y, &z);
        xyz[3 * i] = x;
        xyz[3 * i + 1] = y;
        xyz[3 * i + 2] = z;
        for (int c = 0; c < 16; c++) attr[16 * i + (size_t)c] = (float)i + (float)c * 0.25f;
    }
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, xyz, attr, n), SVDAG_OK);
    free(attr);
    void *data = NULL;
    size_t size = 0;
    svdag_write_options wo = {.struct_size = sizeof wo, .codec = SVDAG_CODEC_NONE};
    CHECK_RESULT(svdag_builder_write_memory(b, &wo, &data, &size, NULL), SVDAG_OK);
    svdag_builder_destroy(b);
    gpu_file f;
    if (!data || !gpu_file_open(&f, data, size)) {
        free(xyz);
        free(data);
        return;
    }
    svdag_section_info si = {.struct_size = sizeof si};
    uint64_t largest = 0;
    for (uint32_t i = 0; i < f.info.section_count; i++)
        if (svdag_reader_section(f.reader, i, &si) == SVDAG_OK && si.decoded_length > largest)
            largest = si.decoded_length;
    printf("     largest section %.1f MiB\n", (double)largest / 1048576.0);
    CHECK(largest > 128ull << 20);
    /* Decode the last 100000 elements (all past 128 MiB) and query the last
     * voxels' values through the geometry. */
    uint64_t first = n - 100000, count = 100000;
    uint32_t *values = malloc(count * 16 * 4);
    CHECK(svdag_gpu_run_decode(gpu, f.buffer, f.stream, first, count, 16, values, NULL, NULL) ==
          SVDAG_OK);
    long long bad = 0;
    for (uint64_t i = 0; i < count; i++)
        for (int c = 0; c < 16; c++) {
            float want = (float)(first + i) + (float)c * 0.25f, got;
            memcpy(&got, &values[i * 16 + (size_t)c], 4);
            if (got != want) bad++;
        }
    CHECK(bad == 0);
    svdag_gpu_query qs[1000];
    for (int i = 0; i < 1000; i++) {
        size_t k = n - 1 - (size_t)i * 37;
        qs[i].x = xyz[3 * k];
        qs[i].y = xyz[3 * k + 1];
        qs[i].z = xyz[3 * k + 2];
        qs[i].part_level = SVDAG_GPU_LEVEL_VOXEL << 24;
    }
    run_and_compare(&f, qs, 1000);
    CHECK(mismatches == 0);
    free(values);
    free(xyz);
    gpu_file_close(&f);
    free(data);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"vulkan_queries_match_libsvdag_in_every_mode",
         vulkan_queries_match_libsvdag_in_every_mode},
        {"vulkan_decodes_every_codec_like_libsvdag", vulkan_decodes_every_codec_like_libsvdag},
        {"vulkan_matches_libsvdag_on_shared_vox_files",
         vulkan_matches_libsvdag_on_shared_vox_files},
        {"vulkan_render_matches_the_c_ray_caster", vulkan_render_matches_the_c_ray_caster},
        {"vulkan_reads_a_section_beyond_128_mib", vulkan_reads_a_section_beyond_128_mib},
        {"vulkan_options_are_sized_by_the_caller", vulkan_options_are_sized_by_the_caller},
    };
    if (argc > 1 && !strcmp(argv[1], "vulkan_matches_libsvdag_on_shared_vox_files")) {
        DIR *dir = opendir(SVDAG_SHARED_DATA "/vox");
        if (!dir) {
            printf("SKIP: %s/vox is absent\n", SVDAG_SHARED_DATA);
            return 77;
        }
        closedir(dir);
    }
    return test_vulkan_main(argc, argv, tests, sizeof tests / sizeof *tests, &gpu);
}
