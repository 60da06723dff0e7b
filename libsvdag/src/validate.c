/* Structural validation of the geometry sections (spec 6-9): everything a
 * query later relies on is proven here once, so queries can walk the DAG
 * without bounds checks. Deduplication [GEOM-025] and reachability
 * [GEOM-026] are not required: a file with repeated or unreachable nodes
 * is valid, only larger. */
#include "reader_internal.h"

static uint64_t section_at(const reader_section *s, uint64_t local) {
    /* Absolute offsets are exact for uncompressed sections; for compressed
     * ones the section start is the best location we can give. */
    return s->info.codec == SVDAG_CODEC_NONE ? s->info.offset + local : s->info.offset;
}

static size_t node_word_count(uint32_t header, svdag_counter_mode mode) {
    size_t n = svdag_popcount32(header & 0xFFu);
    return mode == SVDAG_COUNTERS_PER_POINTER ? 1 + 2 * n : 1 + n;
}

svdag_result svdag_check_geometry_info(svdag_reader *r, const reader_section *s, svdag_error *e) {
    const uint8_t *g = s->data;
    if (s->info.decoded_length != SVDAG_GEOMETRY_INFO_SIZE)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "GEOM-001", s->info.offset,
                          "geometry-info has %llu bytes, expected 64",
                          (unsigned long long)s->info.decoded_length);
    uint32_t depth = svdag_load32(g + SVDAG_GI_DEPTH);
    uint32_t levels = svdag_load32(g + SVDAG_GI_LEVEL_COUNT);
    if (depth < SVDAG_MIN_DEPTH || depth > SVDAG_MAX_DEPTH || levels != depth - 1)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "GEOM-001", section_at(s, SVDAG_GI_DEPTH),
                          "depth %u / level count %u invalid", depth, levels);
    if (depth > r->limits.max_depth)
        return svdag_fail(e, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001", section_at(s, SVDAG_GI_DEPTH),
                          "depth %u exceeds the limit %u", depth, r->limits.max_depth);
    uint32_t counters = svdag_load32(g + SVDAG_GI_COUNTER_MODE);
    uint32_t attributes = svdag_load32(g + SVDAG_GI_ATTRIBUTE_MODE);
    if (counters > SVDAG_COUNTERS_NONE || attributes > SVDAG_ATTRIBUTES_LOD ||
        (counters == SVDAG_COUNTERS_NONE && attributes != SVDAG_ATTRIBUTES_LEAF))
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "GEOM-002", section_at(s, SVDAG_GI_COUNTER_MODE),
                          "counter mode %u / attribute mode %u invalid", counters, attributes);
    /* The feature bits must announce what the geometry uses [CONT-030]. */
    bool pp = counters == SVDAG_COUNTERS_PER_POINTER, lod = attributes == SVDAG_ATTRIBUTES_LOD;
    if (pp != !!(r->required_features & SVDAG_FEATURE_PER_POINTER_COUNTERS) ||
        lod != !!(r->required_features & SVDAG_FEATURE_LOD_ATTRIBUTES))
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "CONT-030", SVDAG_HDR_REQUIRED_FEATURES,
                          "required feature bits disagree with the geometry modes");
    for (uint32_t i = SVDAG_GI_RESERVED; i < SVDAG_GEOMETRY_INFO_SIZE; i++)
        if (g[i])
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "GEOM-003", section_at(s, i),
                              "reserved byte is not zero");
    for (int a = 0; a < 3; a++) {
        int32_t o = (int32_t)svdag_load32(g + SVDAG_GI_ORIGIN + 4 * a);
        if ((int64_t)o + ((int64_t)1 << depth) - 1 > INT32_MAX)
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "GEOM-005",
                              section_at(s, SVDAG_GI_ORIGIN + 4u * (uint32_t)a),
                              "origin + grid size overflows 32 bits");
        r->origin[a] = o;
    }
    uint32_t parts = svdag_load32(g + SVDAG_GI_PART_COUNT);
    if (parts == 0)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "PART-001", section_at(s, SVDAG_GI_PART_COUNT),
                          "part count is zero");
    if (parts > r->limits.max_parts)
        return svdag_fail(e, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001",
                          section_at(s, SVDAG_GI_PART_COUNT), "%u parts exceed the limit %u", parts,
                          r->limits.max_parts);
    /* [GEOM-001] one level section per level (the directory has ordered
     * them); [OCC-001] coded geometry has one section per tree level
     * instead. */
    uint32_t level_sections = 0, coded_sections = 0;
    for (uint32_t i = 0; i < r->section_count; i++) {
        level_sections += r->sections[i].info.type == SVDAG_SECTION_GEOMETRY_LEVEL;
        coded_sections += r->sections[i].info.type == SVDAG_SECTION_GEOMETRY_CODED;
    }
    if (coded_sections && coded_sections != depth)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "OCC-001", s->info.offset,
                          "%u coded geometry sections for depth %u", coded_sections, depth);
    if (!coded_sections && level_sections != levels)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "GEOM-001", s->info.offset,
                          "%u geometry-level sections for %u levels", level_sections, levels);
    if (counters == SVDAG_COUNTERS_NONE && r->stream_count)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "RAW-003", s->info.offset,
                          "attribute streams in a file without counters");
    r->levels = svdag_calloc(&r->allocator, levels, sizeof *r->levels);
    if (!r->levels) return SVDAG_ERR_OUT_OF_MEMORY;
    r->depth = depth;
    r->level_count = levels;
    r->counters = (svdag_counter_mode)counters;
    r->attribute_mode = (svdag_attribute_mode)attributes;
    r->voxel_count = svdag_load64(g + SVDAG_GI_VOXEL_COUNT);
    r->attribute_count = svdag_load64(g + SVDAG_GI_ATTRIBUTE_COUNT);
    r->part_count = parts;
    r->have_geometry = 1;
    return SVDAG_OK;
}

