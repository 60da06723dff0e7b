/* The file of spec section 13 (worked example), built with the public API.
 * The generator prints it and test_worked_example compares it with the
 * bytes in the spec, so both go through this one definition. */
#ifndef SVDAG_SPEC_WORKED_EXAMPLE_H
#define SVDAG_SPEC_WORKED_EXAMPLE_H

#include "svdag.h"

#include <stddef.h>
#include <stdint.h>

#define WORKED_EXAMPLE_DEPTH 3
#define WORKED_EXAMPLE_VOXELS 3

/* The voxels in Morton order (the order of their attributes), with their
 * sRGB colors. The builder receives them in another order on purpose. */
extern const uint32_t worked_example_xyz[WORKED_EXAMPLE_VOXELS][3];
extern const uint8_t worked_example_rgb[WORKED_EXAMPLE_VOXELS][3];

/* Builds the file; on success *out_data is released with
 * svdag_buffer_free(NULL, *out_data, *out_size). */
svdag_result worked_example_build(void **out_data, size_t *out_size);

#endif
