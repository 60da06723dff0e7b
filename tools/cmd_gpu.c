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
#include "cli_options.h"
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

/* The options of the three subcommands. */
typedef struct gpu_arguments {
    svdag_gpu_options gpu;
    svdag_read_options read_options;
    int json;
    svdag_gpu_stream stream;
    const char *stream_name;
    int have_stream;
    uint64_t first, count;
    int have_first, have_count;
    const char *exr;
    uint32_t width, height, part, frames, up;
    int have_up, cpu;
    float azimuth, elevation, distance, fov;
} gpu_arguments;

_Static_assert(sizeof(svdag_gpu_device_kind) == sizeof(int), "stored through an int field");
static const char *const device_names[] = {"any", "lavapipe", NULL};
static const int device_values[] = {SVDAG_GPU_DEVICE_ANY, SVDAG_GPU_DEVICE_LAVAPIPE};

#define FIELD(member) CLI_FIELD(gpu_arguments, member)
static const cli_option device_rows[] = {
    {.name = "--device",
     .kind = CLI_OPTION_ENUM,
     .field = FIELD(gpu.device),
     .choices = device_names,
     .choice_values = device_values,
     .help = "any: the best device present, discrete first; lavapipe: Mesa's CPU device",
     .default_text = "any"},
    {.name = "--validation",
     .kind = CLI_OPTION_FLAG,
     .field = FIELD(gpu.validation),
     .help = "enable the Vulkan validation layer; any message fails the command (exit 4)"},
    CLI_OPTION_MAX_MEMORY(gpu_arguments, read_options),
    {0},
};
#undef FIELD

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

