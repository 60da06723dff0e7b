/* The reader of svdag_reader_open_file against the one of
 * svdag_reader_open_memory: what it keeps of sections it does not know,
 * the zstd frames it accepts, and lazy decoding beside validation on
 * other threads. */
#define _POSIX_C_SOURCE 200809L
#define SVDAG_EXPERIMENTAL
#include "svdag.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "file_patch.h"
#include "malformed_catalogue.h"
#include "svdag_testing.h"

enum {
    PRIVATE_SECTION = 0x8000
};

/* A coloured file, its sections zstd-compressed or not: voxels at every
 * third Morton code, or (scattered) at random, which leaves little to
 * share and makes large levels. */
static void *coloured_file(size_t n, int scattered, svdag_codec codec, size_t *out_size) {
    uint64_t seed = 9;
    uint32_t *xyz = malloc(3 * n * sizeof *xyz);
    uint8_t *rgb = malloc(3 * n);
    for (size_t i = 0; i < n; i++) {
        uint64_t code = scattered ? test_rand(&seed) >> 37 : i * 3;
        svdag_morton_decode(code, &xyz[3 * i], &xyz[3 * i + 1], &xyz[3 * i + 2]);
        for (int k = 0; k < 3; k++) rgb[3 * i + k] = (uint8_t)test_rand(&seed);
    }
    svdag_builder_options bo = {.struct_size = sizeof bo};
    bo.depth = 9;
    bo.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
    svdag_builder *b = NULL;
    void *data = NULL;
    *out_size = 0;
    CHECK_RESULT(svdag_builder_create(&bo, &b), SVDAG_OK);
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, xyz, rgb, n), SVDAG_OK);
    svdag_write_options w = {.struct_size = sizeof w, .codec = codec};
    CHECK_RESULT(svdag_builder_write_memory(b, &w, &data, out_size, NULL), SVDAG_OK);
    svdag_builder_destroy(b);
    free(xyz);
    free(rgb);
    return data;
}

static char *write_temp(const void *data, size_t size) {
    char *path = malloc(64);
    snprintf(path, 64, "/tmp/svdag-file-reader-XXXXXX");
    int fd = mkstemp(path);
    CHECK(fd >= 0);
    CHECK(write(fd, data, size) == (ssize_t)size);
    close(fd);
    return path;
}

static const patch_section *find_type(const patch_file *f, uint32_t type) {
    for (uint32_t i = 0; i < f->count; i++)
        if (f->sections[i].type == type) return &f->sections[i];
    return NULL;
}

/* A re-encode of a reader from open_file keeps what one from open_memory
 * keeps: an unknown optional section byte for byte [DIR-006], and zstd
 * sections compressed (they were written back raw, and the private
 * section dropped, when open_file stopped holding the whole file). */
static void reencode_of_a_file_reader_keeps_unknown_sections_and_zstd(void) {
    size_t size;
    void *base = coloured_file(4000, 0, SVDAG_CODEC_ZSTD, &size);
    patch_file f;
    CHECK(patch_parse(&f, base, size) == 0);
    static const uint8_t secret[] = "a private section another tool wrote";
    patch_insert(&f, f.count, PRIVATE_SECTION, 0, 7, secret, sizeof secret);
    size_t with_size;
    uint8_t *with = patch_serialize(&f, &with_size);
    patch_free(&f);
    char *path = write_temp(with, with_size);
    svdag_reader *r = NULL;
    svdag_error e;
    CHECK_RESULT(svdag_reader_open_file(path, NULL, &r, &e), SVDAG_OK);
    svdag_reencode_options o = {.struct_size = sizeof o, .zstd = 1, .zstd_level = 3};
    void *out = NULL;
    size_t out_size = 0;
    CHECK_RESULT(svdag_reencode_memory(r, &o, &out, &out_size, &e), SVDAG_OK);
    svdag_reader_close(r);
    patch_file g;
    CHECK(out && patch_parse(&g, out, out_size) == 0);
    const patch_section *kept = find_type(&g, PRIVATE_SECTION);
    CHECK(kept && kept->length == sizeof secret && kept->param == 7 &&
          memcmp(kept->bytes, secret, sizeof secret) == 0);
    /* Every section the input holds zstd-compressed comes out so. */
    patch_file in;
    CHECK(patch_parse(&in, with, with_size) == 0);
    uint32_t compressed = 0;
    for (uint32_t i = 0; i < in.count; i++) {
        if (in.sections[i].codec != 1) continue;
        compressed++;
        int j = patch_find(&g, in.sections[i].type, in.sections[i].param);
        CHECK(j >= 0 && g.sections[j].codec == 1);
    }
    CHECK(compressed > 0);
    patch_free(&in);
    patch_free(&g);
    /* And the output answers as the input does. */
    svdag_reader *a = NULL, *b = NULL;
    CHECK_RESULT(svdag_reader_open_memory(with, with_size, NULL, &a, NULL), SVDAG_OK);
    CHECK_RESULT(svdag_reader_open_memory(out, out_size, NULL, &b, NULL), SVDAG_OK);
    for (uint64_t i = 0; a && b && i < 4000; i += 97) {
        uint8_t x[3], y[3];
        CHECK_RESULT(svdag_reader_attribute(a, 0, i, x, 3), SVDAG_OK);
        CHECK_RESULT(svdag_reader_attribute(b, 0, i, y, 3), SVDAG_OK);
        CHECK(memcmp(x, y, 3) == 0);
    }
    svdag_reader_close(a);
    svdag_reader_close(b);
    svdag_buffer_free(NULL, out, out_size);
    unlink(path);
    free(path);
    free(with);
    free(base);
}

