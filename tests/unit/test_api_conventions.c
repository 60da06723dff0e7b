/* The conventions of svdag.h that make the ABI freezable (issue 12): sized
 * structs, NULL options, 32-bit enums with names, versions, errors from
 * every write path. */
#include "svdag_testing.h"

#include <inttypes.h>

static const uint32_t two_voxels[] = {1, 2, 3, 15, 15, 15};
static const uint8_t two_colors[] = {255, 0, 0, 0, 0, 255};

static void *small_file(size_t *out_size) {
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = 4;
    o.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
    return test_build_file(&o, two_voxels, two_colors, 2, out_size);
}

/* A struct zeroed but not sized is a caller who forgot struct_size: every
 * entry point refuses it rather than guessing a layout. */
static void options_without_struct_size_are_refused(void) {
    svdag_builder_options bo;
    memset(&bo, 0, sizeof bo);
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(&bo, &b), SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(b == NULL);

    /* The colour options reached through the builder options too. */
    svdag_color_encode_options color;
    memset(&color, 0, sizeof color);
    bo.struct_size = sizeof bo;
    bo.color = &color;
    CHECK_RESULT(svdag_builder_create(&bo, &b), SVDAG_ERR_INVALID_ARGUMENT);

    size_t size = 0;
    void *file = small_file(&size);
    svdag_read_options ro;
    memset(&ro, 0, sizeof ro);
    svdag_reader *r = NULL;
    svdag_error e;
    CHECK_RESULT(svdag_reader_open_memory(file, size, &ro, &r, &e), SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(e.result == SVDAG_ERR_INVALID_ARGUMENT && strstr(e.message, "struct_size"));
    CHECK_RESULT(svdag_reader_open_prefix(&ro, &r), SVDAG_ERR_INVALID_ARGUMENT);

    CHECK_RESULT(svdag_builder_create(NULL, &b), SVDAG_OK);
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, two_voxels, NULL, 2), SVDAG_OK);
    svdag_write_options wo;
    memset(&wo, 0, sizeof wo);
    void *data = NULL;
    size_t n = 0;
    CHECK_RESULT(svdag_builder_write_memory(b, &wo, &data, &n, &e), SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(e.result == SVDAG_ERR_INVALID_ARGUMENT && e.message[0]);
    /* A geometry form this library does not know is refused, not ignored. */
    wo.struct_size = sizeof wo;
    wo.geometry = (svdag_geometry_form)2;
    CHECK_RESULT(svdag_builder_write_memory(b, &wo, &data, &n, &e), SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(strstr(e.message, "geometry form") != NULL);

    /* Info structs: the library writes nothing into an unsized one. */
    CHECK_RESULT(svdag_reader_open_memory(file, size, NULL, &r, &e), SVDAG_OK);
    svdag_info info;
    memset(&info, 0xAB, sizeof info);
    info.struct_size = 0;
    CHECK_RESULT(svdag_reader_info(r, &info), SVDAG_ERR_INVALID_ARGUMENT);
    CHECK_EQ_U64(info.file_size, 0xABABABABABABABABull);
    svdag_part_info part = {.struct_size = 8};
    CHECK_RESULT(svdag_reader_part(r, 0, &part), SVDAG_ERR_INVALID_ARGUMENT);
    svdag_reader_close(r);
    svdag_builder_destroy(b);
    free(file);
}

/* NULL options mean every default: the same file as zeroed-but-sized
 * options. */
static void null_options_mean_the_defaults(void) {
    svdag_builder *a = NULL, *b = NULL;
    svdag_builder_options sized = {.struct_size = sizeof sized};
    CHECK_RESULT(svdag_builder_create(NULL, &a), SVDAG_OK);
    CHECK_RESULT(svdag_builder_create(&sized, &b), SVDAG_OK);
    void *da = NULL, *db = NULL;
    size_t na = 0, nb = 0;
    svdag_error e;
    CHECK_RESULT(svdag_builder_add_voxels(a, 0, two_voxels, NULL, 2), SVDAG_OK);
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, two_voxels, NULL, 2), SVDAG_OK);
    svdag_write_options w = {.struct_size = sizeof w};
    CHECK_RESULT(svdag_builder_write_memory(a, NULL, &da, &na, &e), SVDAG_OK);
    CHECK_RESULT(svdag_builder_write_memory(b, &w, &db, &nb, &e), SVDAG_OK);
    CHECK(na == nb && da && db && memcmp(da, db, na) == 0);
    svdag_reader *r = NULL;
    CHECK_RESULT(svdag_reader_open_memory(da, na, NULL, &r, &e), SVDAG_OK);
    svdag_info info = {.struct_size = sizeof info};
    CHECK_RESULT(svdag_reader_info(r, &info), SVDAG_OK);
    CHECK_EQ_U64(info.depth, 10); /* the documented default depth */
    svdag_reader_close(r);
    svdag_buffer_free(NULL, da, na);
    svdag_buffer_free(NULL, db, nb);
    svdag_builder_destroy(a);
    svdag_builder_destroy(b);
}

