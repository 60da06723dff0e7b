#!/usr/bin/env bash
# bench/merge_results.sh - copy the per-topic results (bench/results/*.md,
# each written by its bench/run_<topic>.sh) into bench/RESULTS.md, below
# the "topic-results" marker, with their headings moved two levels down.
# Everything above the marker (written by bench/run_all.sh) is kept.
#
# usage: bench/merge_results.sh [RESULTS.md]
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
results="${1:-$root/bench/RESULTS.md}"
marker='<!-- topic-results -->'
[ -f "$results" ] || { echo "merge_results: no $results" >&2; exit 1; }

{
    sed "/^$marker\$/,\$d" "$results"
    echo "$marker"
    echo "## Results by topic"
    echo ""
    echo "Copied from \`bench/results/\` by \`bench/merge_results.sh\`; each part names"
    echo "the script that produced it, its date and the machine's load then."
    for topic in "$root"/bench/results/*.md; do
        echo ""
        # A heading inside a fenced block is not a heading: leave those alone.
        awk 'BEGIN { fence = 0 }
             /^```/ { fence = !fence }
             !fence && /^#/ { print "##" $0; next }
             { print }' "$topic"
    done
} >"$results.tmp"
mv "$results.tmp" "$results"
echo "merged $(ls "$root"/bench/results/*.md | wc -l) topic file(s) into $results" >&2
