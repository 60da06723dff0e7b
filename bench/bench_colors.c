/*
 * bench_colors - rate-distortion and throughput of the colour codecs
 * (native, legacy-ib, fixed-ia) against baselines measured in the same run:
 * raw 24-bit, zstd-19 of the raw colour array in attribute order, a palette
 * codec in the spirit of Dado et al. 2016, and the colour array laid out
 * along a Hilbert curve in a 2D image compressed with ASTC (astcenc CLI)
 * and BC1 (libsquish).
 *
 *   bench_colors [--threads N] [--astcenc PATH] [--tmp DIR] [--no-images]
 *                NAME=FILE.svdag ...
 *
 * For each file (stream 0 of an .svdag file: RGB8), prints a markdown
 * section with the table of bits per colour against PSNR, the comparison
 * of native and legacy-ib at equal or better PSNR, and the throughput
 * figures; every figure also goes to stderr as one stable line
 * `bench_colors model=... method=... key=value ...`.
 *
 * PSNR is over the three 8-bit channels (MSE of all channels); the maximum
 * error is the largest normalized Euclidean RGB distance (the codecs'
 * max-rgb metric). Bits per colour count the stored stream bytes (stream
 * header and chunk index included for the codecs). Image baselines count
 * only the texture blocks that hold at least one colour (an image codec
 * would not store the empty rest of the square).
 */
#define SVDAG_EXPERIMENTAL /* re-encoding, traversal */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <zstd.h>

#include "bench_common.h"
#include "svdag.h"

#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

/* bench_squish.cpp: BC1 of one 4x4 RGBA block and back. */
void bench_bc1_roundtrip(const uint8_t *rgba_in, uint8_t *rgba_out);

typedef struct rd_point {
    char method[32];
    char setting[48];
    double bits;      /* per colour */
    double psnr;      /* dB; INFINITY when lossless */
    double max_error; /* normalized Euclidean */
} rd_point;

typedef struct model {
    const char *name;
    uint8_t *rgb;
    uint64_t n;
    rd_point points[128];
    size_t point_count;
} model;

static uint32_t g_threads = 2;

/* CPU seconds of the calling thread / of the whole process. The machine is
 * shared: wall-clock rates measure the neighbours too, so decode rates use
 * the decoding thread's CPU time and encode rates are given both ways. */
static double thread_cpu(void) {
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}
static double process_cpu(void) {
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}
static const char *g_astcenc = "astcenc";
static const char *g_tmp = "/tmp";
static int g_images = 1;

static void measure(const uint8_t *a, const uint8_t *b, uint64_t n, double *psnr,
                    double *max_error) {
    double sse = 0;
    uint32_t worst = 0;
    for (uint64_t i = 0; i < n; i++) {
        uint32_t e = 0;
        for (int c = 0; c < 3; c++) {
            int d = (int)a[3 * i + c] - (int)b[3 * i + c];
            e += (uint32_t)(d * d);
        }
        sse += e;
        if (e > worst) worst = e;
    }
    *psnr = sse == 0 ? INFINITY : 10.0 * log10(255.0 * 255.0 * 3.0 * (double)n / sse);
    *max_error = sqrt((double)worst) / 255.0;
}

static void add_point(model *m, const char *method, const char *setting, double bits, double psnr,
                      double max_error) {
    if (m->point_count >= sizeof m->points / sizeof m->points[0]) return;
    rd_point *p = &m->points[m->point_count++];
    snprintf(p->method, sizeof p->method, "%s", method);
    snprintf(p->setting, sizeof p->setting, "%s", setting);
    p->bits = bits;
    p->psnr = psnr;
    p->max_error = max_error;
    fprintf(stderr,
            "bench_colors model=%s method=%s setting=%s bits=%.4f psnr=%.3f max_error=%.4f\n",
            m->name, method, setting, bits, psnr, max_error);
}

/* ---- loading ------------------------------------------------------------ */
static int load_model(const char *path, model *m) {
    svdag_reader *r;
    svdag_error e;
    if (svdag_reader_open_file(path, NULL, &r, &e)) {
        fprintf(stderr, "bench_colors: %s: %s\n", path, e.message);
        return 1;
    }
    svdag_attribute_stream_info s = {.struct_size = sizeof s};
    if (svdag_reader_attribute_stream(r, 0, &s) || s.channel_count != 3 ||
        s.channel_type != SVDAG_CHANNEL_U8 || s.element_count == 0) {
        fprintf(stderr, "bench_colors: %s: no RGB8 stream 0\n", path);
        svdag_reader_close(r);
        return 1;
    }
    m->n = s.element_count;
    m->rgb = malloc(3 * m->n);
    if (!m->rgb || svdag_reader_attribute_range(r, 0, 0, m->n, m->rgb, 3 * m->n)) {
        svdag_reader_close(r);
        return 1;
    }
    svdag_reader_close(r);
    return 0;
}

