/*
 * render_camera.c - orbit camera and primary rays (see render_camera.h).
 */
#include "render_camera.h"

#include <math.h>
#include <string.h>

#define RENDER_PI 3.14159265358979323846
/* Room left around the box so that its silhouette does not touch the edge. */
#define FIT_MARGIN 1.04

typedef struct named_view {
    const char *name;
    double azimuth, elevation;
} named_view;

/* iso: the classic isometric direction, equal angles to all three axes. */
static const named_view NAMED_VIEWS[] = {
    {"front", 0, 0},
    {"back", 180, 0},
    {"right", 90, 0},
    {"left", -90, 0},
    {"top", 0, 90},
    {"bottom", 0, -90},
    {"iso", 45, 35.26438968275466},
};

int render_view_named(const char *name, double *az, double *el) {
    for (size_t i = 0; i < sizeof NAMED_VIEWS / sizeof NAMED_VIEWS[0]; i++) {
        if (strcmp(name, NAMED_VIEWS[i].name) == 0) {
            *az = NAMED_VIEWS[i].azimuth;
            *el = NAMED_VIEWS[i].elevation;
            return 0;
        }
    }
    return -1;
}

static double dot3(const double a[3], const double b[3]) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void frame_axes(render_up_axis up, double u[3], double f[3], double r[3]) {
    memset(u, 0, 3 * sizeof *u);
    memset(f, 0, 3 * sizeof *f);
    memset(r, 0, 3 * sizeof *r);
    r[0] = 1;
    if (up == RENDER_UP_Z) {
        u[2] = 1;
        f[1] = -1;
    } else {
        u[1] = 1;
        f[2] = 1;
    }
}

void render_camera_setup(render_camera *c, const render_view *v, const double box_min[3],
                         const double box_max[3], uint32_t width, uint32_t height) {
    memset(c, 0, sizeof *c);
    c->width = width;
    c->height = height;
    double U[3], F[3], R[3];
    frame_axes(v->up, U, F, R);
    double az = v->azimuth_deg * RENDER_PI / 180, el = v->elevation_deg * RENDER_PI / 180;
    /* back: from the box center towards the eye; up: its derivative in
     * elevation, which stays defined straight above and below. */
    double back[3], up[3], right[3];
    for (int a = 0; a < 3; a++) {
        double horizontal = sin(az) * R[a] + cos(az) * F[a];
        back[a] = cos(el) * horizontal + sin(el) * U[a];
        up[a] = -sin(el) * horizontal + cos(el) * U[a];
    }
    /* right = up x back, so that (right, up, back) is right-handed. */
    right[0] = up[1] * back[2] - up[2] * back[1];
    right[1] = up[2] * back[0] - up[0] * back[2];
    right[2] = up[0] * back[1] - up[1] * back[0];
    double center[3];
    for (int a = 0; a < 3; a++) {
        center[a] = 0.5 * (box_min[a] + box_max[a]);
        c->forward[a] = -back[a];
        c->up[a] = up[a];
        c->right[a] = right[a];
    }
    double aspect = (double)width / (double)height;
    double zoom = v->zoom > 0 ? v->zoom : 1;
    /* The box's corners relative to its center, in camera axes. */
    double corner_r[8], corner_u[8], corner_f[8];
    for (int k = 0; k < 8; k++) {
        double p[3];
        for (int a = 0; a < 3; a++) p[a] = (((k >> a) & 1) ? box_max[a] : box_min[a]) - center[a];
        corner_r[k] = dot3(p, right) * FIT_MARGIN;
        corner_u[k] = dot3(p, up) * FIT_MARGIN;
        corner_f[k] = dot3(p, c->forward) * FIT_MARGIN;
    }
    double distance;
    if (v->fov_deg <= 0) {
        c->orthographic = 1;
        double h = 0;
        for (int k = 0; k < 8; k++) {
            h = fmax(h, fabs(corner_u[k]));
            h = fmax(h, fabs(corner_r[k]) / aspect);
        }
        if (h <= 0) h = 1;
        c->half_height = h / zoom;
        c->half_width = c->half_height * aspect;
        /* Far enough to have the whole box in front of the eye. */
        double far = 0;
        for (int k = 0; k < 8; k++) far = fmax(far, fabs(corner_f[k]));
        distance = v->distance > 0 ? v->distance : 2 * far + 1;
    } else {
        c->half_height = tan(0.5 * v->fov_deg * RENDER_PI / 180);
        c->half_width = c->half_height * aspect;
        /* The nearest eye distance that keeps every corner inside the
         * frustum: |corner . up| <= tan * depth, depth = d + corner . f. */
        double d = 0;
        for (int k = 0; k < 8; k++) {
            d = fmax(d, fabs(corner_u[k]) / c->half_height - corner_f[k]);
            d = fmax(d, fabs(corner_r[k]) / c->half_width - corner_f[k]);
        }
        if (d <= 0) d = 1;
        distance = v->distance > 0 ? v->distance : d;
        c->half_height /= zoom;
        c->half_width /= zoom;
    }
    for (int a = 0; a < 3; a++) c->eye[a] = center[a] + back[a] * distance;
}

void render_camera_ray(const render_camera *c, uint32_t column, uint32_t row, double o[3],
                       double d[3]) {
    double x = (2.0 * (column + 0.5) / c->width - 1) * c->half_width;
    double y = (1 - 2.0 * (row + 0.5) / c->height) * c->half_height;
    for (int a = 0; a < 3; a++) {
        if (c->orthographic) {
            o[a] = c->eye[a] + x * c->right[a] + y * c->up[a];
            d[a] = c->forward[a];
        } else {
            o[a] = c->eye[a];
            d[a] = c->forward[a] + x * c->right[a] + y * c->up[a];
        }
    }
}
