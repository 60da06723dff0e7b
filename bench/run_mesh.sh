#!/usr/bin/env bash
# bench/run_mesh.sh - mesh voxelization against OpenVDB (issue 3, item 8):
# writes bench/results/mesh.md.
#
# usage: bench/run_mesh.sh [--build-dir DIR] [--resolutions "1024 2048 4096"]
#                          [--meshes "FlightHelmet Fox spot tea_set_01"]
#                          [--threads 2] [--output FILE]
#
# For every textured mesh of ../shared/data/mesh_textured and resolution N,
# in one run on the same machine:
#   - `svdag voxelize MESH --resolution N` with colors (the default 4 color
#     samples per voxel) and with --no-colors, each on --threads T;
#   - bench_mesh_openvdb (OpenVDB meshToUnsignedDistanceField, half-width
#     one voxel, T TBB threads) on the same mesh and grid fit.
# Times are wall-clock seconds (/usr/bin/time) of the whole command for
# svdag (load, voxelize, color, DAG build, write) and its own "voxelize"
# stage figure (binning, rasterization and color transfer); OpenVDB's is
# the conversion alone (loading excluded), so the geometry ratio uses our
# voxelize stage. CPU seconds (user + system, all threads) are given too:
# on a shared, loaded machine they move less than wall time.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build-bench"
resolutions="1024 2048 4096"
meshes="FlightHelmet Fox spot tea_set_01"
threads=2
output="$root/bench/results/mesh.md"
while [ $# -gt 0 ]; do
    case "$1" in
        --build-dir) build="$2"; shift ;;
        --resolutions) resolutions="$2"; shift ;;
        --meshes) meshes="$2"; shift ;;
        --threads) threads="$2"; shift ;;
        --output) output="$2"; shift ;;
        *) echo "usage: $0 [--build-dir DIR] [--resolutions LIST] [--meshes LIST] [--threads T] [--output FILE]" >&2
           exit 2 ;;
    esac
    shift
done

data="$root/../shared/data/mesh_textured"
[ -d "$data" ] || { echo "run_mesh.sh: $data is missing" >&2; exit 2; }
[ -x /usr/bin/time ] || { echo "run_mesh.sh: needs GNU time (/usr/bin/time)" >&2; exit 2; }

cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DSVDAG_BUILD_BENCH=ON \
    -DSVDAG_BUILD_MESH=ON -DSVDAG_BUILD_OPENVDB=ON >/dev/null
cmake --build "$build" -j2 --target svdag_tool bench_mesh_openvdb >/dev/null
svdag="$build/tools/svdag"
vdb="$build/bench/bench_mesh_openvdb"

# The input file and extra voxelize options of a mesh folder.
mesh_input() {
    case "$1" in
        FlightHelmet) echo "$data/FlightHelmet/FlightHelmet.gltf" ;;
        Fox) echo "$data/Fox/Fox.glb" ;;
        spot) echo "$data/spot/spot_triangulated.obj" ;;
        tea_set_01) echo "$data/tea_set_01/tea_set_01_1k.gltf" ;;
        *) echo "run_mesh.sh: unknown mesh $1" >&2; return 1 ;;
    esac
}
mesh_options() {
    case "$1" in
        spot) echo "--texture $data/spot/spot_texture.png" ;;
        *) echo "" ;;
    esac
}

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
load_before=$(cut -d' ' -f1-3 /proc/loadavg)
started=$(date -u '+%Y-%m-%d %H:%M UTC')
rows="$work/rows"
raw="$work/raw"
commands="$work/commands"
: >"$rows"
: >"$raw"
: >"$commands"

shown() {
    local s="$*"
    s="${s//$build\//build-bench/}"
    s="${s//$root\/..\/shared/..\/shared}"
    s="${s//$work\//}"
    echo "$s"
}

# voxelize MESH N EXTRA...: prints "wall cpu voxels stage_s"
voxelize() {
    local name=$1 n=$2
    shift 2
    local input opts
    input=$(mesh_input "$name")
    opts=$(mesh_options "$name")
    # shellcheck disable=SC2086
    local cmd=("$svdag" voxelize "$input" "$work/out.svdag" --resolution "$n" --threads "$threads" $opts "$@")
    shown "${cmd[*]}" >>"$commands"
    echo "+ $(shown "${cmd[*]}")" >&2
    /usr/bin/time -f "%e %U %S" -o "$work/time" "${cmd[@]}" 2>"$work/err" >/dev/null || {
        echo "run_mesh.sh: voxelize failed:" >&2
        cat "$work/err" >&2
        echo "- - - -"
        return 0
    }
    grep -h "svdag voxelize" "$work/err" >>"$raw" || true
    local wall user sys voxels stage
    read -r wall user sys <"$work/time"
    voxels=$(grep -o '[0-9]* voxels at' "$work/err" | head -1 | cut -d' ' -f1)
    stage=$(grep -o 'voxelize [0-9.]* s' "$work/err" | head -1 | cut -d' ' -f2)
    rm -f "$work/out.svdag"
    echo "$wall $(awk -v u="$user" -v s="$sys" 'BEGIN { printf "%.2f", u + s }') ${voxels:--} ${stage:--}"
}

