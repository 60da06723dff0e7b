/* libFuzzer target for the streaming reader: the input is a file fed to
 * svdag_reader_open_prefix / append in halves and in one more split chosen
 * by its hash (the header and the directory alone first; cuts where the
 * hash says; single bytes first). Every split must give the same verdict (the same
 * result and rule when it fails), and one that completes must answer every
 * query as svdag_reader_open_memory's reader of the same bytes does:
 * summary, sections, levels, parts, metadata, the attributes of every
 * stream, point queries and node lookups. While the file arrives, what a
 * prefix reader answers must already be what the whole file says (a level
 * that is available gives the same nodes).
 *
 * Checksums are recomputed for half the inputs (as fuzz_reader does), so
 * mutations get past them to the structure behind. */
#include "svdag.h"

#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_svdag_file.h"

#define MIB ((size_t)1 << 20)

static svdag_read_options options(size_t size) {
    svdag_read_options o = {.struct_size = sizeof o};
    o.max_decoded_section = 16 * (uint64_t)size + MIB / 4;
    o.max_total_memory = 16 * (uint64_t)size + MIB / 4;
    /* Everything decoded at open, as the streaming reader decodes each
     * section when it arrives: the same sections decoded, the same
     * rejections at the end (fuzz_reader covers decoding on first use). */
    o.decode_optional_at_open = 1;
    return o;
}

/* Query points taken from the input bytes (some in range, some not). */
typedef struct points {
    uint32_t xyz[3 * 12];
} points;

static points points_of(const uint8_t *data, size_t size, uint32_t depth) {
    points p;
    uint32_t mask = depth >= 32 ? UINT32_MAX : (1u << depth) - 1;
    for (size_t i = 0; i < 3 * 12; i++) {
        uint32_t v = 0;
        if (size >= 4) memcpy(&v, data + (i * 7) % (size - 3), 4);
        p.xyz[i] = i % 9 == 8 ? v : v & mask;
    }
    return p;
}

