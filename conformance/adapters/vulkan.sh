#!/bin/sh
# The Vulkan GLSL decoders as a conformance decoder (PROTOCOL.md): a thin
# wrapper over vulkan_decoder (vulkan_decoder.c), on lavapipe by default and
# always under the Khronos validation layer (any message it reports fails
# the run).
#
#   vulkan.sh --profiles
#   vulkan.sh FILE QUERIES OUT
#
# Environment: SVDAG_VULKAN_DECODER, the vulkan_decoder program, or
# SVDAG_BUILD_DIR, the build folder holding conformance/vulkan_decoder (the
# CTest test passes it); SVDAG_GPU_DEVICE, its --device (lavapipe by
# default; "any" for a real GPU). Exits 77 (unavailable) when the program
# or a Vulkan device is missing, so the harness skips rather than fails.
decoder=${SVDAG_VULKAN_DECODER:-${SVDAG_BUILD_DIR:+$SVDAG_BUILD_DIR/conformance/vulkan_decoder}}
# In a sanitizer build: the Vulkan loader unloads the driver (Mesa, LLVM)
# with allocations it never frees, which LeakSanitizer would report as our
# leak. Our own code is leak-checked by the tests that do not load Vulkan.
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
device=${SVDAG_GPU_DEVICE:-lavapipe}
if [ -z "$decoder" ] || [ ! -x "$decoder" ]; then
    echo "vulkan.sh: no vulkan_decoder (set SVDAG_VULKAN_DECODER or SVDAG_BUILD_DIR)" >&2
    exit 77
fi
exec "$decoder" --device "$device" --validation "$@"
