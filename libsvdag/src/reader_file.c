/* svdag_reader_open_file: a file read section by section into memory the
 * reader owns. Nothing of the file is held twice: an uncompressed section
 * is read into the buffer that becomes its data, a zstd section is
 * decompressed while it is read, through one 128 KiB window, straight into
 * its decoded buffer (zstd writes into that buffer in place of a window of
 * its own), so opening holds the decoded sections plus that window, and
 * the compressed bytes are gone once decoded. Optional sections are read
 * and their checksums verified, then kept as stored until first use
 * (reader_lazy.c).
 *
 * The checks and their order are those of svdag_reader_open_memory
 * (reader.c), so a file gives the same verdict, rule and offset either way;
 * where a zstd section's checksum and its decoding both fail, the checksum
 * is reported, as the memory path verifies it before decoding. Because
 * the reader keeps no reference to the file, a file truncated or rewritten
 * while a reader is open changes nothing for it; a change during the open
 * itself makes it fail (a short read is an I/O error, changed bytes fail
 * their checksum). */
#include "reader_internal.h"

#include <unistd.h>
#include <zstd.h>

#define XXH_INLINE_ALL
#include <xxhash.h>

#define READ_WINDOW (128u << 10) /* a zstd block: reads stay large, the window small */

typedef struct file_source {
    int fd;
    const char *path;
    uint8_t *window; /* READ_WINDOW bytes */
    ZSTD_DCtx *zstd;
} file_source;

static svdag_result read_at(const file_source *f, uint64_t offset, void *out, size_t n,
                            svdag_error *e) {
    return svdag_file_read_at(f->fd, offset, out, n, f->path, e);
}

/* [CONT-006] the padding between two sections, through the window. */
static svdag_result check_gap(const file_source *f, uint64_t from, uint64_t to, svdag_error *e) {
    while (from < to) {
        size_t n = to - from < READ_WINDOW ? (size_t)(to - from) : READ_WINDOW;
        svdag_result res = read_at(f, from, f->window, n, e);
        if (!res) res = svdag_check_gap(f->window, from, from + n, e);
        if (res) return res;
        from += n;
    }
    return SVDAG_OK;
}

/* A zstd section decompressed as it is read [DIR-003], [DIR-005]. */
static svdag_result stream_zstd_section(svdag_reader *r, file_source *f, uint32_t index,
                                        svdag_error *e) {
    reader_section *rs = &r->sections[index];
    const svdag_section_info *s = &rs->info;
    /* The frame header first: a declared size that disagrees fails before
     * anything is allocated. */
    uint8_t head[18]; /* ZSTD_FRAMEHEADERSIZE_MAX, an experimental name */
    size_t head_size = s->stored_length < sizeof head ? (size_t)s->stored_length : sizeof head;
    svdag_result res = read_at(f, s->offset, head, head_size, e);
    if (res) return res;
    unsigned long long content = ZSTD_getFrameContentSize(head, head_size);
    bool header_ok = content != ZSTD_CONTENTSIZE_ERROR &&
                     (content == ZSTD_CONTENTSIZE_UNKNOWN || content == s->decoded_length);
    if (header_ok) {
        if (!reader_reserve_memory(r, s->decoded_length))
            return svdag_fail(e, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001", s->offset,
                              "section %u (%s) would decode to %llu bytes, beyond the %llu the "
                              "reader may hold for a %llu-byte file (max_total_memory, "
                              "max_expansion; --max-memory in the svdag tool)",
                              index, s->type_name, (unsigned long long)s->decoded_length,
                              (unsigned long long)(reader_memory_budget(r) - r->memory_used),
                              (unsigned long long)r->file_size);
        rs->owned_size = (size_t)s->decoded_length;
        rs->owned = svdag_alloc(&r->allocator, rs->owned_size);
        if (!rs->owned)
            return svdag_fail(e, SVDAG_ERR_OUT_OF_MEMORY, NULL, UINT64_MAX, "out of memory");
    }
    if (!f->zstd) {
        f->zstd = ZSTD_createDCtx();
        if (!f->zstd)
            return svdag_fail(e, SVDAG_ERR_OUT_OF_MEMORY, NULL, UINT64_MAX, "out of memory");
        /* Decode into rs->owned directly, without a window buffer of zstd's
         * own (an optional parameter: without it zstd keeps a window). */
        (void)ZSTD_DCtx_setParameter(f->zstd, ZSTD_d_experimentalParam2, 1);
        /* Any window the frame declares [DIR-003], as the one-shot decode
         * of open_memory takes it: the output buffer is the section's own,
         * so no window buffer is allocated for it. */
        (void)ZSTD_DCtx_setParameter(f->zstd, ZSTD_d_windowLogMax,
                                     ZSTD_dParam_getBounds(ZSTD_d_windowLogMax).upperBound);
    }
    ZSTD_DCtx_reset(f->zstd, ZSTD_reset_session_only);
    XXH64_state_t hash;
    XXH64_reset(&hash, 0);
    ZSTD_outBuffer out = {rs->owned, rs->owned_size, 0};
    const char *decode_error = header_ok ? NULL : "its frame header does not declare that size";
    size_t last = 1; /* ZSTD_decompressStream's return: 0 once the frame is whole */
    for (uint64_t at = 0; at < s->stored_length;) {
        size_t n =
            s->stored_length - at < READ_WINDOW ? (size_t)(s->stored_length - at) : READ_WINDOW;
        res = read_at(f, s->offset + at, f->window, n, e);
        if (res) return res;
        if (!r->skip_checksums) XXH64_update(&hash, f->window, n);
        ZSTD_inBuffer in = {f->window, n, 0};
        /* After a decoding error the rest is only hashed: a damaged
         * section is reported by its checksum, as open_memory does. */
        while (!decode_error && in.pos < in.size) {
            if (last == 0) {
                decode_error = "bytes follow the zstd frame";
                break;
            }
            /* A frame longer than the buffer is an error (the output
             * buffer is stable and full), never a write past it. */
            last = ZSTD_decompressStream(f->zstd, &out, &in);
            if (ZSTD_isError(last)) decode_error = ZSTD_getErrorName(last);
        }
        at += n;
    }
    if (!r->skip_checksums && XXH64_digest(&hash) != s->checksum)
        return svdag_fail(e, SVDAG_ERR_CHECKSUM, "DIR-005", s->offset,
                          "section %u (%s) checksum mismatch", index, s->type_name);
    if (!decode_error && (last != 0 || out.pos != s->decoded_length))
        decode_error = last != 0 ? "the frame ends early" : "wrong size";
    if (decode_error)
        return svdag_fail(e, SVDAG_ERR_CODEC, "DIR-003", s->offset,
                          "section %u (%s): not one zstd frame of %llu bytes: %s", index,
                          s->type_name, (unsigned long long)s->decoded_length, decode_error);
    rs->data = rs->owned;
    return svdag_interpret_section(r, index, e);
}

