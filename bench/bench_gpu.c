/*
 * bench_gpu - the Vulkan decoders against the C reference in the same run.
 *
 *   bench_gpu FILE [--queries N] [--repeat R] [--frames F] [--size S]
 *             [--yaw D] [--pitch D] [--distance X] [--up y|z]
 *
 * Prints one line per figure, `name value unit`, for:
 *   - point queries (voxel found + attribute index + colour): N random
 *     queries, half of them existing voxels, in random order; the device
 *     (dispatch time, upload excluded), libsvdag's batch calls
 *     (svdag_reader_attribute_index_batch + svdag_reader_attribute_batch,
 *     one thread) and the C build of shaders/svdag_decode.h (one query at a
 *     time, one thread);
 *   - colour decodes of every stream in FILE (all elements, in order): the
 *     device, libsvdag's svdag_reader_attribute_range (on a freshly opened
 *     reader each time) and svdag_reader_attribute_batch (every index, in
 *     order), and the C build of the header (one element at a time);
 *   - the ray caster at S x S (default 512): device and C build, ms/frame.
 * Best of R repeats (default 3). The device is whatever svdag_gpu picks
 * (pin lavapipe with VK_DRIVER_FILES).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "gpu_output.h"
#include "svdag.h"
#include "svdag_decode.h"
#include "svdag_gpu.h"
#include "svdag_gpu_image.h"

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static uint64_t rng(uint64_t *s) {
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

typedef struct voxels {
    uint32_t *xyz;
    size_t n, cap;
} voxels;

static int collect(void *user, const uint32_t *xyz, const uint64_t *index, size_t count) {
    (void)index;
    voxels *v = user;
    if (v->n + count > v->cap) {
        v->cap = (v->n + count) * 2;
        v->xyz = realloc(v->xyz, v->cap * 12);
    }
    memcpy(v->xyz + 3 * v->n, xyz, count * 12);
    v->n += count;
    return 0;
}

static const char *kind_name(uint32_t kind) {
    switch (kind) {
    case SVDAG_DEC_STREAM_RAW: return "raw";
    case SVDAG_DEC_STREAM_LEGACY_IB: return "legacy-ib";
    case SVDAG_DEC_STREAM_FIXED_IA: return "fixed-ia";
    case SVDAG_DEC_STREAM_NATIVE: return "native";
    }
    return "unknown";
}

static uint32_t kind_of(svdag_color_codec c) {
    switch (c) {
    case SVDAG_COLOR_LEGACY_IB: return SVDAG_DEC_STREAM_LEGACY_IB;
    case SVDAG_COLOR_FIXED_IA: return SVDAG_DEC_STREAM_FIXED_IA;
    case SVDAG_COLOR_NATIVE: return SVDAG_DEC_STREAM_NATIVE;
    default: return SVDAG_DEC_STREAM_RAW;
    }
}

static volatile uint64_t sink;

/* The command line. */
typedef struct bench_args {
    const char *path;
    size_t queries;
    int repeat, frames;
    uint32_t size, up;
    float yaw, pitch, distance;
} bench_args;

static int parse_args(int argc, char **argv, bench_args *a) {
    if (argc < 2) {
        fprintf(stderr, "usage: bench_gpu FILE [--queries N] [--repeat R] [--frames F] [--size S] "
                        "[--yaw D] [--pitch D] [--distance X] [--up y|z]\n");
        return 1;
    }
    *a = (bench_args){.path = argv[1],
                      .queries = 1u << 21,
                      .repeat = 3,
                      .frames = 3,
                      .size = 512,
                      .up = 1,
                      .yaw = 215,
                      .pitch = 25,
                      .distance = 2.0f};
    for (int i = 2; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--queries"))
            a->queries = strtoull(argv[i + 1], NULL, 10);
        else if (!strcmp(argv[i], "--repeat"))
            a->repeat = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--frames"))
            a->frames = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--size"))
            a->size = (uint32_t)atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--yaw"))
            a->yaw = strtof(argv[i + 1], NULL);
        else if (!strcmp(argv[i], "--pitch"))
            a->pitch = strtof(argv[i + 1], NULL);
        else if (!strcmp(argv[i], "--distance"))
            a->distance = strtof(argv[i + 1], NULL);
        else if (!strcmp(argv[i], "--up"))
            a->up = argv[i + 1][0] == 'z' ? 2 : 1;
    }
    if (a->repeat < 1) a->repeat = 1;
    if (a->frames < 1) a->frames = 1;
    return 0;
}

/* The file in memory, its reader, its GPU image on the device, and the
 * header decoder's view of the same image. */