/* The entries of a part table, or the first broken one. Nothing reads a
 * table that failed: a validation then reports what needs it as not
 * checked (spec 12.3), where entries after the broken one, never read,
 * gave a follow-on error per part [PART-004]. */
static svdag_result read_part_entries(svdag_reader *r, const reader_section *s, reader_part *parts,
                                      bool *out_multi, svdag_error *e) {
    const uint8_t *t = s->data;
    uint64_t next_base = 0;
    bool multi = r->part_count > 1;
    for (uint32_t p = 0; p < r->part_count; p++) {
        uint64_t local = SVDAG_PART_TABLE_HEADER_SIZE + (uint64_t)p * SVDAG_PART_ENTRY_SIZE;
        const uint8_t *q = t + local;
        svdag_part_info *pi = &parts[p].info;
        pi->root_level = svdag_load32(q + SVDAG_PART_ROOT_LEVEL);
        pi->root = svdag_load32(q + SVDAG_PART_ROOT);
        pi->voxel_count = svdag_load64(q + SVDAG_PART_VOXEL_COUNT);
        pi->attribute_base = svdag_load64(q + SVDAG_PART_ATTRIBUTE_BASE);
        pi->attribute_count = svdag_load64(q + SVDAG_PART_ATTRIBUTE_COUNT);
        if (svdag_load32(q + SVDAG_PART_FLAGS) || svdag_load32(q + SVDAG_PART_FLAGS + 4))
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "PART-005", section_at(s, local + 32),
                              "part %u: flags or reserved not zero", p);
        if (pi->root_level > r->level_count - 1)
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "PART-006", section_at(s, local),
                              "part %u: root level %u beyond the leaf level", p, pi->root_level);
        pi->depth = r->depth - pi->root_level;
        multi |= pi->root_level != 0;
        if (pi->root == SVDAG_PART_EMPTY_ROOT && (pi->voxel_count || pi->attribute_count))
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "PART-006", section_at(s, local + 4),
                              "part %u: empty root but non-zero counts", p);
        if (pi->attribute_base != next_base ||
            __builtin_add_overflow(next_base, pi->attribute_count, &next_base))
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "PART-003", section_at(s, local + 16),
                              "part %u: attribute range not contiguous", p);
    }
    *out_multi = multi;
    return SVDAG_OK;
}

