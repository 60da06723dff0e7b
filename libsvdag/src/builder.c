/* Builder API: collects voxels per part and metadata; dag_build.c turns
 * them into levels, writer.c into bytes. */
#include "builder_internal.h"
#include "color_codec.h"

#include <stdlib.h>

static uint32_t channel_size(svdag_channel_type t) {
    switch (t) {
    case SVDAG_CHANNEL_U8: return 1;
    case SVDAG_CHANNEL_U16: return 2;
    case SVDAG_CHANNEL_F32: return 4;
    default: return 0;
    }
}

/* The most parts a reader accepts by default (svdag_read_options
 * max_parts): a builder that wrote more would make a file nobody opens. */
#define BUILDER_MAX_PARTS 65536u
/* Likewise max_metadata_entries. */
#define BUILDER_MAX_METADATA 65536u

/* Every value the builder writes into a file is one a reader accepts: the
 * enums are checked against the values the format defines ([GEOM-002],
 * [RAW-001], [CSTR-001]), so that no option can produce an unreadable
 * file. */
static bool color_options_valid(const svdag_color_encode_options *c,
                                const svdag_attribute_format *f) {
    if (!svdag_color_reports_valid(c)) return false;
    if (c->codec == SVDAG_COLOR_RAW) return true;
    return (unsigned)c->codec <= SVDAG_COLOR_NATIVE && f->channel_count &&
           f->channel_type == SVDAG_CHANNEL_U8 &&
           (c->codec == SVDAG_COLOR_NATIVE || f->channel_count == 3) &&
           (unsigned)c->metric <= SVDAG_METRIC_RMS_RGB && c->max_error >= 0 &&
           c->target_bits_per_element >= 0 && c->bits_per_weight <= SVDAG_FIXED_MAX_BPW;
}

svdag_result svdag_builder_create(const svdag_builder_options *options,
                                  svdag_builder **out_builder) {
    if (!out_builder) return SVDAG_ERR_INVALID_ARGUMENT;
    *out_builder = NULL;
    svdag_builder_options o;
    svdag_result in = SVDAG_STRUCT_IN(options, svdag_builder_options, &o);
    if (in) return in;
    svdag_color_encode_options color;
    in = SVDAG_STRUCT_IN(o.color, svdag_color_encode_options, &color);
    if (in) return in;
    if (o.depth == 0) o.depth = 10;
    if (o.depth < SVDAG_MIN_DEPTH || o.depth > SVDAG_MAX_DEPTH) return SVDAG_ERR_INVALID_ARGUMENT;
    if ((unsigned)o.counters > SVDAG_COUNTERS_NONE) return SVDAG_ERR_INVALID_ARGUMENT;
    if ((unsigned)o.attribute_mode > SVDAG_ATTRIBUTES_LOD) return SVDAG_ERR_INVALID_ARGUMENT;
    if (o.attribute.channel_count > SVDAG_RAW_MAX_CHANNELS) return SVDAG_ERR_INVALID_ARGUMENT;
    uint32_t cs = channel_size(o.attribute.channel_type);
    if (o.attribute.channel_count && !cs) return SVDAG_ERR_INVALID_ARGUMENT;
    if ((unsigned)o.attribute.semantic > SVDAG_SEMANTIC_SCALAR) return SVDAG_ERR_INVALID_ARGUMENT;
    /* Attributes and LOD indexing need counters to be addressable [RAW-003]. */
    if (o.counters == SVDAG_COUNTERS_NONE &&
        (o.attribute.channel_count || o.attribute_mode == SVDAG_ATTRIBUTES_LOD))
        return SVDAG_ERR_INVALID_ARGUMENT;
    /* The block codecs take u8 channels; legacy-ib and fixed-ia RGB only. */
    if (!color_options_valid(&color, &o.attribute)) return SVDAG_ERR_INVALID_ARGUMENT;
    svdag_allocator a = svdag_allocator_or_default(&o.allocator);
    svdag_builder *b = svdag_calloc(&a, 1, sizeof *b);
    if (!b) return SVDAG_ERR_OUT_OF_MEMORY;
    b->allocator = a;
    b->depth = o.depth;
    b->counters = o.counters;
    b->attribute_mode = o.attribute_mode;
    b->attribute = o.attribute;
    b->element_size = o.attribute.channel_count * cs;
    b->thread_count = o.thread_count ? o.thread_count : 1;
    b->color = color;
    b->progress = o.progress;
    b->progress_user = o.progress_user;
    b->streaming = svdag_stream_possible(b);
    *out_builder = b;
    return SVDAG_OK;
}