typedef struct bench_scene {
    uint8_t *file;
    size_t file_size;
    svdag_reader *reader;
    svdag_info info;
    svdag_part_info part_info;
    svdag_gpu_image image;
    svdag_gpu *gpu;
    svdag_gpu_buffer *buffer;
    svdag_dag dag;
    svdag_part part;
} bench_scene;

/* Returns 0 or the exit code after printing why. */
static int open_scene(const char *path, bench_scene *b) {
    memset(b, 0, sizeof *b);
    FILE *f = fopen(path, "rb");
    if (!f) {
        perror(path);
        return 2;
    }
    fseek(f, 0, SEEK_END);
    b->file_size = (size_t)ftell(f);
    fseek(f, 0, SEEK_SET);
    b->file = malloc(b->file_size);
    if (!b->file || fread(b->file, 1, b->file_size, f) != b->file_size) {
        fprintf(stderr, "cannot read %s\n", path);
        return 2;
    }
    fclose(f);
    svdag_error e;
    if (svdag_reader_open_memory(b->file, b->file_size, NULL, &b->reader, &e)) {
        fprintf(stderr, "%s: %s\n", path, e.message);
        return 3;
    }
    if (svdag_gpu_image_build(b->reader, b->file, b->file_size, &b->image, &e)) {
        fprintf(stderr, "image: %s\n", e.message);
        return 3;
    }
    b->info = (svdag_info){.struct_size = sizeof b->info};
    svdag_reader_info(b->reader, &b->info);
    b->part_info = (svdag_part_info){.struct_size = sizeof b->part_info};
    svdag_reader_part(b->reader, 0, &b->part_info);
    char message[512];
    svdag_gpu_options go;
    svdag_gpu_options_init(&go);
    svdag_result gs = svdag_gpu_create(&go, &b->gpu, message, sizeof message);
    if (gs) {
        fprintf(stderr, "no device: %s\n", message);
        return 5;
    }
    if (svdag_gpu_upload(b->gpu, b->image.data, b->image.size, &b->buffer)) {
        fprintf(stderr, "upload: %s\n", svdag_gpu_message(b->gpu));
        return 4;
    }
    b->dag = svdag_dag_load(b->image.data);
    b->part = svdag_part_load(b->image.data, &b->dag, 0);
    return 0;
}

static void close_scene(bench_scene *b) {
    svdag_gpu_buffer_destroy(b->buffer);
    svdag_gpu_destroy(b->gpu);
    svdag_gpu_image_free(&b->image);
    svdag_reader_close(b->reader);
    free(b->file);
}

/* Half of the queries at voxels of the file, half anywhere in its grid. */
static void make_queries(const bench_scene *b, size_t nq, uint32_t *xyz, svdag_gpu_query *qs) {
    voxels vs = {0};
    svdag_reader_foreach_voxel(b->reader, 0, collect, &vs);
    uint64_t seed = 1;
    for (size_t i = 0; i < nq; i++) {
        if (i % 2 == 0 && vs.n) {
            size_t k = (size_t)(rng(&seed) % vs.n);
            memcpy(xyz + 3 * i, vs.xyz + 3 * k, 12);
        } else {
            for (int a = 0; a < 3; a++)
                xyz[3 * i + a] = (uint32_t)(rng(&seed) % (1ull << b->part_info.depth));
        }
        qs[i].x = xyz[3 * i];
        qs[i].y = xyz[3 * i + 1];
        qs[i].z = xyz[3 * i + 2];
        qs[i].part_level = SVDAG_GPU_LEVEL_VOXEL << 24;
    }
}

/* Point queries: the device against libsvdag's batch calls and the C
 * header decoder, and the device's answers checked against libsvdag's. */
