#!/bin/sh
# `svdag gpu` from the command line: no-device handling (exit 5 and a clear
# message), render to PNG and EXR, and decode, all under the validation
# layer. (The conformance decoder is conformance/adapters/vulkan_decoder.)
#   cli_gpu.sh SVDAG WORKDIR
set -u
svdag=$1
work=$2
rm -rf "$work" && mkdir -p "$work" || exit 1
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

# No Vulkan driver at all: exit 5 with a message that says so.
VK_DRIVER_FILES=$work/no-such-icd.json VK_ICD_FILENAMES=$work/no-such-icd.json \
    "$svdag" gpu info --device any >"$work/out" 2>"$work/err"
rc=$?
[ $rc -eq 5 ] || fail "no device: exit $rc, expected 5"
grep -q "no Vulkan" "$work/err" || fail "no device: unclear message: $(cat "$work/err")"
VK_DRIVER_FILES=$work/no-such-icd.json VK_ICD_FILENAMES=$work/no-such-icd.json \
    "$svdag" gpu render "$work/missing.svdag" "$work/x.png" 2>/dev/null
[ $? -ne 0 ] || fail "render of a missing file succeeded"

# A small coloured scene from a point list.
i=0
: >"$work/pts.xyz"
while [ $i -lt 12 ]; do
    j=0
    while [ $j -lt 12 ]; do
        echo "$i $j $(( (i * j) % 7 )) $((i * 20)) $((j * 20)) 128" >>"$work/pts.xyz"
        j=$((j + 1))
    done
    i=$((i + 1))
done
"$svdag" build "$work/pts.xyz" "$work/scene.svdag" >/dev/null 2>&1 || fail "build"

"$svdag" gpu info --device lavapipe --validation >"$work/info" 2>"$work/err"
rc=$?
if [ $rc -eq 5 ]; then
    echo "SKIP: no lavapipe device: $(cat "$work/err")"
    exit 77
fi
[ $rc -eq 0 ] || fail "info: exit $rc: $(cat "$work/err")"
grep -q "llvmpipe" "$work/info" || fail "info does not name llvmpipe: $(cat "$work/info")"
"$svdag" gpu info --device lavapipe --format json >"$work/info.json" 2>"$work/err" ||
    fail "info --format json: $(cat "$work/err")"
python3 -c '
import json, sys
d = json.load(open(sys.argv[1]))
assert "llvmpipe" in d["device"] and d["requested"] == "lavapipe" and d["validation"] is False, d
' "$work/info.json" || fail "info --format json: $(cat "$work/info.json")"
"$svdag" gpu render --help >"$work/help" 2>&1 || fail "gpu render --help failed"
grep -q -- "--azimuth DEG" "$work/help" || fail "gpu render --help lacks --azimuth"

# --azimuth/--elevation (the names of svdag render) and the deprecated
# --yaw/--pitch give the same image; the old names warn.
"$svdag" gpu render --cpu "$work/scene.svdag" "$work/new.png" --size 32x32 --azimuth 120 \
    --elevation 10 2>"$work/err" || fail "render --azimuth: $(cat "$work/err")"
"$svdag" gpu render --cpu "$work/scene.svdag" "$work/old.png" --size 32x32 --yaw 120 \
    --pitch 10 2>"$work/err" || fail "render --yaw: $(cat "$work/err")"
grep -q "deprecated" "$work/err" || fail "--yaw does not say it is deprecated"
cmp -s "$work/new.png" "$work/old.png" || fail "--azimuth/--elevation differ from --yaw/--pitch"
"$svdag" gpu render --cpu "$work/scene.svdag" "$work/default.png" --size 32x32 2>/dev/null
cmp -s "$work/new.png" "$work/default.png" && fail "--azimuth 120 --elevation 10 changed nothing"

"$svdag" gpu render --device lavapipe --validation "$work/scene.svdag" "$work/view.png" \
    --exr "$work/view.exr" --size 64x48 2>"$work/err" || fail "render: $(cat "$work/err")"
[ "$(od -An -tx1 -N4 "$work/view.png" | tr -d ' ')" = "89504e47" ] || fail "render: no PNG"
[ "$(od -An -tx1 -N4 "$work/view.exr" | tr -d ' ')" = "762f3101" ] || fail "render: no OpenEXR"

"$svdag" gpu decode --device lavapipe --validation "$work/scene.svdag" "$work/colours.txt" 2>"$work/err" ||
    fail "decode: $(cat "$work/err")"
lines=$(wc -l <"$work/colours.txt")
[ "$lines" -eq 145 ] || fail "decode: $lines lines, expected 144 colours and a header"

# A range outside the stream is an error (it decoded nothing and exited 0),
# and so is a --first that does not fit 64 bits.
for first in 144 18446744073709551615 18446744073709551616; do
    "$svdag" gpu decode --device lavapipe "$work/scene.svdag" "$work/none.txt" --first "$first" \
        2>"$work/err"
    rc=$?
    [ $rc -eq 1 ] || fail "decode --first $first: exit $rc, expected 1"
done
"$svdag" gpu decode --device lavapipe "$work/scene.svdag" "$work/none.txt" --first 144 2>"$work/err"
grep -q "past the end" "$work/err" || fail "decode --first past the end: $(cat "$work/err")"
"$svdag" gpu decode --device lavapipe "$work/scene.svdag" "$work/none.txt" --first 140 --count 5 \
    2>"$work/err" && fail "decode of 5 elements from 140 of 144 succeeded"
"$svdag" gpu decode --device lavapipe "$work/scene.svdag" "$work/four.txt" --first 140 --count 4 \
    2>"$work/err" || fail "decode of the last 4 elements: $(cat "$work/err")"
[ "$(wc -l <"$work/four.txt")" -eq 5 ] || fail "decode of the last 4: $(wc -l <"$work/four.txt") lines"

"$svdag" gpu query x y z >/dev/null 2>&1 && fail "gpu query is the conformance adapter's now"
[ $failures -eq 0 ] && echo "ok: svdag gpu command line"
exit $([ $failures -eq 0 ] && echo 0 || echo 1)
