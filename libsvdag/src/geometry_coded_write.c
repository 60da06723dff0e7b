/* The transport form of a built DAG: its octree, coded level by level
 * (occupancy.c), one section per tree level (spec 7.5). */
#include "builder_internal.h"
#include "geometry_coded.h"
#include "occupancy.h"

void svdag_coded_levels_free(const svdag_allocator *a, coded_levels *c) {
    for (uint32_t l = 0; l < SVDAG_MAX_DEPTH; l++) svdag_free(a, c->data[l], c->size[l]);
    memset(c, 0, sizeof *c);
}

svdag_result svdag_coded_levels_encode(const svdag_builder *b, coded_levels *out) {
    const svdag_allocator *a = &b->allocator;
    memset(out, 0, sizeof *out);
    uint32_t d = b->depth, leaf_level = d - 2;
    occ_part *parts = svdag_alloc(a, (size_t)b->part_count * sizeof *parts);
    if (!parts) return SVDAG_ERR_OUT_OF_MEMORY;
    for (uint32_t p = 0; p < b->part_count; p++) {
        parts[p].root_level = d - b->parts[p].depth;
        parts[p].nonempty = b->parts[p].root != SVDAG_PART_EMPTY_ROOT;
    }
    occ_tree t;
    occ_tree_init(&t, a, d, b->part_count, parts);
    /* The DAG node (or leaf, or leaf * 8 + cell) behind each tree node. */
    uint64_t *up = NULL, *here = NULL;
    uint64_t up_n = 0;
    svdag_result r = SVDAG_OK;
    for (uint32_t L = 0; L < d && !r; L++) {
        r = occ_layout(&t, L, UINT64_MAX);
        if (r) break;
        uint64_t n = t.count[L];
        here = svdag_alloc(a, (size_t)(n ? n : 1) * 8);
        if (!here) {
            r = SVDAG_ERR_OUT_OF_MEMORY;
            break;
        }
        for (uint32_t p = 0; p < b->part_count; p++) {
            if (!parts[p].nonempty || parts[p].root_level > L) continue;
            uint64_t q = t.part_first[L][p];
            if (parts[p].root_level == L) {
                here[q] = b->parts[p].root;
                continue;
            }
            uint64_t first = t.part_first[L - 1][p], end = first + t.part_nodes[L - 1][p];
            for (uint64_t i = first; i < end; i++) {
                uint32_t m = t.mask[L - 1][i], k = 0;
                for (uint32_t c = 0; c < 8; c++) {
                    if (!((m >> c) & 1u)) continue;
                    if (L - 1 < leaf_level)
                        here[q++] = b->levels[L - 1].words[up[i] + 1 + k++];
                    else
                        here[q++] = up[i] * 8 + c; /* a cell of the brick */
                }
            }
        }
        for (uint64_t i = 0; i < n; i++) {
            uint32_t m;
            if (L < leaf_level) {
                m = b->levels[L].words[here[i]] & 0xFFu;
            } else if (L == leaf_level) {
                uint64_t brick = b->levels[L].leaves[here[i]];
                m = 0;
                for (uint32_t c = 0; c < 8; c++)
                    m |= (uint32_t)(((brick >> (8 * c)) & 0xFFu) != 0) << c;
            } else {
                m = (uint32_t)(b->levels[leaf_level].leaves[here[i] >> 3] >> (8 * (here[i] & 7))) &
                    0xFFu;
            }
            t.mask[L][i] = (uint8_t)m;
        }
        uint8_t *coded = NULL;
        size_t coded_size = 0;
        r = occ_encode_level(&t, L, &coded, &coded_size);
        if (!r) {
            out->size[L] = OCC_HEADER_SIZE + coded_size;
            out->data[L] = svdag_alloc(a, out->size[L]);
            if (!out->data[L]) {
                out->size[L] = 0;
                r = SVDAG_ERR_OUT_OF_MEMORY;
            } else {
                svdag_store64(out->data[L], n);
                svdag_store64(out->data[L] + 8, coded_size);
                memcpy(out->data[L] + OCC_HEADER_SIZE, coded, coded_size);
            }
            svdag_free(a, coded, coded_size);
        }
        svdag_free(a, up, (size_t)(up_n ? up_n : 1) * 8);
        up = here;
        up_n = n;
        here = NULL;
    }
    svdag_free(a, up, (size_t)(up_n ? up_n : 1) * 8);
    occ_tree_free(&t);
    svdag_free(a, parts, (size_t)b->part_count * sizeof *parts);
    out->count = d;
    if (r) svdag_coded_levels_free(a, out);
    return r;
}
