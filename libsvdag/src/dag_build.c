/* Bottom-up DAG construction (Kampe, Sintorn, Assarsson 2013): sort the
 * Morton codes, group them into 4x4x4 leaves, then repeatedly group cells
 * into parent nodes, storing each distinct node once per level (hash
 * deduplication). Parts are built one after another into the same levels,
 * so identical subtrees are shared across parts as well. */
#include "builder_internal.h"

#include <math.h>
#include <pthread.h>

/* A cell of the level being built: the Morton prefix of the cell, the
 * offset of its (deduplicated) node in the level below, and the number of
 * attributes in its subtree. Cells stay in Morton order. */
typedef struct cell_list {
    uint64_t *key;
    uint32_t *ref;
    uint64_t *count;
    size_t n;
} cell_list;

static uint64_t mix64(uint64_t h) {
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdull;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ull;
    h ^= h >> 33;
    return h;
}

static uint64_t hash_words(const uint32_t *w, size_t n) {
    uint64_t h = 0x9E3779B97F4A7C15ull ^ n;
    for (size_t i = 0; i < n; i++) h = (h ^ w[i]) * 0x100000001B3ull + (h >> 29);
    return mix64(h);
}

static bool table_init(const svdag_allocator *a, built_level *lv, size_t capacity) {
    lv->table = svdag_alloc(a, capacity * sizeof *lv->table);
    if (!lv->table) return false;
    /* Every ref becomes SVDAG_PART_EMPTY_ROOT: all slots empty. */
    memset(lv->table, 0xFF, capacity * sizeof *lv->table);
    lv->table_capacity = capacity;
    lv->table_used = 0;
    return true;
}

/* The home slot of a key: leaf masks are mixed first, node keys are hashes
 * already. */
static size_t slot_of(uint64_t key, bool leaf, size_t mask) {
    return (size_t)(leaf ? mix64(key) : key) & mask;
}

/* Doubles the table when it is half full, re-inserting the stored keys. */
static bool table_reserve(const svdag_allocator *a, built_level *lv, bool leaf) {
    if (lv->table_used * 2 < lv->table_capacity) return true;
    built_slot *old = lv->table;
    size_t old_cap = lv->table_capacity;
    if (!table_init(a, lv, old_cap ? old_cap * 2 : 1024)) {
        lv->table = old;
        lv->table_capacity = old_cap;
        return false;
    }
    size_t mask = lv->table_capacity - 1;
    for (size_t i = 0; i < old_cap; i++) {
        if (old[i].ref == SVDAG_PART_EMPTY_ROOT) continue;
        size_t s = slot_of(old[i].key, leaf, mask);
        while (lv->table[s].ref != SVDAG_PART_EMPTY_ROOT) s = (s + 1) & mask;
        lv->table[s] = old[i];
        lv->table_used++;
    }
    svdag_free(a, old, old_cap * sizeof *old);
    return true;
}

/* Returns the leaf index of mask, appending it if new; UINT32_MAX on
 * failure, with the reason in *failure. */
static uint32_t intern_leaf(const svdag_allocator *a, built_level *lv, uint64_t mask,
                            svdag_result *failure) {
    *failure = SVDAG_ERR_OUT_OF_MEMORY;
    if (!table_reserve(a, lv, true)) return UINT32_MAX;
    size_t m = lv->table_capacity - 1;
    size_t s = slot_of(mask, true, m);
    while (lv->table[s].ref != SVDAG_PART_EMPTY_ROOT) {
        if (lv->table[s].key == mask) return lv->table[s].ref;
        s = (s + 1) & m;
    }
    /* [GEOM-012] pointers are u32 and 0xFFFFFFFF marks an empty part. */
    if (lv->leaf_count >= SVDAG_PART_EMPTY_ROOT) {
        *failure = SVDAG_ERR_LIMIT_EXCEEDED;
        return UINT32_MAX;
    }
    if (!svdag_grow(a, (void **)&lv->leaves, &lv->leaf_capacity, lv->leaf_count + 1,
                    sizeof(uint64_t)))
        return UINT32_MAX;
    uint32_t idx = (uint32_t)lv->leaf_count++;
    lv->leaves[idx] = mask;
    lv->table[s].key = mask;
    lv->table[s].ref = idx;
    lv->table_used++;
    lv->node_count++;
    return idx;
}

