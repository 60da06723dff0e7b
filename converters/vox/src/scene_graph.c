/* Flattens the scene graph into model instances. The root is node 0 (the
 * nTRN MagicaVoxel writes first). Traversal is depth-first with group
 * children in file order; that order is the emission order in which later
 * voxels win overlaps. nTRN nodes compose their transform onto the parent's;
 * nGRP nodes only branch; nSHP nodes emit an instance of their model.
 * MagicaVoxel always alternates nTRN and nGRP/nSHP, but any nesting is
 * accepted as long as it has no cycle. Nodes may be shared (one nSHP placed
 * by many nTRN); the visit and instance limits keep a graph that shares
 * groups from multiplying without bound. */
#include "vox_internal.h"

#include <stdlib.h>
#include <string.h>

static int compare_node_id(const void *a, const void *b) {
    int32_t x = ((const vox_node *)a)->id, y = ((const vox_node *)b)->id;
    return (x > y) - (x < y);
}

static int compare_layer_id(const void *a, const void *b) {
    int32_t x = ((const vox_layer *)a)->id, y = ((const vox_layer *)b)->id;
    return (x > y) - (x < y);
}

static const char *node_chunk_name(const vox_node *node) {
    switch (node->type) {
    case VOX_NODE_TRANSFORM: return "nTRN";
    case VOX_NODE_GROUP: return "nGRP";
    default: return "nSHP";
    }
}

typedef struct graph_walk {
    vox_context *ctx;
    const vox_file *file;
    const vox_limits *limits;
    const vox_node *nodes; /* sorted by id */
    size_t node_count;
    const vox_layer *layers; /* sorted by id */
    size_t layer_count;
    uint8_t *on_path; /* per node: currently being visited (cycle check) */
    uint64_t visits;
    uint64_t visit_limit;
    vox_vec *instances;
} graph_walk;

static const vox_node *find_node(const graph_walk *walk, int32_t id) {
    vox_node key;
    key.id = id;
    return bsearch(&key, walk->nodes, walk->node_count, sizeof(vox_node), compare_node_id);
}

static int layer_is_hidden(const graph_walk *walk, int32_t layer_id) {
    if (walk->layer_count == 0) return 0; /* bsearch must not see a NULL base */
    vox_layer key;
    key.id = layer_id;
    const vox_layer *layer =
        bsearch(&key, walk->layers, walk->layer_count, sizeof(vox_layer), compare_layer_id);
    /* A layer id without a LAYR chunk (MagicaVoxel writes -1 for the root
     * and for groups) is treated as visible. */
    return layer && layer->hidden;
}

static svdag_result emit_instance(graph_walk *walk, const vox_node *shape,
                                  const vox_transform *transform) {
    vox_context *ctx = walk->ctx;
    if (shape->model_id < 0 || (size_t)shape->model_id >= walk->file->models.count)
        return vox_fail(ctx, SVDAG_ERR_MALFORMED,
                        "nSHP chunk at offset %zu: node %d uses model %d, the file has %zu models",
                        shape->chunk_offset, (int)shape->id, (int)shape->model_id,
                        walk->file->models.count);
    if (walk->instances->count >= walk->limits->max_instances)
        return vox_fail(ctx, SVDAG_ERR_LIMIT_EXCEEDED,
                        "the scene graph places more than %llu instances (max_instances)",
                        (unsigned long long)walk->limits->max_instances);
    vox_instance *inst;
    svdag_result r = vox_vec_push(ctx, walk->instances, (void **)&inst);
    if (r != SVDAG_OK) return r;
    inst->model_index = (uint32_t)shape->model_id;
    inst->centered = 1;
    inst->transform = *transform;
    return SVDAG_OK;
}

static svdag_result visit(graph_walk *walk, const vox_node *node, const vox_transform *parent,
                          unsigned depth);

static svdag_result visit_child(graph_walk *walk, const vox_node *parent_node, int32_t child_id,
                                const vox_transform *transform, unsigned depth) {
    const vox_node *child = find_node(walk, child_id);
    if (!child)
        return vox_fail(walk->ctx, SVDAG_ERR_MALFORMED,
                        "%s chunk at offset %zu: node %d refers to node %d, which does not exist",
                        node_chunk_name(parent_node), parent_node->chunk_offset,
                        (int)parent_node->id, (int)child_id);
    return visit(walk, child, transform, depth + 1);
}

