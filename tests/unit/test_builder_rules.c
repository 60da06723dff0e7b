/* Issue 11 item 8: the builder refuses every input a reader would refuse
 * in the file, so it never writes one nobody can open. Each case checks
 * both halves: the builder says no, and the same value put into a valid
 * file (with file_patch, which knows the layout from the spec alone) makes
 * that file unreadable, or, where the spec tells readers to tolerate it,
 * flagged by the validator. */
#include "file_patch.h"
#include "svdag_testing.h"

/* A valid file with one metadata entry (key "abcd", value "wxyz") and an
 * RGB stream. */
static uint8_t *valid_file(size_t *out_size) {
    const uint32_t xyz[] = {1, 2, 3, 7, 7, 7};
    const uint8_t rgb[] = {1, 2, 3, 4, 5, 6};
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = 3;
    o.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, xyz, rgb, 2), SVDAG_OK);
    CHECK_RESULT(svdag_builder_set_metadata(b, "abcd", "wxyz"), SVDAG_OK);
    void *data = NULL;
    size_t size = 0;
    CHECK_RESULT(svdag_builder_write_memory(b, NULL, &data, &size, NULL), SVDAG_OK);
    svdag_builder_destroy(b);
    uint8_t *copy = malloc(size);
    memcpy(copy, data, size);
    svdag_buffer_free(NULL, data, size);
    *out_size = size;
    return copy;
}

/* Opens with every section checked at open; the result and rule. */
static svdag_result open_all(const uint8_t *d, size_t size, char rule[16]) {
    svdag_read_options o = {.struct_size = sizeof o};
    o.decode_optional_at_open = 1;
    svdag_reader *r = NULL;
    svdag_error e;
    memset(&e, 0, sizeof e);
    svdag_result res = svdag_reader_open_memory(d, size, &o, &r, &e);
    svdag_reader_close(r);
    snprintf(rule, 16, "%s", res ? e.rule : "");
    return res;
}

static uint8_t *patched(void (*edit)(patch_file *f, const void *arg), const void *arg,
                        size_t *out_size) {
    size_t size = 0;
    uint8_t *d = valid_file(&size);
    patch_file f;
    CHECK(patch_parse(&f, d, size) == 0);
    free(d);
    edit(&f, arg);
    uint8_t *out = patch_serialize(&f, out_size);
    patch_free(&f);
    return out;
}

/* The metadata key or value bytes replaced (same length). */
typedef struct text_edit {
    int value;
    const char *bytes; /* 4 bytes */
} text_edit;

static void edit_metadata_text(patch_file *f, const void *arg) {
    const text_edit *t = arg;
    int m = patch_find(f, PATCH_METADATA, 0);
    CHECK(m >= 0);
    /* header 8, entry: key length, value length, key, value */
    memcpy(f->sections[m].bytes + 16 + (t->value ? 4 : 0), t->bytes, 4);
}

static void invalid_utf8_metadata_is_refused(void) {
    static const char *const bad[] = {"\xC3\x28zz", "\xED\xA0\x80z", "\xC0\xAFzz",
                                      "\xF8\x88\x80\x80"};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        for (int value = 0; value < 2; value++) {
            svdag_builder *b = NULL;
            CHECK_RESULT(svdag_builder_create(NULL, &b), SVDAG_OK);
            char text[5];
            memcpy(text, bad[i], 4);
            text[4] = '\0';
            CHECK_RESULT(value ? svdag_builder_set_metadata(b, "abcd", text)
                               : svdag_builder_set_metadata(b, text, "wxyz"),
                         SVDAG_ERR_METADATA);
            svdag_builder_destroy(b);
            text_edit t = {value, bad[i]};
            size_t size = 0;
            uint8_t *d = patched(edit_metadata_text, &t, &size);
            char rule[16];
            CHECK_RESULT(open_all(d, size, rule), SVDAG_ERR_METADATA);
            CHECK(strcmp(rule, "META-002") == 0);
            free(d);
        }
    }
}