/* Returns the word offset of the node w[0..n), appending it (with its
 * counter overflow entries) if new; UINT32_MAX on failure, with the reason
 * in *failure. */
static uint32_t intern_node(const svdag_allocator *a, built_level *lv, const uint32_t *w, size_t n,
                            const uint64_t *overflow_values, const size_t *overflow_words,
                            size_t overflow_n, svdag_result *failure) {
    *failure = SVDAG_ERR_OUT_OF_MEMORY;
    if (!table_reserve(a, lv, false)) return UINT32_MAX;
    size_t m = lv->table_capacity - 1;
    uint64_t h = hash_words(w, n);
    size_t s = slot_of(h, false, m);
    while (lv->table[s].ref != SVDAG_PART_EMPTY_ROOT) {
        /* Only an equal hash sends the probe into the words. */
        uint32_t off = lv->table[s].ref;
        if (lv->table[s].key == h && lv->words[off] == w[0] &&
            memcmp(lv->words + off, w, n * 4) == 0) {
            /* Escaped counters compare equal as words; the values behind
             * them are equal too because equal children have equal counts. */
            return off;
        }
        s = (s + 1) & m;
    }
    if (lv->word_count + n >= SVDAG_PART_EMPTY_ROOT) { /* [GEOM-012] */
        *failure = SVDAG_ERR_LIMIT_EXCEEDED;
        return UINT32_MAX;
    }
    if (!svdag_grow(a, (void **)&lv->words, &lv->word_capacity, lv->word_count + n,
                    sizeof(uint32_t)))
        return UINT32_MAX;
    if (overflow_n && !svdag_grow(a, (void **)&lv->overflow, &lv->overflow_capacity,
                                  lv->overflow_count + overflow_n, 2 * sizeof(uint64_t)))
        return UINT32_MAX;
    uint32_t off = (uint32_t)lv->word_count;
    memcpy(lv->words + off, w, n * 4);
    lv->word_count += n;
    for (size_t i = 0; i < overflow_n; i++) {
        lv->overflow[2 * lv->overflow_count] = off + overflow_words[i];
        lv->overflow[2 * lv->overflow_count + 1] = overflow_values[i];
        lv->overflow_count++;
    }
    lv->table[s].key = h;
    lv->table[s].ref = off;
    lv->table_used++;
    lv->node_count++;
    return off;
}

/* How many leaves or nodes ahead the sorted path asks for table slots: enough
 * to keep several misses in flight, few enough that the hinted lines are
 * still cached when their turn comes. */
#define PREFETCH_AHEAD 16

/* Leaf level: group sorted unique codes by brick. The masks are gathered
 * first (into cells->count) so that each lookup can hint the one
 * PREFETCH_AHEAD bricks later. */
static svdag_result build_leaves(svdag_builder *b, built_level *lv, const uint64_t *codes, size_t n,
                                 cell_list *cells) {
    size_t c = 0;
    for (size_t i = 0; i < n;) {
        uint64_t brick = codes[i] >> 6;
        uint64_t mask = 0;
        while (i < n && (codes[i] >> 6) == brick) mask |= 1ull << (codes[i++] & 63);
        cells->key[c] = brick;
        cells->count[c] = mask;
        c++;
    }
    for (size_t j = 0; j < c && j < PREFETCH_AHEAD; j++)
        svdag_dag_prefetch_leaf(lv, cells->count[j]);
    for (size_t j = 0; j < c; j++) {
        if (j + PREFETCH_AHEAD < c) svdag_dag_prefetch_leaf(lv, cells->count[j + PREFETCH_AHEAD]);
        uint64_t mask = cells->count[j];
        svdag_result failure;
        uint32_t ref = intern_leaf(&b->allocator, lv, mask, &failure);
        if (ref == UINT32_MAX) return failure;
        cells->ref[j] = ref;
        cells->count[j] = svdag_leaf_attribute_count(mask, b->attribute_mode);
    }
    cells->n = c;
    lv->tree_nodes += c;
    return SVDAG_OK;
}