/* The answers of a complete reader, compared field by field. */
static void same_answers(const svdag_reader *a, const svdag_reader *b, const uint8_t *data,
                         size_t size) {
    svdag_info ia = {.struct_size = sizeof ia}, ib = {.struct_size = sizeof ib};
    REQUIRE(svdag_reader_info(a, &ia) == SVDAG_OK && svdag_reader_info(b, &ib) == SVDAG_OK);
    /* Not memory_used: open_memory keeps the caller's bytes in place, the
     * streaming reader copies what it keeps. */
    ia.memory_used = ib.memory_used = 0;
    REQUIRE(memcmp(&ia, &ib, sizeof ia) == 0);
    for (uint32_t i = 0; i < ia.section_count; i++) {
        svdag_section_info sa, sb;
        memset(&sa, 0, sizeof sa); /* padding, for memcmp */
        memset(&sb, 0, sizeof sb);
        sa.struct_size = sb.struct_size = sizeof sa;
        REQUIRE(svdag_reader_section(a, i, &sa) == SVDAG_OK);
        REQUIRE(svdag_reader_section(b, i, &sb) == SVDAG_OK);
        REQUIRE(memcmp(&sa, &sb, sizeof sa) == 0);
    }
    for (uint32_t l = 0; l < ia.level_count; l++) {
        svdag_level_info la, lb;
        memset(&la, 0, sizeof la);
        memset(&lb, 0, sizeof lb);
        la.struct_size = lb.struct_size = sizeof la;
        REQUIRE(svdag_reader_level(a, l, &la) == SVDAG_OK);
        REQUIRE(svdag_reader_level(b, l, &lb) == SVDAG_OK);
        REQUIRE(memcmp(&la, &lb, sizeof la) == 0);
    }
    uint32_t meta = 0, meta_b = 0;
    svdag_result ma = svdag_reader_metadata_count(a, &meta);
    REQUIRE(ma == svdag_reader_metadata_count(b, &meta_b) && meta == meta_b);
    for (uint32_t i = 0; i < meta; i++) {
        const char *ka, *va, *kb, *vb;
        size_t kla, vla, klb, vlb;
        REQUIRE(svdag_reader_metadata_entry(a, i, &ka, &kla, &va, &vla) == SVDAG_OK);
        REQUIRE(svdag_reader_metadata_entry(b, i, &kb, &klb, &vb, &vlb) == SVDAG_OK);
        REQUIRE(kla == klb && vla == vlb && !memcmp(ka, kb, kla) && !memcmp(va, vb, vla));
    }
    for (uint32_t s = 0; s < ia.attribute_stream_count; s++) {
        svdag_attribute_stream_info sa = {.struct_size = sizeof sa},
                                    sb = {.struct_size = sizeof sb};
        svdag_result ra = svdag_reader_attribute_stream(a, s, &sa);
        REQUIRE(ra == svdag_reader_attribute_stream(b, s, &sb));
        if (ra) continue;
        REQUIRE(sa.element_count == sb.element_count && sa.element_size == sb.element_size &&
                sa.color_codec == sb.color_codec && sa.stored_bytes == sb.stored_bytes &&
                sa.chunk_count == sb.chunk_count && sa.decodable == sb.decodable);
        uint64_t n = sa.element_count < 4096 ? sa.element_count : 4096;
        size_t bytes = (size_t)n * sa.element_size;
        uint8_t *xa = malloc(bytes + 1), *xb = malloc(bytes + 1);
        svdag_result da = svdag_reader_attribute_range(a, s, 0, n, xa, bytes);
        REQUIRE(da == svdag_reader_attribute_range(b, s, 0, n, xb, bytes));
        if (da == SVDAG_OK) REQUIRE(memcmp(xa, xb, bytes) == 0);
        free(xa);
        free(xb);
    }
    uint32_t parts = ia.part_count < 4 ? ia.part_count : 4;
    for (uint32_t p = 0; p < parts; p++) {
        svdag_part_info pa, pb;
        memset(&pa, 0, sizeof pa); /* padding, for memcmp */
        memset(&pb, 0, sizeof pb);
        pa.struct_size = pb.struct_size = sizeof pa;
        REQUIRE(svdag_reader_part(a, p, &pa) == SVDAG_OK &&
                svdag_reader_part(b, p, &pb) == SVDAG_OK);
        REQUIRE(memcmp(&pa, &pb, sizeof pa) == 0);
        points q = points_of(data, size, pa.depth);
        uint8_t fa[12], fb[12];
        REQUIRE(svdag_reader_contains_batch(a, p, q.xyz, 12, fa) == SVDAG_OK);
        REQUIRE(svdag_reader_contains_batch(b, p, q.xyz, 12, fb) == SVDAG_OK);
        REQUIRE(memcmp(fa, fb, sizeof fa) == 0);
        uint64_t xa[12], xb[12];
        svdag_result r = svdag_reader_attribute_index_batch(a, p, q.xyz, 12, xa);
        REQUIRE(r == svdag_reader_attribute_index_batch(b, p, q.xyz, 12, xb));
        if (r == SVDAG_OK) REQUIRE(memcmp(xa, xb, sizeof xa) == 0);
        for (int i = 0; i < 12; i++)
            for (uint32_t level = 0; level <= pa.depth; level++) {
                svdag_node_ref na, nb;
                memset(&na, 0, sizeof na);
                memset(&nb, 0, sizeof nb);
                const uint32_t *v = q.xyz + 3 * i;
                svdag_result ra = svdag_reader_node_at(a, p, v[0], v[1], v[2], level, &na);
                REQUIRE(ra == svdag_reader_node_at(b, p, v[0], v[1], v[2], level, &nb));
                if (ra == SVDAG_OK) REQUIRE(memcmp(&na, &nb, sizeof na) == 0);
            }
    }
}

/* While the file arrives: a node the prefix reader can give is the one
 * the whole file has. */
static void prefix_agrees(const svdag_reader *prefix, const svdag_reader *whole,
                          const uint8_t *data, size_t size) {
    svdag_part_info pp = {.struct_size = sizeof pp}, pw = {.struct_size = sizeof pw};
    if (svdag_reader_part(prefix, 0, &pp) != SVDAG_OK) return;
    REQUIRE(svdag_reader_part(whole, 0, &pw) == SVDAG_OK);
    REQUIRE(pp.depth == pw.depth && pp.root_level == pw.root_level);
    points q = points_of(data, size, pp.depth);
    for (int i = 0; i < 12; i++)
        for (uint32_t level = 0; level <= pp.depth; level++) {
            svdag_node_ref np, nw;
            const uint32_t *v = q.xyz + 3 * i;
            svdag_result rp = svdag_reader_node_at(prefix, 0, v[0], v[1], v[2], level, &np);
            if (rp == SVDAG_ERR_NOT_AVAILABLE) continue;
            REQUIRE(rp == svdag_reader_node_at(whole, 0, v[0], v[1], v[2], level, &nw));
            if (rp == SVDAG_OK)
                REQUIRE(np.offset == nw.offset && np.child_mask == nw.child_mask &&
                        np.file_level == nw.file_level);
        }
}

