/* What a small hostile file can make a reader hold (issue 11 item 4), and
 * what opening a real one costs (issue 13 item 4). Every allocation goes
 * through a counting allocator; the files are made here: a valid 133 KB
 * file whose four attribute streams decode to 1 GiB each, and a 128 KB
 * metadata section that decodes to 4 GiB of nothing valid. */
#define _POSIX_C_SOURCE 200809L /* mkstemp */
#include "file_patch.h"
#include "hostile_files.h"
#include "svdag_testing.h"

#include <pthread.h>
#include <unistd.h>

#define KIB ((uint64_t)1 << 10)
#define MIB ((uint64_t)1 << 20)
#define GIB ((uint64_t)1 << 30)

typedef struct counting {
    size_t live, peak, calls;
} counting;

static void *count_alloc(void *user, size_t size) {
    counting *c = user;
    uint8_t *p = malloc(size + 16);
    if (!p) return NULL;
    memcpy(p, &size, sizeof size);
    c->live += size;
    c->calls++;
    if (c->live > c->peak) c->peak = c->live;
    return p + 16;
}

static void count_free(void *user, void *ptr, size_t size) {
    counting *c = user;
    uint8_t *p = (uint8_t *)ptr - 16;
    size_t stored;
    memcpy(&stored, p, sizeof stored);
    CHECK_EQ_U64(stored, size);
    c->live -= stored;
    free(p);
}

static svdag_read_options counted(counting *c) {
    memset(c, 0, sizeof *c);
    svdag_read_options o = {.struct_size = sizeof o};
    o.allocator.alloc = count_alloc;
    o.allocator.free = count_free;
    o.allocator.user = c;
    return o;
}

/* Issue 11 item 4: 133 KB, four streams of 1 GiB. The open decodes none of
 * them (they are optional), holds a few KB, and the first use of a stream
 * is refused by the expansion bound before anything is allocated for it. */
static void four_gib_of_streams_in_133_kb_cost_nothing_until_refused(void) {
    size_t size = 0;
    uint8_t *file = hostile_cube_with_streams(10, 4, &size);
    printf("  file: %zu bytes, 4 streams of %llu bytes each\n", size,
           (unsigned long long)(32 + GIB));
    CHECK(size < 140 * KIB);
    counting c;
    svdag_read_options o = counted(&c);
    svdag_reader *r = NULL;
    svdag_error e;
    CHECK_RESULT(svdag_reader_open_memory(file, size, &o, &r, &e), SVDAG_OK);
    svdag_info info = {.struct_size = sizeof info};
    CHECK_RESULT(svdag_reader_info(r, &info), SVDAG_OK);
    CHECK_EQ_U64(info.attribute_stream_count, 4);
    CHECK_EQ_U64(info.voxel_count, GIB);
    CHECK(c.peak < 64 * KIB);
    CHECK(info.memory_used < 64 * KIB);
    for (uint32_t s = 0; s < 4; s++) {
        svdag_attribute_stream_info si = {.struct_size = sizeof si};
        CHECK_RESULT(svdag_reader_attribute_stream(r, s, &si), SVDAG_ERR_LIMIT_EXCEEDED);
        uint8_t element;
        CHECK_RESULT(svdag_reader_attribute(r, s, 0, &element, 1), SVDAG_ERR_LIMIT_EXCEEDED);
    }
    CHECK(c.peak < 64 * KIB);
    /* The detail of the refusal: the rule, and what to raise. */
    CHECK_RESULT(svdag_reader_validate(r, &e), SVDAG_ERR_LIMIT_EXCEEDED);
    CHECK(strcmp(e.rule, "LIM-001") == 0 && strstr(e.message, "max_expansion"));
    svdag_reader_close(r);
    CHECK_EQ_U64(c.live, 0);

    /* Decoded at open, the file is refused at open, as cheaply. */
    o = counted(&c);
    o.decode_optional_at_open = 1;
    CHECK_RESULT(svdag_reader_open_memory(file, size, &o, &r, &e), SVDAG_ERR_LIMIT_EXCEEDED);
    CHECK(strcmp(e.rule, "LIM-001") == 0);
    CHECK(c.peak < 64 * KIB && c.live == 0);
    /* The streaming reader keeps the compressed bytes, and no more. */
    o = counted(&c);
    CHECK_RESULT(svdag_reader_open_prefix(&o, &r), SVDAG_OK);
    CHECK_RESULT(svdag_reader_append(r, file, size, &e), SVDAG_OK);
    CHECK(svdag_reader_is_complete(r));
    CHECK(c.peak < 2 * size + 64 * KIB);
    uint8_t element;
    CHECK_RESULT(svdag_reader_attribute(r, 2, 5, &element, 1), SVDAG_ERR_LIMIT_EXCEEDED);
    svdag_reader_close(r);
    free(file);
}

