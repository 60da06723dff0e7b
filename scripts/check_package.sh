#!/usr/bin/env bash
# Installs a configured and built svdag tree into <build>/stage and builds
# tests/consumer against that staged install twice, as a user would: once
# with find_package(svdag CONFIG) and once with pkg-config. Runs both.
#   scripts/check_package.sh <build-dir>
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
build="$(cd "$1" && pwd)"
stage="$build/stage"
consumer="$root/tests/consumer"

# Runs a command silently, showing its output only when it fails.
quiet() {
    local log
    log="$(mktemp)"
    if ! "$@" >"$log" 2>&1; then
        cat "$log" >&2
        rm -f "$log"
        echo "FAIL: $*" >&2
        return 1
    fi
    rm -f "$log"
}

rm -rf "$stage" "$build/consumer-cmake" "$build/consumer-pkgconfig"
quiet cmake --install "$build" --prefix "$stage"

echo "== consumer via find_package(svdag CONFIG) against $stage"
quiet cmake -S "$consumer" -B "$build/consumer-cmake" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_PREFIX_PATH="$stage"
found_dir="$(sed -n 's/^svdag_DIR:[A-Z]*=//p' "$build/consumer-cmake/CMakeCache.txt")"
case "$found_dir" in
    "$stage"/*) ;;
    *) echo "FAIL: find_package picked svdag from $found_dir, not the stage" >&2; exit 1 ;;
esac
quiet cmake --build "$build/consumer-cmake"
"$build/consumer-cmake/svdag_consumer"

echo "== consumer via pkg-config against $stage"
pc_file="$(find "$stage" -name svdag.pc -path '*/pkgconfig/*' | head -n 1)"
if [ -z "$pc_file" ]; then
    echo "FAIL: no svdag.pc under $stage" >&2
    exit 1
fi
export PKG_CONFIG_PATH="$(dirname "$pc_file")${PKG_CONFIG_PATH:+:$PKG_CONFIG_PATH}"
libdir="$(pkg-config --variable=libdir svdag)"
static=()
if ! ls "$libdir"/libsvdag.so >/dev/null 2>&1; then
    static=(--static)
fi
mkdir -p "$build/consumer-pkgconfig"
# shellcheck disable=SC2046 # pkg-config output is a list of words by design
cc -std=c11 -O2 -Wall -Wextra -Werror "$consumer/main.c" \
    -o "$build/consumer-pkgconfig/svdag_consumer" \
    $(pkg-config "${static[@]}" --cflags --libs svdag) -Wl,-rpath,"$libdir"
"$build/consumer-pkgconfig/svdag_consumer"

echo "package check passed ($([ ${#static[@]} -eq 0 ] && echo shared || echo static) libsvdag)"
