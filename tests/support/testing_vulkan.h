/* The main of a test on a Vulkan device (tests/gpu, tests/sg): the device
 * the environment pins (lavapipe under CTest, tests/README.md) with the
 * validation layer on; exit 77 without a device, and a failure when the
 * layer reported anything, whatever the tests said. Header only: the tests
 * that include it link svdag_gpu, which svdag_testing does not. */
#ifndef SVDAG_TESTING_VULKAN_H
#define SVDAG_TESTING_VULKAN_H

#include "svdag_gpu.h"
#include "svdag_testing.h"

/* Creates the device into *gpu, runs test_main, destroys the device. */
static inline int test_vulkan_main(int argc, char **argv, const test_case *tests, size_t count,
                                   svdag_gpu **gpu) {
    svdag_gpu_options o;
    svdag_gpu_options_init(&o);
    o.validation = 1;
    char message[512];
    svdag_result s = svdag_gpu_create(&o, gpu, message, sizeof message);
    if (s == SVDAG_GPU_ERR_NO_DEVICE) {
        printf("SKIP: %s\n", message);
        return 77;
    }
    if (s) {
        fprintf(stderr, "svdag_gpu_create: %s: %s\n", svdag_result_string(s), message);
        return 1;
    }
    int status = test_main(argc, argv, tests, count);
    uint32_t messages = svdag_gpu_validation_count(*gpu);
    svdag_gpu_destroy(*gpu);
    *gpu = NULL;
    if (messages) {
        fprintf(stderr, "FAIL: the validation layer reported %u messages\n", messages);
        return 1;
    }
    return status;
}

#endif
