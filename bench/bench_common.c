/*
 * bench_common.c - shared helpers of the benchmarks (see bench_common.h).
 */
#include "bench_common.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "scene_procedural.h"

#ifdef BENCH_HAVE_VOX
#include "svdag_vox.h"
#endif

double bench_now(void) {
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return (double)now.tv_sec + (double)now.tv_nsec * 1e-9;
}

uint64_t bench_random(uint64_t *state) {
    uint64_t z = (*state += 0x9e3779b97f4a7c15u);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
    return z ^ (z >> 31);
}

void bench_decode_codes(const uint64_t *codes, size_t count, uint32_t *out_xyz) {
    for (size_t i = 0; i < count; ++i) {
        out_xyz[3 * i] = bench_compact_bits(codes[i]);
        out_xyz[3 * i + 1] = bench_compact_bits(codes[i] >> 1);
        out_xyz[3 * i + 2] = bench_compact_bits(codes[i] >> 2);
    }
}

static int voxels_reserve(bench_voxels *v, size_t extra, int with_colors) {
    size_t need = v->count + extra, capacity;
    if (need <= v->capacity) return 0;
    capacity = v->capacity ? v->capacity + v->capacity / 2 : (size_t)1 << 20;
    if (capacity < need) capacity = need;
    {
        uint64_t *codes = realloc(v->codes, capacity * sizeof *codes);
        if (!codes) return -1;
        v->codes = codes;
    }
    if (with_colors) {
        uint8_t *rgb = realloc(v->rgb, capacity * 3);
        if (!rgb) return -1;
        v->rgb = rgb;
    }
    v->capacity = capacity;
    return 0;
}

typedef struct collect_state {
    bench_voxels *voxels;
    int with_colors;
    int failed;
} collect_state;

