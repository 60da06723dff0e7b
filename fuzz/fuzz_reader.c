/* libFuzzer target for the reader: any bytes must be rejected with an
 * error or opened into a reader whose every query behaves, and every other
 * way of reading the same bytes must reach the same verdict, with the same
 * error class and rule: an open that decodes everything at once, one that
 * decodes the optional sections on first use (its first use is
 * svdag_reader_validate), the streaming reader fed the bytes in pieces,
 * svdag_reader_open_file (which decompresses while it reads), and the
 * validation report (svdag_validate_memory), whose first error is the one
 * an open reports.
 *
 * Each input runs twice: as given, and with its header, directory and
 * section checksums recomputed (fuzz_svdag_file.h).
 *
 * All allocations go through a counting allocator that aborts on a single
 * request above 64 * size + 1 MiB or on a free with the wrong size. The
 * read limits are set below that bound: with the default limits a legal
 * file may decode 32768-fold (zstd RLE blocks), which would say nothing
 * about the reader. */
#define _GNU_SOURCE /* memfd_create */
#include "svdag.h"

#include <sys/mman.h>
#include <unistd.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_svdag_file.h"

#define MIB ((size_t)1 << 20)

static size_t allocation_bound;
static size_t live_bytes;

static void *fuzz_alloc(void *user, size_t size) {
    (void)user;
    if (size > allocation_bound) {
        fprintf(stderr, "fuzz_reader: allocation of %zu bytes exceeds the bound %zu\n", size,
                allocation_bound);
        abort();
    }
    unsigned char *p = malloc(size + 16);
    if (!p) return NULL;
    memcpy(p, &size, sizeof size);
    live_bytes += size;
    return p + 16;
}

static void fuzz_free(void *user, void *ptr, size_t size) {
    (void)user;
    unsigned char *p = (unsigned char *)ptr - 16;
    size_t stored;
    memcpy(&stored, p, sizeof stored);
    if (stored != size) {
        fprintf(stderr, "fuzz_reader: freed %zu bytes of a %zu-byte allocation\n", size, stored);
        abort();
    }
    live_bytes -= size;
    free(p);
}

/* ---- queries on an opened reader --------------------------------------- */

typedef struct enumeration {
    const svdag_reader *r;
    svdag_part_info part;
    int has_counters, has_stream;
    size_t seen;
} enumeration;

#define ENUMERATION_CAP 2048

/* Every enumerated index lies inside the part's range and addresses an
 * element of the stream [ATTR-001]. */
static void check_indices(const enumeration *en, const uint64_t *index, size_t count) {
    if (!en->has_counters) {
        REQUIRE(index == NULL);
        return;
    }
    REQUIRE(index != NULL);
    for (size_t i = 0; i < count; i++) {
        REQUIRE(index[i] >= en->part.attribute_base &&
                index[i] - en->part.attribute_base < en->part.attribute_count);
        if (en->has_stream) {
            unsigned char element[64];
            REQUIRE(svdag_reader_attribute(en->r, 0, index[i], element, sizeof element) ==
                    SVDAG_OK);
        }
    }
}

/* Every enumerated voxel is found by the point queries, with the same
 * attribute index. */
typedef struct part_walk {
    enumeration en;
    uint32_t part;
} part_walk;

static int check_part_voxels(void *user, const uint32_t *xyz, const uint64_t *index, size_t count) {
    part_walk *w = user;
    size_t n = count < ENUMERATION_CAP - w->en.seen ? count : ENUMERATION_CAP - w->en.seen;
    for (size_t i = 0; i < n; i++) {
        uint32_t x = xyz[3 * i], y = xyz[3 * i + 1], z = xyz[3 * i + 2];
        uint8_t found = 0;
        REQUIRE(svdag_reader_contains(w->en.r, w->part, x, y, z, &found) == SVDAG_OK);
        REQUIRE(found);
        if (w->en.has_counters) {
            uint64_t at = 0;
            REQUIRE(svdag_reader_attribute_index(w->en.r, w->part, x, y, z, &at) == SVDAG_OK);
            REQUIRE(index && at == index[i]);
            svdag_node_ref voxel;
            REQUIRE(svdag_reader_node_at(w->en.r, w->part, x, y, z, w->en.part.depth, &voxel) ==
                    SVDAG_OK);
            REQUIRE(voxel.attribute_count == 1 && voxel.attribute_index == at);
        }
    }
    check_indices(&w->en, index, n);
    w->en.seen += n;
    return w->en.seen >= ENUMERATION_CAP;
}