/* A file with the model's colours as a raw stream: the re-encoder's input.
 * The geometry is a run of voxels along the Morton curve, so attribute
 * order is the colour array's order (what the codecs see in a real file). */
static svdag_reader *raw_reader(const model *m, void **out_file, size_t *out_size) {
    uint32_t depth = 2;
    while (depth < 21 && (1ull << (3 * depth)) < m->n) depth++;
    svdag_builder_options o = {.struct_size = sizeof o};
    svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
    o.color = &o_color;
    o.depth = depth;
    o.attribute.channel_count = 3;
    o.attribute.channel_type = SVDAG_CHANNEL_U8;
    o.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
    o.thread_count = g_threads;
    svdag_builder *b;
    if (svdag_builder_create(&o, &b)) return NULL;
    const size_t batch = 1 << 20;
    uint32_t *xyz = malloc(sizeof *xyz * 3 * batch);
    for (uint64_t i = 0; i < m->n; i += batch) {
        size_t k = m->n - i < batch ? (size_t)(m->n - i) : batch;
        for (size_t j = 0; j < k; j++)
            svdag_morton_decode(i + j, &xyz[3 * j], &xyz[3 * j + 1], &xyz[3 * j + 2]);
        svdag_builder_add_voxels(b, 0, xyz, m->rgb + 3 * i, k);
    }
    free(xyz);
    void *data;
    size_t size;
    svdag_result res = svdag_builder_write_memory(b, NULL, &data, &size, NULL);
    svdag_builder_destroy(b);
    if (res) return NULL;
    svdag_reader *r;
    if (svdag_reader_open_memory(data, size, NULL, &r, NULL)) {
        svdag_buffer_free(NULL, data, size);
        return NULL;
    }
    *out_file = data;
    *out_size = size;
    return r;
}

/* ---- the three codecs through the public re-encoder ---------------------- */
typedef struct coded {
    void *data;
    size_t size;
    svdag_reader *reader;
    double bits, encode_seconds, encode_cpu;
} coded;

static int encode_with(const svdag_reader *src, const model *m, svdag_color_codec codec,
                       svdag_color_metric metric, double max_error, uint32_t threads, coded *out) {
    svdag_reencode_options o = {.struct_size = sizeof o};
    svdag_color_encode_options o_color = {.struct_size = sizeof o_color};
    o.color = &o_color;
    o_color.codec = codec;
    o_color.metric = metric;
    o_color.max_error = max_error;
    o_color.thread_count = threads;
    svdag_error e;
    double t0 = bench_now(), c0 = process_cpu();
    if (svdag_reencode_memory(src, &o, &out->data, &out->size, &e)) {
        fprintf(stderr, "bench_colors: %s: encode failed: %s\n", m->name, e.message);
        return 1;
    }
    out->encode_seconds = bench_now() - t0;
    out->encode_cpu = process_cpu() - c0;
    if (svdag_reader_open_memory(out->data, out->size, NULL, &out->reader, &e)) {
        fprintf(stderr, "bench_colors: %s: reopen failed: %s\n", m->name, e.message);
        svdag_buffer_free(NULL, out->data, out->size);
        return 1;
    }
    svdag_attribute_stream_info s = {.struct_size = sizeof s};
    svdag_reader_attribute_stream(out->reader, 0, &s);
    out->bits = 8.0 * (double)s.stored_bytes / (double)m->n;
    return 0;
}

static void coded_free(coded *c) {
    svdag_reader_close(c->reader);
    svdag_buffer_free(NULL, c->data, c->size);
}

/* zstd level 19 with g_threads workers (the same format; level 19 alone
 * runs at about 1-2 MB/s, too slow for 4K models on a loaded machine). */
static size_t zstd19(void *dst, size_t capacity, const void *src, size_t size) {
    ZSTD_CCtx *c = ZSTD_createCCtx();
    if (!c) return (size_t)-1;
    ZSTD_CCtx_setParameter(c, ZSTD_c_compressionLevel, 19);
    ZSTD_CCtx_setParameter(c, ZSTD_c_nbWorkers, (int)g_threads);
    size_t k = ZSTD_compress2(c, dst, capacity, src, size);
    ZSTD_freeCCtx(c);
    return k;
}

/* Bits per colour of the coded stream's sections compressed with zstd-19
 * (what the section codec of the container gives: the reader decompresses
 * at open and then decodes from memory as before). */
