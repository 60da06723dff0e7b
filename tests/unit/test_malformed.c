/* Malformed input: every truncation, every single-byte corruption, and one
 * hand-made malicious file per rule of spec/svdag-format.md that a reader
 * must enforce. Each malicious file starts from a valid one, changes one
 * thing and repairs the checksums (file_patch.h), so it reaches the check
 * it is aimed at; the test asserts the exact result and rule id, that the
 * reader never allocated much more than the file's size, and that it
 * freed everything. The same files are then fed to the streaming reader.
 *
 * Some rules cannot be violated in isolation and are tested through their
 * neighbours: a pointer into its own level cannot be written at all (a
 * pointer is an offset into the next level by definition [GEOM-022]), so
 * the closest attack is an offset that is a node start of a deeper, larger
 * level but lies past the end of the child level. */
#define _POSIX_C_SOURCE 200809L

#include "file_patch.h"
#include "test_util.h"

#include <dirent.h>

#define MIB (1024u * 1024u)

/* ---- counting allocator --------------------------------------------- */

/* Each block carries its size in front, so a free with the wrong size (the
 * library passes sizes back) is noticed too. */
typedef struct counting {
    size_t live, peak, largest, allocations;
    size_t fail_at; /* allocation number that fails; SIZE_MAX: none */
    size_t bad_frees;
} counting;

#define BLOCK_HEADER 16

static void *counting_alloc(void *user, size_t size) {
    counting *c = user;
    if (c->allocations++ == c->fail_at) return NULL;
    /* A request far beyond anything a test file justifies is refused
     * rather than served, so a failing check cannot take the machine's
     * memory down with it; the size is still recorded. */
    if (size > c->largest) c->largest = size;
    if (size > 256u * MIB) return NULL;
    uint8_t *p = malloc(size + BLOCK_HEADER);
    if (!p) return NULL;
    memcpy(p, &size, sizeof size);
    c->live += size;
    if (c->live > c->peak) c->peak = c->live;
    return p + BLOCK_HEADER;
}

static void counting_free(void *user, void *ptr, size_t size) {
    counting *c = user;
    uint8_t *p = (uint8_t *)ptr - BLOCK_HEADER;
    size_t stored;
    memcpy(&stored, p, sizeof stored);
    if (stored != size) c->bad_frees++;
    c->live -= stored;
    free(p);
}

static void counting_init(counting *c) {
    memset(c, 0, sizeof *c);
    c->fail_at = SIZE_MAX;
}

static svdag_read_options counted_options(counting *c, const svdag_read_limits *limits) {
    svdag_read_options o;
    memset(&o, 0, sizeof o);
    o.allocator.alloc = counting_alloc;
    o.allocator.free = counting_free;
    o.allocator.user = c;
    if (limits) o.limits = *limits;
    return o;
}

/* The bound of [LIM-002] as the tests apply it: a constant times the file
 * plus slack for the fixed-size state. */
static size_t memory_bound(size_t file_size) { return 4 * file_size + MIB; }

static int check_memory(const counting *c, size_t file_size, const char *what) {
    int ok = 1;
    if (c->peak > memory_bound(file_size) || c->largest > memory_bound(file_size)) {
        fprintf(stderr, "%s: peak %zu bytes, largest request %zu, for a %zu-byte file\n", what,
                c->peak, c->largest, file_size);
        ok = 0;
    }
    if (c->live != 0) {
        fprintf(stderr, "%s: %zu bytes still allocated after close\n", what, c->live);
        ok = 0;
    }
    if (c->bad_frees) {
        fprintf(stderr, "%s: %zu frees with a size other than allocated\n", what, c->bad_frees);
        ok = 0;
    }
    return ok;
}

/* ---- valid base files -------------------------------------------------- */

typedef enum base_kind {
    BASE_RGB,         /* per-node counters, RGB8, metadata: the general case */
    BASE_ZSTD,        /* the same voxels with zstd sections */
    BASE_LOD,         /* per-pointer counters, LOD attribute indexing */
    BASE_PARTS,       /* two parts of different depths */
    BASE_PLAIN,       /* no counters, geometry only */
    BASE_SMALL,       /* a ~2 KB file for the every-bit test */
    BASE_CUBE_NODE,   /* hand-made solid cube, per-node, with overflow entries */
    BASE_CUBE_POINTER, /* the same with per-pointer counters */
    BASE_CODED        /* BASE_RGB's voxels with coded geometry (spec 7.5) */
} base_kind;

/* Blobs of nearby voxels make shared subtrees and nodes of every fill. */
static void make_voxels(uint64_t seed, uint32_t depth, size_t n, uint32_t *xyz, uint8_t *rgb) {
    uint32_t size = 1u << depth, cx = 0, cy = 0, cz = 0;
    for (size_t i = 0; i < n; i++) {
        if (i % 128 == 0) {
            cx = (uint32_t)(test_rand(&seed) % size);
            cy = (uint32_t)(test_rand(&seed) % size);
            cz = (uint32_t)(test_rand(&seed) % size);
        }
        xyz[3 * i] = (cx + (uint32_t)(test_rand(&seed) % 8)) % size;
        xyz[3 * i + 1] = (cy + (uint32_t)(test_rand(&seed) % 8)) % size;
        xyz[3 * i + 2] = (cz + (uint32_t)(test_rand(&seed) % 8)) % size;
        uint64_t c = test_rand(&seed);
        memcpy(rgb + 3 * i, &c, 3);
    }
}

static uint8_t *build_as(const svdag_builder_options *o, svdag_codec codec,
                         svdag_geometry_form geometry, size_t n, int parts, int metadata,
                         size_t *out_size) {
    svdag_builder *b = NULL;
    if (svdag_builder_create(o, &b) != SVDAG_OK) return NULL;
    uint32_t *xyz = malloc(n * 12);
    uint8_t *rgb = malloc(n * 3);
    make_voxels(42, o->depth, n, xyz, rgb);
    const void *attributes = o->attribute.channel_count ? rgb : NULL;
    svdag_result res = SVDAG_OK;
    if (parts) {
        uint32_t p0 = 0, p1 = 0;
        res = svdag_builder_add_part(b, o->depth, &p0);
        if (!res) res = svdag_builder_add_part(b, o->depth - 2, &p1);
        if (!res) res = svdag_builder_add_voxels(b, p0, xyz, attributes, n / 2);
        /* The small part reuses coordinates folded into its grid. */
        for (size_t i = n / 2; i < n; i++)
            for (int a = 0; a < 3; a++) xyz[3 * i + a] &= (1u << (o->depth - 2)) - 1;
        if (!res)
            res = svdag_builder_add_voxels(b, p1, xyz + 3 * (n / 2),
                                           attributes ? rgb + 3 * (n / 2) : NULL, n - n / 2);
    } else {
        res = svdag_builder_add_voxels(b, 0, xyz, attributes, n);
    }
    if (!res && metadata) {
        res = svdag_builder_set_metadata(b, "svdag.generator", "test_malformed");
        if (!res) res = svdag_builder_set_metadata(b, "svdag.units", "m");
        if (!res) res = svdag_builder_set_metadata(b, "svdag.voxel_size", "0.5 0.5 0.5");
    }
    void *data = NULL;
    size_t size = 0;
    svdag_write_options w;
    memset(&w, 0, sizeof w);
    w.codec = codec;
    w.geometry = geometry;
    if (!res) res = svdag_builder_write_memory(b, &w, &data, &size);
    free(xyz);
    free(rgb);
    uint8_t *copy = NULL;
    if (!res) {
        copy = malloc(size);
        memcpy(copy, data, size);
        *out_size = size;
    }
    svdag_buffer_free(NULL, data, size);
    svdag_builder_destroy(b);
    return copy;
}

static uint8_t *build(const svdag_builder_options *o, svdag_codec codec, size_t n, int parts,
                      int metadata, size_t *out_size) {
    return build_as(o, codec, SVDAG_GEOMETRY_DAG, n, parts, metadata, out_size);
}

static uint8_t *make_base(base_kind kind, size_t *out_size) {
    svdag_builder_options o;
    memset(&o, 0, sizeof o);
    o.depth = 8;
    o.attribute.channel_count = 3;
    o.attribute.channel_type = SVDAG_CHANNEL_U8;
    o.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
    switch (kind) {
    case BASE_RGB: return build(&o, SVDAG_CODEC_NONE, 2000, 0, 1, out_size);
    case BASE_ZSTD: return build(&o, SVDAG_CODEC_ZSTD, 2000, 0, 1, out_size);
    case BASE_LOD:
        o.counters = SVDAG_COUNTERS_PER_POINTER;
        o.attribute_mode = SVDAG_ATTRIBUTES_LOD;
        return build(&o, SVDAG_CODEC_NONE, 1000, 0, 0, out_size);
    case BASE_PARTS: return build(&o, SVDAG_CODEC_NONE, 1200, 1, 0, out_size);
    case BASE_PLAIN:
        o.counters = SVDAG_COUNTERS_NONE;
        memset(&o.attribute, 0, sizeof o.attribute);
        return build(&o, SVDAG_CODEC_NONE, 1000, 0, 0, out_size);
    case BASE_SMALL:
        o.depth = 6;
        return build(&o, SVDAG_CODEC_NONE, 200, 0, 1, out_size);
    case BASE_CUBE_NODE: return patch_solid_cube(12, 0, out_size);
    case BASE_CUBE_POINTER: return patch_solid_cube(12, 1, out_size);
    case BASE_CODED: return build_as(&o, SVDAG_CODEC_NONE, SVDAG_GEOMETRY_TRANSPORT, 2000, 0, 1, out_size);
    }
    return NULL;
}

/* ---- navigating a model ------------------------------------------------ */

typedef struct base {
    patch_file f;
    int per_pointer, no_counters;
    uint32_t depth, level_count;
} base;

static base open_base(base_kind kind) {
    base b;
    memset(&b, 0, sizeof b);
    size_t size = 0;
    uint8_t *d = make_base(kind, &size);
    if (!d || patch_parse(&b.f, d, size) != 0) {
        fprintf(stderr, "cannot make base file %d\n", (int)kind);
        abort();
    }
    free(d);
    int gi = patch_find(&b.f, PATCH_GEOMETRY_INFO, 0);
    const uint8_t *g = b.f.sections[gi].bytes;
    b.depth = patch_get32(g);
    b.level_count = patch_get32(g + 4);
    b.per_pointer = patch_get32(g + 8) == 1;
    b.no_counters = patch_get32(g + 8) == 2;
    return b;
}

static uint8_t *close_base(base *b, size_t *out_size) {
    uint8_t *d = patch_serialize(&b->f, out_size);
    patch_free(&b->f);
    return d;
}

static patch_section *section(base *b, uint32_t type, uint32_t param) {
    int i = patch_find(&b->f, type, param);
    if (i < 0) {
        fprintf(stderr, "base file has no section 0x%04x/%u\n", type, param);
        abort();
    }
    return &b->f.sections[i];
}