/* A section this library skips [DIR-004], [DIR-006], [CHK-001]: not read, but
 * its stored bytes kept, so that a re-encode copies it byte for byte as it
 * does from a memory or mapped reader, and svdag_reader_validate checks
 * it. Its size is bounded by the file's; one the memory limits cannot
 * hold is only skipped. */
static svdag_result keep_unknown_section(svdag_reader *r, file_source *f, uint32_t index,
                                         svdag_error *e) {
    reader_section *rs = &r->sections[index];
    size_t n = (size_t)rs->info.stored_length;
    rs->processed = 1;
    if (n == 0 || !reader_reserve_memory(r, n)) return SVDAG_OK;
    uint8_t *bytes = svdag_alloc(&r->allocator, n);
    svdag_result res =
        bytes ? read_at(f, rs->info.offset, bytes, n, e)
              : svdag_fail(e, SVDAG_ERR_OUT_OF_MEMORY, NULL, UINT64_MAX, "out of memory");
    if (res) {
        svdag_free(&r->allocator, bytes, n);
        r->memory_used -= n;
        return res;
    }
    rs->stored_owned = bytes;
    rs->stored_owned_size = n;
    rs->stored_reserved = n;
    rs->stored = bytes;
    return SVDAG_OK;
}

static svdag_result load_section(svdag_reader *r, file_source *f, uint32_t index, svdag_error *e) {
    reader_section *rs = &r->sections[index];
    const svdag_section_info *s = &rs->info;
    if (rs->skipped) return keep_unknown_section(r, f, index, e);
    bool deferred = svdag_section_deferrable(r, rs);
    if (s->codec == SVDAG_CODEC_ZSTD && !deferred) {
        rs->processed = 1;
        return stream_zstd_section(r, f, index, e);
    }
    /* Its stored bytes are what the reader keeps: its data (uncompressed)
     * or, until first use, what it is decoded from. Their size is bounded
     * by the file's. */
    size_t n = (size_t)s->stored_length;
    uint8_t *bytes = svdag_alloc(&r->allocator, n);
    if (!bytes) return svdag_fail(e, SVDAG_ERR_OUT_OF_MEMORY, NULL, UINT64_MAX, "out of memory");
    svdag_result res = read_at(f, s->offset, bytes, n, e);
    if (res) {
        svdag_free(&r->allocator, bytes, n);
        return res;
    }
    if (deferred) {
        rs->stored_owned = bytes;
        rs->stored_owned_size = n;
    } else {
        rs->owned = bytes;
        rs->owned_size = n;
    }
    return svdag_process_section(r, index, bytes, 0, e);
}