static double zstd_stream_bits(const coded *c, uint64_t n) {
    svdag_info info = {.struct_size = sizeof info};
    if (svdag_reader_info(c->reader, &info)) return INFINITY;
    size_t total = 0;
    for (uint32_t i = 0; i < info.section_count; i++) {
        svdag_section_info si = {.struct_size = sizeof si};
        if (svdag_reader_section(c->reader, i, &si) || si.type < 0x0030 || si.type > 0x0038)
            continue;
        const uint8_t *bytes = (const uint8_t *)c->data + si.offset;
        size_t bound = ZSTD_compressBound(si.stored_length);
        void *z = malloc(bound);
        size_t k = zstd19(z, bound, bytes, si.stored_length);
        total += ZSTD_isError(k) || k > si.stored_length ? si.stored_length : k;
        free(z);
    }
    return 8.0 * (double)total / (double)n;
}

static void run_codec_point(const svdag_reader *src, model *m, uint8_t *scratch,
                            svdag_color_codec codec, svdag_color_metric metric, double max_error) {
    coded c;
    if (encode_with(src, m, codec, metric, max_error, g_threads, &c)) return;
    svdag_reader_attribute_range(c.reader, 0, 0, m->n, scratch, 3 * m->n);
    double psnr, err;
    measure(m->rgb, scratch, m->n, &psnr, &err);
    char setting[48];
    snprintf(setting, sizeof setting, "%s %.3f", metric == SVDAG_METRIC_RMS_RGB ? "rms" : "max",
             max_error);
    add_point(m, svdag_color_codec_name(codec), setting, c.bits, psnr, err);
    if (codec != SVDAG_COLOR_FIXED_IA) {
        char method[32];
        snprintf(method, sizeof method, "%s + zstd-19", svdag_color_codec_name(codec));
        add_point(m, method, setting, zstd_stream_bits(&c, m->n), psnr, err);
    }
    coded_free(&c);
}

/* ---- baselines ------------------------------------------------------------ */
static void run_zstd(model *m) {
    size_t bound = ZSTD_compressBound(3 * m->n);
    void *z = malloc(bound);
    size_t k = zstd19(z, bound, m->rgb, 3 * m->n);
    if (!ZSTD_isError(k))
        add_point(m, "zstd-19", "lossless", 8.0 * (double)k / (double)m->n, INFINITY, 0);
    free(z);
}

/* Palette codec in the spirit of Dado et al. 2016: blocks of 256 colours
 * in attribute order, each with its own palette built greedily under the
 * per-colour bound (a colour joins the first palette entry within the
 * bound, else becomes a new entry with its exact value), per-colour
 * indices of ceil(log2(palette size)) bits, and zstd-19 over the whole
 * serialized stream (palettes, sizes, index bits). */
static void run_palette(model *m, uint8_t *out, double max_error) {
    const uint32_t block = 256;
    double limit2 = max_error * 255.0 * max_error * 255.0;
    size_t cap = 3 * (size_t)m->n + 2 * ((size_t)m->n / block + 1) + 64;
    uint8_t *stream = malloc(cap);
    size_t pos = 0;
    uint8_t palette[256][3];
    uint8_t index[256];
    for (uint64_t s = 0; s < m->n; s += block) {
        uint32_t len = (uint32_t)(m->n - s < block ? m->n - s : block), size = 0;
        for (uint32_t i = 0; i < len; i++) {
            const uint8_t *c = m->rgb + 3 * (s + i);
            uint32_t best = UINT32_MAX, bi = 0;
            for (uint32_t p = 0; p < size; p++) {
                int dr = c[0] - palette[p][0], dg = c[1] - palette[p][1], db = c[2] - palette[p][2];
                uint32_t d = (uint32_t)(dr * dr + dg * dg + db * db);
                if (d < best) {
                    best = d;
                    bi = p;
                }
                if (d == 0) break;
            }
            if (size == 0 || (double)best > limit2) {
                memcpy(palette[size], c, 3);
                bi = size++;
            }
            index[i] = (uint8_t)bi;
            memcpy(out + 3 * (s + i), palette[bi], 3);
        }
        uint32_t bits = 0;
        while ((1u << bits) < size) bits++;
        stream[pos++] = (uint8_t)(size - 1);
        memcpy(stream + pos, palette, 3 * (size_t)size);
        pos += 3 * (size_t)size;
        uint64_t acc = 0;
        uint32_t fill = 0;
        for (uint32_t i = 0; i < len; i++) {
            acc |= (uint64_t)index[i] << fill;
            fill += bits;
            while (fill >= 8) {
                stream[pos++] = (uint8_t)acc;
                acc >>= 8;
                fill -= 8;
            }
        }
        if (fill) stream[pos++] = (uint8_t)acc;
    }
    size_t bound = ZSTD_compressBound(pos);
    void *z = malloc(bound);
    size_t k = zstd19(z, bound, stream, pos);
    double psnr, err;
    measure(m->rgb, out, m->n, &psnr, &err);
    char setting[48];
    snprintf(setting, sizeof setting, "max %.3f", max_error);
    if (!ZSTD_isError(k))
        add_point(m, "palette+zstd", setting, 8.0 * (double)k / (double)m->n, psnr, err);
    free(z);
    free(stream);
}

