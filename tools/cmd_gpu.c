/*
 * svdag gpu - run the GLSL decoders (shaders/) through Vulkan
 *
 * SYNOPSIS
 *   svdag gpu info   [DEVICE OPTIONS] [--format text|json]
 *   svdag gpu decode [DEVICE OPTIONS] FILE OUT [--stream S] [--first I] [--count N]
 *   svdag gpu render [DEVICE OPTIONS] FILE OUT.png [--exr OUT.exr] [--size WxH]
 *                    [--azimuth DEG] [--elevation DEG] [--distance D] [--fov DEG] [--up y|z]
 *                    [--part P] [--stream S] [--frames N] [--cpu]
 *
 * DESCRIPTION
 *   FILE is opened and fully validated by libsvdag, its compressed sections
 *   are decoded, and the resulting image is uploaded to a Vulkan device,
 *   where compute shaders built from shaders/svdag_decode.h (the same
 *   decoder the C reference compiles) answer the queries.
 *
 *   info prints the device that would be used.
 *
 *   (The same decoders answer the conformance protocol through
 *   conformance/adapters/vulkan_decoder, built with the conformance suite.)
 *
 *   decode writes elements I .. I+N-1 of stream S (default raw:0, all
 *   elements) decoded on the device to OUT ("-": standard output), one line
 *   per element: its channel values separated by spaces (f32 channels as
 *   %.9g), after a first line `svdag-gpu-decode 1 S first I count N`.
 *
 *   render ray casts part P (default 0) to a PNG (sRGB) and, with --exr, an
 *   OpenEXR file (linear RGBA float): an orbit camera around the centre of
 *   the part's occupied box (in cubes of 1/32 of its grid), azimuth and
 *   elevation in degrees (--yaw and --pitch: deprecated aliases) (default 35 and 25), distance in extents of the box's
 *   longest side from its centre (default 1.6), vertical field of view
 *   (default 40), up axis y or z (default: the file's svdag.up_axis, else y); voxel colours from stream S (default the
 *   first of raw:0, native:0, fixed-ia:0, legacy-ib:0 present), white
 *   without one. --frames N renders N times and reports the mean time per
 *   frame on stderr. --cpu renders with the C build of the decoder instead
 *   (no device needed), the reference the device image is compared with.
 *
 * DEVICE OPTIONS
 *   --device any|lavapipe   any: the best device present (discrete GPU
 *                           first); lavapipe: Mesa's CPU device, with the
 *                           loader pinned to its driver unless
 *                           VK_DRIVER_FILES is set. Default any.
 *   --validation            enable VK_LAYER_KHRONOS_validation; any message
 *                           it reports fails the command (exit 4).
 *   --max-memory BYTES      decoded bytes FILE may use (K, M, G, T suffixes);
 *                           default 1024 x its size, 64 MiB to 64 GiB.
 *
 * STREAMS
 *   raw:K, legacy-ib:K, fixed-ia:K, native:K: the attribute section of that
 *   type with param K (as in the conformance protocol).
 *
 * EXIT STATUS
 *   0 done; 1 usage; 2 I/O error; 3 FILE invalid; 4 runtime error (a Vulkan
 *   call failed, the validation layer reported a message); 5 unsupported:
 *   no Vulkan device (or none of the kind asked for), a device without
 *   shaderInt64 or bufferDeviceAddress, the validation layer missing, or a
 *   stream codec the shaders do not decode.
 */
#include <errno.h>
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gpu_output.h"
#include "cli_commands.h"
#include "cli_common.h"
#include "svdag.h"
#include "svdag_decode.h"
#include "svdag_gpu.h"
#include "svdag_gpu_image.h"

#define CMD "gpu"

static int gpu_exit(svdag_result s) {
    if (s == SVDAG_GPU_ERR_NO_DEVICE || s == SVDAG_GPU_ERR_NO_FEATURE ||
        s == SVDAG_GPU_ERR_NO_LAYER)
        return CLI_EXIT_UNSUPPORTED;
    return CLI_EXIT_RUNTIME;
}

