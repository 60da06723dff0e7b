/* Validation reports (svdag_validate_memory / _file): every problem of a
 * file with its severity, rule and place, where an open stops at the
 * first. Files are broken with file_patch, which knows the layout from the
 * spec alone. */
#include "file_patch.h"
#include "svdag_testing.h"

typedef struct findings {
    svdag_issue items[64];
    size_t count;
    size_t stop_after; /* 0: never stop */
} findings;

static int collect(void *user, const svdag_issue *issue) {
    findings *f = user;
    if (f->count < sizeof f->items / sizeof f->items[0]) f->items[f->count] = *issue;
    f->count++;
    return f->stop_after && f->count >= f->stop_after;
}

static const svdag_issue *find_rule(const findings *f, svdag_severity severity, const char *rule) {
    for (size_t i = 0; i < f->count && i < 64; i++)
        if (f->items[i].severity == severity && strcmp(f->items[i].rule, rule) == 0)
            return &f->items[i];
    return NULL;
}

static void print_findings(const findings *f) {
    for (size_t i = 0; i < f->count && i < 64; i++)
        fprintf(stderr, "    %s [%s] section %d: %s\n", svdag_severity_name(f->items[i].severity),
                f->items[i].rule, (int)f->items[i].section, f->items[i].message);
}

/* An uncompressed file with RGB colours, metadata and a few thousand
 * voxels in blobs (so levels have shared nodes and gaps between
 * sections). */
static uint8_t *base_file(size_t *out_size) {
    uint64_t seed = 11;
    size_t n = 4000;
    uint32_t *xyz = malloc(3 * n * sizeof *xyz);
    uint8_t *rgb = malloc(3 * n);
    for (size_t i = 0; i < n; i++) {
        uint32_t cx = (uint32_t)(test_rand(&seed) % 120), cy = (uint32_t)(i / 500) * 12,
                 cz = (uint32_t)(test_rand(&seed) % 120);
        xyz[3 * i] = cx % 128;
        xyz[3 * i + 1] = cy % 128;
        xyz[3 * i + 2] = cz % 128;
        for (int c = 0; c < 3; c++) rgb[3 * i + c] = (uint8_t)test_rand(&seed);
    }
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = 7;
    o.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, xyz, rgb, n), SVDAG_OK);
    CHECK_RESULT(svdag_builder_set_metadata(b, "svdag.voxel_size", "0.5 0.5 0.5"), SVDAG_OK);
    CHECK_RESULT(svdag_builder_set_metadata(b, "note", "a free-form entry"), SVDAG_OK);
    void *data = NULL;
    size_t size = 0;
    CHECK_RESULT(svdag_builder_write_memory(b, NULL, &data, &size, NULL), SVDAG_OK);
    uint8_t *copy = malloc(size);
    memcpy(copy, data, size);
    *out_size = size;
    svdag_buffer_free(NULL, data, size);
    svdag_builder_destroy(b);
    free(xyz);
    free(rgb);
    return copy;
}

static uint32_t section_count(const uint8_t *d) { return patch_get32(d + PATCH_HDR_SECTION_COUNT); }

static int section_index(const uint8_t *d, uint32_t type, uint32_t param) {
    for (uint32_t i = 0; i < section_count(d); i++) {
        const uint8_t *e = d + PATCH_HEADER_SIZE + (size_t)i * PATCH_ENTRY_SIZE;
        if (patch_get32(e + PATCH_DIR_TYPE) == type && patch_get32(e + PATCH_DIR_PARAM) == param)
            return (int)i;
    }
    return -1;
}

static uint64_t section_offset(uint8_t *d, int i) {
    return patch_get64(patch_entry(d, (uint32_t)i) + PATCH_DIR_OFFSET);
}

static void a_valid_file_has_no_findings(void) {
    size_t size = 0;
    uint8_t *d = base_file(&size);
    findings f = {.count = 0};
    svdag_validation_summary s = {.struct_size = sizeof s};
    CHECK_RESULT(svdag_validate_memory(d, size, NULL, collect, &f, &s), SVDAG_OK);
    CHECK_EQ_U64(s.error_count + s.warning_count + s.info_count, 0);
    CHECK_EQ_U64(f.count, 0);
    if (f.count) print_findings(&f);
    free(d);
}

/* Three problems in three places: a damaged byte in the metadata (its
 * checksum), a stray byte in the padding before the attribute stream, and
 * a reserved flag bit in a level's directory entry. An open reports the
 * first; the validation all three, each at its section. */
