/* The transport form of the geometry (occupancy-coded levels, spec 7.5):
 * a file written with it opens to the same DAG, voxels, indices and
 * attributes as the DAG form in every mode and streams, and damaged coded
 * bytes fail cleanly. The malformed files of each coded-geometry rule are
 * in the catalogue (malformed_catalogue.c), run by test_malformed and
 * written out as conformance vectors. */
#define SVDAG_EXPERIMENTAL
#include "svdag_testing.h"
#include "file_patch.h"

#define CODED_TYPE 0x0050u
#define FEATURE_CODED (1ull << 5)

typedef struct built {
    void *dag, *transport;
    size_t dag_size, transport_size;
} built;

/* Three parts (full grid, a coarser one, an empty one), RGB when rgb. */
static built build_both(uint32_t depth, int cm, int am, int rgb, uint64_t seed, size_t n) {
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = depth;
    o.counters = (svdag_counter_mode)cm;
    o.attribute_mode = (svdag_attribute_mode)am;
    if (rgb) {
        o.attribute.channel_count = 3;
        o.attribute.channel_type = SVDAG_CHANNEL_U8;
        o.attribute.semantic = SVDAG_SEMANTIC_COLOR_SRGB;
    }
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
    uint32_t depths[3] = {depth, depth > 3 ? depth - 2 : depth, depth};
    size_t counts[3] = {n, n / 5, 0};
    for (uint32_t p = 0; p < 3; p++) {
        CHECK_RESULT(svdag_builder_add_part(b, depths[p], NULL), SVDAG_OK);
        if (!counts[p]) continue;
        uint32_t *xyz = test_clustered_voxels(&seed, depths[p], counts[p], 71);
        uint8_t *colors = malloc(3 * counts[p]);
        for (size_t i = 0; i < 3 * counts[p]; i++) colors[i] = (uint8_t)test_rand(&seed);
        CHECK_RESULT(svdag_builder_add_voxels(b, p, xyz, rgb ? colors : NULL, counts[p]), SVDAG_OK);
        free(xyz);
        free(colors);
    }
    built out = {0};
    svdag_write_options w = {.struct_size = sizeof w};
    CHECK_RESULT(svdag_builder_write_memory(b, &w, &out.dag, &out.dag_size, NULL), SVDAG_OK);
    w.geometry = SVDAG_GEOMETRY_TRANSPORT;
    CHECK_RESULT(svdag_builder_write_memory(b, &w, &out.transport, &out.transport_size, NULL),
                 SVDAG_OK);
    svdag_builder_destroy(b);
    return out;
}

static void built_free(built *b) {
    svdag_buffer_free(NULL, b->dag, b->dag_size);
    svdag_buffer_free(NULL, b->transport, b->transport_size);
}

