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
# One clang-format process for the whole tree: it names every file that
# would change (--dry-run), and fails when there is one (--Werror).
if "$formatter" --dry-run --Werror "${files[@]}" 2>/tmp/check_format.$$; then
    rm -f /tmp/check_format.$$
    echo "check_format: ${#files[@]} files formatted"
    exit 0
fi
grep -o '^[^:]*:[0-9]*:[0-9]*: error' /tmp/check_format.$$ | cut -d: -f1 | sort -u |
    sed 's/^/not formatted: /; s/$/ (scripts\/check_format.sh --fix)/'
rm -f /tmp/check_format.$$
exit 1
