#!/bin/sh
# convert_test.sh CASE SVDAG VDB_CHECK DATA_DIR WORK_DIR
#
# One converter test case: converts with `svdag convert`, validates with
# `svdag validate`, converts back and lets vdb_check (OpenVDB itself)
# compare voxel sets, transforms and values with the source. Exit 77 skips
# (shared data or pyopenvdb absent).
set -u
case_name=$1
svdag=$2
check=$3
data=$4
work=$5
rm -rf "$work"
mkdir -p "$work"
cd "$work" || exit 1

fail() {
    echo "FAIL: $*"
    exit 1
}

run() {
    echo "+ $*"
    "$@" || fail "exit $? from: $*"
}

# expect_error CODE TEXT COMMAND...: the command exits CODE and its stderr
# contains TEXT.
expect_error() {
    want=$1
    text=$2
    shift 2
    echo "+ $* (expecting exit $want, '$text')"
    "$@" 2>err.txt
    got=$?
    cat err.txt
    [ "$got" -eq "$want" ] || fail "exit $got instead of $want from: $*"
    grep -q -- "$text" err.txt || fail "message lacks '$text'"
}

need_data() {
    [ -f "$data/$1" ] || {
        echo "SKIP: $data/$1 not present"
        exit 77
    }
}

# roundtrip SRC[:GRID] MODE OUTGRID CONVERT-OPTIONS...
roundtrip() {
    src=$1
    mode=$2
    outgrid=$3
    shift 3
    file=${src%%:*}
    run "$svdag" convert "$file" rt.svdag -q "$@"
    run "$svdag" validate rt.svdag
    run "$svdag" convert rt.svdag rt.vdb -q
    run "$check" voxels "$src" "$mode" "rt.vdb:$outgrid"
}

case $case_name in
grids)
    need_data grids.vdb
    # Three fog grids all named "density": picked by index among the name.
    for i in 0 1 2; do
        spec=density
        [ "$i" -gt 0 ] && spec="density[$i]"
        roundtrip "$data/grids.vdb:$spec" threshold=0 density_voxels --grid density --grid-index $i
        run "$check" values "$data/grids.vdb:$spec" rt.vdb:density
    done
    # OpenVDB's own spelling of the second one works as a name too.
    roundtrip "$data/grids.vdb:density[1]" threshold=0 density_voxels --grid 'density[1]'
    ;;
smoke)
    need_data smoke.vdb
    roundtrip "$data/smoke.vdb:density" threshold=0 density_voxels
    run "$check" values "$data/smoke.vdb:density" rt.vdb:density
    roundtrip "$data/smoke.vdb:density" threshold=0.5 density_voxels --threshold 0.5 --zstd 3
    roundtrip "$data/smoke.vdb:density" active density --active --no-attributes
    ;;
sphere)
    need_data sphere.vdb
    roundtrip "$data/sphere.vdb:ls_sphere" surface ls_sphere
    roundtrip "$data/sphere.vdb:ls_sphere" active ls_sphere --active
    run "$svdag" convert rt.svdag mask.vdb -q --mask --compression zip
    run "$check" voxels "$data/sphere.vdb:ls_sphere" active mask.vdb:ls_sphere
    ;;
rocks)
    need_data rocks.nvdb # NanoVDB 32.6, ZIP
    roundtrip "$data/rocks.nvdb" surface surface
    roundtrip "$data/rocks.nvdb" active surface --active
    ;;
smoke_blosc)
    need_data smoke-blosc.nvdb # NanoVDB 32.4, BLOSC, float grid without class
    roundtrip "$data/smoke-blosc.nvdb" active voxels
    roundtrip "$data/smoke-blosc.nvdb" threshold=0.25 voxels --threshold 0.25
    ;;
vec_grid)
    need_data test_vec_grid.nvdb # NanoVDB 32.3, ZIP, Vec3f
    roundtrip "$data/test_vec_grid.nvdb" active voxels
    expect_error 4 "needs a float or double grid" "$svdag" convert "$data/test_vec_grid.nvdb" x.svdag --surface
    ;;