/* Everything a reader shows agrees between the two forms. */
static void check_same_reader(const svdag_reader *a, const svdag_reader *b) {
    svdag_info ia = {.struct_size = sizeof ia}, ib = {.struct_size = sizeof ib};
    CHECK_RESULT(svdag_reader_info(a, &ia), SVDAG_OK);
    CHECK_RESULT(svdag_reader_info(b, &ib), SVDAG_OK);
    CHECK_EQ_U64(ia.voxel_count, ib.voxel_count);
    CHECK_EQ_U64(ia.attribute_count, ib.attribute_count);
    CHECK_EQ_U64(ia.level_count, ib.level_count);
    CHECK_EQ_U64(ib.required_features & FEATURE_CODED, FEATURE_CODED);
    CHECK_EQ_U64(svdag_reader_available_levels(b), ib.level_count);
    /* The rebuilt DAG is the builder's: the same levels, node for node. */
    for (uint32_t l = 0; l < ia.level_count; l++) {
        svdag_level_info la = {.struct_size = sizeof la}, lb = {.struct_size = sizeof lb};
        CHECK_RESULT(svdag_reader_level(a, l, &la), SVDAG_OK);
        CHECK_RESULT(svdag_reader_level(b, l, &lb), SVDAG_OK);
        CHECK_EQ_U64(la.node_count, lb.node_count);
        CHECK_EQ_U64(la.word_count, lb.word_count);
        CHECK_EQ_U64(la.overflow_count, lb.overflow_count);
    }
    for (uint32_t p = 0; p < ia.part_count; p++) {
        svdag_part_info pa = {.struct_size = sizeof pa}, pb = {.struct_size = sizeof pb};
        CHECK_RESULT(svdag_reader_part(a, p, &pa), SVDAG_OK);
        CHECK_RESULT(svdag_reader_part(b, p, &pb), SVDAG_OK);
        CHECK_EQ_U64(pa.root, pb.root);
        CHECK_EQ_U64(pa.voxel_count, pb.voxel_count);
        CHECK_EQ_U64(pa.attribute_count, pb.attribute_count);
        test_voxel_list va = {0}, vb = {0};
        CHECK_RESULT(svdag_reader_foreach_voxel(a, p, test_collect_voxels, &va), SVDAG_OK);
        CHECK_RESULT(svdag_reader_foreach_voxel(b, p, test_collect_voxels, &vb), SVDAG_OK);
        CHECK_EQ_U64(va.n, vb.n);
        CHECK(va.n == vb.n && (!va.n || (memcmp(va.xyz, vb.xyz, 12 * va.n) == 0 &&
                                         memcmp(va.index, vb.index, 8 * va.n) == 0)));
        for (size_t i = 0; i < va.n && i < 64 && ia.attribute_stream_count; i++) {
            uint8_t ca[3], cb[3];
            CHECK_RESULT(svdag_reader_attribute(a, 0, va.index[i], ca, 3), SVDAG_OK);
            CHECK_RESULT(svdag_reader_attribute(b, 0, va.index[i], cb, 3), SVDAG_OK);
            CHECK(memcmp(ca, cb, 3) == 0);
        }
        test_voxel_list_free(&va);
        test_voxel_list_free(&vb);
    }
    CHECK_RESULT(svdag_reader_validate(b, NULL), SVDAG_OK);
}

static void transport_opens_to_the_same_dag_in_every_mode(void) {
    const uint32_t depths[] = {2, 3, 6, 12};
    for (size_t d = 0; d < sizeof depths / sizeof *depths; d++)
        for (int cm = 0; cm <= 2; cm++)
            for (int am = 0; am <= 1; am++) {
                if (cm == SVDAG_COUNTERS_NONE && am) continue;
                int rgb = cm != SVDAG_COUNTERS_NONE;
                built f =
                    build_both(depths[d], cm, am, rgb, 40 + d * 7 + (uint64_t)cm * 2 + (uint64_t)am,
                               depths[d] > 4 ? 6000 : 40);
                svdag_reader *a = NULL, *b = NULL;
                svdag_error e;
                CHECK_RESULT(svdag_reader_open_memory(f.dag, f.dag_size, NULL, &a, NULL), SVDAG_OK);
                CHECK_RESULT(svdag_reader_open_memory(f.transport, f.transport_size, NULL, &b, &e),
                             SVDAG_OK);
                if (!b)
                    fprintf(stderr, "depth %u counters %d lod %d: [%s] %s\n", depths[d], cm, am,
                            e.rule, e.message);
                if (a && b) check_same_reader(a, b);
                svdag_reader_close(a);
                svdag_reader_close(b);
                built_free(&f);
            }
}

static void transport_streams_and_completes_with_the_last_level(void) {
    built f = build_both(10, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LEAF, 1, 3, 5000);
    svdag_reader *full = NULL, *s = NULL;
    CHECK_RESULT(svdag_reader_open_memory(f.transport, f.transport_size, NULL, &full, NULL),
                 SVDAG_OK);
    CHECK_RESULT(svdag_reader_open_prefix(NULL, &s), SVDAG_OK);
    const uint8_t *p = f.transport;
    size_t step = 97, done = 0;
    while (done < f.transport_size) {
        size_t n = f.transport_size - done < step ? f.transport_size - done : step;
        CHECK_RESULT(svdag_reader_append(s, p + done, n, NULL), SVDAG_OK);
        done += n;
        if (done < f.transport_size) CHECK(!svdag_reader_is_complete(s));
    }
    CHECK_RESULT(svdag_reader_end_of_input(s, NULL), SVDAG_OK);
    if (full && s) check_same_reader(full, s);
    svdag_reader_close(full);
    svdag_reader_close(s);
    built_free(&f);
}

