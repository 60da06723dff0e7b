#!/usr/bin/env bash
# Fixture of test_codec_bounds: the shared textured meshes voxelized with
# their colours at a small resolution, one file each in OUT.
#   voxelize_meshes.sh SVDAG DATA OUT [RESOLUTION]
# Without the shared data, or a tool without `voxelize`, it writes nothing
# (the test then skips its mesh case).
set -u
svdag=$1 data=$2 out=$3 res=${4:-128}
rm -rf "$out" && mkdir -p "$out" || exit 1
"$svdag" --help 2>&1 | grep -q voxelize || { echo "no voxelize in this svdag"; exit 0; }
m=$data/mesh_textured
[ -d "$m" ] || { echo "no shared meshes at $m"; exit 0; }
run() { # name input [options]
    local name=$1 input=$2
    shift 2
    [ -f "$input" ] || { echo "missing $input"; return 0; }
    "$svdag" voxelize "$input" "$out/${name}_$res.svdag" --resolution "$res" --threads 2 --quiet "$@" ||
        { echo "voxelize $name failed"; exit 1; }
}
run FlightHelmet "$m/FlightHelmet/FlightHelmet.gltf"
run Fox "$m/Fox/Fox.glb"
run spot "$m/spot/spot_triangulated.obj" --texture "$m/spot/spot_texture.png"
run tea_set "$m/tea_set_01/tea_set_01_1k.gltf"
ls "$out"