/* Hilbert curve: index d of a side x side square (side a power of 2) to (x, y). */
static void hilbert_d2xy(uint32_t side, uint64_t d, uint32_t *x, uint32_t *y) {
    uint32_t rx, ry, tx = 0, ty = 0;
    uint64_t t = d;
    for (uint32_t s = 1; s < side; s *= 2) {
        rx = (uint32_t)(1 & (t / 2));
        ry = (uint32_t)(1 & (t ^ rx));
        if (ry == 0) {
            if (rx == 1) {
                tx = s - 1 - tx;
                ty = s - 1 - ty;
            }
            uint32_t swap = tx;
            tx = ty;
            ty = swap;
        }
        tx += s * rx;
        ty += s * ry;
        t /= 4;
    }
    *x = tx;
    *y = ty;
}

typedef struct curve_image {
    uint32_t side;
    uint8_t *rgb;       /* side * side * 3 */
    uint8_t *used;      /* side * side: pixel holds a colour */
    uint64_t *pixel_of; /* n: pixel index of colour i */
} curve_image;

static int make_curve_image(const model *m, curve_image *im) {
    uint32_t side = 1;
    while ((uint64_t)side * side < m->n) side *= 2;
    im->side = side;
    size_t px = (size_t)side * side;
    im->rgb = malloc(3 * px);
    im->used = calloc(px, 1);
    im->pixel_of = malloc(sizeof *im->pixel_of * m->n);
    if (!im->rgb || !im->used || !im->pixel_of) return 1;
    for (uint64_t i = 0; i < m->n; i++) {
        uint32_t x, y;
        hilbert_d2xy(side, i, &x, &y);
        size_t p = (size_t)y * side + x;
        memcpy(im->rgb + 3 * p, m->rgb + 3 * i, 3);
        im->used[p] = 1;
        im->pixel_of[i] = p;
    }
    /* Empty pixels take the last colour, so that partly used blocks at the
     * curve's end are not pulled towards black. */
    for (size_t p = 0; p < px; p++)
        if (!im->used[p]) memcpy(im->rgb + 3 * p, m->rgb + 3 * (m->n - 1), 3);
    return 0;
}

static void curve_image_free(curve_image *im) {
    free(im->rgb);
    free(im->used);
    free(im->pixel_of);
}

static uint64_t used_blocks(const curve_image *im, uint32_t bw, uint32_t bh) {
    uint64_t count = 0;
    for (uint32_t by = 0; by < im->side; by += bh)
        for (uint32_t bx = 0; bx < im->side; bx += bw) {
            int any = 0;
            for (uint32_t y = by; y < by + bh && y < im->side && !any; y++)
                for (uint32_t x = bx; x < bx + bw && x < im->side; x++)
                    if (im->used[(size_t)y * im->side + x]) {
                        any = 1;
                        break;
                    }
            count += (uint64_t)any;
        }
    return count;
}

static void run_bc1(model *m, const curve_image *im, uint8_t *out) {
    uint32_t side = im->side;
    uint8_t *dec = malloc(3 * (size_t)side * side);
    uint8_t in[64], res[64];
    for (uint32_t by = 0; by < side; by += 4)
        for (uint32_t bx = 0; bx < side; bx += 4) {
            int any = 0;
            for (uint32_t k = 0; k < 16; k++) {
                size_t p = (size_t)(by + k / 4) * side + bx + k % 4;
                any |= im->used[p];
                memcpy(in + 4 * k, im->rgb + 3 * p, 3);
                in[4 * k + 3] = 255;
            }
            if (!any) continue;
            bench_bc1_roundtrip(in, res);
            for (uint32_t k = 0; k < 16; k++) {
                size_t p = (size_t)(by + k / 4) * side + bx + k % 4;
                memcpy(dec + 3 * p, res + 4 * k, 3);
            }
        }
    for (uint64_t i = 0; i < m->n; i++) memcpy(out + 3 * i, dec + 3 * im->pixel_of[i], 3);
    free(dec);
    double psnr, err;
    measure(m->rgb, out, m->n, &psnr, &err);
    double bits = 64.0 * (double)used_blocks(im, 4, 4) / (double)m->n;
    add_point(m, "bc1 (libsquish)", "hilbert 2D, cluster fit", bits, psnr, err);
}

