/*
 * svdag_decode.h - one decoder for .svdag files that compiles as C11 and as
 * GLSL (#version 450 with GL_EXT_shader_explicit_arithmetic_types_int64 and
 * GL_EXT_buffer_reference), so the CPU reference and the GPU shaders share
 * one definition of traversal (root to leaf), attribute indexing (per-node
 * and per-pointer counters, overflow tables, LOD pre-order) and attribute
 * decoding (raw streams and the colour codecs). PNanoVDB is the model: the
 * file is a flat byte array read only through a buffer accessor.
 *
 * What it reads: an **image** of a file (spec/svdag-format.md): the file's
 * own bytes when every section it uses is stored with codec 0, otherwise the
 * same header and directory with each compressed section decoded and its
 * directory entry pointing at the decoded bytes (codec 0, both lengths the
 * decoded length; gpu/svdag_gpu_image.c builds it). The image is trusted:
 * it was validated by libsvdag before it was handed over (the GPU runner
 * does that), so this header checks only what keeps its own reads inside
 * the sections it was given (pointers, indices against element counts
 * [ATTR-001]), not the rules a validator checks.
 *
 * The accessor. Every read is svdag_read_u32(buf, offset): the u32 at byte
 * `offset` (a multiple of 4) from the start of the image. Bytes are read
 * through the word that holds them, so the image must be readable (zero
 * padded) up to the next multiple of 4 after its last byte; the images of
 * svdag_gpu_image.h end on a multiple of 64. The defaults:
 *   C:    svdag_buf is `const unsigned char *` (the image in memory).
 *   GLSL: svdag_buf is a uint64_t buffer device address of the image, read
 *         through a buffer_reference block, so sections of any size work
 *         (a storage-buffer binding is limited to maxStorageBufferRange,
 *         128 MiB on lavapipe; a device address is not).
 * Define SVDAG_CUSTOM_ACCESSOR, a type svdag_buf and a function
 * svdag_read_u32(svdag_buf, svdag_u64) before including this file to read
 * from elsewhere (an array of storage buffers, shared memory, a mapped
 * file). shaders/README.md shows what a GLSL shader must declare.
 *
 * Offsets of the on-disk records are the SVDAG_DEC_* constants below;
 * tests/gpu/test_decode_layout.c checks each against libsvdag/src/format.h.
 *
 * Language notes for editors of this file (both compilers must accept every
 * line): conditions are explicit comparisons (GLSL has no int-to-bool),
 * casts and literals go through SVDAG_U32() and friends (GLSL cannot paste
 * a suffix onto a number), no identifiers that GLSL reserves (out, length,
 * sample, ...), structs through SVDAG_STRUCT, out-parameters through
 * SVDAG_INOUT / SVDAG_DEREF / SVDAG_REF, no recursion, no pointers.
 */
#ifndef SVDAG_DECODE_H
#define SVDAG_DECODE_H

#if defined(GL_core_profile) || defined(GL_ES) || defined(VULKAN) || defined(GL_SPIRV)
#define SVDAG_GLSL 1
#endif

/* ------------------------------------------------------------------ */
/* Language layer                                                       */
/* ------------------------------------------------------------------ */
#ifdef SVDAG_GLSL
#define svdag_u32 uint
#define svdag_i32 int
#define svdag_u64 uint64_t
#define svdag_f32 float
#define SVDAG_U32(x) uint(x)
#define SVDAG_I32(x) int(x)
#define SVDAG_U64(x) uint64_t(x)
#define SVDAG_F32(x) float(x)
#define SVDAG_FN
#define SVDAG_STRUCT(name) struct name
#define SVDAG_IN(type) in type
#define SVDAG_INOUT(type) inout type
#define SVDAG_INOUT_ARRAY(type, name, n) inout type name[n]
#define SVDAG_DEREF(x) (x)
#define SVDAG_REF(x) (x)
SVDAG_FN svdag_u32 svdag_dec_popcount32(svdag_u32 v) { return SVDAG_U32(bitCount(v)); }
SVDAG_FN svdag_u32 svdag_dec_msb32(svdag_u32 v) { return SVDAG_U32(findMSB(v)); }
#define svdag_floorf floor
#define svdag_minf min
#define svdag_maxf max
#define svdag_absf abs
#define svdag_sqrtf sqrt
#define svdag_powf pow
#else
#include <math.h>
#include <stdint.h>
typedef uint32_t svdag_u32;
typedef int32_t svdag_i32;
typedef uint64_t svdag_u64;
typedef float svdag_f32;
#define SVDAG_U32(x) ((svdag_u32)(x))
#define SVDAG_I32(x) ((svdag_i32)(x))
#define SVDAG_U64(x) ((svdag_u64)(x))
#define SVDAG_F32(x) ((svdag_f32)(x))
#define SVDAG_FN static inline
#define SVDAG_STRUCT(name)                                                                         \
    typedef struct name name;                                                                      \
    struct name
#define SVDAG_IN(type) const type *
#define SVDAG_INOUT(type) type *
#define SVDAG_INOUT_ARRAY(type, name, n) type *name
#define SVDAG_DEREF(x) (*(x))
#define SVDAG_REF(x) (&(x))
SVDAG_FN svdag_u32 svdag_dec_popcount32(svdag_u32 v) { return SVDAG_U32(__builtin_popcount(v)); }
/* v != 0 */
SVDAG_FN svdag_u32 svdag_dec_msb32(svdag_u32 v) { return 31u - SVDAG_U32(__builtin_clz(v)); }
#define svdag_floorf floorf
#define svdag_minf fminf
#define svdag_maxf fmaxf
#define svdag_absf fabsf
#define svdag_sqrtf sqrtf
#define svdag_powf powf
#endif

/* ------------------------------------------------------------------ */
/* The accessor                                                         */
/* ------------------------------------------------------------------ */
#ifndef SVDAG_CUSTOM_ACCESSOR
#ifdef SVDAG_GLSL
layout(buffer_reference, std430, buffer_reference_align = 4) readonly buffer svdag_word_ref {
    uint value;
};
#define svdag_buf uint64_t
SVDAG_FN svdag_u32 svdag_read_u32(svdag_buf buf, svdag_u64 offset) {
    return svdag_word_ref(buf + offset).value;
}
#else
typedef const unsigned char *svdag_buf;
SVDAG_FN svdag_u32 svdag_read_u32(svdag_buf buf, svdag_u64 offset) {
    const unsigned char *p = buf + offset;
    return SVDAG_U32(p[0]) | SVDAG_U32(p[1]) << 8 | SVDAG_U32(p[2]) << 16 | SVDAG_U32(p[3]) << 24;
}
#endif
#endif

/* u64 at a multiple of 8 (every u64 of the format is 8-aligned in its section). */
SVDAG_FN svdag_u64 svdag_read_u64(svdag_buf buf, svdag_u64 offset) {
    return SVDAG_U64(svdag_read_u32(buf, offset)) | SVDAG_U64(svdag_read_u32(buf, offset + 4u))
                                                        << 32u;
}
/* A byte anywhere. */
SVDAG_FN svdag_u32 svdag_read_u8(svdag_buf buf, svdag_u64 offset) {
    svdag_u32 w = svdag_read_u32(buf, offset & ~SVDAG_U64(3u));
    return (w >> (8u * SVDAG_U32(offset & SVDAG_U64(3u)))) & 0xFFu;
}
/* A u16 at an even offset (never straddles a word). */
SVDAG_FN svdag_u32 svdag_read_u16(svdag_buf buf, svdag_u64 offset) {
    svdag_u32 w = svdag_read_u32(buf, offset & ~SVDAG_U64(3u));
    return (w >> (8u * SVDAG_U32(offset & SVDAG_U64(2u)))) & 0xFFFFu;
}

