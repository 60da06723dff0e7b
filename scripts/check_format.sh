#!/usr/bin/env bash
# Fails when a tracked C, C++ or shared C/GLSL header differs from what
# clang-format makes of it under the tree's .clang-format. With --fix it
# rewrites them instead. Run from anywhere; it formats the tree it lives in.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
formatter="${CLANG_FORMAT:-clang-format-14}"
if ! command -v "$formatter" >/dev/null 2>&1; then
    echo "check_format: $formatter not found (scripts/packages.txt lists clang-format-14)" >&2
    exit 2
fi
cd "$root"
# git knows which files belong to the tree; a tarball without .git checks
# every source file below the folders we own.
if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
    mapfile -t files < <(git ls-files '*.c' '*.h' '*.cpp' '*.hpp')
else
    mapfile -t files < <(find libsvdag converters gpu tools bindings conformance bench tests fuzz shaders \
        -path bindings/js/node_modules -prune -o \
        \( -name '*.c' -o -name '*.h' -o -name '*.cpp' -o -name '*.hpp' \) -print)
fi
if [ "${1:-}" = "--fix" ]; then
    "$formatter" -i "${files[@]}"
    exit 0
fi
bad=0
for f in "${files[@]}"; do
    if ! "$formatter" "$f" | cmp -s - "$f"; then
        echo "not formatted: $f (scripts/check_format.sh --fix)"
        bad=1
    fi
done
if [ "$bad" -eq 0 ]; then echo "check_format: ${#files[@]} files formatted"; fi
exit "$bad"
