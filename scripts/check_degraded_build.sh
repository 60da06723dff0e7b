#!/usr/bin/env bash
# A build on a machine without the heavy optional packages: the lookups of
# Assimp (so the mesh importer and the light fields), OpenVDB and Vulkan are
# forced to fail (CMAKE_DISABLE_FIND_PACKAGE_*), as on a machine where
# libassimp-dev, libopenvdb-dev and libvulkan-dev are not installed. Checks
# that configuring succeeds with one warning per part naming the Debian
# packages and the option, that the tests of those parts are not added, that
# the svdag tool builds, its CLI tests pass, and that each command of a part
# left out says how to get it and exits 8 (tools/EXIT_CODES.md).
#   scripts/check_degraded_build.sh [<build-dir>]   (default build-degraded)
# Extra CMake arguments come from $SVDAG_CMAKE_ARGS (e.g. the ccache launchers).
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build-degraded}"
jobs="${JOBS:-$(nproc 2>/dev/null || echo 2)}"
fail() {
    echo "check_degraded_build: $*" >&2
    exit 1
}

generator=()
[ -f "$build/CMakeCache.txt" ] || generator=(-G Ninja)
mkdir -p "$build"
# shellcheck disable=SC2086 # SVDAG_CMAKE_ARGS is a list of arguments
cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release -DSVDAG_WERROR=ON \
    -DSVDAG_BUILD_BENCH=OFF \
    -DCMAKE_DISABLE_FIND_PACKAGE_assimp=ON \
    -DCMAKE_DISABLE_FIND_PACKAGE_OpenVDB=ON \
    -DCMAKE_DISABLE_FIND_PACKAGE_Vulkan=ON \
    ${SVDAG_CMAKE_ARGS:-} >"$build/check_degraded.configure.log" 2>&1 ||
    { cat "$build/check_degraded.configure.log"; fail "configuring without the optional packages failed"; }

# One warning per part left out, naming its packages and its option. CMake
# wraps warnings: the text is read with its line breaks and indents removed.
warnings="$(tr -s ' \n' ' ' <"$build/check_degraded.configure.log")"
expect_warning() {
    local part="$1" packages="$2" option="$3"
    grep -qE "svdag: $part [^:]*not built: " <<<"$warnings" || fail "no warning for $part"
    grep -qF "install $packages" <<<"$warnings" || fail "the warning for $part names no $packages"
    grep -qF -- "-D$option=OFF" <<<"$warnings" || fail "the warning for $part names no $option"
}
expect_warning "the mesh importer" "libassimp-dev" SVDAG_BUILD_MESH
expect_warning "the OpenVDB/NanoVDB converter" "libopenvdb-dev" SVDAG_BUILD_OPENVDB
expect_warning "the Vulkan decoders" "libvulkan-dev glslang-tools" SVDAG_BUILD_GPU

# The tests of the parts left out are not added.
tests="$(cd "$build" && ctest -N)"
for prefix in mesh. openvdb. gpu. sg. conformance.vulkan; do
    if grep -qE "Test +#[0-9]+: ${prefix//./\\.}" <<<"$tests"; then
        fail "a test of a part left out was added: $(grep -E "Test +#[0-9]+: ${prefix//./\\.}" <<<"$tests" | head -1)"
    fi
done

# The tool and its command-line tests, with what they run: cli.man_pages
# (added with the svdag_man target) installs the pages that target writes.
targets=(svdag_tool make_hostile_files make_solid_cube cli_vox_dump)
grep -qE "Test +#[0-9]+: cli\.man_pages$" <<<"$tests" && targets+=(svdag_man)
cmake --build "$build" -j"$jobs" --target "${targets[@]}" >"$build/check_degraded.build.log" 2>&1 ||
    { tail -50 "$build/check_degraded.build.log"; fail "building the svdag tool without the optional parts failed"; }
(cd "$build" && ctest --output-on-failure --no-tests=error -j"$jobs" -R '^cli\.')

svdag="$build/tools/svdag"
work="$build/degraded"
mkdir -p "$work"
for command in voxelize bake-sg fit-sg render-sg convert gpu; do
    set +e
    "$svdag" "$command" in out >"$work/$command.out" 2>"$work/$command.err"
    code=$?
    "$svdag" help "$command" >/dev/null 2>&1
    help_code=$?
    set -e
    [ "$code" = 8 ] || fail "svdag $command exits $code, not 8 (not built)"
    [ "$help_code" = 8 ] || fail "svdag help $command exits $help_code, not 8 (not built)"
    grep -qE "^svdag $command: svdag was built without .+ \(install .+ and rebuild\)$" \
        "$work/$command.err" || fail "svdag $command says: $(cat "$work/$command.err")"
done
"$svdag" --help | grep -qE '^  the OpenVDB converter: convert \(libopenvdb-dev' ||
    fail "svdag --help does not list convert as not in this build"
echo "check_degraded_build: configured with one warning per missing part, tool and CLI tests pass," \
    "commands of the parts left out exit 8"