/* ------------------------------------------------------------------ */
/* On-disk layout (spec sections 3-9). Checked against format.h.        */
/* ------------------------------------------------------------------ */
#define SVDAG_DEC_IDENTIFIER_WORD0 0x44565389u /* bytes 89 53 56 44 */
#define SVDAG_DEC_HDR_VERSION_MAJOR 10
#define SVDAG_DEC_HDR_SECTION_COUNT 32
#define SVDAG_DEC_HDR_DIRECTORY_OFFSET 24
#define SVDAG_DEC_DIR_ENTRY_SIZE 48
#define SVDAG_DEC_DIR_TYPE 0
#define SVDAG_DEC_DIR_OFFSET 8
#define SVDAG_DEC_DIR_DECODED_LENGTH 24
#define SVDAG_DEC_DIR_CODEC 32
#define SVDAG_DEC_DIR_PARAM 36
#define SVDAG_DEC_SECTION_GEOMETRY_INFO 0x0010u
#define SVDAG_DEC_SECTION_GEOMETRY_LEVEL 0x0011u
#define SVDAG_DEC_SECTION_PART_TABLE 0x0012u
#define SVDAG_DEC_SECTION_ATTRIBUTE_RAW 0x0020u
#define SVDAG_DEC_SECTION_COLOR_LEGACY_IB 0x0030u
#define SVDAG_DEC_SECTION_COLOR_FIXED_IA 0x0031u
#define SVDAG_DEC_SECTION_COLOR_NATIVE 0x0032u
#define SVDAG_DEC_GI_DEPTH 0
#define SVDAG_DEC_GI_LEVEL_COUNT 4
#define SVDAG_DEC_GI_COUNTER_MODE 8
#define SVDAG_DEC_GI_ATTRIBUTE_MODE 12
#define SVDAG_DEC_GI_PART_COUNT 44
#define SVDAG_DEC_LEVEL_HEADER_SIZE 16
#define SVDAG_DEC_OVERFLOW_ENTRY_SIZE 16
#define SVDAG_DEC_NODE_COUNTER_ESCAPE 0xFFFFFFu
#define SVDAG_DEC_POINTER_COUNTER_ESCAPE 0xFFFFFFFFu
#define SVDAG_DEC_PART_TABLE_HEADER_SIZE 8
#define SVDAG_DEC_PART_ENTRY_SIZE 40
#define SVDAG_DEC_PART_ROOT_LEVEL 0
#define SVDAG_DEC_PART_ROOT 4
#define SVDAG_DEC_PART_VOXEL_COUNT 8
#define SVDAG_DEC_PART_ATTRIBUTE_BASE 16
#define SVDAG_DEC_PART_ATTRIBUTE_COUNT 24
#define SVDAG_DEC_PART_EMPTY_ROOT 0xFFFFFFFFu
#define SVDAG_DEC_RAW_CHANNEL_COUNT 0
#define SVDAG_DEC_RAW_CHANNEL_TYPE 4
#define SVDAG_DEC_RAW_SEMANTIC 8
#define SVDAG_DEC_RAW_ELEMENT_COUNT 16
#define SVDAG_DEC_RAW_HEADER_SIZE 32
#define SVDAG_DEC_SECTION_CHUNK_INDEX 0x0038u
#define SVDAG_DEC_CSTR_HEADER_SIZE 32
#define SVDAG_DEC_CSTR_CHANNEL_COUNT 0
#define SVDAG_DEC_CSTR_CHUNK_COUNT 12
#define SVDAG_DEC_CSTR_ELEMENT_COUNT 16
#define SVDAG_DEC_CHUNK_INDEX_HEADER_SIZE 16
#define SVDAG_DEC_CHUNK_ENTRY_SIZE 56
#define SVDAG_DEC_CHUNK_FIRST_ELEMENT 0
#define SVDAG_DEC_CHUNK_ELEMENT_COUNT 8
#define SVDAG_DEC_CHUNK_OFFSET 16
#define SVDAG_DEC_CHUNK_CODEC 40
#define SVDAG_DEC_LEGACY_PAYLOAD_HEADER_SIZE 24
#define SVDAG_DEC_LEGACY_MACRO_ENTRY_SIZE 16
#define SVDAG_DEC_LEGACY_MACRO_SIZE 16384u
#define SVDAG_DEC_LEGACY_BPW0_SENTINEL 0xFFFFu
#define SVDAG_DEC_FIXED_PAYLOAD_HEADER_SIZE 16
#define SVDAG_DEC_NATIVE_PAYLOAD_HEADER_SIZE 32
#define SVDAG_DEC_NATIVE_PAGE_ENTRY_SIZE 16
#define SVDAG_DEC_MAX_DEPTH 21
/* Level sections: depth - 1 of them, so at most 20. */
#define SVDAG_DEC_MAX_LEVELS 20

#define SVDAG_DEC_COUNTERS_PER_NODE 0u
#define SVDAG_DEC_COUNTERS_PER_POINTER 1u
#define SVDAG_DEC_COUNTERS_NONE 2u
#define SVDAG_DEC_ATTRIBUTES_LEAF 0u
#define SVDAG_DEC_ATTRIBUTES_LOD 1u

/* svdag_dag.status */
#define SVDAG_DEC_OK 0u
#define SVDAG_DEC_NOT_SVDAG 1u   /* identifier or major version differs */
#define SVDAG_DEC_COMPRESSED 2u  /* a needed section is not codec 0: decode it first */
#define SVDAG_DEC_MISSING 3u     /* geometry-info or part-table absent */
#define SVDAG_DEC_UNSUPPORTED 4u /* depth outside 2..21 */

/* ------------------------------------------------------------------ */
/* The directory, resolved once                                          */
/* ------------------------------------------------------------------ */
/* What a decoder needs from the directory: resolve it once (per work group
 * on a GPU, see shaders/README.md) and pass it to every query. */
SVDAG_STRUCT(svdag_dag) {
    svdag_u32 status;
    svdag_u32 depth;
    svdag_u32 level_count;
    /* Levels 0..levels_available-1 are present (all of them for a complete
     * image; fewer for an image of a streamed prefix, whose later level
     * sections are absent). */
    svdag_u32 levels_available;
    svdag_u32 counter_mode;
    svdag_u32 attribute_mode;
    svdag_u32 part_count;
    svdag_u32 section_count;
    svdag_u64 directory;                           /* offset of the directory */
    svdag_u64 parts;                               /* offset of part entry 0 */
    svdag_u64 level_payload[SVDAG_DEC_MAX_LEVELS]; /* offset of word / leaf 0 */
    svdag_u64 level_items[SVDAG_DEC_MAX_LEVELS];
    svdag_u64 level_overflow[SVDAG_DEC_MAX_LEVELS]; /* offset of overflow entry 0 */
    svdag_u64 level_overflow_count[SVDAG_DEC_MAX_LEVELS];
};

/* Every read of a svdag_dag goes through SVDAG_DAG(dag). A GLSL shader that
 * defines SVDAG_DAG_ADDRESS (an expression giving the device address of a
 * svdag_dag, e.g. a push constant) before including this file makes every
 * decoder function read the directory summary there, and the functions'
 * dag parameter becomes a placeholder uint (pass 0u): the host
 * resolves it once with the C build of svdag_dag_load, whose struct layout
 * is the std430 layout (u32 and u64 members, each naturally aligned), and
 * no invocation copies the level table into private memory or waits at a
 * barrier for a work group to share it (lavapipe runs barriers as
 * coroutines: a dispatch with one took ten times as long).
 * shaders/README.md shows both ways. */
#if defined(SVDAG_GLSL) && defined(SVDAG_DAG_ADDRESS)
layout(buffer_reference, std430, buffer_reference_align = 8) readonly buffer svdag_dag_ref {
    svdag_dag value;
};
#define SVDAG_DAG(dag) (svdag_dag_ref(SVDAG_DAG_ADDRESS).value)
/* The dag parameter then carries nothing: pass 0u. */
#define SVDAG_DAG_IN uint
#else
#define SVDAG_DAG(dag) SVDAG_DEREF(dag)
#define SVDAG_DAG_IN SVDAG_IN(svdag_dag)
#endif

SVDAG_FN svdag_u64 svdag_dir_entry(SVDAG_DAG_IN dag, svdag_u32 i) {
    return SVDAG_DAG(dag).directory + SVDAG_U64(i) * SVDAG_U64(SVDAG_DEC_DIR_ENTRY_SIZE);
}