static void every_independent_problem_is_reported(void) {
    size_t size = 0;
    uint8_t *d = base_file(&size);
    int meta = section_index(d, PATCH_METADATA, 0);
    int raw = section_index(d, PATCH_ATTRIBUTE_RAW, 0);
    int level = section_index(d, PATCH_GEOMETRY_LEVEL, 1);
    CHECK(meta >= 0 && raw > 0 && level > 0);
    if (meta < 0 || raw <= 0 || level <= 0) return;
    d[section_offset(d, meta) + 12] ^= 0x5A;
    uint8_t *before = patch_entry(d, (uint32_t)raw - 1);
    uint64_t end =
        patch_get64(before + PATCH_DIR_OFFSET) + patch_get64(before + PATCH_DIR_STORED_LENGTH);
    CHECK(end < section_offset(d, raw)); /* the writer pads to 64 bytes */
    d[end] = 0x01;
    uint8_t *le = patch_entry(d, (uint32_t)level);
    patch_put32(le + PATCH_DIR_FLAGS, patch_get32(le + PATCH_DIR_FLAGS) | 0x4);
    patch_fix_directory_checksum(d, size);
    patch_fix_header_checksum(d);

    svdag_reader *r = NULL;
    svdag_error e;
    CHECK(svdag_reader_open_memory(d, size, NULL, &r, &e) != SVDAG_OK);
    char first_rule[16];
    memcpy(first_rule, e.rule, sizeof first_rule);

    findings f = {.count = 0};
    svdag_validation_summary s = {.struct_size = sizeof s};
    svdag_result res = svdag_validate_memory(d, size, NULL, collect, &f, &s);
    CHECK(res != SVDAG_OK);
    CHECK(s.error_count >= 3);
    const svdag_issue *flag = find_rule(&f, SVDAG_SEVERITY_ERROR, "DIR-001");
    const svdag_issue *checksum = find_rule(&f, SVDAG_SEVERITY_ERROR, "DIR-005");
    const svdag_issue *padding = find_rule(&f, SVDAG_SEVERITY_ERROR, "CONT-006");
    CHECK(flag && flag->section == (uint32_t)level && flag->result == SVDAG_ERR_MALFORMED);
    CHECK(checksum && checksum->section == (uint32_t)meta &&
          checksum->result == SVDAG_ERR_CHECKSUM);
    CHECK(padding && padding->section == (uint32_t)raw && padding->offset == end);
    /* The summary's first error is the one an open reports. */
    CHECK(s.first_error == res && strcmp(f.items[0].rule, first_rule) == 0);
    /* The broken level blocks the pointer and counter checks: said so, not
     * reported as more errors. */
    CHECK(find_rule(&f, SVDAG_SEVERITY_INFO, "") != NULL);
    CHECK_EQ_U64(s.error_count + s.warning_count + s.info_count, f.count);
    if (s.error_count < 3) print_findings(&f);
    free(d);
}

/* An empty leaf is an error of the leaf level; the counter pass, which
 * needs every level, is reported as not run. */
static void a_broken_level_reports_what_it_blocks(void) {
    size_t size = 0;
    uint8_t *d = base_file(&size);
    patch_file pf;
    CHECK(patch_parse(&pf, d, size) == 0);
    int leaf = patch_find(&pf, PATCH_GEOMETRY_LEVEL, 5); /* depth 7: levels 0..5 */
    CHECK(leaf >= 0);
    if (leaf < 0) return;
    /* The second leaf's mask (after the 16-byte level header). */
    memset(pf.sections[leaf].bytes + 16 + 8, 0, 8);
    size_t n = 0;
    uint8_t *broken = patch_serialize(&pf, &n);
    patch_free(&pf);
    findings f = {.count = 0};
    svdag_validation_summary s = {.struct_size = sizeof s};
    CHECK_RESULT(svdag_validate_memory(broken, n, NULL, collect, &f, &s), SVDAG_ERR_EMPTY_NODE);
    const svdag_issue *empty = find_rule(&f, SVDAG_SEVERITY_ERROR, "GEOM-024");
    CHECK(empty && empty->section == (uint32_t)leaf);
    CHECK_EQ_U64(s.error_count, 1);
    int counters_skipped = 0;
    for (size_t i = 0; i < f.count; i++)
        counters_skipped |= f.items[i].severity == SVDAG_SEVERITY_INFO &&
                            strstr(f.items[i].message, "counters") != NULL;
    CHECK(counters_skipped);
    free(broken);
    free(d);
}

/* What readers accept but a writer should not produce: warnings (and a
 * remark for the skipped section), the file still valid. */
