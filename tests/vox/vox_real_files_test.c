/* Loads every .vox file of the shared data set (argv[1], normally
 * ../shared/data/vox) and compares the importer's voxels with a second,
 * deliberately different implementation written here: a flat chunk walk,
 * 3x3 floating-point matrices, and the pivot rule in its published form
 * floor(R * (v + 0.5 - floor(size / 2))) + t. Exit code 77 (skipped) when
 * the folder is absent. */
#include "svdag_vox.h"
#include "svdag_testing.h"
#include "testing_vox.h"

#include <dirent.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

enum {
    MAX_REF_NODES = 1 << 16,
    MAX_REF_MODELS = 1 << 16
};

typedef struct ref_model {
    int size[3];
    const uint8_t *entries;
    uint32_t count;
} ref_model;

typedef struct ref_node {
    int type; /* 0 absent, 1 nTRN, 2 nGRP, 3 nSHP */
    int child, layer, hidden;
    double rot[3][3];
    double t[3];
    int *children;
    int child_count;
    int model;
} ref_node;

typedef struct ref_voxel {
    int32_t x, y, z;
    uint32_t seq;
    uint8_t index;
} ref_voxel;

typedef struct reference {
    const uint8_t *data;
    size_t size;
    ref_model models[MAX_REF_MODELS];
    int model_count;
    ref_node *nodes; /* indexed by node id */
    int node_count;
    int hidden_layer[256];
    int has_rgba;
    uint8_t palette[256][4];
    ref_voxel *voxels;
    size_t voxel_count, voxel_capacity;
    uint32_t instance_count;
} reference;