/* Every truncation fails, and random damage to the coded bytes (checksums
 * skipped, so the decoder sees it) fails cleanly or decodes to some tree
 * that the DAG checks accept: never a crash, never an unbounded allocation
 * (the sanitizer build runs this too). */
static void damaged_transport_bytes_fail_cleanly(void) {
    built f = build_both(8, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LEAF, 0, 12, 1500);
    const uint8_t *t = f.transport;
    for (size_t n = 0; n < f.transport_size; n += 1 + n / 16) {
        svdag_reader *r = NULL;
        CHECK(svdag_reader_open_memory(t, n, NULL, &r, NULL) != SVDAG_OK);
        svdag_reader_close(r);
    }
    patch_file pf;
    CHECK(patch_parse(&pf, t, f.transport_size) == 0);
    uint64_t seed = 5;
    svdag_read_options o = {.struct_size = sizeof o};
    o.skip_checksums = 1;
    for (int k = 0; k < 300; k++) {
        uint8_t *copy = malloc(f.transport_size);
        memcpy(copy, t, f.transport_size);
        /* A coded section's bytes, after its header. */
        uint32_t i = (uint32_t)(test_rand(&seed) % pf.count);
        while (pf.sections[i].type != CODED_TYPE) i = (i + 1) % pf.count;
        uint64_t off = patch_get64(patch_entry(copy, i) + PATCH_DIR_OFFSET);
        size_t len = pf.sections[i].length;
        if (len > 16)
            copy[off + 16 + test_rand(&seed) % (len - 16)] ^= (uint8_t)(1 + test_rand(&seed) % 255);
        svdag_reader *r = NULL;
        svdag_result res = svdag_reader_open_memory(copy, f.transport_size, &o, &r, NULL);
        CHECK(res == SVDAG_OK || res == SVDAG_ERR_CODEC || res == SVDAG_ERR_MALFORMED ||
              res == SVDAG_ERR_COUNTER_MISMATCH || res == SVDAG_ERR_LIMIT_EXCEEDED);
        svdag_reader_close(r);
        free(copy);
    }
    patch_free(&pf);
    built_free(&f);
}

/* A validation goes on past a broken part table: the coded levels, which
 * need its roots, are reported as not checked instead of being decoded
 * against a table that is not there (a null dereference fuzz_reader found). */
static void validation_skips_coded_levels_without_a_part_table(void) {
    built f = build_both(6, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LEAF, 0, 3, 400);
    uint8_t *copy = malloc(f.transport_size);
    memcpy(copy, f.transport, f.transport_size);
    patch_file pf;
    CHECK(patch_parse(&pf, copy, f.transport_size) == 0);
    int table = patch_find(&pf, 0x0012u, 0);
    CHECK(table >= 0);
    uint64_t off = patch_get64(patch_entry(copy, (uint32_t)table) + PATCH_DIR_OFFSET);
    copy[off] ^= 0x40; /* the section checksum no longer matches [DIR-005] */
    svdag_validation_summary summary = {.struct_size = sizeof summary};
    CHECK_RESULT(svdag_validate_memory(copy, f.transport_size, NULL, NULL, NULL, &summary),
                 SVDAG_ERR_CHECKSUM);
    CHECK(summary.error_count >= 1);
    CHECK(summary.info_count >= 1);
    patch_free(&pf);
    free(copy);
    built_free(&f);
}

/* Heap held by the reader while it opens: the bytes now and at the peak. */
typedef struct heap_count {
    size_t now, peak;
} heap_count;