static void query_part(const svdag_reader *r, uint32_t part, const svdag_info *info,
                       const uint8_t *data, size_t size) {
    svdag_part_info pi = {.struct_size = sizeof pi};
    REQUIRE(svdag_reader_part(r, part, &pi) == SVDAG_OK);
    REQUIRE(pi.depth >= 2 && pi.depth <= info->depth);
    part_walk w;
    memset(&w, 0, sizeof w);
    w.part = part;
    w.en.r = r;
    w.en.part = pi;
    w.en.has_counters = info->counters != SVDAG_COUNTERS_NONE;
    svdag_attribute_stream_info stream = {.struct_size = sizeof stream};
    w.en.has_stream = info->attribute_stream_count > 0 &&
                      svdag_reader_attribute_stream(r, 0, &stream) == SVDAG_OK && stream.decodable;
    REQUIRE(svdag_reader_foreach_voxel(r, part, check_part_voxels, &w) == SVDAG_OK);
    /* Counters were verified on open, so a full enumeration finds exactly
     * the declared voxels [PART-004]. */
    if (pi.voxel_count < ENUMERATION_CAP) REQUIRE(w.en.seen == pi.voxel_count);

    /* Points and nodes from the input bytes: in range, out of range, and
     * every level, through the single and the batched paths. */
    uint32_t xyz[3 * 16];
    uint32_t mask = (1u << pi.depth) - 1;
    for (size_t i = 0; i < 3 * 16; i++) {
        uint32_t v = 0;
        if (size) memcpy(&v, data + (i * 4) % (size >= 4 ? size - 3 : 1), size >= 4 ? 4 : 1);
        xyz[i] = i % 7 == 6 ? v : v & mask;
    }
    uint8_t found[16];
    uint64_t index[16];
    REQUIRE(svdag_reader_contains_batch(r, part, xyz, 16, found) == SVDAG_OK);
    svdag_result batch = svdag_reader_attribute_index_batch(r, part, xyz, 16, index);
    REQUIRE(batch == SVDAG_OK || (batch == SVDAG_ERR_NO_ATTRIBUTES && !w.en.has_counters));
    for (int i = 0; i < 16; i++) {
        uint8_t one = 0;
        REQUIRE(svdag_reader_contains(r, part, xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2], &one) ==
                SVDAG_OK);
        REQUIRE(one == found[i]);
        if (batch == SVDAG_OK) {
            REQUIRE((index[i] != UINT64_MAX) == (found[i] != 0));
            if (found[i])
                REQUIRE(index[i] >= pi.attribute_base &&
                        index[i] - pi.attribute_base < pi.attribute_count);
        }
        for (uint32_t level = 0; level <= pi.depth; level++) {
            svdag_node_ref node;
            svdag_result res = svdag_reader_node_at(r, part, xyz[3 * i], xyz[3 * i + 1],
                                                    xyz[3 * i + 2], level, &node);
            REQUIRE(res == SVDAG_OK || res == SVDAG_ERR_NOT_FOUND);
            if (res == SVDAG_OK) REQUIRE(node.child_mask != 0 && node.child_mask <= 0xFF);
        }
    }
}

static void query_everything(const svdag_reader *r, const uint8_t *data, size_t size) {
    svdag_info info = {.struct_size = sizeof info};
    REQUIRE(svdag_reader_info(r, &info) == SVDAG_OK);
    for (uint32_t i = 0; i <= info.section_count; i++) {
        svdag_section_info s = {.struct_size = sizeof s};
        svdag_result res = svdag_reader_section(r, i, &s);
        REQUIRE(i < info.section_count ? res == SVDAG_OK : res == SVDAG_ERR_NOT_FOUND);
    }
    for (uint32_t l = 0; l <= info.level_count; l++) {
        svdag_level_info li = {.struct_size = sizeof li};
        svdag_result res = svdag_reader_level(r, l, &li);
        REQUIRE(l < info.level_count ? res == SVDAG_OK : res == SVDAG_ERR_NOT_FOUND);
    }
    uint32_t meta = 0;
    REQUIRE(svdag_reader_metadata_count(r, &meta) == SVDAG_OK);
    for (uint32_t i = 0; i < meta; i++) {
        const char *key, *value;
        size_t kl, vl;
        REQUIRE(svdag_reader_metadata_entry(r, i, &key, &kl, &value, &vl) == SVDAG_OK);
        /* Keys are NUL-free, so a looked-up copy finds the entry itself. */
        char copy[1025];
        if (kl < sizeof copy) {
            memcpy(copy, key, kl);
            copy[kl] = 0;
            const char *got;
            size_t gl;
            REQUIRE(svdag_reader_metadata_get(r, copy, &got, &gl) == SVDAG_OK);
            REQUIRE(got == value && gl == vl);
        }
    }
    for (uint32_t s = 0; s < info.attribute_stream_count; s++) {
        svdag_attribute_stream_info si = {.struct_size = sizeof si};
        svdag_result res = svdag_reader_attribute_stream(r, s, &si);
        REQUIRE(res == SVDAG_OK || res == SVDAG_ERR_NOT_AVAILABLE);
        /* A stream whose section could not be read (a section codec this
         * build lacks) is listed, not decodable. */
        if (res == SVDAG_OK && !si.element_size) {
            unsigned char element[64];
            REQUIRE(!si.decodable && si.channel_count == 0);
            REQUIRE(svdag_reader_attribute(r, s, 0, element, sizeof element) ==
                    SVDAG_ERR_UNSUPPORTED_CODEC);
        } else if (res == SVDAG_OK) {
            REQUIRE(si.element_count == info.attribute_count);
            unsigned char element[64];
            REQUIRE(svdag_reader_attribute(r, s, si.element_count, element, sizeof element) ==
                    SVDAG_ERR_OUT_OF_BOUNDS);
        }
    }
    uint32_t parts = info.part_count < 4 ? info.part_count : 4;
    for (uint32_t p = 0; p < parts; p++) query_part(r, p, &info, data, size);
    REQUIRE(svdag_reader_validate(r, NULL) == SVDAG_OK);
}

