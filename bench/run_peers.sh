#!/bin/bash
# svdag against OpenVDB and NanoVDB on the shared meshes (bench_peers):
# voxelizes armadillo, the Stanford bunny and spot with `svdag voxelize
# --no-colors` at the resolutions asked for, extracts them as .svpts (Morton
# order), and runs bench_peers on each, every method interleaved in every
# round. Writes bench/results/peers.md (raw lines and the machine state);
# the analysis lives in RESULTS.md.
#
#   bench/run_peers.sh [--build-dir DIR] [--resolutions 1024,2048,4096]
#                      [--rounds R] [--queries N] [--models armadillo,bunny,spot]
#                      [--data DIR] [--out FILE]
#
# 8192^3 (armadillo: 167 M voxels) needs about 9 GiB in bench_peers; add it
# to --resolutions when the machine has the room.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/.." && pwd)
build="$root/build-bench"
resolutions=1024,2048,4096
rounds=3
queries=1000000
models=armadillo,bunny,spot
data="$root/build-bench/peers-data"
out="$here/results/peers.md"
while [ $# -gt 0 ]; do
    case "$1" in
        --build-dir) build=$2; shift 2 ;;
        --resolutions) resolutions=$2; shift 2 ;;
        --rounds) rounds=$2; shift 2 ;;
        --queries) queries=$2; shift 2 ;;
        --models) models=$2; shift 2 ;;
        --data) data=$2; shift 2 ;;
        --out) out=$2; shift 2 ;;
        *) echo "run_peers.sh: unknown option $1" >&2; exit 1 ;;
    esac
done
shared="$root/../shared/data"
declare -A mesh=([armadillo]="$shared/mesh_plain/armadillo.obj"
                 [bunny]="$shared/mesh_plain/stanford-bunny.obj"
                 [spot]="$shared/mesh_textured/spot/spot_triangulated.obj")
if [ ! -x "$build/bench/bench_peers" ]; then
    cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSVDAG_BUILD_TESTS=OFF \
        -DSVDAG_BUILD_CONFORMANCE=OFF -DSVDAG_BUILD_GPU=OFF >/dev/null
    cmake --build "$build" -j2 --target bench_peers svdag_tool
fi
tool="$build/tools/svdag"
mkdir -p "$data" "$(dirname "$out")"
tmp=$(mktemp)
{
    echo "# svdag against OpenVDB and NanoVDB (bench/run_peers.sh)"
    echo
    echo "Written by \`bench/run_peers.sh --resolutions $resolutions --rounds $rounds --queries $queries\`"
    echo "on $(date -u '+%Y-%m-%d %H:%M UTC'). Raw lines of bench_peers; RESULTS.md has the analysis."
    echo
    echo "- machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores, $(free -g | awk '/Mem:/ {print $2}') GiB"
    echo "- compiler: $(cc --version | head -1); OpenVDB $(dpkg-query -W -f='${Version}' libopenvdb-dev 2>/dev/null || echo '?')"
    echo "- load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
    echo
    echo '```'
} >"$tmp"
IFS=, read -r -a model_list <<<"$models"
IFS=, read -r -a resolution_list <<<"$resolutions"
for res in "${resolution_list[@]}"; do
    for m in "${model_list[@]}"; do
        pts="$data/$m-$res.svpts"
        if [ ! -f "$pts" ]; then
            "$tool" voxelize "${mesh[$m]}" "$data/$m-$res.svdag" --resolution "$res" --no-colors --quiet
            "$tool" extract "$data/$m-$res.svdag" "$pts" --format bin
            rm -f "$data/$m-$res.svdag"
        fi
        "$build/bench/bench_peers" "$pts" --label "$m-$res" --rounds "$rounds" --queries "$queries" \
            --svdag-tool "$tool" | tee -a "$tmp"
    done
done
{
    echo '```'
    echo
    echo "- load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
} >>"$tmp"
mv "$tmp" "$out"
echo "wrote $out"
