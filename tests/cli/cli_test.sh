#!/usr/bin/env bash
# Command-line tests of the svdag tool. One CTest test per case:
#   cli_test.sh CASE SVDAG WORKDIR [extra arguments of the case]
# Exit 0 pass, 1 fail, 77 skip (SKIP_RETURN_CODE).
set -u

CASE=$1
SVDAG=$2
WORK=$3
shift 3
PYTHON=${PYTHON:-python3}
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

expect_empty() {
    [ -s "$1" ] && fail "$1 should be empty, holds: $(head -c 300 "$1")"
    return 0
}

expect_grep() { # FILE PATTERN (fixed string)
    grep -qF -- "$2" "$1" || fail "$1 lacks '$2'; holds: $(head -c 500 "$1")"
}

need_python() {
    if ! "$PYTHON" -c 'import json' 2>/dev/null; then
        echo "SKIP: $PYTHON is needed to parse the JSON output" >&2
        exit 77
    fi
}

# json_check FILE EXPRESSION: EXPRESSION (python, over `d`) must be true.
json_check() {
    "$PYTHON" -c '
import json, sys
d = json.load(open(sys.argv[1]))
if not eval(sys.argv[2]):
    sys.exit("false: " + sys.argv[2])' "$1" "$2" || fail "$1: $2"
}

# A deterministic point list with negative coordinates, duplicates (whose
# last color must win), comments, blank lines and CR LF endings.
make_points() { # FILE WITH_COLORS
    awk -v colors="$2" 'BEGIN {
        srand(12345)
        print "# svdag cli test points"
        print ""
        for (i = 0; i < 3000; i++) {
            x = int(rand() * 90) - 40; y = int(rand() * 37) - 3; z = int(rand() * 60)
            if (i % 97 == 0) { x = 7; y = 8; z = 9 }   # repeated position
            if (colors == 1)
                printf "%d %d %d %d %d %d%s\n", x, y, z, int(rand() * 256), int(rand() * 256), i % 256, (i % 5 == 0 ? "\r" : "")
            else
                printf "%d\t%d  %d%s\n", x, y, z, (i % 7 == 0 ? "  # comment" : "")
        }
    }' >"$1"
}

# The unique voxels of a text point list, last color winning, sorted.
expected_voxels() { # FILE
    tr -d '\r' <"$1" | sed 's/#.*//' | awk 'NF > 0 {
        key = $1 " " $2 " " $3
        value[key] = (NF == 6 ? " " $4 " " $5 " " $6 : "")
    } END { for (k in value) print k value[k] }' | sort
}

