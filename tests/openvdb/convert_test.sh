#!/bin/sh
# convert_test.sh CASE SVDAG VDB_CHECK DATA_DIR WORK_DIR [NVDB_MAKE MAKE_SOLID_CUBE]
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
nvdb_make=${6:-}
solid_cube=${7:-}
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
    # Its values become the scalar stream, as smoke.vdb's do (none before).
    run "$check" values "$data/smoke-blosc.nvdb" rt.vdb:voxels_value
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
tiles)
    # A valid 3.4 KB file of 2^42 voxels: written as OpenVDB tiles, not
    # voxels (it grew without bound before), and read back only within
    # the memory limit.
    run "$solid_cube" 14 cube14.svdag
    run "$svdag" convert cube14.svdag cube14.vdb --format json >out.json
    grep -q '"tiles": [1-9]' out.json || fail "no tiles reported: $(cat out.json)"
    run "$check" count cube14.vdb:voxels 4398046511104
    [ "$(wc -c <cube14.vdb)" -lt 100000 ] || fail "cube14.vdb is not made of tiles"
    expect_error 4 "above the limit" "$svdag" convert cube14.vdb back.svdag
    # 2^63 voxels: 2^27 root tiles, refused from the estimate at once.
    run "$solid_cube" 21 cube21.svdag
    expect_error 4 "134217728 root tiles" "$svdag" convert cube21.svdag cube21.vdb --max-memory 1G
    [ ! -e cube21.vdb ] || fail "a refused conversion wrote its output"
    [ -z "$(ls -A | grep 'tmp')" ] || fail "temporary files left: $(ls -A)"
    ;;
roundtrip)
    # svdag -> vdb -> svdag keeps voxels, colors and placement by default
    # (the colors were taken as geometry before).
    {
        echo "# x y z r g b"
        i=0
        while [ $i -lt 40 ]; do
            echo "$((i * 3 - 50)) $((i % 7 - 20)) $((i * i % 97)) $((i * 6)) $((255 - i * 5)) $((i * 37 % 256))"
            i=$((i + 1))
        done
    } >points.xyz
    run "$svdag" build points.xyz a.svdag --depth 8 --zstd
    run "$svdag" convert a.svdag a.vdb
    run "$svdag" convert a.vdb b.svdag
    run "$svdag" compare a.svdag b.svdag
    run "$svdag" extract a.svdag a.txt
    run "$svdag" extract b.svdag b.txt
    cmp a.txt b.txt || fail "the voxels or colors changed on the way"
    run "$svdag" extract a.svdag a.grid.txt --grid
    run "$svdag" extract b.svdag b.grid.txt --grid
    cmp a.grid.txt b.grid.txt || fail "the grid placement (origin, depth) changed on the way"
    ;;
points)
    # A point data grid: its voxels and the mean Cd are kept, the rest is
    # reported, never dropped silently (exit 0 and silence before).
    run "$check" make-points points.vdb points_ref.vdb
    "$svdag" convert points.vdb p.svdag --format json >out.json 2>err.txt || fail "exit $?"
    cat err.txt
    grep -q "3000 points: the voxels that contain points are converted; the positions inside the voxels are dropped" err.txt ||
        fail "the dropped positions are not reported"
    grep -q "the point attributes id cannot be stored" err.txt || fail "the dropped attribute is not reported"
    grep -q '"kind": "points"' out.json || fail "no points entry in JSON"
    grep -q '"kind": "attribute", "name": "points"' out.json || fail "no attribute entry in JSON"
    grep -q '"attribute": "color"' out.json || fail "Cd not kept as the color"
    run "$svdag" convert p.svdag p.vdb -q
    run "$check" voxels points.vdb:points active p.vdb:points
    run "$check" values points_ref.vdb:Cd p.vdb:points.Cd 0.006
    ;;
multigrid)
    # A file of several grids: the one converted and every other one named.
    run "$check" make scene.vdb
    "$svdag" convert scene.vdb s.svdag --format json >out.json 2>err.txt || fail "exit $?"
    cat err.txt
    # OpenVDB lists grids by name: 'Cd' comes first, and its colors are
    # kept as the attribute.
    grep -q '"attribute": "color"' out.json || fail "the first grid (Cd) did not keep its colors"
    for grid in "'density' \\[0\\] (float)" "'density' \\[1\\] (float)" "'flags' (bool)" "'surface' (float)"; do
        grep -q "grid $grid is not converted" err.txt || fail "grid $grid not reported"
    done
    [ "$(grep -o '"kind": "grid"' out.json | wc -l)" -eq 4 ] || fail "4 dropped grids expected in JSON"
    grep -q "keep it as the scalar attribute with --scalar-grid density --scalar-grid-index 1" err.txt ||
        fail "no hint how to keep the second density grid"
    ;;
