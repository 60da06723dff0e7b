/* svdag::gpu from the install: when a Vulkan device exists (Mesa's
 * lavapipe is enough), uploads a small DAG and asks the query shader for a
 * set and an empty voxel. Without a device it says so and succeeds: the
 * library linked and answered. */
#include "consumer_util.h"

#include <svdag_gpu.h>
#include <svdag_gpu_image.h>

static int query(svdag_gpu *gpu, const void *data, size_t size) {
    svdag_reader *reader = NULL;
    svdag_error error = {0};
    svdag_result result = svdag_reader_open_memory(data, size, NULL, &reader, &error);
    if (result != SVDAG_OK) { return consumer_report("svdag_reader_open_memory", result, &error); }
    svdag_gpu_image image = {0};
    result = svdag_gpu_image_build(reader, data, size, &image, &error);
    svdag_reader_close(reader);
    if (result != SVDAG_OK) { return consumer_report("svdag_gpu_image_build", result, &error); }
    svdag_gpu_buffer *buffer = NULL;
    svdag_result status = svdag_gpu_upload(gpu, image.data, image.size, &buffer);
    int failed = 0;
    if (status == SVDAG_OK) {
        const uint32_t level = SVDAG_GPU_LEVEL_VOXEL << 24;
        const svdag_gpu_query queries[2] = {{1, 2, 3, level}, {7, 7, 7, level}};
        svdag_gpu_query_result results[2];
        svdag_gpu_stream no_stream = {0, 0};
        status = svdag_gpu_run_queries(gpu, buffer, no_stream, queries, 2, results, NULL);
        if (status == SVDAG_OK &&
            (!(results[0].flags & SVDAG_GPU_FOUND) || (results[1].flags & SVDAG_GPU_FOUND))) {
            fprintf(stderr, "the GPU found (1,2,3): %u, (7,7,7): %u\n",
                    results[0].flags & SVDAG_GPU_FOUND, results[1].flags & SVDAG_GPU_FOUND);
            failed = 1;
        }
    }
    if (status != SVDAG_OK) {
        fprintf(stderr, "GPU: %s: %s\n", svdag_result_string(status), svdag_gpu_message(gpu));
        failed = 1;
    }
    svdag_gpu_buffer_destroy(buffer);
    svdag_gpu_image_free(&image);
    return failed;
}

int main(void) {
    svdag_gpu_options options;
    svdag_gpu_options_init(&options);
    options.device = SVDAG_GPU_DEVICE_LAVAPIPE;
    svdag_gpu *gpu = NULL;
    char message[512] = "";
    svdag_result status = svdag_gpu_create(&options, &gpu, message, sizeof message);
    if (status == SVDAG_GPU_ERR_NO_DEVICE) {
        printf("svdag gpu consumer: skipped, no Vulkan device (%s)\n", message);
        return 0;
    }
    if (status != SVDAG_OK) {
        fprintf(stderr, "svdag_gpu_create: %s: %s\n", svdag_result_string(status), message);
        return 1;
    }
    svdag_builder *builder = NULL;
    svdag_error error = {0};
    void *data = NULL;
    size_t size = 0;
    svdag_result result = consumer_builder(&builder);
    if (result == SVDAG_OK) {
        result = svdag_builder_write_memory(builder, NULL, &data, &size, &error);
    }
    svdag_builder_destroy(builder);
    int failed = result != SVDAG_OK ? consumer_report("writing the DAG", result, &error)
                                    : query(gpu, data, size);
    printf("svdag gpu consumer on %s: %s\n", svdag_gpu_device_name(gpu), failed ? "FAILED" : "ok");
    svdag_buffer_free(NULL, data, size);
    svdag_gpu_destroy(gpu);
    return failed;
}
