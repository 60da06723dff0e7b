/* Robustness of the .vox importer: truncations and byte mutations of a
 * hand-built scene and, when the shared data set is present (argv[1]), of
 * real files. Every input must load or fail with a message, never crash or
 * leak (run this under -DSVDAG_SANITIZE=ON), and a scene that loads must
 * satisfy its documented invariants. Deterministic: a fixed seed. */
#include "svdag_vox.h"
#include "svdag_testing.h"
#include "testing_vox.h"

#include <stdlib.h>
#include <string.h>

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;

static uint32_t next_random(void) {
    /* xorshift64* */
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (uint32_t)((rng_state * 0x2545f4914f6cdd1dull) >> 32);
}

static size_t random_below(size_t n) { return n ? (size_t)next_random() % n : 0; }

static unsigned long inputs_tried, inputs_loaded;

static void check_one(const uint8_t *data, size_t size) {
    svdag_vox_options opts;
    svdag_vox_options_init(&opts);
    /* Small limits keep each case fast; mutated counts then hit the limits
     * instead of allocating. */
    opts.max_voxels = 1u << 20;
    opts.max_instances = 1u << 14;
    opts.include_hidden = (int)(next_random() & 1);
    svdag_error err_error;
    char *err = err_error.message;
    svdag_vox_scene *s = NULL;
    svdag_result r = svdag_vox_load_memory(data, size, &opts, &s, &err_error);
    inputs_tried++;
    if (r != SVDAG_OK) {
        CHECK(s == NULL);
        CHECK(err[0] != '\0');
        CHECK(r == SVDAG_ERR_OUT_OF_MEMORY || r == SVDAG_ERR_MALFORMED ||
              r == SVDAG_ERR_TRUNCATED || r == SVDAG_ERR_UNSUPPORTED_VERSION ||
              r == SVDAG_ERR_LIMIT_EXCEEDED);
        CHECK(err_error.result == r);
        return;
    }
    inputs_loaded++;
    CHECK(s != NULL);
    if (!s) return;
    CHECK(s->voxel_count <= s->placed_voxel_count);
    CHECK(s->placed_voxel_count <= opts.max_voxels);
    CHECK(s->instance_count <= opts.max_instances);
    for (size_t k = 0; k < s->voxel_count; k++) {
        CHECK(s->x[k] >= s->bbox_min[0] && s->x[k] <= s->bbox_max[0]);
        CHECK(s->y[k] >= s->bbox_min[1] && s->y[k] <= s->bbox_max[1]);
        CHECK(s->z[k] >= s->bbox_min[2] && s->z[k] <= s->bbox_max[2]);
        uint8_t i = s->palette_index[k];
        CHECK(i != 0 && s->r[k] == s->palette[i][0] && s->a[k] == s->palette[i][3]);
        if (test_failures > 20) break;
    }
    svdag_vox_scene_destroy(s);
}

/* Offsets of the size fields of the top-level chunks: mutating them
 * exercises the bounds checks far more often than random positions. */
static size_t collect_size_fields(const uint8_t *data, size_t size, size_t *out, size_t max) {
    size_t n = 0, pos = 20;
    while (pos + 12 <= size && n + 2 <= max) {
        out[n++] = pos + 4;
        out[n++] = pos + 8;
        uint32_t content = (uint32_t)data[pos + 4] | (uint32_t)data[pos + 5] << 8 |
                           (uint32_t)data[pos + 6] << 16 | (uint32_t)data[pos + 7] << 24;
        uint32_t children = (uint32_t)data[pos + 8] | (uint32_t)data[pos + 9] << 8 |
                            (uint32_t)data[pos + 10] << 16 | (uint32_t)data[pos + 11] << 24;
        /* Fields just inside the content (counts, ids, dict lengths). */
        for (size_t f = 12; f < 40 && f < 12u + content && n < max; f += 4) out[n++] = pos + f;
        pos += 12u + (size_t)content + children;
    }
    return n;
}

static void mutate(uint8_t *buf, size_t size, const size_t *fields, size_t field_count) {
    static const uint32_t interesting[] = {
        0u,    1u,          2u,          3u,          4u,          7u,       8u,  255u, 256u, 1023u,
        1024u, 0x7fffffffu, 0x80000000u, 0xffffffffu, 0xfffffffeu, 0x10000u, 52u, 17u,  127u};
    int edits = 1 + (int)random_below(4);
    for (int e = 0; e < edits; e++) {
        uint32_t kind = next_random() % 4;
        if (kind == 0) {
            buf[random_below(size)] = (uint8_t)next_random();
        } else if (kind == 1) {
            buf[random_below(size)] ^= (uint8_t)(1u << (next_random() % 8));
        } else if (size >= 4) {
            size_t at = (kind == 2 && field_count) ? fields[random_below(field_count)]
                                                   : random_below(size - 3);
            if (at + 4 > size) continue;
            uint32_t v = interesting[random_below(sizeof(interesting) / sizeof(interesting[0]))];
            if (next_random() & 1) v = (uint32_t)((int64_t)v + (int64_t)(next_random() % 9) - 4);
            for (int b = 0; b < 4; b++) buf[at + (size_t)b] = (uint8_t)(v >> (8 * b));
        }
    }
}

