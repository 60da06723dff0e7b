/*
 * bench_sg - spherical-Gaussian light fields (converters/sg), every figure
 * against its baselines in the same run:
 *   bake     bake time per voxel and per million voxels (wall and CPU)
 *   fit      light-field error of free lobes (consistent and independent
 *            order) against fixed-axis SGs and SH at equal bytes per voxel,
 *            and fit time per million voxels
 *   filter   filterability: lobes interpolated between face neighbours
 *            against blending the two voxels' radiance, and the mean angle
 *            between lobe k of neighbours, for several smoothness weights
 *   quant    the lobe encodings (and a 7-byte candidate) against the
 *            unquantized fit
 *   codec    side-file bytes per element: raw, zstd, zstd over byte planes
 *   vis      visibility lobes against the baked visibility
 *
 * usage: bench_sg --light-field FILE.svlf [--name NAME] [--threads N] [--quick]
 *        bench_sg --mesh MESH --env ENV --save-light-field FILE.svlf
 *                 [--depth D] [--directions R] [--samples S] [--diffuse-samples S]
 *                 [--texture FILE] [--roughness R] [--metallic M] [--name NAME]
 *
 * One line per figure: "bench_sg <topic> key=value ...".
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "svdag_sg_pipeline.h"

static double wall_now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}
static double cpu_now(void) {
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

typedef struct args {
    const char *light_field, *mesh, *env, *save, *texture, *name;
    uint32_t depth, directions, samples, diffuse_samples, threads;
    int roughness_set, metallic_set, quick;
    float roughness, metallic;
} args;

static int parse(int argc, char **argv, args *a) {
    memset(a, 0, sizeof *a);
    a->name = "model";
    a->depth = 6;
    a->directions = 16;
    a->samples = 8;
    a->diffuse_samples = 256;
    for (int i = 1; i < argc; i++) {
        const char *o = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(o, "--quick")) {
            a->quick = 1;
            continue;
        }
        if (!v) return -1;
        if (!strcmp(o, "--light-field"))
            a->light_field = v;
        else if (!strcmp(o, "--mesh"))
            a->mesh = v;
        else if (!strcmp(o, "--env"))
            a->env = v;
        else if (!strcmp(o, "--save-light-field"))
            a->save = v;
        else if (!strcmp(o, "--texture"))
            a->texture = v;
        else if (!strcmp(o, "--name"))
            a->name = v;
        else if (!strcmp(o, "--depth"))
            a->depth = (uint32_t)atoi(v);
        else if (!strcmp(o, "--directions"))
            a->directions = (uint32_t)atoi(v);
        else if (!strcmp(o, "--samples"))
            a->samples = (uint32_t)atoi(v);
        else if (!strcmp(o, "--diffuse-samples"))
            a->diffuse_samples = (uint32_t)atoi(v);
        else if (!strcmp(o, "--threads"))
            a->threads = (uint32_t)atoi(v);
        else if (!strcmp(o, "--roughness")) {
            a->roughness = (float)atof(v);
            a->roughness_set = 1;
        } else if (!strcmp(o, "--metallic")) {
            a->metallic = (float)atof(v);
            a->metallic_set = 1;
        } else
            return -1;
        i++;
    }
    return a->light_field || (a->mesh && a->env && a->save) ? 0 : -1;
}

static int bake(const args *a) {
    svdag_error e;
    svdag_sg_env *env = NULL;
    if (svdag_sg_env_load(a->env, NULL, &env, &e)) {
        fprintf(stderr, "bench_sg: %s\n", e.message);
        return 1;
    }
    svdag_mesh_load_options lo;
    svdag_mesh_load_options_init(&lo);
    lo.texture_override = a->texture;
    svdag_mesh_scene *scene = NULL;
    if (svdag_mesh_load(a->mesh, &lo, &scene, &e)) {
        fprintf(stderr, "bench_sg: %s\n", e.message);
        return 1;
    }
    svdag_sg_bake_options o;
    svdag_sg_bake_options_init(&o);
    o.depth = a->depth;
    o.directions = a->directions;
    o.samples = a->samples;
    o.diffuse_samples = a->diffuse_samples;
    o.thread_count = a->threads;
    o.seed = 1;
    o.override_roughness = a->roughness_set;
    o.roughness = a->roughness;
    o.override_metallic = a->metallic_set;
    o.metallic = a->metallic;
    svdag_sg_light_field *lf = NULL;
    svdag_sg_bake_stats st;
    double c0 = cpu_now();
    if (svdag_sg_bake(scene, env, &o, &lf, &st, &e)) {
        fprintf(stderr, "bench_sg: %s\n", e.message);
        return 1;
    }
    double cpu = cpu_now() - c0;
    printf(
        "bench_sg bake name=%s voxels=%llu grid=%u directions=%ux%u samples=%u diffuse_samples=%u "
        "seconds=%.2f light_field_seconds=%.2f visibility_seconds=%.2f cpu_seconds=%.2f "
        "cpu_seconds_per_mvoxel=%.0f rays=%llu\n",
        a->name, (unsigned long long)st.voxel_count, 1u << a->depth, a->directions, a->directions,
        a->samples, a->diffuse_samples, st.seconds_total, st.seconds_light_field,
        st.seconds_visibility, cpu, cpu / ((double)st.voxel_count * 1e-6),
        (unsigned long long)st.rays);
    int r = svdag_sg_light_field_write(lf, a->save, &e) ? 1 : 0;
    if (r) fprintf(stderr, "bench_sg: %s\n", e.message);
    svdag_sg_light_field_destroy(lf);
    svdag_mesh_scene_destroy(scene);
    svdag_sg_env_destroy(env);
    return r;
}

static const char *basis_name(svdag_sg_basis b) {
    return b == SVDAG_SG_BASIS_FREE ? "free" : b == SVDAG_SG_BASIS_FIXED ? "fixed" : "sh";
}

/* Fits one configuration and prints its fit line; returns the stream. */
static svdag_sg_stream *fit_one(const args *a, const svdag_sg_light_field *lf, svdag_sg_basis basis,
                                uint32_t count, svdag_sg_ordering order, float smoothness,
                                uint32_t encoding, int print) {
    svdag_sg_fit_options fo;
    svdag_sg_fit_options_init(&fo);
    fo.basis = basis;
    fo.lobe_count = count;
    fo.ordering = order;
    fo.smoothness = smoothness;
    fo.encoding = encoding;
    fo.thread_count = a->threads;
    svdag_sg_stream *s = NULL;
    svdag_sg_fit_stats st;
    svdag_error e;
    double c0 = cpu_now();
    if (svdag_sg_fit(lf, &fo, &s, NULL, &st, &e)) {
        fprintf(stderr, "bench_sg: %s\n", e.message);
        exit(1);
    }
    double cpu = cpu_now() - c0;
    svdag_sg_stream_info si;
    svdag_sg_stream_get_info(s, &si);
    svdag_sg_light_field_info li;
    svdag_sg_light_field_get_info(lf, &li);
    if (print)
        printf("bench_sg fit name=%s basis=%s lobes=%u order=%s encoding=%u bytes=%u rmse=%.3f "
               "psnr=%.3f "
               "rmse_quantized=%.3f psnr_quantized=%.3f seconds=%.2f cpu_seconds=%.2f "
               "cpu_seconds_per_mvoxel=%.0f\n",
               a->name, basis_name(basis), count,
               order == SVDAG_SG_ORDER_CONSISTENT ? "consistent" : "independent", si.encoding,
               si.element_bytes, st.relative_rmse, st.psnr, st.relative_rmse_quantized,
               st.psnr_quantized, st.seconds, cpu, cpu / ((double)li.voxel_count * 1e-6));
    return s;
}

