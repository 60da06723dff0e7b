/*
 * render_camera.h - the view of `svdag render`: an orbit camera around the
 * voxels' bounding box, in grid coordinates.
 *
 * Angles are taken in a frame of three grid axes: `up`, `front` (the side
 * a front view looks at) and `right`. With --up y (the glTF and OBJ
 * convention) up is +y, front +z, right +x; with --up z (MagicaVoxel,
 * point clouds) up is +z, front -y, right +x. Azimuth turns the camera
 * from the front towards the right, elevation lifts it towards up, so
 * azimuth 0, elevation 0 is the front view and elevation 90 the top view
 * (image up then points away from the front).
 */
#ifndef SVDAG_RENDER_CAMERA_H
#define SVDAG_RENDER_CAMERA_H

#include <stdint.h>

typedef enum render_up_axis {
    RENDER_UP_Y = 0,
    RENDER_UP_Z = 1
} render_up_axis;

typedef struct render_view {
    double azimuth_deg, elevation_deg;
    double fov_deg;  /* vertical field of view; 0 = orthographic */
    double distance; /* eye to box center in voxels; 0 = fit the box */
    double zoom;     /* > 0; 1 = the box just fills the view */
    render_up_axis up;
} render_view;

typedef struct render_camera {
    double eye[3];
    double forward[3], right[3], up[3]; /* unit vectors */
    double half_width, half_height;     /* tangents (perspective) or extents (ortho) */
    int orthographic;
    uint32_t width, height;
} render_camera;

/* Looks up a named view: front, back, left, right, top, bottom, iso.
 * Returns 0 and sets the angles, or -1 for an unknown name. */
int render_view_named(const char *name, double *out_azimuth_deg, double *out_elevation_deg);

/* Places the camera so that the box [box_min, box_max] fills the image
 * (times zoom) from the view's direction. */
void render_camera_setup(render_camera *camera, const render_view *view, const double box_min[3],
                         const double box_max[3], uint32_t width, uint32_t height);

/* The ray through the center of pixel (column, row), row 0 at the top. */
void render_camera_ray(const render_camera *camera, uint32_t column, uint32_t row,
                       double out_origin[3], double out_direction[3]);

#endif
