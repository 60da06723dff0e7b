#!/usr/bin/env bash
# bench/run_all.sh - build the benchmarks (Release), run them and rewrite
# bench/RESULTS.md with the machine, the date, the commands and the tables.
#
# usage: bench/run_all.sh [--quick] [--skip-largest] [--build-dir DIR]
#
#   --quick         small depths only (9 and 10): checks the script in a
#                   minute; the results go to RESULTS.quick.md in the build
#                   folder, not into the repository.
#   --skip-largest  leave out the 8192^3 runs (the longest: several minutes
#                   and up to ~16 GiB of memory).
#   --build-dir     build folder (default build-bench at the repository root).
#
# The hand-written analysis between the "analysis" markers of the existing
# RESULTS.md is kept; everything else is regenerated. Real data comes from
# ../shared/data/vox (relative to the repository root); without it the .vox
# rows are skipped. Every benchmark line is also kept verbatim at the end.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build-bench"
quick=0
largest=1
while [ $# -gt 0 ]; do
    case "$1" in
        --quick) quick=1 ;;
        --skip-largest) largest=0 ;;
        --build-dir) build="$2"; shift ;;
        *) echo "usage: $0 [--quick] [--skip-largest] [--build-dir DIR]" >&2; exit 2 ;;
    esac
    shift
done

if [ "$quick" = 1 ]; then
    small=9; large=10; results="$build/RESULTS.quick.md"
else
    small=11; large=13; results="$root/bench/RESULTS.md"
fi

cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DSVDAG_BUILD_BENCH=ON >/dev/null
cmake --build "$build" -j2 --target bench_build bench_size bench_query scene_check >/dev/null
bin="$build/bench"

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
lines="$work/lines"
commands="$work/commands"
: >"$lines"
: >"$commands"
load_before=$(cut -d' ' -f1-3 /proc/loadavg)

# Runs a benchmark, keeping its stdout lines and the command (relative to
# the repository root, as a reader would type it).
run() {
    local shown="$*"
    shown="${shown//$build\//build-bench/}"
    shown="${shown//$root\//}"
    echo "$shown" >>"$commands"
    echo "+ $shown" >&2
    "$@" 2>>"$work/stderr" | tee -a "$lines"
}

run "$bin/scene_check" 7 >/dev/null || { echo "scene_check failed; not benchmarking" >&2; exit 1; }

# Sizes.
run "$bin/bench_size" --depth "$small" --colors
if [ "$largest" = 1 ] || [ "$quick" = 1 ]; then
    # zstd-19 over raw u64 codes runs at ~2-3 MB/s: hours at 8192^3.
    run "$bin/bench_size" --depth "$large" --skip-raw-zstd
