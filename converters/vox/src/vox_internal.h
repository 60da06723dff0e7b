/*
 * Internal interfaces of the .vox importer. Dependency order of the sources:
 *   vox_context.c (errors, memory)  <- byte_cursor.c (bounded reads)
 *   <- chunk_parse.c, scene_nodes.c, metadata_chunks.c (file -> vox_file)
 *   <- transform.c <- scene_graph.c (vox_file -> instances)
 *   <- voxel_placement.c (instances -> scene) <- vox_load.c (public API).
 */
#ifndef SVDAG_VOX_INTERNAL_H
#define SVDAG_VOX_INTERNAL_H

#include "svdag_vox.h"

#include <stddef.h>
#include <stdint.h>

#if defined(__GNUC__)
#define VOX_PRINTF(fmt_index, first_arg) __attribute__((format(printf, fmt_index, first_arg)))
#else
#define VOX_PRINTF(fmt_index, first_arg)
#endif

/* Nesting deeper than this is refused; MagicaVoxel scenes nest a few levels,
 * and the bound keeps the recursive traversal's stack small. */
#define VOX_MAX_GRAPH_DEPTH 256u

/* ---- context: allocator and error message (vox_context.c) ---- */

typedef struct vox_context {
    svdag_allocator allocator;
    char *err;
    size_t err_size;
    const uint8_t *data; /* the whole input; offsets in messages are into it */
    size_t size;
} vox_context;

void vox_context_init(vox_context *ctx, const svdag_vox_options *opts, svdag_error *error);

/* Writes the message (if the caller gave a buffer) and returns result. */
svdag_result vox_fail(vox_context *ctx, svdag_result result, const char *fmt, ...) VOX_PRINTF(3, 4);

/* NULL on failure or on a size that overflows; size 0 yields NULL too. */
void *vox_alloc(vox_context *ctx, size_t size);
void *vox_alloc_array(vox_context *ctx, size_t count, size_t elem_size);
void vox_free(vox_context *ctx, void *ptr, size_t size);

/* Growable array of fixed-size elements. */
typedef struct vox_vec {
    void *data;
    size_t count;
    size_t capacity;
    size_t elem_size;
} vox_vec;

void vox_vec_init(vox_vec *vec, size_t elem_size);
/* Appends one zeroed element; *out_elem points at it. */
svdag_result vox_vec_push(vox_context *ctx, vox_vec *vec, void **out_elem);
void vox_vec_release(vox_context *ctx, vox_vec *vec);

/* ---- bounded reads inside one chunk (byte_cursor.c) ---- */

typedef struct vox_cursor {
    const uint8_t *data; /* whole input */
    size_t pos;          /* absolute offset of the next byte */
    size_t end;          /* absolute offset one past the chunk content */
    char chunk_id[5];    /* for messages, NUL-terminated and printable */
    size_t chunk_offset; /* absolute offset of the chunk header */
} vox_cursor;

typedef struct vox_string {
    const uint8_t *bytes; /* not NUL-terminated */
    size_t length;
} vox_string;

/* A DICT whose layout was validated; entries are looked up in place. */
typedef struct vox_dict {
    const uint8_t *first_entry;
    size_t byte_length;
    uint32_t entry_count;
} vox_dict;

uint32_t vox_load_u32le(const uint8_t *p);
size_t vox_cursor_remaining(const vox_cursor *cur);

/* Each returns SVDAG_OK, or fails with SVDAG_ERR_MALFORMED and a
 * message naming the chunk, its offset and what (a field name) was read. */
svdag_result vox_read_u32(vox_context *ctx, vox_cursor *cur, const char *what, uint32_t *out);
svdag_result vox_read_i32(vox_context *ctx, vox_cursor *cur, const char *what, int32_t *out);
svdag_result vox_read_bytes(vox_context *ctx, vox_cursor *cur, const char *what, size_t count,
                            const uint8_t **out);
svdag_result vox_read_string(vox_context *ctx, vox_cursor *cur, const char *what, vox_string *out);
svdag_result vox_read_dict(vox_context *ctx, vox_cursor *cur, const char *what, vox_dict *out);

/* Finds key (exact, case-sensitive); returns 1 and the value, or 0. When a
 * key repeats, the first entry counts. */
int vox_dict_find(const vox_dict *dict, const char *key, vox_string *out_value);

/* Copies at most out_size - 1 bytes of value into out for a message,
 * with non-printable bytes replaced by '?', and NUL-terminates. */
void vox_string_preview(const vox_string *value, char *out, size_t out_size);

/* Fails with a message prefixed by "<chunk> chunk at offset <n>: ". */
svdag_result vox_fail_chunk(vox_context *ctx, const vox_cursor *cur, svdag_result result,
                            const char *fmt, ...) VOX_PRINTF(4, 5);