static void fuzz_input(const char *name, const uint8_t *data, size_t size, unsigned mutations,
                       size_t max_truncations) {
    int before = test_failures;
    unsigned long loaded_before = inputs_loaded, tried_before = inputs_tried;

    /* The untouched input must load. */
    svdag_vox_scene *s = NULL;
    CHECK_EQ_I64(svdag_vox_load_memory(data, size, NULL, &s, NULL), SVDAG_OK);
    svdag_vox_scene_destroy(s);

    /* Truncations: every length for small inputs, else evenly spread ones
     * plus every length of the first kilobyte. Copies, so ASan sees reads
     * past the end. */
    size_t step = size <= max_truncations ? 1 : size / max_truncations;
    for (size_t n = 0; n < size; n += (n < 1024 ? 1 : step)) {
        uint8_t *copy = malloc(n ? n : 1);
        memcpy(copy, data, n);
        check_one(copy, n);
        free(copy);
    }

    size_t fields[4096];
    size_t field_count = collect_size_fields(data, size, fields, 4096);
    uint8_t *buf = malloc(size);
    for (unsigned i = 0; i < mutations && test_failures == before; i++) {
        memcpy(buf, data, size);
        mutate(buf, size, fields, field_count);
        size_t n = (next_random() % 8 == 0) ? random_below(size + 1) : size;
        check_one(buf, n);
    }
    free(buf);
    printf("%s %s: %lu inputs, %lu loaded\n", test_failures == before ? "PASS" : "FAIL", name,
           inputs_tried - tried_before, inputs_loaded - loaded_before);
}

static void build_scene(vt_buf *buf) {
    static const uint8_t m0[] = {0, 0, 0, 10, 2, 0, 0, 11, 0, 2, 0, 12};
    static const uint8_t m1[] = {0, 0, 0, 20, 3, 1, 1, 21, 1, 0, 1, 22};
    vt_begin_main(buf, 150);
    vt_put_model(buf, 3, 3, 1, m0, 3);
    vt_put_model(buf, 4, 2, 2, m1, 3);
    vt_put_transform(buf, 0, 1, -1, NULL, NULL, 0);
    static const int32_t children[] = {2, 4, 6};
    vt_put_group(buf, 1, children, 3);
    vt_put_transform(buf, 2, 3, 0, NULL, "10 20 30", 0);
    vt_put_shape(buf, 3, 0);
    vt_put_transform(buf, 4, 5, 1, "17", "-5 0 7", 0);
    vt_put_shape(buf, 5, 1);
    vt_put_transform(buf, 6, 3, 0, "52", "0 0 0", 1);
    vt_put_layer(buf, 0, 0);
    vt_put_layer(buf, 1, 1);
    uint8_t entries[256][4];
    for (int k = 0; k < 256; k++)
        for (int c = 0; c < 4; c++) entries[k][c] = (uint8_t)(k * (c + 1));
    vt_put_rgba(buf, (const uint8_t(*)[4])entries);
    size_t c = vt_begin_chunk(buf, "NOTE");
    vt_put_i32(buf, 1);
    vt_put_string(buf, "note");
    vt_end_chunk(buf, c);
    vt_end_main(buf);
}

int main(int argc, char **argv) {
    vt_buf scene = {0};
    build_scene(&scene);
    fuzz_input("synthetic scene", scene.data, scene.size, 20000, 100000);
    vt_buf_free(&scene);

    const char *dir = argc > 1 ? argv[1] : "../shared/data/vox";
    static const char *const files[] = {"chr_mayor.vox", "test_multiple_model_scene.vox"};
    for (size_t i = 0; i < sizeof(files) / sizeof(files[0]); i++) {
        char path[4096];
        snprintf(path, sizeof(path), "%s/%s", dir, files[i]);
        size_t size = 0;
        uint8_t *data = test_read_file(path, &size);
        if (!data) {
            printf("SKIP %s: not found in %s (shared data absent)\n", files[i], dir);
            continue;
        }
        fuzz_input(files[i], data, size, size < 4096 ? 4000 : 1500, 1500);
        free(data);
    }
    return test_failures ? 1 : 0;
}