SVDAG_FN svdag_dag svdag_dag_load(svdag_buf buf) {
    svdag_dag dag;
    dag.status = SVDAG_DEC_OK;
    dag.depth = 0u;
    dag.level_count = 0u;
    dag.levels_available = 0u;
    dag.counter_mode = SVDAG_DEC_COUNTERS_NONE;
    dag.attribute_mode = SVDAG_DEC_ATTRIBUTES_LEAF;
    dag.part_count = 0u;
    dag.section_count = 0u;
    dag.directory = 0u;
    dag.parts = 0u;
    for (svdag_u32 l = 0u; l < SVDAG_DEC_MAX_LEVELS; l++) {
        dag.level_payload[l] = 0u;
        dag.level_items[l] = 0u;
        dag.level_overflow[l] = 0u;
        dag.level_overflow_count[l] = 0u;
    }
    if (svdag_read_u32(buf, 0u) != SVDAG_DEC_IDENTIFIER_WORD0 ||
        (svdag_read_u32(buf, 8u) >> 16) != 1u) {
        dag.status = SVDAG_DEC_NOT_SVDAG;
        return dag;
    }
    dag.section_count = svdag_read_u32(buf, SVDAG_DEC_HDR_SECTION_COUNT);
    dag.directory = svdag_read_u64(buf, SVDAG_DEC_HDR_DIRECTORY_OFFSET);
    svdag_u32 have_info = 0u, have_parts = 0u;
    svdag_u32 level_seen = 0u; /* bit L: level section L present */
    for (svdag_u32 i = 0u; i < dag.section_count; i++) {
        svdag_u64 e = dag.directory + SVDAG_U64(i) * SVDAG_U64(SVDAG_DEC_DIR_ENTRY_SIZE);
        svdag_u32 type = svdag_read_u32(buf, e + SVDAG_DEC_DIR_TYPE);
        if (type != SVDAG_DEC_SECTION_GEOMETRY_INFO && type != SVDAG_DEC_SECTION_PART_TABLE &&
            type != SVDAG_DEC_SECTION_GEOMETRY_LEVEL)
            continue;
        svdag_u64 at = svdag_read_u64(buf, e + SVDAG_DEC_DIR_OFFSET);
        if (svdag_read_u32(buf, e + SVDAG_DEC_DIR_CODEC) != 0u) {
            dag.status = SVDAG_DEC_COMPRESSED;
            return dag;
        }
        if (type == SVDAG_DEC_SECTION_GEOMETRY_INFO) {
            have_info = 1u;
            dag.depth = svdag_read_u32(buf, at + SVDAG_DEC_GI_DEPTH);
            dag.level_count = svdag_read_u32(buf, at + SVDAG_DEC_GI_LEVEL_COUNT);
            dag.counter_mode = svdag_read_u32(buf, at + SVDAG_DEC_GI_COUNTER_MODE);
            dag.attribute_mode = svdag_read_u32(buf, at + SVDAG_DEC_GI_ATTRIBUTE_MODE);
            dag.part_count = svdag_read_u32(buf, at + SVDAG_DEC_GI_PART_COUNT);
        } else if (type == SVDAG_DEC_SECTION_PART_TABLE) {
            have_parts = 1u;
            dag.parts = at + SVDAG_DEC_PART_TABLE_HEADER_SIZE;
        } else {
            svdag_u32 l = svdag_read_u32(buf, e + SVDAG_DEC_DIR_PARAM);
            if (l >= SVDAG_DEC_MAX_LEVELS) continue;
            svdag_u64 items = svdag_read_u64(buf, at);
            dag.level_items[l] = items;
            dag.level_overflow_count[l] = svdag_read_u64(buf, at + 8u);
            dag.level_payload[l] = at + SVDAG_DEC_LEVEL_HEADER_SIZE;
            level_seen |= 1u << l;
        }
    }
    if (have_info == 0u || have_parts == 0u) {
        dag.status = SVDAG_DEC_MISSING;
        return dag;
    }
    if (dag.depth < 2u || dag.depth > SVDAG_DEC_MAX_DEPTH || dag.level_count != dag.depth - 1u) {
        dag.status = SVDAG_DEC_UNSUPPORTED;
        return dag;
    }
    /* The overflow tables follow the payload; node-level payloads are padded
     * to 8 bytes, leaf-level payloads are 8 bytes per leaf (spec 7). */
    for (svdag_u32 l = 0u; l < dag.level_count; l++) {
        svdag_u64 items = dag.level_items[l];
        svdag_u64 payload =
            l + 1u == dag.level_count ? items * 8u : (items * 4u + 7u) & ~SVDAG_U64(7u);
        dag.level_overflow[l] = dag.level_payload[l] + payload;
    }
    while (dag.levels_available < dag.level_count &&
           ((level_seen >> dag.levels_available) & 1u) != 0u)
        dag.levels_available++;
    return dag;
}

/* ------------------------------------------------------------------ */
/* Parts                                                                 */
/* ------------------------------------------------------------------ */
SVDAG_STRUCT(svdag_part) {
    svdag_u32 root_level;
    svdag_u32 root;  /* SVDAG_DEC_PART_EMPTY_ROOT: empty part */
    svdag_u32 depth; /* the part's grid is 2^depth per axis */
    svdag_u32 valid; /* 0: no such part */
    svdag_u64 voxel_count;
    svdag_u64 attribute_base;
    svdag_u64 attribute_count;
};

SVDAG_FN svdag_part svdag_part_load(svdag_buf buf, SVDAG_DAG_IN dag, svdag_u32 p) {
    svdag_part part;
    part.valid = p < SVDAG_DAG(dag).part_count ? 1u : 0u;
    svdag_u64 e = SVDAG_DAG(dag).parts + SVDAG_U64(p) * SVDAG_U64(SVDAG_DEC_PART_ENTRY_SIZE);
    if (part.valid == 0u) e = SVDAG_DAG(dag).parts;
    part.root_level = svdag_read_u32(buf, e + SVDAG_DEC_PART_ROOT_LEVEL);
    part.root = svdag_read_u32(buf, e + SVDAG_DEC_PART_ROOT);
    part.voxel_count = svdag_read_u64(buf, e + SVDAG_DEC_PART_VOXEL_COUNT);
    part.attribute_base = svdag_read_u64(buf, e + SVDAG_DEC_PART_ATTRIBUTE_BASE);
    part.attribute_count = svdag_read_u64(buf, e + SVDAG_DEC_PART_ATTRIBUTE_COUNT);
    part.depth = SVDAG_DAG(dag).depth - part.root_level;
    if (part.root_level + 2u > SVDAG_DAG(dag).depth) part.valid = 0u;
    return part;
}

/* ------------------------------------------------------------------ */
/* Level reads and counters (spec 7.3)                                   */
/* ------------------------------------------------------------------ */
SVDAG_FN svdag_u32 svdag_level_word(svdag_buf buf, SVDAG_DAG_IN dag, svdag_u32 l, svdag_u64 w) {
    return svdag_read_u32(buf, SVDAG_DAG(dag).level_payload[l] + w * 4u);
}

/* The leaf mask as its low and high 32 bits (cells 0-3 and 4-7). */
SVDAG_STRUCT(svdag_leaf) {
    svdag_u32 lo;
    svdag_u32 hi;
};

SVDAG_FN svdag_leaf svdag_leaf_load(svdag_buf buf, SVDAG_DAG_IN dag, svdag_u64 leaf) {
    svdag_u32 l = SVDAG_DAG(dag).level_count - 1u;
    svdag_u64 at = SVDAG_DAG(dag).level_payload[l] + leaf * 8u;
    svdag_leaf m;
    m.lo = svdag_read_u32(buf, at);
    m.hi = svdag_read_u32(buf, at + 4u);
    return m;
}

SVDAG_FN svdag_u32 svdag_leaf_cell(svdag_leaf m, svdag_u32 cell) {
    svdag_u32 word = cell < 4u ? m.lo : m.hi;
    return (word >> (8u * (cell & 3u))) & 0xFFu;
}

/* Bit c set when cell c of the brick is non-empty. */
SVDAG_FN svdag_u32 svdag_leaf_cells(svdag_leaf m) {
    svdag_u32 cells = 0u;
    for (svdag_u32 c = 0u; c < 8u; c++)
        if (svdag_leaf_cell(m, c) != 0u) cells |= 1u << c;
    return cells;
}

/* Set bits of the mask below bit b (0..63). */
SVDAG_FN svdag_u32 svdag_leaf_rank(svdag_leaf m, svdag_u32 b) {
    if (b < 32u) return b == 0u ? 0u : svdag_dec_popcount32(m.lo & ((1u << b) - 1u));
    svdag_u32 hb = b - 32u;
    return svdag_dec_popcount32(m.lo) +
           (hb == 0u ? 0u : svdag_dec_popcount32(m.hi & ((1u << hb) - 1u)));
}

/* Attributes of a brick's subtree: its voxels, plus (LOD) itself and its
 * non-empty cells. */
SVDAG_FN svdag_u64 svdag_leaf_count(SVDAG_DAG_IN dag, svdag_leaf m) {
    svdag_u32 voxels = svdag_dec_popcount32(m.lo) + svdag_dec_popcount32(m.hi);
    if (SVDAG_DAG(dag).attribute_mode == SVDAG_DEC_ATTRIBUTES_LOD)
        return SVDAG_U64(1u + svdag_dec_popcount32(svdag_leaf_cells(m)) + voxels);
    return SVDAG_U64(voxels);
}

/* The value an escaped counter word at word offset w of level l stands for
 * (binary search of the sorted overflow table, [CNT-001]). */
SVDAG_FN svdag_u64 svdag_overflow_value(svdag_buf buf, SVDAG_DAG_IN dag, svdag_u32 l, svdag_u64 w) {
    svdag_u64 lo = 0u, hi = SVDAG_DAG(dag).level_overflow_count[l];
    svdag_u64 table = SVDAG_DAG(dag).level_overflow[l];
    while (lo < hi) {
        svdag_u64 mid = lo + (hi - lo) / 2u;
        svdag_u64 e = table + mid * SVDAG_U64(SVDAG_DEC_OVERFLOW_ENTRY_SIZE);
        svdag_u64 key = svdag_read_u64(buf, e);
        if (key == w) return svdag_read_u64(buf, e + 8u);
        if (key < w)
            lo = mid + 1u;
        else
            hi = mid;
    }
    return 0u;
}

/* Per-node mode: the count of the node at word w of node level l, or of
 * leaf w when l is the leaf level. */
SVDAG_FN svdag_u64 svdag_dec_subtree_count(svdag_buf buf, SVDAG_DAG_IN dag, svdag_u32 l,
                                           svdag_u64 w) {
    if (l + 1u == SVDAG_DAG(dag).level_count)
        return svdag_leaf_count(dag, svdag_leaf_load(buf, dag, w));
    svdag_u32 c = svdag_level_word(buf, dag, l, w) >> 8;
    if (c == SVDAG_DEC_NODE_COUNTER_ESCAPE) return svdag_overflow_value(buf, dag, l, w);
    return SVDAG_U64(c);
}

