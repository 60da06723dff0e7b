/* The fuzz targets of the file-based importers (mesh, NanoVDB, OpenVDB)
 * hand the input to the public API as a file: a private one in /dev/shm
 * (or TMPDIR), written again for every input, so no disk is touched. */
#ifndef SVDAG_FUZZ_INPUT_FILE_H
#define SVDAG_FUZZ_INPUT_FILE_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* Writes data to "<dir>/svdag-fuzz-<pid>-<tag><extension>" and returns the
 * path (static storage), or NULL when it cannot be written. */
static inline const char *fuzz_input_file(const char *tag, const char *extension,
                                          const uint8_t *data, size_t size) {
    static char path[512];
    const char *dir =
        access("/dev/shm", W_OK) == 0 ? "/dev/shm" : (getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    FILE *f;
    snprintf(path, sizeof path, "%s/svdag-fuzz-%ld-%s%s", dir, (long)getpid(), tag, extension);
    f = fopen(path, "wb");
    if (!f) return NULL;
    if (size && fwrite(data, 1, size, f) != size) {
        fclose(f);
        return NULL;
    }
    if (fclose(f) != 0) return NULL;
    return path;
}

#endif