/* The words of the node with child mask `mask` over the k children
 * child_ref / child_count (in child order): header, pointers, counters, and
 * the overflow entries of escaped counters. Returns the word count. */
typedef struct composed_node {
    uint32_t w[17];
    uint64_t ov_values[8];
    size_t ov_words[8];
    size_t nw, ov_n;
    uint64_t total;
} composed_node;

static void compose_node(const svdag_builder *b, uint32_t mask, const uint32_t *child_ref,
                         const uint64_t *child_count, uint32_t k, composed_node *c) {
    svdag_counter_mode mode = b->counters;
    bool lod = b->attribute_mode == SVDAG_ATTRIBUTES_LOD;
    uint64_t total = lod ? 1 : 0;
    for (uint32_t j = 0; j < k; j++) total += child_count[j];
    size_t ov_n = 0;
    uint32_t header = mask;
    if (mode == SVDAG_COUNTERS_PER_NODE) {
        if (total >= SVDAG_NODE_COUNTER_ESCAPE) {
            header |= SVDAG_NODE_COUNTER_ESCAPE << 8;
            c->ov_words[ov_n] = 0;
            c->ov_values[ov_n++] = total;
        } else {
            header |= (uint32_t)total << 8;
        }
    }
    c->w[0] = header;
    for (uint32_t j = 0; j < k; j++) c->w[1 + j] = child_ref[j];
    size_t nw = 1 + k;
    if (mode == SVDAG_COUNTERS_PER_POINTER) {
        uint64_t prefix = 0;
        for (uint32_t j = 0; j < k; j++) {
            if (prefix >= SVDAG_POINTER_COUNTER_ESCAPE) {
                c->w[1 + k + j] = SVDAG_POINTER_COUNTER_ESCAPE;
                c->ov_words[ov_n] = 1 + k + j;
                c->ov_values[ov_n++] = prefix;
            } else {
                c->w[1 + k + j] = (uint32_t)prefix;
            }
            prefix += child_count[j];
        }
        nw = 1 + 2 * (size_t)k;
    }
    c->nw = nw;
    c->ov_n = ov_n;
    c->total = total;
}

/* Interns the node with child mask `mask` over the k children child_ref /
 * child_count (in child order): its words, counters and overflow entries.
 * Returns the node's offset in *out_ref and its count in *out_total. */
svdag_result svdag_dag_make_node(svdag_builder *b, built_level *lv, uint32_t mask,
                                 const uint32_t *child_ref, const uint64_t *child_count, uint32_t k,
                                 uint32_t *out_ref, uint64_t *out_total) {
    composed_node c;
    compose_node(b, mask, child_ref, child_count, k, &c);
    svdag_result failure;
    uint32_t ref =
        intern_node(&b->allocator, lv, c.w, c.nw, c.ov_values, c.ov_words, c.ov_n, &failure);
    if (ref == UINT32_MAX) return failure;
    *out_ref = ref;
    *out_total = c.total;
    return SVDAG_OK;
}

/* Prefetch hints: building is bound by one cache miss per lookup in the
 * level tables, and lookups in Morton order are independent until they
 * insert, so callers that know the next leaves or nodes ask for their slots
 * ahead of time and the misses overlap. A hint changes nothing else (a
 * table that grows before the lookup only wastes it). */
void svdag_dag_prefetch_leaf(const built_level *lv, uint64_t mask) {
    if (!lv->table) return;
    __builtin_prefetch(&lv->table[slot_of(mask, true, lv->table_capacity - 1)]);
}

