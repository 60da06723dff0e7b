#!/usr/bin/env bash
# bench/run_sg.sh - spherical-Gaussian light fields (issue 15): writes
# bench/results/sg.md and the raw lines to bench/results/sg.raw.txt.
#
# usage: bench/run_sg.sh [--build-dir DIR] [--size N] [--samples N] [--quick]
#                        [--images DIR] [--output FILE]
#
# For each model (mesh, environment map, material, grid):
#   spot       ../shared/data/mesh_textured/spot, its texture, roughness 0.3,
#              under env/potsdamer_platz_1k.hdr, 64^3
#   tea_set_01 ../shared/data/mesh_textured/tea_set_01 (glTF metallic-roughness
#              from its ARM texture), under env/forest.exr, 128^3
# in one run on the same machine:
#   1. bench_sg bakes the light field (16x16 directions, 8 specular paths a
#      direction, 256 diffuse paths a voxel, 1 bounce) and measures the
#      fits against the light field: free lobes against fixed-axis SGs and
#      SH at equal bytes, filterability, quantization, side-file codecs,
#      visibility lobes, LOD;
#   2. the renders: path-traced references of the voxels' surfaces from
#      three views (render-sg --mode reference, N paths a pixel), then every
#      basis at equal bytes and the baked light field itself rendered from
#      the same views and compared (render-sg --compare: PSNR of the display
#      values over the covered pixels).
# Times are wall seconds and CPU seconds of all threads; the machine is
# shared, so CPU seconds and ratios measured in the same run are what
# count.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build-bench"
size=256
samples=64
quick=0
images=""
output="$root/bench/results/sg.md"
while [ $# -gt 0 ]; do
    case "$1" in
        --build-dir) build="$2"; shift ;;
        --size) size="$2"; shift ;;
        --samples) samples="$2"; shift ;;
        --quick) quick=1 ;;
        --images) images="$2"; shift ;;
        --output) output="$2"; shift ;;
        *) echo "usage: $0 [--build-dir DIR] [--size N] [--samples N] [--quick] [--images DIR] [--output FILE]" >&2
           exit 2 ;;
    esac
    shift
done
data="$root/../shared/data"
[ -d "$data/mesh_textured" ] || { echo "run_sg.sh: $data is missing" >&2; exit 2; }
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DSVDAG_BUILD_BENCH=ON >/dev/null
cmake --build "$build" -j2 --target svdag_tool bench_sg bench_sg_gpu >/dev/null
svdag="$build/tools/svdag"
bench="$build/bench/bench_sg"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
raw="${output%.md}.raw.txt"
: >"$raw"
started=$(date -u '+%Y-%m-%d %H:%M UTC')
export VK_DRIVER_FILES=${VK_DRIVER_FILES:-/usr/share/vulkan/icd.d/lvp_icd.x86_64.json}
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$work}

