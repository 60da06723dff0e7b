/* The reader's state, shared by reader.c (container, streaming), validate.c
 * (structure and counters), metadata.c and query.c. */
#ifndef SVDAG_READER_INTERNAL_H
#define SVDAG_READER_INTERNAL_H

#include "internal.h"

#include <pthread.h>
#include <stdatomic.h>

typedef struct reader_section {
    svdag_section_info info;
    const uint8_t *data; /* decoded bytes once processed, else NULL */
    uint8_t *owned;      /* non-NULL when data was copied or decoded */
    size_t owned_size;
    int processed;
    /* Validation (svdag_validate_*): its directory entry is broken, or
     * its content failed a check; either way nothing may rely on it. */
    int bad, failed;
    /* An optional section this reader skips: of an unknown type [DIR-006]
     * or codec [DIR-004], or the chunk index of such a section [CHK-001].
     * Its bytes are neither checked nor decoded. */
    int skipped;
    /* Optional sections decoded on first use (reader_lazy.c): the stored
     * bytes, checksum verified, until then; in memory the reader owns when
     * the source does not keep them (a file read, a stream). */
    const uint8_t *stored;
    uint8_t *stored_owned;
    size_t stored_owned_size;
    uint64_t stored_reserved; /* bytes of stored_owned counted in memory_used */
    atomic_int state;         /* SECTION_* */
    svdag_error error;        /* SECTION_FAILED: what decoding it found */
} reader_section;

/* reader_section.state */
enum {
    SECTION_AS_OPENED = 0, /* processed at open (or not arrived yet): nothing deferred */
    SECTION_DEFERRED = 1,  /* checksum verified, decoded on first use */
    SECTION_DECODED = 2,   /* deferred, then decoded and checked */
    SECTION_FAILED = 3     /* deferred, then failed its checks: error says why */
};

typedef struct reader_level {
    const uint8_t *payload; /* u32 words (node level) or u64 masks (leaf level) */
    uint64_t item_count;
    const uint8_t *overflow; /* overflow_count * 16 bytes */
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
    uint64_t first, count; /* global element range */
    void *state;           /* the codec's decoder state */
    uint8_t *owned;        /* decompressed payload (zstd chunks) */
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
    uint32_t section; /* its section in the directory, UINT32_MAX: none */
} reader_stream;

typedef struct reader_meta {
    const char *key, *value;
    uint32_t key_length, value_length;
} reader_meta;

struct svdag_reader {
    svdag_allocator allocator;
    svdag_read_options limits; /* the caller's options, defaults filled in */
    int skip_checksums;

    /* where the bytes are */
    const uint8_t *base; /* complete mode: the whole file */
    uint8_t *file_copy;  /* open_file: owned copy */
    size_t file_copy_size;
    void *map; /* open_mmap */
    size_t map_size;

    /* streaming */
    int streaming;
    uint8_t *pending; /* bytes from pending_offset on, not yet consumed */
    size_t pending_length, pending_capacity;
    uint64_t pending_offset; /* file offset of pending[0] */
    uint64_t received;

    /* header */
    int have_header;
    uint16_t version_major, version_minor;
    uint64_t file_size;
    uint64_t required_features;
    uint32_t section_count;
    reader_section *sections;
    uint32_t next_section; /* streaming: first section not yet processed */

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
    uint32_t levels_ready; /* levels 0..levels_ready-1 usable */
    /* Occupancy-coded geometry (geometry_coded_read.c): the tree while it
     * arrives, then the rebuilt level sections the levels point into. */
    struct coded_geometry *coded;

    reader_meta *meta;
    uint32_t meta_count;

    reader_stream *streams;
    uint32_t stream_count;

    uint64_t memory_used; /* decoded bytes held, against max_total_memory */
    int complete;
    /* Streaming: the first failure, repeated by every later append. A
     * failed section leaves state half-built, so nothing may resume. */
    svdag_result failure;
    svdag_error failure_error;
    /* Validation: findings go here and checking goes on where it can;
     * NULL for every reader a caller gets (the first failure ends open). */
    struct issue_sink *sink;
    /* Sections decoded on first use are decoded under this lock, so that
     * concurrent queries can trigger them (reader_lazy.c). */
    pthread_mutex_t lazy_lock;
    uint32_t metadata_section; /* its index, UINT32_MAX: none */
};

/* ---- container parsing (reader.c), shared with validate_report.c ---- */
svdag_result svdag_reader_new(const svdag_read_options *options, svdag_reader **out,
                              svdag_error *e);
/* Identifier on however many bytes there are (>= 1). */
svdag_result svdag_check_identifier(const uint8_t *p, size_t n, svdag_error *e);
svdag_result svdag_parse_header(svdag_reader *r, const uint8_t *h, svdag_error *e);
svdag_result svdag_parse_directory(svdag_reader *r, const uint8_t *h, const uint8_t *d,
                                   svdag_error *e);