void svdag_dag_prefetch_node(const svdag_builder *b, const built_level *lv, uint32_t mask,
                             const uint32_t *child_ref, const uint64_t *child_count, uint32_t k) {
    if (!lv->table) return;
    composed_node c;
    compose_node(b, mask, child_ref, child_count, k, &c);
    __builtin_prefetch(&lv->table[slot_of(hash_words(c.w, c.nw), false, lv->table_capacity - 1)]);
}

uint32_t svdag_dag_intern_leaf(svdag_builder *b, built_level *lv, uint64_t mask,
                               svdag_result *failure) {
    return intern_leaf(&b->allocator, lv, mask, failure);
}

/* The cells [i, end) of the group that starts at i (children of one parent). */
static size_t group_end(const cell_list *cells, size_t i) {
    uint64_t parent = cells->key[i] >> 3;
    size_t e = i + 1;
    while (e < cells->n && (cells->key[e] >> 3) == parent) e++;
    return e;
}

static void prefetch_group(svdag_builder *b, const built_level *lv, const cell_list *cells,
                           size_t i, size_t e) {
    uint32_t mask = 0;
    for (size_t j = i; j < e; j++) mask |= 1u << (cells->key[j] & 7);
    svdag_dag_prefetch_node(b, lv, mask, cells->ref + i, cells->count + i, (uint32_t)(e - i));
}

/* One node level: group the cells of the level below by parent, in place.
 * A second cursor runs PREFETCH_AHEAD groups ahead, hinting their slots; it
 * reads cells that the output (which trails the input) has not yet
 * overwritten. */
static svdag_result build_node_level(svdag_builder *b, built_level *lv, cell_list *cells) {
    size_t out = 0;
    size_t ahead = 0;
    for (uint32_t g = 0; g < PREFETCH_AHEAD && ahead < cells->n; g++) {
        size_t e = group_end(cells, ahead);
        prefetch_group(b, lv, cells, ahead, e);
        ahead = e;
    }
    for (size_t i = 0; i < cells->n;) {
        if (ahead < cells->n) {
            size_t e = group_end(cells, ahead);
            prefetch_group(b, lv, cells, ahead, e);
            ahead = e;
        }
        uint64_t parent = cells->key[i] >> 3;
        uint32_t mask = 0, k = 0;
        uint32_t child_ref[8];
        uint64_t child_count[8];
        while (i < cells->n && (cells->key[i] >> 3) == parent) {
            mask |= 1u << (cells->key[i] & 7);
            child_ref[k] = cells->ref[i];
            child_count[k] = cells->count[i];
            k++;
            i++;
        }
        uint32_t ref;
        uint64_t total;
        svdag_result r = svdag_dag_make_node(b, lv, mask, child_ref, child_count, k, &ref, &total);
        if (r) return r;
        cells->key[out] = parent;
        cells->ref[out] = ref;
        cells->count[out] = total;
        out++;
    }
    cells->n = out;
    lv->tree_nodes += out;
    return SVDAG_OK;
}

/* ---- attributes ---------------------------------------------------- */

static float srgb_to_linear_table[256];
static pthread_once_t srgb_table_once = PTHREAD_ONCE_INIT;

static void srgb_fill(void) {
    for (int i = 0; i < 256; i++) {
        double c = i / 255.0;
        srgb_to_linear_table[i] = (float)(c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4));
    }
}

/* Builders may run on several threads at once. */
static void srgb_init(void) { pthread_once(&srgb_table_once, srgb_fill); }

static uint8_t linear_to_srgb8(double l) {
    if (l <= 0) return 0;
    if (l >= 1) return 255;
    double c = l <= 0.0031308 ? l * 12.92 : 1.055 * pow(l, 1 / 2.4) - 0.055;
    return (uint8_t)lround(c * 255.0);
}

typedef struct lod_accumulator {
    double sum[SVDAG_RAW_MAX_CHANNELS];
    uint64_t n;
    uint64_t slot;
} lod_accumulator;

