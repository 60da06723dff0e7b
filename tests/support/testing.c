#include "test_util.h"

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