/* [CONT-006] the padding between from and to (file offsets) at p. */
svdag_result svdag_check_gap(const uint8_t *p, uint64_t from, uint64_t to, svdag_error *e);
/* Verifies, decodes and interprets section index from its stored bytes. */
svdag_result svdag_process_section(svdag_reader *r, uint32_t index, const uint8_t *stored, int copy,
                                   svdag_error *e);
bool svdag_section_type_known(uint32_t type);
/* The checks that need the whole file [STRM-002]; marks it complete. */
svdag_result svdag_finish_file(svdag_reader *r, svdag_error *e);

/* ---- optional sections decoded on first use (reader_lazy.c) --------- */
/* Whether an open defers this section: an optional section of a known
 * type, unless the options ask for everything at open. */
bool svdag_section_deferrable(const svdag_reader *r, const reader_section *rs);
/* Keeps the verified stored bytes of a section for later (a copy when
 * copy is set: the source does not keep them). */
svdag_result svdag_section_defer(svdag_reader *r, uint32_t index, const uint8_t *stored, int copy,
                                 svdag_error *e);
/* Decodes a deferred section once; SVDAG_OK for sections that were not
 * deferred (decoded at open, or not arrived: the accessor says so). The
 * error of a failed section is kept and returned by every later call. */
svdag_result svdag_section_ensure(const svdag_reader *r, uint32_t index, svdag_error *e);
svdag_result svdag_stream_ensure(const svdag_reader *r, uint32_t stream, svdag_error *e);
svdag_result svdag_metadata_ensure(const svdag_reader *r, svdag_error *e);
/* Every deferred section, in directory order; the first failure. */
svdag_result svdag_sections_ensure_all(const svdag_reader *r, svdag_error *e);
/* Verifies, decodes and interprets a section whose stored bytes are at
 * stored (reader.c; copy: the source does not keep them). */
svdag_result svdag_decode_section(svdag_reader *r, uint32_t index, const uint8_t *stored, int copy,
                                  svdag_error *e);
/* The type-specific checks of a section whose decoded bytes are in
 * rs->data (reader.c). */
svdag_result svdag_interpret_section(svdag_reader *r, uint32_t index, svdag_error *e);

/* ---- validation reports (validate_report.c) ------------------------- */
/* Hands *e to the validation's callback with a severity and the section
 * it concerns (UINT32_MAX: none); false when the callback asked to stop. */
bool svdag_report(svdag_reader *r, svdag_severity severity, const svdag_error *e, uint32_t section);
/* Validation only: a problem that in an open ends it. Reported, and the
 * check goes on when the caller's loop can skip what is broken. */
#define SVDAG_GLOBAL_FAIL(r, e, expr)                                                              \
    do {                                                                                           \
        svdag_result failed_ = (expr);                                                             \
        if (!(r)->sink || !svdag_report(r, SVDAG_SEVERITY_ERROR, e, UINT32_MAX)) return failed_;   \
    } while (0)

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

/* The floor of the expansion bound: any file may decode to this much. */
#define SVDAG_EXPANSION_FLOOR (64ull << 20)

/* Decoded bytes the reader may hold: max_total_memory, and max_expansion
 * times the bytes of the file seen so far (at least the floor) [LIM-001]. */
static inline uint64_t reader_memory_budget(const svdag_reader *r) {
    uint64_t budget = r->limits.max_total_memory;
    if (r->limits.max_expansion != UINT32_MAX) {
        uint64_t seen = r->streaming ? r->received : r->file_size;
        uint64_t ratio = seen > UINT64_MAX / r->limits.max_expansion
                             ? UINT64_MAX
                             : seen * r->limits.max_expansion;
        if (ratio < SVDAG_EXPANSION_FLOOR) ratio = SVDAG_EXPANSION_FLOOR;
        if (ratio < budget) budget = ratio;
    }
    return budget;
}

/* Reserves decoded memory against the budget [LIM-001]. */
static inline bool reader_reserve_memory(svdag_reader *r, uint64_t bytes) {
    uint64_t budget = reader_memory_budget(r);
    if (r->memory_used > budget || bytes > budget - r->memory_used) return false;
    r->memory_used += bytes;
    return true;
}

/* Whether stream's section has arrived (always, in a complete file): an
 * arrived stream that holds no elements could not be read (a section codec
 * the reader does not know [DIR-004]), one that has not arrived is not
 * available yet. */
static inline bool reader_stream_arrived(const svdag_reader *r, uint32_t stream) {
    if (r->complete) return true;
    uint32_t section =
        r->streams && stream < r->stream_count ? r->streams[stream].section : UINT32_MAX;
    return section != UINT32_MAX && r->sections[section].processed;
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