static void *count_alloc(void *user, size_t size) {
    heap_count *h = user;
    h->now += size;
    if (h->now > h->peak) h->peak = h->now;
    return malloc(size);
}

static void count_free(void *user, void *ptr, size_t size) {
    heap_count *h = user;
    if (ptr) h->now -= size;
    free(ptr);
}

/* Opening the transport form holds the tree while it decodes, but its
 * largest level never holds neighbour indices (24 bytes a node, which took
 * the peak of this sphere to 11 bytes a voxel above what the open reader
 * keeps, and to 19x the decoded DAG at armadillo 2048^3; now 3.5): the
 * peak stays under 6 bytes a voxel of surface above the open reader. */
static void transport_open_peak_is_bounded(void) {
    const uint32_t depth = 9, size = 1u << depth;
    const double c = (size - 1) / 2.0, r0 = size * 0.45;
    size_t n = 0, cap = 1 << 20;
    uint32_t *xyz = malloc(12 * cap);
    for (uint32_t z = 0; z < size; z++)
        for (uint32_t y = 0; y < size; y++)
            for (uint32_t x = 0; x < size; x++) {
                double dx = x - c, dy = y - c, dz = z - c;
                double d2 = dx * dx + dy * dy + dz * dz;
                if (d2 > (r0 - 1) * (r0 - 1) && d2 <= r0 * r0) {
                    if (n == cap) xyz = realloc(xyz, 12 * (cap *= 2));
                    xyz[3 * n] = x;
                    xyz[3 * n + 1] = y;
                    xyz[3 * n + 2] = z;
                    n++;
                }
            }
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = depth;
    o.counters = SVDAG_COUNTERS_PER_NODE;
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, xyz, NULL, n), SVDAG_OK);
    free(xyz);
    svdag_write_options w = {.struct_size = sizeof w};
    w.geometry = SVDAG_GEOMETRY_TRANSPORT;
    void *file = NULL;
    size_t file_size = 0;
    CHECK_RESULT(svdag_builder_write_memory(b, &w, &file, &file_size, NULL), SVDAG_OK);
    svdag_builder_destroy(b);
    heap_count h = {0, 0};
    svdag_read_options ro = {.struct_size = sizeof ro};
    ro.allocator.alloc = count_alloc;
    ro.allocator.free = count_free;
    ro.allocator.user = &h;
    svdag_reader *rd = NULL;
    CHECK_RESULT(svdag_reader_open_memory(file, file_size, &ro, &rd, NULL), SVDAG_OK);
    size_t held = h.now;
    fprintf(stderr, "%zu voxels: peak %zu bytes, held after open %zu (%.2f bytes a voxel above)\n",
            n, h.peak, held, (double)(h.peak - held) / (double)n);
    CHECK(n > 500000);
    CHECK(h.peak - held < 6 * n);
    svdag_reader_close(rd);
    CHECK_EQ_U64(h.now, 0);
    svdag_buffer_free(NULL, file, file_size);
}

/* What the reader holds once a transport file is open is the DAG it
 * rebuilt: the 64 bytes a node reserved against the limits while the tree
 * was decoded [OCC-014] are given back with the tree (they stayed counted
 * in memory_used, which then read 2-4x the DAG). Opened from memory, the
 * stream stays in the caller's buffer, so the rebuilt level sections are
 * all there is: memory_used is their size, within 1% and a page. */