/* The read options of the files this command opens (--max-memory). */
static svdag_read_options read_options = {.struct_size = sizeof read_options};

/* Parses --device / --validation / --max-memory at argv[*i]; 1 taken, 0
 * not, -1 error. */
static int device_option(int argc, char **argv, int *i, svdag_gpu_options *o) {
    const char *v = NULL;
    int m = cli_max_memory_option(CMD, argc, argv, i, &read_options);
    if (m) return m;
    if (!strcmp(argv[*i], "--validation")) {
        o->validation = 1;
        return 1;
    }
    int r = cli_option_value(CMD, argc, argv, i, "--device", &v);
    if (r <= 0) return r;
    if (!strcmp(v, "any"))
        o->device = SVDAG_GPU_DEVICE_ANY;
    else if (!strcmp(v, "lavapipe"))
        o->device = SVDAG_GPU_DEVICE_LAVAPIPE;
    else {
        cli_usage_error(CMD, "--device takes any or lavapipe, not %s", v);
        return -1;
    }
    return 1;
}

static int open_gpu(const svdag_gpu_options *o, svdag_gpu **out) {
    char message[512];
    svdag_result s = svdag_gpu_create(o, out, message, sizeof message);
    if (s) {
        cli_error(CMD, NULL, "%s: %s", svdag_result_string(s), message);
        return gpu_exit(s);
    }
    return 0;
}

/* The validation layer's verdict at the end of a command. */
static int finish_gpu(svdag_gpu *gpu, int status) {
    if (gpu && svdag_gpu_validation_count(gpu) && status == 0) {
        cli_error(CMD, NULL, "the validation layer reported %u messages",
                  svdag_gpu_validation_count(gpu));
        status = CLI_EXIT_RUNTIME;
    }
    svdag_gpu_destroy(gpu);
    return status;
}

/* A decimal unsigned 64-bit number; 0 for anything else, overflow included. */
static int parse_u64(const char *text, uint64_t *out) {
    if (!cli_is_decimal(text)) return 0;
    errno = 0;
    unsigned long long v = strtoull(text, NULL, 10);
    if (errno == ERANGE) return 0;
    *out = (uint64_t)v;
    return 1;
}

static int parse_stream(const char *text, svdag_gpu_stream *out) {
    static const struct {
        const char *name;
        uint32_t kind;
    } names[] = {{"raw", SVDAG_DEC_STREAM_RAW},
                 {"legacy-ib", SVDAG_DEC_STREAM_LEGACY_IB},
                 {"fixed-ia", SVDAG_DEC_STREAM_FIXED_IA},
                 {"native", SVDAG_DEC_STREAM_NATIVE}};
    const char *colon = strchr(text, ':');
    if (!colon || !cli_is_decimal(colon + 1)) return 0;
    for (size_t i = 0; i < sizeof names / sizeof *names; i++)
        if (strlen(names[i].name) == (size_t)(colon - text) &&
            !strncmp(text, names[i].name, (size_t)(colon - text))) {
            out->kind = names[i].kind;
            out->param = (uint32_t)strtoul(colon + 1, NULL, 10);
            return 1;
        }
    return 0;
}

/* A validated file and its decoder image. */
typedef struct loaded {
    uint8_t *bytes;
    svdag_reader *reader;
    svdag_gpu_image image;
    svdag_dag dag;
} loaded;