/* Decodes channel ch of an element into the averaging space. */
static double attribute_value(const svdag_builder *b, const uint8_t *e, uint32_t ch) {
    switch (b->attribute.channel_type) {
    case SVDAG_CHANNEL_U8:
        if (b->attribute.semantic == SVDAG_SEMANTIC_COLOR_SRGB && ch < 3)
            return srgb_to_linear_table[e[ch]];
        return e[ch];
    case SVDAG_CHANNEL_U16: {
        uint16_t v;
        memcpy(&v, e + 2 * ch, 2);
        return v;
    }
    case SVDAG_CHANNEL_F32: {
        float v;
        memcpy(&v, e + 4 * ch, 4);
        return v;
    }
    default: return 0; /* the builder accepts no other type */
    }
}

static void store_average(const svdag_builder *b, uint8_t *e, const lod_accumulator *acc) {
    for (uint32_t ch = 0; ch < b->attribute.channel_count; ch++) {
        double v = acc->sum[ch] / (double)acc->n;
        switch (b->attribute.channel_type) {
        case SVDAG_CHANNEL_U8:
            if (b->attribute.semantic == SVDAG_SEMANTIC_COLOR_SRGB && ch < 3)
                e[ch] = linear_to_srgb8(v);
            else
                e[ch] = (uint8_t)lround(v < 0 ? 0 : v > 255 ? 255 : v);
            break;
        case SVDAG_CHANNEL_U16: {
            uint16_t u = (uint16_t)lround(v < 0 ? 0 : v > 65535 ? 65535 : v);
            memcpy(e + 2 * ch, &u, 2);
            break;
        }
        case SVDAG_CHANNEL_F32: {
            float f = (float)v;
            memcpy(e + 4 * ch, &f, 4);
            break;
        }
        default: break; /* the builder accepts no other type */
        }
    }
}

/* LOD attributes in pre-order (spec 7.4): a node's slot is taken when the
 * first voxel below it arrives (sorted codes visit the octree in pre-order)
 * and filled with the mean of its voxels when its last voxel has passed.
 * Colors declared sRGB are averaged in linear light. */
static void lod_attributes(const svdag_builder *b, const builder_part *p, const uint64_t *codes,
                           const uint8_t *sorted, size_t n, uint8_t *out, uint64_t *out_count) {
    uint32_t dp = p->depth;
    uint32_t es = b->element_size;
    lod_accumulator acc[SVDAG_MAX_DEPTH + 1];
    uint64_t next = 0;
    for (size_t i = 0; i < n; i++) {
        uint32_t l0 = 0;
        if (i > 0) {
            uint64_t diff = codes[i] ^ codes[i - 1];
            uint32_t bit = 63u - (uint32_t)__builtin_clzll(diff);
            l0 = dp - bit / 3;
            for (uint32_t l = dp; l >= l0 && l > 0; l--) {
                if (l < dp) store_average(b, out + acc[l].slot * es, &acc[l]);
                for (uint32_t ch = 0; ch < b->attribute.channel_count; ch++)
                    acc[l - 1].sum[ch] += acc[l].sum[ch];
                acc[l - 1].n += acc[l].n;
            }
        }
        const uint8_t *e = sorted + i * es;
        for (uint32_t l = l0; l <= dp; l++) {
            acc[l].slot = next++;
            acc[l].n = 0;
            memset(acc[l].sum, 0, sizeof acc[l].sum);
        }
        memcpy(out + acc[dp].slot * es, e, es);
        for (uint32_t ch = 0; ch < b->attribute.channel_count; ch++)
            acc[dp].sum[ch] = attribute_value(b, e, ch);
        acc[dp].n = 1;
    }
    if (n > 0) {
        for (uint32_t l = dp; l > 0; l--) {
            if (l < dp) store_average(b, out + acc[l].slot * es, &acc[l]);
            for (uint32_t ch = 0; ch < b->attribute.channel_count; ch++)
                acc[l - 1].sum[ch] += acc[l].sum[ch];
            acc[l - 1].n += acc[l].n;
        }
        store_average(b, out + acc[0].slot * es, &acc[0]);
    }
    *out_count = next;
}

/* ---- driver ---------------------------------------------------------- */