static void transport_memory_used_is_the_rebuilt_dag(void) {
    built f = build_both(10, SVDAG_COUNTERS_PER_NODE, SVDAG_ATTRIBUTES_LEAF, 1, 17, 20000);
    svdag_reader *dag = NULL, *t = NULL;
    CHECK_RESULT(svdag_reader_open_memory(f.dag, f.dag_size, NULL, &dag, NULL), SVDAG_OK);
    CHECK_RESULT(svdag_reader_open_memory(f.transport, f.transport_size, NULL, &t, NULL), SVDAG_OK);
    if (!dag || !t) return;
    svdag_info info = {.struct_size = sizeof info};
    CHECK_RESULT(svdag_reader_info(t, &info), SVDAG_OK);
    uint64_t levels = 0;
    for (uint32_t l = 0; l < info.level_count; l++) {
        svdag_level_info li = {.struct_size = sizeof li};
        CHECK_RESULT(svdag_reader_level(dag, l, &li), SVDAG_OK);
        levels += li.bytes;
    }
    fprintf(stderr, "rebuilt DAG %llu bytes, memory_used %llu\n", (unsigned long long)levels,
            (unsigned long long)info.memory_used);
    CHECK(levels > 0);
    CHECK(info.memory_used >= levels);
    CHECK(info.memory_used <= levels + levels / 100 + 4096);
    /* A streaming reader holds the stream bytes it kept besides. */
    svdag_reader *s = NULL;
    CHECK_RESULT(svdag_reader_open_prefix(NULL, &s), SVDAG_OK);
    CHECK_RESULT(svdag_reader_append(s, f.transport, f.transport_size, NULL), SVDAG_OK);
    svdag_info si = {.struct_size = sizeof si};
    CHECK_RESULT(svdag_reader_info(s, &si), SVDAG_OK);
    CHECK(si.memory_used <= levels + levels / 100 + 4096 + f.transport_size);
    svdag_reader_close(s);
    svdag_reader_close(dag);
    svdag_reader_close(t);
    built_free(&f);
}

/* A transport file whose colours are chunked: a chunk index, then the
 * stream, after the coded levels. */
static void *chunked_transport(size_t *out_size) {
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = 8;
    o.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
    svdag_color_encode_options color = {.struct_size = sizeof color};
    color.codec = SVDAG_COLOR_NATIVE;
    color.chunk_elements = 1;
    o.color = &color;
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
    uint64_t seed = 21;
    size_t n = 3000;
    uint32_t *xyz = test_clustered_voxels(&seed, 8, n, 64);
    uint8_t *rgb = malloc(3 * n);
    for (size_t i = 0; i < 3 * n; i++) rgb[i] = (uint8_t)(i / 97);
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, xyz, rgb, n), SVDAG_OK);
    free(xyz);
    free(rgb);
    svdag_write_options w = {.struct_size = sizeof w};
    w.geometry = SVDAG_GEOMETRY_TRANSPORT;
    void *data = NULL;
    CHECK_RESULT(svdag_builder_write_memory(b, &w, &data, out_size, NULL), SVDAG_OK);
    svdag_builder_destroy(b);
    return data;
}

/* A prefix holding every coded level and a chunk index, but not the
 * stream it indexes, expands (the GPU image's path) to a file that readers
 * accept: the stream has not arrived, which the prefix reader says with
 * SVDAG_ERR_NOT_AVAILABLE, and the expanded file leaves out both its
 * sections. It kept the index, whose stream was a placeholder, and every
 * reader refused the copy [CHK-001]. */
