/* The cut of a run of colours into blocks that meet the bound (block_cut.h):
 * the segmentation's proposal, exact fits through the codec, and rounds of
 * re-optimization around the blocks whose exact fit misses the bound. */
#include "block_cut.h"

/* Rounds of the cut, the first one included: after each, the blocks that
 * miss the bound tighten their candidates and the cut is optimized again
 * within CUT_WINDOW colours of each; blocks still missing after the last
 * one are cut greedily. (Measured on the shared models: a few rounds
 * settle almost every run; the window keeps a round's cost local.) */
#define CUT_ROUNDS 16u
#define CUT_WINDOW 512u

bool cut_scratch_init(cut_scratch *s, const svdag_allocator *a, uint32_t max_n) {
    memset(s, 0, sizeof *s);
    s->max_n = max_n;
    s->segment = svdag_alloc(a, native_segment_scratch_size(max_n));
    s->seg = svdag_alloc(a, sizeof *s->seg * max_n);
    s->next = svdag_alloc(a, sizeof *s->next * max_n);
    s->miss = svdag_alloc(a, max_n);
    s->verified = svdag_alloc(a, sizeof *s->verified * NATIVE_SEG_KINDS * max_n);
    s->fit_at = svdag_alloc(a, sizeof *s->fit_at * max_n);
    return s->segment && s->seg && s->next && s->miss && s->verified && s->fit_at;
}

void cut_scratch_free(cut_scratch *s, const svdag_allocator *a) {
    uint32_t m = s->max_n;
    svdag_free(a, s->segment, native_segment_scratch_size(m));
    svdag_free(a, s->seg, sizeof *s->seg * m);
    svdag_free(a, s->next, sizeof *s->next * m);
    svdag_free(a, s->miss, m);
    svdag_free(a, s->verified, sizeof *s->verified * NATIVE_SEG_KINDS * m);
    svdag_free(a, s->fit_at, sizeof *s->fit_at * m);
    memset(s, 0, sizeof *s);
}

static inline bool fit(const cut_ops *ops, const uint8_t *rgb, uint32_t start, uint32_t n,
                       uint32_t kind, uint64_t *code) {
    return ops->fit(ops->ctx, rgb + 3 * (size_t)start, n, kind, code);
}

/* A fit whose result only decides where candidates end. */
static inline bool probe(const cut_ops *ops, const uint8_t *rgb, uint32_t start, uint32_t n,
                         uint32_t kind) {
    uint64_t code;
    return ops->fit(ops->ctx, rgb + 3 * (size_t)start, n, kind, &code);
}

/* From each position of [start, stop) on, the longest prefix of `kind`
 * that meets the bound (bisection: prefixes of a block that fits almost
 * always fit) becomes that start's longest candidate. */
static void tighten(const cut_ops *ops, const uint8_t *rgb, uint32_t n, cut_scratch *s,
                    uint32_t kind, uint32_t start, uint32_t stop) {
    uint32_t pos = start;
    while (pos < stop) {
        uint32_t *ok = &s->verified[(size_t)kind * n + pos];
        uint32_t cand = native_segment_end(s->segment, kind, pos) - pos;
        if (cand == 0) return;
        if (*ok != cand) {
            if (probe(ops, rgb, pos, cand, kind)) {
                *ok = cand;
            } else {
                uint32_t lo = 0, hi = cand;
                while (hi - lo > 1) {
                    uint32_t mid = lo + (hi - lo) / 2;
                    if (probe(ops, rgb, pos, mid, kind))
                        lo = mid;
                    else
                        hi = mid;
                }
                if (lo) *ok = lo;
                native_segment_limit(s->segment, kind, pos, pos + lo);
                if (lo == 0) return;
                cand = lo;
            }
        }
        pos += cand;
    }
}