/* Per-pointer mode: the prefix word at word w of node level l. */
SVDAG_FN svdag_u64 svdag_prefix_word(svdag_buf buf, SVDAG_DAG_IN dag, svdag_u32 l, svdag_u64 w) {
    svdag_u32 v = svdag_level_word(buf, dag, l, w);
    if (v == SVDAG_DEC_POINTER_COUNTER_ESCAPE) return svdag_overflow_value(buf, dag, l, w);
    return SVDAG_U64(v);
}

/* ------------------------------------------------------------------ */
/* Traversal and attribute index (spec 7.4)                              */
/* ------------------------------------------------------------------ */
SVDAG_STRUCT(svdag_node) {
    /* 1 when a node at the target level contains the voxel. */
    svdag_u32 found;
    /* found: the target level. Not found: the part level of the largest
     * empty cube containing the voxel (0 for an empty part), so that a ray
     * can skip the cube of 2^(part depth - level) voxels. Also 0 with
     * not_available set. */
    svdag_u32 level;
    /* The level section holding the node (the leaf level for bricks, cells
     * and voxels) and its word offset there (leaf index on the leaf level). */
    svdag_u32 file_level;
    svdag_u32 child_mask;
    svdag_u64 offset;
    /* With counters: LOD mode the node's own index and the attributes of its
     * subtree counting itself; leaf mode the index of the first voxel of the
     * subtree and its voxel count (svdag_node_ref in svdag.h). */
    svdag_u64 index;
    svdag_u64 count;
    /* 1 when the descent needed a level the image does not hold (a prefix). */
    svdag_u32 not_available;
};

/* The node at part level `target` (0 = root, part depth = the voxel)
 * containing voxel (x, y, z) of the part. with_index != 0 computes index and
 * count (needs counters). Coordinates outside the part's grid find nothing. */
SVDAG_FN svdag_node svdag_node_at(svdag_buf buf, SVDAG_DAG_IN dag, SVDAG_IN(svdag_part) part,
                                  svdag_u32 x, svdag_u32 y, svdag_u32 z, svdag_u32 target,
                                  svdag_u32 with_index) {
    svdag_node r;
    r.found = 0u;
    r.level = 0u;
    r.file_level = 0u;
    r.child_mask = 0u;
    r.offset = 0u;
    r.index = 0u;
    r.count = 0u;
    r.not_available = 0u;
    svdag_u32 R = SVDAG_DEREF(part).root_level;
    svdag_u32 pd = SVDAG_DEREF(part).depth;
    if (SVDAG_DEREF(part).valid == 0u || SVDAG_DEREF(part).root == SVDAG_DEC_PART_EMPTY_ROOT ||
        target > pd)
        return r;
    if ((x >> pd) != 0u || (y >> pd) != 0u || (z >> pd) != 0u) return r;
    svdag_u32 leaf_level = SVDAG_DAG(dag).level_count - 1u;
    svdag_u32 lod = SVDAG_DAG(dag).attribute_mode == SVDAG_DEC_ATTRIBUTES_LOD ? 1u : 0u;
    svdag_u32 per_pointer = SVDAG_DAG(dag).counter_mode == SVDAG_DEC_COUNTERS_PER_POINTER ? 1u : 0u;
    svdag_u32 depth = SVDAG_DAG(dag).depth;
    svdag_u64 node = SVDAG_U64(SVDAG_DEREF(part).root);
    svdag_u64 index = SVDAG_DEREF(part).attribute_base;
    svdag_u64 count = SVDAG_DEREF(part).attribute_count;
    svdag_u32 l = R;
    for (; l < leaf_level; l++) {
        if (l >= SVDAG_DAG(dag).levels_available) {
            r.not_available = 1u;
            return r;
        }
        svdag_u32 h = svdag_level_word(buf, dag, l, node);
        svdag_u32 mask = h & 0xFFu;
        if (l - R == target) {
            r.found = 1u;
            r.level = target;
            r.file_level = l;
            r.offset = node;
            r.child_mask = mask;
            r.index = index;
            r.count = count;
            return r;
        }
        svdag_u32 shift = depth - 1u - l;
        svdag_u32 c = ((x >> shift) & 1u) | ((y >> shift) & 1u) << 1 | ((z >> shift) & 1u) << 2;
        if (((mask >> c) & 1u) == 0u) {
            r.level = l - R + 1u;
            return r;
        }
        svdag_u32 rank = svdag_dec_popcount32(mask & ((1u << c) - 1u));
        svdag_u64 child = SVDAG_U64(svdag_level_word(buf, dag, l, node + 1u + rank));
        /* A pointer that leaves the next level would read outside it. */
        if (child >= SVDAG_DAG(dag).level_items[l + 1u]) return r;
        if (with_index != 0u) {
            svdag_u64 before = 0u;
            svdag_u64 child_count = 0u;
            if (per_pointer != 0u) {
                svdag_u32 n = svdag_dec_popcount32(mask);
                before = svdag_prefix_word(buf, dag, l, node + 1u + n + rank);
                svdag_u64 after = rank + 1u < n
                                      ? svdag_prefix_word(buf, dag, l, node + 2u + n + rank)
                                      : count - SVDAG_U64(lod);
                child_count = after - before;
            } else {
                if (l + 1u >= SVDAG_DAG(dag).levels_available) {
                    r.not_available = 1u;
                    return r;
                }
                for (svdag_u32 j = 0u; j < rank; j++)
                    before += svdag_dec_subtree_count(
                        buf, dag, l + 1u, SVDAG_U64(svdag_level_word(buf, dag, l, node + 1u + j)));
                child_count = svdag_dec_subtree_count(buf, dag, l + 1u, child);
            }
            index += before + SVDAG_U64(lod);
            count = child_count;
        }
        node = child;
    }
    if (leaf_level >= SVDAG_DAG(dag).levels_available) {
        r.not_available = 1u;
        return r;
    }
    /* The brick: part levels leaf_level - R (brick), +1 (cell), +2 (voxel). */
    svdag_leaf m = svdag_leaf_load(buf, dag, node);
    svdag_u32 brick_level = leaf_level - R;
    svdag_u32 cells = svdag_leaf_cells(m);
    r.file_level = leaf_level;
    r.offset = node;
    if (target == brick_level) {
        r.found = 1u;
        r.level = target;
        r.child_mask = cells;
        r.index = index;
        r.count = svdag_leaf_count(dag, m);
        return r;
    }
    svdag_u32 lx = x & 3u, ly = y & 3u, lz = z & 3u;
    svdag_u32 b = (lx & 1u) | (ly & 1u) << 1 | (lz & 1u) << 2 | (lx >> 1) << 3 | (ly >> 1) << 4 |
                  (lz >> 1) << 5;
    svdag_u32 cell = b >> 3;
    svdag_u32 cell_bits = svdag_leaf_cell(m, cell);
    if (cell_bits == 0u) {
        r.level = brick_level + 1u;
        return r;
    }
    svdag_u64 below_cell = SVDAG_U64(svdag_leaf_rank(m, 8u * cell));
    svdag_u64 cell_index = index + below_cell;
    if (lod != 0u) cell_index += 1u + SVDAG_U64(svdag_dec_popcount32(cells & ((1u << cell) - 1u)));
    if (target == brick_level + 1u) {
        r.found = 1u;
        r.level = target;
        r.child_mask = cell_bits;
        r.index = cell_index;
        r.count = SVDAG_U64(svdag_dec_popcount32(cell_bits) + lod);
        return r;
    }
    svdag_u32 v = b & 7u;
    if (((cell_bits >> v) & 1u) == 0u) {
        r.level = brick_level + 2u;
        return r;
    }
    r.found = 1u;
    r.level = target;
    r.child_mask = 1u;
    r.index =
        cell_index + SVDAG_U64(lod) + SVDAG_U64(svdag_dec_popcount32(cell_bits & ((1u << v) - 1u)));
    r.count = 1u;
    return r;
}

/* ------------------------------------------------------------------ */
/* Attribute streams                                                     */
/* ------------------------------------------------------------------ */
#define SVDAG_DEC_STREAM_NONE 0u
#define SVDAG_DEC_STREAM_RAW 1u
#define SVDAG_DEC_STREAM_LEGACY_IB 2u
#define SVDAG_DEC_STREAM_FIXED_IA 3u
#define SVDAG_DEC_STREAM_NATIVE 4u
#define SVDAG_DEC_STREAM_COMPRESSED 5u /* present but codec != 0 in the image */

SVDAG_STRUCT(svdag_stream) {
    svdag_u32 kind; /* SVDAG_DEC_STREAM_* */
    svdag_u32 channel_count;
    svdag_u32 channel_type; /* raw: 0 u8, 1 u16, 2 f32; coded: 0 */
    svdag_u32 element_size; /* raw: bytes per element */
    svdag_u64 offset;       /* the section's first byte */
    svdag_u64 size;         /* its decoded length */
    svdag_u64 element_count;
    /* Coded streams (spec 9.2, 9.3): chunk_count 0 is one payload at
     * offset + 32; otherwise the entries of the chunk index section start
     * at chunks. */
    svdag_u64 chunk_count;
    svdag_u64 chunks;
};