case_text_roundtrip() {
    make_points colored.xyz 1
    make_points plain.txt 0
    expected_voxels colored.xyz >colored.expected
    expected_voxels plain.txt >plain.expected
    [ -s colored.expected ] || fail "no expected voxels"
    for options in "" "--counters per-pointer" "--lod" "--zstd" "--zstd 3 --threads 2" \
                   "--counters per-node --depth 12" "--resolution 1000" "--transport" \
                   "--transport --lod --counters per-pointer --zstd"; do
        tag=$(printf 'x%s' "$options" | tr -c 'a-z0-9' '_')
        # shellcheck disable=SC2086
        run 0 "build$tag" "$SVDAG" build colored.xyz "c$tag.svdag" $options || continue
        expect_empty "build$tag.out"
        expect_grep "build$tag.err" "voxels"
        run 0 "extract$tag" "$SVDAG" extract "c$tag.svdag" "c$tag.xyz" || continue
        expect_empty "extract$tag.out"
        sort "c$tag.xyz" >"c$tag.sorted"
        cmp -s "c$tag.sorted" colored.expected ||
            fail "options '$options': extracted colored voxels differ: $(diff "c$tag.sorted" colored.expected | head -5)"
    done
    run 0 build_plain "$SVDAG" build plain.txt plain.svdag --quiet
    expect_empty build_plain.err
    run 0 extract_plain "$SVDAG" extract plain.svdag - && sort extract_plain.out >plain.sorted
    cmp -s plain.sorted plain.expected || fail "extracted plain voxels differ"
    # geometry only: --counters none drops the colors (with a warning)
    run 0 build_none "$SVDAG" build colored.xyz none.svdag --counters none
    expect_grep build_none.err "colors dropped"
    run 0 extract_none "$SVDAG" extract none.svdag - && sort extract_none.out >none.sorted
    cut -d' ' -f1-3 colored.expected | sort >colored.geometry
    cmp -s none.sorted colored.geometry || fail "--counters none geometry differs"
    # --format xyz drops colors from a colored list; --format xyzrgb needs them
    run 0 build_forced "$SVDAG" build colored.xyz forced.svdag --input-format xyz -q
    run 4 extract_forced_rgb "$SVDAG" extract forced.svdag - --format xyzrgb
    expect_empty extract_forced_rgb.out
    run 0 extract_forced "$SVDAG" extract forced.svdag - && sort extract_forced.out >forced.sorted
    cmp -s forced.sorted colored.geometry || fail "--input-format xyz build kept colors or lost voxels"
    # a box at the top of the i32 range: its grid must start lower ([GEOM-005])
    printf '2147483647 5 5\n2147483646 -3 7\n' >top.xyz
    run 0 build_top "$SVDAG" build top.xyz top.svdag -q &&
        run 0 extract_top "$SVDAG" extract top.svdag - &&
        { sort extract_top.out | cmp -s - <(sort top.xyz) || fail "top-of-range voxels differ"; }
    # grid coordinates are the input shifted by its bounding-box minimum
    run 0 extract_grid "$SVDAG" extract cx.svdag - --grid --format xyz
    min=$(cut -d' ' -f1-3 colored.expected | awk 'NR == 1 { mx = $1; my = $2; mz = $3 }
        { if ($1 < mx) mx = $1; if ($2 < my) my = $2; if ($3 < mz) mz = $3 }
        END { print mx, my, mz }')
    read -r mx my mz <<<"$min"
    awk -v mx="$mx" -v my="$my" -v mz="$mz" '{ print $1 - mx, $2 - my, $3 - mz }' \
        colored.geometry | sort >grid.expected
    sort extract_grid.out >grid.sorted
    cmp -s grid.sorted grid.expected || fail "--grid coordinates are not the shifted input"
}

case_binary_roundtrip() {
    need_python
    # Written by an independent encoder: the format as POINTLISTS.md states it.
    "$PYTHON" - <<'EOF' || fail "cannot write the .svpts input"
import struct, random
random.seed(7)
points = [(random.randint(-500, 500), random.randint(-2**31, -2**31 + 300), random.randint(0, 700),
           random.randint(0, 255), random.randint(0, 255), random.randint(0, 255)) for _ in range(2000)]
with open("in.svpts", "wb") as f:
    f.write(b"SVPTS\0\0\1" + struct.pack("<IIQ", 1, 0, len(points)))
    for p in points:
        f.write(struct.pack("<iiiBBB", *p))
last = {}
for p in points:
    last[p[:3]] = p[3:]
with open("in.expected", "w") as f:
    for k, v in last.items():
        f.write("%d %d %d %d %d %d\n" % (k + v))
geometry = [p[:3] for p in points[:500]]
with open("geometry.svpts", "wb") as f:
    f.write(b"SVPTS\0\0\1" + struct.pack("<IIQ", 0, 0, len(geometry)))
    for p in geometry:
        f.write(struct.pack("<iii", *p))
with open("geometry.expected", "w") as f:
    for k in set(geometry):
        f.write("%d %d %d\n" % k)
EOF
    sort -o in.expected in.expected
    sort -o geometry.expected geometry.expected
    run 0 build "$SVDAG" build in.svpts in.svdag -q || return
    run 0 extract_text "$SVDAG" extract in.svdag - && sort extract_text.out >text.sorted
    cmp -s text.sorted in.expected || fail "binary input: extracted voxels differ"
    # .svdag -> .svpts -> .svdag -> text must be the identity
    run 0 extract_bin "$SVDAG" extract in.svdag out.svpts || return
    "$PYTHON" - <<'EOF' || fail "out.svpts header or size is wrong"
import struct, os
data = open("out.svpts", "rb").read()
assert data[:8] == b"SVPTS\0\0\1", data[:8]
flags, reserved, count = struct.unpack("<IIQ", data[8:24])
assert flags == 1 and reserved == 0, (flags, reserved)
assert len(data) == 24 + 15 * count, (len(data), count)
assert count == sum(1 for _ in open("in.expected")), count
EOF
    run 0 rebuild "$SVDAG" build out.svpts again.svdag -q || return
    run 0 extract_again "$SVDAG" extract again.svdag again.txt && sort again.txt >again.sorted
    cmp -s again.sorted in.expected || fail "svpts round trip differs"
    # without colors
    run 0 build_geometry "$SVDAG" build geometry.svpts geometry.svdag -q || return
    run 0 extract_geometry "$SVDAG" extract geometry.svdag geometry_out.svpts || return
    "$PYTHON" -c '
import struct
d = open("geometry_out.svpts", "rb").read()
flags, _, n = struct.unpack("<IIQ", d[8:24])
assert flags == 0 and len(d) == 24 + 12 * n
pts = sorted("%d %d %d" % struct.unpack_from("<iii", d, 24 + 12 * i) for i in range(n))
exp = sorted(l.strip() for l in open("geometry.expected"))
assert pts == exp, "points differ"' || fail "geometry-only svpts round trip differs"
}

case_info_validate() {
    need_python
    make_points colored.xyz 1
    unique=$(expected_voxels colored.xyz | wc -l)
    run 0 build "$SVDAG" build colored.xyz "a b.svdag" -q || return
    run 0 info_text "$SVDAG" info "a b.svdag"
    for field in "format version: 1.0" "depth: 7" "counter mode: per-node" "voxels: $unique" \
                 "geometry-info" "geometry-level" "part-table" "svdag.generator" \
                 "svdag.source: colored.xyz" "bits per voxel:" "leaf level" "color-srgb"; do
        expect_grep info_text.out "$field"
    done
    expect_empty info_text.err
    run 0 info_json "$SVDAG" info "a b.svdag" --format json
    "$PYTHON" -m json.tool info_json.out >/dev/null || fail "info json does not parse"
    json_check info_json.out "d['file'] == 'a b.svdag' and d['version'] == {'major': 1, 'minor': 0}"
    json_check info_json.out "d['file_size'] == $(stat -c %s "a b.svdag")"
    json_check info_json.out "d['geometry']['depth'] == 7 and d['geometry']['voxel_count'] == $unique"
    json_check info_json.out "d['geometry']['counter_mode'] == 'per-node' and d['geometry']['attribute_mode'] == 'leaf'"
    json_check info_json.out "len(d['levels']) == 6 and d['levels'][-1]['leaf']"
    json_check info_json.out "d['levels'][0]['nodes'] == 1 and all(l['bytes'] > 0 for l in d['levels'])"
    json_check info_json.out "len(d['parts']) == 1 and d['parts'][0]['voxel_count'] == $unique"
    json_check info_json.out "d['attribute_streams'][0]['channel_count'] == 3 and d['attribute_streams'][0]['element_count'] == $unique"
    json_check info_json.out "d['metadata']['svdag.source'] == 'colored.xyz' and d['metadata']['svdag.generator'].startswith('svdag ')"
    origin=$(expected_voxels colored.xyz | awk 'NR == 1 { mx = $1; my = $2; mz = $3 }
        { if ($1 < mx) mx = $1; if ($2 < my) my = $2; if ($3 < mz) mz = $3 }
        END { print mx ", " my ", " mz }')
    json_check info_json.out "d['geometry']['origin'] == [$origin]"
    expect_grep info_text.out "origin: ${origin//,/}"
    json_check info_json.out "abs(d['bits_per_voxel'] - 8.0 * d['file_size'] / $unique) < 1e-3"
    json_check info_json.out "0 < d['dag_bits_per_voxel'] < d['bits_per_voxel']"
    json_check info_json.out "[s['type_name'] for s in d['sections']].count('geometry-level') == 6"
    json_check info_json.out "all(s['offset'] % 64 == 0 for s in d['sections'])"
    run 0 info_zstd_build "$SVDAG" build colored.xyz z.svdag --zstd -q
    run 0 info_zstd "$SVDAG" info z.svdag --format=json
    json_check info_zstd.out "'zstd' in d['required_features']['names'] and any(s['codec'] == 'zstd' for s in d['sections'])"
    run 0 info_transport_build "$SVDAG" build colored.xyz t.svdag --transport -q
    run 0 info_transport "$SVDAG" info t.svdag --format=json
    json_check info_transport.out "'coded-geometry' in d['required_features']['names'] and [s['type_name'] for s in d['sections']].count('geometry-coded') == d['geometry']['depth'] and 'geometry-level' not in [s['type_name'] for s in d['sections']]"

    run 0 validate_text "$SVDAG" validate "a b.svdag" z.svdag
    expect_grep validate_text.out "a b.svdag: valid"
    expect_grep validate_text.out "z.svdag: valid"
    expect_empty validate_text.err
    head -c 100 /dev/urandom >garbage.svdag
    run 3 validate_mixed "$SVDAG" validate "a b.svdag" garbage.svdag --format json
    "$PYTHON" -m json.tool validate_mixed.out >/dev/null || fail "validate json does not parse"
    json_check validate_mixed.out "len(d) == 2 and d[0]['valid'] and not d[1]['valid']"
    json_check validate_mixed.out "d[0]['file'] == 'a b.svdag' and d[0]['result_code'] == 0 and d[0]['rule'] is None"
    json_check validate_mixed.out "set(d[1]) == {'file', 'valid', 'result', 'result_code', 'rule', 'offset', 'message', 'errors', 'warnings', 'infos', 'issues'}"
    json_check validate_mixed.out "d[0]['issues'] == [] and d[1]['errors'] >= 1 and d[1]['issues'][0]['severity'] == 'error'"
    json_check validate_mixed.out "set(d[1]['issues'][0]) == {'severity', 'result', 'result_code', 'rule', 'offset', 'section', 'message'}"
    json_check validate_mixed.out "d[1]['result_code'] != 0 and isinstance(d[1]['result'], str)"
}

case_bad_inputs() {
    need_python
    make_points good.xyz 1
    run 0 build "$SVDAG" build good.xyz good.svdag -q || return

    # usage errors: exit 1, a message on stderr, nothing on stdout
    run 1 no_command "$SVDAG"
    run 1 unknown_command "$SVDAG" frobnicate
    run 1 info_no_file "$SVDAG" info
    run 1 info_unknown_option "$SVDAG" info good.svdag --bogus
    run 1 info_bad_format "$SVDAG" info good.svdag --format yaml
    run 1 build_one_arg "$SVDAG" build good.xyz
    run 1 build_bad_depth "$SVDAG" build good.xyz x.svdag --depth 99
    run 1 build_bad_counters "$SVDAG" build good.xyz x.svdag --counters sometimes
    run 1 build_lod_without_counters "$SVDAG" build good.xyz x.svdag --lod --counters none
    run 1 build_unknown_extension "$SVDAG" build good.svdag x.svdag
    run 1 build_depth_and_resolution "$SVDAG" build good.xyz x.svdag --depth 8 --resolution 256
    run 1 extract_bad_part "$SVDAG" extract good.svdag - --part 5
    run 1 validate_no_file "$SVDAG" validate
    for name in no_command unknown_command info_no_file build_bad_depth extract_bad_part; do
        expect_empty "$name.out"
        [ -s "$name.err" ] || fail "$name: no message on stderr"
    done
    [ -e x.svdag ] && fail "a failed build left x.svdag behind"
    run 0 help "$SVDAG" --help
    expect_grep help.out "exit codes"
    run 0 build_help "$SVDAG" build --help
    expect_grep build_help.out "usage: svdag build"
    run 0 version "$SVDAG" --version
    expect_grep version.out "svdag "

    # missing files: I/O error, exit 2
    run 2 info_missing "$SVDAG" info does-not-exist.svdag
    expect_grep info_missing.err "svdag info: does-not-exist.svdag:"
    run 2 validate_missing "$SVDAG" validate does-not-exist.svdag
    run 2 extract_missing "$SVDAG" extract does-not-exist.svdag out.xyz
    run 2 build_missing "$SVDAG" build does-not-exist.xyz out.svdag
    [ -e out.svdag ] && fail "a failed build created out.svdag"

    # garbage, truncated and damaged files: invalid, exit 3
    printf 'this is not a voxel file at all\n' >garbage.svdag
    run 3 info_garbage "$SVDAG" info garbage.svdag
    expect_empty info_garbage.out
    expect_grep info_garbage.err "svdag info: garbage.svdag: "
    run 3 validate_garbage "$SVDAG" validate garbage.svdag
    expect_grep validate_garbage.out "garbage.svdag: invalid: "
    : >empty.svdag
    run 3 validate_empty "$SVDAG" validate empty.svdag
    size=$(stat -c %s good.svdag)
    head -c $((size / 2)) good.svdag >truncated.svdag
    run 3 validate_truncated "$SVDAG" validate truncated.svdag
    expect_grep validate_truncated.out "truncated.svdag: invalid: "
    run 3 extract_truncated "$SVDAG" extract truncated.svdag t.xyz
    [ -e t.xyz ] && fail "extract of an invalid file created t.xyz"
    # flip one byte in the last section: a section checksum catches it
    "$PYTHON" -c '
import sys
d = bytearray(open("good.svdag", "rb").read())
d[-1] ^= 0x40
open("damaged.svdag", "wb").write(d)'
    run 3 validate_damaged "$SVDAG" validate damaged.svdag --format json
    json_check validate_damaged.out "not d[0]['valid'] and d[0]['rule'] is not None and d[0]['offset'] is not None"
    run 3 validate_damaged_text "$SVDAG" validate damaged.svdag
    grep -qE '^damaged.svdag: invalid: .+ \[[A-Z]+-[0-9]+\]( at byte [0-9]+)?' validate_damaged_text.out ||
        fail "damaged file line lacks a rule id: $(cat validate_damaged_text.out)"
    # then one line per finding, here the damaged section's checksum
    grep -qE '^  error \[DIR-005\] at byte [0-9]+ \(section [0-9]+\): checksum mismatch: ' \
        validate_damaged_text.out || fail "no finding line: $(cat validate_damaged_text.out)"
    # every damaged section is listed, not only the first
    "$PYTHON" -c '
d = bytearray(open("good.svdag", "rb").read())
d[-1] ^= 0x40
n = int.from_bytes(d[32:36], "little")
first = int.from_bytes(d[64 + 8:64 + 16], "little")
d[first + 1] ^= 0x40
open("damaged2.svdag", "wb").write(d)'
    run 3 validate_damaged2 "$SVDAG" validate damaged2.svdag --format json
    json_check validate_damaged2.out "len({i['section'] for i in d[0]['issues'] if i['rule'] == 'DIR-005'}) == 2"
    # CR LF translation of the identifier is reported as transfer damage
    "$PYTHON" -c '
d = open("good.svdag", "rb").read()
open("crlf.svdag", "wb").write(d[:6] + b"\r\r\n" + d[8:])'
    run 3 validate_crlf "$SVDAG" validate crlf.svdag

    # malformed point lists: the message names the line, exit 3
    printf '1 2 3\n# fine\n\n4 5 x\n' >bad_token.xyz
    run 3 bad_token "$SVDAG" build bad_token.xyz x.svdag
    expect_grep bad_token.err "line 4"
    expect_grep bad_token.err "svdag build: bad_token.xyz: "
    printf '1 2 3\n4 5\n' >two_numbers.xyz
    run 3 two_numbers "$SVDAG" build two_numbers.xyz x.svdag
    expect_grep two_numbers.err "line 2"
    printf '1 2 3 10 20 30\n1 2 4 10 20 300\n' >bad_color.xyz
    run 3 bad_color "$SVDAG" build bad_color.xyz x.svdag
    expect_grep bad_color.err "line 2"
    printf '1 2 3 10 20 30\n\n\n1 2 4\n' >mixed.xyz
    run 3 mixed "$SVDAG" build mixed.xyz x.svdag
    expect_grep mixed.err "line 4"
    printf '1 2 3\n1 2 99999999999\n' >big.xyz
    run 3 big "$SVDAG" build big.xyz x.svdag
    expect_grep big.err "line 2"
    printf '1 2 3\n4 5 6\n1 2 3 4 5 6 7\n' >seven.xyz
    run 3 seven "$SVDAG" build seven.xyz x.svdag
    expect_grep seven.err "line 3"
    printf '1 2 3\n4 5 6\n' >rgb_required.xyz
    run 3 rgb_required "$SVDAG" build rgb_required.xyz x.svdag --input-format xyzrgb
    expect_grep rgb_required.err "line 1"
    [ -e x.svdag ] && fail "a failed build created x.svdag"
    # coordinates that do not fit: runtime error
    printf '0 0 0\n2000000 0 0\n' >wide.xyz
    run 0 wide_default "$SVDAG" build wide.xyz wide.svdag -q
    run 4 wide_depth "$SVDAG" build wide.xyz x.svdag --depth 10
    printf '%s 0 0\n%s 0 0\n' -2147483648 2147483647 >too_wide.xyz
    run 4 too_wide "$SVDAG" build too_wide.xyz x.svdag

    # binary point lists whose header lies
    "$PYTHON" - <<'EOF'
import struct
hdr = lambda flags, res, n: b"SVPTS\0\0\1" + struct.pack("<IIQ", flags, res, n)
open("huge_count.svpts", "wb").write(hdr(0, 0, 2**62) + b"\0" * 24)
open("short.svpts", "wb").write(hdr(1, 0, 3) + b"\0" * 30)
open("trailing.svpts", "wb").write(hdr(0, 0, 1) + b"\0" * 13)
open("bad_magic.svpts", "wb").write(b"SVPTS\0\0\2" + struct.pack("<IIQ", 0, 0, 0))
open("bad_flags.svpts", "wb").write(hdr(6, 0, 0))
open("bad_reserved.svpts", "wb").write(hdr(0, 1, 0))
open("tiny.svpts", "wb").write(b"SVPTS\0")
EOF
    for f in huge_count short trailing bad_magic bad_flags bad_reserved tiny; do
        run 3 "svpts_$f" "$SVDAG" build "$f.svpts" x.svdag
        expect_grep "svpts_$f.err" "svdag build: $f.svpts: "
    done
    expect_grep svpts_huge_count.err "count"
    [ -e x.svdag ] && fail "a failed build created x.svdag"
    return 0
}

case_vox() {
    VOX_DUMP=$1
    DATA=$2
    if [ ! -d "$DATA" ] || ! ls "$DATA"/*.vox >/dev/null 2>&1; then
        echo "SKIP: no .vox test data in $DATA (../shared/data/vox)" >&2
        exit 77
    fi
    for vox in "$DATA"/*.vox; do
        name=$(basename "$vox" .vox)
        run 0 "dump_$name" "$VOX_DUMP" "$vox" || continue
        sort "dump_$name.out" >"$name.expected"
        run 0 "dump_world_$name" "$VOX_DUMP" "$vox" --world || continue
        sort "dump_world_$name.out" >"$name.world"
        run 0 "build_$name" "$SVDAG" build "$vox" "$name.svdag" -q || continue
        run 0 "validate_$name" "$SVDAG" validate "$name.svdag" || continue
        expect_grep "validate_$name.out" "$name.svdag: valid"
        run 0 "extract_$name" "$SVDAG" extract "$name.svdag" "$name.xyz" --grid --format xyzrgb ||
            continue
        sort "$name.xyz" >"$name.sorted"
        cmp -s "$name.sorted" "$name.expected" ||
            fail "$name: voxels or colors differ from the importer ($(wc -l <"$name.sorted") vs $(wc -l <"$name.expected") lines): $(diff "$name.sorted" "$name.expected" | head -4)"
        run 0 "extract_world_$name" "$SVDAG" extract "$name.svdag" - --format xyzrgb || continue
        sort "extract_world_$name.out" >"$name.world.sorted"
        cmp -s "$name.world.sorted" "$name.world" ||
            fail "$name: index-space coordinates differ from the importer's"
        echo "ok: $name ($(wc -l <"$name.expected") voxels)"
    done
    # A MagicaVoxel model is z-up: the file says so and render follows it
    # unless --up says otherwise.
    model="$DATA/chr_mayor.vox"
    if [ -f "$model" ]; then
        run 0 up_build "$SVDAG" build "$model" up.svdag -q
        run 0 up_info "$SVDAG" info up.svdag
        expect_grep up_info.out "svdag.up_axis: z"
        run 0 up_default "$SVDAG" render up.svdag default.png --size 48x48 --view front -q
        run 0 up_z "$SVDAG" render up.svdag z.png --size 48x48 --view front --up z -q
        run 0 up_y "$SVDAG" render up.svdag y.png --size 48x48 --view front --up y -q
        cmp -s default.png z.png || fail "render of a .vox build does not default to its z up axis"
        cmp -s default.png y.png && fail "render --up y of a .vox build looks like z up"
        # A point list has no convention: no key, y up.
        printf '0 0 0\n1 2 3\n' >pts.xyz
        run 0 up_points "$SVDAG" build pts.xyz pts.svdag -q
        run 0 up_points_info "$SVDAG" info pts.svdag
        grep -q "svdag.up_axis" up_points_info.out && fail "a point list build claims an up axis"
    fi
}

# Peak resident set of a command, in KiB, into NAME.rss; exit status kept.
run_measured() { # EXPECTED_EXIT NAME COMMAND...
    local expected=$1 name=$2
    shift 2
    "$PYTHON" -c '
import resource, subprocess, sys
with open(sys.argv[1] + ".out", "wb") as out, open(sys.argv[1] + ".err", "wb") as err:
    code = subprocess.run(sys.argv[2:], stdout=out, stderr=err).returncode
open(sys.argv[1] + ".rss", "w").write("%d\n" % resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
sys.exit(code)' "$name" "$@"
    local code=$?
    if [ "$code" -ne "$expected" ]; then
        fail "$name: '$*' exited $code, expected $expected; stderr:"
        sed 's/^/    /' "$name.err" >&2
        return 1
    fi
    return 0
}

expect_rss_below() { # NAME KIB
    local rss
    rss=$(cat "$1.rss")
    [ "$rss" -lt "$2" ] || fail "$1: peak resident set $rss KiB, expected below $2 KiB"
}

# Issue 11 items 2, 4 and 9: small files that decode to gigabytes, FIFOs,
# a file rewritten while it renders, ranges and depths outside what exists.
case_hostile_input() {
    need_python
    local make_hostile=$1
    run 0 make_hostile "$make_hostile" . || return
    # 133 KB, four 1 GiB streams: refused by the memory bound on their first
    # use, with what to raise; the metadata bomb likewise; a few MB of
    # memory either way.
    run_measured 3 info_four_gib "$SVDAG" info four_gib_streams.svdag
    expect_grep info_four_gib.err "[LIM-001]"
    expect_grep info_four_gib.err "--max-memory"
    expect_rss_below info_four_gib 200000
    run_measured 3 validate_bomb "$SVDAG" validate metadata_bomb.svdag
    expect_grep validate_bomb.out "  error [LIM-001]"
    expect_rss_below validate_bomb 200000
    run_measured 3 info_bomb "$SVDAG" info metadata_bomb.svdag --format json
    expect_rss_below info_bomb 200000
    # A 128 MiB stream in 20 KB: refused by default, decoded when allowed.
    run 3 info_stream "$SVDAG" info stream_128_mib.svdag
    run 0 info_stream_allowed "$SVDAG" info stream_128_mib.svdag --max-memory 512M
    expect_grep info_stream_allowed.out "134217728 elements"
    run 1 info_bad_max_memory "$SVDAG" info stream_128_mib.svdag --max-memory lots
    expect_grep info_bad_max_memory.err "--max-memory"
    run 0 validate_stream_allowed "$SVDAG" validate stream_128_mib.svdag --max-memory=1G
    run 0 info_stream_unbounded "$SVDAG" info stream_128_mib.svdag --max-memory none
    if "$SVDAG" convert --help >/dev/null 2>&1; then
        # svdag -> vdb reads the .svdag with the same bound: refused with
        # the rule, within a few MB, nothing written; decoded when allowed.
        run_measured 4 convert_four_gib "$SVDAG" convert four_gib_streams.svdag out.vdb
        expect_grep convert_four_gib.err "[LIM-001]"
        expect_rss_below convert_four_gib 200000
        [ ! -e out.vdb ] || fail "a refused conversion wrote out.vdb"
        run 4 convert_stream "$SVDAG" convert stream_128_mib.svdag out.vdb
        run 0 convert_stream_allowed "$SVDAG" convert stream_128_mib.svdag out.vdb --max-memory 2G
        rm -f out.vdb
    fi

    # A colour stream no reader can decode (its chunk index has an unknown
    # section codec [DIR-004]): the file is valid, the geometry extracts
    # and renders, and each command says what it left out.
    run 0 validate_undecodable "$SVDAG" validate undecodable_colors.svdag
    run 0 extract_undecodable "$SVDAG" extract undecodable_colors.svdag undecodable.xyz
    expect_grep extract_undecodable.err "cannot be decoded"
    [ "$(wc -l < undecodable.xyz)" -gt 1000 ] || fail "extract_undecodable: voxels missing"
    run 5 extract_undecodable_rgb "$SVDAG" extract undecodable_colors.svdag u.xyz --format xyzrgb
    expect_grep extract_undecodable_rgb.err "cannot be decoded"
    run 0 render_undecodable "$SVDAG" render undecodable_colors.svdag undecodable.png --size 64
    expect_grep render_undecodable.err "cannot be decoded"

    # FIFOs are refused at once, never waited on (timeout 124 would fail).
    mkfifo pipe.svdag pipe.xyz || { fail "mkfifo failed"; return; }
    run 2 info_fifo timeout 20 "$SVDAG" info pipe.svdag
    expect_grep info_fifo.err "FIFO"
    run 2 validate_fifo timeout 20 "$SVDAG" validate pipe.svdag
    run 2 extract_fifo timeout 20 "$SVDAG" extract pipe.svdag out.xyz
    run 2 render_fifo timeout 20 "$SVDAG" render pipe.svdag out.png
    run 2 encode_fifo timeout 20 "$SVDAG" encode pipe.svdag out.svdag --codec raw
    run 2 build_fifo timeout 20 "$SVDAG" build pipe.xyz out.svdag
    if "$SVDAG" convert --help >/dev/null 2>&1; then
        run 2 convert_fifo timeout 20 "$SVDAG" convert pipe.svdag out.vdb
        expect_grep convert_fifo.err "FIFO"
    fi
    expect_grep build_fifo.err "FIFO"
    run 2 directory_input "$SVDAG" info .
    if "$SVDAG" voxelize --help >/dev/null 2>&1; then
        run 2 voxelize_fifo timeout 20 "$SVDAG" voxelize pipe.xyz out.svdag
        # The smallest grid is one 4^3 brick: --depth 1 is a usage error
        # (it was advertised, then failed with "invalid argument").
        run 1 voxelize_depth_1 "$SVDAG" voxelize model.obj out.svdag --depth 1
        expect_grep voxelize_depth_1.err "2..21"
        run 0 voxelize_help "$SVDAG" voxelize --help
        grep -q "1\.\.21" voxelize_help.out && fail "voxelize --help still offers depth 1"
    fi

    # A file truncated and rewritten in place while it renders: the
    # renderer works from its own copy (mapped, it crashed or failed).
    run 0 demo "$SVDAG" demo scene.svdag --resolution 256 --quiet || return
    "$SVDAG" render scene.svdag scene.png --size 1024x1024 --threads 1 --progress \
        >render_rewritten.out 2>render_rewritten.err &
    local pid=$! size waited=0
    # Rewrite once the render has opened the file: its first progress line
    # comes after the open (a fixed sleep lost the race on a loaded machine).
    while ! grep -q "render" render_rewritten.err 2>/dev/null && kill -0 "$pid" 2>/dev/null &&
        [ "$waited" -lt 600 ]; do
        sleep 0.1
        waited=$((waited + 1))
    done
    size=$(stat -c %s scene.svdag)
    : >scene.svdag
    head -c "$size" /dev/urandom >scene.svdag
    wait "$pid"
    local code=$?
    [ "$code" -eq 0 ] || fail "render of a file rewritten meanwhile exited $code: $(cat render_rewritten.err)"
    [ -s scene.png ] || fail "render of a file rewritten meanwhile wrote no image"
    run 3 info_rewritten "$SVDAG" info scene.svdag
}

# What scripts rely on (issue 12, item 4): --format json on every command
# that prints a result, one JSON document on stdout and nothing else there;
# notes on stderr when an option is rounded; exit 7 naming the limit; the
# zstd default; image formats of render; help that matches itself.
case_scripting() {
    need_python
    make_points colored.xyz 1
    unique=$(expected_voxels colored.xyz | wc -l)

    # build: the summary as JSON on stdout, the note of the rounding on stderr.
    run 0 build_json "$SVDAG" build colored.xyz c.svdag --format json --resolution 100 || return
    json_check build_json.out "d['voxels'] == $unique and d['input_points'] == 3000"
    json_check build_json.out "d['depth'] == 7 and d['resolution'] == 128 and d['output'] == 'c.svdag'"
    json_check build_json.out "d['file_bytes'] == $(stat -c %s c.svdag) and d['codec'] == 'none'"
    json_check build_json.out "abs(d['bits_per_voxel'] - 8.0 * d['file_bytes'] / d['voxels']) < 1e-3"
    expect_grep build_json.err "--resolution 100 rounded up to 128"
    run 0 build_exact "$SVDAG" build colored.xyz c2.svdag --resolution 128 -q
    expect_empty build_exact.err
    # --format with an input format: the deprecated alias still works, says so.
    run 0 build_alias "$SVDAG" build colored.xyz alias.svdag --format xyz -q
    expect_grep build_alias.err "deprecated"
    run 0 build_input_format "$SVDAG" build colored.xyz input.svdag --input-format xyz --format json
    json_check build_input_format.out "d['voxels'] == $unique"
    run 0 alias_info "$SVDAG" info alias.svdag --format json
    json_check alias_info.out "d['attribute_streams'] == []"
    run 1 build_bad_format "$SVDAG" build colored.xyz x.svdag --format yaml
    expect_grep build_bad_format.err "text or json"

    # The default zstd level is the fast one; 19 stays for archives.
    run 0 zstd_default "$SVDAG" build colored.xyz z3.svdag --zstd --format json
    json_check zstd_default.out "d['codec'] == 'zstd' and d['zstd_level'] == 3"
    run 0 zstd_19 "$SVDAG" build colored.xyz z19.svdag --zstd 19 --format json
    json_check zstd_19.out "d['zstd_level'] == 19"
    [ "$(stat -c %s z19.svdag)" -le "$(stat -c %s z3.svdag)" ] || fail "--zstd 19 larger than the default level"
    cmp -s z19.svdag z3.svdag && fail "--zstd and --zstd 19 wrote the same bytes: the default is still 19"

    # info: the geometry as stored is part of the file, never larger.
    run 0 geometry_only "$SVDAG" build colored.xyz g.svdag --counters none --zstd -q
    run 0 info_g "$SVDAG" info g.svdag --format json
    json_check info_g.out "0 < d['geometry_stored_bits_per_voxel'] <= d['bits_per_voxel']"
    run 0 info_g_text "$SVDAG" info g.svdag
    expect_grep info_g_text.out "(geometry as stored)"
    expect_grep info_g_text.out "(geometry levels decoded)"
    grep -q "DAG only" info_g_text.out && fail "info still labels a figure 'DAG only'"
    # The transport form's coded sections are its stored geometry.
    run 0 transport "$SVDAG" build colored.xyz t.svdag --transport --format json
    json_check transport.out "d['geometry'] == 'transport'"
    json_check build_json.out "d['geometry'] == 'dag'"
    run 0 info_t "$SVDAG" info t.svdag --format json
    json_check info_t.out "0 < d['geometry_stored_bits_per_voxel'] <= d['bits_per_voxel']"

    # encode and compare.
    run 0 encode_json "$SVDAG" encode c.svdag native.svdag --codec native --error 0.1 --format json
    json_check encode_json.out "d['input'] == 'c.svdag' and d['output'] == 'native.svdag' and not d['bound_missed']"
    json_check encode_json.out "d['streams'][0]['codec'] == 'native' and d['streams'][0]['reencoded']"
    json_check encode_json.out "d['streams'][0]['max_error'] <= d['streams'][0]['bound'] == 0.1"
    json_check encode_json.out "d['streams'][0]['over_bound'] == 0"
    json_check encode_json.out "d['streams'][0]['bits_per_element_after'] < d['streams'][0]['bits_per_element_before']"
    expect_empty encode_json.err
    # Random colours: fixed-ia misses the bound; the JSON says so with exit 6.
    run 6 encode_missed "$SVDAG" encode c.svdag ia.svdag --codec fixed-ia --error 0.1 --format json
    json_check encode_missed.out "d['bound_missed'] and d['streams'][0]['over_bound'] > 0"
    json_check encode_missed.out "d['streams'][0]['max_error'] > d['streams'][0]['bound']"
    run 0 compare_same "$SVDAG" compare c.svdag c2.svdag --format json
    json_check compare_same.out "d['a'] == 'c.svdag' and d['b'] == 'c2.svdag' and d['comparable']"
    json_check compare_same.out "d['psnr'] is None and d['max_error'] == 0 and d['exceeded'] == [] and d['within_tolerance']"
    run 7 compare_tolerance "$SVDAG" compare c.svdag ia.svdag --tolerance 0.001 --format json
    json_check compare_tolerance.out "d['exceeded'] == ['tolerance'] and not d['within_tolerance'] and d['elements'] == $unique"
    expect_grep compare_tolerance.err "exceeds --tolerance 0.001"
    run 7 compare_psnr "$SVDAG" compare c.svdag ia.svdag --tolerance 1 --min-psnr 90
    expect_grep compare_psnr.err "below --min-psnr 90"
    grep -q "exceeds --tolerance" compare_psnr.err && fail "compare blames --tolerance when only --min-psnr failed"
    expect_grep compare_psnr.out "psnr:"
    run 7 compare_geometry "$SVDAG" compare c.svdag g.svdag --format json
    json_check compare_geometry.out "d['comparable'] is False and d['b'] == 'g.svdag' and len(d['difference']) > 0"

    # Progress: never in a pipe unless asked for.
    run 0 progress_off "$SVDAG" build colored.xyz p1.svdag
    grep -q "adding voxels" progress_off.err && fail "progress drawn into a pipe"
    run 0 progress_on "$SVDAG" build colored.xyz p2.svdag --progress
    expect_grep progress_on.err "adding voxels"
    run 0 progress_quiet "$SVDAG" build colored.xyz p3.svdag --progress -q
    expect_empty progress_quiet.err

    # render: a .jpg is a JPEG; an unknown extension is refused, nothing written.
    run 0 render_jpg "$SVDAG" render c.svdag view.jpg --size 32x24 -q
    [ "$(head -c 3 view.jpg | od -An -tx1 | tr -d ' ')" = ffd8ff ] || fail "view.jpg is not a JPEG"
    run 0 render_png "$SVDAG" render c.svdag view.PNG --size 32x24 -q
    [ "$(head -c 4 view.PNG | od -An -tx1 | tr -d ' ')" = 89504e47 ] || fail "view.PNG is not a PNG"
    run 1 render_gif "$SVDAG" render c.svdag view.gif
    expect_grep render_gif.err ".png, .jpg or .jpeg"
    [ -e view.gif ] && fail "render wrote view.gif"

    # voxelize (builds with the mesh converter): a coloured PLY point cloud.
    if "$SVDAG" --help | grep -q '^  voxelize'; then
        { printf 'ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n'
          printf 'property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n'
          printf 'end_header\n0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n0 0 1 9 9 9\n'; } >cloud.ply
        run 0 voxelize_json "$SVDAG" voxelize cloud.ply cloud.svdag --resolution 1000 --format json
        json_check voxelize_json.out "d['input_kind'] == 'point-cloud' and d['points'] == 4 and d['voxels'] == 4"
        json_check voxelize_json.out "d['resolution'] == 1024 and d['depth'] == 10 and d['file_bytes'] == $(stat -c %s cloud.svdag)"
        expect_grep voxelize_json.err "--resolution 1000 rounded up to 1024"
        # A mesh with nothing to colour it gets no (uniform) colour stream;
        # the same mesh with a coloured material gets one.
        printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n' >bare.obj
        { echo 'mtllib tinted.mtl'; echo 'usemtl red'; grep -v '^f' bare.obj; grep '^f' bare.obj; } >tinted.obj
        printf 'newmtl red\nKd 0.8 0.1 0.1\n' >tinted.mtl
        run 0 voxelize_bare "$SVDAG" voxelize bare.obj bare.svdag --resolution 16
        expect_grep voxelize_bare.err "without a colour stream"
        run 0 bare_info "$SVDAG" info bare.svdag --format json
        json_check bare_info.out "d['attribute_streams'] == [] and d['geometry']['voxel_count'] > 0"
        run 0 voxelize_tinted "$SVDAG" voxelize tinted.obj tinted.svdag --resolution 16
        grep -q "without a colour stream" voxelize_tinted.err && fail "a mesh with a coloured material lost its colours"
        run 0 tinted_info "$SVDAG" info tinted.svdag --format json
        json_check tinted_info.out "len(d['attribute_streams']) == 1"
    fi

    # demo and render: their results as JSON, progress on request only.
    run 0 demo_json "$SVDAG" demo d.svdag --resolution 32 --format json || return
    json_check demo_json.out "d['output'] == 'd.svdag' and d['resolution'] == 32 and d['depth'] == 5"
    json_check demo_json.out "d['file_bytes'] == $(stat -c %s d.svdag) and d['codec'] == 'none' and len(d['level_nodes']) == 4"
    run 0 demo_info "$SVDAG" info d.svdag --format json
    "$PYTHON" -c '
import json, sys
a, b = json.load(open("demo_json.out")), json.load(open("demo_info.out"))
sys.exit(a["voxels"] != b["geometry"]["voxel_count"])' || fail "demo's JSON voxel count differs from info's"
    grep -q "generating\|building" demo_json.err && fail "demo drew progress into a pipe"
    run 0 demo_progress "$SVDAG" demo d2.svdag --resolution 32 --zstd --progress --format json
    expect_grep demo_progress.err "building"
    json_check demo_progress.out "d['codec'] == 'zstd' and d['zstd_level'] == 3"
    run 0 render_json "$SVDAG" render d.svdag d.png --size 48x32 --view top --format json
    json_check render_json.out "d['input'] == 'd.svdag' and d['output'] == 'd.png' and d['image_format'] == 'png'"
    json_check render_json.out "d['width'] == 48 and d['height'] == 32 and d['elevation'] == 90 and 0 < d['hit_fraction'] <= 1"
    expect_empty render_json.err
    run 0 render_progress "$SVDAG" render d.svdag d.jpg --size 48 --progress
    expect_grep render_progress.err "render"
    run 0 render_progress_quiet "$SVDAG" render d.svdag d.jpg --size 48 --progress -q
    expect_empty render_progress_quiet.err

    # The parser's one vocabulary (tools/cli_options.c): unknown option,
    # missing value, out of range with the range, a choice not offered, a
    # flag given a value. Exit 1, nothing on stdout, the help hint.
    run 1 err_unknown "$SVDAG" render d.svdag x.png --bogus
    expect_grep err_unknown.err "svdag render: unknown option '--bogus'"
    run 1 err_missing "$SVDAG" build colored.xyz x.svdag --depth
    expect_grep err_missing.err "svdag build: --depth needs a value"
    run 1 err_range "$SVDAG" render d.svdag x.png --threads 300
    expect_grep err_range.err "svdag render: --threads must be in 1..256, got '300'"
    run 1 err_range_real "$SVDAG" render d.svdag x.png --elevation 91
    expect_grep err_range_real.err "--elevation must be in -90..90 degrees, got '91'"
    run 1 err_number "$SVDAG" extract d.svdag - --part one
    expect_grep err_number.err "svdag extract: --part expects a number, got 'one'"
    run 1 err_choice "$SVDAG" encode c.svdag x.svdag --codec zip
    expect_grep err_choice.err "--codec must be native, legacy-ib, fixed-ia or raw, got 'zip'"
    run 1 err_flag_value "$SVDAG" info d.svdag --format=json --max-memory=
    run 1 err_flag_value2 "$SVDAG" build colored.xyz x.svdag --lod=1
    expect_grep err_flag_value2.err "--lod takes no value"
    run 1 err_zstd "$SVDAG" demo x.svdag --zstd 23
    expect_grep err_zstd.err "--zstd must be in 1..22, got '23'"
    run 1 err_power "$SVDAG" demo x.svdag --resolution 100
    expect_grep err_power.err "--resolution must be a power of 2"
    run 1 err_required "$SVDAG" encode c.svdag x.svdag
    expect_grep err_required.err "needs --codec"
    for name in err_unknown err_missing err_range err_range_real err_number err_choice err_flag_value2 err_zstd err_power err_required; do
        expect_empty "$name.out"
        expect_grep "$name.err" "Run 'svdag "
    done
    [ -e x.svdag ] || [ -e x.png ] && fail "a usage error wrote a file"
    # --name=VALUE is --name VALUE; "-" stays a positional.
    run 0 equals_form "$SVDAG" render d.svdag eq.png --size=16 --view=front --quiet
    run 0 dash_positional "$SVDAG" extract d.svdag - --format=xyz
    [ "$(wc -l <dash_positional.out)" -gt 0 ] || fail "extract to - wrote nothing"

    # The SG commands (builds with the SG converter, and the shared data).
    spot=$DATA/mesh_textured/spot/spot_triangulated.obj
    env=$DATA/env/potsdamer_platz_1k.hdr
    if "$SVDAG" --help | grep -q '^  bake-sg' && [ -f "$spot" ] && [ -f "$env" ]; then
        tiny="--texture $DATA/mesh_textured/spot/spot_texture.png --roughness 0.25 --resolution 8 --directions 2 --samples 1 --diffuse-samples 1 --visibility-samples 16 --lobes 2 --visibility-lobes 1"
        run 0 bake_json "$SVDAG" bake-sg "$spot" "$env" spot.svdag $tiny --light-field spot.svlf --format json || return
        json_check bake_json.out "d['output'] == 'spot.svdag' and d['side_file'] == 'spot.svsg' and d['light_field'] == 'spot.svlf'"
        json_check bake_json.out "d['voxels'] > 0 and d['resolution'] == 8 and d['directions'] == 2 and d['basis'] == 'free'"
        json_check bake_json.out "d['side_file_bytes'] == $(stat -c %s spot.svsg) and d['elements'] == d['voxels'] and d['seconds']['total'] > 0"
        run 0 fit_json "$SVDAG" fit-sg spot.svlf sh.svsg --basis sh --lobes 1 --format json
        json_check fit_json.out "d['input'] == 'spot.svlf' and d['output'] == 'sh.svsg' and d['file_bytes'] == $(stat -c %s sh.svsg)"
        json_check fit_json.out "d['filterability'] is None and d['psnr'] is not None"
        run 0 fit_free_json "$SVDAG" fit-sg spot.svlf free.svsg --lobes 2 --sweeps 1 --format json
        json_check fit_free_json.out "d['filterability'] is None or d['filterability']['pairs'] > 0"
        run 0 render_sg_ref "$SVDAG" render-sg spot.svdag ref.exr --env "$env" --sg spot.svsg --size 16 -q
        run 0 render_sg_json "$SVDAG" render-sg spot.svdag sg.png --env "$env" --sg spot.svsg --size 16 --compare ref.exr --format json
        json_check render_sg_json.out "d['mode'] == 'sg' and d['width'] == 16 and d['compare']['reference'] == 'ref.exr' and d['compare']['pixels'] > 0"
    else
        echo "note: bake-sg, fit-sg and render-sg JSON not checked (no SG converter or no shared data)" >&2
    fi

    # Help: `svdag help C` is `svdag C --help`; it names no source file and
    # explains every option of its synopsis.
    for command in $("$SVDAG" --help | awk '/^commands:/ { on = 1; next } on && /^  [a-z]/ { print $1 } /^$/ { on = 0 }'); do
        run 0 "help_$command" "$SVDAG" help "$command" || continue
        run 0 "dashhelp_$command" "$SVDAG" "$command" --help
        cmp -s "help_$command.out" "dashhelp_$command.out" || fail "svdag help $command differs from --help"
        grep -qE 'cmd_[a-z_]+\.c|tools/[a-z_]+\.c' "help_$command.out" && fail "$command --help points to a source file"
    done
    for out in help_*.out; do
        command=${out#help_}
        command=${command%.out}
        # The options of the synopsis: the "usage:" line and its indented
        # continuations.
        for option in $(awk '/^usage:/ { on = 1 } on && !/^usage:/ && !/^ / { exit } on' "$out" |
                        grep -oE -- '--[a-z][a-z0-9-]*' | sort -u); do
            grep -qE "^  *$option([ ,=]|$)" "$out" || fail "$command --help does not explain $option"
        done
    done
    # Bash completion offers what --help documents, for every command.
    completion="$(dirname "$0")/../../tools/completion/svdag.bash"
    bash -c '
        source "$1" || exit 1
        complete() { COMP_WORDS=("$2" "${@:3}"); COMP_CWORD=$(($# - 2)); _svdag; echo "${COMPREPLY[*]}"; }
        echo "commands: $(complete x "$2" bu)"
        echo "build: $(complete x "$2" build in.xyz --)"
        echo "format: $(complete x "$2" build in.xyz --format "")"
        echo "gpu: $(complete x "$2" gpu render --az)"
        echo "help: $(complete x "$2" help enc)"
    ' completion "$completion" "$SVDAG" >completion.out 2>completion.err || fail "completion script: $(cat completion.err)"
    expect_grep completion.out "commands: build"
    expect_grep completion.out "format: text json"
    expect_grep completion.out "help: encode"
    for option in --input-format --format --progress --zstd --resolution; do
        grep -qE "^build: (.* )?$option( |\$)" completion.out || fail "completion of build lacks $option: $(cat completion.out)"
    done
    if "$SVDAG" --help | grep -q '^  gpu'; then
        expect_grep completion.out "gpu: --azimuth"
        run 0 gpu_render_help "$SVDAG" gpu render --help
        expect_grep gpu_render_help.out "--azimuth DEG"
        expect_grep gpu_render_help.out "--elevation DEG"
    fi
}

case "$CASE" in
hostile_input) case_hostile_input "$@" ;;
text_roundtrip) case_text_roundtrip ;;
binary_roundtrip) case_binary_roundtrip ;;
info_validate) case_info_validate ;;
bad_inputs) case_bad_inputs ;;
scripting) DATA=${1:-} case_scripting ;;
vox) case_vox "$@" ;;
*)
    echo "unknown case $CASE" >&2
    exit 1
    ;;
esac

if [ "$FAILURES" -ne 0 ]; then
    echo "$CASE: $FAILURES failure(s); files in $WORK" >&2
    exit 1
fi
echo "$CASE: passed"
