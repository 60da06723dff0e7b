/* Result names and error reporting. */
#include "internal.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

const char *svdag_version_string(void) { return "1.0.0"; }

const char *svdag_result_string(svdag_result r) {
    /* Indexed by value: values are stable, so this table only ever grows. */
    static const char *const names[SVDAG_RESULT_COUNT_] = {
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
    if ((unsigned)r >= SVDAG_RESULT_COUNT_ || !names[r]) return "unknown result";
    return names[r];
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
