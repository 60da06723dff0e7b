#include "svdag_testing.h"

#include <dirent.h>

int test_failures;

int test_main(int argc, char **argv, const test_case *tests, size_t count) {
    int ran = 0, failed = 0;
    for (size_t i = 0; i < count; i++) {
        if (argc > 1 && strcmp(argv[1], tests[i].name) != 0) continue;
        int before = test_failures;
        tests[i].fn();
        ran++;
        if (test_failures != before) {
            failed++;
            printf("FAIL %s\n", tests[i].name);
        } else {
            printf("ok   %s\n", tests[i].name);
        }
    }
    if (ran == 0) {
        fprintf(stderr, "no test named %s\n", argc > 1 ? argv[1] : "(any)");
        return 2;
    }
    printf("%d passed, %d failed\n", ran - failed, failed);
    return failed ? 1 : 0;
}

int test_run_all(const test_case *tests, size_t count) {
    char *none[] = {NULL};
    return test_main(1, none, tests, count);
}

void *test_build_file(const svdag_builder_options *o, const uint32_t *xyz, const uint8_t *rgb,
                      size_t count, size_t *out_size) {
    svdag_builder *b = NULL;
    if (svdag_builder_create(o, &b) != SVDAG_OK) return NULL;
    void *data = NULL;
    if (svdag_builder_add_voxels(b, 0, xyz, rgb, count) == SVDAG_OK)
        svdag_builder_write_memory(b, NULL, &data, out_size, NULL);
    svdag_builder_destroy(b);
    return data;
}

uint32_t *test_clustered_voxels(uint64_t *seed, uint32_t depth, size_t n, size_t cluster) {
    uint32_t *xyz = calloc(n ? 3 * n : 3, 4);
    uint32_t size = 1u << depth, cx = 0, cy = 0, cz = 0;
    for (size_t i = 0; i < n; i++) {
        if (i % cluster == 0) {
            cx = (uint32_t)(test_rand(seed) % size);
            cy = (uint32_t)(test_rand(seed) % size);
            cz = (uint32_t)(test_rand(seed) % size);
        }
        uint32_t spread = size < 8 ? size : 8;
        xyz[3 * i] = (cx + (uint32_t)(test_rand(seed) % spread)) % size;
        xyz[3 * i + 1] = (cy + (uint32_t)(test_rand(seed) % spread)) % size;
        xyz[3 * i + 2] = (cz + (uint32_t)(test_rand(seed) % spread)) % size;
    }
    return xyz;
}

int test_collect_voxels(void *user, const uint32_t *xyz, const uint64_t *index, size_t count) {
    test_voxel_list *l = user;
    if (l->n + count > l->cap) {
        l->cap = 2 * (l->n + count);
        l->xyz = realloc(l->xyz, l->cap * 3 * sizeof *l->xyz);
        l->index = realloc(l->index, l->cap * sizeof *l->index);
    }
    memcpy(l->xyz + 3 * l->n, xyz, count * 3 * sizeof *xyz);
    for (size_t i = 0; i < count; i++) l->index[l->n + i] = index ? index[i] : 0;
    l->n += count;
    return 0;
}

void test_voxel_list_free(test_voxel_list *l) {
    free(l->xyz);
    free(l->index);
    memset(l, 0, sizeof *l);
}

uint8_t *test_read_file(const char *path, size_t *out_size) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    uint8_t *data = NULL;
    size_t size = 0, capacity = 0;
    for (;;) {
        if (size == capacity) {
            capacity = capacity ? capacity * 2 : 65536;
            uint8_t *grown = realloc(data, capacity + 1);
            if (!grown) {
                free(data);
                fclose(f);
                return NULL;
            }
            data = grown;
        }
        size_t n = fread(data + size, 1, capacity - size, f);
        size += n;
        if (n == 0) break;
    }
    int failed = ferror(f);
    fclose(f);
    if (failed) {
        free(data);
        return NULL;
    }
    data[size] = 0; /* room kept by the + 1: the bytes read as a C string too */
    if (out_size) *out_size = size;
    return data;
}

int test_for_each_file(const char *dir, const char *suffix,
                       void (*fn)(void *user, const char *path, const char *name), void *user) {
    DIR *d = opendir(dir);
    if (!d) return -1;
    size_t suffix_length = strlen(suffix);
    int files = 0;
    struct dirent *ent;
    while ((ent = readdir(d))) {
        size_t len = strlen(ent->d_name);
        if (len <= suffix_length || strcmp(ent->d_name + len - suffix_length, suffix)) continue;
        char path[4096];
        snprintf(path, sizeof path, "%s/%s", dir, ent->d_name);
        fn(user, path, ent->d_name);
        files++;
    }
    closedir(d);
    return files;
}

int test_skip_without_shared_data(const char *dir) {
    DIR *d = opendir(dir);
    if (d) {
        closedir(d);
        return 0;
    }
    printf("SKIP: %s is absent (the shared test data sits beside the repository)\n", dir);
    return 77;
}