/* Section type of a stream kind, 0 for none. */
SVDAG_FN svdag_u32 svdag_stream_section_type(svdag_u32 kind) {
    if (kind == SVDAG_DEC_STREAM_RAW) return SVDAG_DEC_SECTION_ATTRIBUTE_RAW;
    if (kind == SVDAG_DEC_STREAM_LEGACY_IB) return SVDAG_DEC_SECTION_COLOR_LEGACY_IB;
    if (kind == SVDAG_DEC_STREAM_FIXED_IA) return SVDAG_DEC_SECTION_COLOR_FIXED_IA;
    if (kind == SVDAG_DEC_STREAM_NATIVE) return SVDAG_DEC_SECTION_COLOR_NATIVE;
    return 0u;
}

/* The channels of one element (at most 16, [RAW-001]). Integer channels
 * and 8-bit colours as their values, f32 channels as their bit patterns. */
#define SVDAG_DEC_MAX_CHANNELS 16
SVDAG_STRUCT(svdag_value) {
    svdag_u32 ok; /* 0: index not below the element count */
    svdag_u32 channel_count;
    svdag_u32 c[SVDAG_DEC_MAX_CHANNELS];
};

SVDAG_FN svdag_value svdag_value_none(void) {
    svdag_value v;
    v.ok = 0u;
    v.channel_count = 0u;
    for (svdag_u32 ch = 0u; ch < SVDAG_DEC_MAX_CHANNELS; ch++) v.c[ch] = 0u;
    return v;
}

/* ------------------------------------------------------------------ */
/* Colour codecs (spec 9.2-9.6)                                          */
/* ------------------------------------------------------------------ */
/* Every reconstruction below is the spec's integer rule, so the C and GLSL
 * builds produce the same bytes as libsvdag [CSTR-005]. */

/* Reads a coded stream's header into s. A chunked stream's chunk index is
 * the section of type 0x0038 with the same param [CHK-001]; one stored
 * compressed in the image leaves the stream unreadable (kind COMPRESSED). */
SVDAG_FN void svdag_codec_stream_open(svdag_buf buf, SVDAG_DAG_IN dag, svdag_u32 param,
                                      SVDAG_INOUT(svdag_stream) s) {
    svdag_u64 at = SVDAG_DEREF(s).offset;
    SVDAG_DEREF(s).channel_count = svdag_read_u32(buf, at + SVDAG_DEC_CSTR_CHANNEL_COUNT);
    SVDAG_DEREF(s).channel_type = 0u;
    SVDAG_DEREF(s).element_size = SVDAG_DEREF(s).channel_count;
    SVDAG_DEREF(s).element_count = svdag_read_u64(buf, at + SVDAG_DEC_CSTR_ELEMENT_COUNT);
    SVDAG_DEREF(s).chunk_count = SVDAG_U64(svdag_read_u32(buf, at + SVDAG_DEC_CSTR_CHUNK_COUNT));
    if (SVDAG_DEREF(s).chunk_count == 0u) return;
    for (svdag_u32 i = 0u; i < SVDAG_DAG(dag).section_count; i++) {
        svdag_u64 e = svdag_dir_entry(dag, i);
        if (svdag_read_u32(buf, e + SVDAG_DEC_DIR_TYPE) != SVDAG_DEC_SECTION_CHUNK_INDEX ||
            svdag_read_u32(buf, e + SVDAG_DEC_DIR_PARAM) != param)
            continue;
        if (svdag_read_u32(buf, e + SVDAG_DEC_DIR_CODEC) != 0u) break;
        SVDAG_DEREF(s).chunks = svdag_read_u64(buf, e + SVDAG_DEC_DIR_OFFSET) +
                                SVDAG_U64(SVDAG_DEC_CHUNK_INDEX_HEADER_SIZE);
        return;
    }
    SVDAG_DEREF(s).kind = SVDAG_DEC_STREAM_COMPRESSED;
}

/* `count` bits (1..24) at bit q of an MSB-first stream of u32 words at w
 * ([LEG-013]); the second word is read only when the field reaches it. */
SVDAG_FN svdag_u32 svdag_bits_msb(svdag_buf buf, svdag_u64 w, svdag_u64 q, svdag_u32 count) {
    svdag_u64 word = w + (q >> 5u) * 4u;
    svdag_u32 bit = SVDAG_U32(q & SVDAG_U64(31u));
    svdag_u32 hi = svdag_read_u32(buf, word) << bit;
    if (bit + count > 32u) hi |= svdag_read_u32(buf, word + 4u) >> (32u - bit);
    return hi >> (32u - count);
}

/* `count` bits (1..24) at bit q of an LSB-first byte stream at w, 4-byte
 * aligned, with the 8-byte slack of native payloads after it [NAT-005]. */
SVDAG_FN svdag_u32 svdag_bits_lsb(svdag_buf buf, svdag_u64 w, svdag_u64 q, svdag_u32 count) {
    svdag_u64 word = w + (q >> 5u) * 4u;
    svdag_u32 bit = SVDAG_U32(q & SVDAG_U64(31u));
    svdag_u32 lo = svdag_read_u32(buf, word) >> bit;
    if (bit + count > 32u) lo |= svdag_read_u32(buf, word + 4u) << (32u - bit);
    return lo & ((1u << count) - 1u);
}

/* An RGB565 endpoint expanded by bit replication [LEG-020], as R | G << 8 | B << 16. */
SVDAG_FN svdag_u32 svdag_rgb565(svdag_u32 e) {
    svdag_u32 r = e & 31u, g = (e >> 5) & 63u, b = (e >> 11) & 31u;
    return ((r << 3) | (r >> 2)) | ((g << 2) | (g >> 4)) << 8 | ((b << 3) | (b >> 2)) << 16;
}

SVDAG_FN svdag_value svdag_rgb_value(svdag_u32 rgb) {
    svdag_value v = svdag_value_none();
    v.ok = 1u;
    v.channel_count = 3u;
    v.c[0] = rgb & 0xFFu;
    v.c[1] = (rgb >> 8) & 0xFFu;
    v.c[2] = (rgb >> 16) & 0xFFu;
    return v;
}

/* [LEG-021], [FIA-010]: (E0 (D - w) + E1 w + D / 2) / D per channel. */
SVDAG_FN svdag_value svdag_lerp565(svdag_u32 endpoints, svdag_u32 bpw, svdag_u32 w) {
    svdag_u32 e0 = svdag_rgb565(endpoints & 0xFFFFu), e1 = svdag_rgb565(endpoints >> 16);
    svdag_u32 d = (1u << bpw) - 1u;
    svdag_u32 rgb = 0u;
    for (svdag_u32 ch = 0u; ch < 3u; ch++) {
        svdag_u32 a = (e0 >> (8u * ch)) & 0xFFu, b = (e1 >> (8u * ch)) & 0xFFu;
        rgb |= ((a * (d - w) + b * w + d / 2u) / d) << (8u * ch);
    }
    return svdag_rgb_value(rgb);
}

/* legacy-ib (spec 9.4): local colour l of the payload at p. */
SVDAG_FN svdag_value svdag_legacy_ib_decode(svdag_buf buf, svdag_u64 p, svdag_u64 l) {
    svdag_u64 macro_count = svdag_read_u64(buf, p);
    svdag_u64 block_count = svdag_read_u64(buf, p + 8u);
    svdag_u64 macros = p + SVDAG_U64(SVDAG_DEC_LEGACY_PAYLOAD_HEADER_SIZE);
    svdag_u64 headers = macros + macro_count * SVDAG_U64(SVDAG_DEC_LEGACY_MACRO_ENTRY_SIZE);
    svdag_u64 colors = headers + block_count * 4u;
    svdag_u64 weights = colors + block_count * 4u;
    svdag_u64 m = l / SVDAG_U64(SVDAG_DEC_LEGACY_MACRO_SIZE);
    svdag_u32 local = SVDAG_U32(l % SVDAG_U64(SVDAG_DEC_LEGACY_MACRO_SIZE));
    svdag_u64 me = macros + m * SVDAG_U64(SVDAG_DEC_LEGACY_MACRO_ENTRY_SIZE);
    svdag_u64 lo = svdag_read_u64(buf, me);
    svdag_u64 hi = m + 1u < macro_count
                       ? svdag_read_u64(buf, me + SVDAG_U64(SVDAG_DEC_LEGACY_MACRO_ENTRY_SIZE))
                       : block_count;
    /* The last header of the macro block whose start is <= local. */
    while (hi - lo > 1u) {
        svdag_u64 mid = lo + (hi - lo) / 2u;
        if ((svdag_read_u32(buf, headers + mid * 4u) & 0x3FFFu) <= local)
            lo = mid;
        else
            hi = mid;
    }
    svdag_u32 h = svdag_read_u32(buf, headers + lo * 4u);
    svdag_u32 color = svdag_read_u32(buf, colors + lo * 4u);
    svdag_u32 offset = h >> 16;
    if (offset == SVDAG_DEC_LEGACY_BPW0_SENTINEL) {
        /* [LEG-022] RGB 10-12-10, rounded to nearest. */
        svdag_u32 r = color & 1023u, g = (color >> 10) & 4095u, b = color >> 22;
        return svdag_rgb_value((r * 255u + 511u) / 1023u | ((g * 255u + 2047u) / 4095u) << 8 |
                               ((b * 255u + 511u) / 1023u) << 16);
    }
    svdag_u32 bpw = ((h >> 14) & 3u) + 1u;
    svdag_u32 start = h & 0x3FFFu;
    svdag_u64 q =
        svdag_read_u64(buf, me + 8u) + SVDAG_U64(offset) + SVDAG_U64((local - start) * bpw);
    return svdag_lerp565(color, bpw, svdag_bits_msb(buf, weights, q, bpw));
}

