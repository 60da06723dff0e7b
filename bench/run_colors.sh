#!/usr/bin/env bash
# Rate-distortion and throughput of the colour codecs (native, legacy-ib,
# fixed-ia) and of the baselines (raw, zstd-19, palette, ASTC, BC1), all
# measured in one run, on the voxelized textured meshes of
# ../shared/data/mesh_textured at 2K^3 and 4K^3 and on the .vox scenes.
# Writes bench/results/colors.md.
#
#   bench/run_colors.sh [BUILD_DIR]
#
# BUILD_DIR (default build-bench) must hold tools/svdag (with `voxelize`)
# and bench/bench_colors. The voxelized meshes and the built .vox files are
# cached in BUILD_DIR/bench-colors (not in the repository); delete them to
# voxelize again. Environment: COLORS_RESOLUTIONS (default "2048 4096"),
# COLORS_THREADS (default 2), SVDAG_DATA (default ../shared/data),
# COLORS_SKIP (model names to leave out, e.g. "FlightHelmet_4096"),
# COLORS_BEFORE (a build directory of an earlier commit: its bench_colors
# runs on every model right after this one's, and a before/after table of
# the codecs' points is added; label it with COLORS_BEFORE_LABEL),
# COLORS_IMAGES=0 (leave out the ASTC and BC1 baselines, for a focused run),
# COLORS_OUT (default bench/results/colors.md).
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$root/build-bench}" && pwd)
data=${SVDAG_DATA:-$root/../shared/data}
cache=$build/bench-colors
threads=${COLORS_THREADS:-2}
resolutions=${COLORS_RESOLUTIONS:-"2048 4096"}
svdag=$build/tools/svdag
bench=$build/bench/bench_colors
out=${COLORS_OUT:-$root/bench/results/colors.md}
before=${COLORS_BEFORE:+$(cd "$COLORS_BEFORE" && pwd)}
before_label=${COLORS_BEFORE_LABEL:-before}
images=()
[ "${COLORS_IMAGES:-1}" = 0 ] && images=(--no-images)
mkdir -p "$cache" "$root/bench/results"

[ -x "$bench" ] || { echo "run_colors.sh: $bench missing (build bench_colors)" >&2; exit 1; }
[ -x "$svdag" ] || { echo "run_colors.sh: $svdag missing" >&2; exit 1; }
[ -d "$data" ] || { echo "run_colors.sh: no data at $data" >&2; exit 1; }

models=()
# Voxelized textured meshes (the voxelizer's defaults: 4 colour samples a
# voxel, sRGB8).
voxelize() { # name resolution input [options...]
    local name=$1 res=$2 input=$3
    shift 3
    local file=$cache/${name}_${res}.svdag
    if [ ! -s "$file" ]; then
        echo "voxelizing $name at $res^3" >&2
        if ! "$svdag" voxelize "$input" "$file" --resolution "$res" --threads "$threads" --quiet "$@"; then
            echo "run_colors.sh: voxelize $name failed, skipped" >&2
            rm -f "$file"
            return
        fi
    fi
    models+=("${name}_${res}=$file")
}
if "$svdag" --help 2>&1 | grep -q voxelize; then
    for res in $resolutions; do
        voxelize FlightHelmet "$res" "$data/mesh_textured/FlightHelmet/FlightHelmet.gltf"
        voxelize Fox "$res" "$data/mesh_textured/Fox/Fox.glb"
        voxelize spot "$res" "$data/mesh_textured/spot/spot_triangulated.obj" \
            --texture "$data/mesh_textured/spot/spot_texture.png"
        voxelize tea_set "$res" "$data/mesh_textured/tea_set_01/tea_set_01_1k.gltf"
    done
else
    echo "run_colors.sh: this svdag has no voxelize; meshes skipped" >&2
