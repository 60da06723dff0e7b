#!/usr/bin/env bash
# The ABI check: the public ABI of the built libsvdag (types reachable from
# svdag.h, exported functions) against the baseline recorded in
# libsvdag/abi/svdag.abi. Functions may be added; nothing in the stable tier
# may change or go, and growable structs may only gain members at their
# end (libsvdag/abi/suppressions.ini).
#
#   check_abi.sh LIBRARY HEADERS_DIR BASELINE SUPPRESSIONS [--update]
#
# --update rewrites the baseline from LIBRARY (when an ABI change is meant:
# a new major version, or new functions to hold from now on).
set -euo pipefail
library=$1 headers=$2 baseline=$3 suppressions=$4
current=$(mktemp --suffix=.abi)
trap 'rm -f "$current"' EXIT
abidw --no-corpus-path --no-show-locs --no-comp-dir-path --drop-private-types \
    --headers-dir "$headers" \
    --out-file "$current" "$library"
if [ "${5:-}" = "--update" ]; then
    cp "$current" "$baseline"
    chmod 644 "$baseline"
    echo "check_abi: baseline $baseline rewritten from $library"
    exit 0
fi
status=0
abidiff --no-added-syms --suppressions "$suppressions" "$baseline" "$current" || status=$?
# abidiff's status is a bit field: 4 an ABI change, 8 an incompatible one,
# 1 and 2 errors of the tool itself.
if [ "$status" -ne 0 ]; then
    echo "check_abi: the ABI of $library differs from $baseline (abidiff status $status)." >&2
    echo "check_abi: an intended change needs a new major version and then:" >&2
    echo "  $0 $library $headers $baseline $suppressions --update" >&2
    exit 1
fi
added=$(abidiff --added-fns --suppressions "$suppressions" "$baseline" "$current" |
        grep -c "^  \[A\]" || true)
echo "check_abi: compatible with the baseline ($added functions added since it was recorded)"