static int load(const char *path, loaded *l) {
    memset(l, 0, sizeof *l);
    /* The image is built from the file's bytes, so it is read whole (a
     * regular file only: a FIFO would block or never end). */
    size_t size = 0;
    int status = cli_read_regular_file(CMD, path, &l->bytes, &size);
    if (status != CLI_EXIT_OK) return status;
    svdag_error e;
    svdag_result r = svdag_reader_open_memory(l->bytes, size, &read_options, &l->reader, &e);
    if (!r) r = svdag_gpu_image_build(l->reader, l->bytes, size, &l->image, &e);
    if (r) {
        cli_error_result(CMD, path, r, &e);
        return cli_exit_code_for_result(r);
    }
    l->dag = svdag_dag_load(l->image.data);
    if (l->dag.status != SVDAG_DEC_OK) {
        cli_error(CMD, path, "the decoder cannot read this image (status %u)", l->dag.status);
        return CLI_EXIT_INVALID;
    }
    return 0;
}

static void unload(loaded *l) {
    svdag_gpu_image_free(&l->image);
    svdag_reader_close(l->reader);
    free(l->bytes);
}

/* ---- info ------------------------------------------------------------- */

static int gpu_info(int argc, char **argv) {
    svdag_gpu_options o;
    svdag_gpu_options_init(&o);
    int json = 0;
    for (int i = 2; i < argc; i++) {
        int r = device_option(argc, argv, &i, &o);
        if (r < 0) return CLI_EXIT_USAGE;
        if (r) continue;
        if ((r = cli_format_option(CMD, argc, argv, &i, &json)) != 0) {
            if (r < 0) return CLI_EXIT_USAGE;
            continue;
        }
        return cli_usage_error(CMD, "unexpected argument %s", argv[i]);
    }
    svdag_gpu *gpu = NULL;
    int status = open_gpu(&o, &gpu);
    if (status) return status;
    if (json) {
        fputs("{\"device\": ", stdout);
        cli_json_cstring(stdout, svdag_gpu_device_name(gpu));
        printf(", \"requested\": \"%s\", \"validation\": %s}\n",
               o.device == SVDAG_GPU_DEVICE_LAVAPIPE ? "lavapipe" : "any",
               o.validation ? "true" : "false");
    } else
        printf("device: %s\n", svdag_gpu_device_name(gpu));
    return finish_gpu(gpu, 0);
}

/* ---- decode ------------------------------------------------------------- */

