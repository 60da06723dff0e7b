/* The occupancy-coded geometry sections (spec 7.5): what the writer emits
 * (geometry_coded_write.c) and what the reader rebuilds the DAG from
 * (geometry_coded_read.c). */
#ifndef SVDAG_GEOMETRY_CODED_H
#define SVDAG_GEOMETRY_CODED_H

#include "internal.h"

struct svdag_builder;
struct svdag_reader;
struct reader_section;

/* The payloads of the coded sections, one per tree level, headers included. */
typedef struct coded_levels {
    uint8_t *data[SVDAG_MAX_DEPTH];
    size_t size[SVDAG_MAX_DEPTH];
    uint32_t count;
} coded_levels;

svdag_result svdag_coded_levels_encode(const struct svdag_builder *b, coded_levels *out);
void svdag_coded_levels_free(const svdag_allocator *a, coded_levels *c);

/* Reader: decodes coded section `s` (tree level s->info.param, in order);
 * after the last one the DAG levels are built and checked like geometry
 * level sections, and the part roots set. */
svdag_result svdag_check_coded_level(struct svdag_reader *r, const struct reader_section *s,
                                     svdag_error *e);
/* The rebuilt geometry-level section of a level (after the last coded
 * level arrived); false for a file without coded geometry. */
bool svdag_coded_level_bytes(const struct svdag_reader *r, uint32_t level, const uint8_t **out_data,
                             size_t *out_size);
/* Frees the decoding state and the rebuilt levels (reader close). */
void svdag_coded_geometry_free(struct svdag_reader *r);

#endif