static svdag_result visit(graph_walk *walk, const vox_node *node, const vox_transform *parent,
                          unsigned depth) {
    vox_context *ctx = walk->ctx;
    size_t index = (size_t)(node - walk->nodes);
    if (depth >= VOX_MAX_GRAPH_DEPTH)
        return vox_fail(ctx, SVDAG_ERR_LIMIT_EXCEEDED,
                        "%s chunk at offset %zu: the scene graph nests deeper than %u nodes",
                        node_chunk_name(node), node->chunk_offset, VOX_MAX_GRAPH_DEPTH);
    if (walk->on_path[index])
        return vox_fail(ctx, SVDAG_ERR_MALFORMED,
                        "%s chunk at offset %zu: node %d is its own ancestor (a cycle)",
                        node_chunk_name(node), node->chunk_offset, (int)node->id);
    if (++walk->visits > walk->visit_limit)
        return vox_fail(ctx, SVDAG_ERR_LIMIT_EXCEEDED,
                        "the scene graph needs more than %llu node visits (shared groups "
                        "multiply; raise max_instances)",
                        (unsigned long long)walk->visit_limit);

    svdag_result r = SVDAG_OK;
    walk->on_path[index] = 1;
    switch (node->type) {
    case VOX_NODE_TRANSFORM: {
        int hidden = node->hidden || layer_is_hidden(walk, node->layer_id);
        if (hidden && !walk->limits->include_hidden) break;
        vox_transform composed;
        vox_transform_compose(parent, &node->transform, &composed);
        r = visit_child(walk, node, node->child_id, &composed, depth);
        break;
    }
    case VOX_NODE_GROUP: {
        const int32_t *children = (const int32_t *)walk->file->child_ids.data;
        for (uint32_t i = 0; i < node->child_count && r == SVDAG_OK; i++)
            r = visit_child(walk, node, children[node->first_child + i], parent, depth);
        break;
    }
    default: r = emit_instance(walk, node, parent); break;
    }
    walk->on_path[index] = 0;
    return r;
}

static svdag_result sort_and_check_ids(vox_context *ctx, vox_file *file) {
    /* qsort must not see a NULL base, which an empty vector has. */
    vox_node *nodes = file->nodes.data;
    if (file->nodes.count > 1) qsort(nodes, file->nodes.count, sizeof(vox_node), compare_node_id);
    for (size_t i = 1; i < file->nodes.count; i++)
        if (nodes[i].id == nodes[i - 1].id) {
            const vox_node *a = &nodes[i - 1], *b = &nodes[i];
            if (a->chunk_offset > b->chunk_offset) {
                const vox_node *t = a;
                a = b;
                b = t;
            }
            return vox_fail(ctx, SVDAG_ERR_MALFORMED,
                            "%s chunk at offset %zu: node id %d is already used by the %s chunk "
                            "at offset %zu",
                            node_chunk_name(b), b->chunk_offset, (int)b->id, node_chunk_name(a),
                            a->chunk_offset);
        }
    vox_layer *layers = file->layers.data;
    if (file->layers.count > 1)
        qsort(layers, file->layers.count, sizeof(vox_layer), compare_layer_id);
    for (size_t i = 1; i < file->layers.count; i++)
        if (layers[i].id == layers[i - 1].id) {
            size_t first = layers[i - 1].chunk_offset, second = layers[i].chunk_offset;
            return vox_fail(ctx, SVDAG_ERR_MALFORMED,
                            "LAYR chunk at offset %zu: layer id %d is already used by the LAYR "
                            "chunk at offset %zu",
                            first > second ? first : second, (int)layers[i].id,
                            first > second ? second : first);
        }
    return SVDAG_OK;
}

static svdag_result place_models_at_origin(vox_context *ctx, const vox_file *file,
                                           const vox_limits *limits, vox_vec *instances) {
    if (file->models.count > limits->max_instances)
        return vox_fail(ctx, SVDAG_ERR_LIMIT_EXCEEDED,
                        "the file has %zu models, more than %llu instances (max_instances)",
                        file->models.count, (unsigned long long)limits->max_instances);
    for (size_t m = 0; m < file->models.count; m++) {
        vox_instance *inst;
        svdag_result r = vox_vec_push(ctx, instances, (void **)&inst);
        if (r != SVDAG_OK) return r;
        inst->model_index = (uint32_t)m;
        inst->centered = 0;
        vox_transform_identity(&inst->transform);
    }
    return SVDAG_OK;
}

svdag_result vox_collect_instances(vox_context *ctx, vox_file *file, const vox_limits *limits,
                                   vox_vec *instances) {
    if (file->nodes.count == 0) return place_models_at_origin(ctx, file, limits, instances);

    svdag_result r = sort_and_check_ids(ctx, file);
    if (r != SVDAG_OK) return r;

    graph_walk walk;
    memset(&walk, 0, sizeof(walk));
    walk.ctx = ctx;
    walk.file = file;
    walk.limits = limits;
    walk.nodes = file->nodes.data;
    walk.node_count = file->nodes.count;
    walk.layers = file->layers.data;
    walk.layer_count = file->layers.count;
    walk.instances = instances;
    /* A tree visits each node once and each shared nSHP once per parent,
     * so 2 visits per node suffice; sharing of groups is paid for from
     * the instance budget. */
    walk.visit_limit = 2u * (uint64_t)walk.node_count + 4u * limits->max_instances;

    const vox_node *root = find_node(&walk, 0);
    if (!root)
        return vox_fail(ctx, SVDAG_ERR_MALFORMED,
                        "scene graph: %zu nodes but no root node (node id 0)", walk.node_count);

    walk.on_path = vox_alloc(ctx, walk.node_count);
    if (!walk.on_path)
        return vox_fail(ctx, SVDAG_ERR_OUT_OF_MEMORY, "out of memory for %zu scene graph nodes",
                        walk.node_count);
    memset(walk.on_path, 0, walk.node_count);

    vox_transform identity;
    vox_transform_identity(&identity);
    r = visit(&walk, root, &identity, 0);
    vox_free(ctx, walk.on_path, walk.node_count);
    return r;
}