void svdag_builder_destroy(svdag_builder *b) {
    if (!b) return;
    svdag_allocator a = b->allocator;
    for (uint32_t p = 0; p < b->part_count; p++) {
        svdag_free(&a, b->parts[p].keys, b->parts[p].capacity * sizeof(uint64_t));
        svdag_free(&a, b->parts[p].attributes, b->parts[p].attribute_capacity * b->element_size);
    }
    svdag_free(&a, b->parts, b->part_capacity * sizeof *b->parts);
    for (size_t i = 0; i < b->metadata_count; i++) {
        svdag_free(&a, b->metadata[i].key, strlen(b->metadata[i].key) + 1);
        svdag_free(&a, b->metadata[i].value, strlen(b->metadata[i].value) + 1);
    }
    svdag_free(&a, b->metadata, b->metadata_capacity * sizeof *b->metadata);
    svdag_free(&a, b->metadata_index, b->metadata_index_capacity * sizeof *b->metadata_index);
    svdag_built_levels_free(b);
    svdag_free(&a, b->attributes, (size_t)b->attribute_count * b->element_size);
    svdag_free(&a, b, sizeof *b);
}

svdag_result svdag_builder_add_part(svdag_builder *b, uint32_t part_depth, uint32_t *out_part) {
    if (!b || b->finished) return SVDAG_ERR_INVALID_ARGUMENT;
    if (part_depth < SVDAG_MIN_DEPTH || part_depth > b->depth) return SVDAG_ERR_INVALID_ARGUMENT;
    if (b->part_count >= BUILDER_MAX_PARTS) return SVDAG_ERR_LIMIT_EXCEEDED; /* [LIM-003] */
    size_t cap = b->part_capacity;
    if (!svdag_grow(&b->allocator, (void **)&b->parts, &cap, (size_t)b->part_count + 1,
                    sizeof *b->parts))
        return SVDAG_ERR_OUT_OF_MEMORY;
    b->part_capacity = (uint32_t)cap;
    builder_part *p = &b->parts[b->part_count];
    memset(p, 0, sizeof *p);
    p->depth = part_depth;
    if (b->element_size && 3 * part_depth + 8 * b->element_size <= 64)
        p->payload_bits = 8 * b->element_size;
    if (out_part) *out_part = b->part_count;
    b->part_count++;
    return SVDAG_OK;
}

svdag_result svdag_builder_add_voxels(svdag_builder *b, uint32_t part, const uint32_t *xyz,
                                      const void *attributes, size_t count) {
    if (!b || b->finished || (count && !xyz)) return SVDAG_ERR_INVALID_ARGUMENT;
    if (b->element_size && count && !attributes) return SVDAG_ERR_INVALID_ARGUMENT;
    if (b->part_count == 0 && part == 0) {
        svdag_result r = svdag_builder_add_part(b, b->depth, NULL);
        if (r) return r;
    }
    if (part >= b->part_count) return SVDAG_ERR_INVALID_ARGUMENT;
    builder_part *p = &b->parts[part];
    if (count == 0) return SVDAG_OK;
    /* Unpacked attribute element indices travel through the sort as u32. */
    if (b->element_size && !p->payload_bits && p->count + count > UINT32_MAX)
        return SVDAG_ERR_LIMIT_EXCEEDED;
    /* One pass finds any coordinate outside the grid: OR-ing the values
     * shows whether a bit at or above the depth is set anywhere. */
    uint32_t any = 0;
    for (size_t i = 0; i < 3 * count; i++) any |= xyz[i];
    if (any >> p->depth) return SVDAG_ERR_INVALID_ARGUMENT;
    b->input_count += count;
    if (b->streaming) {
        size_t taken = 0;
        svdag_result r = svdag_stream_add(b, part, xyz, attributes, count, &taken);
        if (r) return r;
        if (taken == count) return SVDAG_OK;
        /* Out of order: the rest goes the sorting way. */
        xyz += 3 * taken;
        if (attributes) attributes = (const uint8_t *)attributes + taken * b->element_size;
        count -= taken;
    }
    if (!svdag_grow(&b->allocator, (void **)&p->keys, &p->capacity, p->count + count,
                    sizeof(uint64_t)))
        return SVDAG_ERR_OUT_OF_MEMORY;
    if (b->element_size && !p->payload_bits) {
        if (!svdag_grow(&b->allocator, (void **)&p->attributes, &p->attribute_capacity,
                        p->count + count, b->element_size))
            return SVDAG_ERR_OUT_OF_MEMORY;
        memcpy(p->attributes + p->count * b->element_size, attributes, count * b->element_size);
    }
    svdag_morton_encode_many(xyz, p->payload_bits ? attributes : NULL, p->payload_bits / 8,
                             p->keys + p->count, count, b->thread_count);
    p->count += count;
    return SVDAG_OK;
}