/* fixed-ia (spec 9.5): local colour l of the payload at p. */
SVDAG_FN svdag_value svdag_fixed_ia_decode(svdag_buf buf, svdag_u64 p, svdag_u64 l) {
    svdag_u32 bpw = svdag_read_u32(buf, p);
    svdag_u64 block_count = svdag_read_u64(buf, p + 8u);
    svdag_u64 starts = p + SVDAG_U64(SVDAG_DEC_FIXED_PAYLOAD_HEADER_SIZE);
    svdag_u64 endpoints = starts + block_count * 4u;
    svdag_u64 weights = endpoints + block_count * 4u;
    svdag_u64 lo = 0u, hi = block_count;
    while (hi - lo > 1u) {
        svdag_u64 mid = lo + (hi - lo) / 2u;
        if (SVDAG_U64(svdag_read_u32(buf, starts + mid * 4u)) <= l)
            lo = mid;
        else
            hi = mid;
    }
    svdag_u32 w = svdag_bits_msb(buf, weights, l * SVDAG_U64(bpw), bpw);
    return svdag_lerp565(svdag_read_u32(buf, endpoints + lo * 4u), bpw, w);
}

/* [NAT-020] a k-bit endpoint code to 8 bits. */
SVDAG_FN svdag_u32 svdag_native_expand(svdag_u32 v, svdag_u32 k) {
    return k == 8u ? v : (v << (8u - k)) | (v >> (2u * k - 8u));
}

/* A native block descriptor: bpw, colours, bytes. */
SVDAG_STRUCT(svdag_native_block) {
    svdag_u32 bpw;
    svdag_u32 size;  /* bytes of the descriptor */
    svdag_u64 count; /* colours of the block */
};

SVDAG_FN svdag_native_block svdag_native_descriptor(svdag_buf buf, svdag_u64 d) {
    svdag_native_block b;
    svdag_u32 d0 = svdag_read_u8(buf, d);
    svdag_u32 code = d0 >> 3;
    b.bpw = d0 & 7u;
    b.size = 1u;
    b.count = SVDAG_U64(code + 1u);
    if (code == 30u) {
        b.count = SVDAG_U64(30u + svdag_read_u8(buf, d + 1u));
        b.size = 2u;
    } else if (code == 31u) {
        b.count = SVDAG_U64(286u + svdag_read_u8(buf, d + 1u) + 256u * svdag_read_u8(buf, d + 2u));
        b.size = 3u;
    }
    return b;
}

/* native (spec 9.6): local colour l of the payload at p holding n colours. */
SVDAG_FN svdag_value svdag_native_decode(svdag_buf buf, svdag_u64 p, svdag_u64 n, svdag_u64 l) {
    svdag_u32 h = svdag_read_u32(buf, p);
    svdag_u32 bits[3];
    bits[0] = h & 0xFFu;
    bits[1] = (h >> 8) & 0xFFu;
    bits[2] = (h >> 16) & 0xFFu;
    svdag_u32 shift = h >> 24;
    svdag_u32 total = bits[0] + bits[1] + bits[2];
    svdag_u64 descriptor_bytes = svdag_read_u64(buf, p + 16u);
    svdag_u64 page_count = (n + (SVDAG_U64(1u) << shift) - 1u) >> shift;
    svdag_u64 pages = p + SVDAG_U64(SVDAG_DEC_NATIVE_PAYLOAD_HEADER_SIZE);
    svdag_u64 descriptors = pages + page_count * SVDAG_U64(SVDAG_DEC_NATIVE_PAGE_ENTRY_SIZE);
    svdag_u64 stream = descriptors + ((descriptor_bytes + 7u) & ~SVDAG_U64(7u));
    svdag_u64 page = l >> shift;
    svdag_u64 e = pages + page * SVDAG_U64(SVDAG_DEC_NATIVE_PAGE_ENTRY_SIZE);
    svdag_u64 record = svdag_read_u64(buf, e);
    svdag_u64 d = descriptors + SVDAG_U64(svdag_read_u32(buf, e + 8u));
    svdag_u64 first = (page << shift) - SVDAG_U64(svdag_read_u32(buf, e + 12u));
    /* Walk the descriptors from the page's block to the one holding l;
     * validation proved the walk ends inside the chunk [NAT-009]. (Kept
     * as a while loop with its condition up front and the endpoint arrays
     * initialised: a for (;;) walk with a break decoded wrong colours on
     * lavapipe.) */
    svdag_native_block blk = svdag_native_descriptor(buf, d);
    while (l >= first + blk.count) {
        first += blk.count;
        /* [NAT-009] record sizes; bpw field 7 is a literal block [NAT-012]. */
        if (blk.bpw == 7u)
            record += blk.count * SVDAG_U64(24u);
        else if (blk.bpw == 0u)
            record += SVDAG_U64(total);
        else
            record += SVDAG_U64(2u * total) + blk.count * SVDAG_U64(blk.bpw);
        d += SVDAG_U64(blk.size);
        blk = svdag_native_descriptor(buf, d);
    }
    svdag_u32 bpw = blk.bpw;
    if (bpw == 7u) {
        /* [NAT-023] a literal colour: R, G, B of 8 bits at 24 bits a colour. */
        svdag_u64 c = record + (l - first) * SVDAG_U64(24u);
        return svdag_rgb_value(svdag_bits_lsb(buf, stream, c, 8u) |
                               svdag_bits_lsb(buf, stream, c + 8u, 8u) << 8 |
                               svdag_bits_lsb(buf, stream, c + 16u, 8u) << 16);
    }
    svdag_u32 e0[3];
    svdag_u32 e1[3];
    for (svdag_u32 ch = 0u; ch < 3u; ch++) {
        e0[ch] = 0u;
        e1[ch] = 0u;
    }
    svdag_u64 q = record;
    for (svdag_u32 ch = 0u; ch < 3u; ch++) {
        e0[ch] = svdag_native_expand(svdag_bits_lsb(buf, stream, q, bits[ch]), bits[ch]);
        q += SVDAG_U64(bits[ch]);
    }
    svdag_u32 rgb = e0[0] | e0[1] << 8 | e0[2] << 16;
    if (bpw != 0u) {
        for (svdag_u32 ch = 0u; ch < 3u; ch++) {
            e1[ch] = svdag_native_expand(svdag_bits_lsb(buf, stream, q, bits[ch]), bits[ch]);
            q += SVDAG_U64(bits[ch]);
        }
        svdag_u32 w = svdag_bits_lsb(buf, stream, q + (l - first) * SVDAG_U64(bpw), bpw);
        svdag_u32 dd = (1u << bpw) - 1u;
        svdag_u32 f = (128u * w + dd) / (2u * dd);
        rgb = 0u;
        for (svdag_u32 ch = 0u; ch < 3u; ch++)
            rgb |= (((64u - f) * e0[ch] + f * e1[ch] + 32u) >> 6) << (8u * ch);
    }
    return svdag_rgb_value(rgb);
}

/* Element i (below element_count) of a coded stream: find its chunk (binary
 * search over first_element), then decode the local index. */
SVDAG_FN svdag_value svdag_codec_decode(svdag_buf buf, SVDAG_IN(svdag_stream) s, svdag_u64 i) {
    svdag_u64 payload = SVDAG_DEREF(s).offset + SVDAG_U64(SVDAG_DEC_CSTR_HEADER_SIZE);
    svdag_u64 n = SVDAG_DEREF(s).element_count;
    svdag_u64 local = i;
    if (SVDAG_DEREF(s).chunk_count != 0u) {
        svdag_u64 lo = 0u, hi = SVDAG_DEREF(s).chunk_count;
        svdag_u64 base = SVDAG_DEREF(s).chunks;
        while (hi - lo > 1u) {
            svdag_u64 mid = lo + (hi - lo) / 2u;
            if (svdag_read_u64(buf, base + mid * SVDAG_U64(SVDAG_DEC_CHUNK_ENTRY_SIZE)) <= i)
                lo = mid;
            else
                hi = mid;
        }
        svdag_u64 e = base + lo * SVDAG_U64(SVDAG_DEC_CHUNK_ENTRY_SIZE);
        local = i - svdag_read_u64(buf, e + SVDAG_DEC_CHUNK_FIRST_ELEMENT);
        n = svdag_read_u64(buf, e + SVDAG_DEC_CHUNK_ELEMENT_COUNT);
        payload = SVDAG_DEREF(s).offset + svdag_read_u64(buf, e + SVDAG_DEC_CHUNK_OFFSET);
        if (svdag_read_u32(buf, e + SVDAG_DEC_CHUNK_CODEC) != 0u) return svdag_value_none();
    }
    if (SVDAG_DEREF(s).kind == SVDAG_DEC_STREAM_LEGACY_IB)
        return svdag_legacy_ib_decode(buf, payload, local);
    if (SVDAG_DEREF(s).kind == SVDAG_DEC_STREAM_FIXED_IA)
        return svdag_fixed_ia_decode(buf, payload, local);
    if (SVDAG_DEREF(s).kind == SVDAG_DEC_STREAM_NATIVE)
        return svdag_native_decode(buf, payload, n, local);
    return svdag_value_none();
}

