#!/usr/bin/python3
"""A decoder that rejects files in another order than the reference, to
prove that the harness accepts every correct rejection (PROTOCOL.md 7).

    checker_decoder.py [--order first|last|random] [--lazy] [--claim LIST] DECODER [ARGS...] --profiles
    checker_decoder.py [--order first|last|random] [--lazy] [--claim LIST] DECODER [ARGS...] FILE QUERIES OUT

It checks the file with the rule checker (conformance/rulecheck.py, an
implementation of the spec apart from the reference) and, when the file
breaks a rule, answers the rejection itself:

    --order first   the first violation the checker lists (its own order)
    --order last    the last one: another rule than the reference usually names
    --order random  any one, chosen by the file's bytes
    --lazy          the rules of an attribute stream are reported at the
                    first decode from that stream, not at open (spec 12.4)
    --claim LIST    the profiles it claims (default: DECODER's); it is then
                    held only to the violations of those profiles

A file it finds valid (for the profiles it claims) goes to DECODER, the
real decoder behind it, query file and all.
"""

import hashlib
import os
import struct
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
import rulecheck  # noqa: E402

RESULTS_HEADER = "svdag-conformance-results 1"
ATTRIBUTE_QUERIES = ("attr", "voxel_attr", "node_attr")


def info_answer(data):
    """The `info` answer from geometry-info, for a file whose geometry is
    intact (only a stream is broken); `not_available` before it arrived."""
    try:
        return geometry_info_answer(data)
    except (struct.error, TypeError, IndexError):
        return "not_available"


def geometry_info_answer(data):
    n = struct.unpack_from("<I", data, 32)[0]
    for i in range(n):
        t, _, offset, stored, decoded, codec, _, _ = struct.unpack_from("<IIQQQIIQ", data, 64 + 48 * i)
        if t != 0x0010:
            continue
        b = data[offset:offset + stored] if codec == 0 else rulecheck.zstd_frame(data[offset:offset + stored], 64)
        depth, levels, counters, mode, voxels, attributes = struct.unpack_from("<IIIIQQ", b, 0)
        origin = struct.unpack_from("<3i", b, 32)
        parts = struct.unpack_from("<I", b, 44)[0]
        return ("info depth %d level_count %d counters %s attribute_mode %s voxels %d attributes %d "
                "parts %d origin %d %d %d" % (depth, levels, ("per-node", "per-pointer", "none")[counters],
                                             "lod" if mode else "leaf", voxels, attributes, parts, *origin))
    return "not_available"


def main():
    args = sys.argv[1:]
    order, lazy, claim = "first", False, None
    while args and args[0].startswith("--") and args[0] != "--profiles":
        option = args.pop(0)
        if option == "--order":
            order = args.pop(0)
        elif option == "--lazy":
            lazy = True
        elif option == "--claim":
            claim = args.pop(0).replace(",", " ").split()
        else:
            print(__doc__, file=sys.stderr)
            return 1
    if args and args[-1] == "--profiles":
        if claim is not None:
            print("\n".join(claim))
            return 0
        return subprocess.call(args)
    decoder, (file_path, queries_path, out_path) = args[:-3], args[-3:]
    if claim is None:
        claim = subprocess.run(decoder + ["--profiles"], stdout=subprocess.PIPE, check=True).stdout.decode().split()
    claimed = set(claim)
    with open(file_path, "rb") as f:
        data = f.read()
    with open(queries_path) as f:
        queries = [q for q in f.read().split("\n")[1:] if q.strip() and not q.startswith("#")]
    limits = {}
    for q in queries:
        words = q.split(" ")
        if words[0] == "limit":
            limits[words[1]] = int(words[2])
    found = rulecheck.check(data, limits)
    # Held: what a decoder of these profiles must find; the rest it skips.
    held = [v for v in found if v.profiles is not None and set(v.profiles) <= claimed]
    if not held:
        return subprocess.call(decoder + [file_path, queries_path, out_path])
    eager = [v for v in held if not (lazy and v.stream)]
    seed = int.from_bytes(hashlib.sha256(data).digest()[:8], "little")

    def pick(candidates):
        if order == "last":
            return candidates[-1]
        if order == "random":
            return candidates[seed % len(candidates)]
        return candidates[0]

    answers = []
    failed_with, failed_by_prefix = None, False
    stream_errors = {}
    for q in queries:
        words = q.split(" ")
        command = words[0]
        if command == "limit":
            answers.append("ok")
        elif command in ("open", "prefix"):
            streaming = command == "prefix"
            now = [v for v in eager if not (streaming and v.rule == "CONT-007")]
            failed_by_prefix = streaming
            if now:
                failed_with = pick(now).answer()
                answers.append(failed_with)
            elif streaming and any(v.rule == "CONT-007" for v in eager):
                failed_with = None
                answers.append("prefix levels 0 complete 0")
            else:
                failed_with = None
                info = info_answer(data)
                levels = int(info.split(" ")[4]) if info.startswith("info") else 0
                answers.append("ok" if not streaming else "prefix levels %d complete 1" % levels)
        elif command == "finish":
            if failed_with:
                answers.append(failed_with if failed_by_prefix else "no_reader")
            elif any(v.rule == "CONT-007" for v in eager):
                answers.append("error truncated STRM-003")
            else:
                answers.append("ok")
        elif failed_with:
            answers.append("no_reader")
        elif command == "info":
            answers.append(info_answer(data))
        elif command in ATTRIBUTE_QUERIES:
            stream = words[1]
            broken = [v for v in held if v.stream == stream]
            if broken:
                stream_errors.setdefault(stream, pick(broken).answer())
                answers.append(stream_errors[stream])
            else:
                answers.append("unsupported")
        else:
            answers.append("unsupported")
    with open(out_path, "w") as f:
        f.write(RESULTS_HEADER + "\n" + "".join(a + "\n" for a in answers))
    return 0


if __name__ == "__main__":
    sys.exit(main())