svdag_result svdag_builder_reserve(svdag_builder *b, uint32_t part, size_t count) {
    if (!b || b->finished) return SVDAG_ERR_INVALID_ARGUMENT;
    if (b->part_count == 0 && part == 0) {
        svdag_result r = svdag_builder_add_part(b, b->depth, NULL);
        if (r) return r;
    }
    if (part >= b->part_count) return SVDAG_ERR_INVALID_ARGUMENT;
    builder_part *p = &b->parts[part];
    if (count > SIZE_MAX / 8 - p->count) return SVDAG_ERR_LIMIT_EXCEEDED;
    /* Streaming keeps no keys; if it ends, the arrays grow then. */
    if (b->streaming) return SVDAG_OK;
    if (!svdag_grow(&b->allocator, (void **)&p->keys, &p->capacity, p->count + count,
                    sizeof(uint64_t)))
        return SVDAG_ERR_OUT_OF_MEMORY;
    if (b->element_size && !p->payload_bits &&
        !svdag_grow(&b->allocator, (void **)&p->attributes, &p->attribute_capacity,
                    p->count + count, b->element_size))
        return SVDAG_ERR_OUT_OF_MEMORY;
    return SVDAG_OK;
}

static char *dup_string(const svdag_allocator *a, const char *s) {
    size_t n = strlen(s) + 1;
    char *d = svdag_alloc(a, n);
    if (d) memcpy(d, s, n);
    return d;
}

/* The key index: slot of key, or of the empty slot where it would go. */
static size_t metadata_slot(const svdag_builder *b, const char *key) {
    size_t mask = b->metadata_index_capacity - 1;
    size_t i = (size_t)svdag_xxh64(key, strlen(key)) & mask;
    while (b->metadata_index[i] && strcmp(b->metadata[b->metadata_index[i] - 1].key, key) != 0)
        i = (i + 1) & mask;
    return i;
}

/* Makes room for one more key in the index (rebuilding it when it is full
 * or stale). */
static bool metadata_index_ready(svdag_builder *b) {
    size_t need = 2 * (b->metadata_count + 1);
    if (!b->metadata_index_stale && b->metadata_index && need <= b->metadata_index_capacity)
        return true;
    size_t capacity = 64;
    while (capacity < need) capacity *= 2;
    uint32_t *index = svdag_calloc(&b->allocator, capacity, sizeof *index);
    if (!index) return false;
    svdag_free(&b->allocator, b->metadata_index,
               b->metadata_index_capacity * sizeof *b->metadata_index);
    b->metadata_index = index;
    b->metadata_index_capacity = capacity;
    b->metadata_index_stale = 0;
    for (size_t e = 0; e < b->metadata_count; e++)
        b->metadata_index[metadata_slot(b, b->metadata[e].key)] = (uint32_t)(e + 1);
    return true;
}

svdag_result svdag_builder_set_metadata(svdag_builder *b, const char *key, const char *value) {
    if (!b || !key || !value || !key[0]) return SVDAG_ERR_INVALID_ARGUMENT;
    /* [META-002] lengths and UTF-8 are checked here so the writer cannot
     * emit what readers reject. */
    size_t key_length = strlen(key), value_length = strlen(value);
    if (key_length > SVDAG_META_MAX_KEY || value_length > SVDAG_META_MAX_VALUE)
        return SVDAG_ERR_LIMIT_EXCEEDED;
    if (!svdag_utf8_valid((const uint8_t *)key, key_length) ||
        !svdag_utf8_valid((const uint8_t *)value, value_length))
        return SVDAG_ERR_METADATA;
    svdag_result check = svdag_metadata_check(key, value); /* [META-004] */
    if (check) return check;
    if (!metadata_index_ready(b)) return SVDAG_ERR_OUT_OF_MEMORY;
    size_t slot = metadata_slot(b, key);
    if (b->metadata_index[slot]) { /* an existing key: its value is replaced */
        size_t i = b->metadata_index[slot] - 1;
        char *v = dup_string(&b->allocator, value);
        if (!v) return SVDAG_ERR_OUT_OF_MEMORY;
        svdag_free(&b->allocator, b->metadata[i].value, strlen(b->metadata[i].value) + 1);
        b->metadata[i].value = v;
        return SVDAG_OK;
    }
    if (b->metadata_count >= BUILDER_MAX_METADATA) return SVDAG_ERR_LIMIT_EXCEEDED; /* [LIM-003] */
    if (!svdag_grow(&b->allocator, (void **)&b->metadata, &b->metadata_capacity,
                    b->metadata_count + 1, sizeof *b->metadata))
        return SVDAG_ERR_OUT_OF_MEMORY;
    metadata_entry *e = &b->metadata[b->metadata_count];
    e->key = dup_string(&b->allocator, key);
    e->value = dup_string(&b->allocator, value);
    if (!e->key || !e->value) {
        if (e->key) svdag_free(&b->allocator, e->key, strlen(e->key) + 1);
        if (e->value) svdag_free(&b->allocator, e->value, strlen(e->value) + 1);
        return SVDAG_ERR_OUT_OF_MEMORY;
    }
    b->metadata_index[slot] = (uint32_t)(b->metadata_count + 1);
    b->metadata_count++;
    return SVDAG_OK;
}

