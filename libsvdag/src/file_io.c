/* File access: atomic writes (a temporary file beside the target, fsync,
 * rename; a failure at any step leaves whatever was at the path before
 * untouched) and reads that refuse anything but a regular file. */
#include "internal.h"

#include <errno.h>
#include <fcntl.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

/* Creates path.tmp.XXXXXXXX with O_EXCL. The mode is 0666 and the kernel
 * applies the umask itself: mkstemp would create 0600 and need the umask
 * to fix that, and reading the umask means setting it, process-wide, which
 * races with every other thread creating files. */
static int create_temporary(const char *path, char *tmp, size_t tmp_size) {
    static atomic_uint counter;
    struct timespec now;
    clock_gettime(CLOCK_REALTIME, &now);
    uint64_t seed = (uint64_t)now.tv_nsec ^ ((uint64_t)now.tv_sec << 30) ^
                    ((uint64_t)getpid() << 16) ^ (uint64_t)(uintptr_t)tmp;
    for (int attempt = 0; attempt < 64; attempt++) {
        uint64_t x = seed + atomic_fetch_add(&counter, 1) * 0x9E3779B97F4A7C15ull;
        x ^= x >> 31;
        x *= 0xBF58476D1CE4E5B9ull;
        x ^= x >> 29;
        snprintf(tmp, tmp_size, "%s.tmp.%08x", path, (unsigned)(x & 0xFFFFFFFFu));
        int fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd >= 0 || errno != EEXIST) return fd;
    }
    errno = EEXIST;
    return -1;
}

svdag_result svdag_write_file_atomic(const char *path, const void *data, size_t size,
                                     svdag_error *err) {
    size_t n = strlen(path);
    size_t tmp_size = n + 16;
    char *tmp = malloc(tmp_size);
    if (!tmp) return svdag_fail(err, SVDAG_ERR_OUT_OF_MEMORY, NULL, UINT64_MAX, "out of memory");
    int fd = create_temporary(path, tmp, tmp_size);
    if (fd < 0) {
        svdag_result r =
            svdag_fail(err, SVDAG_ERR_IO, NULL, UINT64_MAX,
                       "cannot create temporary file for %s: %s", path, strerror(errno));
        free(tmp);
        return r;
    }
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
fail : {
    int e = errno;
    if (fd >= 0) close(fd);
    unlink(tmp);
    free(tmp);
    return svdag_fail(err, SVDAG_ERR_IO, NULL, UINT64_MAX, "cannot write %s: %s", path,
                      strerror(e));
}
}

static const char *file_kind(mode_t mode) {
    if (S_ISDIR(mode)) return "a directory";
    if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
    if (S_ISSOCK(mode)) return "a socket";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    return "not a regular file";
}

svdag_result svdag_file_open_regular(const char *path, int *out_fd, uint64_t *out_size,
                                     svdag_error *err) {
    /* O_NONBLOCK: opening a FIFO for reading otherwise waits for a writer,
     * forever if none comes; the type is checked before anything is read. */
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0)
        return svdag_fail(err, SVDAG_ERR_IO, NULL, UINT64_MAX, "cannot open %s: %s", path,
                          strerror(errno));
    struct stat st;
    if (fstat(fd, &st) != 0) {
        int e = errno;
        close(fd);
        return svdag_fail(err, SVDAG_ERR_IO, NULL, UINT64_MAX, "cannot stat %s: %s", path,
                          strerror(e));
    }
    if (!S_ISREG(st.st_mode)) {
        close(fd);
        return svdag_fail(err, SVDAG_ERR_IO, NULL, UINT64_MAX,
                          "%s is %s; svdag files are read from regular files only", path,
                          file_kind(st.st_mode));
    }
    int flags = fcntl(fd, F_GETFL);
    if (flags >= 0) (void)fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
    *out_fd = fd;
    *out_size = st.st_size > 0 ? (uint64_t)st.st_size : 0;
    return SVDAG_OK;
}

svdag_result svdag_file_read_at(int fd, uint64_t offset, void *buffer, size_t length,
                                const char *path, svdag_error *err) {
    uint8_t *p = buffer;
    while (length > 0) {
        ssize_t n = pread(fd, p, length, (off_t)offset);
        if (n < 0) {
            if (errno == EINTR) continue;
            return svdag_fail(err, SVDAG_ERR_IO, NULL, UINT64_MAX, "cannot read %s: %s", path,
                              strerror(errno));
        }
        if (n == 0)
            return svdag_fail(err, SVDAG_ERR_IO, NULL, offset,
                              "%s became shorter while it was read (changed by another "
                              "program?)",
                              path);
        p += n;
        offset += (uint64_t)n;
        length -= (size_t)n;
    }
    return SVDAG_OK;
}
