#!/bin/sh
# svdag bake-sg, fit-sg and render-sg at tiny sizes: outputs, determinism,
# every render mode, --compare, and the exit codes and messages of bad
# inputs (tools/EXIT_CODES.md).
# Usage: cli_sg.sh SVDAG SHARED_DATA WORK
set -u
svdag=$1
data=$2
work=$3
spot=$data/mesh_textured/spot/spot_triangulated.obj
tex=$data/mesh_textured/spot/spot_texture.png
env=$data/env/potsdamer_platz_1k.hdr
if [ ! -f "$spot" ] || [ ! -f "$env" ]; then
    echo "SKIP: $data is absent"
    exit 77
fi
mkdir -p "$work"
fail() {
    echo "FAIL: $*"
    exit 1
}
# expect CODE command...: runs it, output in $work/out.txt and err.txt.
expect() {
    want=$1
    shift
    "$@" >"$work/out.txt" 2>"$work/err.txt"
    got=$?
    if [ "$got" -ne "$want" ]; then
        cat "$work/err.txt"
        fail "exit $got, expected $want: $*"
    fi
}
tiny="--texture $tex --roughness 0.25 --resolution 16 --directions 4 --samples 1 --diffuse-samples 4 --visibility-samples 64 --lobes 3 --visibility-lobes 2"

expect 0 "$svdag" bake-sg "$spot" "$env" "$work/spot.svdag" $tiny --light-field "$work/spot.svlf"
grep -q "voxels at 16^3" "$work/err.txt" || fail "no bake summary"
for f in spot.svdag spot.svsg spot.svlf; do [ -s "$work/$f" ] || fail "$f missing"; done
expect 0 "$svdag" validate "$work/spot.svdag"
# Deterministic for a seed, whatever the thread count.
expect 0 "$svdag" bake-sg "$spot" "$env" "$work/again.svdag" $tiny --threads 1 -q
cmp -s "$work/spot.svsg" "$work/again.svsg" || fail "the same bake gave another side file"
expect 0 "$svdag" bake-sg "$spot" "$env" "$work/seed.svdag" $tiny --seed 9 -q
cmp -s "$work/spot.svsg" "$work/seed.svsg" && fail "another seed gave the same side file"

# Fits of the kept light field, baselines included.
expect 0 "$svdag" fit-sg "$work/spot.svlf" "$work/sh.svsg" --basis sh --lobes 2
grep -q "light-field error" "$work/err.txt" || fail "no fit summary"
expect 0 "$svdag" fit-sg "$work/spot.svlf" "$work/fixed.svsg" --basis fixed --lobes 6 -q
expect 0 "$svdag" fit-sg "$work/spot.svlf" "$work/free.svsg" --lobes 2 --encoding rgb12 --sweeps 1
grep -q "filterability" "$work/err.txt" || fail "no filterability line"

# Every render mode.
view="--size 40 --view front -q"
for mode in sg visibility environment; do
    expect 0 "$svdag" render-sg "$work/spot.svdag" "$work/$mode.png" --env "$env" --sg "$work/spot.svsg" --mode $mode $view
    [ -s "$work/$mode.png" ] || fail "no $mode render"
done
expect 0 "$svdag" render-sg "$work/spot.svdag" "$work/ref.exr" --env "$env" --mode reference --mesh "$spot" \
    --texture "$tex" --roughness 0.25 --samples 2 $view
expect 0 "$svdag" render-sg "$work/spot.svdag" "$work/sg.exr" --env "$env" --sg "$work/spot.svsg" --compare "$work/ref.exr" $view
grep -q "^psnr [0-9.]* rmse [0-9.]* pixels [1-9][0-9]*$" "$work/out.txt" || fail "no psnr line: $(cat "$work/out.txt")"
expect 0 "$svdag" render-sg "$work/spot.svdag" "$work/sh.png" --env "$env" --sg "$work/sh.svsg" $view
expect 0 "$svdag" render-sg "$work/spot.svdag" "$work/lf.png" --env "$env" --light-field "$work/spot.svlf" $view
expect 0 "$svdag" render-sg "$work/spot.svdag" "$work/mesh.png" --env "$env" --mode mesh --mesh "$spot" \
    --texture "$tex" --roughness 0.25 --samples 1 $view
# Two views of the model differ.
expect 0 "$svdag" render-sg "$work/spot.svdag" "$work/side.png" --env "$env" --sg "$work/spot.svsg" --size 40 --view left -q
cmp -s "$work/sg.png" "$work/side.png" && fail "two views gave the same image"

# Bad inputs.
expect 1 "$svdag" bake-sg "$spot" "$env"
expect 1 "$svdag" bake-sg "$spot" "$env" "$work/x.svdag" --lobes 17
expect 1 "$svdag" bake-sg "$spot" "$env" "$work/x.svdag" --resolution 16 --roughness 2
expect 2 "$svdag" bake-sg "$spot" "$work/missing.hdr" "$work/x.svdag" $tiny
grep -q "missing.hdr" "$work/err.txt" || fail "the missing map is not named"
head -c 100000 "$env" >"$work/cut.hdr"
expect 3 "$svdag" bake-sg "$spot" "$work/cut.hdr" "$work/x.svdag" $tiny
grep -q "ends before" "$work/err.txt" || fail "no message for a cut map: $(cat "$work/err.txt")"
cp "$tex" "$work/png.exr"
expect 3 "$svdag" bake-sg "$spot" "$work/png.exr" "$work/x.svdag" $tiny
expect 3 "$svdag" bake-sg "$spot" "$env" "$work/x.svdag" --texture "$tex" --resolution 16
grep -q "no materials" "$work/err.txt" || fail "no message for a mesh without materials"
grep -q -- "--roughness" "$work/err.txt" || fail "no hint for a mesh without materials"
expect 1 "$svdag" render-sg "$work/spot.svdag" "$work/x.png" --sg "$work/spot.svsg"
expect 1 "$svdag" render-sg "$work/spot.svdag" "$work/x.tga" --env "$env" --sg "$work/spot.svsg"
expect 0 "$svdag" bake-sg "$spot" "$env" "$work/big.svdag" $tiny --resolution 32 -q
expect 3 "$svdag" render-sg "$work/spot.svdag" "$work/x.png" --env "$env" --sg "$work/big.svsg" $view
grep -q "do not match" "$work/err.txt" || fail "no message for a side file of another model"
head -c 300 "$work/spot.svsg" >"$work/cut.svsg"
expect 3 "$svdag" render-sg "$work/spot.svdag" "$work/x.png" --env "$env" --sg "$work/cut.svsg" $view
head -c 1000 "$work/spot.svlf" >"$work/cut.svlf"
expect 3 "$svdag" fit-sg "$work/cut.svlf" "$work/x.svsg"
echo "cli_sg: ok"
