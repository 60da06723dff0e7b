/* Places every instance's voxels in world space, merges overlaps (the voxel
 * emitted last wins) and owns the memory of the resulting scene.
 *
 * The pivot rule. MagicaVoxel rotates a model about the lattice corner
 * p = floor(size / 2): the voxel cell [v, v+1) is moved to
 * R * ([v, v+1) - p) + t, whose lower corner on each axis is the world voxel.
 * With the voxel centre c = v + 0.5 - p that is floor(R * c) + t, which on an
 * axis kept positive is v - p + t and on a negated axis p - v - 1 + t.
 * Subtracting the pivot before rotating without the half-voxel shift
 * (R * (v - p) + t) is off by one on negated axes: on
 * ../shared/data/vox/test_multiple_model_scene.vox it makes 424 voxels of
 * adjacent 8^3 tiles collide, while the rule here places its 12,926 voxels
 * with no collision. ogt_vox (opengametools) documents the same pivot. */
#include "vox_internal.h"

#include <string.h>

/* The scene handed to the caller sits at the start of this block, so that
 * svdag_vox_scene_destroy can find the allocator and the array sizes. */
typedef struct scene_storage {
    svdag_vox_scene scene;
    svdag_allocator allocator;
    void *arrays;
    size_t arrays_size;
} scene_storage;

#define HASH_EMPTY UINT32_MAX

void vox_place_voxel(const vox_instance *inst, const vox_model *model, const uint8_t v[3],
                     int64_t out_world[3]) {
    for (int i = 0; i < 3; i++) {
        int axis = inst->transform.axis[i];
        int64_t pivot = inst->centered ? model->size[axis] / 2 : 0;
        int64_t local = v[axis];
        int64_t offset = inst->transform.sign[i] > 0 ? local - pivot : pivot - local - 1;
        out_world[i] = inst->transform.translation[i] + offset;
    }
}

/* Checks that the whole model box of an instance has 32-bit coordinates,
 * so that no single voxel needs checking. */
static svdag_result check_instance_range(vox_context *ctx, const vox_instance *inst,
                                         const vox_model *model) {
    for (int i = 0; i < 3; i++) {
        int axis = inst->transform.axis[i];
        int64_t pivot = inst->centered ? model->size[axis] / 2 : 0;
        int64_t t = inst->transform.translation[i];
        int64_t lo, hi;
        if (inst->transform.sign[i] > 0) {
            lo = t - pivot;
            hi = t + (int64_t)model->size[axis] - 1 - pivot;
        } else {
            lo = t + pivot - (int64_t)model->size[axis];
            hi = t + pivot - 1;
        }
        if (lo < INT32_MIN || hi > INT32_MAX)
            return vox_fail(ctx, SVDAG_ERR_MALFORMED,
                            "an instance of model %u spans %lld..%lld on axis %d, outside the "
                            "32-bit coordinate range",
                            (unsigned)inst->model_index, (long long)lo, (long long)hi, i);
    }
    return SVDAG_OK;
}

static uint64_t hash_position(int32_t x, int32_t y, int32_t z) {
    /* splitmix64 finaliser over the packed coordinates */
    uint64_t h = ((uint64_t)(uint32_t)x << 32 | (uint32_t)y) ^
                 ((uint64_t)(uint32_t)z * 0x9e3779b97f4a7c15ull);
    h ^= h >> 30;
    h *= 0xbf58476d1ce4e5b9ull;
    h ^= h >> 27;
    h *= 0x94d049bb133111ebull;
    h ^= h >> 31;
    return h;
}

static size_t hash_capacity_for(uint64_t count) {
    size_t capacity = 16;
    while (capacity < count * 2) capacity *= 2;
    return capacity;
}

static void carve_arrays(svdag_vox_scene *s, uint8_t *block, size_t capacity) {
    /* int32 arrays first: the block is suitably aligned for them. */
    s->x = (int32_t *)(void *)block;
    s->y = s->x + capacity;
    s->z = s->y + capacity;
    uint8_t *bytes = (uint8_t *)(s->z + capacity);
    s->r = bytes;
    s->g = s->r + capacity;
    s->b = s->g + capacity;
    s->a = s->b + capacity;
    s->palette_index = s->a + capacity;
}

static void compute_bbox(svdag_vox_scene *s) {
    if (s->voxel_count == 0) {
        for (int i = 0; i < 3; i++) {
            s->bbox_min[i] = 0;
            s->bbox_max[i] = -1;
        }
        return;
    }
    int32_t lo[3] = {s->x[0], s->y[0], s->z[0]};
    int32_t hi[3] = {s->x[0], s->y[0], s->z[0]};
    for (size_t k = 1; k < s->voxel_count; k++) {
        int32_t p[3] = {s->x[k], s->y[k], s->z[k]};
        for (int i = 0; i < 3; i++) {
            if (p[i] < lo[i]) lo[i] = p[i];
            if (p[i] > hi[i]) hi[i] = p[i];
        }
    }
    memcpy(s->bbox_min, lo, sizeof(lo));
    memcpy(s->bbox_max, hi, sizeof(hi));
}