/* The 7-byte candidate: octahedral axis 2 x 8 bits, log2 sharpness 8 bits
 * over the same range, RGB as 8-bit mantissas with a shared exponent. */
static void quantize7(svdag_sg_lobe_value *l) {
    float s = fabsf(l->axis[0]) + fabsf(l->axis[1]) + fabsf(l->axis[2]);
    float x = l->axis[0] / s, y = l->axis[1] / s;
    if (l->axis[2] < 0) {
        float ox = (1 - fabsf(y)) * (x >= 0 ? 1.0f : -1.0f),
              oy = (1 - fabsf(x)) * (y >= 0 ? 1.0f : -1.0f);
        x = ox;
        y = oy;
    }
    x = roundf(x * 127) / 127;
    y = roundf(y * 127) / 127;
    float z = 1 - fabsf(x) - fabsf(y);
    if (z < 0) {
        float ox = (1 - fabsf(y)) * (x >= 0 ? 1.0f : -1.0f),
              oy = (1 - fabsf(x)) * (y >= 0 ? 1.0f : -1.0f);
        x = ox;
        y = oy;
    }
    float n = sqrtf(x * x + y * y + z * z);
    l->axis[0] = x / n;
    l->axis[1] = y / n;
    l->axis[2] = z / n;
    float q = roundf((log2f(l->sharpness) + 2) * 255 / 14);
    q = q < 0 ? 0 : q > 255 ? 255 : q;
    l->sharpness = exp2f(q * 14 / 255 - 2);
    float m = fmaxf(l->amplitude[0], fmaxf(l->amplitude[1], l->amplitude[2]));
    if (m > 0) {
        int e;
        frexpf(m, &e);
        float step = ldexpf(1.0f, e - 8);
        for (int c = 0; c < 3; c++)
            l->amplitude[c] = fminf(roundf(l->amplitude[c] / step), 255) * step;
    }
}