nvdb_batch)
    # An fVDB grid batch: one record holding several grids (rejected as
    # "disagrees with its file record" and listed as 1 grid before).
    run "$nvdb_make" batch batch.nvdb ref
    "$svdag" convert --list batch.nvdb >list.txt || fail "list"
    cat list.txt
    [ "$(wc -l <list.txt)" -eq 3 ] || fail "3 grids expected"
    for i in 0 1 2; do
        run "$svdag" convert batch.nvdb b$i.svdag -q --grid z --grid-index $i
        run "$svdag" convert b$i.svdag b$i.vdb -q
        run "$check" voxels "ref$i.nvdb" surface "b$i.vdb:z"
    done
    # The real file, when it is there (fvdb/tests/data/batch.nvdb of the
    # OpenVDB repository: 4 grids in one record; not part of this project).
    if [ -n "${SVDAG_FVDB_BATCH:-}" ] && [ -f "$SVDAG_FVDB_BATCH" ]; then
        "$svdag" convert --list "$SVDAG_FVDB_BATCH" >real.txt || fail "list of the fVDB batch"
        [ "$(wc -l <real.txt)" -eq 4 ] || fail "4 grids expected in $SVDAG_FVDB_BATCH"
        run "$svdag" convert "$SVDAG_FVDB_BATCH" real.svdag -q --grid-index 3
    else
        echo "note: SVDAG_FVDB_BATCH not set; the generated batch stands for fvdb/tests/data/batch.nvdb"
    fi
    ;;
nvdb_index)
    # NanoVDB 32.6 index grids (OnIndex was reported as type "End", the
    # 32.3 table): converted as topology, in a ZIP segment and as a raw
    # grid buffer, with leaves of 96 and 160 bytes.
    run "$nvdb_make" index onindex.nvdb ref.nvdb onindex
    run "$nvdb_make" index mask.nvdb ref.nvdb onindexmask raw
    "$svdag" convert --list onindex.nvdb >list.txt || fail "list"
    cat list.txt
    grep -q "OnIndex index voxels=6709" list.txt || fail "the type or class is not named"
    for f in onindex mask; do
        run "$svdag" convert $f.nvdb $f.svdag
        run "$svdag" convert $f.svdag $f.vdb -q
        run "$check" voxels ref.nvdb active "$f.vdb:index"
    done
    ;;
nvdb_unnamed)
    # Unnamed grids are chosen by index, as any role.
    run "$nvdb_make" unnamed unnamed.nvdb
    "$svdag" convert unnamed.nvdb a.svdag 2>err.txt || fail "default conversion"
    cat err.txt
    grep -q "grid #1 (unnamed) (Vec3f) is not converted; keep it as the colors with --color-grid-index 1" err.txt ||
        fail "no hint for the unnamed grid"
    run "$svdag" info a.svdag >info.txt
    grep -q "1 x f32, scalar" info.txt || fail "the float grid of unknown class did not keep its values"
    run "$svdag" convert unnamed.nvdb c.svdag --color-grid-index 1 --format json
    run "$svdag" info c.svdag >info.txt
    grep -q "3 x u8, color-srgb" info.txt || fail "no color stream from grid 1"
    run "$svdag" convert unnamed.nvdb s.svdag --scalar-grid-index 0
    run "$svdag" info s.svdag >info.txt
    grep -q "1 x f32, scalar" info.txt || fail "no scalar stream from grid 0"
    run "$svdag" convert unnamed.nvdb v.svdag --grid-index 1
    ;;
openvdb_crash)
    # Three bytes of grids.vdb changed (found by mutating it): OpenVDB 10
    # corrupts its heap reading the file and aborts. The command reads
    # .vdb files in a child process, so it reports a damaged file instead
    # of crashing (exit 134 before), and writes nothing.
    need_data grids.vdb
    cp "$data/grids.vdb" damaged.vdb
    chmod u+w damaged.vdb
    patch_byte() { printf "$(printf '\\%03o' "$2")" | dd of=damaged.vdb bs=1 seek="$1" conv=notrunc 2>/dev/null; }
    patch_byte 66927 62
    patch_byte 103858 62
    patch_byte 197846 176
    "$svdag" convert damaged.vdb d.svdag 2>err.txt
    code=$?
    cat err.txt
    [ "$code" -eq 3 ] || fail "exit $code instead of 3 (3: a damaged file)"
    [ ! -e d.svdag ] || fail "a damaged input left an output"
    [ -z "$(ls -A | grep 'tmp')" ] || fail "temporary files left: $(ls -A)"
    ;;
openvdb_metadata)
    # One byte of grids.vdb changed (found by mutating it): a string length
    # inside the first grid's metadata, after which OpenVDB read a length of
    # gigabytes and filled a string that large for minutes. The layout check
    # walks each grid's metadata within its bytes first.
    need_data grids.vdb
    cp "$data/grids.vdb" damaged.vdb
    chmod u+w damaged.vdb
    printf '\061' | dd of=damaged.vdb bs=1 seek=685 conv=notrunc 2>/dev/null
    start=$(date +%s)
    expect_error 3 "metadata name at byte 742" "$svdag" convert damaged.vdb d.svdag
    [ $(($(date +%s) - start)) -lt 20 ] || fail "the refusal took too long"
    ;;
huge_tile)
    # 33 bytes of tree, 6.9e10 voxels: refused at once (the traversal
    # expanded it, hanging, before).
    run "$check" make-tile huge.vdb
    start=$(date +%s)
    expect_error 4 "68719476737 active voxels" "$svdag" convert huge.vdb h.svdag
    [ $(($(date +%s) - start)) -lt 20 ] || fail "the refusal took too long"
    ;;
*)
    fail "unknown case $case_name"
    ;;
esac
echo "PASS: $case_name"