static void expanding_a_prefix_before_its_stream_gives_a_file_readers_accept(void) {
    size_t size = 0;
    void *file = chunked_transport(&size);
    patch_file pf;
    CHECK(patch_parse(&pf, file, size) == 0);
    int index = patch_find(&pf, 0x0038u, 0);
    CHECK(index > 0 && (uint32_t)index + 1 < pf.count);
    if (index <= 0) return;
    const uint8_t *entry =
        (const uint8_t *)file + PATCH_HEADER_SIZE + (size_t)index * PATCH_ENTRY_SIZE;
    size_t index_end = (size_t)(patch_get64(entry + PATCH_DIR_OFFSET) +
                                patch_get64(entry + PATCH_DIR_STORED_LENGTH));
    patch_free(&pf);
    svdag_reader *whole = NULL, *s = NULL;
    CHECK_RESULT(svdag_reader_open_memory(file, size, NULL, &whole, NULL), SVDAG_OK);
    CHECK_RESULT(svdag_reader_open_prefix(NULL, &s), SVDAG_OK);
    CHECK_RESULT(svdag_reader_append(s, file, index_end, NULL), SVDAG_OK);
    svdag_info info = {.struct_size = sizeof info};
    CHECK_RESULT(svdag_reader_info(s, &info), SVDAG_OK);
    CHECK_EQ_U64(svdag_reader_available_levels(s), info.level_count);
    CHECK(!svdag_reader_is_complete(s));
    svdag_attribute_stream_info si = {.struct_size = sizeof si};
    CHECK_RESULT(svdag_reader_attribute_stream(s, 0, &si), SVDAG_ERR_NOT_AVAILABLE);
    void *expanded = NULL;
    size_t expanded_size = 0;
    svdag_error e;
    CHECK_RESULT(svdag_expand_geometry_memory(s, NULL, &expanded, &expanded_size, &e), SVDAG_OK);
    svdag_reader *x = NULL;
    CHECK_RESULT(svdag_reader_open_memory(expanded, expanded_size, NULL, &x, &e), SVDAG_OK);
    if (!x) fprintf(stderr, "the expanded prefix: [%s] %s\n", e.rule, e.message);
    if (x && whole) {
        svdag_info xi = {.struct_size = sizeof xi};
        CHECK_RESULT(svdag_reader_info(x, &xi), SVDAG_OK);
        CHECK_EQ_U64(xi.voxel_count, info.voxel_count);
        CHECK_EQ_U64(xi.attribute_stream_count, 0);
        CHECK_RESULT(svdag_reader_validate(x, NULL), SVDAG_OK);
        /* Its geometry is the whole file's. */
        test_voxel_list va = {0}, vb = {0};
        CHECK_RESULT(svdag_reader_foreach_voxel(whole, 0, test_collect_voxels, &va), SVDAG_OK);
        CHECK_RESULT(svdag_reader_foreach_voxel(x, 0, test_collect_voxels, &vb), SVDAG_OK);
        CHECK(va.n == vb.n && va.n && memcmp(va.xyz, vb.xyz, 12 * va.n) == 0);
        test_voxel_list_free(&va);
        test_voxel_list_free(&vb);
    }
    svdag_reader_close(x);
    svdag_buffer_free(NULL, expanded, expanded_size);
    /* With the stream, the expanded copy has it, decodable. */
    CHECK_RESULT(svdag_reader_append(s, (const uint8_t *)file + index_end, size - index_end, NULL),
                 SVDAG_OK);
    CHECK(svdag_reader_is_complete(s));
    CHECK_RESULT(svdag_expand_geometry_memory(s, NULL, &expanded, &expanded_size, NULL), SVDAG_OK);
    CHECK_RESULT(svdag_reader_open_memory(expanded, expanded_size, NULL, &x, NULL), SVDAG_OK);
    if (x) {
        uint8_t a[3], b[3];
        uint64_t last = info.attribute_count - 1;
        CHECK_RESULT(svdag_reader_attribute(x, 0, last, a, 3), SVDAG_OK);
        CHECK_RESULT(svdag_reader_attribute(whole, 0, last, b, 3), SVDAG_OK);
        CHECK(memcmp(a, b, 3) == 0);
    }
    svdag_reader_close(x);
    svdag_buffer_free(NULL, expanded, expanded_size);
    svdag_reader_close(s);
    svdag_reader_close(whole);
    svdag_buffer_free(NULL, file, size);
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"transport_opens_to_the_same_dag_in_every_mode",
         transport_opens_to_the_same_dag_in_every_mode},
        {"transport_streams_and_completes_with_the_last_level",
         transport_streams_and_completes_with_the_last_level},
        {"damaged_transport_bytes_fail_cleanly", damaged_transport_bytes_fail_cleanly},
        {"validation_skips_coded_levels_without_a_part_table",
         validation_skips_coded_levels_without_a_part_table},
        {"transport_open_peak_is_bounded", transport_open_peak_is_bounded},
        {"transport_memory_used_is_the_rebuilt_dag", transport_memory_used_is_the_rebuilt_dag},
        {"expanding_a_prefix_before_its_stream_gives_a_file_readers_accept",
         expanding_a_prefix_before_its_stream_gives_a_file_readers_accept},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof *tests);
}