static void edit_part_count(patch_file *f, const void *arg) {
    uint32_t parts = *(const uint32_t *)arg;
    int gi = patch_find(f, PATCH_GEOMETRY_INFO, 0), pt = patch_find(f, PATCH_PART_TABLE, 0);
    patch_put32(f->sections[gi].bytes + 44, parts);
    patch_section *t = &f->sections[pt];
    size_t old = t->length;
    patch_resize(t, 8 + 40 * (size_t)parts);
    patch_put32(t->bytes, parts);
    /* The added parts are empty: root 0xFFFFFFFF at the leaf level. */
    for (size_t p = (old - 8) / 40; p < parts; p++) {
        uint8_t *e = t->bytes + 8 + 40 * p;
        patch_put32(e, 1);
        patch_put32(e + 4, 0xFFFFFFFFu);
        patch_put64(e + 16, patch_get64(t->bytes + 8 + 16) + patch_get64(t->bytes + 8 + 24));
    }
    uint8_t *h = f->header;
    patch_put64(h + PATCH_HDR_REQUIRED_FEATURES,
                patch_get64(h + PATCH_HDR_REQUIRED_FEATURES) | 0x10); /* parts */
}

static void the_part_after_65536_is_refused(void) {
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = 2;
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
    uint32_t id = 0;
    for (uint32_t p = 0; p < 65536; p++) CHECK_RESULT(svdag_builder_add_part(b, 2, &id), SVDAG_OK);
    CHECK_EQ_U64(id, 65535);
    CHECK_RESULT(svdag_builder_add_part(b, 2, &id), SVDAG_ERR_LIMIT_EXCEEDED);
    svdag_builder_destroy(b);
    /* 65536 parts open; one more does not (with the default limits). */
    for (uint32_t parts = 65536; parts <= 65537; parts++) {
        size_t size = 0;
        uint8_t *d = patched(edit_part_count, &parts, &size);
        char rule[16];
        svdag_result res = open_all(d, size, rule);
        if (parts == 65536) {
            CHECK_RESULT(res, SVDAG_OK);
        } else {
            CHECK_RESULT(res, SVDAG_ERR_LIMIT_EXCEEDED);
            CHECK(strcmp(rule, "LIM-001") == 0);
        }
        free(d);
    }
}

static void edit_metadata_count(patch_file *f, const void *arg) {
    uint32_t count = *(const uint32_t *)arg;
    int m = patch_find(f, PATCH_METADATA, 0);
    patch_section *s = &f->sections[m];
    /* Keys k00000.. (6 bytes, sorted), empty values: 14 bytes an entry. */
    patch_resize(s, 8 + 14 * (size_t)count);
    patch_put32(s->bytes, count);
    for (uint32_t i = 0; i < count; i++) {
        uint8_t *e = s->bytes + 8 + 14 * (size_t)i;
        patch_put32(e, 6);
        patch_put32(e + 4, 0);
        char key[16]; /* room for any u32, though i stays below 10^5 */
        snprintf(key, sizeof key, "k%05u", (unsigned)i);
        memcpy(e + 8, key, 6);
    }
}

static void the_metadata_entry_after_65536_is_refused(void) {
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(NULL, &b), SVDAG_OK);
    char key[16];
    for (uint32_t i = 0; i < 65536; i++) {
        snprintf(key, sizeof key, "k%05u", (unsigned)i);
        CHECK_RESULT(svdag_builder_set_metadata(b, key, ""), SVDAG_OK);
    }
    CHECK_RESULT(svdag_builder_set_metadata(b, "one-more", ""), SVDAG_ERR_LIMIT_EXCEEDED);
    /* Replacing an existing key is still fine. */
    CHECK_RESULT(svdag_builder_set_metadata(b, "k00007", "again"), SVDAG_OK);
    svdag_builder_destroy(b);
    for (uint32_t count = 65536; count <= 65537; count++) {
        size_t size = 0;
        uint8_t *d = patched(edit_metadata_count, &count, &size);
        char rule[16];
        svdag_result res = open_all(d, size, rule);
        if (count == 65536) {
            CHECK_RESULT(res, SVDAG_OK);
        } else {
            CHECK_RESULT(res, SVDAG_ERR_LIMIT_EXCEEDED);
            CHECK(strcmp(rule, "LIM-001") == 0);
        }
        free(d);
    }
}

typedef struct field_edit {
    uint32_t type, param;
    size_t at;
    uint32_t value;
} field_edit;

static void edit_field(patch_file *f, const void *arg) {
    const field_edit *fe = arg;
    int s = patch_find(f, fe->type, fe->param);
    CHECK(s >= 0);
    patch_put32(f->sections[s].bytes + fe->at, fe->value);
}

/* Enum values the format does not define: refused by svdag_builder_create;
 * in a file, the reader refuses them, except an unknown semantic, which
 * readers read as generic [RAW-005] and the validator flags. */
