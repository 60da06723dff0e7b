/* Atomic file writes: a temporary file beside the target, fsync, rename. A
 * failure at any step leaves whatever was at the path before untouched. */
#include "internal.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

svdag_result svdag_write_file_atomic(const char *path, const void *data, size_t size,
                                     svdag_error *err) {
    size_t n = strlen(path);
    char *tmp = malloc(n + 16);
    if (!tmp) return svdag_fail(err, SVDAG_ERR_OUT_OF_MEMORY, NULL, UINT64_MAX, "out of memory");
    memcpy(tmp, path, n);
    memcpy(tmp + n, ".tmp.XXXXXX", 12);
    int fd = mkstemp(tmp);
    if (fd < 0) {
        svdag_result r = svdag_fail(err, SVDAG_ERR_IO, NULL, UINT64_MAX,
                                    "cannot create temporary file for %s: %s", path,
                                    strerror(errno));
        free(tmp);
        return r;
    }
    /* mkstemp creates 0600; give the file the usual permissions. */
    mode_t mask = umask(0);
    umask(mask);
    (void)fchmod(fd, 0666 & ~mask);
    const uint8_t *p = data;
    size_t left = size;
    while (left > 0) {
        ssize_t w = write(fd, p, left);
        if (w < 0) {
            if (errno == EINTR) continue;
            goto fail;
        }
        p += w;
        left -= (size_t)w;
    }
    if (fsync(fd) != 0) goto fail;
    if (close(fd) != 0) {
        fd = -1;
        goto fail;
    }
    fd = -1;
    if (rename(tmp, path) != 0) goto fail;
    free(tmp);
    return SVDAG_OK;
fail: {
    int e = errno;
    if (fd >= 0) close(fd);
    unlink(tmp);
    free(tmp);
    return svdag_fail(err, SVDAG_ERR_IO, NULL, UINT64_MAX, "cannot write %s: %s", path,
                      strerror(e));
}
}