static int bench_queries(const bench_scene *b, const bench_args *a, svdag_gpu_stream stream0,
                         const svdag_attribute_stream_info *s0, int have_stream) {
    size_t nq = a->queries;
    uint32_t *xyz = malloc(nq * 12);
    svdag_gpu_query *qs = malloc(nq * sizeof *qs);
    make_queries(b, nq, xyz, qs);
    svdag_gpu_query_result *rs = malloc(nq * sizeof *rs);
    uint64_t *index = malloc(nq * 8), *found_index = malloc(nq * 8);
    uint8_t *colours = malloc(nq * (have_stream ? s0->element_size : 1));
    double best_gpu = 1e30, best_lib = 1e30, best_hdr = 1e30;
    for (int rep = 0; rep < a->repeat; rep++) {
        double t = 0;
        if (svdag_gpu_run_queries(b->gpu, b->buffer, stream0, qs, nq, rs, &t)) {
            fprintf(stderr, "queries: %s\n", svdag_gpu_message(b->gpu));
            return 4;
        }
        if (t < best_gpu) best_gpu = t;
        double t0 = now();
        svdag_reader_attribute_index_batch(b->reader, 0, xyz, nq, index);
        size_t nf = 0;
        for (size_t i = 0; i < nq; i++)
            if (index[i] != UINT64_MAX) found_index[nf++] = index[i];
        if (have_stream)
            svdag_reader_attribute_batch(b->reader, s0->stream, found_index, nf, colours,
                                         nf * s0->element_size);
        double t1 = now() - t0;
        if (t1 < best_lib) best_lib = t1;
        svdag_stream hs = svdag_stream_find(b->image.data, &b->dag, stream0.kind, 0);
        t0 = now();
        uint64_t acc = 0;
        for (size_t i = 0; i < nq; i++) {
            svdag_node nd = svdag_node_at(b->image.data, &b->dag, &b->part, xyz[3 * i],
                                          xyz[3 * i + 1], xyz[3 * i + 2], b->part.depth, 1);
            if (nd.found) {
                svdag_value v = svdag_stream_decode(b->image.data, &hs, nd.index);
                acc += v.c[0] + nd.index;
            }
        }
        sink = acc;
        t1 = now() - t0;
        if (t1 < best_hdr) best_hdr = t1;
    }
    /* The device's answers must be the reference's. */
    size_t wrong = 0;
    for (size_t i = 0; i < nq; i++) {
        uint64_t want = index[i];
        uint64_t got = (rs[i].flags & SVDAG_GPU_FOUND) ? rs[i].index : UINT64_MAX;
        if (want != got) wrong++;
    }
    printf("queries_count %zu queries\n", nq);
    printf("queries_wrong %zu queries\n", wrong);
    printf("queries_device %.3f Mq/s\n", (double)nq / best_gpu * 1e-6);
    printf("queries_libsvdag_batch %.3f Mq/s\n", (double)nq / best_lib * 1e-6);
    printf("queries_header_c %.3f Mq/s\n", (double)nq / best_hdr * 1e-6);
    printf("queries_ratio_device_to_libsvdag %.3f x\n", best_lib / best_gpu);
    return 0;
}

/* One colour stream decoded whole: the device against libsvdag's range
 * and batch calls and the C header decoder. */
static int bench_decode_stream(const bench_scene *b, const bench_args *a, uint32_t k) {
    svdag_attribute_stream_info si = {.struct_size = sizeof si};
    if (svdag_reader_attribute_stream(b->reader, k, &si)) return 0;
    svdag_gpu_stream st = {kind_of(si.color_codec), si.stream};
    uint64_t n = si.element_count;
    uint32_t ch = si.channel_count;
    uint32_t *vals = malloc((size_t)n * ch * 4);
    uint8_t *ref = malloc((size_t)n * si.element_size);
    svdag_stream hs = svdag_stream_find(b->image.data, &b->dag, st.kind, st.param);
    double bg = 1e30, bl = 1e30, bh = 1e30, bb = 1e30;
    uint64_t *all = malloc((size_t)n * 8);
    for (uint64_t i = 0; i < n; i++) all[i] = i;
    for (int rep = 0; rep < a->repeat; rep++) {
        double t = 0;
        if (svdag_gpu_run_decode(b->gpu, b->buffer, st, 0, n, ch, vals, NULL, &t)) {
            fprintf(stderr, "decode: %s\n", svdag_gpu_message(b->gpu));
            return 4;
        }
        if (t < bg) bg = t;
        /* A fresh reader each time: libsvdag keeps what it decoded. */
        svdag_reader *fresh = NULL;
        svdag_error e;
        if (svdag_reader_open_memory(b->file, b->file_size, NULL, &fresh, &e)) return 3;
        double t0 = now();
        svdag_reader_attribute_range(fresh, si.stream, 0, n, ref, (size_t)n * si.element_size);
        double t1 = now() - t0;
        svdag_reader_close(fresh);
        t0 = now();
        svdag_reader_attribute_batch(b->reader, si.stream, all, (size_t)n, ref,
                                     (size_t)n * si.element_size);
        double tb = now() - t0;
        if (tb < bb) bb = tb;
        if (t1 < bl) bl = t1;
        t0 = now();
        uint64_t acc = 0;
        for (uint64_t i = 0; i < n; i++) acc += svdag_stream_decode(b->image.data, &hs, i).c[0];
        sink = acc;
        t1 = now() - t0;
        if (t1 < bh) bh = t1;
    }
    size_t bad = 0;
    for (uint64_t i = 0; i < n && si.channel_type == SVDAG_CHANNEL_U8; i++)
        for (uint32_t c = 0; c < ch; c++)
            if (vals[i * ch + c] != ref[i * ch + c]) bad++;
    const char *name = kind_name(st.kind);
    printf("decode_%s_elements %llu elements\n", name, (unsigned long long)n);
    printf("decode_%s_wrong %zu channels\n", name, bad);
    printf("decode_%s_device %.3f Melem/s\n", name, (double)n / bg * 1e-6);
    printf("decode_%s_libsvdag_range %.3f Melem/s\n", name, (double)n / bl * 1e-6);
    printf("decode_%s_libsvdag_batch %.3f Melem/s\n", name, (double)n / bb * 1e-6);
    printf("decode_%s_header_c %.3f Melem/s\n", name, (double)n / bh * 1e-6);
    printf("decode_%s_ratio_device_to_libsvdag %.3f x\n", name, bl / bg);
    free(vals);
    free(ref);
    free(all);
    return 0;
}