/* The metadata bomb: 4 GiB of zeros in 128 KB, refused at open without
 * decoding (before, the reader spent 4 GB and seconds on it). The metadata
 * is checked at open; only the streams wait for their first use. */
static void a_metadata_bomb_is_refused_before_decoding(void) {
    size_t size = 0;
    uint8_t *file = hostile_metadata_bomb(4 * GIB, &size);
    printf("  file: %zu bytes, metadata declared as %llu bytes\n", size,
           (unsigned long long)(4 * GIB));
    CHECK(size < 160 * KIB);
    counting c;
    svdag_read_options o = counted(&c);
    svdag_reader *r = NULL;
    svdag_error e;
    CHECK_RESULT(svdag_reader_open_memory(file, size, &o, &r, &e), SVDAG_ERR_LIMIT_EXCEEDED);
    CHECK(strcmp(e.rule, "LIM-001") == 0 && strstr(e.message, "metadata"));
    CHECK(c.peak < 64 * KIB && c.live == 0);
    /* With the bound lifted for it (max_expansion = UINT32_MAX) but a total
     * below its size, it is still refused before the 4 GiB allocation. */
    o = counted(&c);
    o.max_expansion = UINT32_MAX;
    o.max_total_memory = 1 * GIB;
    CHECK_RESULT(svdag_reader_open_memory(file, size, &o, &r, &e), SVDAG_ERR_LIMIT_EXCEEDED);
    CHECK(c.peak < 64 * KIB);
    /* A validation reports it with its rule and goes on. */
    svdag_validation_summary s = {.struct_size = sizeof s};
    CHECK_RESULT(svdag_validate_memory(file, size, NULL, NULL, NULL, &s), SVDAG_ERR_LIMIT_EXCEEDED);
    CHECK_EQ_U64(s.error_count, 1);
    free(file);
}

/* The bound is a default, not a ceiling: a caller who trusts the file
 * raises it, and the stream decodes. 2^27 voxels: a 128 MiB stream in a
 * file of about 20 KB, above the 64 MiB floor. */
static void the_expansion_bound_can_be_raised(void) {
    size_t size = 0;
    uint8_t *file = hostile_cube_with_streams(9, 1, &size);
    counting c;
    svdag_read_options o = counted(&c);
    svdag_reader *r = NULL;
    svdag_error e;
    CHECK_RESULT(svdag_reader_open_memory(file, size, &o, &r, &e), SVDAG_OK);
    uint8_t element = 7;
    CHECK_RESULT(svdag_reader_attribute(r, 0, 12345, &element, 1), SVDAG_ERR_LIMIT_EXCEEDED);
    svdag_reader_close(r);
    o = counted(&c);
    o.max_expansion = UINT32_MAX;
    o.max_total_memory = 256 * MIB;
    CHECK_RESULT(svdag_reader_open_memory(file, size, &o, &r, &e), SVDAG_OK);
    CHECK_RESULT(svdag_reader_attribute(r, 0, 12345, &element, 1), SVDAG_OK);
    CHECK_EQ_U64(element, 0);
    svdag_info info = {.struct_size = sizeof info};
    CHECK_RESULT(svdag_reader_info(r, &info), SVDAG_OK);
    CHECK_EQ_U64(info.memory_used, 32 + (1ull << 27));
    svdag_reader_close(r);
    CHECK_EQ_U64(c.live, 0);
    free(file);
}