/* What a partially streamed reader offers must be safe to ask for. */
static void query_prefix(const svdag_reader *r, const uint8_t *data, size_t size) {
    uint32_t levels = svdag_reader_available_levels(r);
    svdag_part_info pi = {.struct_size = sizeof pi};
    if (svdag_reader_part(r, 0, &pi) != SVDAG_OK) return;
    uint32_t x = 0, y = 0, z = 0;
    if (size >= 12) {
        memcpy(&x, data, 4);
        memcpy(&y, data + 4, 4);
        memcpy(&z, data + 8, 4);
    }
    uint32_t mask = (1u << pi.depth) - 1;
    for (uint32_t level = 0; level <= pi.depth; level++) {
        svdag_node_ref node;
        svdag_result res = svdag_reader_node_at(r, 0, x & mask, y & mask, z & mask, level, &node);
        REQUIRE(res == SVDAG_OK || res == SVDAG_ERR_NOT_FOUND || res == SVDAG_ERR_NOT_AVAILABLE);
        if (pi.root_level + level < levels && level < pi.depth - 2)
            REQUIRE(res != SVDAG_ERR_NOT_AVAILABLE);
    }
    uint8_t found;
    svdag_result res = svdag_reader_contains(r, 0, x & mask, y & mask, z & mask, &found);
    REQUIRE(res == SVDAG_OK || res == SVDAG_ERR_NOT_AVAILABLE);
}

/* ---- one run ------------------------------------------------------------- */

static svdag_read_options fuzz_options(size_t size) {
    svdag_read_options o = {.struct_size = sizeof o};
    o.allocator.alloc = fuzz_alloc;
    o.allocator.free = fuzz_free;
    o.max_decoded_section = 16 * (uint64_t)size + MIB / 4;
    o.max_total_memory = 16 * (uint64_t)size + MIB / 4;
    return o;
}

/* The verdict of an open whose optional sections wait for first use:
 * the open's, or else that of the first use of everything. */
static svdag_result lazy_verdict(svdag_reader *r, svdag_result opened, svdag_error *e) {
    if (opened || !r) return opened;
    return svdag_reader_validate(r, e);
}

/* same_rule: the same checks in the same order, so the same first error;
 * otherwise only the verdict must agree (an open that defers the optional
 * sections meets a later problem of a required one first, and which of
 * several problems a reader reports is not specified, spec 12). */
static void require_same(const char *what, svdag_result expected, const char *expected_rule,
                         svdag_result got, const svdag_error *e, int same_rule) {
    if (!same_rule && (got == SVDAG_OK) == (expected == SVDAG_OK)) return;
    if (got == expected && (got == SVDAG_OK || strcmp(e->rule, expected_rule) == 0)) return;
    fprintf(stderr, "fuzz_reader: %s says %s [%s] where the eager open says %s [%s]\n", what,
            svdag_result_string(got), got ? e->rule : "", svdag_result_string(expected),
            expected_rule);
    abort();
}

typedef struct first_issue {
    svdag_issue issue;
    size_t count;
} first_issue;

static int keep_first_error(void *user, const svdag_issue *issue) {
    first_issue *f = user;
    REQUIRE(issue->struct_size >= sizeof(svdag_issue) && issue->message[0]);
    REQUIRE((unsigned)issue->severity <= SVDAG_SEVERITY_INFO);
    if (issue->severity == SVDAG_SEVERITY_ERROR && f->count++ == 0) f->issue = *issue;
    return 0;
}

/* The file as a regular file, for svdag_reader_open_file: a memfd, read
 * through /proc/self/fd (no file system involved). */
