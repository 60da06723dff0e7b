#!/usr/bin/env bash
# bench/run_open.sh - the memory of svdag_reader_open_file: the peak of the
# reader's heap while it opens (bench_open, a counting allocator) against
# what it holds once open, on the procedural scene of `svdag demo` written
# with zstd and without. Writes bench/results/open_memory.md.
#
# usage: bench/run_open.sh [--build-dir DIR] [--resolutions "1024 2048"]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build-bench"
resolutions="1024 2048"
while [ $# -gt 0 ]; do
    case "$1" in
        --build-dir) build="$2"; shift ;;
        --resolutions) resolutions="$2"; shift ;;
        *) echo "usage: $0 [--build-dir DIR] [--resolutions \"1024 2048\"]" >&2; exit 2 ;;
    esac
    shift
done
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j2 --target bench_open svdag_tool >/dev/null
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
files=()
for n in $resolutions; do
    "$build/tools/svdag" demo "$work/demo$n.svdag" --resolution "$n" --quiet
    "$build/tools/svdag" demo "$work/demo$n-zstd.svdag" --resolution "$n" --zstd 19 --quiet
    files+=("$work/demo$n.svdag" "$work/demo$n-zstd.svdag")
done
out="$root/bench/results/open_memory.md"
mkdir -p "$(dirname "$out")"
{
    echo "# Memory of svdag_reader_open_file"
    echo ""
    echo "\`bench/run_open.sh\` on $(date -u +%Y-%m-%d), $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)."
    echo "The procedural scene of \`svdag demo\` (RGB8 colours); \`held\` is what the reader"
    echo "holds once open (decoded sections, and the stored bytes of optional sections"
    echo "not decoded yet), \`peak heap\` the most its allocator held during the open."
    echo "zstd's own context (about 100 KiB) is allocated by libzstd, outside it."
    echo ""
    echo '```'
    "$build/bench/bench_open" "${files[@]}" | sed "s|$work/||g"
    echo '```'
    echo ""
    echo "Before, open_file read the whole file, then decoded the zstd sections beside it:"
    echo "its peak was the file plus the decoded sections (41.8 + 78.8 MB = 1.53x decoded"
    echo "for demo2048-zstd; 1.6x the file was reported on the shared meshes). The first use"
    echo "of a deferred zstd section holds its stored and decoded bytes together until the"
    echo "stored ones are freed (for demo2048-zstd's colours, 40 + 75 MB)."
} >"$out"
cat "$out"