static patch_section *level(base *b, uint32_t l) { return section(b, PATCH_GEOMETRY_LEVEL, l); }
static uint64_t item_count(const patch_section *s) { return patch_get64(s->bytes); }
static uint32_t word(const patch_section *s, uint64_t w) {
    return patch_get32(s->bytes + 16 + 4 * w);
}
static void set_word(patch_section *s, uint64_t w, uint32_t v) {
    patch_put32(s->bytes + 16 + 4 * w, v);
}
static uint64_t node_words(const base *b, uint32_t header) {
    uint32_t n = (uint32_t)__builtin_popcount(header & 0xFFu);
    return b->per_pointer ? 1 + 2 * (uint64_t)n : 1 + (uint64_t)n;
}
/* Word offset of the k-th node of a node level, or of its last node when
 * the level has fewer. */
static uint64_t nth_node(const base *b, const patch_section *s, uint64_t k) {
    uint64_t w = 0;
    for (uint64_t i = 0; i < k; i++) {
        uint64_t next = w + node_words(b, word(s, w));
        if (next >= item_count(s)) break;
        w = next;
    }
    return w;
}
/* First node with exactly n children (n = 0: any), or UINT64_MAX. */
static uint64_t node_with_children(const base *b, const patch_section *s, uint32_t n) {
    for (uint64_t w = 0; w < item_count(s); w += node_words(b, word(s, w)))
        if (!n || (uint32_t)__builtin_popcount(word(s, w) & 0xFFu) == n) return w;
    return UINT64_MAX;
}

/* What a raw edit repairs afterwards. A header-only edit must not rerun
 * the section checksums: with a damaged section count those would be
 * written into whatever bytes follow the real directory. */
typedef enum fix_level { FIX_NONE, FIX_HEADER, FIX_DIRECTORY, FIX_ALL } fix_level;

typedef void (*raw_edit)(uint8_t *data, size_t size);
static uint8_t *raw_patched(base_kind kind, raw_edit edit, fix_level fix, size_t *out_size) {
    uint8_t *d = make_base(kind, out_size);
    edit(d, *out_size);
    if (fix == FIX_ALL) patch_fix_checksums(d, *out_size);
    if (fix == FIX_DIRECTORY) patch_fix_directory_checksum(d, *out_size);
    if (fix == FIX_HEADER || fix == FIX_DIRECTORY) patch_fix_header_checksum(d);
    return d;
}

/* ---- the malicious files ---------------------------------------------- */

/* Each NAME_bytes builds one file; limits starts zeroed (defaults) and may
 * be tightened. X(name, expected result, expected rule). */
#define MALICIOUS_CASES(X)                                                                     \
    X(png_file_is_not_svdag, SVDAG_ERR_NOT_SVDAG, "CONT-010")                                  \
    X(crlf_translated_identifier_is_transfer_damage, SVDAG_ERR_TRANSFER_DAMAGE, "CONT-010")    \
    X(seven_bit_identifier_is_transfer_damage, SVDAG_ERR_TRANSFER_DAMAGE, "CONT-010")          \
    X(unknown_major_version_is_unsupported, SVDAG_ERR_UNSUPPORTED_VERSION, "CONT-020")         \
    X(unknown_major_version_is_refused_before_the_checksum, SVDAG_ERR_UNSUPPORTED_VERSION,     \
      "CONT-020")                                                                              \
    X(higher_minor_version_opens, SVDAG_OK, "")                                                \
    X(header_checksum_mismatch_is_detected, SVDAG_ERR_CHECKSUM, "CONT-011")                    \
    X(header_size_other_than_64_is_malformed, SVDAG_ERR_MALFORMED, "CONT-012")                 \
    X(directory_offset_other_than_64_is_malformed, SVDAG_ERR_MALFORMED, "CONT-003")            \
    X(unknown_required_feature_bit_is_unsupported, SVDAG_ERR_UNSUPPORTED_FEATURE, "CONT-031")  \
    X(missing_geometry_feature_bit_is_malformed, SVDAG_ERR_MALFORMED, "CONT-030")              \
    X(file_size_of_a_terabyte_is_truncated, SVDAG_ERR_TRUNCATED, "CONT-007")                   \
    X(file_size_above_the_limit_is_refused, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001")               \
    X(file_size_smaller_than_the_data_is_malformed, SVDAG_ERR_MALFORMED, "CONT-007")           \
    X(trailing_bytes_after_file_size_are_malformed, SVDAG_ERR_MALFORMED, "CONT-007")           \
    X(bytes_after_the_last_section_are_malformed, SVDAG_ERR_MALFORMED, "CONT-008")             \
    X(section_count_above_the_limit_is_refused, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001")           \
    X(directory_larger_than_the_file_is_out_of_bounds, SVDAG_ERR_OUT_OF_BOUNDS, "CONT-004")    \
    X(directory_checksum_mismatch_is_detected, SVDAG_ERR_CHECKSUM, "CONT-013")                 \
    X(reserved_section_flag_bits_are_malformed, SVDAG_ERR_MALFORMED, "DIR-001")                \
    X(required_section_flagged_optional_is_malformed, SVDAG_ERR_MALFORMED, "DIR-007")          \
    X(misaligned_section_is_malformed, SVDAG_ERR_MALFORMED, "CONT-004")                        \
    X(overlapping_sections_are_malformed, SVDAG_ERR_MALFORMED, "CONT-005")                     \
    X(section_length_of_a_terabyte_is_out_of_bounds, SVDAG_ERR_OUT_OF_BOUNDS, "CONT-004")      \
    X(uncompressed_section_with_other_decoded_length_is_malformed, SVDAG_ERR_MALFORMED,        \
      "DIR-002")                                                                               \
    X(unknown_codec_in_a_required_section_is_unsupported, SVDAG_ERR_UNSUPPORTED_CODEC,         \
      "DIR-004")                                                                               \
    X(unknown_codec_in_an_optional_section_is_skipped, SVDAG_OK, "")                           \
    X(zstd_section_without_the_zstd_feature_bit_is_malformed, SVDAG_ERR_MALFORMED, "CONT-030") \
    X(zstd_feature_bit_without_zstd_sections_is_malformed, SVDAG_ERR_MALFORMED, "CONT-030")    \
    X(zstd_decoded_length_of_a_terabyte_is_refused, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001")       \
    X(zstd_decoded_length_other_than_the_frame_is_a_codec_error, SVDAG_ERR_CODEC, "DIR-003")   \
    X(zstd_frame_without_content_size_cannot_claim_gigabytes, SVDAG_ERR_CODEC, "DIR-003")      \
    X(zstd_garbage_is_a_codec_error, SVDAG_ERR_CODEC, "DIR-003")                               \
    X(section_checksum_mismatch_is_detected, SVDAG_ERR_CHECKSUM, "DIR-005")                    \
    X(unknown_required_section_is_refused, SVDAG_ERR_UNKNOWN_REQUIRED_SECTION, "DIR-006")      \
    X(unknown_optional_section_is_skipped, SVDAG_OK, "")                                       \
    X(second_geometry_info_is_malformed, SVDAG_ERR_MALFORMED, "DIR-008")                       \
    X(part_table_before_geometry_info_is_out_of_order, SVDAG_ERR_MALFORMED, "DIR-010")         \
    X(levels_out_of_order_are_malformed, SVDAG_ERR_MALFORMED, "DIR-010")                       \
    X(missing_part_table_is_malformed, SVDAG_ERR_MALFORMED, "DIR-010")                         \
    X(non_zero_padding_before_the_first_section_is_malformed, SVDAG_ERR_MALFORMED, "CONT-006") \
    X(non_zero_padding_between_sections_is_malformed, SVDAG_ERR_MALFORMED, "CONT-006")         \
    X(metadata_entry_count_of_2_31_is_refused, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001")            \
    X(metadata_entry_count_of_2_31_does_not_fit_the_section, SVDAG_ERR_METADATA, "META-001")   \
    X(metadata_value_past_the_section_is_refused, SVDAG_ERR_METADATA, "META-001")              \
    X(metadata_trailing_bytes_are_refused, SVDAG_ERR_METADATA, "META-001")                     \
    X(metadata_invalid_utf8_is_refused, SVDAG_ERR_METADATA, "META-002")                        \
    X(metadata_overlong_utf8_is_refused, SVDAG_ERR_METADATA, "META-002")                       \
    X(metadata_key_with_nul_is_refused, SVDAG_ERR_METADATA, "META-002")                        \
    X(metadata_reserved_field_not_zero_is_refused, SVDAG_ERR_METADATA, "META-006")             \
    X(metadata_keys_out_of_order_are_refused, SVDAG_ERR_METADATA, "META-003")                  \
    X(metadata_duplicate_keys_are_refused, SVDAG_ERR_METADATA, "META-003")                     \
    X(depth_22_is_malformed, SVDAG_ERR_MALFORMED, "GEOM-001")                                  \
    X(depth_above_the_limit_is_refused, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001")                   \
    X(level_count_other_than_depth_minus_one_is_malformed, SVDAG_ERR_MALFORMED, "GEOM-001")    \
    X(counter_mode_3_is_malformed, SVDAG_ERR_MALFORMED, "GEOM-002")                            \
    X(geometry_info_reserved_bytes_are_malformed, SVDAG_ERR_MALFORMED, "GEOM-003")             \
    X(origin_overflowing_i32_is_malformed, SVDAG_ERR_MALFORMED, "GEOM-005")                    \
    X(per_pointer_geometry_without_its_feature_bit_is_malformed, SVDAG_ERR_MALFORMED,          \
      "CONT-030")                                                                              \
    X(voxel_total_other_than_the_parts_is_a_mismatch, SVDAG_ERR_COUNTER_MISMATCH, "GEOM-004")  \
    X(part_count_of_2_30_is_refused, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001")                      \
    X(part_count_of_2_30_does_not_match_the_part_table, SVDAG_ERR_MALFORMED, "PART-001")       \
    X(part_count_zero_is_malformed, SVDAG_ERR_MALFORMED, "PART-001")                           \
    X(part_root_not_a_node_start_is_a_bad_pointer, SVDAG_ERR_BAD_POINTER, "PART-002")          \
    X(part_root_past_its_level_is_a_bad_pointer, SVDAG_ERR_BAD_POINTER, "PART-002")            \
    X(part_root_level_below_the_leaf_level_is_malformed, SVDAG_ERR_MALFORMED, "PART-002")      \
    X(empty_part_with_voxels_is_malformed, SVDAG_ERR_MALFORMED, "PART-002")                    \
    X(part_attribute_range_not_starting_at_0_is_malformed, SVDAG_ERR_MALFORMED, "PART-003")    \
    X(part_attribute_ranges_not_contiguous_are_malformed, SVDAG_ERR_MALFORMED, "PART-003")     \
    X(part_attribute_count_other_than_its_root_is_a_mismatch, SVDAG_ERR_COUNTER_MISMATCH,      \
      "PART-004")                                                                              \
    X(part_flags_are_malformed, SVDAG_ERR_MALFORMED, "PART-005")                               \
    X(parts_feature_bit_missing_is_malformed, SVDAG_ERR_MALFORMED, "CONT-030")                 \
    X(level_item_count_of_2_40_is_malformed, SVDAG_ERR_MALFORMED, "GEOM-010")                  \
    X(level_overflow_count_of_2_60_is_malformed, SVDAG_ERR_MALFORMED, "GEOM-010")              \
    X(level_padding_not_zero_is_malformed, SVDAG_ERR_MALFORMED, "GEOM-010")                    \
    X(leaf_level_with_overflow_entries_is_malformed, SVDAG_ERR_MALFORMED, "GEOM-011")          \
    X(zero_child_mask_is_an_empty_node, SVDAG_ERR_EMPTY_NODE, "GEOM-020")                      \
    X(node_running_past_its_level_is_malformed, SVDAG_ERR_MALFORMED, "GEOM-021")               \
    X(pointer_past_the_child_level_is_a_bad_pointer, SVDAG_ERR_BAD_POINTER, "GEOM-022")        \
    X(pointer_into_the_middle_of_a_node_is_a_bad_pointer, SVDAG_ERR_BAD_POINTER, "GEOM-022")   \
    X(pointer_to_a_node_start_of_a_deeper_level_is_a_bad_pointer, SVDAG_ERR_BAD_POINTER,       \
      "GEOM-022")                                                                              \
    X(pointer_past_the_leaf_level_is_a_bad_pointer, SVDAG_ERR_BAD_POINTER, "GEOM-022")         \
    X(header_counter_bits_without_per_node_counters_are_malformed, SVDAG_ERR_MALFORMED,        \
      "GEOM-023")                                                                              \
    X(zero_leaf_mask_is_an_empty_node, SVDAG_ERR_EMPTY_NODE, "GEOM-024")                       \
    X(wrong_node_counter_is_a_mismatch, SVDAG_ERR_COUNTER_MISMATCH, "CNT-003")                 \
    X(pointer_to_another_valid_node_is_caught_by_the_counters, SVDAG_ERR_COUNTER_MISMATCH,     \
      "CNT-003")                                                                               \
    X(wrong_prefix_counter_is_a_mismatch, SVDAG_ERR_COUNTER_MISMATCH, "CNT-003")               \
    X(per_pointer_prefix_not_starting_at_0_is_refused, SVDAG_ERR_COUNTER_MISMATCH, "CNT-004")  \
    X(decreasing_per_pointer_prefixes_are_refused, SVDAG_ERR_COUNTER_MISMATCH, "CNT-004")      \
    X(escape_without_overflow_entry_is_malformed, SVDAG_ERR_MALFORMED, "CNT-001")              \
    X(overflow_entry_without_escape_is_malformed, SVDAG_ERR_MALFORMED, "CNT-001")              \
    X(overflow_table_unsorted_is_malformed, SVDAG_ERR_MALFORMED, "CNT-001")                    \
    X(overflow_entry_past_its_level_is_malformed, SVDAG_ERR_MALFORMED, "CNT-001")              \
    X(missing_prefix_overflow_entry_is_malformed, SVDAG_ERR_MALFORMED, "CNT-001")              \
    X(overflow_value_small_enough_to_be_inline_is_malformed, SVDAG_ERR_MALFORMED, "CNT-002")   \
    X(wrong_overflow_value_is_a_mismatch, SVDAG_ERR_COUNTER_MISMATCH, "CNT-003")               \
    X(raw_stream_element_count_other_than_the_attributes_is_malformed, SVDAG_ERR_MALFORMED,    \
      "RAW-002")                                                                               \
    X(raw_stream_with_zero_channels_is_malformed, SVDAG_ERR_MALFORMED, "RAW-001")              \
    X(raw_stream_longer_than_its_elements_is_malformed, SVDAG_ERR_MALFORMED, "RAW-001")        \
    X(attribute_stream_without_counters_is_malformed, SVDAG_ERR_MALFORMED, "RAW-003")          \
    X(attribute_stream_params_out_of_sequence_are_malformed, SVDAG_ERR_MALFORMED, "RAW-004")  \
    X(coded_levels_out_of_order_are_malformed, SVDAG_ERR_MALFORMED, "OCC-001")                 \
    X(coded_and_dag_levels_mixed_are_malformed, SVDAG_ERR_MALFORMED, "OCC-001")                \
    X(coded_level_with_a_section_codec_is_malformed, SVDAG_ERR_MALFORMED, "OCC-002")           \
    X(coded_level_length_mismatch_is_malformed, SVDAG_ERR_MALFORMED, "OCC-003")                \
    X(coded_part_root_not_zero_is_malformed, SVDAG_ERR_MALFORMED, "OCC-004")                   \
    X(coded_node_count_off_by_one_is_malformed, SVDAG_ERR_MALFORMED, "OCC-005")                \
    X(coded_node_count_above_the_voxels_is_refused, SVDAG_ERR_MALFORMED, "OCC-005")            \
    X(coded_voxel_count_mismatch_is_a_counter_mismatch, SVDAG_ERR_COUNTER_MISMATCH, "OCC-006") \
    X(coded_stream_with_a_nonzero_first_byte_is_a_codec_error, SVDAG_ERR_CODEC, "OCC-012")     \
    X(coded_stream_ending_early_is_a_codec_error, SVDAG_ERR_CODEC, "OCC-012")                  \
    X(coded_geometry_without_its_feature_bit_is_malformed, SVDAG_ERR_MALFORMED, "CONT-030")   \
    X(coded_level_above_the_memory_limit_is_refused, SVDAG_ERR_LIMIT_EXCEEDED, "OCC-014")