# openvdb MESH N: prints "seconds cpu surface band"
openvdb() {
    local input
    input=$(mesh_input "$1")
    local cmd=("$vdb" "$input" --resolution "$2" --threads "$threads")
    shown "${cmd[*]}" >>"$commands"
    echo "+ $(shown "${cmd[*]}")" >&2
    local line
    line=$("${cmd[@]}" 2>"$work/err") || {
        echo "run_mesh.sh: bench_mesh_openvdb failed:" >&2
        cat "$work/err" >&2
        echo "- - - -"
        return 0
    }
    echo "$line" >>"$raw"
    local field
    field() { echo "$line" | tr ' ' '\n' | grep "^$1=" | cut -d= -f2; }
    echo "$(field seconds) $(field cpu_s) $(field surface_voxels) $(field band_voxels)"
}

ratio() { # A B -> A/B with 2 decimals, or -
    if [[ "$1" =~ ^[0-9.]+$ && "$2" =~ ^[0-9.]+$ ]]; then
        awk -v a="$1" -v b="$2" 'BEGIN { if (b > 0) printf "%.2f", a / b; else printf "-" }'
    else
        echo "-"
    fi
}

for name in $meshes; do
    for n in $resolutions; do
        read -r cw cc cv cs < <(voxelize "$name" "$n")
        read -r gw gc gv gs < <(voxelize "$name" "$n" --no-colors)
        read -r vs vc vv vb < <(openvdb "$name" "$n")
        echo "| $name | $n | $cw | $cc | $cs | $gw | $gc | $gs | $gv | $vs | $vc | $vv | $vb | $(ratio "$gs" "$vs") | $(ratio "$gc" "$vc") |" >>"$rows"
    done
done

load_after=$(cut -d' ' -f1-3 /proc/loadavg)
mkdir -p "$(dirname "$output")"
{
    echo "# Mesh voxelization: svdag voxelize against OpenVDB"
    echo
    echo "Generated by \`bench/run_mesh.sh\` on $started; $(nproc) CPUs"
    echo "($(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')), $threads threads for both"
    echo "tools. Load average before: $load_before, after: $load_after."
    echo
    echo "**The machine is shared and was noisy** (other jobs on the same 2 cores):"
    echo "wall times vary run to run, so the ratios to OpenVDB measured in the"
    echo "same run, and the CPU seconds, are the figures that count."
    echo
    echo "Columns: *colors* = \`svdag voxelize\` with colors (4 samples per voxel);"
    echo "*geometry* = \`--no-colors\`. *wall* = the whole command (load, voxelize,"
    echo "color, DAG build, write), *cpu* = user + system seconds of all threads,"
    echo "*stage* = the voxelizer's own \"voxelize\" figure (binning, rasterization,"
    echo "color transfer), *voxels* = voxels written (conservative: every voxel a"
    echo "triangle touches). OpenVDB: \`meshToUnsignedDistanceField\` with a half-width"
    echo "of one voxel (loading excluded); *surface* = its active voxels within half"
    echo "a voxel diagonal of the surface (a superset of the conservative"
    echo "voxelization), *band* = all its active voxels. *geom/VDB* = our geometry"
    echo "stage / OpenVDB's conversion, wall and CPU (target: at most 2)."
    echo
    echo "| mesh | N | colors wall s | colors cpu s | colors stage s | geometry wall s | geometry cpu s | geometry stage s | voxels | OpenVDB s | OpenVDB cpu s | OpenVDB surface | OpenVDB band | geom/VDB wall | geom/VDB cpu |"
    echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    cat "$rows"
    echo
    echo "Targets (issue 3): geometry within 2x of OpenVDB's time; 4096^3 FlightHelmet"
    echo "with colors under 60 s."
    echo
    echo "## Commands"
    echo
    echo '```'
    cat "$commands"
    echo '```'
    echo
    echo "## Raw lines"
    echo
    echo '```'
    sed "s|$work/||g" "$raw"
    echo '```'
} >"$output"
echo "wrote $output" >&2