void svdag_built_levels_free(svdag_builder *b) {
    if (!b->levels) return;
    const svdag_allocator *a = &b->allocator;
    for (uint32_t l = 0; l + 1 < b->depth; l++) {
        built_level *lv = &b->levels[l];
        svdag_free(a, lv->words, lv->word_capacity * 4);
        svdag_free(a, lv->leaves, lv->leaf_capacity * 8);
        svdag_free(a, lv->overflow, lv->overflow_capacity * 16);
        svdag_free(a, lv->table, lv->table_capacity * sizeof *lv->table);
    }
    svdag_free(a, b->levels, (b->depth - 1) * sizeof *b->levels);
    b->levels = NULL;
}

void svdag_built_tables_free(svdag_builder *b) {
    for (uint32_t l = 0; b->levels && l + 1 < b->depth; l++) {
        built_level *lv = &b->levels[l];
        svdag_free(&b->allocator, lv->table, lv->table_capacity * sizeof *lv->table);
        lv->table = NULL;
        lv->table_capacity = 0;
        lv->table_used = 0;
    }
}

/* Voxelizers and generators often emit Morton order already; one read
 * pass spares them the sort. */
static bool already_sorted(const uint64_t *k, size_t n, uint32_t low_bit) {
    for (size_t i = 1; i < n; i++)
        if ((k[i] >> low_bit) < (k[i - 1] >> low_bit)) return false;
    return true;
}

static uint32_t key_bits_of(const uint64_t *k, size_t n, uint32_t low_bit) {
    uint64_t all = 0;
    for (size_t i = 0; i < n; i++) all |= k[i];
    all >>= low_bit;
    return all ? 64u - (uint32_t)__builtin_clzll(all) : 0;
}

/* One thread's share of the compaction after sorting: drop all but the
 * last of each run of equal codes, unpack the codes, and put each survivor's
 * attribute element in place (unpacked from the key, or gathered from the
 * input by its index). Pass 1 only counts; pass 2 writes from out_begin. */
typedef struct compact_job {
    const uint64_t *keys;
    const uint32_t *order; /* input index per key (gather path) */
    const uint8_t *input;  /* input attributes (gather path) */
    size_t n, begin, end;
    uint32_t low, element_size;
    uint64_t *out_codes;
    uint8_t *out_attributes;
    size_t unique, out_begin;
} compact_job;

static bool last_of_run(const compact_job *j, size_t i) {
    return i + 1 == j->n || (j->keys[i + 1] >> j->low) != (j->keys[i] >> j->low);
}

static void compact_count(void *arg) {
    compact_job *j = arg;
    size_t u = 0;
    for (size_t i = j->begin; i < j->end; i++) u += last_of_run(j, i);
    j->unique = u;
}

static void compact_write(void *arg) {
    compact_job *j = arg;
    size_t o = j->out_begin;
    uint32_t es = j->element_size;
    for (size_t i = j->begin; i < j->end; i++) {
        if (!last_of_run(j, i)) continue;
        uint64_t k = j->keys[i];
        j->out_codes[o] = k >> j->low;
        if (es && j->low) {
            for (uint32_t c = 0; c < es; c++)
                j->out_attributes[o * es + c] = (uint8_t)(k >> (8 * c));
        } else if (es) {
            memcpy(j->out_attributes + o * es, j->input + (size_t)j->order[i] * es, es);
        }
        o++;
    }
}

/* Sorts a part's codes and drops duplicates, keeping the last addition of
 * each voxel. On return p->keys holds the unique codes (count in *out_n)
 * and, when the builder has attributes, *out_attributes their elements in
 * the same order (freed by the caller with *out_n * element_size bytes). */
