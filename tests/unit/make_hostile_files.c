/* Writes the small hostile files of hostile_files.h into a folder, for the
 * command-line tests and the fuzz corpus:
 *   make_hostile_files DIR
 * four_gib_streams.svdag   133 KB, four attribute streams of 1 GiB
 * stream_128_mib.svdag     ~20 KB, one attribute stream of 128 MiB
 * metadata_bomb.svdag      128 KB, metadata of 4 GiB that is not valid
 * undecodable_colors.svdag a valid file whose chunked colour stream cannot
 *                          be decoded: its chunk index has a section codec
 *                          no reader knows (the catalogue's
 *                          chunk_index_with_an_unknown_codec_is_skipped_with_its_stream)
 * With --fuzz-seeds, a small valid one for fuzz/corpus/fuzz_reader instead
 * (the fuzz target's limits refuse its streams on first use):
 * hostile_streams.svdag    two 16 MiB streams in about 2 KB */
#include "hostile_files.h"
#include "malformed_catalogue.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int write_file(const char *dir, const char *name, uint8_t *data, size_t size) {
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "wb");
    int ok = f && fwrite(data, 1, size, f) == size;
    if (f && fclose(f) != 0) ok = 0;
    free(data);
    if (!ok) fprintf(stderr, "make_hostile_files: cannot write %s\n", path);
    return ok ? 0 : 1;
}

int main(int argc, char **argv) {
    if (argc != 2 && !(argc == 3 && strcmp(argv[2], "--fuzz-seeds") == 0)) {
        fprintf(stderr, "usage: make_hostile_files DIR [--fuzz-seeds]\n");
        return 1;
    }
    size_t size = 0;
    int failed = 0;
    if (argc == 3) {
        uint8_t *s = hostile_cube_with_streams(8, 2, &size);
        return write_file(argv[1], "hostile_streams.svdag", s, size);
    }
    uint8_t *d = hostile_cube_with_streams(10, 4, &size);
    failed |= write_file(argv[1], "four_gib_streams.svdag", d, size);
    d = hostile_cube_with_streams(9, 1, &size);
    failed |= write_file(argv[1], "stream_128_mib.svdag", d, size);
    d = hostile_metadata_bomb((uint64_t)4 << 30, &size);
    failed |= write_file(argv[1], "metadata_bomb.svdag", d, size);
    svdag_read_options limits;
    const svdag_malformed_case *undecodable =
        svdag_malformed_find("chunk_index_with_an_unknown_codec_is_skipped_with_its_stream");
    d = undecodable ? svdag_malformed_make(undecodable, &size, &limits) : NULL;
    failed |= d ? write_file(argv[1], "undecodable_colors.svdag", d, size) : 1;
    return failed;
}