/* ---- parsed file (chunk_parse.c, scene_nodes.c, metadata_chunks.c) ---- */

typedef struct vox_model {
    int32_t size[3];
    const uint8_t *entries; /* XYZI entries inside the input, 4 bytes each */
    uint32_t entry_count;
    uint32_t solid_count; /* entries whose colour index is not 0 */
} vox_model;

/* A signed axis permutation plus translation: world[i] =
 * sign[i] * local[axis[i]] + translation[i]. Rows as MagicaVoxel stores them. */
typedef struct vox_transform {
    uint8_t axis[3];
    int8_t sign[3];
    int64_t translation[3];
} vox_transform;

typedef enum vox_node_type {
    VOX_NODE_TRANSFORM = 1,
    VOX_NODE_GROUP = 2,
    VOX_NODE_SHAPE = 3
} vox_node_type;

typedef struct vox_node {
    int32_t id;
    uint8_t type;            /* vox_node_type */
    uint8_t hidden;          /* transform: "_hidden" was "1" */
    int32_t layer_id;        /* transform: -1 when none */
    vox_transform transform; /* transform: its first frame */
    int32_t child_id;        /* transform */
    size_t first_child;      /* group: index into vox_file.child_ids */
    uint32_t child_count;    /* group */
    int32_t model_id;        /* shape: its first model */
    size_t chunk_offset;
} vox_node;

typedef struct vox_layer {
    int32_t id;
    uint8_t hidden;
    size_t chunk_offset;
} vox_layer;

typedef struct vox_file {
    uint32_t version;
    vox_vec models;    /* vox_model, file order */
    vox_vec nodes;     /* vox_node, file order (sorted by id later) */
    vox_vec child_ids; /* int32_t, children of all groups */
    vox_vec layers;    /* vox_layer */
    int has_palette;
    uint8_t palette[256][4]; /* by colour index; [0] empty */
    int size_pending;        /* a SIZE chunk waits for its XYZI */
    int32_t pending_size[3];
    size_t pending_size_offset;
} vox_file;

void vox_file_init(vox_file *file);
void vox_file_release(vox_context *ctx, vox_file *file);

/* Walks the header and all chunks of ctx->data into file. */
svdag_result vox_parse_chunks(vox_context *ctx, vox_file *file);

/* nTRN, nGRP, nSHP, LAYR; cur spans the chunk content. */
svdag_result vox_parse_transform_node(vox_context *ctx, vox_file *file, vox_cursor *cur);
svdag_result vox_parse_group_node(vox_context *ctx, vox_file *file, vox_cursor *cur);
svdag_result vox_parse_shape_node(vox_context *ctx, vox_file *file, vox_cursor *cur);
svdag_result vox_parse_layer(vox_context *ctx, vox_file *file, vox_cursor *cur);

/* MATL, rOBJ, rCAM, NOTE, IMAP: checked for structure, content unused. */
svdag_result vox_check_metadata_chunk(vox_context *ctx, vox_cursor *cur);
int vox_is_metadata_chunk(const char id[4]);

/* ---- transforms (transform.c) ---- */

void vox_transform_identity(vox_transform *out);
/* out = parent applied after child. out may alias neither input. */
void vox_transform_compose(const vox_transform *parent, const vox_transform *child,
                           vox_transform *out);
/* Parses the "_r" value; returns 0 when it is not a valid rotation byte. */
int vox_parse_rotation(const vox_string *value, vox_transform *inout);
/* Parses the "_t" value "x y z"; returns 0 unless three int32 integers. */
int vox_parse_translation(const vox_string *value, vox_transform *inout);

/* ---- scene graph (scene_graph.c) ---- */

typedef struct vox_instance {
    uint32_t model_index;
    int centered;            /* 0: no scene graph, the model is not pivoted */
    vox_transform transform; /* composed, model space to world space */
} vox_instance;

typedef struct vox_limits {
    uint64_t max_voxels;
    uint64_t max_instances;
    int include_hidden;
} vox_limits;

/* Fills instances (vox_instance) in emission order. Sorts file->nodes and
 * file->layers by id. */
svdag_result vox_collect_instances(vox_context *ctx, vox_file *file, const vox_limits *limits,
                                   vox_vec *instances);

/* ---- voxel placement (voxel_placement.c) ---- */

/* World position of model voxel v under an instance (the pivot rule). */
void vox_place_voxel(const vox_instance *inst, const vox_model *model, const uint8_t v[3],
                     int64_t out_world[3]);

svdag_result vox_build_scene(vox_context *ctx, const vox_file *file, const vox_vec *instances,
                             const vox_limits *limits, svdag_vox_scene **out_scene);

#endif /* SVDAG_VOX_INTERNAL_H */