#define DECLARE_BYTES(name, result, rule) \
    static uint8_t *name##_bytes(size_t *size, svdag_read_limits *limits);
MALICIOUS_CASES(DECLARE_BYTES)

/* -- container and header -- */

/* ---- coded geometry (spec 7.5) ------------------------------------------ */

#define PATCH_GEOMETRY_CODED 0x0050u

static patch_section *coded(base *b, uint32_t l) { return section(b, PATCH_GEOMETRY_CODED, l); }

static uint8_t *coded_levels_out_of_order_are_malformed_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_CODED);
    int last = patch_find(&b.f, PATCH_GEOMETRY_CODED, b.depth - 1);
    patch_swap(&b.f, (uint32_t)last, (uint32_t)last - 1);
    return close_base(&b, size);
}
static uint8_t *coded_and_dag_levels_mixed_are_malformed_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_CODED);
    int last = patch_find(&b.f, PATCH_GEOMETRY_CODED, b.depth - 1);
    uint8_t level[24] = {0};
    patch_put64(level, 1);
    patch_put64(level + 16, 1);
    patch_insert(&b.f, (uint32_t)last + 1, PATCH_GEOMETRY_LEVEL, 1, 0, level, sizeof level);
    return close_base(&b, size);
}
static uint8_t *coded_level_with_a_section_codec_is_malformed_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_CODED);
    patch_section *s = coded(&b, b.depth - 1);
    s->codec = 1;
    s->decoded_length = s->length;
    return close_base(&b, size);
}
static uint8_t *coded_level_length_mismatch_is_malformed_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_CODED);
    patch_section *s = coded(&b, 3);
    patch_put64(s->bytes + 8, patch_get64(s->bytes + 8) + 1);
    return close_base(&b, size);
}
static uint8_t *coded_part_root_not_zero_is_malformed_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_CODED);
    patch_put32(section(&b, PATCH_PART_TABLE, 0)->bytes + 8 + 4, 7);
    return close_base(&b, size);
}
static uint8_t *coded_node_count_off_by_one_is_malformed_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_CODED);
    patch_section *s = coded(&b, b.depth - 2);
    patch_put64(s->bytes, patch_get64(s->bytes) + 1);
    return close_base(&b, size);
}
/* A count no level can hold: refused before the level is allocated. */
static uint8_t *coded_node_count_above_the_voxels_is_refused_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_CODED);
    patch_put64(coded(&b, b.depth - 1)->bytes, (uint64_t)1 << 60);
    return close_base(&b, size);
}
static uint8_t *coded_voxel_count_mismatch_is_a_counter_mismatch_bytes(size_t *size,
                                                                       svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_CODED);
    uint8_t *part = section(&b, PATCH_PART_TABLE, 0)->bytes + 8;
    patch_put64(part + 8, patch_get64(part + 8) - 1);
    uint8_t *g = section(&b, PATCH_GEOMETRY_INFO, 0)->bytes;
    patch_put64(g + 16, patch_get64(g + 16) - 1);
    return close_base(&b, size);
}
static uint8_t *coded_stream_with_a_nonzero_first_byte_is_a_codec_error_bytes(size_t *size,
                                                                             svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_CODED);
    coded(&b, 2)->bytes[16] = 0x01;
    return close_base(&b, size);
}
static uint8_t *coded_stream_ending_early_is_a_codec_error_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_CODED);
    patch_section *s = coded(&b, b.depth - 1);
    patch_resize(s, 16 + 5);
    patch_put64(s->bytes + 8, 5);
    return close_base(&b, size);
}
/* A valid file whose tree needs more memory than the caller allows. */
static uint8_t *coded_level_above_the_memory_limit_is_refused_bytes(size_t *size,
                                                                   svdag_read_limits *limits) {
    limits->max_total_memory = 32 << 10;
    return make_base(BASE_CODED, size);
}
static uint8_t *coded_geometry_without_its_feature_bit_is_malformed_bytes(size_t *size,
                                                                         svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_CODED);
    b.f.header[PATCH_HDR_REQUIRED_FEATURES] &= (uint8_t)~(1u << 5);
    return close_base(&b, size);
}

static uint8_t *png_file_is_not_svdag_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    static const uint8_t png[] = {0x89, 'P',  'N',  'G',  0x0D, 0x0A, 0x1A, 0x0A, 0,    0,
                                  0,    0x0D, 'I',  'H',  'D',  'R',  0,    0,    0,    1,
                                  0,    0,    0,    1,    8,    2,    0,    0,    0,    0x90,
                                  0x77, 0x53, 0xDE, 0,    0,    0,    0,    'I',  'E',  'N',
                                  'D',  0xAE, 0x42, 0x60, 0x82, 0,    0,    0,    0,    0,
                                  0,    0,    0,    0,    0,    0,    0,    0,    0,    0,
                                  0,    0,    0,    0,    0,    0,    0,    0,    0,    0};
    *size = sizeof png;
    uint8_t *d = malloc(sizeof png);
    memcpy(d, png, sizeof png);
    return d;
}

static uint8_t *crlf_translated_identifier_is_transfer_damage_bytes(size_t *size,
                                                                    svdag_read_limits *limits) {
    (void)limits;
    uint8_t *d = make_base(BASE_RGB, size);
    /* A text-mode transfer turns "\r\n" at bytes 6-7 into "\n". */
    memmove(d + 6, d + 7, *size - 7);
    (*size)--;
    return d;
}

static void strip_high_bit(uint8_t *d, size_t n) {
    for (size_t i = 0; i < n; i++) d[i] &= 0x7F;
}
static uint8_t *seven_bit_identifier_is_transfer_damage_bytes(size_t *size,
                                                              svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_RGB, strip_high_bit, FIX_NONE, size);
}

static void major_version_2(uint8_t *d, size_t n) {
    (void)n;
    patch_put16(d + PATCH_HDR_VERSION_MAJOR, 2);
}
static uint8_t *unknown_major_version_is_unsupported_bytes(size_t *size,
                                                           svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_RGB, major_version_2, FIX_HEADER, size);
}
/* A later major version may lay out the rest of the header differently, so
 * the version is judged before the checksum that covers it [CONT-020]. */
static uint8_t *unknown_major_version_is_refused_before_the_checksum_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_RGB, major_version_2, FIX_NONE, size);
}

