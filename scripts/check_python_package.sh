#!/usr/bin/env bash
# Builds the Python package (bindings/python) as a user or an index would and
# tests what it installs: `python -m build` makes the sdist, the wheel is
# built from that sdist unpacked outside the repository's package folder (so
# a file the sdist forgot fails the build), the wheel is installed into a
# fresh venv (<work-dir>/venv) and the pytest suite runs against it.
#   scripts/check_python_package.sh <venv-python> <work-dir> [cmake -D options...]
# <venv-python> has build, scikit-build-core, nanobind (the Makefile's .venv);
# <work-dir> keeps dist/, the unpacked sdist and the CMake build folder
# between runs. Nothing is written under bindings/python.
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
python="$1"
work="$(mkdir -p "$2" && cd "$2" && pwd)"
shift 2
package="$root/bindings/python"

rm -rf "$work/dist" "$work/sdist"
mkdir -p "$work/dist" "$work/sdist"
# -I (with -P in it): the current folder is not on sys.path, so a build/
# folder of the repository does not hide the PyPI `build` package.
"$python" -I -m build --no-isolation --sdist --outdir "$work/dist" "$package"
sdist="$(ls "$work"/dist/svdag-*.tar.gz)"

# A self-contained sdist: libsvdag's sources as files, not links back into
# the repository.
listing="$(tar -tvzf "$sdist")"
if grep '^l' <<<"$listing"; then
    echo "FAIL: $sdist holds symbolic links" >&2
    exit 1
fi
grep -q '/svdag-src/libsvdag/include/svdag.h$' <<<"$listing" ||
    { echo "FAIL: $sdist lacks svdag-src/libsvdag" >&2; exit 1; }

# Unpacked with fresh times (-m): the sdist's fixed mtimes would otherwise
# hide changed sources from the reused build folder. ccache keeps the
# recompilation cheap where it is installed.
tar -xmzf "$sdist" -C "$work/sdist"
source_dir="$(ls -d "$work"/sdist/svdag-*/)"
defines=()
for d in "$@"; do defines+=("-Ccmake.define.$d"); done
if command -v ccache >/dev/null; then
    defines+=("-Ccmake.define.CMAKE_C_COMPILER_LAUNCHER=ccache"
              "-Ccmake.define.CMAKE_CXX_COMPILER_LAUNCHER=ccache")
fi
"$python" -I -m build --no-isolation --wheel --outdir "$work/dist" \
    "-Cbuild-dir=$work/wheel-build" "${defines[@]}" "$source_dir"
wheel="$(ls "$work"/dist/svdag-*.whl)"

# A fresh venv of Debian's Python (its numpy and pyopenvdb, as users of
# pyopenvdb have them), outside the package folder, holding only the wheel
# and pytest. Made anew each run and kept afterwards in <work-dir>/venv:
# the conformance suite's Python adapter runs the tested wheel from there
# (conformance/adapters/python_decoder.sh).
venv="$work/venv"
rm -rf "$venv"
/usr/bin/python3 -m venv --system-site-packages "$venv"
"$venv/bin/pip" install -q --no-deps --no-index "$wheel"
"$venv/bin/python" -c "import pytest" 2>/dev/null || "$venv/bin/pip" install -q pytest
echo "== pytest against $(basename "$wheel") installed in a fresh venv"
cd "$venv"
SVDAG_TEST_INSTALLED="$venv" PYTHONDONTWRITEBYTECODE=1 \
    "$venv/bin/python" -m pytest -q -p no:cacheprovider "$package/tests"