static void what_readers_accept_gives_warnings(void) {
    size_t size = 0;
    uint8_t *d = base_file(&size);
    patch_file pf;
    CHECK(patch_parse(&pf, d, size) == 0);
    /* [GEOM-025]/[GEOM-026] a copy of leaf 0 appended to the leaf level:
     * a duplicate, and reached by nothing. */
    int leaf = patch_find(&pf, PATCH_GEOMETRY_LEVEL, 5);
    patch_section *lv = &pf.sections[leaf];
    uint64_t items = patch_get64(lv->bytes);
    size_t old = lv->length;
    patch_resize(lv, old + 8);
    memcpy(lv->bytes + old, lv->bytes + 16, 8);
    patch_put64(lv->bytes, items + 1);
    /* [META-004] a reserved key whose value lost its syntax ("0.5 x 0.5"). */
    int meta = patch_find(&pf, PATCH_METADATA, 0);
    patch_section *m = &pf.sections[meta];
    uint8_t *at = NULL;
    for (size_t i = 0; i + 11 <= m->length; i++)
        if (memcmp(m->bytes + i, "0.5 0.5 0.5", 11) == 0) at = m->bytes + i;
    CHECK(at != NULL);
    if (at) at[4] = 'x';
    /* [RAW-005] a semantic this version does not define. */
    int raw = patch_find(&pf, PATCH_ATTRIBUTE_RAW, 0);
    patch_put32(pf.sections[raw].bytes + 8, 9);
    /* [DIR-006] an optional section of an unknown type, after the last. */
    static const uint8_t payload[40] = {1, 2, 3};
    patch_insert(&pf, pf.count, 0x7123, 0, 0, payload, sizeof payload);
    size_t n = 0;
    uint8_t *odd = patch_serialize(&pf, &n);
    patch_free(&pf);

    svdag_reader *r = NULL;
    CHECK_RESULT(svdag_reader_open_memory(odd, n, NULL, &r, NULL), SVDAG_OK);
    svdag_reader_close(r);
    findings f = {.count = 0};
    svdag_validation_summary s = {.struct_size = sizeof s};
    CHECK_RESULT(svdag_validate_memory(odd, n, NULL, collect, &f, &s), SVDAG_OK);
    CHECK_EQ_U64(s.error_count, 0);
    CHECK(find_rule(&f, SVDAG_SEVERITY_WARNING, "GEOM-025") != NULL);
    CHECK(find_rule(&f, SVDAG_SEVERITY_WARNING, "GEOM-026") != NULL);
    CHECK(find_rule(&f, SVDAG_SEVERITY_WARNING, "META-004") != NULL);
    CHECK(find_rule(&f, SVDAG_SEVERITY_WARNING, "RAW-005") != NULL);
    const svdag_issue *unknown = find_rule(&f, SVDAG_SEVERITY_INFO, "DIR-006");
    CHECK(unknown && unknown->section == section_count(odd) - 1);
    CHECK_EQ_U64(s.warning_count, 4);
    if (s.warning_count != 4) print_findings(&f);
    free(odd);
    free(d);
}

/* The callback ends the report when it returns non-zero. */
static void the_callback_can_stop_the_report(void) {
    size_t size = 0;
    uint8_t *d = base_file(&size);
    /* Every section checksum wrong: one error per section. */
    for (uint32_t i = 0; i < section_count(d); i++) {
        uint8_t *e = patch_entry(d, i);
        patch_put64(e + PATCH_DIR_CHECKSUM, patch_get64(e + PATCH_DIR_CHECKSUM) ^ 1);
    }
    patch_fix_directory_checksum(d, size);
    patch_fix_header_checksum(d);
    findings all = {.count = 0}, two = {.count = 0, .stop_after = 2};
    svdag_validation_summary s = {.struct_size = sizeof s};
    CHECK_RESULT(svdag_validate_memory(d, size, NULL, collect, &all, &s), SVDAG_ERR_CHECKSUM);
    /* A damaged section is still checked for structure, so every section
     * is reported, and only once (the bytes are otherwise intact). */
    CHECK_EQ_U64(s.error_count, section_count(d));
    CHECK_EQ_U64(all.count, section_count(d));
    CHECK_RESULT(svdag_validate_memory(d, size, NULL, collect, &two, &s), SVDAG_ERR_CHECKSUM);
    CHECK_EQ_U64(two.count, 2);
    CHECK_EQ_U64(s.error_count, 2);
    /* Without a callback the summary alone counts them. */
    svdag_validation_summary quiet = {.struct_size = sizeof quiet};
    CHECK_RESULT(svdag_validate_memory(d, size, NULL, NULL, NULL, &quiet), SVDAG_ERR_CHECKSUM);
    CHECK_EQ_U64(quiet.error_count, section_count(d));
    free(d);
}

