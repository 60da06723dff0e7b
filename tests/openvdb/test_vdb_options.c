/* The options structs of svdag_openvdb.h through its C API: they grow as
 * svdag.h's do ("Growable structs"), and the write options of a conversion
 * to .svdag are the caller's own libsvdag struct, by pointer. A small
 * .svdag written here goes to .vdb and back; no shared data is needed. */
#include <string.h>
#include <unistd.h>

#include "svdag_openvdb.h"
#include "svdag_testing.h"

#define WORK SVDAG_TEST_WORK

/* A newer caller's struct: this header's, then a field this library lacks. */
#define GROWN(type)                                                                                \
    struct {                                                                                       \
        type options;                                                                              \
        uint64_t later_option;                                                                     \
    }

static const size_t voxel_count = 300;

/* A coloured .svdag of voxel_count clustered voxels at 64^3 in WORK. */
static int write_source(const char *path) {
    uint64_t seed = 7;
    uint32_t *xyz = test_clustered_voxels(&seed, 6, voxel_count, 50);
    uint8_t *rgb = calloc(voxel_count, 3);
    CHECK(xyz && rgb);
    if (!xyz || !rgb) return 0;
    for (size_t i = 0; i < 3 * voxel_count; i++) rgb[i] = (uint8_t)(i * 37);
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = 6;
    o.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
    size_t size = 0;
    void *data = test_build_file(&o, xyz, rgb, voxel_count, &size);
    free(xyz);
    free(rgb);
    CHECK(data != NULL);
    if (!data) return 0;
    FILE *f = fopen(path, "wb");
    CHECK(f != NULL);
    int ok = f && fwrite(data, 1, size, f) == size;
    if (f) fclose(f);
    free(data);
    return ok;
}

/* The voxels of an .svdag file, or 0 when it does not open. */
static uint64_t voxels_of(const char *path) {
    svdag_reader *reader = NULL;
    svdag_error e;
    if (svdag_reader_open_file(path, NULL, &reader, &e) != SVDAG_OK) return 0;
    svdag_info info = {.struct_size = sizeof info};
    uint64_t n = svdag_reader_info(reader, &info) == SVDAG_OK ? info.voxel_count : 0;
    svdag_reader_close(reader);
    return n;
}

static void options_are_sized_by_the_caller(void) {
    const char *source = WORK "/sized_source.svdag";
    const char *vdb = WORK "/sized.vdb";
    const char *back = WORK "/sized_back.svdag";
    if (!write_source(source)) return;
    /* Clustered voxels may repeat: the unique ones. */
    const uint64_t unique = voxels_of(source);
    CHECK(unique > 0 && unique <= voxel_count);
    svdag_error e;
    memset(&e, 0, sizeof e);
    svdag_vdb_convert_stats stats;

    /* .svdag -> .vdb */
    unlink(vdb);
    svdag_vdb_from_svdag_options to_vdb_zeroed;
    memset(&to_vdb_zeroed, 0, sizeof to_vdb_zeroed);
    CHECK_RESULT(svdag_vdb_from_svdag_file(source, vdb, &to_vdb_zeroed, &stats, &e),
                 SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(strstr(e.message, "svdag_vdb_from_svdag_options.struct_size") != NULL);
    CHECK(access(vdb, F_OK) != 0);
    GROWN(svdag_vdb_from_svdag_options) to_vdb;
    memset(&to_vdb, 0, sizeof to_vdb);
    svdag_vdb_from_svdag_options_init(&to_vdb.options);
    to_vdb.options.struct_size = (uint32_t)sizeof to_vdb;
    to_vdb.options.grid_name = "sized";
    to_vdb.later_option = 1;
    CHECK_RESULT(svdag_vdb_from_svdag_file(source, vdb, &to_vdb.options, &stats, &e),
                 SVDAG_ERR_UNSUPPORTED_FEATURE);
    to_vdb.later_option = 0;
    CHECK_RESULT(svdag_vdb_from_svdag_file(source, vdb, &to_vdb.options, &stats, &e), SVDAG_OK);
    CHECK_EQ_U64(stats.voxel_count, unique);

    /* .vdb -> .svdag */
    unlink(back);
    svdag_vdb_to_svdag_options to_svdag_zeroed;
    memset(&to_svdag_zeroed, 0, sizeof to_svdag_zeroed);
    CHECK_RESULT(svdag_vdb_to_svdag(vdb, back, &to_svdag_zeroed, &stats, &e),
                 SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(strstr(e.message, "svdag_vdb_to_svdag_options.struct_size") != NULL);
    CHECK(access(back, F_OK) != 0);
    GROWN(svdag_vdb_to_svdag_options) to_svdag;
    memset(&to_svdag, 0, sizeof to_svdag);
    svdag_vdb_to_svdag_options_init(&to_svdag.options);
    to_svdag.options.struct_size = (uint32_t)sizeof to_svdag;
    to_svdag.options.grid_name = "sized"; /* read from the larger struct */
    to_svdag.later_option = 1;
    CHECK_RESULT(svdag_vdb_to_svdag(vdb, back, &to_svdag.options, &stats, &e),
                 SVDAG_ERR_UNSUPPORTED_FEATURE);
    to_svdag.later_option = 0;
    /* The write options are libsvdag's, checked by libsvdag's rule. */
    svdag_write_options write;
    memset(&write, 0, sizeof write);
    to_svdag.options.write = &write;
    CHECK_RESULT(svdag_vdb_to_svdag(vdb, back, &to_svdag.options, &stats, &e),
                 SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(access(back, F_OK) != 0);
    write.struct_size = sizeof write;
    write.codec = SVDAG_CODEC_ZSTD;
    CHECK_RESULT(svdag_vdb_to_svdag(vdb, back, &to_svdag.options, &stats, &e), SVDAG_OK);
    CHECK_EQ_U64(stats.voxel_count, unique);
    CHECK_EQ_U64(voxels_of(back), unique);
    /* NULL write options: libsvdag's defaults (no zstd), a larger file. */
    const char *plain = WORK "/sized_plain.svdag";
    to_svdag.options.write = NULL;
    CHECK_RESULT(svdag_vdb_to_svdag(vdb, plain, &to_svdag.options, &stats, &e), SVDAG_OK);
    size_t zstd_size = 0, plain_size = 0;
    free(test_read_file(back, &zstd_size));
    free(test_read_file(plain, &plain_size));
    CHECK(zstd_size > 0 && plain_size > zstd_size);
    /* NULL options: every default. */
    CHECK_RESULT(svdag_vdb_to_svdag(vdb, plain, NULL, &stats, &e), SVDAG_OK);
    CHECK_EQ_U64(voxels_of(plain), unique);
    unlink(source);
    unlink(vdb);
    unlink(back);
    unlink(plain);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"options_are_sized_by_the_caller", options_are_sized_by_the_caller},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof *tests);
}
