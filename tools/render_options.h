/*
 * render_options.h - the camera and image options that `svdag render` and
 * `svdag render-sg` share: one option table, one set of defaults, one way
 * of combining --view with --azimuth and --elevation.
 */
#ifndef SVDAG_RENDER_OPTIONS_H
#define SVDAG_RENDER_OPTIONS_H

#include <stdint.h>

#include "cli_options.h"
#include "render_camera.h"

typedef struct render_camera_options {
    uint32_t width, height;
    uint32_t max_size; /* the largest --size side this command takes */
    render_view view;  /* complete after render_camera_options_finish */
    int view_index;    /* --view, an index into render_view_names */
    double azimuth, elevation;
    int have_azimuth, have_elevation;
    int have_up; /* --up given: it wins over the file's svdag.up_axis */
    uint32_t threads;
} render_camera_options;

/* --view, --azimuth, --elevation, --fov, --distance, --zoom, --threads; a
 * group whose base is a render_camera_options. */
extern const cli_option render_camera_option_rows[];

/* --size WxH (each side 1..max_size) and --up, whose help differs between
 * the commands (their limits and defaults do): rows for a group whose
 * base is a render_camera_options. */
int render_camera_parse_size(const char *command, const cli_option *option, const char *value,
                             void *base);
extern const char *const render_up_names[];
extern const int render_up_values[];
#define RENDER_SIZE_OPTION(range_text, default_size)                                               \
    {                                                                                              \
        .name = "--size", .kind = CLI_OPTION_CUSTOM, .metavar = "WxH",                             \
        .parse = render_camera_parse_size,                                                         \
        .help = "image size in pixels, " range_text " each; N alone means NxN",                    \
        .default_text = default_size                                                               \
    }
#define RENDER_UP_OPTION(default_up)                                                               \
    {                                                                                              \
        .name = "--up", .kind = CLI_OPTION_ENUM,                                                   \
        .field = CLI_FIELD(render_camera_options, view.up),                                        \
        .seen = CLI_FIELD(render_camera_options, have_up), .choices = render_up_names,             \
        .choice_values = render_up_values, .help = "the grid axis that points up",                 \
        .default_text = default_up                                                                 \
    }

/* Defaults: size x size pixels (at most max_size a side), the iso view,
 * fov 30, zoom 1, y up, the online processors (at most 256). */
void render_camera_options_init(render_camera_options *options, uint32_t size, uint32_t max_size);

/* The view's angles, then --azimuth and --elevation over them. */
void render_camera_options_finish(render_camera_options *options);

#define RENDER_MAX_THREADS 256u

#endif /* SVDAG_RENDER_OPTIONS_H */
