/* The error-class tokens of the conformance protocol (PROTOCOL.md 4.3):
 * the svdag_result names of svdag.h without SVDAG_ERR_, lowercased. Shared
 * by the reference adapter, which prints them, and the vector generator,
 * which writes them as expected answers. */
#ifndef SVDAG_CONFORMANCE_CLASS_TOKENS_H
#define SVDAG_CONFORMANCE_CLASS_TOKENS_H

#include "svdag.h"

static inline const char *conformance_class_token(svdag_result r) {
    switch (r) {
    case SVDAG_OK: return "ok";
    case SVDAG_ERR_INVALID_ARGUMENT: return "invalid_argument";
    case SVDAG_ERR_OUT_OF_MEMORY: return "out_of_memory";
    case SVDAG_ERR_IO: return "io";
    case SVDAG_ERR_NOT_SVDAG: return "not_svdag";
    case SVDAG_ERR_TRANSFER_DAMAGE: return "transfer_damage";
    case SVDAG_ERR_UNSUPPORTED_VERSION: return "unsupported_version";
    case SVDAG_ERR_UNSUPPORTED_FEATURE: return "unsupported_feature";
    case SVDAG_ERR_UNKNOWN_REQUIRED_SECTION: return "unknown_required_section";
    case SVDAG_ERR_TRUNCATED: return "truncated";
    case SVDAG_ERR_CHECKSUM: return "checksum";
    case SVDAG_ERR_OUT_OF_BOUNDS: return "out_of_bounds";
    case SVDAG_ERR_LIMIT_EXCEEDED: return "limit_exceeded";
    case SVDAG_ERR_MALFORMED: return "malformed";
    case SVDAG_ERR_BAD_POINTER: return "bad_pointer";
    case SVDAG_ERR_EMPTY_NODE: return "empty_node";
    case SVDAG_ERR_COUNTER_MISMATCH: return "counter_mismatch";
    case SVDAG_ERR_CODEC: return "codec";
    case SVDAG_ERR_UNSUPPORTED_CODEC: return "unsupported_codec";
    case SVDAG_ERR_NOT_AVAILABLE: return "not_available";
    case SVDAG_ERR_NOT_FOUND: return "not_found";
    case SVDAG_ERR_METADATA: return "metadata";
    case SVDAG_ERR_NO_ATTRIBUTES: return "no_attributes";
    default: return "unknown";
    }
}

#endif