svdag_result svdag_check_part_table(svdag_reader *r, const reader_section *s, svdag_error *e) {
    const uint8_t *t = s->data;
    uint64_t expect =
        SVDAG_PART_TABLE_HEADER_SIZE + (uint64_t)r->part_count * SVDAG_PART_ENTRY_SIZE;
    if (s->info.decoded_length != expect || svdag_load32(t) != r->part_count ||
        svdag_load32(t + 4) != 0)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "PART-001", s->info.offset,
                          "part table does not match the %u parts of geometry-info", r->part_count);
    reader_part *parts = svdag_calloc(&r->allocator, r->part_count, sizeof *parts);
    if (!parts) return SVDAG_ERR_OUT_OF_MEMORY;
    bool multi = false;
    svdag_result res = read_part_entries(r, s, parts, &multi, e);
    if (res) {
        svdag_free(&r->allocator, parts, r->part_count * sizeof *parts);
        return res;
    }
    r->parts = parts;
    /* The table is sound; the feature bit compares it with the header
     * (spec 12.3: both usable), so the parts stay usable past it. */
    if (multi != !!(r->required_features & SVDAG_FEATURE_PARTS))
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "CONT-030", SVDAG_HDR_REQUIRED_FEATURES,
                          "the parts feature bit disagrees with the part table");
    return SVDAG_OK;
}

uint64_t svdag_overflow_lookup(const reader_level *lv, uint64_t word_offset) {
    uint64_t lo = 0, hi = lv->overflow_count;
    while (lo < hi) {
        uint64_t mid = lo + (hi - lo) / 2;
        uint64_t key = svdag_load64(lv->overflow + 16 * mid);
        if (key == word_offset) return svdag_load64(lv->overflow + 16 * mid + 8);
        if (key < word_offset)
            lo = mid + 1;
        else
            hi = mid;
    }
    return 0; /* unreachable on a validated level: [CNT-001] */
}

uint64_t svdag_subtree_count(const svdag_reader *r, uint32_t level, uint64_t offset) {
    const reader_level *lv = &r->levels[level];
    if (level + 1 == r->level_count)
        return svdag_leaf_attribute_count(level_leaf(lv, offset), r->attribute_mode);
    uint32_t counter = level_word(lv, offset) >> 8;
    return counter == SVDAG_NODE_COUNTER_ESCAPE ? svdag_overflow_lookup(lv, offset) : counter;
}

static bool bit_set(const uint64_t *bits, uint64_t i) { return (bits[i >> 6] >> (i & 63)) & 1; }

/* Checks the pointers of node level `level` against the node starts of the
 * level below it [GEOM-022]. */
static svdag_result check_pointers(svdag_reader *r, uint32_t level, const uint64_t *child_starts,
                                   svdag_error *e) {
    const reader_level *lv = &r->levels[level];
    const reader_level *child = &r->levels[level + 1];
    bool child_is_leaf = level + 2 == r->level_count;
    const reader_section *s = NULL;
    for (uint32_t i = 0; i < r->section_count; i++)
        if (r->sections[i].info.type == SVDAG_SECTION_GEOMETRY_LEVEL &&
            r->sections[i].info.param == level)
            s = &r->sections[i];
    for (uint64_t w = 0; w < lv->item_count;) {
        uint32_t h = level_word(lv, w);
        uint32_t n = svdag_popcount32(h & 0xFFu);
        for (uint32_t k = 0; k < n; k++) {
            uint32_t ptr = level_word(lv, w + 1 + k);
            if (ptr >= child->item_count || (!child_is_leaf && !bit_set(child_starts, ptr)))
                return svdag_fail(e, SVDAG_ERR_BAD_POINTER, "GEOM-022",
                                  section_at(s, SVDAG_LEVEL_HEADER_SIZE + 4 * (w + 1 + k)),
                                  "level %u word %llu: pointer %u is not a %s of level %u", level,
                                  (unsigned long long)(w + 1 + k), ptr,
                                  child_is_leaf ? "leaf" : "node start", level + 1);
        }
        w += node_word_count(h, r->counters);
    }
    return SVDAG_OK;
}