typedef struct verdict {
    svdag_result result;
    char rule[16];
    int complete;
} verdict;

/* One split of the input, given as a list of piece lengths (the last piece
 * takes the rest). */
static verdict feed(const uint8_t *data, size_t size, const size_t *pieces, size_t count,
                    const svdag_reader *whole, svdag_reader **out_reader) {
    svdag_read_options o = options(size);
    svdag_reader *r = NULL;
    REQUIRE(svdag_reader_open_prefix(&o, &r) == SVDAG_OK);
    verdict v = {SVDAG_OK, "", 0};
    svdag_error e;
    size_t at = 0;
    for (size_t i = 0; i <= count && at < size && v.result == SVDAG_OK; i++) {
        size_t n = i < count && pieces[i] < size - at ? pieces[i] : size - at;
        v.result = svdag_reader_append(r, data + at, n, &e);
        at += n;
        if (v.result == SVDAG_OK && whole) prefix_agrees(r, whole, data, size);
    }
    if (v.result) {
        memcpy(v.rule, e.rule, sizeof v.rule);
        svdag_error again;
        REQUIRE(svdag_reader_append(r, data, 1, &again) == v.result); /* stays failed */
    }
    v.complete = v.result == SVDAG_OK && svdag_reader_is_complete(r);
    *out_reader = r;
    return v;
}

static void run(const uint8_t *data, size_t size) {
    svdag_read_options o = options(size);
    svdag_reader *whole = NULL;
    svdag_result opened = svdag_reader_open_memory(data, size, &o, &whole, NULL);

    /* The splits: halves; the header, the directory, then the rest; cuts
     * where the hash says; and (for small inputs) one byte at a time. */
    size_t splits[4][64];
    size_t split_count[4] = {0, 0, 0, 0};
    splits[0][split_count[0]++] = size / 2;
    splits[1][split_count[1]++] = 64;
    if (size >= 64) splits[1][split_count[1]++] = (size_t)(48 * fuzz_load_le(data + 32, 2));
    uint64_t h = XXH64(data, size, 7);
    for (int i = 0; i < 8; i++) {
        splits[2][split_count[2]++] = (size_t)(h & 0x3FF);
        h = h >> 10 | h << 54;
    }
    int bytewise = size <= 4096;
    if (bytewise)
        for (size_t i = 0; i < 64; i++) splits[3][split_count[3]++] = 1;
    verdict first = {SVDAG_OK, "", 0};
    /* Halves, and one of the other three (by the hash): each input costs
     * two streams instead of four, and the campaign still sees them all. */
    int other = 1 + (int)(XXH64(data, size, 11) % 3);
    if (other == 3 && !bytewise) other = 2;
    for (int s = 0; s < 4; s++) {
        if (s != 0 && s != other) continue;
        /* one byte at a time: the 64 listed, then the rest in one piece
         * (a whole file byte by byte costs too much per input) */
        svdag_reader *r = NULL;
        verdict v = feed(data, size, splits[s], split_count[s], whole, &r);
        if (s == 0) {
            first = v;
        } else {
            REQUIRE(v.complete == first.complete);
            /* The same error too, except for bytes past file_size: a split
             * that ends exactly at file_size has the reader judge the file
             * it holds (a broken counter, say) before the extra bytes come,
             * one that runs past it sees them first [CONT-015]; both
             * rejections are right. */
            bool longer = size >= 24 && fuzz_load_le(data + 16, 8) < size;
            if (!longer) {
                REQUIRE(v.result == first.result);
                REQUIRE(strcmp(v.rule, first.rule) == 0);
            }
        }
        /* Both readers accept exactly the same files, and answer alike. */
        if ((opened == SVDAG_OK) != v.complete) {
            fprintf(stderr, "fuzz_stream: open_memory says %s, split %d %s (%s)\n",
                    svdag_result_string(opened), s, v.complete ? "completed" : "did not complete",
                    svdag_result_string(v.result));
            abort();
        }
        if (v.complete) same_answers(whole, r, data, size);
        svdag_reader_close(r);
    }
    svdag_reader_close(whole);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    fuzz_run_as_given_and_fixed(data, size, run);
    return 0;
}
