/* Malformed input: every truncation, every single-byte corruption, and the
 * malicious files of the catalogue (malformed_catalogue.h), one or more per
 * rule of spec/svdag-format.md that a reader must enforce. For each
 * malicious file the test asserts the exact result and rule id the
 * reference reports, that the reader never allocated much more than the
 * file's size, and that it freed everything. The same files are then fed
 * to the streaming reader.
 *
 * Some rules cannot be violated in isolation and are tested through their
 * neighbours: a pointer into its own level cannot be written at all (a
 * pointer is an offset into the next level by definition [GEOM-022]), so
 * the closest attack is an offset that is a node start of a deeper, larger
 * level but lies past the end of the child level. */
#define _POSIX_C_SOURCE 200809L

#include "file_patch.h"
#include "malformed_catalogue.h"
#include "svdag_testing.h"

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

static svdag_read_options counted_options(counting *c, const svdag_read_options *limits) {
    svdag_read_options o = {.struct_size = sizeof o};
    if (limits) o = *limits;
    o.struct_size = sizeof o;
    o.allocator.alloc = counting_alloc;
    o.allocator.free = counting_free;
    o.allocator.realloc = NULL;
    o.allocator.user = c;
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

/* An open with the attribute streams decoded at once reports the case's
 * error; the default open, which decodes them on first use (spec 12.4),
 * reports it either at open or at the first use of the broken stream (here
 * svdag_reader_validate, which uses them all). */
static void run_malicious(const svdag_malformed_case *c) {
    svdag_read_options limits = {.struct_size = sizeof limits};
    size_t size = 0;
    uint8_t *d = svdag_malformed_make(c, &size, &limits);
    if (!d) {
        fprintf(stderr, "%s: the file cannot be made\n", c->name);
        test_failures++;
        return;
    }
    for (int lazy = 0; lazy < 2; lazy++) {
        counting count;
        counting_init(&count);
        svdag_read_options o = counted_options(&count, &limits);
        o.decode_optional_at_open = !lazy;
        svdag_reader *r = NULL;
        svdag_error e;
        memset(&e, 0, sizeof e);
        svdag_result res = svdag_reader_open_memory(d, size, &o, &r, &e);
        if (lazy && res == SVDAG_OK && c->result != SVDAG_OK) res = svdag_reader_validate(r, &e);
        if (res != c->result || (c->result != SVDAG_OK && strcmp(e.rule, c->rule) != 0)) {
            fprintf(stderr, "%s (%s): got %s [%s] \"%s\", expected %s [%s]\n", c->name,
                    lazy ? "streams decoded on first use" : "decoded at open",
                    svdag_result_string(res), res ? e.rule : "", res ? e.message : "",
                    svdag_result_string(c->result), c->rule);
            test_failures++;
        }
        if (!lazy) CHECK((res == SVDAG_OK) == (r != NULL));
        if (r && c->result == SVDAG_OK) CHECK_RESULT(svdag_reader_validate(r, NULL), SVDAG_OK);
        svdag_reader_close(r);
        CHECK(check_memory(&count, size, c->name));
    }
    free(d);
}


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

static void streaming_prefix_reader_rejects_the_same_files(void) {
    for (size_t i = 0; i < svdag_malformed_count(); i++) {
        /* Where the streaming reader meets another broken rule first
         * (the catalogue says which, and why). */
        svdag_malformed_case expected = *svdag_malformed_at(i);
        const svdag_malformed_case *c = &expected;
        if (expected.stream_rule) {
            expected.rule = expected.stream_rule;
            expected.result = expected.stream_result;
        }
        svdag_read_options limits = {.struct_size = sizeof limits};
        size_t size = 0;
        uint8_t *d = svdag_malformed_make(c, &size, &limits);
        if (!d) {
            test_failures++;
            continue;
        }
        for (uint64_t seed = 1; seed <= 4; seed++) {
            counting count;
            counting_init(&count);
            svdag_read_options o = counted_options(&count, &limits);
            svdag_error e;
            memset(&e, 0, sizeof e);
            svdag_reader *r = NULL;
            svdag_result res = stream_in_pieces(d, size, &o, seed * 7919 + i, &e, &r);
            /* Streams are decoded on first use, as in an open. */
            if (res == SVDAG_OK && r && c->result != SVDAG_OK) res = svdag_reader_validate(r, &e);
            if (res != c->result) {
                fprintf(stderr, "%s (stream, seed %llu): got %s [%s] \"%s\", expected %s [%s]\n",
                        c->name, (unsigned long long)seed, svdag_result_string(res), e.rule,
                        e.message, svdag_result_string(c->result), c->rule);
                test_failures++;
            } else if (res && strcmp(e.rule, c->rule) != 0) {
                /* Same class, other rule: the order of checks differs. */
                printf("note: %s (stream) reports [%s] where open_memory reports [%s]\n", c->name,
                       e.rule, c->rule);
            }
            if (r && c->result == SVDAG_OK) CHECK_RESULT(svdag_reader_validate(r, NULL), SVDAG_OK);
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
    for (size_t i = 0; i < svdag_malformed_count(); i++) {
        const svdag_malformed_case *c = svdag_malformed_at(i);
        if (c->result == SVDAG_OK) continue;
        svdag_read_options limits = {.struct_size = sizeof limits};
        size_t size = 0;
        uint8_t *d = svdag_malformed_make(c, &size, &limits);
        if (!d) {
            test_failures++;
            continue;
        }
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

static const svdag_malformed_base truncation_bases[] = {MALFORMED_BASE_RGB, MALFORMED_BASE_ZSTD,
                                                        MALFORMED_BASE_LOD, MALFORMED_BASE_PARTS,
                                                        MALFORMED_BASE_PLAIN};

static void base_files_open_and_validate(void) {
    for (int k = MALFORMED_BASE_RGB; k < MALFORMED_BASE_COUNT; k++) {
        size_t size = 0;
        uint8_t *d = svdag_malformed_base_file((svdag_malformed_base)k, &size);
        CHECK(d != NULL);
        if (!d) continue;
        counting count;
        counting_init(&count);
        svdag_read_options o = counted_options(&count, NULL);
        svdag_reader *r = NULL;
        svdag_error e;
        svdag_result res = svdag_reader_open_memory(d, size, &o, &r, &e);
        if (res)
            fprintf(stderr, "base %s: %s [%s] %s\n", svdag_malformed_base_name(k),
                    svdag_result_string(res), e.rule, e.message);
        CHECK_RESULT(res, SVDAG_OK);
        if (r) CHECK_RESULT(svdag_reader_validate(r, NULL), SVDAG_OK);
        svdag_reader_close(r);
        CHECK(check_memory(&count, size, svdag_malformed_base_name(k)));
        /* The model round trip is exact, so patched files differ from
         * their base only where a test changed them. */
        size_t again_size = 0;
        uint8_t *again = svdag_malformed_base_reserialized((svdag_malformed_base)k, &again_size);
        CHECK(again_size == size && memcmp(again, d, size) == 0);
        printf("base %-12s %6zu bytes\n", svdag_malformed_base_name(k), size);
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
            uint32_t x = (uint32_t)(test_rand(&seed) % 4096),
                     y = (uint32_t)(test_rand(&seed) % 4096),
                     z = (uint32_t)(test_rand(&seed) % 4096);
            uint64_t index = 0;
            CHECK_RESULT(svdag_reader_attribute_index(r, 0, x, y, z, &index), SVDAG_OK);
            CHECK_EQ_U64(index, svdag_morton_encode(x, y, z));
        }
        svdag_level_info li = {.struct_size = sizeof li};
        if (r && svdag_reader_level(r, 0, &li) == SVDAG_OK)
            CHECK_EQ_U64(li.overflow_count, pointer ? 7 : 1);
        svdag_reader_close(r);
        free(d);
    }
}

static void every_truncation_is_rejected(void) {
    for (size_t k = 0; k < sizeof truncation_bases / sizeof truncation_bases[0]; k++) {
        size_t size = 0;
        uint8_t *d = svdag_malformed_base_file(truncation_bases[k], &size);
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
                            svdag_malformed_base_name(truncation_bases[k]), n,
                            svdag_result_string(res), e.rule);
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
        uint8_t *d = svdag_malformed_base_file(truncation_bases[k], &size);
        svdag_reader *whole = NULL;
        CHECK_RESULT(svdag_reader_open_memory(d, size, NULL, &whole, NULL), SVDAG_OK);
        first_voxel v = {{0, 0, 0}, 0};
        svdag_part_info part = {.struct_size = sizeof part};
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
                svdag_result gr =
                    svdag_reader_node_at(r, 0, v.xyz[0], v.xyz[1], v.xyz[2], at, &got);
                svdag_result wr =
                    svdag_reader_node_at(whole, 0, v.xyz[0], v.xyz[1], v.xyz[2], at, &want);
                if (gr != SVDAG_OK || wr != SVDAG_OK || got.offset != want.offset ||
                    got.child_mask != want.child_mask || got.file_level != want.file_level) {
                    if (query_failures++ == 0)
                        fprintf(stderr, "%s: node_at level %u with %u levels: %s / %s\n",
                                svdag_malformed_base_name(truncation_bases[k]), at, now,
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

static void corruption_pass(svdag_malformed_base kind, const uint8_t *masks, size_t mask_count) {
    size_t size = 0;
    uint8_t *d = svdag_malformed_base_file(kind, &size);
    size_t histogram[SVDAG_RESULT_COUNT] = {0};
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
            if ((unsigned)res < SVDAG_RESULT_COUNT) histogram[res]++;
            if (res == SVDAG_OK && undetected++ < 5)
                fprintf(stderr, "%s: byte %zu ^ 0x%02x opens\n", svdag_malformed_base_name(kind), i,
                        masks[m]);
            svdag_reader_close(r);
            if (!check_memory(&count, size, "corruption")) memory++;
            d[i] ^= masks[m];
        }
    }
    printf("%s (%zu bytes, %zu masks):", svdag_malformed_base_name(kind), size, mask_count);
    for (int res = 0; res < SVDAG_RESULT_COUNT; res++)
        if (histogram[res])
            printf(" %s=%zu", svdag_result_string((svdag_result)res), histogram[res]);
    printf("\n");
    CHECK_EQ_U64(undetected, 0);
    CHECK_EQ_U64(memory, 0);
    free(d);
}

static void every_single_byte_corruption_is_detected(void) {
    static const uint8_t two[] = {0x01, 0x80};
    static const uint8_t all[] = {0x01, 0x02, 0x04, 0x08, 0x10, 0x20, 0x40, 0x80};
    corruption_pass(MALFORMED_BASE_RGB, two, 2);
    corruption_pass(MALFORMED_BASE_ZSTD, two, 2);
    corruption_pass(MALFORMED_BASE_LOD, two, 2);
    corruption_pass(MALFORMED_BASE_SMALL, all, 8);
}

/* ufbx-style: the N-th allocation fails, for every N the open makes. */
static void every_allocation_failure_is_reported_cleanly(void) {
    static const svdag_malformed_base kinds[] = {MALFORMED_BASE_RGB, MALFORMED_BASE_ZSTD,
                                                 MALFORMED_BASE_CUBE_POINTER, MALFORMED_BASE_CODED};
    for (size_t k = 0; k < sizeof kinds / sizeof kinds[0]; k++) {
        size_t size = 0;
        uint8_t *d = svdag_malformed_base_file(kinds[k], &size);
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
                                svdag_malformed_base_name(kinds[k]), streaming ? " (stream)" : "",
                                n, svdag_result_string(res));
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
        if (res)
            fprintf(stderr, "%s: %s [%s] %s\n", path, svdag_result_string(res), e.rule, e.message);
        CHECK_RESULT(res, SVDAG_OK);
        svdag_reader_close(r);
        seen++;
    }
    closedir(dir);
    CHECK(seen > 0);
}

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
    {"fuzz_seed_corpus_files_open", fuzz_seed_corpus_files_open}};

/* A catalogue case runs by its name; no name runs everything. */
int main(int argc, char **argv) {
    if (argc > 1) {
        const svdag_malformed_case *c = svdag_malformed_find(argv[1]);
        if (!c) return test_main(argc, argv, tests, sizeof tests / sizeof tests[0]);
        run_malicious(c);
        printf("%s %s\n", test_failures ? "FAIL" : "ok  ", c->name);
        return test_failures ? 1 : 0;
    }
    int status = test_main(argc, argv, tests, sizeof tests / sizeof tests[0]);
    size_t failed = 0;
    for (size_t i = 0; i < svdag_malformed_count(); i++) {
        int before = test_failures;
        run_malicious(svdag_malformed_at(i));
        if (test_failures != before) {
            failed++;
            printf("FAIL %s\n", svdag_malformed_at(i)->name);
        }
    }
    printf("%zu malicious files, %zu failed\n", svdag_malformed_count(), failed);
    return status || failed ? 1 : 0;
}