fi
for vox in "$data"/vox/*.vox; do
    name=$(basename "$vox" .vox)
    file=$cache/vox_$name.svdag
    [ -s "$file" ] || "$svdag" build "$vox" "$file" --quiet
    models+=("$name=$file")
done

# One bench_colors run per model (its baselines are measured in that same
# run); results are kept per model, so an interrupted run resumes where it
# stopped. COLORS_RERUN=1 measures every model again.
results=$cache/results
mkdir -p "$results"
[ "${COLORS_RERUN:-0}" = 1 ] && rm -f "$results"/*.md "$results"/*.txt
start=$(date -u '+%Y-%m-%d %H:%M UTC')
load=$(cut -d' ' -f1-3 /proc/loadavg)
names=()
for m in "${models[@]}"; do
    name=${m%%=*}
    case " ${COLORS_SKIP:-} " in *" $name "*) echo "skipping $name (COLORS_SKIP)" >&2; continue ;; esac
    names+=("$name")
    [ -s "$results/$name.md" ] && continue
    echo "measuring $name" >&2
    "$bench" --threads "$threads" --tmp "$cache" "${images[@]}" "$m" > "$results/$name.tmp" 2> "$results/$name.txt"
    mv "$results/$name.tmp" "$results/$name.md"
    if [ -n "$before" ]; then # the earlier commit, right after, on the same file
        echo "measuring $name with $before_label" >&2
        "$before/bench/bench_colors" --threads "$threads" --tmp "$cache" "${images[@]}" \
            "$name@before=${m#*=}" > "$results/$name@before.md" 2> "$results/$name@before.txt"
    fi
done
command="bench/bench_colors --threads $threads --tmp DIR NAME=FILE.svdag (once per model)"

{
    echo "# Colour codecs: rate-distortion and throughput"
    echo
    echo "Written by \`bench/run_colors.sh\` (finished $(date -u '+%Y-%m-%d %H:%M UTC'); this"
    echo "invocation started $start). Command: \`$command\`"
    echo "(models cached in the build directory: meshes voxelized by \`svdag voxelize IN OUT"
    echo "--resolution N\`, .vox scenes built by \`svdag build\`)."
    echo
    echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'),"
    echo "load average at the start: $load. The machine is shared and"
    echo "noisy: wall-clock rates include the neighbours' load, so decode rates are per CPU-second"
    echo "of the decoding thread and encode rates are given by the wall clock and per CPU-second"
    echo "(times 2 threads). Every baseline is measured in this same run."
    echo
    echo "Methods. PSNR over the three 8-bit channels; max error = largest normalized Euclidean"
    echo "RGB distance. Bits per colour count the stored stream (stream header, chunk index)."
    echo "\`+ zstd-19\`: the same stream with the container's zstd section codec (decoded to"
    echo "memory at open; random access unchanged). Palette: blocks of 256 colours in"
    echo "attribute order with their own greedy palette under the bound, variable-bit"
    echo "indices, zstd-19 over all (in the spirit of Dado et al. 2016). ASTC and BC1: the"
    echo "colour array along a Hilbert curve in a square image, astcenc -fast / libsquish"
    echo "cluster fit, decoded back; only blocks holding colours are counted. native's"
    echo "thresholds: \`max\` bounds every colour, \`rms\` the root mean square of each block."
    echo
    echo "## Targets"
    echo
    echo "- native <= 0.8x legacy-ib's bits at equal or better PSNR (at every legacy-ib point):"
    for n in "${names[@]}"; do cat "$results/$n.txt"; done > "$cache/lines.txt"
    grep -o 'model=[^ ]* target=[a-z-]*' "$cache/lines.txt" | sed 's/model=\([^ ]*\) target=\(.*\)/  \1: \2;/' | tr '\n' ' '
    echo
    echo "- legacy-ib below 25% of raw 24-bit (6 bits/colour) at 35 dB; bits/colour at 35 dB"
    echo "  interpolated between legacy-ib's points around 35 dB, or, where even its coarsest"
    echo "  point (bound 0.12) stays above 35 dB, at most that point's bits; RGB565 ceiling"
    echo "  = PSNR of every colour rounded to its RGB565 code (what the endpoints of bpw > 0"
    echo "  blocks allow; legacy-ib's single-colour blocks are 10-12-10 and can exceed it):"
    python3 - "$cache/lines.txt" <<'PY'
import re, sys
pts, ceil = {}, {}
for line in open(sys.argv[1]):
    m = re.search(r"model=(\S+) method=legacy-ib setting=max (\S+) bits=(\S+) psnr=(\S+)", line)
    if m:
        pts.setdefault(m.group(1), []).append((float(m.group(4)), float(m.group(3))))
    m = re.search(r"model=(\S+) rgb565_ceiling=(\S+)", line)
    if m:
        ceil[m.group(1)] = m.group(2)
for model, p in pts.items():
    p = sorted(x for x in p if x[0] != float("inf"))
    below = [x for x in p if x[0] <= 35.0]
    above = [x for x in p if x[0] >= 35.0]
    if below and above:
        (p0, b0), (p1, b1) = below[-1], above[0]
        b = b0 if p1 == p0 else b0 + (b1 - b0) * (35.0 - p0) / (p1 - p0)
        text = "%.3f bits (%.1f%%)" % (b, 100 * b / 24)
    elif above:
        b = above[0][1]
        text = "at most %.3f bits (%.1f%%; its coarsest point is %.1f dB)" % (b, 100 * b / 24, above[0][0])
    else:
        b, text = float("nan"), "below 35 dB at every bound"
    if b == b and b < 6.0:
        verdict = "met"
    elif below and above:
        verdict = "not met"
    else:
        verdict = "not determined (a tiny stream: the fixed costs dominate)"
    print("  %s: %s, ceiling %s dB: %s;" % (model, text, ceil.get(model, "?"), verdict))
PY
    echo "- encode >= 5 M colours/s on 2 cores, sorted batch >= 50 M/s and random single"
    echo "  >= 10 M/s on one core (native at rms 0.02, through the public API; encode per"
    echo "  CPU-second x 2 and by the wall clock of the loaded machine):"
    grep -o 'model=[^ ]* throughput=native .*' "$cache/lines.txt" |
        sed 's/model=\([^ ]*\) throughput=native encode2t=\([^ ]*\) encode_cpu2=\([^ ]*\) all=\([^ ]*\) sorted=\([^ ]*\) random=\(.*\)/  \1: encode \3 (wall \2), sorted \5, random \6;/'

    if [ -n "$before" ]; then
        for n in "${names[@]}"; do cat "$results/$n@before.txt"; done > "$cache/before.txt"
        echo
        echo "## Before and after: $before_label against this build"
        echo
        echo "Each codec point measured by both builds' bench_colors on the same file, one"
        echo "right after the other: bits per colour, and the largest error against the bound"
        echo "(a codec that misses its bound shows a largest error above it)."
        echo
        python3 - "$cache/before.txt" "$cache/lines.txt" "$before_label" <<'PY'
import re, sys
def points(path, strip):
    out = {}
    for line in open(path):
        m = re.search(r"model=(\S+) method=(legacy-ib|fixed-ia|native) setting=(\S+ \S+) "
                      r"bits=(\S+) psnr=(\S+) max_error=(\S+)", line)
        if m:
            model = m.group(1)[:-len("@before")] if strip else m.group(1)
            out[(model, m.group(2), m.group(3))] = tuple(float(m.group(i)) for i in (4, 5, 6))
    return out
old, new = points(sys.argv[1], True), points(sys.argv[2], False)
print("| model | codec | setting | bits %s | bits now | ratio | max error %s | max error now |" % (sys.argv[3], sys.argv[3]))
print("|---|---|---|---|---|---|---|---|")
for key in sorted(k for k in new if k in old):
    (b0, p0, e0), (b1, p1, e1) = old[key], new[key]
    bound = float(key[2].split()[1])
    miss0 = " (above)" if key[2].startswith("max") and e0 > bound + 1e-4 else ""
    miss1 = " (above)" if key[2].startswith("max") and e1 > bound + 1e-4 else ""
    print("| %s | %s | %s | %.4f | %.4f | %.3f | %.4f%s | %.4f%s |" % (
        key[0], key[1], key[2], b0, b1, b1 / b0 if b0 else float("nan"), e0, miss0, e1, miss1))
PY
    fi
    echo
    echo "## Per model"
    for n in "${names[@]}"; do cat "$results/$n.md"; done
    echo
    echo "## Raw result lines"
    echo
    echo '```'
    cat "$cache/lines.txt"
    echo '```'
} > "$out"
echo "wrote $out" >&2