/* raw:K, legacy-ib:K, fixed-ia:K or native:K. */
static int parse_stream(const char *command, const cli_option *option, const char *text,
                        void *base) {
    static const struct {
        const char *name;
        uint32_t kind;
    } names[] = {{"raw", SVDAG_DEC_STREAM_RAW},
                 {"legacy-ib", SVDAG_DEC_STREAM_LEGACY_IB},
                 {"fixed-ia", SVDAG_DEC_STREAM_FIXED_IA},
                 {"native", SVDAG_DEC_STREAM_NATIVE}};
    gpu_arguments *a = base;
    const char *colon = strchr(text, ':');
    if (colon && cli_is_decimal(colon + 1) && strlen(colon + 1) <= 9)
        for (size_t i = 0; i < sizeof names / sizeof *names; i++)
            if (strlen(names[i].name) == (size_t)(colon - text) &&
                !strncmp(text, names[i].name, (size_t)(colon - text))) {
                a->stream.kind = names[i].kind;
                a->stream.param = (uint32_t)strtoul(colon + 1, NULL, 10);
                a->stream_name = text;
                return 0;
            }
    return cli_option_error(command, option,
                            "must be raw:K, legacy-ib:K, fixed-ia:K or native:K, got '%s'", text);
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

static const cli_option info_rows[] = {
    {.name = "--format",
     .kind = CLI_OPTION_CUSTOM,
     .field = CLI_FIELD(gpu_arguments, json),
     .metavar = "text|json",
     .parse = cli_option_parse_format,
     .help = "\"device: NAME\" (default) or one JSON object on stdout"},
    {0},
};

static const cli_command_spec info_spec = {
    .name = "gpu info",
    .description = "Names the Vulkan device the other subcommands would use.",
};

/* Parses a subcommand's arguments (argv[0] its name) into *a; returns 0,
 * -1 after --help, or a usage exit code. */
static int parse_subcommand(const cli_command_spec *spec, const cli_option *rows, int argc,
                            char **argv, gpu_arguments *a, const char **positionals) {
    memset(a, 0, sizeof *a);
    svdag_gpu_options_init(&a->gpu);
    a->read_options.struct_size = sizeof a->read_options;
    a->stream.kind = SVDAG_DEC_STREAM_RAW;
    a->stream_name = "raw:0";
    a->count = UINT64_MAX;
    a->width = a->height = 512;
    a->frames = 1;
    a->up = 1;
    a->azimuth = 35;
    a->elevation = 25;
    a->distance = 1.6f;
    a->fov = 40;
    const cli_option_group groups[] = {{device_rows, a, "device options"}, {rows, a, NULL}};
    int status = cli_options_parse(spec, groups, 2, argc, argv, positionals, NULL);
    read_options = a->read_options;
    return status;
}

static int gpu_info(int argc, char **argv) {
    gpu_arguments a;
    int parsed = parse_subcommand(&info_spec, info_rows, argc - 1, argv + 1, &a, NULL);
    if (parsed != 0) return parsed < 0 ? CLI_EXIT_OK : parsed;
    const svdag_gpu_options o = a.gpu;
    const int json = a.json;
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

#define FIELD(member) CLI_FIELD(gpu_arguments, member)
static const cli_option decode_rows[] = {
    {.name = "--stream",
     .kind = CLI_OPTION_CUSTOM,
     .metavar = "S",
     .parse = parse_stream,
     .help = "raw:K, legacy-ib:K, fixed-ia:K or native:K: the attribute section of that type "
             "with param K",
     .default_text = "raw:0"},
    {.name = "--first",
     .kind = CLI_OPTION_U64,
     .field = FIELD(first),
     .seen = FIELD(have_first),
     .metavar = "I",
     .help = "first element, 0..2^64-1",
     .default_text = "0"},
    {.name = "--count",
     .kind = CLI_OPTION_U64,
     .field = FIELD(count),
     .seen = FIELD(have_count),
     .metavar = "N",
     .help = "elements, 1..2^64-1",
     .default_text = "to the end"},
    {0},
};
#undef FIELD

static const cli_command_spec decode_spec = {
    .name = "gpu decode",
    .arguments = "FILE OUT",
    .description = "Decodes elements of a stream of FILE on the device and writes them to OUT\n"
                   "(\"-\": stdout), one line per element after the line\n"
                   "`svdag-gpu-decode 1 S first I count N`.",
    .min_positionals = 2,
    .max_positionals = 2,
    .missing = "needs FILE and OUT",
};

static int gpu_decode(int argc, char **argv) {
    gpu_arguments a;
    const char *pos[2];
    int parsed = parse_subcommand(&decode_spec, decode_rows, argc - 1, argv + 1, &a, pos);
    if (parsed != 0) return parsed < 0 ? CLI_EXIT_OK : parsed;
    const svdag_gpu_options o = a.gpu;
    const svdag_gpu_stream stream = a.stream;
    const char *stream_name = a.stream_name;
    uint64_t first = a.first, count = a.count;
    const int have_first = a.have_first, have_count = a.have_count;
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

/* WxH, each side 1..16384. */
static int parse_size(const char *command, const cli_option *option, const char *value,
                      void *base) {
    gpu_arguments *a = base;
    unsigned w = 0, h = 0;
    char tail = 0;
    if (sscanf(value, "%ux%u%c", &w, &h, &tail) != 2 || !w || !h || w > 16384 || h > 16384)
        return cli_option_error(command, option,
                                "must be WxH with 1..16384 pixels each, e.g. 512x512, got '%s'",
                                value);
    a->width = w;
    a->height = h;
    return 0;
}

/* The names of `svdag render` are the ones kept; these stay as aliases. */
static int warn_deprecated(const char *command, const cli_option *option, const char *value,
                           void *base) {
    (void)value;
    (void)base;
    fprintf(stderr, "svdag %s: warning: %s is deprecated; use %s\n", command, option->name,
            strcmp(option->name, "--yaw") == 0 ? "--azimuth" : "--elevation");
    return 0;
}

static const char *const up_names[] = {"y", "z", NULL};
static const int up_values[] = {1, 2};

#define FIELD(member) CLI_FIELD(gpu_arguments, member)
static const cli_option render_rows[] = {
    {.name = "--exr",
     .kind = CLI_OPTION_STRING,
     .field = FIELD(exr),
     .metavar = "OUT.exr",
     .help = "also write linear RGBA float OpenEXR"},
    {.name = "--size",
     .kind = CLI_OPTION_CUSTOM,
     .metavar = "WxH",
     .parse = parse_size,
     .help = "image size in pixels, each 1..16384",
     .default_text = "512x512"},
    {.name = "--azimuth",
     .kind = CLI_OPTION_FLOAT,
     .field = FIELD(azimuth),
     .metavar = "DEG",
     .help = "orbit angle around the up axis in degrees",
     .default_text = "35"},
    {.name = "--elevation",
     .kind = CLI_OPTION_FLOAT,
     .field = FIELD(elevation),
     .metavar = "DEG",
     .min = -90,
     .max = 90,
     .unit = "degrees",
     .help = "angle above the horizon",
     .default_text = "25"},
    {.name = "--yaw",
     .kind = CLI_OPTION_FLOAT,
     .field = FIELD(azimuth),
     .metavar = "DEG",
     .flags = CLI_OPTION_ALIAS,
     .parse = warn_deprecated,
     .help = "deprecated alias of --azimuth"},
    {.name = "--pitch",
     .kind = CLI_OPTION_FLOAT,
     .field = FIELD(elevation),
     .metavar = "DEG",
     .flags = CLI_OPTION_ALIAS,
     .parse = warn_deprecated,
     .help = "deprecated alias of --elevation (without its range check)"},
    {.name = "--distance",
     .kind = CLI_OPTION_FLOAT,
     .field = FIELD(distance),
     .metavar = "D",
     .min = 0,
     .max = 3.0e38,
     .flags = CLI_OPTION_MIN_EXCLUSIVE,
     .range = "above 0",
     .help = "camera distance from the box centre, in lengths of the occupied box's longest "
             "side",
     .default_text = "1.6"},
    {.name = "--fov",
     .kind = CLI_OPTION_FLOAT,
     .field = FIELD(fov),
     .metavar = "DEG",
     .min = 0,
     .max = 180,
     .flags = CLI_OPTION_MIN_EXCLUSIVE | CLI_OPTION_MAX_EXCLUSIVE,
     .unit = "degrees",
     .help = "vertical field of view",
     .default_text = "40"},
    {.name = "--up",
     .kind = CLI_OPTION_ENUM,
     .field = FIELD(up),
     .seen = FIELD(have_up),
     .choices = up_names,
     .choice_values = up_values,
     .help = "the up axis",
     .default_text = "the file's svdag.up_axis, else y"},
    {.name = "--part",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(part),
     .metavar = "P",
     .flags = CLI_OPTION_NO_RANGE,
     .help = "the part to render, 0..2^32-1",
     .default_text = "0"},
    {.name = "--stream",
     .kind = CLI_OPTION_CUSTOM,
     .seen = FIELD(have_stream),
     .metavar = "S",
     .parse = parse_stream,
     .help = "the colours, as for decode",
     .default_text = "the first of raw:0, native:0, fixed-ia:0, legacy-ib:0; white if none"},
    {.name = "--frames",
     .kind = CLI_OPTION_UINT,
     .field = FIELD(frames),
     .metavar = "N",
     .min = 1,
     .max = 100000,
     .help = "render N times and print the mean time per frame on stderr",
     .default_text = "1"},
    {.name = "--cpu",
     .kind = CLI_OPTION_FLAG,
     .field = FIELD(cpu),
     .help = "render with the C build of the decoder (no device)"},
    {0},
};
#undef FIELD

static const cli_command_spec render_spec = {
    .name = "gpu render",
    .arguments = "FILE OUT.png",
    .description = "Ray casts a part of FILE on the device to a PNG (sRGB) and, with --exr, an\n"
                   "OpenEXR file (linear RGBA float).",
    .min_positionals = 2,
    .max_positionals = 2,
    .missing = "needs FILE and OUT.png",
};

static int gpu_render(int argc, char **argv) {
    gpu_arguments a;
    const char *pos[2];
    int parsed = parse_subcommand(&render_spec, render_rows, argc - 1, argv + 1, &a, pos);
    if (parsed != 0) return parsed < 0 ? CLI_EXIT_OK : parsed;
    const svdag_gpu_options o = a.gpu;
    const int cpu = a.cpu, have_stream = a.have_stream, have_up = a.have_up;
    const char *exr = a.exr;
    const uint32_t width = a.width, height = a.height, part = a.part, frames = a.frames;
    uint32_t up = a.up;
    const float yaw = a.azimuth, pitch = a.elevation, distance = a.distance, fov = a.fov;
    svdag_gpu_stream stream = a.stream;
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

/* `svdag gpu --help`: the three subcommands' own help, one after another. */
static void print_usage(FILE *out) {
    gpu_arguments a;
    memset(&a, 0, sizeof a);
    const cli_command_spec *specs[] = {&info_spec, &decode_spec, &render_spec};
    const cli_option *rows[] = {info_rows, decode_rows, render_rows};
    fputs("usage: svdag gpu info|decode|render [arguments]\n"
          "Runs the GLSL decoders of shaders/ through Vulkan: info names the device,\n"
          "decode writes decoded elements as text, render ray casts a part to a PNG.\n",
          out);
    for (int k = 0; k < 3; k++) {
        const cli_option_group groups[] = {{device_rows, &a, "device options"},
                                           {rows[k], &a, NULL}};
        fputc('\n', out);
        cli_options_print_help(specs[k], groups, 2, out);
    }
}

int cmd_gpu(int argc, char **argv) {
    if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
        print_usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? CLI_EXIT_USAGE : CLI_EXIT_OK;
    }
    if (!strcmp(argv[1], "info")) return gpu_info(argc, argv);
    if (!strcmp(argv[1], "decode")) return gpu_decode(argc, argv);
    if (!strcmp(argv[1], "render")) return gpu_render(argc, argv);
    return cli_usage_error(CMD, "unknown gpu command %s", argv[1]);
}
