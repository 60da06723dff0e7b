/* The stb image reader and writer (third-party, single-header) compiled
 * once for bench_colors: TGA files exchanged with the astcenc CLI. */
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_TGA
#include <stb/stb_image.h>