static void run_astc(model *m, const curve_image *im, uint8_t *out, uint32_t bw, uint32_t bh) {
    char in_path[512], out_path[512], cmd[2048];
    if ((uint64_t)im->side * im->side > ((uint64_t)1 << 27)) {
        /* astcenc holds the image as floats: 16 bytes a pixel, over 2 GB here. */
        fprintf(stderr, "bench_colors: %s: image of %u^2 pixels, ASTC %ux%u skipped\n", m->name,
                im->side, bw, bh);
        return;
    }
    snprintf(in_path, sizeof in_path, "%s/bench_colors_%s.tga", g_tmp, m->name);
    snprintf(out_path, sizeof out_path, "%s/bench_colors_%s_dec.tga", g_tmp, m->name);
    if (!stbi_write_tga(in_path, (int)im->side, (int)im->side, 3, im->rgb)) return;
    snprintf(cmd, sizeof cmd, "%s -tl '%s' '%s' %ux%u -fast -silent -j %u > /dev/null 2>&1",
             g_astcenc, in_path, out_path, bw, bh, g_threads);
    int rc = system(cmd);
    remove(in_path);
    if (rc != 0) {
        fprintf(stderr, "bench_colors: astcenc failed (%d), skipping ASTC %ux%u\n", rc, bw, bh);
        remove(out_path);
        return;
    }
    int w, h, c;
    uint8_t *dec = stbi_load(out_path, &w, &h, &c, 3);
    remove(out_path);
    if (!dec || (uint32_t)w != im->side || (uint32_t)h != im->side) {
        free(dec);
        return;
    }
    for (uint64_t i = 0; i < m->n; i++) memcpy(out + 3 * i, dec + 3 * im->pixel_of[i], 3);
    stbi_image_free(dec);
    double psnr, err;
    measure(m->rgb, out, m->n, &psnr, &err);
    char method[32];
    snprintf(method, sizeof method, "astc %ux%u", bw, bh);
    double bits = 128.0 * (double)used_blocks(im, bw, bh) / (double)m->n;
    add_point(m, method, "hilbert 2D, astcenc -fast", bits, psnr, err);
}

/* ---- throughput ------------------------------------------------------------ */
typedef struct throughput {
    /* M colours / s: encode on 2 threads by the wall clock and by CPU time
     * (colours per CPU-second times 2), decoders by the thread's CPU time. */
    double encode_2t, encode_cpu2, decode_all, decode_sorted, decode_random;
    double bits, psnr;
} throughput;

static void measure_throughput(const svdag_reader *src, const model *m, svdag_color_codec codec,
                               svdag_color_metric metric, double max_error, uint8_t *scratch,
                               throughput *t) {
    memset(t, 0, sizeof *t);
    coded c;
    if (encode_with(src, m, codec, metric, max_error, 2, &c)) return;
    t->encode_2t = (double)m->n / c.encode_seconds / 1e6;
    t->encode_cpu2 = 2.0 * (double)m->n / c.encode_cpu / 1e6;
    t->bits = c.bits;
    double t0 = thread_cpu();
    svdag_reader_attribute_range(c.reader, 0, 0, m->n, scratch, 3 * m->n);
    t->decode_all = (double)m->n / (thread_cpu() - t0) / 1e6;
    double err;
    measure(m->rgb, scratch, m->n, &t->psnr, &err);
    size_t q = m->n < 2000000 ? (size_t)m->n : 2000000;
    uint64_t *idx = malloc(sizeof *idx * q), seed = 42;
    uint8_t *got = malloc(3 * q);
    for (size_t i = 0; i < q; i++) idx[i] = bench_random(&seed) % m->n;
    t0 = thread_cpu();
    for (size_t i = 0; i < q; i++) svdag_reader_attribute(c.reader, 0, idx[i], got + 3 * i, 3);
    t->decode_random = (double)q / (thread_cpu() - t0) / 1e6;
    /* Sorted queries: every colour of a sorted random half of the stream
     * (what a Morton-ordered batch of voxel lookups produces). */
    size_t k = 0;
    for (uint64_t i = 0; i < m->n && k < q; i++)
        if (bench_random(&seed) & 1) idx[k++] = i;
    t0 = thread_cpu();
    svdag_reader_attribute_batch(c.reader, 0, idx, k, got, 3 * k);
    t->decode_sorted = (double)k / (thread_cpu() - t0) / 1e6;
    free(idx);
    free(got);
    coded_free(&c);
}

