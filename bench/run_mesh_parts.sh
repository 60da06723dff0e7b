#!/usr/bin/env bash
# bench/run_mesh_parts.sh - DAG size of multi-part scenes: the merged DAG
# (parts sharing nodes, one root per part) against one DAG per part, and the
# whole scene as one part, on the shared textured meshes that have several
# meshes or materials. Writes bench/results/mesh_parts.md.
#
# usage: bench/run_mesh_parts.sh [--build-dir DIR] [--depths "10 11"]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build-bench"
depths="10 11 12"
while [ $# -gt 0 ]; do
    case "$1" in
        --build-dir) build="$2"; shift ;;
        --depths) depths="$2"; shift ;;
        *) echo "usage: $0 [--build-dir DIR] [--depths \"10 11\"]" >&2; exit 2 ;;
    esac
    shift
done
data="$root/../shared/data/mesh_textured"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j2 --target bench_mesh_parts >/dev/null
out="$root/bench/results/mesh_parts.md"
mkdir -p "$(dirname "$out")"
lines=()
for mesh in "$data/FlightHelmet/FlightHelmet.gltf" "$data/tea_set_01/tea_set_01_1k.gltf"; do
    [ -f "$mesh" ] || continue
    for mode in per-mesh per-material; do
        for d in $depths; do
            lines+=("$("$build/bench/bench_mesh_parts" "$mesh" "$d" "$mode") mode=$mode")
        done
    done
done
{
    echo "# Multi-part DAGs: merged versus one DAG per part"
    echo
    echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'); $(date -u +%Y-%m-%d)."
    echo "Command: \`bench/run_mesh_parts.sh --depths \"$depths\"\`. Sizes are exact (no timing), so"
    echo "a shared, noisy machine does not affect them."
    echo
    echo "DAG bytes are node and leaf words (svdag_build_stats.dag_bytes), geometry only."
    echo "*merged*: all parts in one DAG, nodes shared, each part its own root and"
    echo "attribute range; *separate*: one DAG per part, summed; *single*: the scene as"
    echo "one part (colors would bleed between parts). Published (Dolonius et al. 2020):"
    echo "merged 10-15% smaller than separate."
    echo
    echo "| mesh | parts | grid | voxels (all parts) | merged bytes | separate bytes | saving | single-part bytes |"
    echo "|---|---|---|---|---|---|---|---|"
    for l in "${lines[@]}"; do
        get() { echo "$l" | tr ' ' '\n' | sed -n "s/^$1=//p"; }
        echo "| $(get mesh) | $(get parts) $(get mode) | $((1 << $(get depth)))^3 | $(get voxels) | $(get merged_bytes) | $(get separate_bytes) | $(get saving) | $(get single_bytes) |"
    done
    echo
    echo "Raw lines:"
    echo
    echo '```'
    printf '%s\n' "${lines[@]}"
    echo '```'
} >"$out"
echo "wrote $out"
