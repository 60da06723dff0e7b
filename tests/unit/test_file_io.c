/* Files that are not what they seem (issue 11 items 2 and 9): FIFOs and
 * other non-regular files, files rewritten while a reader has them open,
 * and the permissions of written files while other threads create files. */
#define _POSIX_C_SOURCE 200809L
#include "svdag_testing.h"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

static char scratch[64];

static void make_scratch(void) {
    snprintf(scratch, sizeof scratch, "/tmp/svdag_file_io_XXXXXX");
    CHECK(mkdtemp(scratch) != NULL);
}

static void path_in_scratch(char *out, size_t size, const char *name) {
    snprintf(out, size, "%s/%s", scratch, name);
}

/* A colored scene with metadata, written with zstd sections. */
static svdag_builder *scene_builder(uint64_t seed) {
    size_t n = 5000;
    uint32_t *xyz = malloc(3 * n * sizeof *xyz);
    uint8_t *rgb = malloc(3 * n);
    for (size_t i = 0; i < n; i++) {
        for (int a = 0; a < 3; a++) xyz[3 * i + a] = (uint32_t)(test_rand(&seed) % 128);
        for (int c = 0; c < 3; c++) rgb[3 * i + c] = (uint8_t)test_rand(&seed);
    }
    svdag_builder_options o = {.struct_size = sizeof o};
    o.depth = 7;
    o.attribute = (svdag_attribute_format){3, SVDAG_CHANNEL_U8, SVDAG_SEMANTIC_COLOR_SRGB};
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(&o, &b), SVDAG_OK);
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, xyz, rgb, n), SVDAG_OK);
    CHECK_RESULT(svdag_builder_set_metadata(b, "note", "the first file"), SVDAG_OK);
    free(xyz);
    free(rgb);
    return b;
}

static void write_scene(const char *path, uint64_t seed) {
    svdag_builder *b = scene_builder(seed);
    svdag_write_options w = {.struct_size = sizeof w, .codec = SVDAG_CODEC_ZSTD};
    svdag_error e;
    CHECK_RESULT(svdag_builder_write_file(b, &w, path, &e), SVDAG_OK);
    svdag_builder_destroy(b);
}

/* Everything a reader answers, folded into one number. */
typedef struct digest {
    uint64_t sum, count;
    const svdag_reader *r;
} digest;

static int fold_voxels(void *user, const uint32_t *xyz, const uint64_t *index, size_t count) {
    digest *d = user;
    for (size_t i = 0; i < count; i++) {
        uint8_t rgb[3] = {0, 0, 0};
        CHECK_RESULT(svdag_reader_attribute(d->r, 0, index[i], rgb, 3), SVDAG_OK);
        d->sum = d->sum * 31 + xyz[3 * i] + 7 * xyz[3 * i + 1] + 13 * xyz[3 * i + 2] + rgb[0] +
                 rgb[1] * 3u + rgb[2] * 5u;
        d->count++;
    }
    return 0;
}

static uint64_t answers(const svdag_reader *r) {
    digest d = {0, 0, r};
    CHECK_RESULT(svdag_reader_foreach_voxel(r, 0, fold_voxels, &d), SVDAG_OK);
    const char *value = NULL;
    size_t length = 0;
    CHECK_RESULT(svdag_reader_metadata_get(r, "note", &value, &length), SVDAG_OK);
    for (size_t i = 0; value && i < length; i++) d.sum = d.sum * 31 + (uint8_t)value[i];
    return d.sum ^ d.count;
}

/* Issue 11 item 9: opening a FIFO blocked `svdag info` forever (open waits
 * for a writer). Every open path refuses it, a directory and a device at
 * once; an alarm fails the test instead of hanging it. */