static void minor_version_7(uint8_t *d, size_t n) {
    (void)n;
    patch_put16(d + PATCH_HDR_VERSION_MINOR, 7);
}
static uint8_t *higher_minor_version_opens_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_RGB, minor_version_7, FIX_HEADER, size);
}

static void flip_file_size_byte(uint8_t *d, size_t n) {
    (void)n;
    d[PATCH_HDR_FILE_SIZE + 1] ^= 0x10;
}
static uint8_t *header_checksum_mismatch_is_detected_bytes(size_t *size,
                                                           svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_RGB, flip_file_size_byte, FIX_NONE, size);
}

static void header_size_32(uint8_t *d, size_t n) {
    (void)n;
    patch_put16(d + PATCH_HDR_HEADER_SIZE, 32);
}
static uint8_t *header_size_other_than_64_is_malformed_bytes(size_t *size,
                                                             svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_RGB, header_size_32, FIX_HEADER, size);
}

static void directory_offset_128(uint8_t *d, size_t n) {
    (void)n;
    patch_put64(d + PATCH_HDR_DIRECTORY_OFFSET, 128);
}
static uint8_t *directory_offset_other_than_64_is_malformed_bytes(size_t *size,
                                                                  svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_RGB, directory_offset_128, FIX_HEADER, size);
}

static void feature_bit_6(uint8_t *d, size_t n) {
    (void)n;
    d[PATCH_HDR_REQUIRED_FEATURES] |= 1u << 6; /* bit 5 is coded geometry */
}
static uint8_t *unknown_required_feature_bit_is_unsupported_bytes(size_t *size,
                                                                  svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_RGB, feature_bit_6, FIX_HEADER, size);
}

static void clear_geometry_bit(uint8_t *d, size_t n) {
    (void)n;
    d[PATCH_HDR_REQUIRED_FEATURES] &= (uint8_t)~1u;
}
static uint8_t *missing_geometry_feature_bit_is_malformed_bytes(size_t *size,
                                                                svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_RGB, clear_geometry_bit, FIX_HEADER, size);
}

static void file_size_terabyte(uint8_t *d, size_t n) {
    (void)n;
    patch_put64(d + PATCH_HDR_FILE_SIZE, 1ull << 40);
}
static uint8_t *file_size_of_a_terabyte_is_truncated_bytes(size_t *size,
                                                           svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_RGB, file_size_terabyte, FIX_HEADER, size);
}
static uint8_t *file_size_above_the_limit_is_refused_bytes(size_t *size,
                                                           svdag_read_limits *limits) {
    limits->max_file_size = MIB;
    return raw_patched(BASE_RGB, file_size_terabyte, FIX_HEADER, size);
}

static void file_size_minus_one(uint8_t *d, size_t n) {
    patch_put64(d + PATCH_HDR_FILE_SIZE, n - 1);
}
static uint8_t *file_size_smaller_than_the_data_is_malformed_bytes(size_t *size,
                                                                   svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_RGB, file_size_minus_one, FIX_HEADER, size);
}

static uint8_t *trailing_bytes_after_file_size_are_malformed_bytes(size_t *size,
                                                                   svdag_read_limits *limits) {
    (void)limits;
    uint8_t *d = make_base(BASE_RGB, size);
    d = realloc(d, *size + 1);
    d[(*size)++] = 0;
    return d;
}

/* Zero bytes after the last section, counted in file_size: covered by no
 * checksum, so they must not exist at all. */
static uint8_t *bytes_after_the_last_section_are_malformed_bytes(size_t *size,
                                                                 svdag_read_limits *limits) {
    (void)limits;
    uint8_t *d = make_base(BASE_RGB, size);
    d = realloc(d, *size + 64);
    memset(d + *size, 0, 64);
    *size += 64;
    patch_put64(d + PATCH_HDR_FILE_SIZE, *size);
    patch_fix_header_checksum(d);
    return d;
}

static void section_count_million(uint8_t *d, size_t n) {
    (void)n;
    patch_put32(d + PATCH_HDR_SECTION_COUNT, 1000000);
}
static uint8_t *section_count_above_the_limit_is_refused_bytes(size_t *size,
                                                               svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_RGB, section_count_million, FIX_HEADER, size);
}

static void section_count_4000(uint8_t *d, size_t n) {
    (void)n;
    patch_put32(d + PATCH_HDR_SECTION_COUNT, 4000);
}
static uint8_t *directory_larger_than_the_file_is_out_of_bounds_bytes(size_t *size,
                                                                      svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_RGB, section_count_4000, FIX_HEADER, size);
}

static void flip_directory_byte(uint8_t *d, size_t n) {
    (void)n;
    patch_entry(d, 1)[PATCH_DIR_PARAM] ^= 0x01;
}
static uint8_t *directory_checksum_mismatch_is_detected_bytes(size_t *size,
                                                              svdag_read_limits *limits) {
    (void)limits;
    uint8_t *d = make_base(BASE_RGB, size);
    flip_directory_byte(d, *size);
    patch_fix_header_checksum(d); /* only the directory checksum is left wrong */
    return d;
}

/* -- directory -- */

static uint8_t *reserved_section_flag_bits_are_malformed_bytes(size_t *size,
                                                               svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    section(&b, PATCH_GEOMETRY_INFO, 0)->flags |= 2;
    return close_base(&b, size);
}

static uint8_t *required_section_flagged_optional_is_malformed_bytes(size_t *size,
                                                                     svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    level(&b, 0)->flags = 0;
    return close_base(&b, size);
}

static void misalign_level_0(uint8_t *d, size_t n) {
    (void)n;
    uint32_t count = patch_get32(d + PATCH_HDR_SECTION_COUNT);
    for (uint32_t i = 0; i < count; i++) {
        uint8_t *e = patch_entry(d, i);
        if (patch_get32(e + PATCH_DIR_TYPE) == PATCH_GEOMETRY_LEVEL) {
            patch_put64(e + PATCH_DIR_OFFSET, patch_get64(e + PATCH_DIR_OFFSET) + 8);
            return;
        }
    }
}
static uint8_t *misaligned_section_is_malformed_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_RGB, misalign_level_0, FIX_DIRECTORY, size);
}

/* The part table starts where geometry-info starts. */
static void overlap_part_table(uint8_t *d, size_t n) {
    (void)n;
    uint32_t count = patch_get32(d + PATCH_HDR_SECTION_COUNT);
    uint64_t geometry_offset = 0;
    for (uint32_t i = 0; i < count; i++) {
        uint8_t *e = patch_entry(d, i);
        uint32_t type = patch_get32(e + PATCH_DIR_TYPE);
        if (type == PATCH_GEOMETRY_INFO) geometry_offset = patch_get64(e + PATCH_DIR_OFFSET);
        if (type == PATCH_PART_TABLE) patch_put64(e + PATCH_DIR_OFFSET, geometry_offset);
    }
}
static uint8_t *overlapping_sections_are_malformed_bytes(size_t *size,
                                                         svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_RGB, overlap_part_table, FIX_DIRECTORY, size);
}

static void last_section_terabyte(uint8_t *d, size_t n) {
    (void)n;
    uint8_t *e = patch_entry(d, patch_get32(d + PATCH_HDR_SECTION_COUNT) - 1);
    patch_put64(e + PATCH_DIR_STORED_LENGTH, 1ull << 40);
    patch_put64(e + PATCH_DIR_DECODED_LENGTH, 1ull << 40);
}
static uint8_t *section_length_of_a_terabyte_is_out_of_bounds_bytes(size_t *size,
                                                                    svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_RGB, last_section_terabyte, FIX_DIRECTORY, size);
}

static uint8_t *uncompressed_section_with_other_decoded_length_is_malformed_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *s = level(&b, 2);
    s->codec = 0;
    uint8_t *d = close_base(&b, size);
    uint32_t count = patch_get32(d + PATCH_HDR_SECTION_COUNT);
    for (uint32_t i = 0; i < count; i++) {
        uint8_t *e = patch_entry(d, i);
        if (patch_get32(e + PATCH_DIR_TYPE) == PATCH_GEOMETRY_LEVEL &&
            patch_get32(e + PATCH_DIR_PARAM) == 2)
            patch_put64(e + PATCH_DIR_DECODED_LENGTH, patch_get64(e + PATCH_DIR_STORED_LENGTH) * 2);
    }
    patch_fix_checksums(d, *size);
    return d;
}

static uint8_t *unknown_codec_in_a_required_section_is_unsupported_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *s = level(&b, 1);
    s->codec = 7;
    s->decoded_length = s->length;
    return close_base(&b, size);
}

static uint8_t *unknown_codec_in_an_optional_section_is_skipped_bytes(size_t *size,
                                                                      svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *s = section(&b, PATCH_METADATA, 0);
    s->codec = 7;
    s->decoded_length = 3 * s->length;
    return close_base(&b, size);
}

static void clear_zstd_bit(uint8_t *d, size_t n) {
    (void)n;
    d[PATCH_HDR_REQUIRED_FEATURES] &= (uint8_t)~(1u << 3);
}
static uint8_t *zstd_section_without_the_zstd_feature_bit_is_malformed_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_ZSTD, clear_zstd_bit, FIX_HEADER, size);
}

static void set_zstd_bit(uint8_t *d, size_t n) {
    (void)n;
    d[PATCH_HDR_REQUIRED_FEATURES] |= 1u << 3;
}
static uint8_t *zstd_feature_bit_without_zstd_sections_is_malformed_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_RGB, set_zstd_bit, FIX_HEADER, size);
}

/* First zstd-coded section of a model, for the codec cases. */
static patch_section *zstd_section(base *b) {
    for (uint32_t i = 0; i < b->f.count; i++)
        if (b->f.sections[i].codec == 1) return &b->f.sections[i];
    fprintf(stderr, "the zstd base file has no compressed section\n");
    abort();
}

static uint8_t *zstd_decoded_length_of_a_terabyte_is_refused_bytes(size_t *size,
                                                                   svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_ZSTD);
    zstd_section(&b)->decoded_length = 1ull << 40;
    return close_base(&b, size);
}

static uint8_t *zstd_decoded_length_other_than_the_frame_is_a_codec_error_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_ZSTD);
    zstd_section(&b)->decoded_length += 1;
    return close_base(&b, size);
}

/* A hand-written zstd frame with no content size in its header and a
 * single 8-byte RLE block, in a section that claims 8 GiB of decoded data:
 * below the default 16 GiB limit, and nothing in the frame header
 * contradicts it. No zstd frame can expand more than 32768-fold (an RLE
 * block of 128 KiB takes 4 bytes), so the claim is refutable from the
 * stored length alone, before any allocation. */
static uint8_t *zstd_frame_without_content_size_cannot_claim_gigabytes_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_ZSTD);
    patch_section *s = zstd_section(&b);
    static const uint8_t frame[] = {
        0x28, 0xB5, 0x2F, 0xFD, /* magic */
        0x00,                   /* frame header: no content size, not single segment */
        0x50,                   /* window descriptor: 1 MiB */
        0x43, 0x00, 0x00,       /* last block, RLE, 8 bytes */
        0x00                    /* the byte repeated */
    };
    patch_resize(s, sizeof frame);
    memcpy(s->bytes, frame, sizeof frame);
    s->decoded_length = 8ull << 30;
    return close_base(&b, size);
}