static int gpu_decode(int argc, char **argv) {
    svdag_gpu_options o;
    svdag_gpu_options_init(&o);
    const char *pos[2];
    int npos = 0;
    svdag_gpu_stream stream = {SVDAG_DEC_STREAM_RAW, 0};
    const char *stream_name = "raw:0";
    uint64_t first = 0, count = UINT64_MAX;
    int have_first = 0, have_count = 0;
    for (int i = 2; i < argc; i++) {
        const char *v = NULL;
        int r = device_option(argc, argv, &i, &o);
        if (r < 0) return CLI_EXIT_USAGE;
        if (r) continue;
        if ((r = cli_option_value(CMD, argc, argv, &i, "--stream", &v)) != 0) {
            if (r < 0 || !parse_stream(v, &stream))
                return cli_usage_error(CMD, "--stream takes e.g. raw:0");
            stream_name = v;
        } else if ((r = cli_option_value(CMD, argc, argv, &i, "--first", &v)) != 0) {
            if (r < 0 || !parse_u64(v, &first))
                return cli_usage_error(CMD, "--first takes an index");
            have_first = 1;
        } else if ((r = cli_option_value(CMD, argc, argv, &i, "--count", &v)) != 0) {
            if (r < 0 || !parse_u64(v, &count))
                return cli_usage_error(CMD, "--count takes a number");
            have_count = 1;
        } else if (cli_is_option(argv[i])) {
            return cli_usage_error(CMD, "unknown option %s", argv[i]);
        } else {
            if (npos == 2) return cli_usage_error(CMD, "decode takes FILE OUT");
            pos[npos++] = argv[i];
        }
    }
    if (npos != 2) return cli_usage_error(CMD, "decode takes FILE OUT");
    loaded l;
    int status = load(pos[0], &l);
    if (status) {
        unload(&l);
        return status;
    }
    svdag_stream s = svdag_stream_find(l.image.data, &l.dag, stream.kind, stream.param);
    if (s.kind == SVDAG_DEC_STREAM_NONE) {
        cli_error(CMD, pos[0], "no such stream");
        unload(&l);
        return CLI_EXIT_RUNTIME;
    }
    if (!svdag_gpu_codec_supported(s.kind)) {
        cli_error(CMD, pos[0], "the shaders do not decode this stream's codec");
        unload(&l);
        return CLI_EXIT_UNSUPPORTED;
    }
    /* A range outside the stream is a mistake to report, not an empty
     * success: --first past the end decoded nothing and exited 0. */
    if (have_first && first >= s.element_count) {
        cli_error(CMD, pos[0],
                  "--first %" PRIu64 " is past the end: %s has %" PRIu64 " elements (0..%" PRIu64
                  ")",
                  first, stream_name, s.element_count, s.element_count ? s.element_count - 1 : 0);
        unload(&l);
        return CLI_EXIT_USAGE;
    }
    if (have_count && (count == 0 || count > s.element_count - first)) {
        cli_error(CMD, pos[0],
                  "--count %" PRIu64 " from element %" PRIu64 " is not inside "
                  "the %" PRIu64 " elements of %s",
                  count, first, s.element_count, stream_name);
        unload(&l);
        return CLI_EXIT_USAGE;
    }
    if (count > s.element_count - first) count = s.element_count - first;
    uint32_t channels = s.channel_count < 1 ? 1 : s.channel_count > 16 ? 16 : s.channel_count;
    svdag_gpu *gpu = NULL;
    if ((status = open_gpu(&o, &gpu))) {
        unload(&l);
        return status;
    }
    svdag_gpu_buffer *buffer = NULL;
    uint32_t *values = malloc((size_t)(count ? count : 1) * channels * 4);
    double seconds = 0;
    svdag_result gs = values ? svdag_gpu_upload(gpu, l.image.data, l.image.size, &buffer)
                             : SVDAG_ERR_OUT_OF_MEMORY;
    if (!gs)
        gs = svdag_gpu_run_decode(gpu, buffer, stream, first, count, channels, values, NULL,
                                  &seconds);
    if (gs) {
        cli_error(CMD, pos[0], "%s: %s", svdag_result_string(gs), svdag_gpu_message(gpu));
        status = gpu_exit(gs);
    }
    FILE *out = NULL;
    if (!status) {
        out = strcmp(pos[1], "-") ? fopen(pos[1], "w") : stdout;
        if (!out) {
            cli_error(CMD, pos[1], "%s", strerror(errno));
            status = CLI_EXIT_IO;
        }
    }
    if (!status) {
        fprintf(out, "svdag-gpu-decode 1 %s first %" PRIu64 " count %" PRIu64 "\n", stream_name,
                first, count);
        for (uint64_t i = 0; i < count; i++) {
            for (uint32_t c = 0; c < channels; c++) {
                uint32_t w = values[i * channels + c];
                if (s.kind == SVDAG_DEC_STREAM_RAW && s.channel_type == 2) {
                    float f;
                    memcpy(&f, &w, sizeof f);
                    fprintf(out, c ? " %.9g" : "%.9g", (double)f);
                } else {
                    fprintf(out, c ? " %" PRIu32 : "%" PRIu32, w);
                }
            }
            fputc('\n', out);
        }
        if (out != stdout && fclose(out) != 0) status = CLI_EXIT_IO;
        fprintf(stderr, "svdag gpu: decoded %" PRIu64 " elements on %s in %.3f ms\n", count,
                svdag_gpu_device_name(gpu), seconds * 1e3);
    }
    free(values);
    svdag_gpu_buffer_destroy(buffer);
    unload(&l);
    return finish_gpu(gpu, status);
}

/* ---- render ------------------------------------------------------------- */

static int parse_float(const char *text, float *out) {
    char *end = NULL;
    errno = 0;
    double v = strtod(text, &end);
    if (errno || !*text || *end) return 0;
    *out = (float)v;
    return 1;
}

