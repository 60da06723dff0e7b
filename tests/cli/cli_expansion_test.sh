#!/bin/sh
# cli_expansion_test.sh SVDAG MAKE_SOLID_CUBE WORK_DIR
#
# A DAG of a few KB can hold 2^63 voxels: `svdag extract` must refuse what
# its limits do not allow before it writes anything, and an extract that a
# signal stops must leave neither OUTPUT nor a temporary file behind.
set -u
svdag=$1
cube=$2
work=$3
rm -rf "$work"
mkdir -p "$work"
cd "$work" || exit 1
fail() {
    echo "FAIL: $*"
    exit 1
}

"$cube" 21 cube21.svdag || fail "make_solid_cube 21"
[ "$(wc -c <cube21.svdag)" -lt 4096 ] || fail "the cube file is not a few KB"
"$svdag" extract cube21.svdag out.xyz 2>err.txt
code=$?
cat err.txt
[ "$code" -eq 4 ] || fail "extract of 2^63 voxels: exit $code instead of 4"
grep -q "9223372036854775808 voxels, more than --max-voxels" err.txt || fail "no voxel count in the message"
[ ! -e out.xyz ] || fail "out.xyz written"
[ -z "$(ls -A | grep -v -e '^cube21.svdag$' -e '^err.txt$')" ] || fail "files left: $(ls -A)"

# The limit is the caller's: a smaller one refuses a smaller cube.
"$cube" 6 cube6.svdag || fail "make_solid_cube 6"
"$svdag" extract cube6.svdag small.xyz --max-voxels 1000 2>err.txt
[ $? -eq 4 ] || fail "--max-voxels 1000 did not refuse 262144 voxels"
"$svdag" extract cube6.svdag small.xyz --max-voxels 262144 || fail "extract within the limit"
[ "$(wc -l <small.xyz)" -eq 262144 ] || fail "262144 lines expected"

# Stopped by a signal halfway: nothing left behind. 16.7 M voxels take
# seconds to write. (SIGINT cannot be tried this way: a shell starts
# background jobs with SIGINT ignored, which the tool respects like nohup.)
"$cube" 8 cube8.svdag || fail "make_solid_cube 8"
for sig in TERM HUP; do
    "$svdag" extract cube8.svdag big.xyz &
    pid=$!
    # Wait until the temporary folder exists and has data in it.
    n=0
    while [ $n -lt 100 ]; do
        tmp=$(ls -A | grep '^\.big\.xyz\.tmp-' || true)
        [ -n "$tmp" ] && [ -s "$tmp/big.xyz" ] && break
        sleep 0.05
        n=$((n + 1))
    done
    [ -n "$tmp" ] || fail "no temporary folder seen while extracting"
    kill -"$sig" $pid
    wait $pid
    code=$?
    [ "$code" -gt 128 ] || fail "extract was not stopped by SIG$sig (exit $code)"
    [ ! -e big.xyz ] || fail "big.xyz left after SIG$sig"
    [ -z "$(ls -A | grep '\.tmp-')" ] || fail "temporary files left after SIG$sig: $(ls -A)"
    echo "ok: SIG$sig left nothing behind"
done
echo PASS