/* A program built against a later header passes larger structs: accepted
 * when the fields this library does not know are left at their default,
 * refused when they ask for something it cannot do; info structs get the
 * unknown tail zeroed. */
static void structs_from_a_later_header_are_handled(void) {
    size_t size = 0;
    void *file = small_file(&size);
    union {
        svdag_read_options o;
        uint8_t bytes[sizeof(svdag_read_options) + 32];
    } later;
    memset(&later, 0, sizeof later);
    later.o.struct_size = (uint32_t)sizeof later;
    svdag_reader *r = NULL;
    svdag_error e;
    CHECK_RESULT(svdag_reader_open_memory(file, size, &later.o, &r, &e), SVDAG_OK);
    svdag_reader_close(r);
    r = NULL;
    later.bytes[sizeof(svdag_read_options) + 5] = 1;
    CHECK_RESULT(svdag_reader_open_memory(file, size, &later.o, &r, &e),
                 SVDAG_ERR_UNSUPPORTED_FEATURE);
    CHECK(r == NULL);

    CHECK_RESULT(svdag_reader_open_memory(file, size, NULL, &r, &e), SVDAG_OK);
    union {
        svdag_info info;
        uint8_t bytes[sizeof(svdag_info) + 24];
    } out;
    memset(&out, 0xCD, sizeof out);
    out.info.struct_size = (uint32_t)sizeof out;
    CHECK_RESULT(svdag_reader_info(r, &out.info), SVDAG_OK);
    CHECK_EQ_U64(out.info.struct_size, sizeof out);
    CHECK_EQ_U64(out.info.voxel_count, 2);
    int tail_zero = 1;
    for (size_t i = sizeof(svdag_info); i < sizeof out; i++) tail_zero &= out.bytes[i] == 0;
    CHECK(tail_zero);
    svdag_reader_close(r);
    free(file);
}

/* svdag_options_copy_in, the rule every layer applies (svdag.h): a struct
 * that has grown since its first layout, seen from both sides. An older
 * caller's smaller struct is read as far as it goes and the rest is the
 * defaults; a newer caller's larger one is read as far as this library
 * knows it; unsized and too small ones are refused; NULL is every default;
 * on failure the copy holds the defaults. */
typedef struct grown_options {
    uint32_t struct_size;
    uint32_t first;  /* the first published layout ends here */
    uint64_t second; /* added later */
} grown_options;

