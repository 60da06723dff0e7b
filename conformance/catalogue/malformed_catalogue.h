/* The catalogue of malicious .svdag files: one or more per reader rule of
 * spec/svdag-format.md, each a valid base file with one thing changed and
 * the checksums repaired (file_patch.h), so that it reaches the check it
 * is aimed at. Shared by the unit test (tests/unit/test_malformed.c), which
 * asserts what the reference reports for each, and the conformance vector
 * generator (conformance/tools/gen_vectors.c), which writes them out for
 * any decoder.
 *
 * Most cases are data: a base file and up to two field edits, each a
 * little-endian field of the header or of one section's stored bytes set,
 * added to or masked; the others are made by a function. */
#ifndef SVDAG_MALFORMED_CATALOGUE_H
#define SVDAG_MALFORMED_CATALOGUE_H

#include <stddef.h>
#include <stdint.h>

#include "svdag.h"

/* The valid files the cases start from. */
typedef enum svdag_malformed_base {
    MALFORMED_BASE_RGB,          /* per-node counters, RGB8, metadata: the general case */
    MALFORMED_BASE_ZSTD,         /* the same voxels with zstd sections */
    MALFORMED_BASE_LOD,          /* per-pointer counters, LOD attribute indexing */
    MALFORMED_BASE_PARTS,        /* two parts of different depths */
    MALFORMED_BASE_PLAIN,        /* no counters, geometry only */
    MALFORMED_BASE_SMALL,        /* a ~2 KB file for the every-bit test */
    MALFORMED_BASE_CUBE_NODE,    /* hand-made solid cube, per-node, with overflow entries */
    MALFORMED_BASE_CUBE_POINTER, /* the same with per-pointer counters */
    MALFORMED_BASE_CODED /* the voxels of MALFORMED_BASE_RGB with coded geometry (spec 7.5) */
} svdag_malformed_base;
#define MALFORMED_BASE_COUNT 9

/* Builds a base file; returns a malloc'd buffer, or NULL. */
uint8_t *svdag_malformed_base_file(svdag_malformed_base base, size_t *out_size);
const char *svdag_malformed_base_name(svdag_malformed_base base);
/* The base file taken apart and laid out again (file_patch.h): equal to
 * the base when the model round trip is exact, which the edits rely on. */
uint8_t *svdag_malformed_base_reserialized(svdag_malformed_base base, size_t *out_size);

typedef enum svdag_malformed_op {
    MALFORMED_SET,   /* field = value */
    MALFORMED_ADD,   /* field += value (modulo 2^(8 width)) */
    MALFORMED_OR,    /* field |= value */
    MALFORMED_CLEAR, /* field &= ~value */
    MALFORMED_XOR    /* field ^= value */
} svdag_malformed_op;

/* What is repaired after an edit of the header's bytes: a header-only
 * edit must not rerun the section checksums, since with a damaged section
 * count those would be written into whatever bytes follow the directory. */
typedef enum svdag_malformed_fix {
    MALFORMED_FIX_NONE,
    MALFORMED_FIX_HEADER,
    MALFORMED_FIX_DIRECTORY, /* the directory checksum, then the header's */
    MALFORMED_FIX_ALL
} svdag_malformed_fix;

typedef struct svdag_malformed_edit {
    uint32_t section_type; /* 0: the header (a raw edit, repaired by `fix`) */
    uint32_t param;        /* the section's param */
    uint32_t offset;       /* of the field in the header or the section's stored bytes */
    uint32_t width;        /* 1, 2, 4 or 8 bytes; 0: no edit */
    svdag_malformed_op op;
    uint64_t value;
} svdag_malformed_edit;

typedef struct svdag_malformed_case {
    const char *name;
    /* The rule the file is made to break, and what the reference reports
     * for it when it opens the whole file and when it reads it as a stream
     * (it may meet another broken rule first there); rule "" and result
     * SVDAG_OK: a file a reader must accept. */
    const char *rule;
    svdag_result result;
    const char *stream_rule;
    svdag_result stream_result;
    /* Read limits the case needs (zero: the defaults). */
    uint64_t max_file_size, max_decoded_section;
    uint32_t max_depth, max_sections, max_parts, max_metadata_entries;
    /* Data: a base file, its edits and the repair of header edits ... */
    svdag_malformed_base base;
    svdag_malformed_edit edits[2];
    svdag_malformed_fix fix;
    /* ... or a function that makes the file (then the fields above are unused). */
    uint8_t *(*make)(size_t *out_size);
} svdag_malformed_case;

size_t svdag_malformed_count(void);
const svdag_malformed_case *svdag_malformed_at(size_t index);
/* The case of that name, or NULL. */
const svdag_malformed_case *svdag_malformed_find(const char *name);

/* Makes the case's file (malloc'd, or NULL) and fills `limits` (zeroed
 * first) with the limits it needs. */
uint8_t *svdag_malformed_make(const svdag_malformed_case *c, size_t *out_size,
                              svdag_read_options *limits);

#endif