/* A zstd frame of raw blocks that declares a 1 GiB window (Window_Descriptor
 * exponent 20) and its content size, as zstd --long=30 may write. */
static uint8_t *long_window_frame(const uint8_t *content, size_t n, size_t *out_size) {
    size_t blocks = n / (128u << 10) + 1;
    uint8_t *f = malloc(10 + 3 * blocks + n), *p = f;
    patch_put32(p, 0xFD2FB528u);
    p[4] = 0x80; /* 4-byte Frame_Content_Size, no single segment, no checksum */
    p[5] = 20 << 3;
    patch_put32(p + 6, (uint32_t)n);
    p += 10;
    size_t at = 0;
    do {
        size_t len = n - at < (128u << 10) ? n - at : (128u << 10);
        uint32_t last = at + len == n;
        uint32_t h = last | 0u << 1 | (uint32_t)len << 3; /* raw block */
        p[0] = (uint8_t)h;
        p[1] = (uint8_t)(h >> 8);
        p[2] = (uint8_t)(h >> 16);
        memcpy(p + 3, content + at, len);
        p += 3 + len;
        at += len;
    } while (at < n);
    *out_size = (size_t)(p - f);
    return f;
}

/* [DIR-003] a zstd section is whatever frame its Window_Descriptor says:
 * open_file (a streaming decode) took only zstd's default window limit
 * of 2^27 and refused what open_memory accepts. */
static void a_long_window_zstd_section_opens_from_a_file_as_from_memory(void) {
    size_t size;
    void *plain = coloured_file(200000, 1, SVDAG_CODEC_NONE, &size);
    size_t plain_size = size;
    patch_file f;
    CHECK(patch_parse(&f, plain, plain_size) == 0);
    /* The largest level: a frame longer than one read of the file reader
     * (128 KiB), which zstd decodes as a stream, not in one go. */
    int level = -1;
    for (uint32_t i = 0; i < f.count; i++)
        if (f.sections[i].type == PATCH_GEOMETRY_LEVEL && f.sections[i].codec == 0 &&
            (level < 0 || f.sections[i].length > f.sections[level].length))
            level = (int)i;
    CHECK(level >= 0 && f.sections[level].length > (256u << 10));
    patch_section *s = &f.sections[level];
    size_t frame_size;
    uint8_t *frame = long_window_frame(s->bytes, s->length, &frame_size);
    s->decoded_length = s->length;
    free(s->bytes);
    s->bytes = frame;
    s->length = frame_size;
    s->codec = 1;
    /* [CONT-030] a file with a zstd section says so (feature bit 3). */
    patch_put64(f.header + PATCH_HDR_REQUIRED_FEATURES,
                patch_get64(f.header + PATCH_HDR_REQUIRED_FEATURES) | 1u << 3);
    size_t size2;
    uint8_t *file = patch_serialize(&f, &size2);
    patch_free(&f);
    svdag_reader *m = NULL, *d = NULL;
    svdag_error e;
    CHECK_RESULT(svdag_reader_open_memory(file, size2, NULL, &m, &e), SVDAG_OK);
    char *path = write_temp(file, size2);
    CHECK_RESULT(svdag_reader_open_file(path, NULL, &d, &e), SVDAG_OK);
    if (!d) fprintf(stderr, "open_file: %s [%s]\n", e.message, e.rule);
    uint64_t seed = 77;
    for (uint32_t i = 0; m && d && i < 2000; i++) {
        uint32_t x, y, z;
        svdag_morton_decode(test_rand(&seed) >> 37, &x, &y, &z);
        uint8_t a = 0, b = 0;
        CHECK_RESULT(svdag_reader_contains(m, 0, x, y, z, &a), SVDAG_OK);
        CHECK_RESULT(svdag_reader_contains(d, 0, x, y, z, &b), SVDAG_OK);
        CHECK(a == b);
    }
    svdag_reader_close(m);
    svdag_reader_close(d);
    unlink(path);
    free(path);
    free(file);
    svdag_buffer_free(NULL, plain, plain_size);
}