/* Light-field PSNR of lobes decoded from an RGB12 stream after an extra
 * quantizer (NULL: none), over the texels above each voxel's surface. */
static double psnr_requantized(const svdag_sg_light_field *lf, const svdag_sg_stream *s,
                               void (*quantizer)(svdag_sg_lobe_value *)) {
    svdag_sg_light_field_info li;
    svdag_sg_light_field_get_info(lf, &li);
    svdag_sg_stream_info si;
    svdag_sg_stream_get_info(s, &si);
    uint32_t texels = li.directions * li.directions;
    float(*dirs)[3] = malloc(texels * sizeof *dirs);
    float *area = malloc(texels * sizeof *area);
    for (uint32_t t = 0; t < texels; t++)
        svdag_sg_texel_direction(li.directions, t, dirs[t], &area[t]);
    const float *rad = svdag_sg_light_field_radiance(lf);
    double se = 0, wsum = 0;
    svdag_sg_lobe_value lobes[16];
    for (uint64_t v = 0; v < li.voxel_count; v++) {
        svdag_sg_surface surf;
        svdag_sg_light_field_surface(lf, v, &surf);
        svdag_sg_stream_lobes(s, v, lobes, 16);
        if (quantizer)
            for (uint32_t k = 0; k < si.lobe_count; k++) quantizer(&lobes[k]);
        for (uint32_t t = 0; t < texels; t++) {
            const float *d = dirs[t];
            if (d[0] * surf.normal[0] + d[1] * surf.normal[1] + d[2] * surf.normal[2] < 0) continue;
            double m[3] = {0, 0, 0};
            for (uint32_t k = 0; k < si.lobe_count; k++) {
                double c =
                    lobes[k].axis[0] * d[0] + lobes[k].axis[1] * d[1] + lobes[k].axis[2] * d[2];
                double g = exp(lobes[k].sharpness * (fmin(c, 1.0) - 1));
                for (int ch = 0; ch < 3; ch++) m[ch] += g * lobes[k].amplitude[ch];
            }
            for (int ch = 0; ch < 3; ch++) {
                float y = rad[((size_t)v * texels + t) * 3 + ch];
                se += area[t] * (m[ch] - y) * (m[ch] - y);
            }
            wsum += 3 * area[t];
        }
    }
    free(dirs);
    free(area);
    /* Peak 1: only differences between quantizers are reported. */
    return 10 * log10(1.0 / (se / wsum));
}