static void non_regular_files_are_refused_at_once(void) {
    make_scratch();
    char fifo[128];
    path_in_scratch(fifo, sizeof fifo, "pipe.svdag");
    CHECK(mkfifo(fifo, 0600) == 0);
    const char *paths[] = {fifo, scratch, "/dev/zero"};
    alarm(20);
    for (size_t i = 0; i < sizeof paths / sizeof *paths; i++) {
        svdag_reader *r = NULL;
        svdag_error e;
        CHECK_RESULT(svdag_reader_open_file(paths[i], NULL, &r, &e), SVDAG_ERR_IO);
        CHECK(strstr(e.message, "regular file") != NULL);
        CHECK_RESULT(svdag_reader_open_mmap(paths[i], NULL, &r, &e), SVDAG_ERR_IO);
        CHECK_RESULT(svdag_validate_file(paths[i], NULL, NULL, NULL, NULL), SVDAG_ERR_IO);
        CHECK(r == NULL);
    }
    alarm(0);
    unlink(fifo);
    rmdir(scratch);
}

/* Issue 11 item 2: a reader from svdag_reader_open_file holds its own
 * copy, so another process truncating the file and rewriting it in place
 * (which crashed a mapped reader with SIGBUS) changes no answer, including
 * those of sections decoded only after the change. */
static void a_file_rewritten_after_open_changes_no_answer(void) {
    make_scratch();
    char path[128];
    path_in_scratch(path, sizeof path, "scene.svdag");
    write_scene(path, 1);
    svdag_reader *before = NULL, *r = NULL;
    svdag_error e;
    CHECK_RESULT(svdag_reader_open_file(path, NULL, &before, &e), SVDAG_OK);
    CHECK_RESULT(svdag_reader_open_file(path, NULL, &r, &e), SVDAG_OK);
    if (!before || !r) return;
    uint64_t expected = answers(before);
    struct stat st;
    CHECK(stat(path, &st) == 0);
    pid_t child = fork();
    if (child == 0) {
        /* Truncate, then fill the same bytes with garbage, in place. */
        int fd = open(path, O_WRONLY | O_TRUNC);
        if (fd < 0) _exit(1);
        uint8_t junk[4096];
        for (size_t i = 0; i < sizeof junk; i++) junk[i] = (uint8_t)(i * 151 + 7);
        for (off_t done = 0; done < st.st_size; done += (off_t)sizeof junk)
            if (write(fd, junk, sizeof junk) < 0) _exit(1);
        close(fd);
        _exit(0);
    }
    int status = 0;
    CHECK(child > 0 && waitpid(child, &status, 0) == child && WIFEXITED(status) &&
          WEXITSTATUS(status) == 0);
    /* The stream and the metadata were decoded after the change, on first
     * use: from the reader's copy. */
    CHECK_EQ_U64(answers(r), expected);
    CHECK_RESULT(svdag_reader_validate(r, &e), SVDAG_OK);
    svdag_reader_close(r);
    svdag_reader_close(before);
    /* And the changed file itself is refused, not trusted. */
    CHECK(svdag_reader_open_file(path, NULL, &r, &e) != SVDAG_OK);
    unlink(path);
    rmdir(scratch);
}

/* The svdag_reader_open_mmap contract: a file replaced by rename (as every
 * svdag writer does) leaves an open mapping intact. */
static void a_mapped_file_replaced_by_rename_keeps_its_answers(void) {
    make_scratch();
    char path[128];
    path_in_scratch(path, sizeof path, "scene.svdag");
    write_scene(path, 1);
    svdag_reader *r = NULL;
    svdag_error e;
    CHECK_RESULT(svdag_reader_open_mmap(path, NULL, &r, &e), SVDAG_OK);
    if (!r) return;
    uint64_t expected = answers(r);
    write_scene(path, 2); /* a different scene, by temporary file and rename */
    CHECK_EQ_U64(answers(r), expected);
    svdag_reader_close(r);
    unlink(path);
    rmdir(scratch);
}

/* Issue 11 item 9: the writer set the umask to 0 and back to read it, a
 * window in which any other thread's new file got mode 0666. Now the mode
 * comes from open(), and the umask is never touched. */
typedef struct creator {
    const char *dir;
    volatile int *stop;
    int wrong_modes, created;
    int umask_changes, polls; /* the process umask, as /proc shows it */
} creator;

/* The process umask without setting it: the Umask line of
 * /proc/self/status (Linux 4.7 and later); -1 when it cannot be read. */