/* ---- report ------------------------------------------------------------------ */
static int by_psnr(const void *a, const void *b) {
    const rd_point *x = a, *y = b;
    int c = strcmp(x->method, y->method);
    if (c) return c;
    return x->bits < y->bits ? -1 : x->bits > y->bits;
}

/* Fewest native bits among the native points with PSNR >= psnr. */
static double native_bits_at(const model *m, double psnr, const char **setting) {
    double best = INFINITY;
    for (size_t i = 0; i < m->point_count; i++) {
        const rd_point *p = &m->points[i];
        if (strcmp(p->method, "native") == 0 && p->psnr >= psnr && p->bits < best) {
            best = p->bits;
            *setting = p->setting;
        }
    }
    return best;
}

/* PSNR of the colours rounded to their nearest RGB565 codes (expanded by
 * bit replication): the quality bound that legacy-ib's endpoints set for
 * colours that lie at an endpoint. */
static double rgb565_ceiling(const model *m) {
    double sse = 0;
    for (uint64_t i = 0; i < 3 * m->n; i++) {
        uint32_t bits = i % 3 == 1 ? 6 : 5, max = (1u << bits) - 1, v = m->rgb[i];
        uint32_t best = 0, bd = 1u << 30;
        for (uint32_t q0 = (v * max) / 255, q = q0 > 0 ? q0 - 1 : 0; q <= q0 + 1 && q <= max; q++) {
            uint32_t e = (q << (8 - bits)) | (q >> (2 * bits - 8));
            uint32_t d = e > v ? e - v : v - e;
            if (d < bd) {
                bd = d;
                best = e;
            }
        }
        double d = (double)v - (double)best;
        sse += d * d;
    }
    return sse == 0 ? INFINITY : 10.0 * log10(255.0 * 255.0 * 3.0 * (double)m->n / sse);
}

/* legacy-ib's bits at a PSNR, interpolated linearly between its two points
 * around it (NAN outside their range). */
static double legacy_bits_at(const model *m, double psnr) {
    double lo_p = -INFINITY, lo_b = NAN, hi_p = INFINITY, hi_b = NAN;
    for (size_t i = 0; i < m->point_count; i++) {
        const rd_point *p = &m->points[i];
        if (strcmp(p->method, "legacy-ib") != 0 || isinf(p->psnr)) continue;
        if (p->psnr <= psnr && p->psnr > lo_p) {
            lo_p = p->psnr;
            lo_b = p->bits;
        }
        if (p->psnr >= psnr && p->psnr < hi_p) {
            hi_p = p->psnr;
            hi_b = p->bits;
        }
    }
    if (isnan(lo_b) || isnan(hi_b)) return NAN;
    if (hi_p == lo_p) return lo_b;
    return lo_b + (hi_b - lo_b) * (psnr - lo_p) / (hi_p - lo_p);
}

/* native's bits at a PSNR on its lower envelope: the cheapest point at or
 * above it and the best point below it, interpolated linearly in PSNR
 * (NAN when no native point is at or above it). Informative. */
static double native_bits_interpolated(const model *m, double psnr) {
    const char *setting;
    double above = native_bits_at(m, psnr, &setting);
    if (isinf(above)) return NAN;
    double above_p = INFINITY, below_p = -INFINITY, below_b = NAN;
    for (size_t i = 0; i < m->point_count; i++) {
        const rd_point *p = &m->points[i];
        if (strcmp(p->method, "native") != 0) continue;
        if (p->psnr >= psnr && p->bits == above && p->psnr < above_p) above_p = p->psnr;
        /* the highest-PSNR point below psnr among those cheaper than above */
        if (p->psnr < psnr && p->bits <= above && p->psnr > below_p) {
            below_p = p->psnr;
            below_b = p->bits;
        }
    }
    if (isnan(below_b) || isinf(above_p) || above_p == below_p) return above;
    return below_b + (above - below_b) * (psnr - below_p) / (above_p - below_p);
}