static int32_t rd32(const uint8_t *p) {
    uint32_t u = (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
    int32_t v;
    memcpy(&v, &u, 4);
    return v;
}

/* Reads a DICT at *p and returns the value of key as a C string in out (or
 * leaves out empty). The shared files are well formed; this walker does not
 * defend against damage. */
static const uint8_t *read_dict(const uint8_t *p, const char *key, char *out, size_t out_size,
                                const char *key2, char *out2) {
    int n = rd32(p);
    p += 4;
    if (out) out[0] = '\0';
    if (out2) out2[0] = '\0';
    for (int i = 0; i < n; i++) {
        int kl = rd32(p);
        const char *k = (const char *)p + 4;
        p += 4 + kl;
        int vl = rd32(p);
        const char *v = (const char *)p + 4;
        p += 4 + vl;
        char *dst = NULL;
        if (key && (size_t)kl == strlen(key) && memcmp(k, key, (size_t)kl) == 0) dst = out;
        if (key2 && (size_t)kl == strlen(key2) && memcmp(k, key2, (size_t)kl) == 0) dst = out2;
        if (dst && (size_t)vl < out_size) {
            memcpy(dst, v, (size_t)vl);
            dst[vl] = '\0';
        }
    }
    return p;
}

static void rotation_matrix(int bits, double m[3][3]) {
    memset(m, 0, 9 * sizeof(double));
    int c0 = bits & 3, c1 = (bits >> 2) & 3, c2 = 3 - c0 - c1;
    int cols[3] = {c0, c1, c2};
    for (int row = 0; row < 3; row++) m[row][cols[row]] = (bits >> (4 + row)) & 1 ? -1.0 : 1.0;
}

static int walk_chunks(reference *ref) {
    const uint8_t *d = ref->data;
    if (ref->size < 20 || memcmp(d, "VOX ", 4) != 0 || memcmp(d + 8, "MAIN", 4) != 0) return 0;
    size_t end = 20 + (size_t)rd32(d + 12) + (size_t)rd32(d + 16);
    size_t pos = 20 + (size_t)rd32(d + 12);
    int pending[3] = {0, 0, 0};
    while (pos + 12 <= end) {
        const uint8_t *c = d + pos + 12;
        size_t content = (size_t)rd32(d + pos + 4), children = (size_t)rd32(d + pos + 8);
        const uint8_t *id = d + pos;
        if (memcmp(id, "SIZE", 4) == 0) {
            for (int i = 0; i < 3; i++) pending[i] = rd32(c + 4 * i);
        } else if (memcmp(id, "XYZI", 4) == 0) {
            ref_model *m = &ref->models[ref->model_count++];
            memcpy(m->size, pending, sizeof(pending));
            m->count = (uint32_t)rd32(c);
            m->entries = c + 4;
        } else if (memcmp(id, "RGBA", 4) == 0) {
            ref->has_rgba = 1;
            for (int i = 1; i < 256; i++) memcpy(ref->palette[i], c + 4 * (i - 1), 4);
        } else if (memcmp(id, "LAYR", 4) == 0) {
            char hidden[8];
            int layer = rd32(c);
            read_dict(c + 4, "_hidden", hidden, sizeof(hidden), NULL, NULL);
            if (layer >= 0 && layer < 256) ref->hidden_layer[layer] = hidden[0] == '1';
        } else if (memcmp(id, "nTRN", 4) == 0 || memcmp(id, "nGRP", 4) == 0 ||
                   memcmp(id, "nSHP", 4) == 0) {
            int node_id = rd32(c);
            if (node_id < 0 || node_id >= MAX_REF_NODES) return 0;
            ref_node *n = &ref->nodes[node_id];
            if (node_id >= ref->node_count) ref->node_count = node_id + 1;
            if (id[1] == 'T') {
                char hidden[8], r[64], t[64];
                const uint8_t *p = read_dict(c + 4, "_hidden", hidden, sizeof(hidden), NULL, NULL);
                n->type = 1;
                n->hidden = hidden[0] == '1';
                n->child = rd32(p);
                n->layer = rd32(p + 8);
                int frames = rd32(p + 12);
                rotation_matrix(4, n->rot);
                if (frames > 0) {
                    read_dict(p + 16, "_r", r, sizeof(t), "_t", t);
                    if (r[0]) rotation_matrix(atoi(r), n->rot);
                    long long tx = 0, ty = 0, tz = 0;
                    if (t[0] && sscanf(t, "%lld %lld %lld", &tx, &ty, &tz) != 3) return 0;
                    n->t[0] = (double)tx;
                    n->t[1] = (double)ty;
                    n->t[2] = (double)tz;
                }
            } else if (id[1] == 'G') {
                const uint8_t *p = read_dict(c + 4, NULL, NULL, 0, NULL, NULL);
                n->type = 2;
                n->child_count = rd32(p);
                n->children = calloc((size_t)n->child_count + 1, sizeof(int));
                for (int i = 0; i < n->child_count; i++) n->children[i] = rd32(p + 4 + 4 * i);
            } else {
                const uint8_t *p = read_dict(c + 4, NULL, NULL, 0, NULL, NULL);
                n->type = 3;
                n->model = rd32(p + 4);
            }
        }
        pos += 12 + content + children;
    }
    return 1;
}

static void add_voxel(reference *ref, double x, double y, double z, uint8_t index) {
    if (ref->voxel_count == ref->voxel_capacity) {
        ref->voxel_capacity = ref->voxel_capacity ? 2 * ref->voxel_capacity : 4096;
        ref->voxels = realloc(ref->voxels, ref->voxel_capacity * sizeof(ref_voxel));
        if (!ref->voxels) exit(2);
    }
    ref_voxel *v = &ref->voxels[ref->voxel_count];
    v->x = (int32_t)x;
    v->y = (int32_t)y;
    v->z = (int32_t)z;
    v->seq = (uint32_t)ref->voxel_count;
    v->index = index;
    ref->voxel_count++;
}

static void place_model(reference *ref, int model, double rot[3][3], const double t[3],
                        int centered) {
    const ref_model *m = &ref->models[model];
    ref->instance_count++;
    for (uint32_t e = 0; e < m->count; e++) {
        const uint8_t *v = m->entries + 4 * e;
        if (v[3] == 0) continue;
        if (!centered) {
            add_voxel(ref, v[0], v[1], v[2], v[3]);
            continue;
        }
        double c[3];
        for (int i = 0; i < 3; i++) c[i] = v[i] + 0.5 - floor(m->size[i] / 2.0);
        double w[3];
        for (int i = 0; i < 3; i++)
            w[i] = floor(rot[i][0] * c[0] + rot[i][1] * c[1] + rot[i][2] * c[2]) + t[i];
        add_voxel(ref, w[0], w[1], w[2], v[3]);
    }
}

static void traverse(reference *ref, int node_id, double rot[3][3], const double t[3]) {
    const ref_node *n = &ref->nodes[node_id];
    if (n->type == 1) {
        if (n->hidden || (n->layer >= 0 && n->layer < 256 && ref->hidden_layer[n->layer])) return;
        double r2[3][3], t2[3];
        for (int i = 0; i < 3; i++) {
            t2[i] = t[i];
            for (int j = 0; j < 3; j++) {
                r2[i][j] = 0;
                for (int k = 0; k < 3; k++) r2[i][j] += rot[i][k] * n->rot[k][j];
                t2[i] += rot[i][j] * n->t[j];
            }
        }
        traverse(ref, n->child, r2, t2);
    } else if (n->type == 2) {
        for (int i = 0; i < n->child_count; i++) traverse(ref, n->children[i], rot, t);
    } else if (n->type == 3) {
        place_model(ref, n->model, rot, t, 1);
    }
}

static int compare_ref(const void *pa, const void *pb) {
    const ref_voxel *a = pa, *b = pb;
    if (a->x != b->x) return a->x < b->x ? -1 : 1;
    if (a->y != b->y) return a->y < b->y ? -1 : 1;
    if (a->z != b->z) return a->z < b->z ? -1 : 1;
    return a->seq < b->seq ? -1 : a->seq > b->seq;
}

/* Keeps the last emitted voxel of each position, sorted by position. */
static size_t resolve_overlaps(reference *ref) {
    qsort(ref->voxels, ref->voxel_count, sizeof(ref_voxel), compare_ref);
    size_t out = 0;
    for (size_t i = 0; i < ref->voxel_count; i++) {
        const ref_voxel *v = &ref->voxels[i];
        int last = i + 1 == ref->voxel_count || ref->voxels[i + 1].x != v->x ||
                   ref->voxels[i + 1].y != v->y || ref->voxels[i + 1].z != v->z;
        if (last) ref->voxels[out++] = *v;
    }
    return out;
}

static void check_file(const char *dir, const char *name) {
    char path[4096];
    snprintf(path, sizeof(path), "%s/%s", dir, name);
    int before = test_failures;

    reference *ref = calloc(1, sizeof(reference));
    ref->nodes = calloc(MAX_REF_NODES, sizeof(ref_node));
    uint8_t *data = test_read_file(path, &ref->size);
    ref->data = data;
    CHECK(data != NULL && ref->nodes != NULL);
    if (!data || !ref->nodes || !walk_chunks(ref)) {
        fprintf(stderr, "%s: the reference walker cannot read it\n", name);
        test_failures++;
        goto done;
    }
    if (!ref->has_rgba) vt_default_palette_by_rule(ref->palette);

    double identity[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, zero[3] = {0, 0, 0};
    if (ref->node_count == 0) {
        for (int m = 0; m < ref->model_count; m++) place_model(ref, m, identity, zero, 0);
    } else {
        traverse(ref, 0, identity, zero);
    }
    uint64_t placed = ref->voxel_count;
    size_t unique = resolve_overlaps(ref);

    svdag_error err_error;

    char *err = err_error.message;
    svdag_vox_scene *s = NULL;
    svdag_result r = svdag_vox_load_file(path, NULL, &s, &err_error);
    if (r != SVDAG_OK) {
        fprintf(stderr, "%s: %s: %s\n", name, svdag_result_string(r), err);
        test_failures++;
        goto done;
    }
    CHECK_EQ_I64(s->model_count, ref->model_count);
    CHECK_EQ_I64(s->instance_count, ref->instance_count);
    CHECK_EQ_I64(s->has_palette_chunk, ref->has_rgba);
    CHECK_EQ_I64(s->placed_voxel_count, placed);
    CHECK_EQ_I64(s->voxel_count, unique);

    if (s->voxel_count == unique) {
        ref_voxel *got = malloc(unique * sizeof(ref_voxel) + 1);
        for (size_t k = 0; k < unique; k++) {
            got[k].x = s->x[k];
            got[k].y = s->y[k];
            got[k].z = s->z[k];
            got[k].seq = (uint32_t)k;
            got[k].index = s->palette_index[k];
        }
        qsort(got, unique, sizeof(ref_voxel), compare_ref);
        size_t mismatches = 0;
        for (size_t k = 0; k < unique; k++) {
            const ref_voxel *a = &got[k], *e = &ref->voxels[k];
            if (a->x != e->x || a->y != e->y || a->z != e->z || a->index != e->index) {
                if (mismatches++ < 5)
                    fprintf(stderr, "%s: voxel %zu is %d %d %d #%d, expected %d %d %d #%d\n", name,
                            k, (int)a->x, (int)a->y, (int)a->z, a->index, (int)e->x, (int)e->y,
                            (int)e->z, e->index);
            }
            /* The colour must be the palette entry of that index. */
            uint32_t i = a->seq;
            const uint8_t *want = ref->palette[a->index];
            if (s->r[i] != want[0] || s->g[i] != want[1] || s->b[i] != want[2] ||
                s->a[i] != want[3]) {
                if (mismatches++ < 5)
                    fprintf(stderr, "%s: voxel %u has the wrong colour\n", name, (unsigned)i);
            }
        }
        CHECK_EQ_I64(mismatches, 0);
        if (unique > 0) {
            CHECK_EQ_I64(s->bbox_min[0], ref->voxels[0].x);
            CHECK_EQ_I64(s->bbox_max[0], ref->voxels[unique - 1].x);
            int32_t lo[3] = {INT32_MAX, INT32_MAX, INT32_MAX};
            int32_t hi[3] = {INT32_MIN, INT32_MIN, INT32_MIN};
            for (size_t k = 0; k < unique; k++) {
                int32_t p[3] = {ref->voxels[k].x, ref->voxels[k].y, ref->voxels[k].z};
                for (int a = 0; a < 3; a++) {
                    if (p[a] < lo[a]) lo[a] = p[a];
                    if (p[a] > hi[a]) hi[a] = p[a];
                }
            }
            for (int a = 0; a < 3; a++) {
                CHECK_EQ_I64(s->bbox_min[a], lo[a]);
                CHECK_EQ_I64(s->bbox_max[a], hi[a]);
            }
        }
        free(got);
    }

    if (ref->node_count == 0 && ref->model_count == 1) {
        /* A single model without scene graph: one voxel per solid XYZI
         * entry (MagicaVoxel never repeats a coordinate), at its own
         * coordinates inside the model size. */
        uint32_t solid = 0;
        for (uint32_t e = 0; e < ref->models[0].count; e++)
            solid += ref->models[0].entries[4 * e + 3] != 0;
        CHECK_EQ_I64(s->voxel_count, solid);
        CHECK(s->bbox_min[0] >= 0 && s->bbox_max[0] < ref->models[0].size[0]);
        CHECK(s->bbox_min[1] >= 0 && s->bbox_max[1] < ref->models[0].size[1]);
        CHECK(s->bbox_min[2] >= 0 && s->bbox_max[2] < ref->models[0].size[2]);
    }
    if (strcmp(name, "test_multiple_model_scene.vox") == 0) {
        /* Its models are 8^3 or smaller, so a span beyond 8 voxels means the
         * translations were applied; it places shared models several times. */
        CHECK(s->bbox_max[0] - s->bbox_min[0] > 64);
        CHECK(s->bbox_max[1] - s->bbox_min[1] > 64);
        CHECK(s->instance_count > s->model_count);
        CHECK(s->model_count > 1);
        /* Its tiles abut without colliding when the pivot rule is right;
         * the rule without the half-voxel shift makes 424 voxels collide. */
        CHECK_EQ_I64(s->voxel_count, s->placed_voxel_count);
    }

    printf("  %-32s v%u models %3u instances %3u voxels %7zu bbox %d %d %d .. %d %d %d%s\n", name,
           (unsigned)s->version, (unsigned)s->model_count, (unsigned)s->instance_count,
           s->voxel_count, (int)s->bbox_min[0], (int)s->bbox_min[1], (int)s->bbox_min[2],
           (int)s->bbox_max[0], (int)s->bbox_max[1], (int)s->bbox_max[2],
           s->has_palette_chunk ? "" : " (default palette)");
    svdag_vox_scene_destroy(s);

done:
    if (ref->nodes)
        for (int i = 0; i < ref->node_count; i++) free(ref->nodes[i].children);
    free(ref->nodes);
    free(ref->voxels);
    free(ref);
    free(data);
    printf("%s %s\n", test_failures == before ? "PASS" : "FAIL", name);
}

static int compare_names(const void *a, const void *b) {
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

int main(int argc, char **argv) {
    const char *dir = argc > 1 ? argv[1] : "../shared/data/vox";
    DIR *d = opendir(dir);
    if (!d) {
        printf("SKIP: the shared .vox data folder %s is absent\n", dir);
        return 77;
    }
    char *names[1024];
    size_t count = 0;
    struct dirent *entry;
    while ((entry = readdir(d)) != NULL && count < 1024) {
        size_t n = strlen(entry->d_name);
        if (n > 4 && strcmp(entry->d_name + n - 4, ".vox") == 0) {
            names[count] = malloc(n + 1);
            memcpy(names[count], entry->d_name, n + 1);
            count++;
        }
    }
    closedir(d);
    if (count == 0) {
        printf("SKIP: no .vox files in %s\n", dir);
        return 77;
    }
    qsort(names, count, sizeof(names[0]), compare_names);
    for (size_t i = 0; i < count; i++) {
        check_file(dir, names[i]);
        free(names[i]);
    }
    printf("%zu files, %d failed checks\n", count, test_failures);
    return test_failures ? 1 : 0;
}