typedef struct decode_job {
    const svdag_reader *r;
    svdag_result result;
} decode_job;

static void *decode_thread(void *arg) {
    decode_job *j = arg;
    uint8_t rgb[3];
    j->result = svdag_reader_attribute(j->r, 0, 5, rgb, 3);
    return NULL;
}

/* svdag_reader_validate is a query and runs beside the others: it hashed
 * a zstd section's stored copy while a first use on another thread
 * decoded that section and freed the copy (a use after free that
 * AddressSanitizer reports in the sanitizer build). Many rounds, since
 * the overlap is a matter of timing. */
static void validation_beside_a_first_use_on_another_thread(void) {
    size_t size;
    void *data = coloured_file(60000, 0, SVDAG_CODEC_ZSTD, &size);
    char *path = write_temp(data, size);
    for (int round = 0; round < 40; round++) {
        svdag_reader *r = NULL;
        CHECK_RESULT(svdag_reader_open_file(path, NULL, &r, NULL), SVDAG_OK);
        if (!r) break;
        decode_job job = {r, SVDAG_OK};
        pthread_t t;
        pthread_create(&t, NULL, decode_thread, &job);
        svdag_section_info si = {.struct_size = sizeof si};
        for (uint32_t i = 0; i < 3; i++) {
            CHECK_RESULT(svdag_reader_validate(r, NULL), SVDAG_OK);
            CHECK_RESULT(svdag_reader_section(r, 0, &si), SVDAG_OK);
        }
        pthread_join(t, NULL);
        CHECK_RESULT(job.result, SVDAG_OK);
        svdag_reader_close(r);
    }
    unlink(path);
    free(path);
    free(data);
}

/* How each open path sees one file, the stream after a skipped chunk
 * index [CHK-001], [DIR-004]: listed, not decodable, its decodes refused
 * as a codec this build lacks, the rest of the file read. */
static void check_stream_behind_a_skipped_index(const svdag_reader *r, const char *how) {
    svdag_info info = {.struct_size = sizeof info};
    CHECK_RESULT(svdag_reader_info(r, &info), SVDAG_OK);
    CHECK_EQ_U64(info.attribute_stream_count, 1);
    svdag_attribute_stream_info si = {.struct_size = sizeof si};
    CHECK_RESULT(svdag_reader_attribute_stream(r, 0, &si), SVDAG_OK);
    CHECK_EQ_U64(si.decodable, 0);
    CHECK_EQ_U64(si.color_codec, SVDAG_COLOR_NATIVE);
    uint8_t rgb[3];
    CHECK_RESULT(svdag_reader_attribute(r, 0, 0, rgb, sizeof rgb), SVDAG_ERR_UNSUPPORTED_CODEC);
    uint64_t index = 0;
    CHECK_RESULT(svdag_reader_attribute_range(r, 0, 0, 1, rgb, sizeof rgb),
                 SVDAG_ERR_UNSUPPORTED_CODEC);
    CHECK_RESULT(svdag_reader_attribute_batch(r, 0, &index, 1, rgb, sizeof rgb),
                 SVDAG_ERR_UNSUPPORTED_CODEC);
    svdag_error why;
    CHECK_RESULT(svdag_reader_check_stream(r, 0, &why), SVDAG_ERR_UNSUPPORTED_CODEC);
    CHECK(strcmp(why.rule, "DIR-004") == 0);
    test_voxel_list v = {0};
    CHECK_RESULT(svdag_reader_foreach_voxel(r, 0, test_collect_voxels, &v), SVDAG_OK);
    CHECK_EQ_U64(v.n, info.voxel_count);
    test_voxel_list_free(&v);
    svdag_error e;
    CHECK_RESULT(svdag_reader_validate(r, &e), SVDAG_OK);
    if (e.result) fprintf(stderr, "%s: [%s] %s\n", how, e.rule, e.message);
}

