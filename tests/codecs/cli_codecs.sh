#!/usr/bin/env bash
# CLI tests of svdag encode, compare and info's stream lines.
#   cli_codecs.sh SVDAG WORKDIR
set -u
svdag=$1
work=$2
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
expect_rc() { # expected command...
    local want=$1; shift
    "$@" > out.txt 2> err.txt
    local rc=$?
    [ "$rc" = "$want" ] || { fail "exit $rc (want $want): $*"; cat err.txt; }
}

expect_rc 0 "$svdag" demo demo.svdag --resolution 64 --quiet
expect_rc 0 "$svdag" demo other.svdag --resolution 32 --quiet
for codec in legacy-ib fixed-ia native; do
    "$svdag" encode demo.svdag "$codec.svdag" --codec "$codec" --error 0.05 --threads 2 -q
    rc=$?
    if [ "$codec" = native ] && [ $rc = 5 ]; then continue; fi # not in this build
    [ $rc = 0 ] || { fail "encode $codec exit $rc"; continue; }
    expect_rc 0 "$svdag" validate "$codec.svdag"
    grep -q "codec $codec" <("$svdag" info "$codec.svdag") || fail "info lacks codec $codec"
    "$svdag" info "$codec.svdag" --format json | grep -q "\"codec\": \"$codec\"" ||
        fail "info json lacks codec $codec"
    # legacy-ib and native meet the bound for every colour; fixed-ia's lone
    # colours can miss it by their RGB565 rounding
    if [ "$codec" != fixed-ia ]; then
        expect_rc 0 "$svdag" compare demo.svdag "$codec.svdag" --tolerance 0.05
    fi
    expect_rc 7 "$svdag" compare demo.svdag "$codec.svdag" # any difference fails without tolerance
    grep -q '^psnr: ' out.txt || fail "compare prints no psnr"
    expect_rc 7 "$svdag" compare demo.svdag "$codec.svdag" --tolerance 1 --min-psnr 99
    # back to raw: the decoded colours exactly
    expect_rc 0 "$svdag" encode "$codec.svdag" "$codec.raw.svdag" --codec raw -q
    expect_rc 0 "$svdag" compare "$codec.svdag" "$codec.raw.svdag"
    # extract decodes coded colour streams: the same points as the raw copy
    expect_rc 0 "$svdag" extract "$codec.svdag" "$codec.xyzrgb" --format xyzrgb
    expect_rc 0 "$svdag" extract "$codec.raw.svdag" "$codec.raw.xyzrgb" --format xyzrgb
    cmp -s "$codec.xyzrgb" "$codec.raw.xyzrgb" || fail "extract of $codec differs from its raw copy"
done
# a bound fixed-ia's RGB565 endpoints cannot reach: written within the raw
# size, a warning and exit 6 (also with --quiet); native meets it [CSTR-006]
expect_rc 6 "$svdag" encode demo.svdag tight.svdag --codec fixed-ia --error 0.001
grep -q "warning: stream 0: .* above the bound 0.0010" err.txt || fail "no missed-bound warning"
grep -q "max error 0.0[0-9]* (bound 0.0010)" err.txt || fail "summary lacks the max error"
expect_rc 0 "$svdag" validate tight.svdag
bits=$("$svdag" info tight.svdag --format json | sed -n 's/.*"bits_per_element": \([0-9.]*\).*/\1/p')
awk -v b="$bits" 'BEGIN { exit !(b > 0 && b <= 24.5) }' || fail "fixed-ia at 0.001 took $bits bits"
expect_rc 6 "$svdag" encode demo.svdag tight.svdag --codec fixed-ia --error 0.001 -q
grep -q "warning: stream 0" err.txt || fail "--quiet hid the missed-bound warning"
expect_rc 0 "$svdag" encode demo.svdag tight-native.svdag --codec native --error 0.001
expect_rc 0 "$svdag" compare demo.svdag tight-native.svdag --tolerance 0.001
# chunked with zstd chunks; a target rate
expect_rc 0 "$svdag" encode demo.svdag chunked.svdag --codec legacy-ib --chunk 16384 --chunk-zstd 3 -q
expect_rc 0 "$svdag" compare legacy-ib.svdag chunked.svdag
grep -q "chunks" <("$svdag" info chunked.svdag) || fail "info shows no chunks"
expect_rc 0 "$svdag" encode demo.svdag rate.svdag --codec legacy-ib --rate 4 -q
bits=$("$svdag" info rate.svdag --format json | sed -n 's/.*"bits_per_element": \([0-9.]*\).*/\1/p')
awk -v b="$bits" 'BEGIN { exit !(b > 0 && b <= 4) }' || fail "rate 4 gave $bits bits"
# different geometry, usage errors, missing input
expect_rc 7 "$svdag" compare demo.svdag other.svdag
expect_rc 1 "$svdag" encode demo.svdag x.svdag
expect_rc 1 "$svdag" encode demo.svdag x.svdag --codec nonsense
expect_rc 1 "$svdag" encode demo.svdag x.svdag --codec legacy-ib --error 0.1 --rate 3
expect_rc 1 "$svdag" compare demo.svdag
expect_rc 2 "$svdag" encode missing.svdag x.svdag --codec legacy-ib
expect_rc 2 "$svdag" compare missing.svdag demo.svdag
head -c 1000 legacy-ib.svdag > broken.svdag
expect_rc 3 "$svdag" encode broken.svdag x.svdag --codec fixed-ia
[ -e x.svdag ] && fail "a failed encode left x.svdag behind"
if [ "$failures" != 0 ]; then echo "$failures failure(s)"; exit 1; fi
echo "cli codecs: ok"