/* A file that breaks its frame (truncated, not an svdag file) gives one
 * error: nothing after it can be located. */
static void a_broken_frame_gives_one_error(void) {
    size_t size = 0;
    uint8_t *d = base_file(&size);
    findings f = {.count = 0};
    CHECK_RESULT(svdag_validate_memory(d, size / 2, NULL, collect, &f, NULL), SVDAG_ERR_TRUNCATED);
    CHECK(f.count == 1 && strcmp(f.items[0].rule, "CONT-007") == 0);
    f.count = 0;
    static const char png[] = "\x89PNG\r\n\x1a\n rest of a picture";
    CHECK_RESULT(svdag_validate_memory(png, sizeof png, NULL, collect, &f, NULL),
                 SVDAG_ERR_NOT_SVDAG);
    CHECK_EQ_U64(f.count, 1);
    f.count = 0;
    CHECK_RESULT(svdag_validate_memory(d, 0, NULL, collect, &f, NULL), SVDAG_ERR_TRUNCATED);
    CHECK_EQ_U64(f.count, 1);
    free(d);
}

/* A broken part-table entry is the one problem of a file whose levels and
 * counts are sound: what reads the table (the part roots, the counts of
 * each part [PART-004], the totals [GEOM-004]) is reported as not checked,
 * not as more errors. The entries after the broken one were never read, so
 * checking them gave a follow-on PART-004 per part (spec 12.3). */
static void a_broken_part_table_is_reported_once(void) {
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = 7;
    o.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
    uint64_t seed = 3;
    for (uint32_t p = 0; p < 3; p++) {
        uint32_t depth = p == 1 ? 5 : 7, part = 0;
        CHECK_RESULT(svdag_builder_add_part(b, depth, &part), SVDAG_OK);
        uint32_t *xyz = test_clustered_voxels(&seed, depth, 300, 40);
        uint8_t rgb[900];
        for (size_t i = 0; i < sizeof rgb; i++) rgb[i] = (uint8_t)test_rand(&seed);
        CHECK_RESULT(svdag_builder_add_voxels(b, part, xyz, rgb, 300), SVDAG_OK);
        free(xyz);
    }
    void *data = NULL;
    size_t size = 0;
    CHECK_RESULT(svdag_builder_write_memory(b, NULL, &data, &size, NULL), SVDAG_OK);
    svdag_builder_destroy(b);
    patch_file pf;
    CHECK(patch_parse(&pf, data, size) == 0);
    svdag_buffer_free(NULL, data, size);
    int table = patch_find(&pf, PATCH_PART_TABLE, 0);
    CHECK(table >= 0);
    if (table < 0) return;
    /* Part 0's reserved flags [PART-005]. */
    pf.sections[table].bytes[8 + 32] = 1;
    size_t n = 0;
    uint8_t *broken = patch_serialize(&pf, &n);
    patch_free(&pf);
    svdag_reader *r = NULL;
    svdag_error e;
    CHECK_RESULT(svdag_reader_open_memory(broken, n, NULL, &r, &e), SVDAG_ERR_MALFORMED);
    CHECK(strcmp(e.rule, "PART-005") == 0);
    findings f = {.count = 0};
    svdag_validation_summary s = {.struct_size = sizeof s};
    CHECK_RESULT(svdag_validate_memory(broken, n, NULL, collect, &f, &s), SVDAG_ERR_MALFORMED);
    const svdag_issue *flags = find_rule(&f, SVDAG_SEVERITY_ERROR, "PART-005");
    CHECK(flags && flags->section == (uint32_t)table);
    CHECK_EQ_U64(s.error_count, 1);
    CHECK(find_rule(&f, SVDAG_SEVERITY_ERROR, "PART-004") == NULL);
    int not_checked = 0;
    for (size_t i = 0; i < f.count && i < 64; i++)
        not_checked |= f.items[i].severity == SVDAG_SEVERITY_INFO &&
                       strstr(f.items[i].message, "part table") != NULL;
    CHECK(not_checked);
    if (s.error_count != 1 || !not_checked) print_findings(&f);
    free(broken);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"a_valid_file_has_no_findings", a_valid_file_has_no_findings},
        {"every_independent_problem_is_reported", every_independent_problem_is_reported},
        {"a_broken_level_reports_what_it_blocks", a_broken_level_reports_what_it_blocks},
        {"what_readers_accept_gives_warnings", what_readers_accept_gives_warnings},
        {"the_callback_can_stop_the_report", the_callback_can_stop_the_report},
        {"a_broken_frame_gives_one_error", a_broken_frame_gives_one_error},
        {"a_broken_part_table_is_reported_once", a_broken_part_table_is_reported_once},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