static uint8_t *zstd_garbage_is_a_codec_error_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_ZSTD);
    patch_section *s = zstd_section(&b);
    uint64_t seed = 7;
    for (size_t i = 4; i < s->length; i++) s->bytes[i] = (uint8_t)test_rand(&seed);
    return close_base(&b, size);
}

static uint8_t *section_checksum_mismatch_is_detected_bytes(size_t *size,
                                                            svdag_read_limits *limits) {
    (void)limits;
    uint8_t *d = make_base(BASE_RGB, size);
    uint8_t *e = patch_entry(d, 3);
    d[patch_get64(e + PATCH_DIR_OFFSET) + 20] ^= 0x04;
    return d;
}

static uint8_t *unknown_required_section_is_refused_bytes(size_t *size,
                                                          svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    static const uint8_t payload[40] = {1, 2, 3};
    patch_insert(&b.f, b.f.count, 0x8001, 1, 0, payload, sizeof payload);
    return close_base(&b, size);
}

static uint8_t *unknown_optional_section_is_skipped_bytes(size_t *size,
                                                          svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    static const uint8_t payload[40] = {1, 2, 3};
    patch_insert(&b.f, b.f.count, 0x8001, 0, 0, payload, sizeof payload);
    return close_base(&b, size);
}

static uint8_t *second_geometry_info_is_malformed_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    int gi = patch_find(&b.f, PATCH_GEOMETRY_INFO, 0);
    patch_section copy = b.f.sections[gi];
    patch_insert(&b.f, (uint32_t)gi + 1, copy.type, copy.flags, copy.param, copy.bytes,
                 copy.length);
    return close_base(&b, size);
}

static uint8_t *part_table_before_geometry_info_is_out_of_order_bytes(size_t *size,
                                                                      svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_swap(&b.f, (uint32_t)patch_find(&b.f, PATCH_GEOMETRY_INFO, 0),
               (uint32_t)patch_find(&b.f, PATCH_PART_TABLE, 0));
    return close_base(&b, size);
}

static uint8_t *levels_out_of_order_are_malformed_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_swap(&b.f, (uint32_t)patch_find(&b.f, PATCH_GEOMETRY_LEVEL, 1),
               (uint32_t)patch_find(&b.f, PATCH_GEOMETRY_LEVEL, 2));
    return close_base(&b, size);
}

static uint8_t *missing_part_table_is_malformed_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_remove(&b.f, (uint32_t)patch_find(&b.f, PATCH_PART_TABLE, 0));
    return close_base(&b, size);
}

/* Byte `which` of the gaps (0: the first gap byte after the directory). */
static int poke_gap(uint8_t *d, size_t n, int between_sections) {
    uint32_t count = patch_get32(d + PATCH_HDR_SECTION_COUNT);
    uint64_t end = PATCH_HEADER_SIZE + (uint64_t)count * PATCH_ENTRY_SIZE;
    for (uint32_t i = 0; i < count; i++) {
        uint8_t *e = patch_entry(d, i);
        uint64_t offset = patch_get64(e + PATCH_DIR_OFFSET);
        if (offset > end && (i > 0) == between_sections && end < n) {
            d[end + (offset - end) / 2] = 0x20;
            return 1;
        }
        end = offset + patch_get64(e + PATCH_DIR_STORED_LENGTH);
    }
    return 0;
}
static uint8_t *non_zero_padding_before_the_first_section_is_malformed_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    uint8_t *d = make_base(BASE_RGB, size);
    if (!poke_gap(d, *size, 0)) fprintf(stderr, "base file has no gap after its directory\n");
    return d;
}
static uint8_t *non_zero_padding_between_sections_is_malformed_bytes(size_t *size,
                                                                    svdag_read_limits *limits) {
    (void)limits;
    uint8_t *d = make_base(BASE_RGB, size);
    if (!poke_gap(d, *size, 1)) fprintf(stderr, "base file has no gap between sections\n");
    return d;
}

/* -- metadata -- */

static patch_section *metadata(base *b) { return section(b, PATCH_METADATA, 0); }
/* Byte offset of entry i's key inside the metadata section. */
static size_t metadata_key(const patch_section *s, uint32_t i) {
    size_t pos = 8;
    for (uint32_t k = 0; k < i; k++)
        pos += 8 + patch_get32(s->bytes + pos) + patch_get32(s->bytes + pos + 4);
    return pos + 8;
}

static uint8_t *metadata_entry_count_of_2_31_is_refused_bytes(size_t *size,
                                                              svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_put32(metadata(&b)->bytes, 1u << 31);
    return close_base(&b, size);
}

static uint8_t *metadata_entry_count_of_2_31_does_not_fit_the_section_bytes(
    size_t *size, svdag_read_limits *limits) {
    limits->max_metadata_entries = UINT32_MAX;
    base b = open_base(BASE_RGB);
    patch_put32(metadata(&b)->bytes, 1u << 31);
    return close_base(&b, size);
}

static uint8_t *metadata_reserved_field_not_zero_is_refused_bytes(size_t *size,
                                                                  svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_put32(metadata(&b)->bytes + 4, 1);
    return close_base(&b, size);
}

static uint8_t *metadata_value_past_the_section_is_refused_bytes(size_t *size,
                                                                 svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *s = metadata(&b);
    patch_put32(s->bytes + metadata_key(s, 2) - 4, 1000000);
    return close_base(&b, size);
}

static uint8_t *metadata_trailing_bytes_are_refused_bytes(size_t *size,
                                                          svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *s = metadata(&b);
    patch_resize(s, s->length + 5);
    return close_base(&b, size);
}

static uint8_t *metadata_invalid_utf8_is_refused_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *s = metadata(&b);
    size_t key = metadata_key(s, 0);
    s->bytes[key + patch_get32(s->bytes + key - 8)] = 0xFF; /* first value byte */
    return close_base(&b, size);
}

/* "svdag.generator" -> "svdag\xC0\xAEgenerator": an overlong '.', the
 * classic way to smuggle a character past a filter. */
static uint8_t *metadata_overlong_utf8_is_refused_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *s = metadata(&b);
    size_t key = metadata_key(s, 0);
    uint32_t kl = patch_get32(s->bytes + key - 8);
    patch_resize(s, s->length + 1);
    memmove(s->bytes + key + 6, s->bytes + key + 5, s->length - key - 6);
    s->bytes[key + 5] = 0xC0;
    s->bytes[key + 6] = 0xAE;
    patch_put32(s->bytes + key - 8, kl + 1);
    return close_base(&b, size);
}

static uint8_t *metadata_key_with_nul_is_refused_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *s = metadata(&b);
    s->bytes[metadata_key(s, 1) + 2] = 0;
    return close_base(&b, size);
}

static uint8_t *metadata_keys_out_of_order_are_refused_bytes(size_t *size,
                                                             svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *s = metadata(&b);
    /* "svdag.units" -> "svdag.aaits", now below "svdag.generator". */
    memcpy(s->bytes + metadata_key(s, 1) + 6, "aa", 2);
    return close_base(&b, size);
}

static uint8_t *metadata_duplicate_keys_are_refused_bytes(size_t *size,
                                                          svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *s = metadata(&b);
    /* "svdag.units" (11 bytes) is followed by "svdag.voxel_size"; give the
     * latter's first 11 bytes with a key length of 11. */
    size_t second = metadata_key(s, 2);
    uint32_t kl = patch_get32(s->bytes + second - 8), vl = patch_get32(s->bytes + second - 4);
    memcpy(s->bytes + second, "svdag.units", 11);
    patch_put32(s->bytes + second - 8, 11);
    patch_put32(s->bytes + second - 4, vl + kl - 11);
    return close_base(&b, size);
}

/* -- geometry-info -- */

static uint8_t *geometry_field(base_kind kind, size_t at, uint32_t value, size_t *size) {
    base b = open_base(kind);
    patch_put32(section(&b, PATCH_GEOMETRY_INFO, 0)->bytes + at, value);
    return close_base(&b, size);
}

static uint8_t *depth_22_is_malformed_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_put32(section(&b, PATCH_GEOMETRY_INFO, 0)->bytes, 22);
    patch_put32(section(&b, PATCH_GEOMETRY_INFO, 0)->bytes + 4, 21);
    return close_base(&b, size);
}

static uint8_t *depth_above_the_limit_is_refused_bytes(size_t *size, svdag_read_limits *limits) {
    limits->max_depth = 6;
    return make_base(BASE_RGB, size);
}

static uint8_t *level_count_other_than_depth_minus_one_is_malformed_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    return geometry_field(BASE_RGB, 4, 6, size);
}

static uint8_t *counter_mode_3_is_malformed_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    return geometry_field(BASE_RGB, 8, 3, size);
}

static uint8_t *geometry_info_reserved_bytes_are_malformed_bytes(size_t *size,
                                                                 svdag_read_limits *limits) {
    (void)limits;
    return geometry_field(BASE_RGB, 60, 1, size);
}

static uint8_t *origin_overflowing_i32_is_malformed_bytes(size_t *size,
                                                          svdag_read_limits *limits) {
    (void)limits;
    return geometry_field(BASE_RGB, 36, INT32_MAX - 100, size);
}

static uint8_t *per_pointer_geometry_without_its_feature_bit_is_malformed_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    return geometry_field(BASE_RGB, 8, 1, size);
}

static uint8_t *voxel_total_other_than_the_parts_is_a_mismatch_bytes(size_t *size,
                                                                     svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    uint8_t *g = section(&b, PATCH_GEOMETRY_INFO, 0)->bytes;
    patch_put64(g + 16, patch_get64(g + 16) + 1);
    return close_base(&b, size);
}

static uint8_t *part_count_of_2_30_is_refused_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    return geometry_field(BASE_RGB, 44, 1u << 30, size);
}

static uint8_t *part_count_of_2_30_does_not_match_the_part_table_bytes(
    size_t *size, svdag_read_limits *limits) {
    limits->max_parts = UINT32_MAX;
    return geometry_field(BASE_RGB, 44, 1u << 30, size);
}

static uint8_t *part_count_zero_is_malformed_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    return geometry_field(BASE_RGB, 44, 0, size);
}

/* -- part table -- */

static uint8_t *part_field(base *b, uint32_t part) {
    return section(b, PATCH_PART_TABLE, 0)->bytes + 8 + 40 * (size_t)part;
}

static uint8_t *part_root_not_a_node_start_is_a_bad_pointer_bytes(size_t *size,
                                                                  svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_put32(part_field(&b, 0) + 4, 1);
    return close_base(&b, size);
}

static uint8_t *part_root_past_its_level_is_a_bad_pointer_bytes(size_t *size,
                                                                svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_put32(part_field(&b, 0) + 4, 0x7FFFFFFF);
    return close_base(&b, size);
}

static uint8_t *part_root_level_below_the_leaf_level_is_malformed_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_put32(part_field(&b, 0), b.level_count);
    return close_base(&b, size);
}

static uint8_t *empty_part_with_voxels_is_malformed_bytes(size_t *size,
                                                          svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_put32(part_field(&b, 0) + 4, 0xFFFFFFFFu);
    return close_base(&b, size);
}