build_shown=${build#"$root"/}
run() { # logs the command (paths shortened) and runs it
    local s="$*"
    s="${s//$build\//$build_shown/}"
    s="${s//$root\/..\/shared/..\/shared}"
    s="${s//$work\//}"
    echo "+ $s" >&2
    echo "# $s" >>"$raw"
    "$@"
}

models="spot tea_set_01"
for model in $models; do
    case $model in
        spot)
            mesh="$data/mesh_textured/spot/spot_triangulated.obj"
            env="$data/env/potsdamer_platz_1k.hdr"
            texture="--texture $data/mesh_textured/spot/spot_texture.png"
            material="$texture --roughness 0.3"
            depth=6 ;;
        tea_set_01)
            mesh="$data/mesh_textured/tea_set_01/tea_set_01_1k.gltf"
            env="$data/env/forest.exr"
            texture=""
            material=""
            depth=7 ;;
    esac
    [ "$quick" = 1 ] && depth=5
    lf="$work/$model.svlf"
    # shellcheck disable=SC2086
    run "$bench" --mesh "$mesh" --env "$env" --save-light-field "$lf" --depth $depth --directions 16 \
        --samples 8 --diffuse-samples 256 --name $model $material | tee -a "$raw"
    quickflag=""
    [ "$quick" = 1 ] && quickflag="--quick"
    # shellcheck disable=SC2086
    run "$bench" --light-field "$lf" --name $model $quickflag | tee -a "$raw"

    # The geometry the renders cast against: the baked voxels (one part,
    # colors and normals), as bake-sg writes it.
    # shellcheck disable=SC2086
    run "$svdag" voxelize "$mesh" "$work/$model.svdag" --depth $depth --normals -q $texture
    configs="free:3 fixed:4 free:6 fixed:8 sh:2 free:12 fixed:16 sh:3"
    [ "$quick" = 1 ] && configs="free:3 fixed:4 free:6 fixed:8 sh:2"
    for c in $configs; do
        basis=${c%%:*}
        count=${c##*:}
        run "$svdag" fit-sg "$lf" "$work/$model.$basis$count.svsg" --basis $basis --lobes $count \
            --visibility-lobes 0 -q
    done
    for view in 30 150 270; do
        ref="$work/$model.ref$view.exr"
        # shellcheck disable=SC2086
        run "$svdag" render-sg "$work/$model.svdag" "$ref" --env "$env" --mode reference --mesh "$mesh" \
            $material --samples "$samples" --size "$size" --azimuth $view --elevation 20 -q
        for c in $configs lightfield; do
            if [ "$c" = lightfield ]; then
                line=$("$svdag" render-sg "$work/$model.svdag" "$work/t.exr" --env "$env" --light-field "$lf" \
                       --size "$size" --azimuth $view --elevation 20 -q --compare "$ref")
                name="light-field:0"
            else
                basis=${c%%:*}
                count=${c##*:}
                line=$("$svdag" render-sg "$work/$model.svdag" "$work/t.exr" --env "$env" \
                       --sg "$work/$model.$basis$count.svsg" --size "$size" --azimuth $view --elevation 20 -q \
                       --compare "$ref")
                name="$basis:$count"
            fi
            echo "bench_sg render name=$model view=$view config=$name $line" | tee -a "$raw"
        done
        # A second reference (another seed) bounds what PSNR can show.
        # shellcheck disable=SC2086
        line=$("$svdag" render-sg "$work/$model.svdag" "$work/t.exr" --env "$env" --mode reference --mesh "$mesh" \
               $material --samples "$samples" --size "$size" --azimuth $view --elevation 20 --seed 2 -q --compare "$ref")
        echo "bench_sg render name=$model view=$view config=reference:seed2 $line" | tee -a "$raw"
    done
    if [ -n "$images" ]; then
        mkdir -p "$images"
        for view in 30 150; do
            # shellcheck disable=SC2086
            "$svdag" render-sg "$work/$model.svdag" "$images/sg_${model}_reference_$view.png" --env "$env" \
                --mode reference --mesh "$mesh" $material --samples "$samples" --size "$size" --azimuth $view \
                --elevation 20 -q
            # shellcheck disable=SC2086
            "$svdag" render-sg "$work/$model.svdag" "$images/sg_${model}_mesh_$view.png" --env "$env" --mode mesh \
                --mesh "$mesh" $material --samples "$samples" --size "$size" --azimuth $view --elevation 20 -q
            for c in free:6 fixed:8 sh:2; do
                basis=${c%%:*}
                count=${c##*:}
                "$svdag" render-sg "$work/$model.svdag" "$images/sg_${model}_$basis${count}_$view.png" --env "$env" \
                    --sg "$work/$model.$basis$count.svsg" --size "$size" --azimuth $view --elevation 20 -q
            done
        done
    fi
done
run "$build/bench/bench_sg_gpu" --queries 2000000 | tee -a "$raw"

load_after=$(cut -d' ' -f1-3 /proc/loadavg)
/usr/bin/python3 "$root/bench/sg_report.py" "$raw" "$started" "$load_after" "$(nproc)" >"$output"
echo "run_sg.sh: wrote $output" >&2