static int current_umask(int status_fd) {
    char text[4096];
    ssize_t n = pread(status_fd, text, sizeof text - 1, 0);
    if (n <= 0) return -1;
    text[n] = '\0';
    const char *line = strstr(text, "Umask:");
    return line ? (int)strtol(line + 6, NULL, 8) : -1;
}

static void *watch_umask(void *arg) {
    creator *c = arg;
    int fd = open("/proc/self/status", O_RDONLY);
    while (fd >= 0 && !*c->stop) {
        int mask = current_umask(fd);
        if (mask < 0) break;
        c->polls++;
        if (mask != 027) c->umask_changes++;
    }
    if (fd >= 0) close(fd);
    return NULL;
}

static void *create_files(void *arg) {
    creator *c = arg;
    char path[160];
    for (int i = 0; !*c->stop && i < 100000; i++) {
        snprintf(path, sizeof path, "%s/other_%d", c->dir, i % 8);
        unlink(path);
        int fd = open(path, O_WRONLY | O_CREAT | O_EXCL, 0666);
        if (fd < 0) continue;
        struct stat st;
        if (fstat(fd, &st) == 0 && (st.st_mode & 0777) != 0640) c->wrong_modes++;
        c->created++;
        close(fd);
    }
    return NULL;
}

static void writes_leave_the_umask_alone(void) {
    /* On tmpfs where there is one, so that writes (fsync included) are
     * quick and many: each was a window for the other thread. */
    struct stat shm;
    snprintf(scratch, sizeof scratch, "%s/svdag_file_io_XXXXXX",
             stat("/dev/shm", &shm) == 0 && S_ISDIR(shm.st_mode) ? "/dev/shm" : "/tmp");
    CHECK(mkdtemp(scratch) != NULL);
    mode_t previous = umask(027);
    char path[128];
    path_in_scratch(path, sizeof path, "scene.svdag");
    volatile int stop = 0;
    creator c = {scratch, &stop, 0, 0, 0, 0};
    pthread_t thread, watcher;
    CHECK(pthread_create(&thread, NULL, create_files, &c) == 0);
    CHECK(pthread_create(&watcher, NULL, watch_umask, &c) == 0);
    svdag_builder *b = NULL;
    CHECK_RESULT(svdag_builder_create(NULL, &b), SVDAG_OK);
    const uint32_t one[3] = {1, 2, 3};
    CHECK_RESULT(svdag_builder_add_voxels(b, 0, one, NULL, 1), SVDAG_OK);
    svdag_error e;
    int writes = 0;
    double start = (double)clock() / CLOCKS_PER_SEC;
    for (; writes < 20000 && (double)clock() / CLOCKS_PER_SEC - start < 1.5; writes++)
        CHECK_RESULT(svdag_builder_write_file(b, NULL, path, &e), SVDAG_OK);
    svdag_builder_destroy(b);
    stop = 1;
    pthread_join(thread, NULL);
    pthread_join(watcher, NULL);
    struct stat st;
    CHECK(stat(path, &st) == 0 && (st.st_mode & 0777) == 0640);
    CHECK(umask(previous) == 027);
    printf("  %d files created beside %d writes, %d with a mode other than 0640; the umask "
           "read %d times, %d times not 027\n",
           c.created, writes, c.wrong_modes, c.polls, c.umask_changes);
    CHECK(c.created > 0);
    CHECK_EQ_U64(c.wrong_modes, 0);
    CHECK_EQ_U64(c.umask_changes, 0);
    char other[160];
    for (int i = 0; i < 8; i++) {
        snprintf(other, sizeof other, "%s/other_%d", scratch, i);
        unlink(other);
    }
    unlink(path);
    CHECK(rmdir(scratch) == 0); /* no temporary file left behind */
}

int main(int argc, char **argv) {
    static const test_case tests[] = {
        {"non_regular_files_are_refused_at_once", non_regular_files_are_refused_at_once},
        {"a_file_rewritten_after_open_changes_no_answer",
         a_file_rewritten_after_open_changes_no_answer},
        {"a_mapped_file_replaced_by_rename_keeps_its_answers",
         a_mapped_file_replaced_by_rename_keeps_its_answers},
        {"writes_leave_the_umask_alone", writes_leave_the_umask_alone},
    };
    return test_main(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