static void options_copy_in_applies_the_growable_rule(void) {
    const size_t first_size = SVDAG_SIZE_THROUGH(grown_options, first);
    CHECK_EQ_U64(first_size, 8);
    grown_options out;
    memset(&out, 0xAB, sizeof out);
    CHECK_RESULT(svdag_options_copy_in(NULL, first_size, sizeof out, &out), SVDAG_OK);
    CHECK(out.struct_size == sizeof out && out.first == 0 && out.second == 0);

    /* An older caller: struct_size 8, the bytes after it are not its own. */
    union {
        grown_options o;
        uint8_t bytes[sizeof(grown_options)];
    } older;
    memset(&older, 0xEE, sizeof older);
    older.o.struct_size = (uint32_t)first_size;
    older.o.first = 5;
    CHECK(!SVDAG_OPTIONS_HAS_FIELD(&older.o, grown_options, second));
    CHECK(SVDAG_OPTIONS_HAS_FIELD(&older.o, grown_options, first));
    CHECK_RESULT(svdag_options_copy_in(&older, first_size, sizeof out, &out), SVDAG_OK);
    CHECK(out.struct_size == sizeof out && out.first == 5 && out.second == 0);

    /* A newer caller: zero extra bytes accepted, the known fields read. */
    union {
        grown_options o;
        uint8_t bytes[sizeof(grown_options) + 8];
    } newer;
    memset(&newer, 0, sizeof newer);
    newer.o.struct_size = (uint32_t)sizeof newer;
    newer.o.first = 7;
    newer.o.second = 9;
    CHECK_RESULT(svdag_options_copy_in(&newer, first_size, sizeof out, &out), SVDAG_OK);
    CHECK(out.struct_size == sizeof out && out.first == 7 && out.second == 9);
    newer.bytes[sizeof(grown_options) + 7] = 1;
    CHECK_RESULT(svdag_options_copy_in(&newer, first_size, sizeof out, &out),
                 SVDAG_ERR_UNSUPPORTED_FEATURE);
    CHECK(out.struct_size == sizeof out && out.first == 0 && out.second == 0);

    /* Zeroed but not sized, and smaller than the first layout. */
    grown_options unsized;
    memset(&unsized, 0, sizeof unsized);
    unsized.first = 3;
    CHECK_RESULT(svdag_options_copy_in(&unsized, first_size, sizeof out, &out),
                 SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(out.first == 0);
    unsized.struct_size = 4;
    CHECK_RESULT(svdag_options_copy_in(&unsized, first_size, sizeof out, &out),
                 SVDAG_ERR_INVALID_ARGUMENT);
}

/* Every value of every enum has its own name; other values are "unknown". */
static void every_enum_value_has_a_name(void) {
    /* counter mode, attribute mode, channel type, semantic, codec, colour
     * codec, metric, severity, geometry form */
    const char *names[9][8];
    uint32_t counts[9] = {3, 2, 3, 5, 2, 4, 2, 3, 2};
    for (uint32_t v = 0; v < 8; v++) {
        names[0][v] = svdag_counter_mode_name((svdag_counter_mode)v);
        names[1][v] = svdag_attribute_mode_name((svdag_attribute_mode)v);
        names[2][v] = svdag_channel_type_name((svdag_channel_type)v);
        names[3][v] = svdag_semantic_name((svdag_semantic)v);
        names[4][v] = svdag_codec_name((svdag_codec)v);
        names[5][v] = svdag_color_codec_name((svdag_color_codec)v);
        names[6][v] = svdag_color_metric_name((svdag_color_metric)v);
        names[7][v] = svdag_severity_name((svdag_severity)v);
        names[8][v] = svdag_geometry_form_name((svdag_geometry_form)v);
    }
    for (int e = 0; e < 9; e++) {
        for (uint32_t v = 0; v < 8; v++) {
            if (v < counts[e]) {
                CHECK(strcmp(names[e][v], "unknown") != 0);
                for (uint32_t w = 0; w < v; w++) CHECK(strcmp(names[e][v], names[e][w]) != 0);
            } else {
                CHECK(strcmp(names[e][v], "unknown") == 0);
            }
        }
    }
    CHECK(strcmp(svdag_counter_mode_name(SVDAG_COUNTERS_FORCE32), "unknown") == 0);
    CHECK(strcmp(svdag_color_codec_name(SVDAG_COLOR_NATIVE), "native") == 0);
    CHECK(strcmp(svdag_severity_name(SVDAG_SEVERITY_WARNING), "warning") == 0);
    CHECK(strcmp(svdag_geometry_form_name(SVDAG_GEOMETRY_TRANSPORT), "transport") == 0);
    for (int r = 0; r < SVDAG_RESULT_COUNT; r++)
        CHECK(strcmp(svdag_result_string((svdag_result)r), "unknown result") != 0);
    CHECK(strcmp(svdag_result_string((svdag_result)SVDAG_RESULT_COUNT), "unknown result") == 0);
}

/* The library's version and the format's are separate numbers. */
static void library_and_format_versions_are_kept_apart(void) {
    CHECK_EQ_U64(svdag_version_number(), SVDAG_VERSION_NUMBER);
    char expect[32];
    snprintf(expect, sizeof expect, "%d.%d.%d", SVDAG_VERSION_MAJOR, SVDAG_VERSION_MINOR,
             SVDAG_VERSION_PATCH);
    CHECK(strcmp(svdag_version_string(), expect) == 0);
    CHECK_EQ_U64(svdag_format_version_number(),
                 SVDAG_FORMAT_VERSION_MAJOR * 100 + SVDAG_FORMAT_VERSION_MINOR);
    size_t size = 0;
    uint8_t *file = small_file(&size);
    /* The header's version fields (spec 3) are the format's. */
    CHECK_EQ_U64(file[10] | file[11] << 8, SVDAG_FORMAT_VERSION_MAJOR);
    CHECK_EQ_U64(file[12] | file[13] << 8, SVDAG_FORMAT_VERSION_MINOR);
    svdag_reader *r = NULL;
    CHECK_RESULT(svdag_reader_open_memory(file, size, NULL, &r, NULL), SVDAG_OK);
    svdag_info info = {.struct_size = sizeof info};
    CHECK_RESULT(svdag_reader_info(r, &info), SVDAG_OK);
    CHECK_EQ_U64(info.format_version_major, SVDAG_FORMAT_VERSION_MAJOR);
    CHECK_EQ_U64(info.format_version_minor, SVDAG_FORMAT_VERSION_MINOR);
    svdag_reader_close(r);
    free(file);
}

/* svdag_builder_write_memory fills an svdag_error as write_file does. */
static void write_memory_reports_an_error(void) {
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(NULL, &b), SVDAG_OK);
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, two_voxels, NULL, 2), SVDAG_OK);
    svdag_write_options w = {.struct_size = sizeof w, .codec = (svdag_codec)5};
    void *data = (void *)&w;
    size_t size = 1;
    svdag_error e;
    memset(&e, 0, sizeof e);
    CHECK_RESULT(svdag_builder_write_memory(b, &w, &data, &size, &e), SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(data == NULL && size == 0);
    CHECK(e.result == SVDAG_ERR_INVALID_ARGUMENT && strcmp(e.rule, "DIR-004") == 0 &&
          strstr(e.message, "codec"));
    svdag_builder_destroy(b);

    /* A transform that does not scale by the voxel size [META-005]: the
     * write names the rule, in memory as on disk. */
    CHECK_RESULT(svdag_builder_create(NULL, &b), SVDAG_OK);
    CHECK_RESULT(svdag_builder_set_metadata(b, "svdag.voxel_size", "2 2 2"), SVDAG_OK);
    CHECK_RESULT(
        svdag_builder_set_metadata(b, "svdag.transform", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1"),
        SVDAG_OK);
    memset(&e, 0, sizeof e);
    CHECK_RESULT(svdag_builder_write_memory(b, NULL, &data, &size, &e), SVDAG_ERR_METADATA);
    CHECK(strcmp(e.rule, "META-005") == 0);
    svdag_builder_destroy(b);
}

/* svdag_reader_contains and svdag_reader_contains_batch write the same
 * type: 0/1 bytes. */
static void contains_and_contains_batch_give_the_same_answers(void) {
    size_t size = 0;
    void *file = small_file(&size);
    svdag_reader *r = NULL;
    CHECK_RESULT(svdag_reader_open_memory(file, size, NULL, &r, NULL), SVDAG_OK);
    const uint32_t points[] = {1, 2, 3, 0, 0, 0, 15, 15, 15, 15, 15, 14};
    uint8_t batch[4] = {7, 7, 7, 7};
    CHECK_RESULT(svdag_reader_contains_batch(r, 0, points, 4, batch), SVDAG_OK);
    for (int i = 0; i < 4; i++) {
        uint8_t one = 7;
        CHECK_RESULT(
            svdag_reader_contains(r, 0, points[3 * i], points[3 * i + 1], points[3 * i + 2], &one),
            SVDAG_OK);
        CHECK_EQ_U64(one, batch[i]);
        CHECK(one == (i == 0 || i == 2));
    }
    svdag_reader_close(r);
    free(file);
}

/* The per-level figures left svdag_build_stats for svdag_builder_level,
 * which reports what svdag_reader_level reports for the written file. */
static void builder_levels_match_the_written_file(void) {
    uint64_t seed = 5;
    size_t n = 3000;
    uint32_t *xyz = malloc(3 * n * sizeof *xyz);
    for (size_t i = 0; i < 3 * n; i++) xyz[i] = (uint32_t)(test_rand(&seed) % 256);
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = 8;
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, xyz, NULL, n), SVDAG_OK);
    void *data = NULL;
    size_t size = 0;
    CHECK_RESULT(svdag_builder_write_memory(b, NULL, &data, &size, NULL), SVDAG_OK);
    svdag_build_stats st = {.struct_size = sizeof st};
    CHECK_RESULT(svdag_builder_stats(b, &st), SVDAG_OK);
    CHECK_EQ_U64(st.level_count, 7);
    CHECK_EQ_U64(st.part_count, 1);
    svdag_reader *r = NULL;
    CHECK_RESULT(svdag_reader_open_memory(data, size, NULL, &r, NULL), SVDAG_OK);
    uint64_t words = 0;
    for (uint32_t l = 0; l < st.level_count; l++) {
        svdag_level_info built = {.struct_size = sizeof built};
        svdag_level_info read = {.struct_size = sizeof read};
        CHECK_RESULT(svdag_builder_level(b, l, &built), SVDAG_OK);
        CHECK_RESULT(svdag_reader_level(r, l, &read), SVDAG_OK);
        CHECK_EQ_U64(built.node_count, read.node_count);
        CHECK_EQ_U64(built.word_count, read.word_count);
        CHECK_EQ_U64(built.overflow_count, read.overflow_count);
        CHECK_EQ_U64(built.bytes, read.bytes);
        words += read.word_count;
    }
    CHECK_EQ_U64(4 * words + 16 * st.counter_overflow_count, st.dag_bytes);
    svdag_level_info none = {.struct_size = sizeof none};
    CHECK_RESULT(svdag_builder_level(b, st.level_count, &none), SVDAG_ERR_NOT_FOUND);
    svdag_reader_close(r);
    svdag_buffer_free(NULL, data, size);
    svdag_builder_destroy(b);
    free(xyz);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"options_without_struct_size_are_refused", options_without_struct_size_are_refused},
        {"null_options_mean_the_defaults", null_options_mean_the_defaults},
        {"structs_from_a_later_header_are_handled", structs_from_a_later_header_are_handled},
        {"every_enum_value_has_a_name", every_enum_value_has_a_name},
        {"library_and_format_versions_are_kept_apart", library_and_format_versions_are_kept_apart},
        {"write_memory_reports_an_error", write_memory_reports_an_error},
        {"contains_and_contains_batch_give_the_same_answers",
         contains_and_contains_batch_give_the_same_answers},
        {"builder_levels_match_the_written_file", builder_levels_match_the_written_file},
        {"options_copy_in_applies_the_growable_rule", options_copy_in_applies_the_growable_rule},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