/* The stream of the given kind whose section param is `param`
 * (`raw:K` of the conformance protocol is kind RAW, param K). kind NONE
 * in the result: no such section. */
SVDAG_FN svdag_stream svdag_stream_find(svdag_buf buf, SVDAG_DAG_IN dag, svdag_u32 kind,
                                        svdag_u32 param) {
    svdag_stream s;
    s.kind = SVDAG_DEC_STREAM_NONE;
    s.channel_count = 0u;
    s.channel_type = 0u;
    s.element_size = 0u;
    s.offset = 0u;
    s.size = 0u;
    s.element_count = 0u;
    s.chunk_count = 0u;
    s.chunks = 0u;
    svdag_u32 type = svdag_stream_section_type(kind);
    /* Type 0 is no section type; an image of a prefix marks the sections
     * that have not arrived with it (svdag_gpu_image.h). */
    if (type == 0u) return s;
    for (svdag_u32 i = 0u; i < SVDAG_DAG(dag).section_count; i++) {
        svdag_u64 e = svdag_dir_entry(dag, i);
        if (svdag_read_u32(buf, e + SVDAG_DEC_DIR_TYPE) != type ||
            svdag_read_u32(buf, e + SVDAG_DEC_DIR_PARAM) != param)
            continue;
        if (svdag_read_u32(buf, e + SVDAG_DEC_DIR_CODEC) != 0u) {
            s.kind = SVDAG_DEC_STREAM_COMPRESSED;
            return s;
        }
        s.kind = kind;
        s.offset = svdag_read_u64(buf, e + SVDAG_DEC_DIR_OFFSET);
        s.size = svdag_read_u64(buf, e + SVDAG_DEC_DIR_DECODED_LENGTH);
        if (kind == SVDAG_DEC_STREAM_RAW) {
            s.channel_count = svdag_read_u32(buf, s.offset + SVDAG_DEC_RAW_CHANNEL_COUNT);
            s.channel_type = svdag_read_u32(buf, s.offset + SVDAG_DEC_RAW_CHANNEL_TYPE);
            s.element_count = svdag_read_u64(buf, s.offset + SVDAG_DEC_RAW_ELEMENT_COUNT);
            s.element_size = s.channel_count * (s.channel_type == 0u   ? 1u
                                                : s.channel_type == 1u ? 2u
                                                                       : 4u);
        } else {
            svdag_codec_stream_open(buf, dag, param, SVDAG_REF(s));
        }
        return s;
    }
    return s;
}

/* Channel ch of raw element i (spec 9); the caller checked i and ch. */
SVDAG_FN svdag_u32 svdag_raw_channel(svdag_buf buf, SVDAG_IN(svdag_stream) s, svdag_u64 i,
                                     svdag_u32 ch) {
    svdag_u64 at = SVDAG_DEREF(s).offset + SVDAG_U64(SVDAG_DEC_RAW_HEADER_SIZE) +
                   i * SVDAG_U64(SVDAG_DEREF(s).element_size);
    svdag_u32 type = SVDAG_DEREF(s).channel_type;
    if (type == 0u) return svdag_read_u8(buf, at + SVDAG_U64(ch));
    if (type == 1u) return svdag_read_u16(buf, at + SVDAG_U64(2u * ch));
    return svdag_read_u32(buf, at + SVDAG_U64(4u * ch));
}

/* Element i of a stream, decoded; checks i against the element count
 * first [ATTR-001]. */
SVDAG_FN svdag_value svdag_stream_decode(svdag_buf buf, SVDAG_IN(svdag_stream) s, svdag_u64 i) {
    svdag_value v = svdag_value_none();
    svdag_u32 kind = SVDAG_DEREF(s).kind;
    if (kind == SVDAG_DEC_STREAM_NONE || kind == SVDAG_DEC_STREAM_COMPRESSED ||
        i >= SVDAG_DEREF(s).element_count)
        return v;
    if (kind == SVDAG_DEC_STREAM_RAW) {
        v.ok = 1u;
        v.channel_count = SVDAG_DEREF(s).channel_count;
        for (svdag_u32 ch = 0u; ch < SVDAG_DEC_MAX_CHANNELS; ch++)
            if (ch < v.channel_count) v.c[ch] = svdag_raw_channel(buf, s, i, ch);
        return v;
    }
    return svdag_codec_decode(buf, s, i);
}

/* ------------------------------------------------------------------ */
/* Ray casting                                                           */
/* ------------------------------------------------------------------ */
/* A ray walks the part's grid (voxel (x,y,z) covers [x,x+1) x [y,y+1) x
 * [z,z+1), the grid [0, 2^depth)^3) cube by cube: each step descends from
 * the root to the voxel the ray is in, and when that voxel is empty jumps
 * past the largest empty cube around it (svdag_node.level). Integer
 * coordinates carry the position from cube to cube, so float rounding can
 * never make a ray stall or re-enter a cube it left. */
SVDAG_STRUCT(svdag_ray_hit) {
    svdag_u32 hit;
    svdag_u32 axis;    /* axis of the face it entered by; 3: started inside */
    svdag_u32 x, y, z; /* the voxel hit */
    svdag_u32 steps;   /* cubes visited */
    svdag_f32 t;       /* origin + t * direction is the entry point */
};

/* The geometry-only descent of the ray caster: from part level `from`,
 * whose node is stack[from] (stack[0] is the root), towards voxel
 * (x, y, z), recording the node of each level it passes in stack. Returns
 * part depth + 1 when the voxel is set, otherwise the part level of the
 * largest empty cube around it. A ray's next voxel shares the nodes above
 * the highest coordinate bit that changed, so the caster restarts there
 * instead of at the root. */
SVDAG_FN svdag_u32 svdag_ray_descend(svdag_buf buf, SVDAG_DAG_IN dag, SVDAG_IN(svdag_part) part,
                                     svdag_u32 x, svdag_u32 y, svdag_u32 z, svdag_u32 from,
                                     SVDAG_INOUT_ARRAY(svdag_u64, stack, SVDAG_DEC_MAX_DEPTH)) {
    svdag_u32 R = SVDAG_DEREF(part).root_level;
    svdag_u32 pd = SVDAG_DEREF(part).depth;
    svdag_u32 brick = SVDAG_DAG(dag).level_count - 1u - R;
    svdag_u64 node = stack[from];
    for (svdag_u32 l = from; l < brick; l++) {
        svdag_u32 mask = svdag_level_word(buf, dag, R + l, node) & 0xFFu;
        svdag_u32 shift = pd - 1u - l;
        svdag_u32 c = ((x >> shift) & 1u) | ((y >> shift) & 1u) << 1 | ((z >> shift) & 1u) << 2;
        if (((mask >> c) & 1u) == 0u) return l + 1u;
        node = SVDAG_U64(svdag_level_word(
            buf, dag, R + l, node + 1u + svdag_dec_popcount32(mask & ((1u << c) - 1u))));
        stack[l + 1u] = node;
    }
    svdag_leaf m = svdag_leaf_load(buf, dag, node);
    svdag_u32 lx = x & 3u, ly = y & 3u, lz = z & 3u;
    svdag_u32 b = (lx & 1u) | (ly & 1u) << 1 | (lz & 1u) << 2 | (lx >> 1) << 3 | (ly >> 1) << 4 |
                  (lz >> 1) << 5;
    svdag_u32 cell_bits = svdag_leaf_cell(m, b >> 3);
    if (cell_bits == 0u) return brick + 1u;
    if (((cell_bits >> (b & 7u)) & 1u) == 0u) return pd;
    return pd + 1u;
}

