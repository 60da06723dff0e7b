#!/usr/bin/env bash
# Tests of `svdag render`. One CTest test per case:
#   render_test.sh CASE SVDAG PNG_PROBE WORKDIR [SHARED_DATA]
# Exit 0 pass, 1 fail, 77 skip (the mesh case without `svdag voxelize` or
# the shared meshes).
#
# The scene is an 8x8x8 block of voxels built from a point list, colored so
# that every view shows which way is which: x < 4 red, x >= 4 blue, the
# bottom layer (y = 0) yellow, the back half of the top layer (y = 7,
# z < 4) green. Orthographic views (--fov 0) of a 64x64 image fit the
# block to 96% of the image, so pixel 16 and 48 of a row or column fall
# well inside the halves of the block and pixel 0 outside it.
set -u

CASE=$1
SVDAG=$2
PROBE=$3
WORK=$4
DATA=${5:-}
export LC_ALL=C

rm -rf "$WORK"
mkdir -p "$WORK" || exit 1
cd "$WORK" || exit 1

FAILURES=0
fail() {
    echo "FAIL: $*" >&2
    FAILURES=$((FAILURES + 1))
}

# run EXPECTED_EXIT NAME COMMAND...: stdout to NAME.out, stderr to NAME.err.
run() {
    local expected=$1 name=$2
    shift 2
    "$@" >"$name.out" 2>"$name.err"
    local code=$?
    if [ "$code" -ne "$expected" ]; then
        fail "$name: '$*' exited $code, expected $expected; stderr:"
        sed 's/^/    /' "$name.err" >&2
        return 1
    fi
    return 0
}

expect_grep() { # FILE PATTERN (fixed string)
    grep -qF -- "$2" "$1" || fail "$1 lacks '$2'; holds: $(head -c 500 "$1")"
}

# pixel PNG X,Y EXPECTED_RGB
pixel() {
    local got
    got=$("$PROBE" "$1" "$2") || { fail "$1: cannot probe $2"; return; }
    [ "$got" = "$3" ] || fail "$1 pixel $2 is '$got', expected '$3'"
}

make_block() {
    local x y z r g b
    for ((x = 0; x < 8; x++)); do
        for ((y = 0; y < 8; y++)); do
            for ((z = 0; z < 8; z++)); do
                if ((y == 0)); then r=255 g=255 b=0
                elif ((y == 7 && z < 4)); then r=0 g=255 b=0
                elif ((x < 4)); then r=255 g=0 b=0
                else r=0 g=0 b=255
                fi
                echo "$x $y $z $r $g $b"
            done
        done
    done >block.xyz
    run 0 build "$SVDAG" build block.xyz block.svdag --quiet || exit 1
}

RED="255 0 0" BLUE="0 0 255" GREEN="0 255 0" YELLOW="255 255 0" BLACK="0 0 0"
ORTHO=(--size 64x64 --fov 0 --shade flat --background 000000 --quiet)

case "$CASE" in
views)
    make_block
    run 0 front "$SVDAG" render block.svdag front.png --view front "${ORTHO[@]}"
    pixel front.png 16,32 "$RED"
    pixel front.png 48,32 "$BLUE"
    pixel front.png 16,2 "$RED"         # top layer, front half: not green
    pixel front.png 48,61 "$YELLOW"     # bottom layer
    pixel front.png 0,0 "$BLACK"
    pixel front.png 63,63 "$BLACK"
    run 0 back "$SVDAG" render block.svdag back.png --view back "${ORTHO[@]}"
    pixel back.png 16,32 "$BLUE"        # mirrored: +x is on the left
    pixel back.png 48,32 "$RED"
    pixel back.png 16,2 "$GREEN"        # the back half of the top layer
    run 0 top "$SVDAG" render block.svdag top.png --view top "${ORTHO[@]}"
    pixel top.png 16,16 "$GREEN"        # image up is the back (-z)
    pixel top.png 48,16 "$GREEN"
    pixel top.png 16,48 "$RED"
    pixel top.png 48,48 "$BLUE"
    run 0 bottom "$SVDAG" render block.svdag bottom.png --view bottom "${ORTHO[@]}"
    pixel bottom.png 16,16 "$YELLOW"
    pixel bottom.png 48,48 "$YELLOW"
    run 0 left "$SVDAG" render block.svdag left.png --view left "${ORTHO[@]}"
    pixel left.png 16,2 "$GREEN"        # image right is the front (+z)
    pixel left.png 48,2 "$RED"
    pixel left.png 48,32 "$RED"
    run 0 right "$SVDAG" render block.svdag right.png --view right "${ORTHO[@]}"
    pixel right.png 16,2 "$BLUE"        # image right is the back (-z)
    pixel right.png 48,2 "$GREEN"
    # Angles replace the named view's: azimuth 90 is the right view.
    run 0 azimuth "$SVDAG" render block.svdag azimuth.png --azimuth 90 --elevation 0 "${ORTHO[@]}"
    cmp -s right.png azimuth.png || fail "--azimuth 90 --elevation 0 differs from --view right"
    # z up: the front is the -y side (the yellow layer), up is +z.
    run 0 zup "$SVDAG" render block.svdag zup.png --view front --up z "${ORTHO[@]}"
    pixel zup.png 16,32 "$YELLOW"
    ;;