static svdag_result open_file_checked(svdag_reader *r, file_source *f, uint64_t size,
                                      svdag_error *e) {
    if (size == 0) return svdag_fail(e, SVDAG_ERR_TRUNCATED, "CONT-007", 0, "the file is empty");
    uint8_t header[SVDAG_HEADER_SIZE];
    size_t head = size < SVDAG_HEADER_SIZE ? (size_t)size : SVDAG_HEADER_SIZE;
    svdag_result res = read_at(f, 0, header, head, e);
    if (!res) res = svdag_check_identifier(header, head, e);
    if (res) return res;
    if (head < SVDAG_HEADER_SIZE)
        return svdag_fail(e, SVDAG_ERR_TRUNCATED, "CONT-007", size,
                          "file ends after %zu bytes, inside the header", head);
    res = svdag_parse_header(r, header, e);
    if (res) return res;
    if (size < r->file_size)
        return svdag_fail(e, SVDAG_ERR_TRUNCATED, "CONT-007", size,
                          "file has %llu bytes, the header declares %llu", (unsigned long long)size,
                          (unsigned long long)r->file_size);
    if (size > r->file_size)
        return svdag_fail(e, SVDAG_ERR_MALFORMED, "CONT-015", r->file_size,
                          "file has %llu bytes, %llu more than the header declares",
                          (unsigned long long)size, (unsigned long long)(size - r->file_size));
    r->received = size;
    /* parse_header bounded the directory by the file size [CONT-004]. */
    size_t dir_size = (size_t)r->section_count * SVDAG_DIR_ENTRY_SIZE;
    uint8_t *directory = svdag_alloc(&r->allocator, dir_size);
    if (!directory)
        return svdag_fail(e, SVDAG_ERR_OUT_OF_MEMORY, NULL, UINT64_MAX, "out of memory");
    res = read_at(f, SVDAG_HEADER_SIZE, directory, dir_size, e);
    if (!res) res = svdag_parse_directory(r, header, directory, e);
    svdag_free(&r->allocator, directory, dir_size);
    uint64_t gap = SVDAG_HEADER_SIZE + (uint64_t)dir_size;
    for (uint32_t i = 0; i < r->section_count && !res; i++) {
        const svdag_section_info *s = &r->sections[i].info;
        res = check_gap(f, gap, s->offset, e);
        if (!res) res = load_section(r, f, i, e);
        gap = s->offset + s->stored_length;
    }
    r->next_section = r->section_count;
    if (!res) res = svdag_finish_file(r, e);
    return res;
}

svdag_result svdag_reader_open_file(const char *path, const svdag_read_options *options,
                                    svdag_reader **out_reader, svdag_error *out_error) {
    if (!path || !out_reader)
        return svdag_fail(out_error, SVDAG_ERR_INVALID_ARGUMENT, NULL, UINT64_MAX, "no path");
    *out_reader = NULL;
    svdag_reader *r = NULL;
    svdag_result res = svdag_reader_new(options, &r, out_error);
    if (res) return res;
    svdag_error local;
    svdag_error *e = out_error ? out_error : &local;
    svdag_error_reset(e);
    file_source f = {-1, path, NULL, NULL};
    uint64_t size = 0;
    res = svdag_file_open_regular(path, &f.fd, &size, e);
    /* The file size bounds every read [LIM-001]. */
    if (!res && (size > r->limits.max_file_size || size > SIZE_MAX))
        res = svdag_fail(e, SVDAG_ERR_LIMIT_EXCEEDED, "LIM-001", UINT64_MAX,
                         "%s (%llu bytes) is larger than the file size limit %llu", path,
                         (unsigned long long)size, (unsigned long long)r->limits.max_file_size);
    if (!res) {
        f.window = svdag_alloc(&r->allocator, READ_WINDOW);
        if (!f.window)
            res = svdag_fail(e, SVDAG_ERR_OUT_OF_MEMORY, NULL, UINT64_MAX, "out of memory");
    }
    if (!res) res = svdag_error_finish(e, open_file_checked(r, &f, size, e));
    if (f.fd >= 0) close(f.fd);
    svdag_free(&r->allocator, f.window, READ_WINDOW);
    ZSTD_freeDCtx(f.zstd);
    if (res) {
        svdag_reader_close(r);
        return res;
    }
    *out_reader = r;
    return SVDAG_OK;
}