static void through_a_file(const uint8_t *data, size_t size, svdag_result expected,
                           const char *rule) {
    int fd = memfd_create("fuzz_reader", 0);
    if (fd < 0) return;
    size_t done = 0;
    while (done < size) {
        ssize_t n = write(fd, data + done, size - done);
        if (n <= 0) break;
        done += (size_t)n;
    }
    char path[64];
    snprintf(path, sizeof path, "/proc/self/fd/%d", fd);
    for (int lazy = 0; done == size && lazy < 2; lazy++) {
        svdag_read_options o = fuzz_options(size);
        o.decode_optional_at_open = !lazy;
        svdag_reader *r = NULL;
        svdag_error e;
        memset(&e, 0, sizeof e);
        svdag_result opened = svdag_reader_open_file(path, &o, &r, &e);
        REQUIRE((opened == SVDAG_OK) == (r != NULL));
        svdag_result verdict = lazy ? lazy_verdict(r, opened, &e) : opened;
        require_same(lazy ? "open_file, decoding on first use" : "open_file", expected, rule,
                     verdict, &e, !lazy);
        if (r && !verdict) query_everything(r, data, size);
        svdag_reader_close(r);
        REQUIRE(live_bytes == 0);
    }
    close(fd);
}

static void run(const uint8_t *data, size_t size) {
    svdag_read_options eager = fuzz_options(size);
    eager.decode_optional_at_open = 1;
    svdag_reader *whole = NULL;
    svdag_error e;
    svdag_result opened = svdag_reader_open_memory(data, size, &eager, &whole, &e);
    REQUIRE((opened == SVDAG_OK) == (whole != NULL));
    if (opened) REQUIRE(e.result == opened && e.message[0]);
    char rule[16];
    snprintf(rule, sizeof rule, "%s", opened ? e.rule : "");
    if (whole) query_everything(whole, data, size);
    svdag_reader_close(whole);
    REQUIRE(live_bytes == 0);

    /* The default open: optional sections decoded on first use. */
    svdag_read_options o = fuzz_options(size);
    svdag_reader *lazy = NULL;
    svdag_result lazy_opened = svdag_reader_open_memory(data, size, &o, &lazy, &e);
    REQUIRE((lazy_opened == SVDAG_OK) == (lazy != NULL));
    svdag_result verdict = lazy_verdict(lazy, lazy_opened, &e);
    require_same("open decoding on first use", opened, rule, verdict, &e, 0);
    if (lazy && !verdict) query_everything(lazy, data, size);
    svdag_reader_close(lazy);
    REQUIRE(live_bytes == 0);

    /* The validation report: no error for a valid file, else first the
     * error an open reports. */
    first_issue f;
    memset(&f, 0, sizeof f);
    svdag_validation_summary summary = {.struct_size = sizeof summary};
    svdag_result validated = svdag_validate_memory(data, size, &o, keep_first_error, &f, &summary);
    REQUIRE(validated == summary.first_error && f.count == summary.error_count);
    if (validated == SVDAG_ERR_OUT_OF_MEMORY) return;
    svdag_error first;
    memset(&first, 0, sizeof first);
    if (f.count) memcpy(first.rule, f.issue.rule, sizeof first.rule);
    require_same("the validation report", opened, rule, validated, &first, 1);
    REQUIRE(live_bytes == 0);

    through_a_file(data, size, opened, rule);

    /* The same bytes in up to five pieces, cut where the input's hash says. */
    svdag_reader *r = NULL;
    REQUIRE(svdag_reader_open_prefix(&eager, &r) == SVDAG_OK);
    uint64_t h = XXH64(data, size, 1);
    size_t at = 0;
    svdag_result streamed = SVDAG_OK;
    for (int piece = 0; piece < 5 && at < size && !streamed; piece++) {
        size_t n = piece == 4 ? size - at : (size_t)(h & 0xFFF) % (size - at + 1);
        h >>= 12;
        streamed = svdag_reader_append(r, data + at, n, &e);
        at += n;
        if (!streamed) query_prefix(r, data, size);
    }
    if (!streamed && at < size) streamed = svdag_reader_append(r, data + at, size - at, &e);
    if (streamed) {
        /* A failed reader stays failed. */
        svdag_error again;
        REQUIRE(svdag_reader_append(r, data, size, &again) == streamed);
        REQUIRE(!svdag_reader_is_complete(r));
    }
    int complete = !streamed && svdag_reader_is_complete(r);
    /* Both readers accept exactly the same files. */
    if ((opened == SVDAG_OK) != complete) {
        fprintf(stderr, "fuzz_reader: open_memory says %s, the stream %s (%s)\n",
                svdag_result_string(opened), complete ? "completed" : "did not complete",
                svdag_result_string(streamed));
        abort();
    }
    if (complete) query_everything(r, data, size);
    svdag_reader_close(r);
    REQUIRE(live_bytes == 0);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    allocation_bound = 64 * size + MIB;
    fuzz_run_as_given_and_fixed(data, size, run);
    return 0;
}
