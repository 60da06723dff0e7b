/* svdag::sg from the install: an environment map made in memory (a bright
 * upper half over a dark lower one, +y up) and its radiance both ways. */
#include "consumer_util.h"

#include <svdag_sg_pipeline.h>

int main(void) {
    enum {
        width = 8,
        height = 4
    };
    float rgb[width * height * 3];
    for (int i = 0; i < width * height * 3; ++i) {
        rgb[i] = i / 3 / width < height / 2 ? 2.0f : 0.1f;
    }
    svdag_sg_env *env = NULL;
    svdag_error error = {0};
    svdag_sg_env_options options;
    svdag_sg_env_options_init(&options); /* sized by the installed header */
    options.intensity = 1.0f;
    svdag_result result = svdag_sg_env_create(width, height, rgb, &options, &env, &error);
    if (result != SVDAG_OK) { return consumer_report("svdag_sg_env_create", result, &error); }
    svdag_sg_env_info info;
    svdag_sg_env_get_info(env, &info);
    float up[3], down[3];
    const float up_direction[3] = {0, 1, 0}, down_direction[3] = {0, -1, 0};
    svdag_sg_env_radiance(env, up_direction, up);
    svdag_sg_env_radiance(env, down_direction, down);
    int failed = info.width != width || info.height != height || !(up[0] > down[0]);
    if (failed) {
        fprintf(stderr, "environment %ux%u, radiance up %g, down %g\n", info.width, info.height,
                up[0], down[0]);
    }
    svdag_sg_env_destroy(env);
    printf("svdag sg consumer: %s\n", failed ? "FAILED" : "ok");
    return failed;
}