shading)
    make_block
    # Perspective iso view with the default shading: the block is in the
    # middle, the corners show the background, and lit red stays red.
    run 0 iso "$SVDAG" render block.svdag iso.png --size 96x64 --background 102030
    expect_grep iso.err "96x64"
    [ "$("$PROBE" iso.png size)" = "96 64" ] || fail "iso.png is not 96x64"
    pixel iso.png 0,0 "16 32 48"
    pixel iso.png 95,63 "16 32 48"
    [ "$("$PROBE" iso.png 48,32)" != "16 32 48" ] || fail "iso.png center shows the background"
    run 0 lit "$SVDAG" render block.svdag lit.png --view front --size 64x64 --fov 0 --quiet
    read -r r g b < <("$PROBE" lit.png 16,32)
    { [ "$g" = 0 ] && [ "$b" = 0 ] && [ "$r" -gt 150 ] && [ "$r" -lt 255 ]; } ||
        fail "lit front face should be a darker pure red, is '$r $g $b'"
    # The side faces of the iso view are lit differently.
    run 0 iso_flat "$SVDAG" render block.svdag iso_flat.png --size 96x64 --quiet
    cmp -s iso.png iso_flat.png && fail "background color had no effect"
    # Any thread count gives the same image.
    run 0 one "$SVDAG" render block.svdag one.png --threads 1 --size 80x80 --quiet
    run 0 three "$SVDAG" render block.svdag three.png --threads 3 --size 80x80 --quiet
    cmp -s one.png three.png || fail "1 and 3 threads give different images"
    # No color stream: grey.
    run 0 build_grey "$SVDAG" build block.xyz grey.svdag --input-format xyz --quiet
    run 0 grey "$SVDAG" render grey.svdag grey.png --view front --size 64 --fov 0 --shade flat
    expect_grep grey.err "no color attribute"
    pixel grey.png 32,32 "200 200 200"
    ;;
levels)
    make_block
    run 0 build_lod "$SVDAG" build block.xyz lod.svdag --lod --quiet
    # Level 0 is the root: one cube over the whole 8^3 grid (the block) in
    # its mean color.
    run 0 root "$SVDAG" render lod.svdag root.png --view front --level 0 "${ORTHO[@]}"
    c=$("$PROBE" root.png 32,32)
    pixel root.png 2,2 "$c"
    pixel root.png 61,61 "$c"
    pixel root.png 0,0 "$BLACK"
    for other in "$RED" "$BLUE" "$BLACK"; do
        [ "$c" != "$other" ] || fail "level 0 cube has color '$c'"
    done
    # The full depth is the same as no --level.
    run 0 full "$SVDAG" render lod.svdag full.png --view front --level 3 "${ORTHO[@]}"
    run 0 plain "$SVDAG" render block.svdag plain.png --view front "${ORTHO[@]}"
    cmp -s full.png plain.png || fail "LOD file at full depth differs from the leaf file"
    # Level 1: 4^3 cubes; the left and right halves differ.
    run 0 half "$SVDAG" render lod.svdag half.png --view front --level 1 "${ORTHO[@]}"
    [ "$("$PROBE" half.png 16,40)" != "$("$PROBE" half.png 48,40)" ] ||
        fail "level 1 halves have the same color"
    # A leaf-mode file says what coarse cubes show.
    run 0 leaf_level "$SVDAG" render block.svdag leaf.png --level 1 --size 32
    expect_grep leaf_level.err "no LOD attributes"
    ;;