svdag_result svdag_check_level(svdag_reader *r, const reader_section *s, svdag_error *e) {
    uint32_t level = s->info.param;
    reader_level *lv = &r->levels[level];
    bool leaf = level + 1 == r->level_count;
    uint64_t len = s->info.decoded_length;
    if (len < SVDAG_LEVEL_HEADER_SIZE)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "GEOM-010", s->info.offset,
                          "level %u section too short", level);
    uint64_t items = svdag_load64(s->data), overflow = svdag_load64(s->data + 8);
    uint64_t room = len - SVDAG_LEVEL_HEADER_SIZE;
    uint64_t unit = leaf ? 8 : 4;
    /* Overflow-safe: compare counts against what the section can hold. */
    if (items > room / unit)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "GEOM-010", section_at(s, 0),
                          "level %u declares %llu items, more than its %llu bytes hold", level,
                          (unsigned long long)items, (unsigned long long)len);
    uint64_t payload = leaf ? 8 * items : (4 * items + 7) & ~7ull;
    if (payload > room || overflow > (room - payload) / SVDAG_OVERFLOW_ENTRY_SIZE ||
        payload + overflow * SVDAG_OVERFLOW_ENTRY_SIZE != room)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "GEOM-010", section_at(s, 8),
                          "level %u: %llu items and %llu overflow entries do not fill %llu bytes",
                          level, (unsigned long long)items, (unsigned long long)overflow,
                          (unsigned long long)len);
    const uint8_t *pl = s->data + SVDAG_LEVEL_HEADER_SIZE;
    for (uint64_t i = leaf ? payload : 4 * items; i < payload; i++)
        if (pl[i])
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "GEOM-010",
                              section_at(s, SVDAG_LEVEL_HEADER_SIZE + i),
                              "level %u: padding not zero", level);
    lv->payload = pl;
    lv->item_count = items;
    lv->overflow = pl + payload;
    lv->overflow_count = overflow;
    lv->bytes = len;
    uint64_t *starts = NULL;
    size_t starts_words = 0;
    if (leaf) {
        if (overflow)
            return svdag_fail(e, SVDAG_ERR_MALFORMED, "GEOM-011", section_at(s, 8),
                              "leaf level has overflow entries");
        for (uint64_t i = 0; i < items; i++)
            if (level_leaf(lv, i) == 0)
                return svdag_fail(e, SVDAG_ERR_EMPTY_NODE, "GEOM-024",
                                  section_at(s, SVDAG_LEVEL_HEADER_SIZE + 8 * i),
                                  "leaf %llu has an empty mask", (unsigned long long)i);
        lv->node_count = items;
    } else {
        starts_words = (size_t)((items + 63) / 64);
        starts = svdag_calloc(&r->allocator, starts_words ? starts_words : 1, 8);
        if (!starts) return SVDAG_ERR_OUT_OF_MEMORY;
        uint64_t ov = 0, nodes = 0;
        uint64_t escape = r->counters == SVDAG_COUNTERS_PER_POINTER ? SVDAG_POINTER_COUNTER_ESCAPE
                                                                    : SVDAG_NODE_COUNTER_ESCAPE;
        svdag_result res = SVDAG_OK;
        uint64_t prev_key = 0;
        for (uint64_t i = 0; i < overflow && !res; i++) {
            uint64_t key = svdag_load64(lv->overflow + 16 * i);
            uint64_t value = svdag_load64(lv->overflow + 16 * i + 8);
            uint64_t at = section_at(s, SVDAG_LEVEL_HEADER_SIZE + payload + 16 * i);
            if ((i > 0 && key <= prev_key) || key >= items)
                res = svdag_fail(e, SVDAG_ERR_MALFORMED, "CNT-001", at,
                                 "level %u: overflow entries unsorted or out of range", level);
            else if (value < escape)
                res = svdag_fail(e, SVDAG_ERR_MALFORMED, "CNT-002", at,
                                 "level %u: overflow value %llu is small enough to be inline",
                                 level, (unsigned long long)value);
            prev_key = key;
        }
        for (uint64_t w = 0; w < items && !res;) {
            uint64_t at = section_at(s, SVDAG_LEVEL_HEADER_SIZE + 4 * w);
            uint32_t h = level_word(lv, w);
            if ((h & 0xFFu) == 0) {
                res = svdag_fail(e, SVDAG_ERR_EMPTY_NODE, "GEOM-020", at,
                                 "level %u word %llu: node with an empty child mask", level,
                                 (unsigned long long)w);
                break;
            }
            if (r->counters != SVDAG_COUNTERS_PER_NODE && (h >> 8)) {
                res = svdag_fail(e, SVDAG_ERR_MALFORMED, "GEOM-023", at,
                                 "level %u word %llu: header bits 8-31 must be zero", level,
                                 (unsigned long long)w);
                break;
            }
            size_t nw = node_word_count(h, r->counters);
            if (nw > items - w) {
                res = svdag_fail(e, SVDAG_ERR_MALFORMED, "GEOM-021", at,
                                 "level %u word %llu: node runs past the end of the level", level,
                                 (unsigned long long)w);
                break;
            }
            starts[w >> 6] |= 1ull << (w & 63);
            nodes++;
            /* Escaped counter words must match the overflow entries one to
             * one, in order [CNT-001]. */
            uint32_t n = svdag_popcount32(h & 0xFFu);
            uint64_t first = r->counters == SVDAG_COUNTERS_PER_POINTER ? w + 1 + n : w;
            uint64_t last = r->counters == SVDAG_COUNTERS_PER_POINTER ? w + 2 * n : w;
            uint64_t previous_prefix = 0;
            for (uint64_t cw = first; r->counters != SVDAG_COUNTERS_NONE && cw <= last; cw++) {
                uint32_t word = level_word(lv, cw);
                bool escaped = r->counters == SVDAG_COUNTERS_PER_POINTER
                                   ? word == SVDAG_POINTER_COUNTER_ESCAPE
                                   : (word >> 8) == SVDAG_NODE_COUNTER_ESCAPE;
                bool has_entry = ov < overflow && svdag_load64(lv->overflow + 16 * ov) == cw;
                if (escaped != has_entry) {
                    res = svdag_fail(e, SVDAG_ERR_MALFORMED, "CNT-001",
                                     section_at(s, SVDAG_LEVEL_HEADER_SIZE + 4 * cw),
                                     "level %u word %llu: escaped counter without overflow "
                                     "entry or entry without escape",
                                     level, (unsigned long long)cw);
                    break;
                }
                uint64_t value = escaped ? svdag_load64(lv->overflow + 16 * ov + 8) : word;
                if (escaped) ov++;
                if (r->counters == SVDAG_COUNTERS_PER_POINTER &&
                    ((cw == first && value != 0) || value < previous_prefix)) {
                    res = svdag_fail(e, SVDAG_ERR_COUNTER_MISMATCH, "CNT-004",
                                     section_at(s, SVDAG_LEVEL_HEADER_SIZE + 4 * cw),
                                     "level %u word %llu: prefix counts must start at 0 and "
                                     "not decrease",
                                     level, (unsigned long long)cw);
                    break;
                }
                previous_prefix = value;
            }
            w += nw;
        }
        if (!res && ov != overflow)
            res = svdag_fail(e, SVDAG_ERR_MALFORMED, "CNT-001", section_at(s, 8),
                             "level %u: overflow entries that no counter refers to", level);
        if (res) {
            svdag_free(&r->allocator, starts, (starts_words ? starts_words : 1) * 8);
            return res;
        }
        lv->node_count = nodes;
    }
    svdag_result res = SVDAG_OK;
    /* A validation goes on past a broken level; the pointers into this one
     * are checked only when the level above passed. */
    if (level > 0 && r->levels_ready == level) res = check_pointers(r, level - 1, starts, e);
    /* Part roots on this level [PART-002]. */
    for (uint32_t p = 0; p < r->part_count && !res; p++) {
        const svdag_part_info *pi = &r->parts[p].info;
        if (pi->root_level != level || pi->root == SVDAG_PART_EMPTY_ROOT) continue;
        if (pi->root >= items || (!leaf && !bit_set(starts, pi->root)))
            res = svdag_fail(e, SVDAG_ERR_BAD_POINTER, "PART-002", UINT64_MAX,
                             "part %u: root %u is not a node of level %u", p, pi->root, level);
    }
    /* Kept: the counter check ranks nodes by their start bits. */
    if (starts) {
        lv->starts = starts;
        lv->starts_words = starts_words ? starts_words : 1;
    }
    if (!res && r->levels_ready == level) r->levels_ready = level + 1;
    return res;
}