static svdag_result sort_part(svdag_builder *b, builder_part *p, size_t *out_n,
                              uint8_t **out_attributes) {
    const svdag_allocator *a = &b->allocator;
    size_t n = p->count;
    uint32_t es = b->element_size;
    uint32_t low = p->payload_bits;
    bool gather = es && !low; /* attributes too big to ride in the key */
    *out_attributes = NULL;
    *out_n = 0;
    if (n == 0) return SVDAG_OK;
    bool sorted = already_sorted(p->keys, n, low);
    uint64_t *scratch = svdag_alloc(a, n * sizeof(uint64_t));
    uint32_t *values = NULL, *scratch_values = NULL;
    if (!scratch) return SVDAG_ERR_OUT_OF_MEMORY;
    if (!sorted) svdag_touch_pages(scratch, n * sizeof(uint64_t), b->thread_count);
    svdag_result r = SVDAG_OK;
    if (gather) {
        values = svdag_alloc(a, n * sizeof(uint32_t));
        scratch_values = sorted ? NULL : svdag_alloc(a, n * sizeof(uint32_t));
        if (!values || (!sorted && !scratch_values)) r = SVDAG_ERR_OUT_OF_MEMORY;
        for (size_t i = 0; values && i < n; i++) values[i] = (uint32_t)i;
    }
    if (!r && !sorted &&
        !svdag_radix_sort(a, p->keys, values, scratch, scratch_values, n, low,
                          key_bits_of(p->keys, n, low), b->thread_count))
        r = SVDAG_ERR_OUT_OF_MEMORY;
    svdag_free(a, scratch_values, n * 4);
    uint32_t t_count = b->thread_count > SVDAG_MAX_THREADS ? SVDAG_MAX_THREADS : b->thread_count;
    if (n < (1u << 18)) t_count = 1;
    compact_job jobs[SVDAG_MAX_THREADS];
    size_t u = 0;
    uint8_t *attributes = NULL;
    if (!r) {
        for (uint32_t t = 0; t < t_count; t++)
            jobs[t] = (compact_job){p->keys,
                                    values,
                                    p->attributes,
                                    n,
                                    n * t / t_count,
                                    n * (t + 1) / t_count,
                                    low,
                                    es,
                                    scratch,
                                    NULL,
                                    0,
                                    0};
        svdag_parallel_run(t_count, compact_count, jobs, sizeof *jobs);
        for (uint32_t t = 0; t < t_count; t++) {
            jobs[t].out_begin = u;
            u += jobs[t].unique;
        }
        if (es) {
            attributes = svdag_alloc(a, u * (size_t)es);
            if (!attributes) r = SVDAG_ERR_OUT_OF_MEMORY;
        }
    }
    if (!r) {
        for (uint32_t t = 0; t < t_count; t++) jobs[t].out_attributes = attributes;
        svdag_parallel_run(t_count, compact_write, jobs, sizeof *jobs);
        /* The unique codes are in the scratch buffer now: it becomes the
         * part's key array and the sorted input goes. */
        svdag_free(a, p->keys, p->capacity * 8);
        p->keys = scratch;
        p->capacity = n;
        scratch = NULL;
    }
    svdag_free(a, scratch, n * 8);
    svdag_free(a, values, n * 4);
    if (r) return r;
    *out_attributes = attributes;
    *out_n = u;
    return SVDAG_OK;
}

