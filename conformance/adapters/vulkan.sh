#!/bin/sh
# The Vulkan GLSL decoders as a conformance decoder (PROTOCOL.md): a thin
# wrapper over `svdag gpu query`, on lavapipe by default and always under
# the Khronos validation layer (any message it reports fails the run).
#
#   vulkan.sh --profiles
#   vulkan.sh FILE QUERIES OUT
#
# Environment: SVDAG_TOOL, the svdag program, or SVDAG_BUILD_DIR, the build
# folder holding tools/svdag (the CTest test passes it); SVDAG_GPU_DEVICE,
# the --device of svdag gpu (lavapipe by default; "any" for a real GPU).
# Exits 77 (unavailable) when the tool, its gpu command or a Vulkan device
# is missing, so the harness skips rather than fails.
tool=${SVDAG_TOOL:-${SVDAG_BUILD_DIR:+$SVDAG_BUILD_DIR/tools/svdag}}
# In a sanitizer build: the Vulkan loader unloads the driver (Mesa, LLVM)
# with allocations it never frees, which LeakSanitizer would report as our
# leak. Our own code is leak-checked by the tests that do not load Vulkan.
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
device=${SVDAG_GPU_DEVICE:-lavapipe}
if [ -z "$tool" ] || [ ! -x "$tool" ]; then
    echo "vulkan.sh: no svdag tool (set SVDAG_TOOL or SVDAG_BUILD_DIR)" >&2
    exit 77
fi
if [ "$1" = "--profiles" ]; then
    if ! reason=$("$tool" gpu info --device "$device" --validation 2>&1 >/dev/null); then
        echo "vulkan.sh: no usable Vulkan device: $reason" >&2
        exit 77
    fi
    exec "$tool" gpu query --profiles
fi
exec "$tool" gpu query --device "$device" --validation "$@"