static void place_instance(svdag_vox_scene *s, const vox_file *file, const vox_instance *inst,
                           uint32_t *table, size_t table_mask) {
    const vox_model *model = (const vox_model *)file->models.data + inst->model_index;
    for (uint32_t e = 0; e < model->entry_count; e++) {
        const uint8_t *entry = model->entries + (size_t)e * 4u;
        uint8_t color_index = entry[3];
        if (color_index == 0) continue;
        int64_t world[3];
        vox_place_voxel(inst, model, entry, world);
        /* check_instance_range proved these fit. */
        int32_t x = (int32_t)world[0], y = (int32_t)world[1], z = (int32_t)world[2];
        size_t slot = (size_t)hash_position(x, y, z) & table_mask;
        size_t k;
        for (;;) {
            uint32_t held = table[slot];
            if (held == HASH_EMPTY) {
                k = s->voxel_count++;
                table[slot] = (uint32_t)k;
                s->x[k] = x;
                s->y[k] = y;
                s->z[k] = z;
                break;
            }
            if (s->x[held] == x && s->y[held] == y && s->z[held] == z) {
                k = held;
                break;
            }
            slot = (slot + 1) & table_mask;
        }
        const uint8_t *rgba = file->palette[color_index];
        s->r[k] = rgba[0];
        s->g[k] = rgba[1];
        s->b[k] = rgba[2];
        s->a[k] = rgba[3];
        s->palette_index[k] = color_index;
    }
}

svdag_result vox_build_scene(vox_context *ctx, const vox_file *file, const vox_vec *instances,
                             const vox_limits *limits, svdag_vox_scene **out_scene) {
    const vox_instance *inst = instances->data;
    const vox_model *models = file->models.data;
    uint64_t placed = 0;
    for (size_t i = 0; i < instances->count; i++) {
        const vox_model *model = &models[inst[i].model_index];
        svdag_result r = check_instance_range(ctx, &inst[i], model);
        if (r != SVDAG_OK) return r;
        placed += model->solid_count;
        if (placed > limits->max_voxels)
            return vox_fail(ctx, SVDAG_ERR_LIMIT_EXCEEDED,
                            "the scene places more than %llu voxels (max_voxels)",
                            (unsigned long long)limits->max_voxels);
    }

    scene_storage *storage = vox_alloc(ctx, sizeof(*storage));
    if (!storage) return vox_fail(ctx, SVDAG_ERR_OUT_OF_MEMORY, "out of memory for the scene");
    memset(storage, 0, sizeof(*storage));
    storage->allocator = ctx->allocator;
    svdag_vox_scene *s = &storage->scene;

    /* max_voxels is at most 2^32 - 2, so the slot indices fit in uint32. */
    size_t capacity = (size_t)placed;
    if (capacity > 0) {
        if (capacity > SIZE_MAX / (3u * sizeof(int32_t) + 5u) / 2u) {
            svdag_vox_scene_destroy(s);
            return vox_fail(ctx, SVDAG_ERR_OUT_OF_MEMORY,
                            "%llu voxels do not fit this address space",
                            (unsigned long long)placed);
        }
        storage->arrays_size = capacity * (3u * sizeof(int32_t) + 5u);
        storage->arrays = vox_alloc(ctx, storage->arrays_size);
        size_t table_capacity = hash_capacity_for(placed);
        uint32_t *table = vox_alloc_array(ctx, table_capacity, sizeof(uint32_t));
        if (!storage->arrays || !table) {
            vox_free(ctx, table, table_capacity * sizeof(uint32_t));
            svdag_vox_scene_destroy(s);
            return vox_fail(ctx, SVDAG_ERR_OUT_OF_MEMORY, "out of memory for %llu voxels",
                            (unsigned long long)placed);
        }
        memset(table, 0xff, table_capacity * sizeof(uint32_t));
        carve_arrays(s, storage->arrays, capacity);
        for (size_t i = 0; i < instances->count; i++)
            place_instance(s, file, &inst[i], table, table_capacity - 1);
        vox_free(ctx, table, table_capacity * sizeof(uint32_t));
    }

    compute_bbox(s);
    s->model_count = (uint32_t)file->models.count;
    s->instance_count = (uint32_t)instances->count;
    s->placed_voxel_count = placed;
    s->version = file->version;
    s->has_palette_chunk = file->has_palette;
    memcpy(s->palette, file->palette, sizeof(s->palette));
    if (s->voxel_count == 0) {
        s->x = s->y = s->z = NULL;
        s->r = s->g = s->b = s->a = s->palette_index = NULL;
    }
    *out_scene = s;
    return SVDAG_OK;
}

void svdag_vox_scene_destroy(svdag_vox_scene *scene) {
    if (!scene) return;
    scene_storage *storage = (scene_storage *)(void *)scene;
    svdag_allocator allocator = storage->allocator;
    if (storage->arrays) allocator.free(allocator.user, storage->arrays, storage->arrays_size);
    allocator.free(allocator.user, storage, sizeof(*storage));
}

svdag_result svdag_vox_scene_pack(const svdag_vox_scene *scene, uint32_t *out_xyz,
                                  uint8_t *out_rgba) {
    if (!scene || (!out_xyz && scene->voxel_count > 0)) return SVDAG_ERR_INVALID_ARGUMENT;
    for (size_t k = 0; k < scene->voxel_count; k++) {
        /* Differences of int32 values within the bbox fit in uint32. */
        out_xyz[3 * k + 0] = (uint32_t)((int64_t)scene->x[k] - scene->bbox_min[0]);
        out_xyz[3 * k + 1] = (uint32_t)((int64_t)scene->y[k] - scene->bbox_min[1]);
        out_xyz[3 * k + 2] = (uint32_t)((int64_t)scene->z[k] - scene->bbox_min[2]);
        if (out_rgba) {
            out_rgba[4 * k + 0] = scene->r[k];
            out_rgba[4 * k + 1] = scene->g[k];
            out_rgba[4 * k + 2] = scene->b[k];
            out_rgba[4 * k + 3] = scene->a[k];
        }
    }
    return SVDAG_OK;
}