/* The first colour stream present, for --stream's default. */
static svdag_gpu_stream default_stream(const loaded *l) {
    static const uint32_t kinds[] = {SVDAG_DEC_STREAM_RAW, SVDAG_DEC_STREAM_NATIVE,
                                     SVDAG_DEC_STREAM_FIXED_IA, SVDAG_DEC_STREAM_LEGACY_IB};
    for (size_t i = 0; i < sizeof kinds / sizeof *kinds; i++) {
        svdag_stream s = svdag_stream_find(l->image.data, &l->dag, kinds[i], 0);
        if (s.kind == kinds[i] && svdag_gpu_codec_supported(kinds[i]))
            return (svdag_gpu_stream){kinds[i], 0};
    }
    return (svdag_gpu_stream){0, 0};
}

/* The occupied box of a part, in cubes of 1/32 of its grid: where the
 * camera looks (a model rarely fills its power-of-two grid). */
static void occupied_box(const loaded *l, const svdag_part *part, float lo[3], float hi[3]) {
    uint32_t level = part->depth < 5 ? part->depth : 5, n = 1u << level,
             cell = 1u << (part->depth - level);
    int any = 0;
    for (int a = 0; a < 3; a++) {
        lo[a] = (float)(1u << part->depth);
        hi[a] = 0;
    }
    for (uint32_t z = 0; z < n; z++)
        for (uint32_t y = 0; y < n; y++)
            for (uint32_t x = 0; x < n; x++) {
                svdag_node nd = svdag_node_at(l->image.data, &l->dag, part, x * cell, y * cell,
                                              z * cell, level, 0);
                if (!nd.found) continue;
                any = 1;
                uint32_t c[3] = {x, y, z};
                for (int a = 0; a < 3; a++) {
                    if ((float)(c[a] * cell) < lo[a]) lo[a] = (float)(c[a] * cell);
                    if ((float)((c[a] + 1) * cell) > hi[a]) hi[a] = (float)((c[a] + 1) * cell);
                }
            }
    if (!any)
        for (int a = 0; a < 3; a++) {
            lo[a] = 0;
            hi[a] = (float)(1u << part->depth);
        }
}

/* The C build of the decoder's ray caster, for --cpu. */
static void render_cpu(const loaded *l, uint32_t part_index, svdag_gpu_stream stream,
                       const svdag_gpu_camera *c, float *rgba32f, uint8_t *rgba8) {
    svdag_part part = svdag_part_load(l->image.data, &l->dag, part_index);
    svdag_stream s = svdag_stream_find(l->image.data, &l->dag, stream.kind, stream.param);
    svdag_camera cam;
    memcpy(cam.eye, c->eye, sizeof cam.eye);
    memcpy(cam.forward, c->forward, sizeof cam.forward);
    memcpy(cam.right, c->right, sizeof cam.right);
    memcpy(cam.up, c->up, sizeof cam.up);
    memcpy(cam.light, c->light, sizeof cam.light);
    cam.width = c->width;
    cam.height = c->height;
    cam.max_steps = c->max_steps;
    for (uint32_t y = 0; y < c->height; y++)
        for (uint32_t x = 0; x < c->width; x++) {
            svdag_pixel p = svdag_render_pixel(l->image.data, &l->dag, &part, &s, &cam, x, y);
            size_t at = (size_t)y * c->width + x;
            rgba32f[4 * at] = p.r;
            rgba32f[4 * at + 1] = p.g;
            rgba32f[4 * at + 2] = p.b;
            rgba32f[4 * at + 3] = 1.0f;
            memcpy(rgba8 + 4 * at, &p.rgba8, 4); /* R in the low byte: little-endian host */
        }
}

