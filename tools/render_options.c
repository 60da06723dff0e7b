/*
 * render_options.c - the shared camera options of the renderers (see
 * render_options.h).
 */
#include "render_options.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli_common.h"

static const char *const view_names[] = {"front", "back",   "left", "right",
                                         "top",   "bottom", "iso",  NULL};
#define VIEW_ISO 6
const char *const render_up_names[] = {"y", "z", NULL};
const int render_up_values[] = {RENDER_UP_Y, RENDER_UP_Z};
_Static_assert(sizeof(render_up_axis) == sizeof(int), "stored through an int field");

/* WxH or N (N x N), each side 1..max_size. */
int render_camera_parse_size(const char *command, const cli_option *option, const char *value,
                             void *base) {
    render_camera_options *o = base;
    char buffer[32];
    size_t n = strlen(value);
    if (n == 0 || n >= sizeof buffer) goto bad;
    memcpy(buffer, value, n + 1);
    char *x = strpbrk(buffer, "xX");
    const char *w = buffer, *h = buffer;
    if (x) {
        *x = '\0';
        h = x + 1;
    }
    if (!cli_is_decimal(w) || !cli_is_decimal(h) || strlen(w) > 6 || strlen(h) > 6) goto bad;
    unsigned long wv = strtoul(w, NULL, 10), hv = strtoul(h, NULL, 10);
    if (wv < 1 || hv < 1 || wv > o->max_size || hv > o->max_size) goto bad;
    o->width = (uint32_t)wv;
    o->height = (uint32_t)hv;
    return 0;
bad:
    return cli_option_error(command, option, "must be WxH (or N) with 1..%u pixels each, got '%s'",
                            (unsigned)o->max_size, value);
}

#define FIELD(member) CLI_FIELD(render_camera_options, member)

const cli_option render_camera_option_rows[] = {
    {.name = "--view",
     .kind = CLI_OPTION_ENUM,
     .field = FIELD(view_index),
     .metavar = "NAME",
     .choices = view_names,
     .help = "front, back, left, right, top, bottom or iso (from front-right-above); front "
             "looks at the +z side (y up) or the -y side (z up)",
     .default_text = "iso"},
    {.name = "--azimuth",
     .kind = CLI_OPTION_DOUBLE,
     .field = FIELD(azimuth),
     .seen = FIELD(have_azimuth),
     .metavar = "DEG",
     .min = -3600,
     .max = 3600,
     .unit = "degrees",
     .help = "from the front towards the right, replacing the view's"},
    {.name = "--elevation",
     .kind = CLI_OPTION_DOUBLE,
     .field = FIELD(elevation),
     .seen = FIELD(have_elevation),
     .metavar = "DEG",
     .min = -90,
     .max = 90,
     .unit = "degrees",
     .help = "above the horizon, replacing the view's"},
    {.name = "--fov",
     .kind = CLI_OPTION_DOUBLE,
     .field = FIELD(view.fov_deg),
     .metavar = "DEG",
     .min = 0,
     .max = 170,
     .flags = CLI_OPTION_MAX_EXCLUSIVE,
     .unit = "degrees",
     .help = "vertical field of view; 0 is an orthographic projection",
     .default_text = "30"},
    {.name = "--distance",
     .kind = CLI_OPTION_DOUBLE,
     .field = FIELD(view.distance),
     .metavar = "D",
     .min = 0,
     .max = 1e9,
     .flags = CLI_OPTION_MIN_EXCLUSIVE,
     .unit = "voxels",
     .help = "eye distance from the box centre (perspective: the view angle stays, so the "
             "model shrinks)",
     .default_text = "the box just fits the image"},
    {.name = "--zoom",
     .kind = CLI_OPTION_DOUBLE,
     .field = FIELD(view.zoom),
     .metavar = "Z",
     .min = 0,
     .max = 1e6,
     .flags = CLI_OPTION_MIN_EXCLUSIVE,
     .help = "magnification after fitting",
     .default_text = "1"},
    CLI_OPTION_THREADS(render_camera_options, threads, RENDER_MAX_THREADS, "render threads",
                       "the online processors"),
    {0},
};

void render_camera_options_init(render_camera_options *o, uint32_t size, uint32_t max_size) {
    memset(o, 0, sizeof *o);
    o->width = o->height = size;
    o->max_size = max_size;
    o->view.fov_deg = 30;
    o->view.zoom = 1;
    o->view.up = RENDER_UP_Y;
    o->view_index = VIEW_ISO;
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    o->threads = n < 1 ? 1 : n > (long)RENDER_MAX_THREADS ? RENDER_MAX_THREADS : (uint32_t)n;
}

void render_camera_options_finish(render_camera_options *o) {
    render_view_named(view_names[o->view_index], &o->view.azimuth_deg, &o->view.elevation_deg);
    if (o->have_azimuth) o->view.azimuth_deg = o->azimuth;
    if (o->have_elevation) o->view.elevation_deg = o->elevation;
}