svdag_result svdag_build_dag(svdag_builder *b) {
    if (b->streaming) return svdag_stream_finish(b);
    const svdag_allocator *a = &b->allocator;
    uint32_t level_count = b->depth - 1;
    uint32_t leaf_level = level_count - 1;
    b->levels = svdag_calloc(a, level_count, sizeof *b->levels);
    if (!b->levels) return SVDAG_ERR_OUT_OF_MEMORY;
    if (b->element_size) srgb_init();
    svdag_result r = SVDAG_OK;
    uint64_t attribute_base = 0;
    for (uint32_t pi = 0; pi < b->part_count && r == SVDAG_OK; pi++) {
        builder_part *p = &b->parts[pi];
        uint32_t root_level = b->depth - p->depth;
        uint8_t *sorted_attributes = NULL;
        size_t n = 0;
        builder_progress(b, "sort", pi, b->part_count);
        r = sort_part(b, p, &n, &sorted_attributes);
        const uint64_t *codes = p->keys;
        builder_progress(b, "levels", pi, b->part_count);
        if (r) break;
        p->voxel_count = n;
        p->attribute_base = attribute_base;
        p->root = SVDAG_PART_EMPTY_ROOT;
        p->attribute_count = 0;
        cell_list cells = {0};
        size_t cells_n = n; /* at most one brick per voxel */
        if (n) {
            cells.key = svdag_alloc(a, cells_n * 8);
            cells.ref = svdag_alloc(a, cells_n * 4);
            cells.count = svdag_alloc(a, cells_n * 8);
            if (!cells.key || !cells.ref || !cells.count) r = SVDAG_ERR_OUT_OF_MEMORY;
            /* Huge pages for the cell lists only. The key and sort scratch
             * arrays are written front to back, where 4 KiB faults cost
             * less than the kernel's compaction for 2 MiB pages once memory
             * is fragmented: with the hint on them an 8192^3 build spent
             * 8.5-10.6 s of system time against 4.6-5.3 s without
             * (bench/RESULTS.md, "Builds at 8192^3"). */
            svdag_advise_huge_pages(a, cells.key, cells_n * 8);
            svdag_advise_huge_pages(a, cells.ref, cells_n * 4);
            svdag_advise_huge_pages(a, cells.count, cells_n * 8);
            if (!r) r = build_leaves(b, &b->levels[leaf_level], codes, n, &cells);
            for (uint32_t l = leaf_level; l-- > root_level && !r;)
                r = build_node_level(b, &b->levels[l], &cells);
            if (!r) {
                p->root = cells.ref[0];
                p->attribute_count = b->counters != SVDAG_COUNTERS_NONE ? cells.count[0] : 0;
            }
        }
        if (!r && b->element_size) {
            builder_progress(b, "attributes", pi, b->part_count);
            uint64_t count = b->attribute_mode == SVDAG_ATTRIBUTES_LOD ? p->attribute_count : n;
            size_t old = (size_t)b->attribute_count * b->element_size;
            size_t add = (size_t)count * b->element_size;
            /* Leaf attributes of the first part are already in their final
             * order and size: adopt the buffer instead of copying it. */
            bool adopt =
                old == 0 && b->attribute_mode == SVDAG_ATTRIBUTES_LEAF && sorted_attributes;
            uint8_t *grown = adopt ? sorted_attributes : svdag_alloc(a, old + add);
            if (adopt) sorted_attributes = NULL;
            if (!grown) {
                r = SVDAG_ERR_OUT_OF_MEMORY;
            } else {
                if (b->attributes && !adopt) memcpy(grown, b->attributes, old);
                svdag_free(a, b->attributes, old);
                b->attributes = grown;
                uint8_t *dst = grown + old;
                if (adopt) {
                    /* in place already */
                } else if (b->attribute_mode == SVDAG_ATTRIBUTES_LOD) {
                    uint64_t written = 0;
                    lod_attributes(b, p, codes, sorted_attributes, n, dst, &written);
                    if (written != count) r = SVDAG_ERR_COUNTER_MISMATCH; /* internal bug guard */
                } else if (add) {
                    memcpy(dst, sorted_attributes, add);
                }
                b->attribute_count += count;
            }
        } else if (!r) {
            b->attribute_count += p->attribute_count;
        }
        attribute_base += p->attribute_count;
        svdag_free(a, cells.key, cells_n * 8);
        svdag_free(a, cells.ref, cells_n * 4);
        svdag_free(a, cells.count, cells_n * 8);
        svdag_free(a, sorted_attributes, n * (size_t)b->element_size);
        /* The input is consumed; keep memory bounded by the DAG. */
        svdag_free(a, p->attributes, p->attribute_capacity * b->element_size);
        p->attributes = NULL;
        p->attribute_capacity = 0;
        svdag_free(a, p->keys, p->capacity * 8);
        p->keys = NULL;
        p->capacity = 0;
        p->count = 0;
    }
    svdag_built_tables_free(b);
    return r;
}