static int gpu_render(int argc, char **argv) {
    svdag_gpu_options o;
    svdag_gpu_options_init(&o);
    const char *pos[2];
    int npos = 0, cpu = 0, have_stream = 0, have_up = 0;
    const char *exr = NULL;
    uint32_t width = 512, height = 512, part = 0, frames = 1, up = 1;
    float yaw = 35, pitch = 25, distance = 1.6f, fov = 40;
    svdag_gpu_stream stream = {0, 0};
    for (int i = 2; i < argc; i++) {
        const char *v = NULL;
        int r = device_option(argc, argv, &i, &o);
        if (r < 0) return CLI_EXIT_USAGE;
        if (r) continue;
        if (!strcmp(argv[i], "--cpu")) {
            cpu = 1;
        } else if ((r = cli_option_value(CMD, argc, argv, &i, "--exr", &v)) != 0) {
            if (r < 0) return CLI_EXIT_USAGE;
            exr = v;
        } else if ((r = cli_option_value(CMD, argc, argv, &i, "--size", &v)) != 0) {
            unsigned w = 0, h = 0;
            char tail = 0;
            if (r < 0 || sscanf(v, "%ux%u%c", &w, &h, &tail) != 2 || !w || !h || w > 16384 ||
                h > 16384)
                return cli_usage_error(CMD, "--size takes WxH, e.g. 512x512");
            width = w;
            height = h;
        } else if ((r = cli_option_value(CMD, argc, argv, &i, "--stream", &v)) != 0) {
            if (r < 0 || !parse_stream(v, &stream))
                return cli_usage_error(CMD, "--stream takes e.g. raw:0");
            have_stream = 1;
        } else if ((r = cli_option_value(CMD, argc, argv, &i, "--part", &v)) != 0) {
            if (r < 0 || cli_parse_u32(CMD, "--part", v, 0, UINT32_MAX, &part))
                return CLI_EXIT_USAGE;
        } else if ((r = cli_option_value(CMD, argc, argv, &i, "--frames", &v)) != 0) {
            if (r < 0 || cli_parse_u32(CMD, "--frames", v, 1, 100000, &frames))
                return CLI_EXIT_USAGE;
        } else if ((r = cli_option_value(CMD, argc, argv, &i, "--up", &v)) != 0) {
            if (r < 0 || (strcmp(v, "y") && strcmp(v, "z")))
                return cli_usage_error(CMD, "--up takes y or z");
            up = v[0] == 'z' ? 2 : 1;
            have_up = 1;
        } else if ((r = cli_option_value(CMD, argc, argv, &i, "--azimuth", &v)) != 0) {
            if (r < 0 || !parse_float(v, &yaw))
                return cli_usage_error(CMD, "--azimuth takes degrees");
        } else if ((r = cli_option_value(CMD, argc, argv, &i, "--elevation", &v)) != 0) {
            if (r < 0 || !parse_float(v, &pitch) || pitch < -90 || pitch > 90)
                return cli_usage_error(CMD, "--elevation takes degrees in -90..90");
        } else if ((r = cli_option_value(CMD, argc, argv, &i, "--yaw", &v)) != 0) {
            /* The names of `svdag render` are the ones kept; these stay as
             * deprecated aliases. */
            if (r < 0 || !parse_float(v, &yaw)) return cli_usage_error(CMD, "--yaw takes degrees");
            fputs("svdag gpu: warning: --yaw is deprecated; use --azimuth\n", stderr);
        } else if ((r = cli_option_value(CMD, argc, argv, &i, "--pitch", &v)) != 0) {
            if (r < 0 || !parse_float(v, &pitch))
                return cli_usage_error(CMD, "--pitch takes degrees");
            fputs("svdag gpu: warning: --pitch is deprecated; use --elevation\n", stderr);
        } else if ((r = cli_option_value(CMD, argc, argv, &i, "--distance", &v)) != 0) {
            if (r < 0 || !parse_float(v, &distance) || distance <= 0)
                return cli_usage_error(CMD, "--distance takes a positive number");
        } else if ((r = cli_option_value(CMD, argc, argv, &i, "--fov", &v)) != 0) {
            if (r < 0 || !parse_float(v, &fov) || fov <= 0 || fov >= 180)
                return cli_usage_error(CMD, "--fov takes degrees in (0, 180)");
        } else if (cli_is_option(argv[i])) {
            return cli_usage_error(CMD, "unknown option %s", argv[i]);
        } else {
            if (npos == 2) return cli_usage_error(CMD, "render takes FILE OUT.png");
            pos[npos++] = argv[i];
        }
    }
    if (npos != 2) return cli_usage_error(CMD, "render takes FILE OUT.png");
    loaded l;
    int status = load(pos[0], &l);
    if (status) {
        unload(&l);
        return status;
    }
    /* Without --up, the axis the file's svdag.up_axis names. */
    if (!have_up && cli_file_up_axis(l.reader) == 2) up = 2;
    svdag_part pinfo = svdag_part_load(l.image.data, &l.dag, part);
    if (!pinfo.valid) {
        cli_error(CMD, pos[0], "no part %u", part);
        unload(&l);
        return CLI_EXIT_USAGE;
    }
    if (!have_stream)
        stream = default_stream(&l);
    else if (!svdag_gpu_codec_supported(stream.kind)) {
        cli_error(CMD, pos[0], "the shaders do not decode this stream's codec");
        unload(&l);
        return CLI_EXIT_UNSUPPORTED;
    }
    svdag_gpu_camera cam;
    float lo[3], hi[3];
    occupied_box(&l, &pinfo, lo, hi);
    gpu_frame_camera(lo, hi, pinfo.depth, yaw, pitch, distance, fov, up, width, height, &cam);
    size_t pixels = (size_t)width * height;
    float *rgba32f = malloc(pixels * 16);
    uint8_t *rgba8 = malloc(pixels * 4);
    svdag_gpu *gpu = NULL;
    double total = 0;
    const char *device = "the C decoder (--cpu)";
    if (!rgba32f || !rgba8) {
        cli_error(CMD, NULL, "out of memory");
        status = CLI_EXIT_RUNTIME;
    } else if (cpu) {
        for (uint32_t f = 0; f < frames; f++) {
            double t0 = cli_now_seconds();
            render_cpu(&l, part, stream, &cam, rgba32f, rgba8);
            total += cli_now_seconds() - t0;
        }
    } else if (!(status = open_gpu(&o, &gpu))) {
        device = svdag_gpu_device_name(gpu);
        svdag_gpu_buffer *buffer = NULL;
        svdag_result gs = svdag_gpu_upload(gpu, l.image.data, l.image.size, &buffer);
        for (uint32_t f = 0; f < frames && !gs; f++) {
            double t = 0;
            gs = svdag_gpu_render(gpu, buffer, part, stream, &cam, rgba32f, rgba8, NULL, &t);
            total += t;
        }
        if (gs) {
            cli_error(CMD, pos[0], "%s: %s", svdag_result_string(gs), svdag_gpu_message(gpu));
            status = gpu_exit(gs);
        }
        svdag_gpu_buffer_destroy(buffer);
    }
    if (!status && gpu_write_png(pos[1], rgba8, width, height)) {
        cli_error(CMD, pos[1], "cannot write the PNG");
        status = CLI_EXIT_IO;
    }
    char message[256] = "";
    if (!status && exr && gpu_write_exr(exr, rgba32f, width, height, message, sizeof message)) {
        cli_error(CMD, exr, "cannot write the EXR%s%s", message[0] ? ": " : "", message);
        status = CLI_EXIT_IO;
    }
    if (!status)
        fprintf(stderr, "svdag gpu: %ux%u on %s: %.2f ms per frame (%u frames)\n", width, height,
                device, total * 1e3 / frames, frames);
    free(rgba32f);
    free(rgba8);
    unload(&l);
    return finish_gpu(gpu, status);
}

