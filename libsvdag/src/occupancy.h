/* Occupancy coding of the geometry (spec 7.5, section type 0x0050): the
 * octree, not the DAG, coded level by level, each node's 8-bit child mask
 * as eight binary decisions through an adaptive binary range coder whose
 * contexts are the occupancy around the child. Shared by the writer
 * (encoding a built DAG) and the reader (decoding, then rebuilding the
 * DAG in geometry_coded.c). */
#ifndef SVDAG_OCCUPANCY_H
#define SVDAG_OCCUPANCY_H

#include "internal.h"

#define OCC_HEADER_SIZE 16 /* u64 node_count, u64 coded_length */
#define OCC_PROB_BITS 12
#define OCC_PROB_INIT 2048u
#define OCC_ADAPT_SHIFT 4
#define OCC_CONTEXTS 8192u  /* 4 level classes x 8 children x 8 A x 8 B x 4 counts */
#define OCC_NONE UINT32_MAX /* no neighbour */
/* What a node of a coded level costs a reader at most, for its limits
 * [OCC-014]: mask 1, neighbours 24, child index 4, and the DAG it becomes
 * (node words, leaf masks, hash slots) under 35. */
#define OCC_BYTES_PER_NODE 64u

typedef struct occ_part {
    uint32_t root_level;
    bool nonempty;
} occ_part;

/* The tree, level by level: level L holds the child masks of all nodes at
 * tree level L (0 = the root level, depth - 1 = the 2x2x2 cells), part by
 * part, each part's nodes in Morton order. */
typedef struct occ_tree {
    const svdag_allocator *a;
    uint32_t depth, part_count;
    const occ_part *parts;
    uint8_t *mask[SVDAG_MAX_DEPTH];
    uint64_t count[SVDAG_MAX_DEPTH];
    uint64_t *part_first[SVDAG_MAX_DEPTH];  /* per part: its first node on the level */
    uint64_t *part_nodes[SVDAG_MAX_DEPTH];  /* per part: its node count on the level */
    uint32_t *first_child[SVDAG_MAX_DEPTH]; /* per node: index of its first child below */
    /* Face neighbours (-x, +x, -y, +y, -z, +z) of the nodes of level
     * nb_level (the last one coded), as indices on that level or OCC_NONE;
     * coding level L reads those of level L - 1 and derives its own. The
     * last level keeps none. */
    uint32_t *nb;
    uint32_t nb_level;
    uint64_t nb_count;
    uint32_t laid_out; /* levels 0..laid_out-1 have their layout */
    uint64_t memory;   /* bytes held, for the caller's limits */
} occ_tree;

void occ_tree_init(occ_tree *t, const svdag_allocator *a, uint32_t depth, uint32_t part_count,
                   const occ_part *parts);
void occ_tree_free(occ_tree *t);

/* Lays out level L (count, part ranges, the first children of level L - 1)
 * from level L - 1, which must be coded; allocates mask[L] unless the
 * caller set it. Fails with
 * SVDAG_ERR_LIMIT_EXCEEDED when the level would hold 2^32 - 1 nodes or
 * more, or more than max_nodes. */
svdag_result occ_layout(occ_tree *t, uint32_t level, uint64_t max_nodes);

/* Codes level L's masks (laid out; their neighbours are found on the way,
 * from level L - 1's) into the bytes of a section payload
 * after its header; *out is allocated with the tree's allocator. */
svdag_result occ_encode_level(occ_tree *t, uint32_t level, uint8_t **out, size_t *out_size);
/* Decodes level L's masks from the coded bytes; SVDAG_ERR_CODEC when the
 * stream ends early or its first byte is not 0. */
svdag_result occ_decode_level(occ_tree *t, uint32_t level, const uint8_t *coded, size_t size);

#endif