bad_inputs)
    make_block
    run 2 missing "$SVDAG" render nothing.svdag out.png
    expect_grep missing.err "nothing.svdag"
    echo "not a voxel file" >text.svdag
    run 3 not_svdag "$SVDAG" render text.svdag out.png
    expect_grep not_svdag.err "text.svdag"
    head -c 200 block.svdag >short.svdag
    run 3 truncated "$SVDAG" render short.svdag out.png
    run 1 no_output "$SVDAG" render block.svdag
    expect_grep no_output.err "needs INPUT.svdag and OUTPUT.png"
    run 1 extra "$SVDAG" render block.svdag a.png b.png
    run 1 unknown "$SVDAG" render block.svdag out.png --sharpen
    expect_grep unknown.err "--sharpen"
    run 1 size0 "$SVDAG" render block.svdag out.png --size 0x5
    expect_grep size0.err "--size"
    run 1 size_text "$SVDAG" render block.svdag out.png --size wide
    run 1 size_big "$SVDAG" render block.svdag out.png --size 20000x10
    run 1 view "$SVDAG" render block.svdag out.png --view sideways
    expect_grep view.err "sideways"
    run 1 shade "$SVDAG" render block.svdag out.png --shade toon
    run 1 fov "$SVDAG" render block.svdag out.png --fov 200
    run 1 elevation "$SVDAG" render block.svdag out.png --elevation 91
    run 1 zoom "$SVDAG" render block.svdag out.png --zoom 0
    run 1 background "$SVDAG" render block.svdag out.png --background 12345z
    run 1 up "$SVDAG" render block.svdag out.png --up x
    run 1 threads "$SVDAG" render block.svdag out.png --threads 0
    run 1 level "$SVDAG" render block.svdag out.png --level 9
    expect_grep level.err "depth is 3"
    run 1 part "$SVDAG" render block.svdag out.png --part 1
    expect_grep part.err "1 part"
    [ -e out.png ] && fail "a failed render wrote out.png"
    # Output that cannot be written: no image, no temporary file left.
    run 2 no_dir "$SVDAG" render block.svdag missing/dir/out.png --size 8
    expect_grep no_dir.err "missing/dir/out.png"
    mkdir taken.png
    run 2 is_dir "$SVDAG" render block.svdag taken.png --size 8
    ls | grep -q '\.tmp\.' && fail "temporary file left behind: $(ls)"
    # A failed render leaves an earlier image untouched.
    run 0 first "$SVDAG" render block.svdag keep.png --size 8 --quiet
    cp keep.png keep.orig
    run 3 again "$SVDAG" render short.svdag keep.png --size 8
    cmp -s keep.png keep.orig || fail "failed render changed keep.png"
    run 0 help "$SVDAG" render --help
    expect_grep help.out "usage: svdag render"
    ;;
mesh)
    # Real meshes through `svdag voxelize`: the 6-channel color + normal
    # stream, and parts voxelized at different depths drawn over the same
    # box.
    fox=$DATA/mesh_textured/Fox/Fox.glb helmet=$DATA/mesh_textured/FlightHelmet/FlightHelmet.gltf
    if ! "$SVDAG" voxelize --help >/dev/null 2>&1 || [ ! -f "$fox" ] || [ ! -f "$helmet" ]; then
        echo "SKIP: needs svdag voxelize and the shared meshes" >&2
        exit 77
    fi
    run 0 vox_fox "$SVDAG" voxelize "$fox" fox.svdag --resolution 64 --normals --quiet || exit 1
    run 0 fox "$SVDAG" render fox.svdag fox.png --view front --size 64 --background 000000
    grep -q "no color" fox.err && fail "the color + normal stream was not taken as color"
    # The chest, seen from the front, is white fur.
    read -r r g b < <("$PROBE" fox.png 32,32)
    { [ "$r" -gt 150 ] && [ "$g" -gt 150 ] && [ "$b" -gt 150 ]; } ||
        fail "fox chest should be light, is '$r $g $b'"
    run 0 fox_face "$SVDAG" render fox.svdag fox_face.png --view front --size 64 --background 000000 --shade face
    cmp -s fox.png fox_face.png && fail "stored normals did not change the shading"
    # Parts at depth 6 and 4 in one file: the coarse parts cover the same
    # box (the wooden base at the bottom, the helmet at the top) as at full
    # depth, with larger voxels.
    run 0 vox_parts "$SVDAG" voxelize "$helmet" parts.svdag --resolution 64 --parts per-mesh \
        --part-depths 6,4,4,4,4,4 --quiet || exit 1
    run 0 vox_full "$SVDAG" voxelize "$helmet" full.svdag --resolution 64 --parts per-mesh --quiet || exit 1
    for f in parts full; do
        run 0 "render_$f" "$SVDAG" render $f.svdag $f.png --view front --size 128 --background 000000 --quiet
        for p in 64,118 64,20 40,118 88,118; do
            [ "$("$PROBE" $f.png $p)" != "$BLACK" ] || fail "$f.png: no voxel at pixel $p"
        done
        pixel $f.png 2,2 "$BLACK"
    done
    ;;
*)
    echo "unknown case $CASE" >&2
    exit 1
    ;;
esac

if [ "$FAILURES" -ne 0 ]; then
    echo "$CASE: $FAILURES failure(s)" >&2
    exit 1
fi
exit 0