static uint8_t *part_attribute_range_not_starting_at_0_is_malformed_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_put64(part_field(&b, 0) + 16, 1);
    return close_base(&b, size);
}

static uint8_t *part_attribute_ranges_not_contiguous_are_malformed_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_PARTS);
    uint8_t *p1 = part_field(&b, 1);
    patch_put64(p1 + 16, patch_get64(p1 + 16) + 1);
    return close_base(&b, size);
}

static uint8_t *part_attribute_count_other_than_its_root_is_a_mismatch_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_PARTS);
    /* Move one attribute from part 0 to part 1: totals, ranges and the
     * stream still agree, only the roots' counts contradict the table. */
    uint8_t *p0 = part_field(&b, 0), *p1 = part_field(&b, 1);
    patch_put64(p0 + 24, patch_get64(p0 + 24) - 1);
    patch_put64(p1 + 16, patch_get64(p1 + 16) - 1);
    patch_put64(p1 + 24, patch_get64(p1 + 24) + 1);
    return close_base(&b, size);
}

static uint8_t *part_flags_are_malformed_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_put32(part_field(&b, 0) + 32, 1);
    return close_base(&b, size);
}

static void clear_parts_bit(uint8_t *d, size_t n) {
    (void)n;
    d[PATCH_HDR_REQUIRED_FEATURES] &= (uint8_t)~(1u << 4);
}
static uint8_t *parts_feature_bit_missing_is_malformed_bytes(size_t *size,
                                                             svdag_read_limits *limits) {
    (void)limits;
    return raw_patched(BASE_PARTS, clear_parts_bit, FIX_HEADER, size);
}

/* -- geometry levels -- */

static uint8_t *level_item_count_of_2_40_is_malformed_bytes(size_t *size,
                                                            svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_put64(level(&b, 1)->bytes, 1ull << 40);
    return close_base(&b, size);
}

static uint8_t *level_overflow_count_of_2_60_is_malformed_bytes(size_t *size,
                                                                svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_put64(level(&b, 1)->bytes + 8, 1ull << 60);
    return close_base(&b, size);
}

static uint8_t *level_padding_not_zero_is_malformed_bytes(size_t *size,
                                                          svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    for (uint32_t l = 0; l + 1 < b.level_count; l++) {
        patch_section *s = level(&b, l);
        if (item_count(s) % 2) {
            set_word(s, item_count(s), 0x55);
            return close_base(&b, size);
        }
    }
    fprintf(stderr, "no node level with an odd word count: padding untested\n");
    return close_base(&b, size);
}

static uint8_t *leaf_level_with_overflow_entries_is_malformed_bytes(size_t *size,
                                                                    svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *s = level(&b, b.level_count - 1);
    patch_resize(s, s->length + 16);
    patch_put64(s->bytes + 8, 1);
    patch_put64(s->bytes + s->length - 8, 0xFFFFFFFFull);
    return close_base(&b, size);
}

static uint8_t *zero_child_mask_is_an_empty_node_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *s = level(&b, 2);
    uint64_t w = nth_node(&b, s, 1);
    set_word(s, w, word(s, w) & ~0xFFu);
    return close_base(&b, size);
}

/* The last node of a level gains a child: its pointer would be the word
 * after the level. */
static uint8_t *node_running_past_its_level_is_malformed_bytes(size_t *size,
                                                               svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    for (uint32_t l = 1; l + 1 < b.level_count; l++) {
        patch_section *s = level(&b, l);
        uint64_t last = 0;
        for (uint64_t w = 0; w < item_count(s); w += node_words(&b, word(s, w))) last = w;
        uint32_t h = word(s, last);
        if ((h & 0xFFu) == 0xFFu) continue;
        uint32_t missing = ~h & 0xFFu;
        set_word(s, last, h | (missing & (0u - missing)));
        return close_base(&b, size);
    }
    fprintf(stderr, "every last node is full: overrun untested\n");
    return close_base(&b, size);
}

static uint8_t *pointer_past_the_child_level_is_a_bad_pointer_bytes(size_t *size,
                                                                    svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    set_word(level(&b, 1), 1, 0xFFFFFFF0u);
    return close_base(&b, size);
}

static uint8_t *pointer_into_the_middle_of_a_node_is_a_bad_pointer_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    /* Word 1 of any node level is the first pointer of its first node. */
    set_word(level(&b, 1), 1, 1);
    return close_base(&b, size);
}

static uint8_t *pointer_to_a_node_start_of_a_deeper_level_is_a_bad_pointer_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    for (uint32_t l = 0; l + 3 < b.level_count; l++) {
        patch_section *child = level(&b, l + 1), *deeper = level(&b, l + 2);
        for (uint64_t w = 0; w < item_count(deeper); w += node_words(&b, word(deeper, w))) {
            if (w < item_count(child)) continue;
            set_word(level(&b, l), 1, (uint32_t)w);
            return close_base(&b, size);
        }
    }
    fprintf(stderr, "no level larger than its parent level: case untested\n");
    return close_base(&b, size);
}

static uint8_t *pointer_past_the_leaf_level_is_a_bad_pointer_bytes(size_t *size,
                                                                   svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *leaves = level(&b, b.level_count - 1);
    set_word(level(&b, b.level_count - 2), 1, (uint32_t)item_count(leaves));
    return close_base(&b, size);
}

static uint8_t *header_counter_bits_without_per_node_counters_are_malformed_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_LOD);
    patch_section *s = level(&b, 1);
    set_word(s, 0, word(s, 0) | 1u << 8);
    return close_base(&b, size);
}

static uint8_t *zero_leaf_mask_is_an_empty_node_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *s = level(&b, b.level_count - 1);
    patch_put64(s->bytes + 16 + 8 * (item_count(s) / 2), 0);
    return close_base(&b, size);
}

static uint8_t *wrong_node_counter_is_a_mismatch_bytes(size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *s = level(&b, 3);
    uint64_t w = nth_node(&b, s, 2);
    set_word(s, w, word(s, w) + (1u << 8));
    return close_base(&b, size);
}

/* Redirects a pointer to another node start with a different subtree: the
 * structure stays valid, only the counters can tell. */
static uint8_t *pointer_to_another_valid_node_is_caught_by_the_counters_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *parent = level(&b, 2), *child = level(&b, 3);
    uint32_t target = word(parent, 1);
    uint32_t count = word(child, target) >> 8;
    for (uint64_t w = 0; w < item_count(child); w += node_words(&b, word(child, w))) {
        if (word(child, w) >> 8 != count) {
            set_word(parent, 1, (uint32_t)w);
            return close_base(&b, size);
        }
    }
    fprintf(stderr, "level 3 nodes all have the same count: case untested\n");
    return close_base(&b, size);
}

static uint8_t *wrong_prefix_counter_is_a_mismatch_bytes(size_t *size,
                                                         svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_LOD);
    patch_section *s = level(&b, 2);
    uint64_t w = node_with_children(&b, s, 2);
    if (w == UINT64_MAX) fprintf(stderr, "no node with two children: case untested\n");
    else set_word(s, w + 4, word(s, w + 4) + 1); /* prefix of the second child */
    return close_base(&b, size);
}

static uint8_t *per_pointer_prefix_not_starting_at_0_is_refused_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_LOD);
    patch_section *s = level(&b, 1);
    uint32_t n = (uint32_t)__builtin_popcount(word(s, 0) & 0xFFu);
    set_word(s, 1 + n, 1);
    return close_base(&b, size);
}

static uint8_t *decreasing_per_pointer_prefixes_are_refused_bytes(size_t *size,
                                                                  svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_LOD);
    for (uint32_t l = 0; l + 1 < b.level_count; l++) {
        patch_section *s = level(&b, l);
        for (uint64_t w = 0; w < item_count(s); w += node_words(&b, word(s, w))) {
            uint32_t n = (uint32_t)__builtin_popcount(word(s, w) & 0xFFu);
            if (n < 3) continue;
            set_word(s, w + 1 + n + 1, 0xFFFFFFF0u); /* above the prefix after it */
            return close_base(&b, size);
        }
    }
    fprintf(stderr, "no node with three children: case untested\n");
    return close_base(&b, size);
}

static uint8_t *escape_without_overflow_entry_is_malformed_bytes(size_t *size,
                                                                 svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *s = level(&b, 1);
    set_word(s, 0, word(s, 0) | 0xFFFFFFu << 8);
    return close_base(&b, size);
}

/* Adds an overflow entry to a level that has none. */
static void add_overflow_entry(patch_section *s, uint64_t key, uint64_t value) {
    uint64_t count = patch_get64(s->bytes + 8);
    patch_resize(s, s->length + 16);
    patch_put64(s->bytes + 8, count + 1);
    patch_put64(s->bytes + s->length - 16, key);
    patch_put64(s->bytes + s->length - 8, value);
}

static uint8_t *overflow_entry_without_escape_is_malformed_bytes(size_t *size,
                                                                 svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    add_overflow_entry(level(&b, 1), 0, 0x1000000);
    return close_base(&b, size);
}

/* Overflow entry i of a node level. */
static uint8_t *overflow_entry(patch_section *s, uint64_t i) {
    uint64_t items = item_count(s);
    return s->bytes + 16 + ((4 * items + 7) & ~7ull) + 16 * i;
}

static uint8_t *overflow_table_unsorted_is_malformed_bytes(size_t *size,
                                                           svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_CUBE_POINTER);
    patch_section *s = level(&b, 0);
    uint8_t *e0 = overflow_entry(s, 0), *e1 = overflow_entry(s, 1), t[16];
    memcpy(t, e0, 16);
    memcpy(e0, e1, 16);
    memcpy(e1, t, 16);
    return close_base(&b, size);
}

static uint8_t *overflow_entry_past_its_level_is_malformed_bytes(size_t *size,
                                                                 svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_CUBE_NODE);
    patch_section *s = level(&b, 0);
    patch_put64(overflow_entry(s, 0), item_count(s));
    return close_base(&b, size);
}

static uint8_t *missing_prefix_overflow_entry_is_malformed_bytes(size_t *size,
                                                                 svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_CUBE_POINTER);
    patch_section *s = level(&b, 0);
    patch_put64(s->bytes + 8, patch_get64(s->bytes + 8) - 1);
    patch_resize(s, s->length - 16);
    return close_base(&b, size);
}

static uint8_t *overflow_value_small_enough_to_be_inline_is_malformed_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_CUBE_NODE);
    patch_put64(overflow_entry(level(&b, 0), 0) + 8, 5);
    return close_base(&b, size);
}

static uint8_t *wrong_overflow_value_is_a_mismatch_bytes(size_t *size,
                                                         svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_CUBE_NODE);
    uint8_t *e = overflow_entry(level(&b, 1), 0);
    patch_put64(e + 8, patch_get64(e + 8) + 1);
    return close_base(&b, size);
}

/* -- attribute streams -- */

static uint8_t *raw_stream_element_count_other_than_the_attributes_is_malformed_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *s = section(&b, PATCH_ATTRIBUTE_RAW, 0);
    uint64_t count = patch_get64(s->bytes + 16);
    uint32_t element = patch_get32(s->bytes); /* u8 channels */
    patch_put64(s->bytes + 16, count - 1);
    patch_resize(s, s->length - element);
    return close_base(&b, size);
}