static int collect_batch(void *user, const uint32_t *xyz, const uint8_t *rgb, size_t count) {
    collect_state *st = user;
    bench_voxels *v = st->voxels;
    if (voxels_reserve(v, count, st->with_colors) != 0) {
        st->failed = 1;
        return 1;
    }
    for (size_t i = 0; i < count; ++i)
        v->codes[v->count + i] = bench_morton(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    if (st->with_colors) memcpy(v->rgb + 3 * v->count, rgb, 3 * count);
    v->count += count;
    return 0;
}

int bench_voxels_procedural(uint32_t depth, uint32_t thread_count, int with_colors,
                            bench_voxels *out) {
    procedural_scene_options options;
    collect_state st;
    procedural_scene_result r;
    memset(out, 0, sizeof *out);
    memset(&options, 0, sizeof options);
    out->depth = depth;
    options.depth = depth;
    options.thread_count = thread_count;
    options.geometry_only = !with_colors;
    st.voxels = out;
    st.with_colors = with_colors;
    st.failed = 0;
    r = procedural_scene_generate_batches(&options, collect_batch, &st);
    if (r != PROCEDURAL_SCENE_OK || st.failed) {
        fprintf(stderr, "bench: generating the scene at depth %u failed: %s\n", depth,
                st.failed ? "out of memory" : procedural_scene_result_string(r));
        bench_voxels_free(out);
        return 1;
    }
    return 0;
}

typedef struct code_and_color {
    uint64_t code;
    uint8_t rgb[3];
} code_and_color;

static int compare_codes(const void *a, const void *b) {
    uint64_t x = ((const code_and_color *)a)->code, y = ((const code_and_color *)b)->code;
    return (x > y) - (x < y);
}

void bench_voxels_sort(bench_voxels *v) {
    code_and_color *items = malloc(v->count * sizeof *items + 1);
    if (!items) {
        fprintf(stderr, "bench: out of memory while sorting\n");
        exit(1);
    }
    for (size_t i = 0; i < v->count; ++i) {
        items[i].code = v->codes[i];
        if (v->rgb) memcpy(items[i].rgb, v->rgb + 3 * i, 3);
    }
    qsort(items, v->count, sizeof *items, compare_codes);
    for (size_t i = 0; i < v->count; ++i) {
        v->codes[i] = items[i].code;
        if (v->rgb) memcpy(v->rgb + 3 * i, items[i].rgb, 3);
    }
    free(items);
}

int bench_voxels_vox(const char *path, int with_colors, bench_voxels *out) {
#ifdef BENCH_HAVE_VOX
    svdag_vox_scene *scene = NULL;
    svdag_error message_error;
    char *message = message_error.message;
    uint32_t *xyz;
    uint8_t *rgba = NULL;
    uint32_t extent = 1;
    svdag_result r = svdag_vox_load_file(path, NULL, &scene, &message_error);
    memset(out, 0, sizeof *out);
    if (r != SVDAG_OK) {
        fprintf(stderr, "bench: %s: %s: %s\n", path, svdag_result_string(r), message);
        return 1;
    }
    xyz = malloc(scene->voxel_count * 3 * sizeof *xyz + 1);
    if (with_colors) rgba = malloc(scene->voxel_count * 4 + 1);
    if (!xyz || (with_colors && !rgba) ||
        voxels_reserve(out, scene->voxel_count, with_colors) != 0 ||
        svdag_vox_scene_pack(scene, xyz, rgba) != SVDAG_OK) {
        fprintf(stderr, "bench: %s: cannot unpack the voxels\n", path);
        free(xyz);
        free(rgba);
        svdag_vox_scene_destroy(scene);
        bench_voxels_free(out);
        return 1;
    }
    for (int axis = 0; axis < 3; ++axis) {
        uint32_t size = (uint32_t)(scene->bbox_max[axis] - scene->bbox_min[axis] + 1);
        if (size > extent) extent = size;
    }
    out->depth = 2;
    while ((1u << out->depth) < extent) ++out->depth;
    for (size_t i = 0; i < scene->voxel_count; ++i) {
        out->codes[i] = bench_morton(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
        if (with_colors) memcpy(out->rgb + 3 * i, rgba + 4 * i, 3);
    }
    out->count = scene->voxel_count;
    free(xyz);
    free(rgba);
    svdag_vox_scene_destroy(scene);
    bench_voxels_sort(out);
    return 0;
#else
    (void)path;
    (void)with_colors;
    memset(out, 0, sizeof *out);
    return 2;
#endif
}

void bench_voxels_shuffle(bench_voxels *v, uint64_t seed) {
    uint64_t state = seed;
    for (size_t i = v->count; i > 1; --i) {
        size_t j = (size_t)(bench_random(&state) % i);
        uint64_t code = v->codes[i - 1];
        v->codes[i - 1] = v->codes[j];
        v->codes[j] = code;
        if (v->rgb) {
            uint8_t rgb[3];
            memcpy(rgb, v->rgb + 3 * (i - 1), 3);
            memcpy(v->rgb + 3 * (i - 1), v->rgb + 3 * j, 3);
            memcpy(v->rgb + 3 * j, rgb, 3);
        }
    }
}

void bench_voxels_free(bench_voxels *v) {
    free(v->codes);
    free(v->rgb);
    memset(v, 0, sizeof *v);
}

static uint64_t status_kib(const char *key) {
    char line[256];
    size_t key_length = strlen(key);
    uint64_t value = 0;
    FILE *f = fopen("/proc/self/status", "r");
    if (!f) return 0;
    while (fgets(line, sizeof line, f)) {
        if (strncmp(line, key, key_length) == 0) {
            value = strtoull(line + key_length, NULL, 10);
            break;
        }
    }
    fclose(f);
    return value * 1024;
}

uint64_t bench_rss_bytes(void) { return status_kib("VmRSS:"); }

uint64_t bench_peak_rss_bytes(void) { return status_kib("VmHWM:"); }

void bench_reset_peak_rss(void) {
    /* "5" resets the high-water mark (Linux 4.0+); harmless if refused. */
    FILE *f = fopen("/proc/self/clear_refs", "w");
    if (f) {
        fputs("5", f);
        fclose(f);
    }
}

size_t bench_parse_list(const char *text, uint32_t *out, size_t max) {
    size_t count = 0;
    const char *p = text;
    while (*p) {
        char *end;
        unsigned long value = strtoul(p, &end, 10);
        if (end == p || count == max || value == 0 || value > 1024) return 0;
        out[count++] = (uint32_t)value;
        if (*end == ',')
            ++end;
        else if (*end != '\0')
            return 0;
        p = end;
    }
    return count;
}

int bench_dag_file_make(const bench_voxels *v, const svdag_builder_options *options,
                        const char *who, bench_dag_file *out) {
    svdag_builder_options o = *options;
    svdag_builder *builder = NULL;
    svdag_error error;
    memset(out, 0, sizeof *out);
    o.depth = v->depth;
    const int colors = o.attribute.channel_count != 0;
    const size_t chunk = (size_t)1 << 20;
    uint32_t *xyz = malloc(chunk * 3 * sizeof *xyz);
    if (!xyz) return 1;
    svdag_result r = svdag_builder_create(&o, &builder);
    if (r == SVDAG_OK) r = svdag_builder_reserve(builder, 0, v->count);
    for (size_t done = 0; r == SVDAG_OK && done < v->count; done += chunk) {
        size_t n = v->count - done < chunk ? v->count - done : chunk;
        bench_decode_codes(v->codes + done, n, xyz);
        r = svdag_builder_add_voxels(builder, 0, xyz, colors ? v->rgb + 3 * done : NULL, n);
    }
    free(xyz);
    if (r == SVDAG_OK) r = svdag_builder_write_memory(builder, NULL, &out->data, &out->size, NULL);
    svdag_builder_destroy(builder);
    if (r == SVDAG_OK)
        r = svdag_reader_open_memory(out->data, out->size, NULL, &out->reader, &error);
    if (r != SVDAG_OK) {
        fprintf(stderr, "%s: making the file: %s\n", who, svdag_result_string(r));
        return 1;
    }
    return 0;
}

void bench_dag_file_free(bench_dag_file *f) {
    svdag_reader_close(f->reader);
    svdag_buffer_free(NULL, f->data, f->size);
    memset(f, 0, sizeof *f);
}
