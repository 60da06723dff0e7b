/* The builder's state, shared by builder.c (API, input), dag_build.c
 * (sorting, level construction, attributes) and writer.c (serialization). */
#ifndef SVDAG_BUILDER_INTERNAL_H
#define SVDAG_BUILDER_INTERNAL_H

#include "internal.h"

typedef struct builder_part {
    uint32_t depth; /* the part's grid is 2^depth */
    uint64_t *keys; /* Morton codes as added, shifted up by
                                    payload_bits when attributes ride along */
    size_t count, capacity;
    /* Attributes small enough to share the 64-bit key with the code travel
     * inside it through the sort (payload_bits = 8 * element size); larger
     * ones stay here, in addition order, and are gathered after sorting. */
    uint32_t payload_bits;
    uint8_t *attributes;       /* count elements, in addition order */
    size_t attribute_capacity; /* in elements */
    /* Streaming construction (dag_stream.c): while the voxels arrive in
     * increasing Morton order they go straight into the levels and keys
     * stays empty; `streamed` counts the unique voxels so far. */
    uint64_t streamed;
    /* results of the build */
    uint32_t root;
    uint64_t voxel_count;
    uint64_t attribute_base;
    uint64_t attribute_count;
} builder_part;

/* A slot of a level's deduplication table. The key is the leaf's mask on
 * the leaf level and the node's 64-bit content hash on node levels, so a
 * probe compares it without touching the level's arrays (one cache miss
 * per lookup, not two) and growing the table never re-reads content. */
typedef struct built_slot {
    uint64_t key;
    uint32_t ref; /* leaf index or node word offset; SVDAG_PART_EMPTY_ROOT = empty */
    uint32_t unused;
} built_slot;

/* One file level under construction. Node levels keep 32-bit words, the
 * leaf level 64-bit masks. The hash table maps node content to its offset
 * so that identical subtrees are stored once. */
typedef struct built_level {
    uint32_t *words;
    size_t word_count, word_capacity;
    uint64_t *leaves;
    size_t leaf_count, leaf_capacity;
    uint64_t *overflow;                       /* pairs {word_offset, value} */
    size_t overflow_count, overflow_capacity; /* in pairs */
    built_slot *table;
    size_t table_capacity, table_used; /* in slots */
    uint64_t node_count;
    uint64_t tree_nodes; /* octree nodes at this level, all parts */
} built_level;

/* A node being assembled during streaming: its key (Morton prefix at its
 * level) and the children completed so far. */
typedef struct stream_pending {
    uint64_t key;
    uint32_t mask, k;
    uint32_t ref[8];
    uint64_t count[8];
    bool active;
} stream_pending;

/* Bricks per batch of the streaming path (dag_stream.c). */
#define SVDAG_STREAM_QUEUE 64

typedef struct metadata_entry {
    char *key;
    char *value;
} metadata_entry;

struct svdag_builder {
    svdag_allocator allocator;
    uint32_t depth;
    svdag_counter_mode counters;
    svdag_attribute_mode attribute_mode;
    svdag_attribute_format attribute;
    uint32_t element_size; /* bytes per attribute element, 0 = none */
    uint32_t thread_count;
    svdag_color_encode_options color; /* colour coding of the attribute stream */
    int32_t origin[3];
    void (*progress)(void *user, const char *stage, uint64_t done, uint64_t total);
    void *progress_user;
    builder_part *parts;
    uint32_t part_count, part_capacity;
    metadata_entry *metadata;
    size_t metadata_count, metadata_capacity;
    /* Open-addressing index of the keys (entry + 1, 0 = empty), so that
     * setting many keys is not quadratic; rebuilt when stale (the writer
     * sorts the entries). */
    uint32_t *metadata_index;
    size_t metadata_index_capacity;
    int metadata_index_stale;
    int finished;
    built_level *levels; /* depth - 1 */
    /* Streaming (dag_stream.c): on until the first voxel out of order (or a
     * part out of order); parts before stream_part are complete. */
    bool streaming;
    uint32_t stream_part;
    bool have_brick;
    uint64_t brick_key, brick_mask;                     /* the current brick: Morton code, voxels */
    uint32_t brick_x, brick_y, brick_z, brick_last_bit; /* its coordinates / 4, last bit set */
    stream_pending pending[SVDAG_MAX_DEPTH];
    /* Finished bricks not yet interned: they go into the leaf level in
     * batches, so that their table lookups (and those of the nodes they
     * complete) can be hinted ahead and overlap. */
    uint64_t queue_key[SVDAG_STREAM_QUEUE], queue_mask[SVDAG_STREAM_QUEUE];
    uint32_t queue_count;
    uint8_t *attributes; /* final attribute array in index order */
    uint64_t attribute_count;
    uint64_t input_count;
};

static inline void builder_progress(const svdag_builder *b, const char *stage, uint64_t done,
                                    uint64_t total) {
    if (b->progress) b->progress(b->progress_user, stage, done, total);
}

/* dag_build.c */
svdag_result svdag_build_dag(svdag_builder *b);
void svdag_built_levels_free(svdag_builder *b);
/* Frees the deduplication tables, which only building needs. */
void svdag_built_tables_free(svdag_builder *b);
svdag_result svdag_dag_make_node(svdag_builder *b, built_level *lv, uint32_t mask,
                                 const uint32_t *child_ref, const uint64_t *child_count, uint32_t k,
                                 uint32_t *out_ref, uint64_t *out_total);
uint32_t svdag_dag_intern_leaf(svdag_builder *b, built_level *lv, uint64_t mask,
                               svdag_result *failure);
/* Hints that the leaf or node will be looked up soon (dag_build.c). */
void svdag_dag_prefetch_leaf(const built_level *lv, uint64_t mask);
void svdag_dag_prefetch_node(const svdag_builder *b, const built_level *lv, uint32_t mask,
                             const uint32_t *child_ref, const uint64_t *child_count, uint32_t k);

/* dag_stream.c */
/* Whether the builder's configuration allows streaming at all. */
bool svdag_stream_possible(const svdag_builder *b);
/* Adds voxels while streaming. *out_taken is how many were consumed; when
 * fewer than count, streaming has ended (the builder converted what it had
 * into keys) and the caller adds the rest the sorting way. */
svdag_result svdag_stream_add(svdag_builder *b, uint32_t part, const uint32_t *xyz,
                              const uint8_t *attributes, size_t count, size_t *out_taken);
/* Ends streaming before the sorting path takes over (e.g. voxels for an
 * earlier part): the streamed voxels become keys again. */
svdag_result svdag_stream_fallback(svdag_builder *b);
/* Completes every part and the attributes (svdag_build_dag while streaming). */
svdag_result svdag_stream_finish(svdag_builder *b);

#endif
