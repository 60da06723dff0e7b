/* What opening a file costs in memory (issue 13 item 4): the peak of the
 * reader's heap while svdag_reader_open_file runs, against what the reader
 * holds once open and against the file, through a counting allocator.
 *   bench_open FILE...
 * One line per file and mode ("everything at open", "streams on first
 * use"); zstd's own context (about 100 KiB) is outside the allocator. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "svdag.h"

typedef struct counting {
    size_t live, peak;
} counting;

static void *count_alloc(void *user, size_t size) {
    counting *c = user;
    size_t *p = malloc(size + sizeof(size_t) * 2);
    if (!p) return NULL;
    p[0] = size;
    c->live += size;
    if (c->live > c->peak) c->peak = c->live;
    return p + 2;
}

static void count_free(void *user, void *ptr, size_t size) {
    counting *c = user;
    size_t *p = (size_t *)ptr - 2;
    (void)size;
    c->live -= p[0];
    free(p);
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: bench_open FILE...\n");
        return 1;
    }
    for (int f = 1; f < argc; f++) {
        for (int eager = 1; eager >= 0; eager--) {
            counting c = {0, 0};
            svdag_read_options o = {.struct_size = sizeof o};
            o.allocator.alloc = count_alloc;
            o.allocator.free = count_free;
            o.allocator.user = &c;
            o.decode_optional_at_open = eager;
            o.max_expansion = UINT32_MAX; /* the bench measures, it does not defend */
            svdag_reader *r = NULL;
            svdag_error e;
            if (svdag_reader_open_file(argv[f], &o, &r, &e) != SVDAG_OK) {
                fprintf(stderr, "bench_open: %s: %s\n", argv[f], e.message);
                return 1;
            }
            svdag_info info = {.struct_size = sizeof info};
            svdag_reader_info(r, &info);
            uint64_t held = 0, decoded = 0;
            for (uint32_t i = 0; i < info.section_count; i++) {
                svdag_section_info s = {.struct_size = sizeof s};
                svdag_reader_section(r, i, &s);
                held += s.decoded ? s.decoded_length : s.stored_length;
                decoded += s.decoded_length;
            }
            printf("open_file %s (%s): file %llu bytes, decoded %llu, held %llu, peak heap %zu "
                   "= %.3fx held, %.3fx decoded, %.2fx the file; after open %zu\n",
                   argv[f], eager ? "everything at open" : "streams on first use",
                   (unsigned long long)info.file_size, (unsigned long long)decoded,
                   (unsigned long long)held, c.peak, (double)c.peak / (double)held,
                   (double)c.peak / (double)decoded, (double)c.peak / (double)info.file_size,
                   c.live);
            svdag_reader_close(r);
        }
    }
    return 0;
}