static void a_stream_behind_a_skipped_chunk_index_is_listed_not_decodable(void) {
    const svdag_malformed_case *c =
        svdag_malformed_find("chunk_index_with_an_unknown_codec_is_skipped_with_its_stream");
    CHECK(c != NULL);
    if (!c) return;
    size_t size = 0;
    svdag_read_options limits;
    uint8_t *d = svdag_malformed_make(c, &size, &limits);
    for (int eager = 0; eager <= 1; eager++) {
        svdag_read_options o = {.struct_size = sizeof o};
        o.decode_optional_at_open = eager;
        svdag_reader *r = NULL;
        svdag_error e;
        CHECK_RESULT(svdag_reader_open_memory(d, size, &o, &r, &e), SVDAG_OK);
        if (!r) fprintf(stderr, "open_memory: [%s] %s\n", e.rule, e.message);
        if (r) check_stream_behind_a_skipped_index(r, "open_memory");
        svdag_reader_close(r);
        char *path = write_temp(d, size);
        r = NULL;
        CHECK_RESULT(svdag_reader_open_file(path, &o, &r, &e), SVDAG_OK);
        if (r) check_stream_behind_a_skipped_index(r, "open_file");
        svdag_reader_close(r);
        unlink(path);
        free(path);
        r = NULL;
        CHECK_RESULT(svdag_reader_open_prefix(&o, &r), SVDAG_OK);
        for (size_t at = 0; r && at < size; at += 1000)
            CHECK_RESULT(svdag_reader_append(r, d + at, size - at < 1000 ? size - at : 1000, &e),
                         SVDAG_OK);
        CHECK(r && svdag_reader_is_complete(r));
        if (r && svdag_reader_is_complete(r)) check_stream_behind_a_skipped_index(r, "prefix");
        svdag_reader_close(r);
    }
    free(d);
}

/* A prefix that holds a stream it cannot read (a section codec no reader
 * knows [DIR-004]) says so, as the complete file does: the stream will
 * not become readable, so it is not "not available" (that meant a stream
 * still to come, and the answer changed once the file was complete). */
static void a_prefix_tells_an_unreadable_stream_from_one_to_come(void) {
    const svdag_malformed_case *c =
        svdag_malformed_find("chunked_stream_with_an_unknown_codec_is_skipped_with_its_index");
    CHECK(c != NULL);
    if (!c) return;
    size_t size = 0;
    svdag_read_options limits;
    uint8_t *d = svdag_malformed_make(c, &size, &limits);
    patch_file f;
    CHECK(patch_parse(&f, d, size) == 0);
    free(d);
    /* Something after the stream, so that a prefix can hold it whole. */
    static const uint8_t later[64] = {7};
    patch_insert(&f, f.count, PRIVATE_SECTION, 0, 0, later, sizeof later);
    d = patch_serialize(&f, &size);
    patch_free(&f);
    svdag_reader *r = NULL;
    CHECK_RESULT(svdag_reader_open_prefix(NULL, &r), SVDAG_OK);
    CHECK_RESULT(svdag_reader_append(r, d, size - sizeof later, NULL), SVDAG_OK);
    CHECK(!svdag_reader_is_complete(r));
    svdag_attribute_stream_info si = {.struct_size = sizeof si};
    CHECK_RESULT(svdag_reader_attribute_stream(r, 0, &si), SVDAG_OK);
    CHECK_EQ_U64(si.decodable, 0);
    uint8_t rgb[3];
    CHECK_RESULT(svdag_reader_attribute(r, 0, 0, rgb, sizeof rgb), SVDAG_ERR_UNSUPPORTED_CODEC);
    svdag_error why;
    CHECK_RESULT(svdag_reader_check_stream(r, 0, &why), SVDAG_ERR_UNSUPPORTED_CODEC);
    /* A stream that has not arrived is still not available. */
    svdag_reader *early = NULL;
    CHECK_RESULT(svdag_reader_open_prefix(NULL, &early), SVDAG_OK);
    CHECK_RESULT(svdag_reader_append(early, d, size - 2 * sizeof later - 256, NULL), SVDAG_OK);
    CHECK_RESULT(svdag_reader_attribute_stream(early, 0, &si), SVDAG_ERR_NOT_AVAILABLE);
    CHECK_RESULT(svdag_reader_check_stream(early, 0, &why), SVDAG_ERR_NOT_AVAILABLE);
    CHECK_RESULT(svdag_reader_append(r, d + size - sizeof later, sizeof later, NULL), SVDAG_OK);
    CHECK(svdag_reader_is_complete(r));
    CHECK_RESULT(svdag_reader_attribute(r, 0, 0, rgb, sizeof rgb), SVDAG_ERR_UNSUPPORTED_CODEC);
    svdag_reader_close(early);
    svdag_reader_close(r);
    free(d);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"reencode_of_a_file_reader_keeps_unknown_sections_and_zstd",
         reencode_of_a_file_reader_keeps_unknown_sections_and_zstd},
        {"a_long_window_zstd_section_opens_from_a_file_as_from_memory",
         a_long_window_zstd_section_opens_from_a_file_as_from_memory},
        {"validation_beside_a_first_use_on_another_thread",
         validation_beside_a_first_use_on_another_thread},
        {"a_stream_behind_a_skipped_chunk_index_is_listed_not_decodable",
         a_stream_behind_a_skipped_chunk_index_is_listed_not_decodable},
        {"a_prefix_tells_an_unreadable_stream_from_one_to_come",
         a_prefix_tells_an_unreadable_stream_from_one_to_come},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
