#!/bin/sh
# `svdag voxelize` end to end: exit codes of bad inputs, a file that
# validates, the summary, and byte-identical output for two runs.
# Usage: cli_voxelize_test.sh SVDAG DATA_DIR WORK_DIR
svdag=$1 data=$2 work=$3
fail=0
expect() {  # expect CODE DESCRIPTION command...
    want=$1 what=$2
    shift 2
    "$@" >"$work/cli.out" 2>"$work/cli.err"
    got=$?
    if [ "$got" != "$want" ]; then
        echo "FAIL: $what: exit $got, expected $want"; cat "$work/cli.err"; fail=1
    else
        echo "ok: $what (exit $got): $(head -c 200 "$work/cli.err" | tr '\n' ' ')"
    fi
}
expect 2 "missing input" "$svdag" voxelize "$work/nope.glb" "$work/x.svdag"
printf '{"asset": {"version": "2.0"}, "meshes": [' >"$work/cli_corrupt.gltf"
expect 3 "corrupt glTF" "$svdag" voxelize "$work/cli_corrupt.gltf" "$work/x.svdag"
printf '# nothing\nv 0 0 0\n' >"$work/cli_empty.obj"
expect 3 "empty scene" "$svdag" voxelize "$work/cli_empty.obj" "$work/x.svdag"
expect 1 "bad --parts" "$svdag" voxelize "$work/cli_empty.obj" "$work/x.svdag" --parts some
expect 1 "bad --samples" "$svdag" voxelize "$work/cli_empty.obj" "$work/x.svdag" --samples 0
printf 'newmtl m\nKd 0 1 0\nmap_Kd missing.png\n' >"$work/cli_tex.mtl"
printf 'mtllib cli_tex.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nf 1/1 2/1 3/1\nf 1/1 1/1 1/1\nf 1/1 2/1 4/1\n' >"$work/cli_tex.obj"
expect 0 "missing texture warns" "$svdag" voxelize "$work/cli_tex.obj" "$work/tex.svdag" --resolution 32
grep -q "texture not found: missing.png" "$work/cli.err" || { echo "FAIL: no missing-texture warning"; fail=1; }
grep -q "skipped 1 degenerate" "$work/cli.err" || { echo "FAIL: no degenerate warning"; fail=1; }
expect 0 "validate" "$svdag" validate "$work/tex.svdag"

# 16384^3 without a dense grid: two small triangles at opposite corners.
printf 'v 0 0 0\nv 0.01 0 0\nv 0 0.013 0.004\nv 1 1 1\nv 0.99 1 1\nv 1 0.99 0.993\nf 1 2 3\nf 4 5 6\n' >"$work/cli_far.obj"
expect 0 "16384^3" "$svdag" voxelize "$work/cli_far.obj" "$work/far.svdag" --resolution 16384
grep -q "voxels at 16384^3" "$work/cli.err" || { echo "FAIL: 16384^3 summary"; fail=1; }
expect 0 "16384^3 validates" "$svdag" validate "$work/far.svdag"

# One triangle at 2^21 per axis needs terabytes: refused from the estimate
# at once (it was an uncaught std::bad_alloc, exit 134), and the estimate is
# printed; a limit the user sets is honored.
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >"$work/cli_tri.obj"
expect 4 "one triangle at 2097152^3" "$svdag" voxelize "$work/cli_tri.obj" "$work/tri.svdag" --resolution 2097152
grep -q "about 2.2e+12 voxels" "$work/cli.err" || { echo "FAIL: no estimate"; fail=1; }
grep -q "above the limit" "$work/cli.err" || { echo "FAIL: no limit message"; fail=1; }
expect 4 "--max-memory honored" "$svdag" voxelize "$work/cli_tri.obj" "$work/tri.svdag" --resolution 4096 --max-memory 64M
expect 1 "bad --max-memory" "$svdag" voxelize "$work/cli_tri.obj" "$work/tri.svdag" --max-memory lots
[ ! -e "$work/tri.svdag" ] || { echo "FAIL: a refused job wrote its output"; fail=1; }
ls -A "$work" | grep -q '\.tmp-' && { echo "FAIL: temporary files left"; fail=1; }

fox="$data/mesh_textured/Fox/Fox.glb"
if [ -f "$fox" ]; then
    expect 0 "Fox" "$svdag" voxelize "$fox" "$work/fox1.svdag" --resolution 128 --parts per-mesh
    grep -q "voxels at 128^3" "$work/cli.err" || { echo "FAIL: no summary"; fail=1; }
    expect 0 "Fox again, one thread" "$svdag" voxelize "$fox" "$work/fox2.svdag" --resolution 128 --parts per-mesh --threads 1 -q
    cmp "$work/fox1.svdag" "$work/fox2.svdag" || { echo "FAIL: outputs differ"; fail=1; }
    expect 0 "Fox validates" "$svdag" validate "$work/fox1.svdag"
    expect 0 "geometry only" "$svdag" voxelize "$fox" "$work/fox3.svdag" --resolution 128 --no-colors -q
    expect 0 "info" "$svdag" info "$work/fox1.svdag"
    grep -q "svdag.color_space" "$work/cli.out" || { echo "FAIL: no color space metadata"; fail=1; }
fi
exit $fail
