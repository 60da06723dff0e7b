#!/bin/bash
# The builder before and after a change, against OpenVDB in the same run:
# bench_peers' build rows (svdag streaming and sorting builds, OpenVDB
# setValueOn on the same ordered and shuffled points, one thread each) for
# each point list, with libsvdag taken from BEFORE and from AFTER in turn,
# alternated set by set, so that both libraries and the peer meet the same
# load. Writes the raw lines to OUT; RESULTS.md has the analysis.
#
#   bench/run_build_ab.sh --before LIBDIR --after LIBDIR [--build-dir DIR]
#       [--sets armadillo-1024,...] [--data DIR] [--rounds R] [--out FILE]
#
# LIBDIR holds a libsvdag.so.1 (e.g. a copy of build-bench/libsvdag's from
# each commit); the point lists are DIR/SET.svpts as bench/run_peers.sh
# makes them (`svdag voxelize --no-colors`, then `svdag extract --format bin`).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
build="$root/build-bench"
data="$root/build-bench/peers-data"
sets=armadillo-1024,bunny-1024,spot-1024,armadillo-2048,bunny-2048,spot-2048,armadillo-4096
rounds=3
before="" after=""
out="$here/results/build_ab.md"
while [ $# -gt 0 ]; do
    case "$1" in
        --before) before=$2; shift 2 ;;
        --after) after=$2; shift 2 ;;
        --build-dir) build=$2; shift 2 ;;
        --sets) sets=$2; shift 2 ;;
        --data) data=$2; shift 2 ;;
        --rounds) rounds=$2; shift 2 ;;
        --out) out=$2; shift 2 ;;
        *) echo "run_build_ab.sh: unknown option $1" >&2; exit 1 ;;
    esac
done
if [ -z "$before" ] || [ -z "$after" ]; then
    echo "run_build_ab.sh: --before and --after are required" >&2
    exit 1
fi
for d in "$before" "$after"; do
    [ -f "$d/libsvdag.so.1" ] || { echo "run_build_ab.sh: no libsvdag.so.1 in $d" >&2; exit 1; }
done
tmp=$(mktemp)
{
    echo "# The builder before and after, against OpenVDB (bench/run_build_ab.sh)"
    echo
    echo "Written on $(date -u '+%Y-%m-%d %H:%M UTC'); raw lines of \`bench_peers --skip-size --skip-queries\`."
    echo
    echo "- machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores, $(free -g | awk '/Mem:/ {print $2}') GiB"
    echo "- OpenVDB $(dpkg-query -W -f='${Version}' libopenvdb-dev 2>/dev/null || echo '?')"
    echo
    echo '```'
} >"$tmp"
IFS=, read -r -a set_list <<<"$sets"
for set in "${set_list[@]}"; do
    for side in after before; do
        lib=$after
        [ "$side" = before ] && lib=$before
        echo "== lib=$side set=$set $(date -u +%H:%M:%S) load=$(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$tmp"
        LD_LIBRARY_PATH="$lib" "$build/bench/bench_peers" "$data/$set.svpts" --label "$set" \
            --rounds "$rounds" --queries 1000 --skip-size --skip-queries | tee -a "$tmp"
    done
done
echo '```' >>"$tmp"
mkdir -p "$(dirname "$out")"
mv "$tmp" "$out"
echo "wrote $out"
