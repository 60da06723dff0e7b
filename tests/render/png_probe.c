/* png_probe - prints pixels of a PNG for the render tests:
 *   png_probe FILE size          -> "W H"
 *   png_probe FILE X,Y [X,Y...]  -> "R G B" per pixel, one line each
 * Exit 0, or 2 when the file does not decode or a pixel is outside it. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#include <stb/stb_image.h>

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: png_probe FILE size | X,Y...\n");
        return 1;
    }
    int w, h, n;
    unsigned char *pixels = stbi_load(argv[1], &w, &h, &n, 3);
    if (!pixels) {
        fprintf(stderr, "png_probe: %s: %s\n", argv[1], stbi_failure_reason());
        return 2;
    }
    int code = 0;
    for (int i = 2; i < argc; i++) {
        if (strcmp(argv[i], "size") == 0) {
            printf("%d %d\n", w, h);
            continue;
        }
        int x, y;
        if (sscanf(argv[i], "%d,%d", &x, &y) != 2 || x < 0 || y < 0 || x >= w || y >= h) {
            fprintf(stderr, "png_probe: pixel '%s' is not inside %dx%d\n", argv[i], w, h);
            code = 2;
            continue;
        }
        const unsigned char *p = pixels + 3 * ((size_t)y * (size_t)w + (size_t)x);
        printf("%d %d %d\n", p[0], p[1], p[2]);
    }
    stbi_image_free(pixels);
    return code;
}