static uint8_t *raw_stream_with_zero_channels_is_malformed_bytes(size_t *size,
                                                                 svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_put32(section(&b, PATCH_ATTRIBUTE_RAW, 0)->bytes, 0);
    return close_base(&b, size);
}

static uint8_t *raw_stream_longer_than_its_elements_is_malformed_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    patch_section *s = section(&b, PATCH_ATTRIBUTE_RAW, 0);
    patch_resize(s, s->length + 3);
    return close_base(&b, size);
}

static uint8_t *attribute_stream_without_counters_is_malformed_bytes(size_t *size,
                                                                     svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_PLAIN);
    uint8_t stream[32] = {0};
    patch_put32(stream, 1);
    patch_insert(&b.f, b.f.count, PATCH_ATTRIBUTE_RAW, 0, 0, stream, sizeof stream);
    return close_base(&b, size);
}

static uint8_t *attribute_stream_params_out_of_sequence_are_malformed_bytes(
    size_t *size, svdag_read_limits *limits) {
    (void)limits;
    base b = open_base(BASE_RGB);
    section(&b, PATCH_ATTRIBUTE_RAW, 0)->param = 1;
    return close_base(&b, size);
}

/* ---- running the cases -------------------------------------------------- */

typedef struct malicious_case {
    const char *name;
    uint8_t *(*make)(size_t *size, svdag_read_limits *limits);
    svdag_result result;
    const char *rule;
} malicious_case;

#define CASE_ENTRY(name, result, rule) {#name, name##_bytes, result, rule},
static const malicious_case malicious_cases[] = {MALICIOUS_CASES(CASE_ENTRY)};
#define CASE_COUNT (sizeof malicious_cases / sizeof malicious_cases[0])

static void run_malicious(const malicious_case *c) {
    svdag_read_limits limits;
    memset(&limits, 0, sizeof limits);
    size_t size = 0;
    uint8_t *d = c->make(&size, &limits);
    counting count;
    counting_init(&count);
    svdag_read_options o = counted_options(&count, &limits);
    svdag_reader *r = NULL;
    svdag_error e;
    memset(&e, 0, sizeof e);
    svdag_result res = svdag_reader_open_memory(d, size, &o, &r, &e);
    if (res != c->result || (c->result != SVDAG_OK && strcmp(e.rule, c->rule) != 0)) {
        fprintf(stderr, "%s: got %s [%s] \"%s\", expected %s [%s]\n", c->name,
                svdag_result_string(res), res ? e.rule : "", res ? e.message : "",
                svdag_result_string(c->result), c->rule);
        test_failures++;
    }
    CHECK((res == SVDAG_OK) == (r != NULL));
    if (r) CHECK_RESULT(svdag_reader_validate(r, NULL), SVDAG_OK);
    svdag_reader_close(r);
    CHECK(check_memory(&count, size, c->name));
    free(d);
}