/* Optional sections are decoded once, on first use, also when many
 * threads ask at the same time. */
typedef struct first_use_job {
    const svdag_reader *r;
    uint64_t sum;
    svdag_result result;
} first_use_job;

static void *first_use_thread(void *arg) {
    first_use_job *j = arg;
    for (uint64_t i = 0; i < 2000; i++) {
        uint8_t rgb[3];
        j->result |= svdag_reader_attribute(j->r, 0, i * 7 % 3000, rgb, 3);
        j->sum += rgb[0] + rgb[1] + rgb[2];
    }
    return NULL;
}

static void concurrent_first_use_decodes_once(void) {
    uint64_t seed = 3;
    size_t n = 3000;
    uint32_t *xyz = malloc(3 * n * sizeof *xyz);
    uint8_t *rgb = malloc(3 * n);
    for (size_t i = 0; i < n; i++) {
        svdag_morton_decode(i * 5, &xyz[3 * i], &xyz[3 * i + 1], &xyz[3 * i + 2]);
        for (int k = 0; k < 3; k++) rgb[3 * i + k] = (uint8_t)test_rand(&seed);
    }
    svdag_builder_options bo = {.struct_size = sizeof bo};
    bo.depth = 8;
    bo.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(&bo, &b), SVDAG_OK);
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, xyz, rgb, n), SVDAG_OK);
    svdag_write_options w = {.struct_size = sizeof w, .codec = SVDAG_CODEC_ZSTD};
    void *data = NULL;
    size_t size = 0;
    CHECK_RESULT(svdag_builder_write_memory(b, &w, &data, &size, NULL), SVDAG_OK);
    svdag_builder_destroy(b);
    for (int round = 0; round < 20; round++) {
        counting c;
        svdag_read_options o = counted(&c);
        svdag_reader *r = NULL;
        CHECK_RESULT(svdag_reader_open_memory(data, size, &o, &r, NULL), SVDAG_OK);
        svdag_section_info si = {.struct_size = sizeof si};
        uint32_t last = 0;
        svdag_info info = {.struct_size = sizeof info};
        CHECK_RESULT(svdag_reader_info(r, &info), SVDAG_OK);
        last = info.section_count - 1;
        CHECK_RESULT(svdag_reader_section(r, last, &si), SVDAG_OK);
        CHECK(si.decoded == 0); /* the stream waits for its first use */
        size_t before = c.live;
        pthread_t threads[4];
        first_use_job jobs[4];
        for (int t = 0; t < 4; t++) {
            jobs[t] = (first_use_job){r, 0, SVDAG_OK};
            pthread_create(&threads[t], NULL, first_use_thread, &jobs[t]);
        }
        for (int t = 0; t < 4; t++) pthread_join(threads[t], NULL);
        for (int t = 0; t < 4; t++) {
            CHECK_RESULT(jobs[t].result, SVDAG_OK);
            CHECK_EQ_U64(jobs[t].sum, jobs[0].sum);
        }
        CHECK_RESULT(svdag_reader_section(r, last, &si), SVDAG_OK);
        CHECK(si.decoded != 0);
        /* Decoded once: the stream's bytes are held one time. */
        CHECK(c.live - before <= si.decoded_length + 4 * KIB);
        svdag_reader_close(r);
        CHECK_EQ_U64(c.live, 0);
    }
    svdag_buffer_free(NULL, data, size);
    free(xyz);
    free(rgb);
}

/* Issue 13 item 4: opening a zstd file with svdag_reader_open_file holds
 * the decoded sections and not the compressed ones: the peak of the
 * reader's heap while opening stays within 1.1x the decoded size (the
 * zstd window lives in zstd's own context, about 100 KB, outside this
 * allocator). */