static bool push(const svdag_allocator *a, cut_block **list, uint32_t *count, uint32_t *capacity,
                 uint32_t start, uint32_t length, uint32_t kind, uint64_t code) {
    if (*count == *capacity) {
        size_t cap = *capacity;
        if (!svdag_grow(a, (void **)list, &cap, (size_t)*count + 1, sizeof **list)) return false;
        *capacity = (uint32_t)cap;
    }
    (*list)[(*count)++] = (cut_block){start, length, kind, code};
    return true;
}

static inline double colour_bits(uint32_t kind) {
    return kind == NATIVE_SEG_LITERAL ? (double)NATIVE_LITERAL_BITS : (double)kind;
}

/* The last resort for a block that still misses after the last round: cut
 * [s, s + len) greedily, each time into the prefix with the fewest bits
 * per colour among the longest prefixes of each kind that meet the bound
 * (the exact kind always does). */
static bool cut_greedily(const cut_ops *ops, const native_segment_params *sp, const uint8_t *rgb,
                         uint32_t s, uint32_t len, const svdag_allocator *a, cut_block **list,
                         uint32_t *count, uint32_t *capacity) {
    uint64_t code = 0;
    while (len > 0) {
        uint32_t best_kind = ops->exact_kind;
        uint32_t best_len = best_kind == NATIVE_SEG_LITERAL ? len : 1;
        double best_rate = (sp->overhead[best_kind] + colour_bits(best_kind) * best_len) / best_len;
        for (uint32_t kk = 0; kk <= sp->max_bpw; kk++) {
            uint32_t lo = 0, hi = len + 1;
            while (hi - lo > 1) {
                uint32_t mid = lo + (hi - lo) / 2;
                if (fit(ops, rgb, s, mid, kk, &code))
                    lo = mid;
                else
                    hi = mid;
            }
            if (!lo) continue;
            double rate = (sp->overhead[kk] + colour_bits(kk) * lo) / lo;
            if (rate < best_rate) {
                best_rate = rate;
                best_kind = kk;
                best_len = lo;
            }
        }
        fit(ops, rgb, s, best_len, best_kind, &code);
        if (!push(a, list, count, capacity, s, best_len, best_kind, code)) return false;
        s += best_len;
        len -= best_len;
    }
    return true;
}

/* After a miss of the block [s, s + len) of `kind`: that block is never a
 * candidate again (a longer one from s may still be: fits are not strictly
 * hereditary); nor is any block of the kind that ends there and starts no
 * later than the last start whose block to there misses too (bisection:
 * else the cut creeps one start a round); and since the estimates of the
 * weighted kinds differ only in their quantization term, a miss is a
 * warning for the neighbouring kinds too: the candidates of the kind and
 * the kinds one bpw below and above are tightened over the block (all
 * five took 1.5 times as long on FlightHelmet at 1024^3, for no fewer
 * bits). */
static void after_miss(const cut_ops *ops, const native_segment_params *sp, const uint8_t *rgb,
                       uint32_t n, cut_scratch *s, uint32_t kind, uint32_t start, uint32_t len) {
    uint32_t end = start + len;
    native_segment_limit(s->segment, kind, start, end - 1);
    uint32_t lo = start, hi = end - 1;
    while (hi - lo > 1) {
        uint32_t mid = lo + (hi - lo) / 2;
        if (probe(ops, rgb, mid, end - mid, kind))
            hi = mid;
        else
            lo = mid;
    }
    native_segment_limit(s->segment, kind, lo, end - 1);
    uint32_t first = kind > 1 ? kind - 1 : kind,
             last = kind && kind < sp->max_bpw ? kind + 1 : kind;
    for (uint32_t k = first; k <= last; k++) tighten(ops, rgb, n, s, k, start, end);
}

