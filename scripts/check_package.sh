#!/usr/bin/env bash
# Installs a configured and built svdag tree into <build>/stage and builds
# tests/consumer against that staged install, as a user would: with
# find_package(svdag CONFIG COMPONENTS ...) and with pkg-config (svdag.pc and
# svdag-<component>.pc). Runs every program it builds, without
# LD_LIBRARY_PATH (the .pc files and CMake's rpath have to be enough).
#   scripts/check_package.sh <build-dir> [component...]
# The components named are those the build has: each must be installed,
# found and usable. Every other component must be reported as not found,
# and requiring one must fail find_package with a message naming it.
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
build="$(cd "$1" && pwd)"
shift
components=("$@")
known=(vox mesh openvdb gpu sg)
absent=()
for component in "${known[@]}"; do
    case " ${components[*]} " in
        *" $component "*) ;;
        *) absent+=("$component") ;;
    esac
done
stage="$build/stage"
consumer="$root/tests/consumer"
vox_sample="$root/../shared/data/vox/chr_mayor.vox"
unset LD_LIBRARY_PATH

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

# Runs the program for a component (or the core one) from a folder.
run_program() {
    local folder="$1" component="$2" program
    program="$folder/svdag_consumer${component:+_$component}"
    if [ "$component" = vox ] && [ -f "$vox_sample" ]; then
        "$program" "$vox_sample"
    else
        "$program"
    fi
}

join() { local IFS=";"; echo "$*"; }

rm -rf "$stage" "$build/consumer-cmake" "$build/consumer-pkgconfig" "$build/consumer-required"
quiet cmake --install "$build" --prefix "$stage"

echo "== consumer via find_package(svdag CONFIG COMPONENTS ${components[*]}) against $stage"
quiet cmake -S "$consumer" -B "$build/consumer-cmake" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_PREFIX_PATH="$stage" -DSVDAG_CONSUMER_COMPONENTS="$(join "${components[@]}")" \
    -DSVDAG_CONSUMER_ABSENT="$(join "${absent[@]}")"
found_dir="$(sed -n 's/^svdag_DIR:[A-Z]*=//p' "$build/consumer-cmake/CMakeCache.txt")"
case "$found_dir" in
    "$stage"/*) ;;
    *) echo "FAIL: find_package picked svdag from $found_dir, not the stage" >&2; exit 1 ;;
esac
quiet cmake --build "$build/consumer-cmake"
for component in "" "${components[@]}"; do
    run_program "$build/consumer-cmake" "$component"
done

if [ ${#absent[@]} -gt 0 ]; then
    # A component that was not built, asked for as REQUIRED.
    echo "== find_package(svdag COMPONENTS ${absent[0]}) fails: it was not built"
    if cmake -S "$consumer" -B "$build/consumer-required" -G Ninja -DCMAKE_PREFIX_PATH="$stage" \
        -DSVDAG_CONSUMER_COMPONENTS="${absent[0]}" >"$build/consumer-required.log" 2>&1; then
        echo "FAIL: requiring the absent component ${absent[0]} did not fail" >&2
        exit 1
    fi
    if ! grep -q "svdag component '${absent[0]}' was not built" "$build/consumer-required.log"; then
        cat "$build/consumer-required.log" >&2
        echo "FAIL: the error does not say that ${absent[0]} was not built" >&2
        exit 1
    fi
fi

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
for component in "${absent[@]}"; do
    if pkg-config --exists "svdag-$component"; then
        echo "FAIL: svdag-$component.pc is installed, but $component was not built" >&2
        exit 1
    fi
done
mkdir -p "$build/consumer-pkgconfig"
# The README's line, as it stands: a shared libsvdag runs through the .pc's
# rpath, with no -Wl,-rpath of our own.
# shellcheck disable=SC2046 # pkg-config output is a list of words by design
cc -std=c11 -O2 -Wall -Wextra -Werror "$consumer/main.c" \
    -o "$build/consumer-pkgconfig/svdag_consumer" $(pkg-config "${static[@]}" --cflags --libs svdag)
run_program "$build/consumer-pkgconfig" ""
# The components are static archives: their dependencies come with --static.
for component in "${components[@]}"; do
    # shellcheck disable=SC2046
    cc -std=c11 -O2 -Wall -Wextra -Werror "$consumer/$component.c" \
        -o "$build/consumer-pkgconfig/svdag_consumer_$component" \
        $(pkg-config --static --cflags --libs "svdag-$component")
    run_program "$build/consumer-pkgconfig" "$component"
done

echo "package check passed ($([ ${#static[@]} -eq 0 ] && echo shared || echo static) libsvdag;" \
    "components: ${components[*]:-none}; not built: ${absent[*]:-none})"
