/* Chunks that carry no geometry or colour. Their layout is still checked so
 * that a damaged file is reported where the damage is:
 *   MATL: int32 material id, DICT (material properties)
 *   rOBJ: DICT (render settings)
 *   rCAM: int32 camera id, DICT (camera settings)
 *   NOTE: int32 name count, name count x STRING (palette row names)
 *   IMAP: 256 bytes, palette display order. It only reorders how the editor
 *         shows the palette; colour index i keeps its colour, so it does not
 *         change any voxel's colour. */
#include "vox_internal.h"

#include <string.h>

int vox_is_metadata_chunk(const char id[4]) {
    return memcmp(id, "MATL", 4) == 0 || memcmp(id, "rOBJ", 4) == 0 || memcmp(id, "rCAM", 4) == 0 ||
           memcmp(id, "NOTE", 4) == 0 || memcmp(id, "IMAP", 4) == 0;
}

static svdag_result check_id_and_dict(vox_context *ctx, vox_cursor *cur, const char *id_name) {
    int32_t id;
    vox_dict dict;
    svdag_result r = vox_read_i32(ctx, cur, id_name, &id);
    if (r != SVDAG_OK) return r;
    return vox_read_dict(ctx, cur, "attributes", &dict);
}

static svdag_result check_note(vox_context *ctx, vox_cursor *cur) {
    int32_t count;
    svdag_result r = vox_read_i32(ctx, cur, "name count", &count);
    if (r != SVDAG_OK) return r;
    if (count < 0 || (size_t)count > vox_cursor_remaining(cur) / 4)
        return vox_fail_chunk(ctx, cur, SVDAG_ERR_MALFORMED,
                              "name count %d does not fit the %zu bytes left", (int)count,
                              vox_cursor_remaining(cur));
    for (int32_t i = 0; i < count; i++) {
        vox_string name;
        r = vox_read_string(ctx, cur, "name", &name);
        if (r != SVDAG_OK) return r;
    }
    return SVDAG_OK;
}

svdag_result vox_check_metadata_chunk(vox_context *ctx, vox_cursor *cur) {
    const char *id = cur->chunk_id;
    if (memcmp(id, "MATL", 4) == 0) return check_id_and_dict(ctx, cur, "material id");
    if (memcmp(id, "rCAM", 4) == 0) return check_id_and_dict(ctx, cur, "camera id");
    if (memcmp(id, "rOBJ", 4) == 0) {
        vox_dict dict;
        return vox_read_dict(ctx, cur, "attributes", &dict);
    }
    if (memcmp(id, "NOTE", 4) == 0) return check_note(ctx, cur);
    const uint8_t *index_map;
    return vox_read_bytes(ctx, cur, "index map", 256, &index_map);
}
