/* Checks that an installed libsvdag works end to end from outside the tree:
 * build a few colored voxels, write them to memory, read them back, query.
 * Exits 0 on success and prints what went wrong otherwise. */
#include <stdio.h>
#include <string.h>

#include <svdag.h>

#define CHECK(call)                                                                                \
    do {                                                                                           \
        svdag_result check_result_ = (call);                                                       \
        if (check_result_ != SVDAG_OK) {                                                           \
            fprintf(stderr, "%s:%d: %s: %s\n", __FILE__, __LINE__, #call,                          \
                    svdag_result_string(check_result_));                                           \
            return 1;                                                                              \
        }                                                                                          \
    } while (0)

static int check_roundtrip(const void *data, size_t size, const uint32_t *xyz, const uint8_t *rgb,
                           size_t count) {
    svdag_reader *reader = NULL;
    svdag_error error;
    svdag_read_options read_options = {.struct_size = sizeof read_options};
    if (svdag_reader_open_memory(data, size, &read_options, &reader, &error) != SVDAG_OK) {
        fprintf(stderr, "open failed: %s [%s] %s\n", svdag_result_string(error.result), error.rule,
                error.message);
        return 1;
    }

    int failed = 0;
    svdag_info info = {.struct_size = sizeof info};
    if (svdag_reader_info(reader, &info) != SVDAG_OK || info.voxel_count != count) {
        fprintf(stderr, "expected %zu voxels in the file\n", count);
        failed = 1;
    }
    for (size_t i = 0; i < count && !failed; ++i) {
        const uint32_t *p = &xyz[3 * i];
        uint64_t index = 0;
        uint8_t color[3] = {0, 0, 0};
        if (svdag_reader_attribute_index(reader, 0, p[0], p[1], p[2], &index) != SVDAG_OK ||
            svdag_reader_attribute(reader, 0, index, color, sizeof color) != SVDAG_OK ||
            memcmp(color, &rgb[3 * i], sizeof color) != 0) {
            fprintf(stderr, "voxel (%u,%u,%u) lost its color\n", p[0], p[1], p[2]);
            failed = 1;
        }
    }
    uint8_t found = 1;
    if (!failed && (svdag_reader_contains(reader, 0, 7, 7, 7, &found) != SVDAG_OK || found)) {
        fprintf(stderr, "an empty voxel reads as set\n");
        failed = 1;
    }
    svdag_reader_close(reader);
    return failed;
}

int main(void) {
    static const uint32_t xyz[] = {0, 0, 0, 1, 2, 3, 15, 15, 15, 8, 0, 4};
    static const uint8_t rgb[] = {255, 0, 0, 0, 255, 0, 0, 0, 255, 10, 20, 30};
    const size_t count = sizeof xyz / sizeof xyz[0] / 3;

    svdag_builder_options options = {.struct_size = sizeof options};
    options.depth = 4; /* a 16^3 grid */
    options.attribute.channel_count = 3;
    options.attribute.channel_type = SVDAG_CHANNEL_U8;
    options.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;

    svdag_builder *builder = NULL;
    CHECK(svdag_builder_create(&options, &builder));
    CHECK(svdag_builder_add_voxels(builder, 0, xyz, rgb, count));

    svdag_write_options write_options = {.struct_size = sizeof write_options};
    write_options.codec = SVDAG_CODEC_ZSTD;
    void *data = NULL;
    size_t size = 0;
    svdag_error error;
    if (svdag_builder_write_memory(builder, &write_options, &data, &size, &error) != SVDAG_OK) {
        fprintf(stderr, "write failed: %s: %s\n", svdag_result_string(error.result), error.message);
        return 1;
    }
    svdag_builder_destroy(builder);

    int failed = check_roundtrip(data, size, xyz, rgb, count);
    svdag_buffer_free(&options.allocator, data, size);
    /* The library it runs with is the one it was compiled against, or a
     * later one of the same major version. */
    if (svdag_version_number() / 10000 != SVDAG_VERSION_NUMBER / 10000 ||
        svdag_version_number() < SVDAG_VERSION_NUMBER) {
        fprintf(stderr, "compiled against %d, running with %u\n", SVDAG_VERSION_NUMBER,
                (unsigned)svdag_version_number());
        failed = 1;
    }
    printf("svdag %s consumer: %s (%zu voxels, %zu bytes)\n", svdag_version_string(),
           failed ? "FAILED" : "ok", count, size);
    return failed;
}