static void print_usage(FILE *out) {
    fputs("usage: svdag gpu info   [DEVICE OPTIONS] [--format text|json]\n"
          "       svdag gpu decode [DEVICE OPTIONS] FILE OUT [--stream S] [--first I] [--count N]\n"
          "       svdag gpu render [DEVICE OPTIONS] FILE OUT.png [--exr OUT.exr] [--size WxH]\n"
          "                        [--azimuth DEG] [--elevation DEG] [--distance D] [--fov DEG]\n"
          "                        [--up y|z] [--part P] [--stream S] [--frames N] [--cpu]\n"
          "Runs the GLSL decoders of shaders/ through Vulkan: info names the device,\n"
          "decode writes decoded elements as text, render ray casts a part to a PNG.\n"
          "\n"
          "device options:\n"
          "  --device any|lavapipe  any (default): the best device present, discrete\n"
          "                         first; lavapipe: Mesa's CPU device\n"
          "  --validation           enable the Vulkan validation layer; any message fails\n"
          "                         the command (exit 4)\n"
          "  --max-memory SIZE      decoded bytes FILE may use, K, M, G, T (powers of\n"
          "                         1024) or none; default 1024 x its size, 64 MiB..64 GiB\n"
          "info:\n"
          "  --format text|json     \"device: NAME\" (default) or one JSON object on stdout\n"
          "decode:\n"
          "  --stream S             raw:K, legacy-ib:K, fixed-ia:K or native:K: the\n"
          "                         attribute section of that type with param K (default\n"
          "                         raw:0)\n"
          "  --first I              first element, 0..2^64-1 (default 0)\n"
          "  --count N              elements, 1..2^64-1 (default: to the end)\n"
          "  OUT                    one line per element (\"-\": stdout) after the line\n"
          "                         `svdag-gpu-decode 1 S first I count N`\n"
          "render:\n"
          "  --exr OUT.exr          also write linear RGBA float OpenEXR\n"
          "  --size WxH             image size in pixels, each 1..16384 (default 512x512)\n"
          "  --azimuth DEG          orbit angle around the up axis in degrees (default 35)\n"
          "  --elevation DEG        angle above the horizon in degrees, -90..90 (default 25)\n"
          "                         (--yaw and --pitch: deprecated aliases of the two)\n"
          "  --distance D           camera distance from the box centre, in lengths of the\n"
          "                         occupied box's longest side, > 0 (default 1.6)\n"
          "  --fov DEG              vertical field of view in degrees, (0, 180) (default 40)\n"
          "  --up y|z               the up axis (default: the file's svdag.up_axis, else y)\n"
          "  --part P               the part to render, 0..2^32-1 (default 0)\n"
          "  --stream S             the colours, as for decode (default: the first of\n"
          "                         raw:0, native:0, fixed-ia:0, legacy-ib:0; white if none)\n"
          "  --frames N             render N times, 1..100000, and print the mean time per\n"
          "                         frame on stderr (default 1)\n"
          "  --cpu                  render with the C build of the decoder (no device)\n",
          out);
}

static int wants_help(int argc, char **argv) {
    for (int i = 2; i < argc; i++) {
        if (!strcmp(argv[i], "--")) return 0;
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) return 1;
    }
    return 0;
}

int cmd_gpu(int argc, char **argv) {
    if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
        print_usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? CLI_EXIT_USAGE : CLI_EXIT_OK;
    }
    /* `svdag gpu render --help` (any subcommand) prints the same help. */
    if (wants_help(argc, argv)) {
        print_usage(stdout);
        return CLI_EXIT_OK;
    }
    if (!strcmp(argv[1], "info")) return gpu_info(argc, argv);
    if (!strcmp(argv[1], "decode")) return gpu_decode(argc, argv);
    if (!strcmp(argv[1], "render")) return gpu_render(argc, argv);
    return cli_usage_error(CMD, "unknown gpu command %s", argv[1]);
}
