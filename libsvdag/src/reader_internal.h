/* The reader's state, shared by reader.c (container, streaming), validate.c
 * (structure and counters), metadata.c and query.c. */
#ifndef SVDAG_READER_INTERNAL_H
#define SVDAG_READER_INTERNAL_H

#include "internal.h"

typedef struct reader_section {
    svdag_section_info info;
    const uint8_t *data;       /* decoded bytes once processed, else NULL */
    uint8_t *owned;            /* non-NULL when data was copied or decoded */
    size_t owned_size;
    int processed;
} reader_section;

typedef struct reader_level {
    const uint8_t *payload;    /* u32 words (node level) or u64 masks (leaf level) */
    uint64_t item_count;
    const uint8_t *overflow;   /* overflow_count * 16 bytes */
    uint64_t overflow_count;
    uint64_t node_count;
    uint64_t bytes;
    /* Node-start bitmap (node levels), kept while a parent or part root may
     * still need to be checked against it. */
    uint64_t *starts;
    size_t starts_words;
} reader_level;

typedef struct reader_part {
    svdag_part_info info;
} reader_part;

struct codec_vtable;

/* One independently decodable chunk of a coded stream (spec 9.3); an
 * unchunked stream has one. */
typedef struct reader_chunk {
    uint64_t first, count;     /* global element range */
    void *state;               /* the codec's decoder state */
    uint8_t *owned;            /* decompressed payload (zstd chunks) */
    size_t owned_size;
} reader_chunk;

typedef struct reader_stream {
    svdag_attribute_stream_info info;
    /* Coded streams (coded_stream.c): the codec, NULL for raw streams and
     * for codecs this build lacks (info.decodable = 0). */
    const struct codec_vtable *codec;
    reader_chunk *chunks;
    uint64_t chunk_count;
    /* Equal-size chunks (all but the last): index / chunk_size finds the
     * chunk without a search; 0 when sizes vary. */
    uint64_t chunk_size;
} reader_stream;

typedef struct reader_meta {
    const char *key, *value;
    uint32_t key_length, value_length;
} reader_meta;

struct svdag_reader {
    svdag_allocator allocator;
    svdag_read_limits limits;
    int skip_checksums;

    /* where the bytes are */
    const uint8_t *base;       /* complete mode: the whole file */
    uint8_t *file_copy;        /* open_file: owned copy */
    size_t file_copy_size;
    void *map;                 /* open_mmap */
    size_t map_size;

    /* streaming */
    int streaming;
    uint8_t *pending;          /* bytes from pending_offset on, not yet consumed */
    size_t pending_length, pending_capacity;
    uint64_t pending_offset;   /* file offset of pending[0] */
    uint64_t received;

    /* header */
    int have_header;
    uint16_t version_major, version_minor;
    uint64_t file_size;
    uint64_t required_features;
    uint32_t section_count;
    reader_section *sections;
    uint32_t next_section;     /* streaming: first section not yet processed */

    /* geometry */
    int have_geometry;
    uint32_t depth, level_count;
    svdag_counter_mode counters;
    svdag_attribute_mode attribute_mode;
    uint64_t voxel_count, attribute_count;
    int32_t origin[3];
    uint32_t part_count;
    reader_part *parts;
    reader_level *levels;
    uint32_t levels_ready;     /* levels 0..levels_ready-1 usable */
    /* Occupancy-coded geometry (geometry_coded_read.c): the tree while it
     * arrives, then the rebuilt level sections the levels point into. */
    struct coded_geometry *coded;

    reader_meta *meta;
    uint32_t meta_count;

    reader_stream *streams;
    uint32_t stream_count;

    uint64_t memory_used;      /* decoded bytes held, against max_total_memory */
    int complete;
    /* Streaming: the first failure, repeated by every later append. A
     * failed section leaves state half-built, so nothing may resume. */
    svdag_result failure;
    svdag_error failure_error;
};

/* validate.c */
svdag_result svdag_check_geometry_info(svdag_reader *r, const reader_section *s, svdag_error *e);
svdag_result svdag_check_part_table(svdag_reader *r, const reader_section *s, svdag_error *e);
svdag_result svdag_check_level(svdag_reader *r, const reader_section *s, svdag_error *e);
svdag_result svdag_check_counters(svdag_reader *r, svdag_error *e);
svdag_result svdag_check_raw_stream(svdag_reader *r, const reader_section *s, svdag_error *e);

/* coded_stream.c: the coded colour sections and their chunk indexes. */
svdag_result svdag_check_chunk_index(svdag_reader *r, uint32_t index, svdag_error *e);
svdag_result svdag_check_coded_stream(svdag_reader *r, uint32_t index, svdag_error *e);
void svdag_streams_free(svdag_reader *r);
/* Allocates r->streams on first use. */
svdag_result svdag_streams_alloc(svdag_reader *r);
svdag_result svdag_stream_decode_one(const reader_stream *s, uint64_t index, uint8_t *out);

/* Reserves decoded memory against max_total_memory [LIM-001]. */
static inline bool reader_reserve_memory(svdag_reader *r, uint64_t bytes) {
    if (bytes > r->limits.max_total_memory - r->memory_used) return false;
    r->memory_used += bytes;
    return true;
}

/* metadata.c */
svdag_result svdag_parse_metadata(svdag_reader *r, const reader_section *s, svdag_error *e);

/* Reads a node-level word; the caller has validated the offset. */
static inline uint32_t level_word(const reader_level *lv, uint64_t offset) {
    return svdag_load32(lv->payload + 4 * offset);
}
static inline uint64_t level_leaf(const reader_level *lv, uint64_t index) {
    return svdag_load64(lv->payload + 8 * index);
}
/* Looks word_offset up in a level's overflow table (sorted [CNT-001]). */
uint64_t svdag_overflow_lookup(const reader_level *lv, uint64_t word_offset);
/* Attribute count of the subtree at (level, offset). */
uint64_t svdag_subtree_count(const svdag_reader *r, uint32_t level, uint64_t offset);

#endif