fi
vox_dir="$root/../shared/data/vox"
if [ -d "$vox_dir" ]; then
    for f in $(ls -S "$vox_dir"/*.vox | head -n 4); do
        run "$bin/bench_size" --vox "$f"
    done
else
    echo "note: $vox_dir absent; .vox rows skipped" >&2
fi

# Builder throughput from unsorted input.
run "$bin/bench_build" --depth "$small" --threads 1,2 --repeat 3
run "$bin/bench_build" --depth "$small" --threads 1,2 --repeat 3 --geometry-only
run "$bin/bench_build" --depth "$small" --threads 2 --repeat 3 --input sorted
run "$bin/bench_build" --depth "$small" --threads 2 --repeat 3 --no-reserve
if [ "$largest" = 1 ] || [ "$quick" = 1 ]; then
    run "$bin/bench_build" --depth "$large" --threads 1,2
    run "$bin/bench_build" --depth "$large" --threads 1,2 --geometry-only
fi

# Queries.
run "$bin/bench_query" --depth "$small"
if [ "$largest" = 1 ] || [ "$quick" = 1 ]; then
    run "$bin/bench_query" --depth "$large" --sorted-limit 20000000 --repeat 2
fi
load_after=$(cut -d' ' -f1-3 /proc/loadavg)

# ---- RESULTS.md ----------------------------------------------------------
analysis="$work/analysis"
if [ -f "$results" ] && grep -q '<!-- analysis -->' "$results"; then
    sed -n '/<!-- analysis -->/,/<!-- \/analysis -->/p' "$results" >"$analysis"
else
    printf '<!-- analysis -->\n(No analysis written yet.)\n<!-- /analysis -->\n' >"$analysis"
fi

cpu=$(lscpu | sed -n 's/^Model name:[[:space:]]*//p' | head -n 1)
cores=$(nproc)
memory=$(free -g | awk '/^Mem:/ {print $2 " GiB"}')
compiler=$(cc --version | head -n 1)
zstd_version=$(pkg-config --modversion libzstd 2>/dev/null || echo unknown)

tables() {
    awk '
    function parse(line,   n, i, parts, kv) {
        delete f
        n = split(line, parts, " ")
        f["_type"] = parts[1]
        for (i = 2; i <= n; i++) {
            split(parts[i], kv, "=")
            f[kv[1]] = kv[2]
        }
    }
    function res(d) { return (2 ^ d) "^3" }
    {
        parse($0)
        t = f["_type"]
        if (t == "build") {
            nb++
            build[nb] = sprintf("| %s | %s | %s | %s%s | %s | %s | %s (%s / %s / %s) | %s | **%s** | %s / %s | %s |",
                res(f["depth"]), f["voxels"], f["attributes"], f["input"],
                (f["reserve"] == "0" ? ", no reserve" : ""), f["threads"],
                f["add_s"], f["finish_s"], f["sort_s"], f["levels_s"], f["attributes_s"],
                f["total_s"], f["mvoxels_per_s"], f["cpu_user_s"], f["cpu_sys_s"],
                f["builder_peak_mib"])
        } else if (t == "sort_baseline") {
            ns_++
            sorts[ns_] = sprintf("| %s | %s | %s | %s | %s |", res(f["depth"]), f["keys"],
                f["passes"], f["seconds"], f["mkeys_per_s"])
        } else if (t == "scene" && f["attributes"] != "") {
            key = f["depth"] "/" f["attributes"]
            if (!(key in scene_seen)) {
                scene_seen[key] = 1; nsc++
                scenes[nsc] = sprintf("| %s | %s | %s | %s |", res(f["depth"]), f["voxels"],
                    f["attributes"], f["generate_s"])
            }
        } else if (t == "size") {
            g = (f["scene"] == "procedural" ? "procedural " res(f["depth"]) : f["scene"] " (" res(f["depth"]) ")")
            if (!(g in group_seen)) { group_seen[g] = 1; ng++; groups[ng] = g; voxels[g] = f["voxels"] }
            if (!(f["form"] in form_seen)) { form_seen[f["form"]] = 1; nx++; extra_forms[nx] = f["form"] }
            bpv[g, f["form"]] = f["bits_per_voxel"]
            bytes[g, f["form"]] = f["bytes"]
            secs[g, f["form"]] = f["seconds"]
        } else if (t == "counters") {
            nc++
            counters[nc] = sprintf("| %s | %s | %s | %s%% | %s%% |", f["scene"], res(f["depth"]),
                f["voxels"], f["per_node_overhead_percent"], f["per_pointer_overhead_percent"])
        } else if (t == "query") {
            q = res(f["depth"])
            if (!(q in qgroup_seen)) { qgroup_seen[q] = 1; nq++; qgroups[nq] = q; qvoxels[q] = f["voxels"] }
            m = f["method"] " (" f["counters"] ")"
            if (!((q, m) in qmethod_seen)) { qmethod_seen[q, m] = 1; nm[q]++; qmethods[q, nm[q]] = m }
            rate[q, m, f["set"]] = f["mqueries_per_s"]
            ns[q, m, f["set"]] = f["ns_per_query"]
            qcount[q, f["set"]] = f["queries"]
        }
    }
    END {
        # Representations in a fixed order (baselines around the DAG rows),
        # then any the script does not know yet.
        nf = split("svo-node-bytes svo-brick-bytes dag-none dag-per-node dag-per-pointer " \
                   "file-geometry-none file-geometry-zstd file-rgb8-none file-rgb8-zstd " \
                   "zstd-morton-u64 zstd-morton-delta", forms, " ")
        for (i = 1; i <= nf; i++) known[forms[i]] = 1
        for (i = 1; i <= nx; i++) if (!(extra_forms[i] in known)) forms[++nf] = extra_forms[i]
        print "## Build throughput (unsorted input unless noted)"
        print ""
        print "Time of `svdag_builder_reserve` (the whole count, unless \"no reserve\"), `svdag_builder_add_voxels`"
        print "(batches of 2^20) and `svdag_builder_build` only;"
        print "generating, shuffling and decoding the batches are outside the timer."
        print "Per-node counters. Builder peak = growth of the process RSS high-water mark during the build."
        print ""
        print "finish is split by the stages the builder reports through its progress callback: sort (sort + deduplicate) / levels"
        print "(leaves, nodes, counters) / attributes (permutation of the colors)."
        print "CPU user / sys: process CPU seconds over the timed calls (sys is mostly page faults)."
        print ""
        print "| grid | voxels | attributes | input | threads | add s | finish s (sort / levels / attributes) | total s | M voxels/s | CPU user / sys s | builder peak MiB |"
        print "|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|"
        for (i = 1; i <= nb; i++) print build[i]
        print ""
        print "Reference in the same runs: a plain one-thread LSD radix sort (8-bit digits over the"
        print "3 x depth significant bits) of the same shuffled Morton codes, keys only:"
        print ""
        print "| grid | keys | passes | seconds | M keys/s |"
        print "|---|---:|---:|---:|---:|"
        for (i = 1; i <= ns_; i++) print sorts[i]
        print ""
        print "Scene generation (`procedural_scene_generate_batches`, 2 threads, Morton codes collected):"
        print ""
        print "| grid | voxels | attributes | seconds |"
        print "|---|---:|---|---:|"
        for (i = 1; i <= nsc; i++) print scenes[i]
        print ""
        print "## Size in bits per voxel"
        print ""
        header = "| representation |"; rule = "|---|"
        for (i = 1; i <= ng; i++) { header = header " " groups[i] " |"; rule = rule "---:|" }
        print header; print rule
        line = "| voxels |"
        for (i = 1; i <= ng; i++) line = line " " voxels[groups[i]] " |"
        print line
        for (j = 1; j <= nf; j++) {
            if (!(forms[j] in form_seen)) continue
            line = "| " forms[j] " |"
            for (i = 1; i <= ng; i++) {
                v = bpv[groups[i], forms[j]]
                line = line " " (v == "" ? "-" : (forms[j] == "dag-per-node" ? "**" v "**" : v)) " |"
            }
            print line
        }
        print ""
        print "Bytes (and seconds where the row has a cost: a build, a write, a zstd run):"
        print ""
        print header; print rule
        for (j = 1; j <= nf; j++) {
            if (!(forms[j] in form_seen)) continue
            line = "| " forms[j] " |"
            for (i = 1; i <= ng; i++) {
                v = bytes[groups[i], forms[j]]; s = secs[groups[i], forms[j]]
                line = line " " (v == "" ? "-" : v (s + 0 > 0 ? " (" s " s)" : "")) " |"
            }
            print line
        }
        print ""
        print "## Counter overhead (DAG bytes against counter mode none)"
        print ""
        print "| scene | grid | voxels | per node | per pointer |"
        print "|---|---|---:|---:|---:|"
        for (i = 1; i <= nc; i++) print counters[i]
        print ""
        print "## Point queries, one core (M queries/s; ns per query in parentheses)"
        for (k = 1; k <= nq; k++) {
            q = qgroups[k]
            print ""
            printf("Procedural scene %s, %s voxels; random: %s queries (half hits), sorted: %s voxels in Morton order.\n",
                q, qvoxels[q], qcount[q, "random"], qcount[q, "sorted"])
            print ""
            print "| method (counters) | random | sorted |"
            print "|---|---:|---:|"
            for (j = 1; j <= nm[q]; j++) {
                m = qmethods[q, j]
                printf("| %s | %s (%s) | %s (%s) |\n", m, rate[q, m, "random"], ns[q, m, "random"],
                    rate[q, m, "sorted"], ns[q, m, "sorted"])
            }
        }
    }' "$lines"
}

{
    echo "# Benchmark results"
    echo ""
    echo "Written by \`bench/run_all.sh\`$([ "$quick" = 1 ] && echo " --quick") on $(date -u '+%Y-%m-%d %H:%M UTC'). Do not edit"
    echo "outside the analysis section: the script regenerates the rest."
    echo ""
    echo "- machine: $cpu, $cores cores ($(lscpu | sed -n 's/^Thread(s) per core:[[:space:]]*//p') thread per core), $memory RAM, $(uname -sr)"
    echo "- compiler: $compiler, CMAKE_BUILD_TYPE=Release; libzstd $zstd_version"
    echo "- load average (1, 5, 15 min) before: $load_before; after: $load_after (the machine is shared:"
    echo "  a load above 0 means other work competed for the $cores cores)"
    echo "- scene: \`tools/scene_procedural.h\` (closed voxel shells of SDF shapes, colors RGB8)"
    echo ""
    echo "## Analysis"
    echo ""
    cat "$analysis"
    echo ""
    tables
    echo ""
    echo "## Commands"
    echo ""
    echo '```'
    cat "$commands"
    echo '```'
    echo ""
    echo "## Raw output"
    echo ""
    echo '```'
    cat "$lines"
    echo '```'
} >"$results.tmp"
mv "$results.tmp" "$results"
echo "wrote $results" >&2
# The other topics' figures (bench/run_<topic>.sh) follow the tables above.
"$root/bench/merge_results.sh" "$results"