scene)
    run "$check" make scene.vdb
    run "$svdag" convert --list scene.vdb
    # Colors from Cd, 8-bit sRGB: within the quantisation step.
    roundtrip scene.vdb:density threshold=0 density --grid density --color-grid Cd
    run "$check" values scene.vdb:Cd rt.vdb:Cd 0.006
    roundtrip scene.vdb:density threshold=0 density --grid density --color-grid Cd --linear-color
    run "$check" values scene.vdb:Cd rt.vdb:Cd 0
    # The scalar attribute from another grid, and a threshold.
    roundtrip scene.vdb:density threshold=0.5 density_voxels --grid density --threshold 0.5
    run "$check" values scene.vdb:density rt.vdb:density
    # The second grid named density; a BoolGrid with an active tile.
    roundtrip 'scene.vdb:density[1]' threshold=0 density_voxels --grid density --grid-index 1
    roundtrip scene.vdb:flags active flags --grid flags
    roundtrip scene.vdb:surface surface surface --grid surface
    roundtrip scene.vdb:surface active surface --grid surface --active
    ;;
errors)
    need_data sphere.vdb
    need_data rocks.nvdb
    echo "not a VDB file" >text.vdb
    expect_error 3 "not an OpenVDB or NanoVDB file" "$svdag" convert text.vdb x.svdag
    head -c 400000 "$data/sphere.vdb" >cut.vdb
    expect_error 3 "truncated" "$svdag" convert cut.vdb x.svdag
    head -c 600000 "$data/rocks.nvdb" >cut.nvdb
    expect_error 3 "truncated" "$svdag" convert cut.nvdb x.svdag
    # The codec field of the segment header (byte 14) set to an unknown codec.
    { head -c 14 "$data/rocks.nvdb"; printf '\007\000'; tail -c +17 "$data/rocks.nvdb"; } >codec.nvdb
    expect_error 5 "codec 7" "$svdag" convert codec.nvdb x.svdag
    expect_error 4 "no grid named 'nosuch'" "$svdag" convert "$data/sphere.vdb" x.svdag --grid nosuch
    expect_error 4 "index 3" "$svdag" convert "$data/sphere.vdb" x.svdag --grid-index 3
    expect_error 4 "colors need a Vec3 grid" "$svdag" convert "$data/sphere.vdb" x.svdag --color-grid ls_sphere
    expect_error 2 "cannot open" "$svdag" convert missing.vdb x.svdag
    expect_error 1 "cannot tell the direction" "$svdag" convert "$data/sphere.vdb" x.txt
    echo "garbage" >bad.svdag
    expect_error 3 "" "$svdag" convert bad.svdag x.vdb
    [ ! -e x.svdag ] || fail "a failed conversion left x.svdag behind"
    ;;
lod)
    need_data sphere.vdb
    run "$svdag" convert "$data/sphere.vdb" s.svdag -q
    run "$svdag" convert s.svdag lod.vdb -q --lod-grids 3
    run "$check" grids lod.vdb
    for k in 1 2 3; do
        run "$check" lod lod.vdb:ls_sphere "lod.vdb:ls_sphere_lod$k"
    done
    ;;
pyopenvdb)
    need_data smoke.vdb
    /usr/bin/python3 -c 'import pyopenvdb' 2>/dev/null || {
        echo "SKIP: Debian's /usr/bin/python3 cannot import pyopenvdb"
        exit 77
    }
    run "$svdag" convert "$data/smoke.vdb" s.svdag -q
    run "$svdag" convert s.svdag s.vdb -q
    command -v vdb_print >/dev/null && run vdb_print s.vdb
    run env VDB_DATA="$data" /usr/bin/python3 - <<'EOF'
import pyopenvdb as vdb
grids, meta = vdb.readAll("s.vdb")
by_name = {g.name: g for g in grids}
assert set(by_name) == {"density", "density_voxels"}, by_name
voxels, density = by_name["density_voxels"], by_name["density"]
assert type(voxels).__name__ == "BoolGrid", type(voxels)
assert voxels.activeVoxelCount() == 1049275, voxels.activeVoxelCount()
assert density.activeVoxelCount() == 1049275
import os
src = vdb.read(os.path.join(os.environ["VDB_DATA"], "smoke.vdb"), "density")
acc, back = src.getConstAccessor(), density.getConstAccessor()
n = 0
for item in voxels.citerOnValues():
    c = item.min
    assert back.getValue(c) == acc.getValue(c), c
    n += 1
    if n == 2000:
        break
print("pyopenvdb ok:", voxels.activeVoxelCount(), "voxels, values match")
EOF
    ;;
*)
    fail "unknown case $case_name"
    ;;
esac
echo "PASS: $case_name"