/* The ray caster: frames on the device against the C header's per-pixel
 * renderer on the same camera. */
static int bench_render(const bench_scene *b, const bench_args *a, svdag_gpu_stream stream0) {
    uint32_t size = a->size;
    svdag_gpu_camera cam;
    gpu_orbit_camera(b->part_info.depth, a->yaw, a->pitch, a->distance, 40, a->up, size, size,
                     &cam);
    double bg = 1e30;
    for (int fr = 0; fr < a->frames; fr++) {
        double t = 0;
        if (svdag_gpu_render(b->gpu, b->buffer, 0, stream0, &cam, NULL, NULL, NULL, &t)) {
            fprintf(stderr, "render: %s\n", svdag_gpu_message(b->gpu));
            return 4;
        }
        if (t < bg) bg = t;
    }
    svdag_camera c;
    memcpy(c.eye, cam.eye, sizeof c.eye);
    memcpy(c.forward, cam.forward, sizeof c.forward);
    memcpy(c.right, cam.right, sizeof c.right);
    memcpy(c.up, cam.up, sizeof c.up);
    memcpy(c.light, cam.light, sizeof c.light);
    c.width = c.height = size;
    c.max_steps = cam.max_steps;
    svdag_stream hs = svdag_stream_find(b->image.data, &b->dag, stream0.kind, 0);
    double bh = 1e30;
    uint64_t steps = 0, hits = 0;
    for (int fr = 0; fr < (a->frames < 2 ? a->frames : 2); fr++) {
        double t0 = now();
        steps = hits = 0;
        for (uint32_t y = 0; y < size; y++)
            for (uint32_t x = 0; x < size; x++) {
                svdag_pixel p = svdag_render_pixel(b->image.data, &b->dag, &b->part, &hs, &c, x, y);
                steps += p.steps;
                hits += p.hit;
            }
        double t1 = now() - t0;
        if (t1 < bh) bh = t1;
    }
    printf("render_size %u pixels\n", size);
    printf("render_hit_pixels %llu pixels\n", (unsigned long long)hits);
    printf("render_mean_steps %.1f cubes/ray\n", (double)steps / ((double)size * size));
    printf("render_device %.1f ms/frame\n", bg * 1e3);
    printf("render_header_c %.1f ms/frame\n", bh * 1e3);
    printf("render_ratio_device_to_c %.3f x\n", bh / bg);
    return 0;
}

int main(int argc, char **argv) {
    bench_args args;
    int code = parse_args(argc, argv, &args);
    if (code) return code;
    bench_scene scene;
    code = open_scene(args.path, &scene);
    if (code) return code;
    printf("device %s\n", svdag_gpu_device_name(scene.gpu));
    printf("file_voxels %llu count\n", (unsigned long long)scene.info.voxel_count);
    printf("file_depth %u levels\n", scene.info.depth);
    svdag_attribute_stream_info s0 = {.struct_size = sizeof s0};
    int have_stream = scene.info.attribute_stream_count > 0 &&
                      svdag_reader_attribute_stream(scene.reader, 0, &s0) == SVDAG_OK;
    svdag_gpu_stream stream0 = {have_stream ? kind_of(s0.color_codec) : 0, 0};
    code = bench_queries(&scene, &args, stream0, &s0, have_stream);
    for (uint32_t k = 0; !code && k < scene.info.attribute_stream_count; k++)
        code = bench_decode_stream(&scene, &args, k);
    if (!code) code = bench_render(&scene, &args, stream0);
    if (code) return code;
    close_scene(&scene);
    return 0;
}