svdag_result svdag_builder_set_origin(svdag_builder *b, int32_t x, int32_t y, int32_t z) {
    if (!b) return SVDAG_ERR_INVALID_ARGUMENT;
    /* [GEOM-005] the far corner of the grid must stay representable. */
    int64_t extent = ((int64_t)1 << b->depth) - 1;
    if ((int64_t)x + extent > INT32_MAX || (int64_t)y + extent > INT32_MAX ||
        (int64_t)z + extent > INT32_MAX)
        return SVDAG_ERR_INVALID_ARGUMENT;
    b->origin[0] = x;
    b->origin[1] = y;
    b->origin[2] = z;
    return SVDAG_OK;
}

svdag_result svdag_builder_build(svdag_builder *b) {
    if (!b) return SVDAG_ERR_INVALID_ARGUMENT;
    if (b->finished) return SVDAG_OK;
    if (b->part_count == 0) {
        svdag_result r = svdag_builder_add_part(b, b->depth, NULL);
        if (r) return r;
    }
    svdag_result r = svdag_build_dag(b);
    if (r == SVDAG_OK) b->finished = 1;
    return r;
}

svdag_result svdag_builder_stats(const svdag_builder *b, svdag_build_stats *out_stats) {
    if (!b || SVDAG_STRUCT_OUT_CHECK(out_stats, svdag_build_stats))
        return SVDAG_ERR_INVALID_ARGUMENT;
    if (!b->finished) return SVDAG_ERR_INVALID_ARGUMENT;
    svdag_build_stats out;
    memset(&out, 0, sizeof out);
    out.input_count = b->input_count;
    out.attribute_count = b->attribute_count;
    out.depth = b->depth;
    out.level_count = b->depth - 1;
    out.part_count = b->part_count;
    for (uint32_t p = 0; p < b->part_count; p++) out.voxel_count += b->parts[p].voxel_count;
    for (uint32_t l = 0; l + 1 < b->depth; l++) {
        const built_level *lv = &b->levels[l];
        out.dag_bytes += lv->word_count * 4 + lv->leaf_count * 8 + lv->overflow_count * 16;
        out.counter_overflow_count += lv->overflow_count;
        out.tree_nodes += lv->tree_nodes;
    }
    svdag_struct_out(out_stats, &out, sizeof out);
    return SVDAG_OK;
}

svdag_result svdag_builder_level(const svdag_builder *b, uint32_t level,
                                 svdag_level_info *out_level) {
    if (!b || SVDAG_STRUCT_OUT_CHECK(out_level, svdag_level_info))
        return SVDAG_ERR_INVALID_ARGUMENT;
    if (!b->finished) return SVDAG_ERR_INVALID_ARGUMENT;
    if (level + 1 >= b->depth) return SVDAG_ERR_NOT_FOUND;
    const built_level *lv = &b->levels[level];
    bool leaf = level + 2 == b->depth;
    svdag_level_info out;
    memset(&out, 0, sizeof out);
    out.node_count = lv->node_count;
    out.word_count = leaf ? 2 * (uint64_t)lv->leaf_count : lv->word_count;
    out.overflow_count = lv->overflow_count;
    /* As the writer lays the section out: header, words padded to 8
     * bytes (leaves: 8 each), overflow table. */
    uint64_t payload =
        leaf ? 8 * (uint64_t)lv->leaf_count : (4 * (uint64_t)lv->word_count + 7) & ~7ull;
    out.bytes = SVDAG_LEVEL_HEADER_SIZE + payload + SVDAG_OVERFLOW_ENTRY_SIZE * lv->overflow_count;
    svdag_struct_out(out_level, &out, sizeof out);
    return SVDAG_OK;
}