bool cut_run(const cut_ops *ops, const native_segment_params *sp, const uint8_t *rgb, uint32_t n,
             cut_scratch *s, const svdag_allocator *a, cut_block **list, uint32_t *count,
             uint32_t *capacity) {
    native_segment_prepare(rgb, n, sp, s->segment);
    memset(s->verified, 0, sizeof *s->verified * NATIVE_SEG_KINDS * (size_t)n);
    memset(s->fit_at, 0, sizeof *s->fit_at * (size_t)n);
    native_segment_block *seg = s->seg, *next = s->next;
    uint32_t k = native_segment_solve(s->segment, 0, n, seg);
    uint64_t code;
    for (uint32_t round = 1; round < CUT_ROUNDS; round++) {
        uint32_t misses = 0;
        for (uint32_t i = 0; i < k; i++) {
            uint32_t st = seg[i].start, len = seg[i].length, kind = seg[i].kind;
            uint32_t *ok = &s->verified[(size_t)kind * n + st];
            s->miss[i] = 0;
            if (kind == NATIVE_SEG_LITERAL || *ok == len) continue;
            if (fit(ops, rgb, st, len, kind, &code)) {
                *ok = len;
                s->fit_at[st] = (struct cut_cached){len, kind, code};
                continue;
            }
            misses++;
            s->miss[i] = 1;
            after_miss(ops, sp, rgb, n, s, kind, st, len);
        }
        if (!misses) break;
        /* The new cut: the old one outside the windows, a new optimum in
         * each (windows that touch are merged). */
        uint32_t out = 0, i = 0;
        while (i < k) {
            uint32_t lo = i;
            while (lo < k && !s->miss[lo]) lo++;
            if (lo == k) {
                memcpy(next + out, seg + i, sizeof *seg * (k - i));
                out += k - i;
                break;
            }
            /* From the first block within CUT_WINDOW colours before the
             * miss at lo, to the last one starting within CUT_WINDOW after
             * the last miss it reaches. */
            uint32_t from = lo;
            while (from > i && seg[lo].start - seg[from - 1].start <= CUT_WINDOW) from--;
            memcpy(next + out, seg + i, sizeof *seg * (from - i));
            out += from - i;
            uint32_t end = lo + 1;
            uint32_t reach = seg[lo].start + seg[lo].length + CUT_WINDOW;
            while (end < k && (s->miss[end] || seg[end].start < reach)) {
                if (s->miss[end]) reach = seg[end].start + seg[end].length + CUT_WINDOW;
                end++;
            }
            uint32_t a0 = seg[from].start, b0 = seg[end - 1].start + seg[end - 1].length;
            out += native_segment_solve(s->segment, a0, b0, next + out);
            i = end;
        }
        native_segment_block *t = seg;
        seg = next;
        next = t;
        k = out;
    }
    for (uint32_t i = 0; i < k; i++) {
        uint32_t st = seg[i].start, len = seg[i].length, kind = seg[i].kind;
        const struct cut_cached *c = &s->fit_at[st];
        bool cached = kind != NATIVE_SEG_LITERAL && s->verified[(size_t)kind * n + st] == len &&
                      c->length == len && c->kind == kind;
        if (cached) {
            code = c->code;
        } else if (!fit(ops, rgb, st, len, kind, &code) && kind != NATIVE_SEG_LITERAL) {
            if (!cut_greedily(ops, sp, rgb, st, len, a, list, count, capacity)) return false;
            continue;
        }
        if (!push(a, list, count, capacity, st, len, kind, code)) return false;
    }
    return true;
}

bool cut_few_colours(const uint8_t *rgb, uint32_t n) {
    uint32_t table[1024];
    memset(table, 0, sizeof table);
    uint32_t distinct = 0;
    for (uint32_t i = 0; i < n; i++) {
        const uint8_t *c = rgb + 3 * (size_t)i;
        uint32_t key = (uint32_t)c[0] | (uint32_t)c[1] << 8 | (uint32_t)c[2] << 16 | 1u << 24;
        uint32_t h = (key * 2654435761u) >> 22;
        while (table[h] && table[h] != key) h = (h + 1) & 1023u;
        if (!table[h]) {
            table[h] = key;
            if (++distinct > 256) return false;
        }
    }
    return true;
}