static int measure(const args *a) {
    svdag_error e;
    svdag_sg_light_field *lf = NULL;
    if (svdag_sg_light_field_read(a->light_field, &lf, &e)) {
        fprintf(stderr, "bench_sg: %s\n", e.message);
        return 1;
    }
    svdag_sg_light_field_info li;
    svdag_sg_light_field_get_info(lf, &li);
    printf("bench_sg input name=%s voxels=%llu grid=%u directions=%ux%u samples=%u "
           "diffuse_samples=%u\n",
           a->name, (unsigned long long)li.voxel_count, 1u << li.depth, li.directions,
           li.directions, li.samples, li.diffuse_samples);

    /* Equal bytes per voxel: free RGB8 lobes of 8 bytes, fixed lobes of 6
     * (half RGB), SH coefficients of 6. */
    struct {
        svdag_sg_basis basis;
        uint32_t count;
        svdag_sg_ordering order;
    } configs[] = {
        {SVDAG_SG_BASIS_FREE, 3, SVDAG_SG_ORDER_CONSISTENT},
        {SVDAG_SG_BASIS_FIXED, 4, 0},
        {SVDAG_SG_BASIS_FREE, 6, SVDAG_SG_ORDER_CONSISTENT},
        {SVDAG_SG_BASIS_FIXED, 8, 0},
        {SVDAG_SG_BASIS_SH, 2, 0},
        {SVDAG_SG_BASIS_FREE, 7, SVDAG_SG_ORDER_CONSISTENT},
        {SVDAG_SG_BASIS_FREE, 12, SVDAG_SG_ORDER_CONSISTENT},
        {SVDAG_SG_BASIS_FIXED, 16, 0},
        {SVDAG_SG_BASIS_SH, 3, 0},
        {SVDAG_SG_BASIS_FREE, 6, SVDAG_SG_ORDER_INDEPENDENT},
    };
    size_t n_configs = sizeof configs / sizeof configs[0];
    for (size_t i = 0; i < n_configs; i++) {
        if (a->quick && configs[i].count > 8) continue;
        svdag_sg_stream *s =
            fit_one(a, lf, configs[i].basis, configs[i].count, configs[i].order, 0, 0, 1);
        svdag_sg_stream_destroy(s);
    }

    /* Filterability: consistent (several smoothness weights) against
     * independent per-voxel fits. */
    const float smoothness[] = {-1.0f, 0.002f, 0.005f, 0.02f};
    for (int k = 0; k < (a->quick ? 1 : 2); k++) {
        uint32_t lobes = k ? 8 : 4;
        for (int i = -1; i < 4; i++) {
            svdag_sg_ordering order =
                i < 0 ? SVDAG_SG_ORDER_INDEPENDENT : SVDAG_SG_ORDER_CONSISTENT;
            float beta = i < 0 ? 0 : smoothness[i];
            svdag_sg_stream *s = fit_one(a, lf, SVDAG_SG_BASIS_FREE, lobes, order, beta, 0, 0);
            svdag_sg_filter_stats f;
            svdag_sg_error_stats es;
            svdag_sg_stream_filterability(s, lf, &f);
            svdag_sg_stream_error(s, lf, 0, &es);
            printf("bench_sg filter name=%s lobes=%u order=%s smoothness=%g fit_rmse=%.3f "
                   "interpolated_rmse=%.3f "
                   "blended_rmse=%.3f interpolated_over_blended=%.3f interpolated_psnr=%.3f "
                   "blended_psnr=%.3f "
                   "axis_angle=%.2f pairs=%llu\n",
                   a->name, lobes, i < 0 ? "independent" : "consistent",
                   i < 0 ? 0.0 : (beta < 0 ? 0.0 : beta), es.relative_rmse, f.interpolated_rmse,
                   f.blended_rmse, f.interpolated_rmse / f.blended_rmse, f.interpolated_psnr,
                   f.blended_psnr, f.mean_axis_angle, (unsigned long long)f.pairs);
            svdag_sg_stream_destroy(s);
        }
    }

    /* Quantization: one fit, stored as RGB12 (near the float values), then
     * evaluated as stored, as RGB8, and through the 7-byte candidate. */
    {
        svdag_sg_stream *s12 = fit_one(a, lf, SVDAG_SG_BASIS_FREE, 8, SVDAG_SG_ORDER_CONSISTENT, 0,
                                       SVDAG_SG_ENCODING_RGB12, 0);
        svdag_sg_error_stats f, q12;
        svdag_sg_stream_error(s12, lf, 0, &f);
        svdag_sg_stream_error(s12, lf, 1, &q12);
        double base = psnr_requantized(lf, s12, NULL);
        double p7 = psnr_requantized(lf, s12, quantize7);
        svdag_sg_stream *s8 = fit_one(a, lf, SVDAG_SG_BASIS_FREE, 8, SVDAG_SG_ORDER_CONSISTENT, 0,
                                      SVDAG_SG_ENCODING_RGB8, 0);
        svdag_sg_error_stats q8;
        svdag_sg_stream_error(s8, lf, 1, &q8);
        printf("bench_sg quant name=%s lobes=8 float_psnr=%.3f rgb12_bytes=12 rgb12_psnr=%.3f "
               "rgb12_loss_db=%.3f "
               "rgb8_bytes=8 rgb8_psnr=%.3f rgb8_loss_db=%.3f candidate7_bytes=7 "
               "candidate7_loss_db=%.3f\n",
               a->name, f.psnr, q12.psnr, f.psnr - q12.psnr, q8.psnr, f.psnr - q8.psnr, base - p7);

        /* Side-file codecs of the RGB8 stream. */
        const svdag_sg_stream *one[1] = {s8};
        svdag_sg_stream_info si;
        svdag_sg_stream_get_info(s8, &si);
        uint64_t bytes[3];
        double read_seconds[3];
        for (int c = 0; c < 3; c++) {
            svdag_sg_write_options wo;
            svdag_sg_write_options_init(&wo);
            wo.raw = c == 0;
            wo.no_shuffle = c == 1;
            char path[] = "/tmp/bench_sg_XXXXXX";
            int fd = mkstemp(path);
            if (fd >= 0) close(fd);
            svdag_sg_file_write(path, one, 1, &li, NULL, &wo, &bytes[c], &e);
            double t0 = wall_now();
            svdag_sg_file *file = NULL;
            for (int rep = 0; rep < 5; rep++) {
                svdag_sg_file_destroy(file);
                file = NULL;
                svdag_sg_file_read(path, &file, &e);
            }
            read_seconds[c] = (wall_now() - t0) / 5;
            svdag_sg_file_destroy(file);
            remove(path);
        }
        double raw = (double)si.element_count * si.element_bytes;
        printf("bench_sg codec name=%s lobes=8 elements=%llu element_bytes=%u "
               "raw_bytes_per_element=%.2f "
               "zstd_bytes_per_element=%.2f planes_bytes_per_element=%.2f zstd_ratio=%.3f "
               "planes_ratio=%.3f "
               "read_mb_per_s_raw=%.0f read_mb_per_s_zstd=%.0f read_mb_per_s_planes=%.0f\n",
               a->name, (unsigned long long)si.element_count, si.element_bytes,
               (double)bytes[0] / (double)si.element_count,
               (double)bytes[1] / (double)si.element_count,
               (double)bytes[2] / (double)si.element_count, raw / (double)bytes[1],
               raw / (double)bytes[2], raw / read_seconds[0] * 1e-6, raw / read_seconds[1] * 1e-6,
               raw / read_seconds[2] * 1e-6);
        svdag_sg_stream_destroy(s12);
        svdag_sg_stream_destroy(s8);
    }

    /* Visibility lobes. */
    if (li.has_visibility) {
        for (uint32_t k = 1; k <= 4; k *= 2) {
            svdag_sg_fit_options fo;
            svdag_sg_fit_options_init(&fo);
            fo.lobe_count = 1;
            fo.visibility_lobe_count = k;
            fo.thread_count = a->threads;
            svdag_sg_stream *s = NULL, *v = NULL;
            double t0 = wall_now();
            if (svdag_sg_fit(lf, &fo, &s, &v, NULL, &e) == SVDAG_OK) {
                svdag_sg_error_stats es;
                svdag_sg_stream_error(v, lf, 1, &es);
                printf("bench_sg vis name=%s lobes=%u bytes=%u rmse=%.3f psnr=%.3f seconds=%.2f\n",
                       a->name, k, 8 * k, es.relative_rmse, es.psnr, wall_now() - t0);
            }
            svdag_sg_stream_destroy(s);
            svdag_sg_stream_destroy(v);
        }
    }

    /* LOD layout: elements for the inner nodes. */
    {
        svdag_sg_fit_options fo;
        svdag_sg_fit_options_init(&fo);
        fo.lobe_count = 6;
        fo.layout = SVDAG_SG_LAYOUT_LOD;
        fo.thread_count = a->threads;
        svdag_sg_stream *s = NULL;
        svdag_sg_fit_stats st;
        double c0 = cpu_now();
        if (svdag_sg_fit(lf, &fo, &s, NULL, &st, &e) == SVDAG_OK) {
            svdag_sg_stream_info si;
            svdag_sg_stream_get_info(s, &si);
            printf("bench_sg lod name=%s lobes=6 elements=%llu voxels=%llu element_overhead=%.3f "
                   "psnr_quantized=%.3f "
                   "cpu_seconds=%.2f\n",
                   a->name, (unsigned long long)si.element_count,
                   (unsigned long long)li.voxel_count,
                   (double)si.element_count / (double)li.voxel_count - 1, st.psnr_quantized,
                   cpu_now() - c0);
        }
        svdag_sg_stream_destroy(s);
    }
    svdag_sg_light_field_destroy(lf);
    return 0;
}

int main(int argc, char **argv) {
    args a;
    if (parse(argc, argv, &a) != 0) {
        fprintf(stderr,
                "usage: bench_sg --light-field FILE.svlf [--name NAME] [--threads N] [--quick]\n"
                "       bench_sg --mesh MESH --env ENV --save-light-field FILE.svlf [--depth D]\n"
                "                [--directions R] [--samples S] [--diffuse-samples S] [--texture "
                "FILE]\n"
                "                [--roughness R] [--metallic M] [--name NAME] [--threads N]\n");
        return 2;
    }
    return a.light_field ? measure(&a) : bake(&a);
}