static void undefined_enum_values_are_refused(void) {
    struct {
        const char *what;
        svdag_builder_options o;
        field_edit in_file;
        svdag_result reader;
        const char *rule;
    } cases[] = {
        {"channel type 7",
         {.attribute = {3, (svdag_channel_type)7, SVDAG_SEMANTIC_COLOR_SRGB}},
         {PATCH_ATTRIBUTE_RAW, 0, 4, 7},
         SVDAG_ERR_MALFORMED,
         "RAW-001"},
        {"counter mode 3",
         {.counters = (svdag_counter_mode)3},
         {PATCH_GEOMETRY_INFO, 0, 8, 3},
         SVDAG_ERR_MALFORMED,
         "GEOM-002"},
        {"attribute mode 2",
         {.attribute_mode = (svdag_attribute_mode)2},
         {PATCH_GEOMETRY_INFO, 0, 12, 2},
         SVDAG_ERR_MALFORMED,
         "GEOM-002"},
        {"semantic 9",
         {.attribute = {3, SVDAG_CHANNEL_U8, (svdag_semantic)9}},
         {PATCH_ATTRIBUTE_RAW, 0, 8, 9},
         SVDAG_OK,
         "RAW-005"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        svdag_builder_options o = cases[i].o;
        o.struct_size = sizeof o;
        o.depth = 3;
        svdag_builder *b = NULL;
        svdag_result created = svdag_builder_create(&o, &b);
        if (created != SVDAG_ERR_INVALID_ARGUMENT)
            fprintf(stderr, "%s: the builder said %s\n", cases[i].what,
                    svdag_result_string(created));
        CHECK_RESULT(created, SVDAG_ERR_INVALID_ARGUMENT);
        svdag_builder_destroy(b);
        size_t size = 0;
        uint8_t *d = patched(edit_field, &cases[i].in_file, &size);
        char rule[16];
        svdag_result res = open_all(d, size, rule);
        CHECK_RESULT(res, cases[i].reader);
        if (res) {
            CHECK(strcmp(rule, cases[i].rule) == 0);
        } else {
            svdag_validation_summary s = {.struct_size = sizeof s};
            CHECK_RESULT(svdag_validate_memory(d, size, NULL, NULL, NULL, &s), SVDAG_OK);
            CHECK_EQ_U64(s.warning_count, 1);
        }
        free(d);
    }
    /* A colour codec or metric the format does not define. */
    svdag_color_encode_options color = {.struct_size = sizeof color, .codec = (svdag_color_codec)9};
    svdag_builder_options o = {.struct_size = sizeof o};
    o.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
    o.color = &color;
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_ERR_INVALID_ARGUMENT);
    color.codec = SVDAG_COLOR_LEGACY_IB;
    color.metric = (svdag_color_metric)4;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_ERR_INVALID_ARGUMENT);
}

/* A section codec the format does not define: the writer ignored it (and
 * wrote codec 0); now it is refused, and in a required section it makes
 * the file unreadable [DIR-004]. */
static void undefined_section_codecs_are_refused(void) {
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(NULL, &b), SVDAG_OK);
    const uint32_t one[3] = {1, 1, 1};
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, one, NULL, 1), SVDAG_OK);
    svdag_write_options w = {.struct_size = sizeof w, .codec = (svdag_codec)5};
    void *data = NULL;
    size_t n = 0;
    svdag_error e;
    CHECK_RESULT(svdag_builder_write_memory(b, &w, &data, &n, &e), SVDAG_ERR_INVALID_ARGUMENT);
    CHECK(strcmp(e.rule, "DIR-004") == 0);
    svdag_builder_destroy(b);
    size_t size = 0;
    uint8_t *d = valid_file(&size);
    patch_file f;
    CHECK(patch_parse(&f, d, size) == 0);
    free(d);
    int level = patch_find(&f, PATCH_GEOMETRY_LEVEL, 0);
    f.sections[level].codec = 5;
    f.sections[level].decoded_length = f.sections[level].length;
    d = patch_serialize(&f, &size);
    patch_free(&f);
    char rule[16];
    CHECK_RESULT(open_all(d, size, rule), SVDAG_ERR_UNSUPPORTED_CODEC);
    CHECK(strcmp(rule, "DIR-004") == 0);
    free(d);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"invalid_utf8_metadata_is_refused", invalid_utf8_metadata_is_refused},
        {"the_part_after_65536_is_refused", the_part_after_65536_is_refused},
        {"the_metadata_entry_after_65536_is_refused", the_metadata_entry_after_65536_is_refused},
        {"undefined_enum_values_are_refused", undefined_enum_values_are_refused},
        {"undefined_section_codecs_are_refused", undefined_section_codecs_are_refused},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
