/* Versions, result and enum names, and error reporting. */
#include "internal.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define SVDAG_STRINGIFY_(x) #x
#define SVDAG_STRINGIFY(x) SVDAG_STRINGIFY_(x)

uint32_t svdag_version_number(void) { return SVDAG_VERSION_NUMBER; }

const char *svdag_version_string(void) {
    return SVDAG_STRINGIFY(SVDAG_VERSION_MAJOR) "." SVDAG_STRINGIFY(
        SVDAG_VERSION_MINOR) "." SVDAG_STRINGIFY(SVDAG_VERSION_PATCH);
}

uint32_t svdag_format_version_number(void) {
    return SVDAG_FORMAT_VERSION_MAJOR * 100 + SVDAG_FORMAT_VERSION_MINOR;
}

const char *svdag_result_string(svdag_result r) {
    /* Indexed by value: values are stable, so this table only ever grows. */
    static const char *const names[SVDAG_RESULT_COUNT] = {
        [SVDAG_OK] = "ok",
        [SVDAG_ERR_INVALID_ARGUMENT] = "invalid argument",
        [SVDAG_ERR_OUT_OF_MEMORY] = "out of memory",
        [SVDAG_ERR_IO] = "I/O error",
        [SVDAG_ERR_NOT_SVDAG] = "not an svdag file",
        [SVDAG_ERR_TRANSFER_DAMAGE] = "transfer damage (identifier mangled)",
        [SVDAG_ERR_UNSUPPORTED_VERSION] = "unsupported version",
        [SVDAG_ERR_UNSUPPORTED_FEATURE] = "unsupported feature",
        [SVDAG_ERR_UNKNOWN_REQUIRED_SECTION] = "unknown required section",
        [SVDAG_ERR_TRUNCATED] = "truncated",
        [SVDAG_ERR_CHECKSUM] = "checksum mismatch",
        [SVDAG_ERR_OUT_OF_BOUNDS] = "out of bounds",
        [SVDAG_ERR_LIMIT_EXCEEDED] = "limit exceeded",
        [SVDAG_ERR_MALFORMED] = "malformed",
        [SVDAG_ERR_BAD_POINTER] = "bad pointer",
        [SVDAG_ERR_EMPTY_NODE] = "empty node",
        [SVDAG_ERR_COUNTER_MISMATCH] = "counter mismatch",
        [SVDAG_ERR_CODEC] = "codec error",
        [SVDAG_ERR_UNSUPPORTED_CODEC] = "unsupported codec",
        [SVDAG_ERR_NOT_AVAILABLE] = "not available yet",
        [SVDAG_ERR_NOT_FOUND] = "not found",
        [SVDAG_ERR_METADATA] = "metadata error",
        [SVDAG_ERR_NO_ATTRIBUTES] = "no attributes",
    };
    if ((unsigned)r >= SVDAG_RESULT_COUNT || !names[r]) return "unknown result";
    return names[r];
}

/* The enum name functions: one token per value, "unknown" otherwise. */
static const char *name_of(const char *const *names, size_t count, unsigned value) {
    return value < count && names[value] ? names[value] : "unknown";
}
#define NAME_OF(table, value) name_of(table, sizeof table / sizeof *table, (unsigned)(value))

const char *svdag_counter_mode_name(svdag_counter_mode mode) {
    static const char *const names[] = {"per-node", "per-pointer", "none"};
    return NAME_OF(names, mode);
}

const char *svdag_attribute_mode_name(svdag_attribute_mode mode) {
    static const char *const names[] = {"leaf", "lod"};
    return NAME_OF(names, mode);
}

const char *svdag_channel_type_name(svdag_channel_type type) {
    static const char *const names[] = {"u8", "u16", "f32"};
    return NAME_OF(names, type);
}

const char *svdag_semantic_name(svdag_semantic semantic) {
    static const char *const names[] = {"generic", "color-srgb", "color-linear", "normal",
                                        "scalar"};
    return NAME_OF(names, semantic);
}

const char *svdag_codec_name(svdag_codec codec) {
    static const char *const names[] = {"none", "zstd"};
    return NAME_OF(names, codec);
}

const char *svdag_geometry_form_name(svdag_geometry_form form) {
    static const char *const names[] = {"dag", "transport"};
    return NAME_OF(names, form);
}

const char *svdag_color_codec_name(svdag_color_codec codec) {
    static const char *const names[] = {"raw", "legacy-ib", "fixed-ia", "native"};
    return NAME_OF(names, codec);
}

const char *svdag_color_metric_name(svdag_color_metric metric) {
    static const char *const names[] = {"max", "rms"};
    return NAME_OF(names, metric);
}

const char *svdag_severity_name(svdag_severity severity) {
    static const char *const names[] = {"error", "warning", "info"};
    return NAME_OF(names, severity);
}

svdag_result svdag_fail(svdag_error *err, svdag_result r, const char *rule, uint64_t offset,
                        const char *fmt, ...) {
    if (err) {
        err->result = r;
        snprintf(err->rule, sizeof err->rule, "%s", rule ? rule : "");
        err->offset = offset;
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err->message, sizeof err->message, fmt, ap);
        va_end(ap);
    }
    return r;
}

void svdag_error_reset(svdag_error *err) {
    if (err) {
        memset(err, 0, sizeof *err);
        err->offset = UINT64_MAX;
    }
}

svdag_result svdag_error_finish(svdag_error *err, svdag_result r) {
    /* Internal paths that fail without a message (allocation failures)
     * still leave a filled error behind, as svdag.h promises. */
    if (r != SVDAG_OK && err && err->result != r)
        svdag_fail(err, r, NULL, UINT64_MAX, "%s", svdag_result_string(r));
    return r;
}

/* ---- growable structs (svdag.h, "Growable structs") ------------------ */

static uint32_t struct_size_of(const void *s) {
    uint32_t n;
    memcpy(&n, s, sizeof n);
    return n;
}

svdag_result svdag_struct_out_check(const void *user, size_t min_size) {
    if (!user) return SVDAG_ERR_INVALID_ARGUMENT;
    return struct_size_of(user) < min_size ? SVDAG_ERR_INVALID_ARGUMENT : SVDAG_OK;
}

void svdag_struct_out(void *user, const void *filled, size_t known_size) {
    uint32_t size = struct_size_of(user);
    size_t copy = size < known_size ? size : known_size;
    memcpy(user, filled, copy);
    if (size > known_size) memset((uint8_t *)user + known_size, 0, size - known_size);
    memcpy(user, &size, sizeof size);
}