SVDAG_FN svdag_ray_hit svdag_ray_cast(svdag_buf buf, SVDAG_DAG_IN dag, SVDAG_IN(svdag_part) part,
                                      svdag_f32 ox, svdag_f32 oy, svdag_f32 oz, svdag_f32 dx,
                                      svdag_f32 dy, svdag_f32 dz, svdag_u32 max_steps) {
    svdag_ray_hit h;
    h.hit = 0u;
    h.axis = 3u;
    h.x = 0u;
    h.y = 0u;
    h.z = 0u;
    h.steps = 0u;
    h.t = 0.0f;
    if (SVDAG_DEREF(part).valid == 0u || SVDAG_DEREF(part).root == SVDAG_DEC_PART_EMPTY_ROOT ||
        SVDAG_DAG(dag).levels_available < SVDAG_DAG(dag).level_count)
        return h;
    svdag_u32 pd = SVDAG_DEREF(part).depth;
    svdag_i32 n = SVDAG_I32(1u << pd);
    svdag_u32 brick = SVDAG_DAG(dag).level_count - 1u - SVDAG_DEREF(part).root_level;
    svdag_u64 stack[SVDAG_DEC_MAX_DEPTH];
    for (svdag_u32 l = 0u; l < SVDAG_DEC_MAX_DEPTH; l++) stack[l] = 0u;
    stack[0] = SVDAG_U64(SVDAG_DEREF(part).root);
    svdag_u32 valid = 1u; /* stack[0 .. valid-1] lie on the previous voxel's path */
    svdag_u32 px = 0u, py = 0u, pz = 0u;
    svdag_f32 o[3];
    svdag_f32 d[3];
    svdag_f32 inv[3];
    o[0] = ox;
    o[1] = oy;
    o[2] = oz;
    d[0] = dx;
    d[1] = dy;
    d[2] = dz;
    svdag_f32 tmin = 0.0f;
    svdag_f32 tmax = 3.0e38f;
    svdag_u32 axis = 3u;
    for (svdag_u32 a = 0u; a < 3u; a++) {
        if (svdag_absf(d[a]) < 1.0e-20f) d[a] = 1.0e-20f;
        inv[a] = 1.0f / d[a];
        svdag_f32 t0 = (0.0f - o[a]) * inv[a];
        svdag_f32 t1 = (SVDAG_F32(n) - o[a]) * inv[a];
        if (t0 > t1) {
            svdag_f32 tt = t0;
            t0 = t1;
            t1 = tt;
        }
        if (t0 > tmin) {
            tmin = t0;
            axis = a;
        }
        tmax = svdag_minf(tmax, t1);
    }
    if (tmin > tmax) return h;
    svdag_i32 p[3];
    for (svdag_u32 a = 0u; a < 3u; a++) {
        svdag_i32 q = SVDAG_I32(svdag_floorf(o[a] + d[a] * tmin));
        if (a == axis) q = d[a] > 0.0f ? 0 : n - 1;
        p[a] = q < 0 ? 0 : (q > n - 1 ? n - 1 : q);
    }
    svdag_f32 t = tmin;
    for (svdag_u32 k = 0u; k < max_steps; k++) {
        if (p[0] < 0 || p[1] < 0 || p[2] < 0 || p[0] >= n || p[1] >= n || p[2] >= n) break;
        h.steps = k + 1u;
        svdag_u32 x = SVDAG_U32(p[0]), y = SVDAG_U32(p[1]), z = SVDAG_U32(p[2]);
        svdag_u32 from = 0u;
        svdag_u32 diff = (x ^ px) | (y ^ py) | (z ^ pz);
        if (k > 0u && diff != 0u) {
            svdag_u32 common_level = pd - 1u - svdag_dec_msb32(diff);
            from = common_level < valid - 1u ? common_level : valid - 1u;
        }
        svdag_u32 level = svdag_ray_descend(buf, dag, part, x, y, z, from, stack);
        valid = (level > brick ? brick : level - 1u) + 1u;
        px = x;
        py = y;
        pz = z;
        if (level == pd + 1u) {
            h.hit = 1u;
            h.axis = axis;
            h.x = SVDAG_U32(p[0]);
            h.y = SVDAG_U32(p[1]);
            h.z = SVDAG_U32(p[2]);
            h.t = t;
            return h;
        }
        svdag_i32 size = SVDAG_I32(1u << (pd - level));
        svdag_i32 cmin[3];
        svdag_f32 texit = 3.0e38f;
        svdag_u32 ea = 0u;
        for (svdag_u32 a = 0u; a < 3u; a++) {
            cmin[a] = p[a] & ~(size - 1);
            svdag_i32 bound = d[a] > 0.0f ? cmin[a] + size : cmin[a];
            svdag_f32 ta = (SVDAG_F32(bound) - o[a]) * inv[a];
            if (ta < texit) {
                texit = ta;
                ea = a;
            }
        }
        for (svdag_u32 a = 0u; a < 3u; a++) {
            if (a == ea) {
                p[a] = d[a] > 0.0f ? cmin[a] + size : cmin[a] - 1;
            } else {
                svdag_i32 q = SVDAG_I32(svdag_floorf(o[a] + d[a] * texit));
                p[a] = q < cmin[a] ? cmin[a] : (q > cmin[a] + size - 1 ? cmin[a] + size - 1 : q);
            }
        }
        t = svdag_maxf(t, texit);
        axis = ea;
    }
    return h;
}

SVDAG_FN svdag_f32 svdag_srgb8_to_linear(svdag_u32 c) {
    svdag_f32 f = SVDAG_F32(c) / 255.0f;
    return f <= 0.04045f ? f / 12.92f : svdag_powf((f + 0.055f) / 1.055f, 2.4f);
}

SVDAG_FN svdag_u32 svdag_linear_to_srgb8(svdag_f32 f) {
    svdag_f32 c = svdag_minf(svdag_maxf(f, 0.0f), 1.0f);
    svdag_f32 s = c <= 0.0031308f ? c * 12.92f : 1.055f * svdag_powf(c, 1.0f / 2.4f) - 0.055f;
    return SVDAG_U32(s * 255.0f + 0.5f);
}

/* A pinhole camera in the part's grid coordinates. Pixel (px, py), py down,
 * looks along forward + u * right + v * up with u, v in [-1, 1] from the
 * image's left/top to right/bottom: right and up are scaled by the tangent
 * of the half field of view (and right by the aspect ratio). light is the
 * unit direction towards a distant light. */
SVDAG_STRUCT(svdag_camera) {
    svdag_f32 eye[3];
    svdag_f32 forward[3];
    svdag_f32 right[3];
    svdag_f32 up[3];
    svdag_f32 light[3];
    svdag_u32 width;
    svdag_u32 height;
    svdag_u32 max_steps;
};

SVDAG_STRUCT(svdag_pixel) {
    svdag_f32 r, g, b; /* linear light */
    svdag_u32 rgba8;   /* sRGB-encoded, R in the low byte, alpha 255 */
    svdag_u32 hit;
    svdag_u32 steps;
    svdag_u64 index; /* attribute index of the voxel hit, if any */
};

/* Shades pixel (px, py): the colour of the voxel hit (stream element at its
 * attribute index, taken as sRGB; white without one) times a Lambert term
 * of the face it was entered by, or the background. */
SVDAG_FN svdag_pixel svdag_render_pixel(svdag_buf buf, SVDAG_DAG_IN dag, SVDAG_IN(svdag_part) part,
                                        SVDAG_IN(svdag_stream) stream, SVDAG_IN(svdag_camera) cam,
                                        svdag_u32 px, svdag_u32 py) {
    svdag_f32 u = (2.0f * (SVDAG_F32(px) + 0.5f)) / SVDAG_F32(SVDAG_DEREF(cam).width) - 1.0f;
    svdag_f32 v = 1.0f - (2.0f * (SVDAG_F32(py) + 0.5f)) / SVDAG_F32(SVDAG_DEREF(cam).height);
    svdag_f32 dir[3];
    for (svdag_u32 a = 0u; a < 3u; a++)
        dir[a] = SVDAG_DEREF(cam).forward[a] + u * SVDAG_DEREF(cam).right[a] +
                 v * SVDAG_DEREF(cam).up[a];
    svdag_ray_hit h =
        svdag_ray_cast(buf, dag, part, SVDAG_DEREF(cam).eye[0], SVDAG_DEREF(cam).eye[1],
                       SVDAG_DEREF(cam).eye[2], dir[0], dir[1], dir[2], SVDAG_DEREF(cam).max_steps);
    svdag_pixel res;
    res.hit = h.hit;
    res.steps = h.steps;
    res.index = 0xFFFFFFFFu;
    res.index = (res.index << 32u) | res.index;
    res.r = 0.02f;
    res.g = 0.025f;
    res.b = 0.035f;
    if (h.hit != 0u) {
        svdag_f32 base[3];
        base[0] = 1.0f;
        base[1] = 1.0f;
        base[2] = 1.0f;
        if (SVDAG_DAG(dag).counter_mode != SVDAG_DEC_COUNTERS_NONE) {
            svdag_node nd =
                svdag_node_at(buf, dag, part, h.x, h.y, h.z, SVDAG_DEREF(part).depth, 1u);
            res.index = nd.index;
            svdag_value val = svdag_stream_decode(buf, stream, nd.index);
            if (val.ok != 0u && val.channel_count >= 3u &&
                (SVDAG_DEREF(stream).kind != SVDAG_DEC_STREAM_RAW ||
                 SVDAG_DEREF(stream).channel_type == 0u))
                for (svdag_u32 ch = 0u; ch < 3u; ch++) base[ch] = svdag_srgb8_to_linear(val.c[ch]);
        }
        svdag_f32 shade = 1.0f;
        if (h.axis < 3u) {
            /* The face normal points against the ray along the entry axis. */
            svdag_f32 nl = dir[h.axis] > 0.0f ? -SVDAG_DEREF(cam).light[h.axis]
                                              : SVDAG_DEREF(cam).light[h.axis];
            shade = 0.25f + 0.75f * svdag_maxf(nl, 0.0f);
        }
        res.r = base[0] * shade;
        res.g = base[1] * shade;
        res.b = base[2] * shade;
    }
    res.rgba8 = svdag_linear_to_srgb8(res.r) | svdag_linear_to_srgb8(res.g) << 8 |
                svdag_linear_to_srgb8(res.b) << 16 | 0xFF000000u;
    return res;
}

#endif /* SVDAG_DECODE_H */
