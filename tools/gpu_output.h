/*
 * gpu_output.h - cameras and image files of `svdag gpu render` and the GPU
 * benchmark: the tool layer's part of rendering through the GLSL ray caster
 * (the runner, gpu/svdag_gpu.h, only renders into memory).
 */
#ifndef SVDAG_TOOLS_GPU_OUTPUT_H
#define SVDAG_TOOLS_GPU_OUTPUT_H

#include <stddef.h>
#include <stdint.h>

#include "svdag_gpu.h"

/* An orbit camera around the centre of a grid of 2^depth voxels: yaw and
 * pitch in degrees, distance in grid extents from the centre, vertical field
 * of view in degrees; up_axis 1 (y) or 2 (z) is the world's up. */
void gpu_orbit_camera(uint32_t depth, float yaw, float pitch, float distance, float fov,
                      uint32_t up_axis, uint32_t width, uint32_t height,
                      svdag_gpu_camera *out_camera);

/* The same orbit around the box [lo, hi) (grid coordinates, e.g. the
 * occupied part of the grid), distance in extents of its longest side;
 * depth sizes the ray's step budget. */
void gpu_frame_camera(const float lo[3], const float hi[3], uint32_t depth, float yaw, float pitch,
                      float distance, float fov, uint32_t up_axis, uint32_t width, uint32_t height,
                      svdag_gpu_camera *out_camera);

/* Images, written atomically (temporary file, then rename); 0 on success. */
int gpu_write_png(const char *path, const uint8_t *rgba8, uint32_t width, uint32_t height);
int gpu_write_exr(const char *path, const float *rgba32f, uint32_t width, uint32_t height,
                  char *message, size_t message_size);

#endif