static void report(model *m, const throughput *tn, const throughput *tl) {
    qsort(m->points, m->point_count, sizeof m->points[0], by_psnr);
    printf("\n### %s (%llu colours)\n\n", m->name, (unsigned long long)m->n);
    printf("| method | setting | bits/colour | %% of 24-bit | PSNR dB | max error "
           "|\n|---|---|---|---|---|---|\n");
    for (size_t i = 0; i < m->point_count; i++) {
        const rd_point *p = &m->points[i];
        char psnr[32];
        if (isinf(p->psnr))
            snprintf(psnr, sizeof psnr, "lossless");
        else
            snprintf(psnr, sizeof psnr, "%.2f", p->psnr);
        printf("| %s | %s | %.4f | %.2f | %s | %.4f |\n", p->method, p->setting, p->bits,
               100.0 * p->bits / 24.0, psnr, p->max_error);
    }
    printf("\nnative against legacy-ib at equal or better PSNR (native: its cheapest point whose "
           "PSNR is at least legacy-ib's):\n\n");
    printf("| legacy-ib setting | legacy PSNR | legacy bits | native bits | native setting | ratio "
           "| <= 0.8 | ratio, native curve interpolated |\n|---|---|---|---|---|---|---|---|\n");
    int all = 1, any = 0;
    for (size_t i = 0; i < m->point_count; i++) {
        const rd_point *p = &m->points[i];
        if (strcmp(p->method, "legacy-ib") != 0) continue;
        const char *setting = "-";
        double nb = native_bits_at(m, p->psnr, &setting);
        double ratio = nb / p->bits;
        int ok = ratio <= 0.8;
        double ni = native_bits_interpolated(m, p->psnr);
        char interp[32];
        if (isnan(ni))
            snprintf(interp, sizeof interp, "-");
        else
            snprintf(interp, sizeof interp, "%.3f", ni / p->bits);
        if (isinf(nb)) {
            printf("| %s | %.2f | %.4f | - | none reaches it | - | no | %s |\n", p->setting,
                   p->psnr, p->bits, interp);
            all = 0;
            continue;
        }
        any = 1;
        all &= ok;
        printf("| %s | %.2f | %.4f | %.4f | %s | %.3f | %s | %s |\n", p->setting, p->psnr, p->bits,
               nb, setting, ratio, ok ? "yes" : "no", interp);
        fprintf(stderr,
                "bench_colors model=%s compare=%s legacy_bits=%.4f native_bits=%.4f ratio=%.3f\n",
                m->name, p->setting, p->bits, nb, ratio);
    }
    printf("\nTarget native <= 0.8x legacy-ib at every legacy-ib point: **%s**.\n",
           any && all ? "met" : "not met");
    fprintf(stderr, "bench_colors model=%s target=%s\n", m->name, any && all ? "met" : "not-met");
    double ceiling = rgb565_ceiling(m), at35 = legacy_bits_at(m, 35.0);
    printf("\nRGB565 ceiling (every colour rounded to its nearest RGB565 code): %.2f dB. ",
           ceiling);
    if (isnan(at35))
        printf("legacy-ib at 35 dB: outside its measured range.\n");
    else
        printf(
            "legacy-ib at 35 dB (interpolated): %.4f bits/colour = %.2f%% of 24-bit: target < 25%% "
            "**%s**.\n",
            at35, 100.0 * at35 / 24.0, at35 < 6.0 ? "met" : "not met");
    fprintf(stderr, "bench_colors model=%s rgb565_ceiling=%.2f legacy_bits_at_35db=%.4f\n", m->name,
            ceiling, at35);
    printf("\nThroughput (M colours/s; encode with 2 threads, decoders on one thread, "
           "through the public API):\n\n");
    printf(
        "| codec | setting | bits/colour | PSNR | encode 2 threads, wall | encode 2 x per CPU-s | "
        "whole stream | sorted batch | random single |\n|---|---|---|---|---|---|---|---|---|\n");
    printf("| native | rms 0.020 | %.4f | %.2f | %.2f | %.2f | %.1f | %.1f | %.1f |\n", tn->bits,
           tn->psnr, tn->encode_2t, tn->encode_cpu2, tn->decode_all, tn->decode_sorted,
           tn->decode_random);
    printf("| legacy-ib | max 0.035 | %.4f | %.2f | %.2f | %.2f | %.1f | %.1f | %.1f |\n", tl->bits,
           tl->psnr, tl->encode_2t, tl->encode_cpu2, tl->decode_all, tl->decode_sorted,
           tl->decode_random);
    fprintf(stderr,
            "bench_colors model=%s throughput=native encode2t=%.2f encode_cpu2=%.2f all=%.1f "
            "sorted=%.1f random=%.1f\n",
            m->name, tn->encode_2t, tn->encode_cpu2, tn->decode_all, tn->decode_sorted,
            tn->decode_random);
    fprintf(stderr,
            "bench_colors model=%s throughput=legacy-ib encode2t=%.2f encode_cpu2=%.2f all=%.1f "
            "sorted=%.1f random=%.1f\n",
            m->name, tl->encode_2t, tl->encode_cpu2, tl->decode_all, tl->decode_sorted,
            tl->decode_random);
    fflush(stdout);
}