static void opening_a_compressed_file_peaks_near_its_decoded_size(void) {
    /* A surface-like scene: a few shells, 1.5M voxels with colours. */
    size_t n = 0, capacity = 1600000;
    uint32_t *xyz = malloc(3 * capacity * sizeof *xyz);
    uint8_t *rgb = malloc(3 * capacity);
    uint64_t seed = 17;
    for (uint32_t shell = 0; shell < 3 && n < capacity; shell++) {
        double radius = 120.0 + 40.0 * shell;
        for (size_t k = 0; k < 500000 && n < capacity; k++) {
            double u = (double)(test_rand(&seed) >> 11) / 9007199254740992.0 * 2 - 1;
            double a = (double)(test_rand(&seed) >> 11) / 9007199254740992.0 * 6.283185307;
            double s = __builtin_sqrt(1 - u * u);
            xyz[3 * n] = (uint32_t)(512 + radius * s * __builtin_cos(a));
            xyz[3 * n + 1] = (uint32_t)(512 + radius * s * __builtin_sin(a));
            xyz[3 * n + 2] = (uint32_t)(512 + radius * u);
            for (int c = 0; c < 3; c++) rgb[3 * n + c] = (uint8_t)(xyz[3 * n + c] * (shell + 1));
            n++;
        }
    }
    svdag_builder_options bo = {.struct_size = sizeof bo};
    bo.depth = 10;
    bo.thread_count = 2;
    bo.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(&bo, &b), SVDAG_OK);
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, xyz, rgb, n), SVDAG_OK);
    char path[] = "/tmp/svdag_memory_XXXXXX";
    int fd = mkstemp(path);
    CHECK(fd >= 0);
    if (fd >= 0) close(fd);
    svdag_write_options w = {.struct_size = sizeof w, .codec = SVDAG_CODEC_ZSTD, .zstd_level = 3};
    svdag_error e;
    CHECK_RESULT(svdag_builder_write_file(b, &w, path, &e), SVDAG_OK);
    svdag_builder_destroy(b);
    free(xyz);
    free(rgb);
    for (int eager = 0; eager < 2; eager++) {
        counting c;
        svdag_read_options o = counted(&c);
        o.decode_optional_at_open = eager;
        svdag_reader *r = NULL;
        CHECK_RESULT(svdag_reader_open_file(path, &o, &r, &e), SVDAG_OK);
        if (!r) break;
        svdag_info info = {.struct_size = sizeof info};
        CHECK_RESULT(svdag_reader_info(r, &info), SVDAG_OK);
        uint64_t decoded = 0, file = info.file_size;
        for (uint32_t i = 0; i < info.section_count; i++) {
            svdag_section_info si = {.struct_size = sizeof si};
            CHECK_RESULT(svdag_reader_section(r, i, &si), SVDAG_OK);
            /* What the reader holds: decoded sections, and the stored
             * bytes of those not decoded yet. */
            decoded += si.decoded ? si.decoded_length : si.stored_length;
        }
        double ratio = (double)c.peak / (double)decoded;
        printf("  %s: file %llu bytes, held %llu, peak heap while opening %zu (%.3fx what it "
               "holds, %.2fx the file), after open %zu\n",
               eager ? "everything decoded at open" : "streams on first use",
               (unsigned long long)file, (unsigned long long)decoded, c.peak, ratio,
               (double)c.peak / (double)file, c.live);
        CHECK(ratio <= 1.1);
        svdag_reader_close(r);
        CHECK_EQ_U64(c.live, 0);
    }
    unlink(path);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"four_gib_of_streams_in_133_kb_cost_nothing_until_refused",
         four_gib_of_streams_in_133_kb_cost_nothing_until_refused},
        {"a_metadata_bomb_is_refused_before_decoding", a_metadata_bomb_is_refused_before_decoding},
        {"the_expansion_bound_can_be_raised", the_expansion_bound_can_be_raised},
        {"concurrent_first_use_decodes_once", concurrent_first_use_decodes_once},
        {"opening_a_compressed_file_peaks_near_its_decoded_size",
         opening_a_compressed_file_peaks_near_its_decoded_size},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
