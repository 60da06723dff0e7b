/* The descent of the point queries (query.c), shared with the filtered
 * sampler (filter.c): a walker keeps the path of its last query, so the
 * next one restarts from the deepest node both share instead of the root. */
#ifndef SVDAG_QUERY_WALK_H
#define SVDAG_QUERY_WALK_H

#include "reader_internal.h"

/* Walk state per file level, kept between the queries of a batch so that a
 * query restarts from the deepest node it shares with the previous one. */
typedef struct svdag_walker {
    const svdag_reader *r;
    const svdag_part_info *part;
    bool want_index;
    uint32_t valid;      /* levels root_level..root_level+valid-1 hold state */
    uint32_t px, py, pz; /* previous query */
    uint64_t node[SVDAG_MAX_DEPTH];
    uint64_t index[SVDAG_MAX_DEPTH];
    uint64_t count[SVDAG_MAX_DEPTH];
} svdag_walker;

typedef struct svdag_walk_result {
    int found;
    uint32_t file_level;
    uint64_t node; /* node word offset, or leaf index */
    uint32_t child_mask;
    uint64_t index, count;
} svdag_walk_result;

/* Checks the reader and part and starts a walker with no path: levels
 * down to need_levels_below_root must have arrived; want_index needs
 * counters. */
svdag_result svdag_walker_init(svdag_walker *w, const svdag_reader *r, uint32_t part,
                               uint32_t need_levels_below_root, bool want_index);

/* Descends to part level `target` (0 = root, part depth = voxel) towards
 * the voxel (x, y, z), which must lie in the part grid. */
void svdag_walk(svdag_walker *w, uint32_t x, uint32_t y, uint32_t z, uint32_t target,
                svdag_walk_result *out);

#endif