static void run_model(model *m) {
    uint8_t *scratch = malloc(3 * m->n);
    void *raw_file;
    size_t raw_size;
    svdag_reader *src = raw_reader(m, &raw_file, &raw_size);
    if (!src || !scratch) {
        fprintf(stderr, "bench_colors: %s: cannot build the raw file\n", m->name);
        free(scratch);
        return;
    }
    add_point(m, "raw", "24-bit", 24.0, INFINITY, 0);
    run_zstd(m);
    /* Five or more bounds per codec; native gets extra points on its curve
     * so that "its cheapest point at or above legacy-ib's PSNR" is not
     * decided by coarse sampling; the palette baseline three. */
    static const double max_bounds[] = {0.01, 0.02, 0.035, 0.05, 0.08, 0.12};
    static const double native_max_bounds[] = {0.015, 0.025, 0.065};
    static const double rms_bounds[] = {0.005, 0.01, 0.02, 0.03};
    static const double palette_bounds[] = {0.02, 0.05, 0.12};
    for (size_t i = 0; i < sizeof max_bounds / sizeof *max_bounds; i++) {
        run_codec_point(src, m, scratch, SVDAG_COLOR_LEGACY_IB, SVDAG_METRIC_MAX_RGB,
                        max_bounds[i]);
        if (i > 0) /* fixed-ia at 0.01 degenerates to single-colour blocks */
            run_codec_point(src, m, scratch, SVDAG_COLOR_FIXED_IA, SVDAG_METRIC_MAX_RGB,
                            max_bounds[i]);
        run_codec_point(src, m, scratch, SVDAG_COLOR_NATIVE, SVDAG_METRIC_MAX_RGB, max_bounds[i]);
    }
    for (size_t i = 0; i < sizeof native_max_bounds / sizeof *native_max_bounds; i++)
        run_codec_point(src, m, scratch, SVDAG_COLOR_NATIVE, SVDAG_METRIC_MAX_RGB,
                        native_max_bounds[i]);
    for (size_t i = 0; i < sizeof rms_bounds / sizeof *rms_bounds; i++)
        run_codec_point(src, m, scratch, SVDAG_COLOR_NATIVE, SVDAG_METRIC_RMS_RGB, rms_bounds[i]);
    for (size_t i = 0; i < sizeof palette_bounds / sizeof *palette_bounds; i++)
        run_palette(m, scratch, palette_bounds[i]);
    if (g_images) {
        curve_image im;
        if (make_curve_image(m, &im) == 0) {
            run_bc1(m, &im, scratch);
            run_astc(m, &im, scratch, 4, 4);
            run_astc(m, &im, scratch, 6, 6);
            run_astc(m, &im, scratch, 8, 8);
        }
        curve_image_free(&im);
    }
    throughput tn, tl;
    measure_throughput(src, m, SVDAG_COLOR_NATIVE, SVDAG_METRIC_RMS_RGB, 0.02, scratch, &tn);
    measure_throughput(src, m, SVDAG_COLOR_LEGACY_IB, SVDAG_METRIC_MAX_RGB, 0.035, scratch, &tl);
    report(m, &tn, &tl);
    svdag_reader_close(src);
    svdag_buffer_free(NULL, raw_file, raw_size);
    free(scratch);
}

int main(int argc, char **argv) {
    int first = 1;
    for (; first < argc; first++) {
        if (strcmp(argv[first], "--threads") == 0 && first + 1 < argc)
            g_threads = (uint32_t)atoi(argv[++first]);
        else if (strcmp(argv[first], "--astcenc") == 0 && first + 1 < argc)
            g_astcenc = argv[++first];
        else if (strcmp(argv[first], "--tmp") == 0 && first + 1 < argc)
            g_tmp = argv[++first];
        else if (strcmp(argv[first], "--no-images") == 0)
            g_images = 0;
        else
            break;
    }
    if (first >= argc) {
        fprintf(stderr, "usage: bench_colors [--threads N] [--astcenc PATH] [--tmp DIR] "
                        "[--no-images] NAME=FILE.svdag ...\n");
        return 1;
    }
    for (int a = first; a < argc; a++) {
        char *eq = strchr(argv[a], '=');
        if (!eq) {
            fprintf(stderr, "bench_colors: expected NAME=FILE, got %s\n", argv[a]);
            continue;
        }
        *eq = 0;
        model *m = calloc(1, sizeof *m);
        m->name = argv[a];
        if (load_model(eq + 1, m) == 0) run_model(m);
        free(m->rgb);
        free(m);
    }
    return 0;
}