#define CASE_FUNCTION(name, result, rule) \
    static void name(void) { run_malicious(&malicious_cases[name##_index]); }
#define CASE_INDEX(name, result, rule) name##_index,
enum { MALICIOUS_CASES(CASE_INDEX) malicious_case_count_ };
MALICIOUS_CASES(CASE_FUNCTION)

/* ---- streaming ----------------------------------------------------------- */

/* Feeds the bytes in pieces; a stream that ends before the reader is
 * complete counts as truncated, which is what a caller at end of input
 * concludes (the streaming API has no "end of input" call). */
static svdag_result stream_in_pieces(const uint8_t *d, size_t size, const svdag_read_options *o,
                                     uint64_t seed, svdag_error *e, svdag_reader **out) {
    svdag_reader *r = NULL;
    svdag_result res = svdag_reader_open_prefix(o, &r);
    if (res) return res;
    static const size_t scales[] = {1, 7, 64, 500, 5000, SIZE_MAX};
    size_t at = 0;
    while (at < size && !res) {
        size_t scale = scales[test_rand(&seed) % (sizeof scales / sizeof scales[0])];
        size_t piece = scale == SIZE_MAX ? size - at : 1 + (size_t)(test_rand(&seed) % scale);
        if (piece > size - at) piece = size - at;
        if (test_rand(&seed) % 16 == 0) res = svdag_reader_append(r, d + at, 0, e);
        if (!res) res = svdag_reader_append(r, d + at, piece, e);
        at += piece;
    }
    if (!res && !svdag_reader_is_complete(r)) {
        res = SVDAG_ERR_TRUNCATED;
        snprintf(e->rule, sizeof e->rule, "CONT-007");
    }
    if (res || !out) {
        svdag_reader_close(r);
        r = NULL;
    }
    if (out) *out = r;
    return res;
}

/* Where the streaming reader legitimately answers otherwise, and why. */
typedef struct stream_exception {
    const char *name;
    svdag_result result;
    const char *rule;
} stream_exception;

static const stream_exception stream_exceptions[] = {
    /* A complete reader sees more bytes than file_size before anything
     * else; a streaming reader never receives more than file_size + 1, and
     * the directory already points past the declared end. */
    {"file_size_smaller_than_the_data_is_malformed", SVDAG_ERR_OUT_OF_BOUNDS, "CONT-004"},
    /* A complete reader sees the data end before the declared size; a
     * streaming reader cannot, but sees at the directory that the
     * declared size leaves bytes after the last section. */
    {"file_size_of_a_terabyte_is_truncated", SVDAG_ERR_MALFORMED, "CONT-008"},
};

static void streaming_prefix_reader_rejects_the_same_files(void) {
    for (size_t i = 0; i < CASE_COUNT; i++) {
        malicious_case expected = malicious_cases[i];
        const malicious_case *c = &expected;
        for (size_t x = 0; x < sizeof stream_exceptions / sizeof stream_exceptions[0]; x++) {
            if (strcmp(stream_exceptions[x].name, c->name) != 0) continue;
            expected.result = stream_exceptions[x].result;
            expected.rule = stream_exceptions[x].rule;
        }
        svdag_read_limits limits;
        memset(&limits, 0, sizeof limits);
        size_t size = 0;
        uint8_t *d = c->make(&size, &limits);
        for (uint64_t seed = 1; seed <= 4; seed++) {
            counting count;
            counting_init(&count);
            svdag_read_options o = counted_options(&count, &limits);
            svdag_error e;
            memset(&e, 0, sizeof e);
            svdag_reader *r = NULL;
            svdag_result res = stream_in_pieces(d, size, &o, seed * 7919 + i, &e, &r);
            if (res != c->result) {
                fprintf(stderr, "%s (stream, seed %llu): got %s [%s] \"%s\", expected %s [%s]\n",
                        c->name, (unsigned long long)seed, svdag_result_string(res), e.rule,
                        e.message, svdag_result_string(c->result), c->rule);
                test_failures++;
            } else if (res && strcmp(e.rule, c->rule) != 0) {
                /* Same class, other rule: the order of checks differs. */
                printf("note: %s (stream) reports [%s] where open_memory reports [%s]\n",
                       c->name, e.rule, c->rule);
            }
            if (r) CHECK_RESULT(svdag_reader_validate(r, NULL), SVDAG_OK);
            svdag_reader_close(r);
            char what[160];
            snprintf(what, sizeof what, "%s (stream)", c->name);
            CHECK(check_memory(&count, size, what));
        }
        free(d);
    }
}

/* A reader that failed stays failed: more data must not revive it or make
 * it touch state the failure left half-built. */
static void appending_after_an_error_keeps_failing(void) {
    for (size_t i = 0; i < CASE_COUNT; i++) {
        const malicious_case *c = &malicious_cases[i];
        if (c->result == SVDAG_OK) continue;
        svdag_read_limits limits;
        memset(&limits, 0, sizeof limits);
        size_t size = 0;
        uint8_t *d = c->make(&size, &limits);
        counting count;
        counting_init(&count);
        svdag_read_options o = counted_options(&count, &limits);
        svdag_reader *r = NULL;
        CHECK_RESULT(svdag_reader_open_prefix(&o, &r), SVDAG_OK);
        svdag_error e;
        svdag_result first = SVDAG_OK;
        size_t at = 0;
        while (at < size && !first) {
            size_t piece = size - at < 97 ? size - at : 97;
            first = svdag_reader_append(r, d + at, piece, &e);
            at += piece;
        }
        if (first) {
            /* Feed the rest, then the whole file again. */
            svdag_result again = svdag_reader_append(r, d + at, size - at, &e);
            if (again == SVDAG_OK) again = svdag_reader_append(r, d, size, &e);
            if (again == SVDAG_OK) {
                fprintf(stderr, "%s: append after %s succeeded\n", c->name,
                        svdag_result_string(first));
                test_failures++;
            }
            CHECK(!svdag_reader_is_complete(r));
        }
        svdag_reader_close(r);
        CHECK(check_memory(&count, 2 * size, c->name));
        free(d);
    }
}

/* ---- whole-file properties ---------------------------------------------- */

static const base_kind truncation_bases[] = {BASE_RGB, BASE_ZSTD, BASE_LOD, BASE_PARTS,
                                             BASE_PLAIN};
static const char *const base_names[] = {"rgb",   "zstd",  "lod",       "parts",
                                         "plain", "small", "cube-node", "cube-pointer",
                                         "coded"};

static void base_files_open_and_validate(void) {
    for (int k = BASE_RGB; k <= BASE_CODED; k++) {
        size_t size = 0;
        uint8_t *d = make_base((base_kind)k, &size);
        CHECK(d != NULL);
        if (!d) continue;
        counting count;
        counting_init(&count);
        svdag_read_options o = counted_options(&count, NULL);
        svdag_reader *r = NULL;
        svdag_error e;
        svdag_result res = svdag_reader_open_memory(d, size, &o, &r, &e);
        if (res)
            fprintf(stderr, "base %s: %s [%s] %s\n", base_names[k], svdag_result_string(res),
                    e.rule, e.message);
        CHECK_RESULT(res, SVDAG_OK);
        if (r) CHECK_RESULT(svdag_reader_validate(r, NULL), SVDAG_OK);
        svdag_reader_close(r);
        CHECK(check_memory(&count, size, base_names[k]));
        /* The model round trip is exact, so patched files differ from
         * their base only where a test changed them. */
        base b = open_base((base_kind)k);
        size_t again_size = 0;
        uint8_t *again = close_base(&b, &again_size);
        CHECK(again_size == size && memcmp(again, d, size) == 0);
        printf("base %-12s %6zu bytes\n", base_names[k], size);
        free(again);
        free(d);
    }
}

/* Counts that only fit an overflow table resolve through it. */
static void solid_cube_with_overflow_counters_answers_queries(void) {
    for (int pointer = 0; pointer < 2; pointer++) {
        size_t size = 0;
        uint8_t *d = patch_solid_cube(12, pointer, &size);
        svdag_reader *r = NULL;
        svdag_error e;
        svdag_result res = svdag_reader_open_memory(d, size, NULL, &r, &e);
        if (res) fprintf(stderr, "cube: %s [%s] %s\n", svdag_result_string(res), e.rule, e.message);
        CHECK_RESULT(res, SVDAG_OK);
        uint64_t seed = 3;
        for (int i = 0; r && i < 200; i++) {
            uint32_t x = (uint32_t)(test_rand(&seed) % 4096), y = (uint32_t)(test_rand(&seed) % 4096),
                     z = (uint32_t)(test_rand(&seed) % 4096);
            uint64_t index = 0;
            CHECK_RESULT(svdag_reader_attribute_index(r, 0, x, y, z, &index), SVDAG_OK);
            CHECK_EQ_U64(index, svdag_morton_encode(x, y, z));
        }
        svdag_level_info li;
        if (r && svdag_reader_level(r, 0, &li) == SVDAG_OK)
            CHECK_EQ_U64(li.overflow_count, pointer ? 7 : 1);
        svdag_reader_close(r);
        free(d);
    }
}

static void every_truncation_is_rejected(void) {
    for (size_t k = 0; k < sizeof truncation_bases / sizeof truncation_bases[0]; k++) {
        size_t size = 0;
        uint8_t *d = make_base(truncation_bases[k], &size);
        size_t wrong = 0;
        for (size_t n = 0; n < size; n++) {
            /* A private copy of exactly n bytes lets ASan see a read past
             * the prefix. */
            uint8_t *prefix = malloc(n ? n : 1);
            memcpy(prefix, d, n);
            counting count;
            counting_init(&count);
            svdag_read_options o = counted_options(&count, NULL);
            svdag_reader *r = NULL;
            svdag_error e;
            svdag_result res = svdag_reader_open_memory(prefix, n, &o, &r, &e);
            if (res != SVDAG_ERR_TRUNCATED || r) {
                if (wrong++ < 5)
                    fprintf(stderr, "%s: prefix of %zu bytes gave %s [%s]\n",
                            base_names[truncation_bases[k]], n, svdag_result_string(res), e.rule);
            }
            svdag_reader_close(r);
            if (!check_memory(&count, n, "truncation")) wrong++;
            free(prefix);
        }
        CHECK_EQ_U64(wrong, 0);
        free(d);
    }
}

typedef struct first_voxel {
    uint32_t xyz[3];
    int found;
} first_voxel;

static int take_first_voxel(void *user, const uint32_t *xyz, const uint64_t *index, size_t count) {
    (void)index;
    first_voxel *f = user;
    if (count) {
        memcpy(f->xyz, xyz, sizeof f->xyz);
        f->found = 1;
    }
    return 1;
}

/* Byte by byte, the streaming reader never claims completeness early, its
 * available levels only grow, and at every level it has, it finds the
 * same node around a known voxel as the complete reader [STRM-001]. */
static void streamed_prefixes_are_incomplete_until_the_last_byte(void) {
    for (size_t k = 0; k < sizeof truncation_bases / sizeof truncation_bases[0]; k++) {
        size_t size = 0;
        uint8_t *d = make_base(truncation_bases[k], &size);
        svdag_reader *whole = NULL;
        CHECK_RESULT(svdag_reader_open_memory(d, size, NULL, &whole, NULL), SVDAG_OK);
        first_voxel v = {{0, 0, 0}, 0};
        svdag_part_info part;
        memset(&part, 0, sizeof part);
        if (whole) {
            CHECK_RESULT(svdag_reader_foreach_voxel(whole, 0, take_first_voxel, &v), SVDAG_OK);
            CHECK_RESULT(svdag_reader_part(whole, 0, &part), SVDAG_OK);
        }
        CHECK(v.found);
        counting count;
        counting_init(&count);
        svdag_read_options o = counted_options(&count, NULL);
        svdag_reader *r = NULL;
        CHECK_RESULT(svdag_reader_open_prefix(&o, &r), SVDAG_OK);
        uint32_t levels = 0;
        size_t early = 0, errors = 0, shrinks = 0, query_failures = 0;
        for (size_t n = 0; r && n < size; n++) {
            svdag_error e;
            if (svdag_reader_append(r, d + n, 1, &e) != SVDAG_OK) {
                if (errors++ == 0) fprintf(stderr, "byte %zu: %s [%s]\n", n, e.message, e.rule);
                break;
            }
            if (n + 1 < size && svdag_reader_is_complete(r)) early++;
            uint32_t now = svdag_reader_available_levels(r);
            if (now < levels) shrinks++;
            if (now > levels && whole && now > part.root_level) {
                uint32_t at = now - 1 - part.root_level;
                svdag_node_ref got, want;
                memset(&got, 0, sizeof got);
                memset(&want, 0, sizeof want);
                svdag_result gr = svdag_reader_node_at(r, 0, v.xyz[0], v.xyz[1], v.xyz[2], at, &got);
                svdag_result wr =
                    svdag_reader_node_at(whole, 0, v.xyz[0], v.xyz[1], v.xyz[2], at, &want);
                if (gr != SVDAG_OK || wr != SVDAG_OK || got.offset != want.offset ||
                    got.child_mask != want.child_mask || got.file_level != want.file_level) {
                    if (query_failures++ == 0)
                        fprintf(stderr, "%s: node_at level %u with %u levels: %s / %s\n",
                                base_names[truncation_bases[k]], at, now,
                                svdag_result_string(gr), svdag_result_string(wr));
                }
            }
            levels = now;
        }
        CHECK_EQ_U64(early, 0);
        CHECK_EQ_U64(errors, 0);
        CHECK_EQ_U64(shrinks, 0);
        CHECK_EQ_U64(query_failures, 0);
        CHECK(svdag_reader_is_complete(r));
        CHECK_RESULT(svdag_reader_validate(r, NULL), SVDAG_OK);
        svdag_reader_close(r);
        svdag_reader_close(whole);
        CHECK(check_memory(&count, size, "byte-wise stream"));
        free(d);
    }
}

static void corruption_pass(base_kind kind, const uint8_t *masks, size_t mask_count) {
    size_t size = 0;
    uint8_t *d = make_base(kind, &size);
    size_t histogram[SVDAG_RESULT_COUNT_] = {0};
    size_t undetected = 0, memory = 0;
    for (size_t i = 0; i < size; i++) {
        for (size_t m = 0; m < mask_count; m++) {
            d[i] ^= masks[m];
            counting count;
            counting_init(&count);
            svdag_read_options o = counted_options(&count, NULL);
            svdag_reader *r = NULL;
            svdag_error e;
            svdag_result res = svdag_reader_open_memory(d, size, &o, &r, &e);
            if ((unsigned)res < SVDAG_RESULT_COUNT_) histogram[res]++;
            if (res == SVDAG_OK && undetected++ < 5)
                fprintf(stderr, "%s: byte %zu ^ 0x%02x opens\n", base_names[kind], i, masks[m]);
            svdag_reader_close(r);
            if (!check_memory(&count, size, "corruption")) memory++;
            d[i] ^= masks[m];
        }
    }
    printf("%s (%zu bytes, %zu masks):", base_names[kind], size, mask_count);
    for (int res = 0; res < SVDAG_RESULT_COUNT_; res++)
        if (histogram[res]) printf(" %s=%zu", svdag_result_string((svdag_result)res), histogram[res]);
    printf("\n");
    CHECK_EQ_U64(undetected, 0);
    CHECK_EQ_U64(memory, 0);
    free(d);
}

static void every_single_byte_corruption_is_detected(void) {
    static const uint8_t two[] = {0x01, 0x80};
    static const uint8_t all[] = {0x01, 0x02, 0x04, 0x08, 0x10, 0x20, 0x40, 0x80};
    corruption_pass(BASE_RGB, two, 2);
    corruption_pass(BASE_ZSTD, two, 2);
    corruption_pass(BASE_LOD, two, 2);
    corruption_pass(BASE_SMALL, all, 8);
}

/* ufbx-style: the N-th allocation fails, for every N the open makes. */
static void every_allocation_failure_is_reported_cleanly(void) {
    static const base_kind kinds[] = {BASE_RGB, BASE_ZSTD, BASE_CUBE_POINTER, BASE_CODED};
    for (size_t k = 0; k < sizeof kinds / sizeof kinds[0]; k++) {
        size_t size = 0;
        uint8_t *d = make_base(kinds[k], &size);
        for (int streaming = 0; streaming < 2; streaming++) {
            size_t bad = 0;
            for (size_t n = 0;; n++) {
                counting count;
                counting_init(&count);
                count.fail_at = n;
                svdag_read_options o = counted_options(&count, NULL);
                svdag_reader *r = NULL;
                svdag_error e;
                memset(&e, 0, sizeof e);
                svdag_result res = streaming ? stream_in_pieces(d, size, &o, n + 1, &e, &r)
                                             : svdag_reader_open_memory(d, size, &o, &r, &e);
                int failed_alloc = count.allocations > n;
                svdag_reader_close(r);
                if (failed_alloc && res != SVDAG_ERR_OUT_OF_MEMORY) {
                    if (bad++ < 3)
                        fprintf(stderr, "%s%s: allocation %zu failed, open gave %s\n",
                                base_names[kinds[k]], streaming ? " (stream)" : "", n,
                                svdag_result_string(res));
                }
                if (!check_memory(&count, size, "allocation failure")) bad++;
                if (!failed_alloc) {
                    CHECK_RESULT(res, SVDAG_OK);
                    break;
                }
            }
            CHECK_EQ_U64(bad, 0);
        }
        free(d);
    }
}

/* The committed fuzz seeds must stay valid files, or the fuzzer starts
 * from nothing after a format change. */
static void fuzz_seed_corpus_files_open(void) {
    const char *dir_path = SVDAG_SOURCE_DIR "/fuzz/corpus/fuzz_reader";
    DIR *dir = opendir(dir_path);
    if (!dir) {
        printf("SKIP: no seed corpus at %s\n", dir_path);
        return;
    }
    size_t seen = 0;
    struct dirent *ent;
    while ((ent = readdir(dir))) {
        if (ent->d_name[0] == '.') continue;
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", dir_path, ent->d_name);
        svdag_reader *r = NULL;
        svdag_error e;
        svdag_result res = svdag_reader_open_file(path, NULL, &r, &e);
        if (res) fprintf(stderr, "%s: %s [%s] %s\n", path, svdag_result_string(res), e.rule, e.message);
        CHECK_RESULT(res, SVDAG_OK);
        svdag_reader_close(r);
        seen++;
    }
    closedir(dir);
    CHECK(seen > 0);
}

#define CASE_TEST(name, result, rule) {#name, name},
static const test_case tests[] = {
    {"base_files_open_and_validate", base_files_open_and_validate},
    {"solid_cube_with_overflow_counters_answers_queries",
     solid_cube_with_overflow_counters_answers_queries},
    {"every_truncation_is_rejected", every_truncation_is_rejected},
    {"streamed_prefixes_are_incomplete_until_the_last_byte",
     streamed_prefixes_are_incomplete_until_the_last_byte},
    {"every_single_byte_corruption_is_detected", every_single_byte_corruption_is_detected},
    {"every_allocation_failure_is_reported_cleanly", every_allocation_failure_is_reported_cleanly},
    {"streaming_prefix_reader_rejects_the_same_files",
     streaming_prefix_reader_rejects_the_same_files},
    {"appending_after_an_error_keeps_failing", appending_after_an_error_keeps_failing},
    {"fuzz_seed_corpus_files_open", fuzz_seed_corpus_files_open},
    MALICIOUS_CASES(CASE_TEST)};

int main(int argc, char **argv) {
    return test_main(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
