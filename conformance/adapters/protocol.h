/*
 * protocol.h - the parts of the conformance protocol (conformance/PROTOCOL.md)
 * that every C adapter needs the same way: reading the query file, parsing
 * the query arguments, the error-class tokens, the answers that are not
 * results, the read limits, and the text of the info, part and meta answers.
 * The reference adapter (ref_decoder.c), the Vulkan adapter
 * (vulkan_decoder.c) and the vector generator (tools/gen_vectors.c) share
 * it, so they cannot disagree on a token.
 */
#ifndef SVDAG_CONFORMANCE_PROTOCOL_H
#define SVDAG_CONFORMANCE_PROTOCOL_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "svdag.h"

#define CONFORMANCE_QUERIES_HEADER "svdag-conformance-queries 1"
#define CONFORMANCE_RESULTS_HEADER "svdag-conformance-results 1"
#define CONFORMANCE_MAX_TOKENS 16

/* The error-class token of a result (PROTOCOL.md 4.3, spec 12.1): the class
 * id for a verdict on the file, and for the other failures the lowercased
 * name of the svdag_result without SVDAG_ERR_. */
const char *conformance_class_token(svdag_result r);

/* The answer of a result that is not an error of the file (PROTOCOL.md
 * 4.2): "none", "not_available" or "no_attributes"; NULL for the others. */
const char *conformance_failure_answer(svdag_result r);

/* Unsigned decimals (PROTOCOL.md 3): no sign, no other characters. */
int conformance_parse_u64(const char *s, uint64_t *out);
int conformance_parse_u32(const char *s, uint32_t *out);
/* count u32 values from tok[0]. */
int conformance_parse_values(char **tok, int count, uint32_t *out);

/* A STREAM token: "raw", "legacy-ib", "fixed-ia" or "native", a colon, the
 * section param. */
typedef struct conformance_stream {
    svdag_color_codec codec;
    uint32_t param;
} conformance_stream;
int conformance_parse_stream(const char *s, conformance_stream *out);

/* `limit NAME VALUE`: sets the limit NAME of l; 0 for an unknown name or a
 * value that is not a number. */
int conformance_set_limit(svdag_read_options *l, const char *name, const char *value);

/* The text of an answer, without the line end, into buf (size bytes). */
void conformance_info_answer(const svdag_info *i, char *buf, size_t size);
void conformance_part_answer(const svdag_part_info *p, char *buf, size_t size);
/* `value LEN HEX` of a metadata value: malloc'd, NULL when out of memory. */
char *conformance_meta_answer(const char *value, size_t length);

/* Feeds the first n bytes of file to a streaming reader in pieces of
 * growing size (1, 4, 13, ...), so that sections complete both inside a
 * piece and at its end; returns the first failure. */
svdag_result conformance_feed_prefix(svdag_reader *r, const uint8_t *file, uint64_t n,
                                     svdag_error *e);

/* Reads the query file: checks its first line, then calls run for each
 * query line with its tokens (comments and empty lines skipped). run
 * returns 1 when it handled the query, 0 when the line cannot be parsed,
 * and a negative value to stop. Returns 0 when every line was run, 1 when
 * the file or a line cannot be parsed (message says which), 2 on an I/O
 * error, or run's negative value. */
int conformance_read_queries(const char *path, int (*run)(void *user, char **tok, int n),
                             void *user, char *message, size_t message_size);

/* Reads a whole file into a malloc'd buffer; NULL on failure (errno set). */
uint8_t *conformance_read_file(const char *path, size_t *out_size);

#endif
