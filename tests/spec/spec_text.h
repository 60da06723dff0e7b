/* Reading machine-readable parts out of spec/svdag-format.md, so that tests
 * compare the implementation with the text a third party reads rather than
 * with a copy of it. */
#ifndef SVDAG_SPEC_TEXT_H
#define SVDAG_SPEC_TEXT_H

#include <stddef.h>
#include <stdint.h>

/* Reads a whole text file; NULL when it cannot be read. free() the result. */
char *spec_read_text(const char *path, size_t *out_size);

/* Parses the ```svdag-hex block of the spec (format in spec section 13).
 * Returns the bytes (free()), or NULL with a message in error, e.g. when
 * a line's offset does not follow on from the line before. */
uint8_t *spec_parse_hex_block(const char *text, size_t *out_size, char *error, size_t error_size);

#define SPEC_TABLE_MAX_COLUMNS 16

/* A markdown table introduced by `<!-- table: NAME -->`: its body rows
 * (header and separator rows dropped), cells trimmed, backticks kept. */
typedef struct spec_table {
    size_t row_count, column_count;
    char ***cells; /* cells[row][column], SPEC_TABLE_MAX_COLUMNS per row,
                      NULL past the row's last cell */
} spec_table;

/* Returns 0 on success, -1 when there is no table of that name. */
int spec_find_table(const char *text, const char *name, spec_table *out_table);
void spec_table_free(spec_table *table);

#endif
