#!/usr/bin/python3
"""A deliberately wrong decoder, to prove that the harness fails one.

    broken_decoder.py MODE DECODER [ARGS...] --profiles
    broken_decoder.py MODE DECODER [ARGS...] FILE QUERIES OUT

It runs a real decoder (normally the C reference) and then damages its
answers in one way, the way a subtly buggy implementation would:

    index    the second answer to an `index` query is off by one
    accept   the first rejection of a file (`open` -> `error ...`) becomes `ok`
    color    the first channel of every attribute value is off by one
    reject   the first successful `open` of a valid file becomes `error malformed -`
    rule     every rejection names another rule id (right class, wrong rule)
    short    the last answer is missing
    crash    dies by SIGSEGV before answering
    hang     never answers
    unsupported  exits 5 (unsupported) on every vector
    never-rejects  every rejection becomes `ok`, and a query the failed
                 reader left unanswered gets a plausible value: a decoder
                 that checks nothing
    state        after a failed open, `info` answers as if the file had
                 opened

Everything else passes through unchanged, so the harness has to notice the
single wrong answer among hundreds of right ones.
"""

import os
import signal
import subprocess
import sys
import time

MODES = ("index", "accept", "color", "reject", "rule", "short", "crash", "hang", "unsupported",
         "never-rejects", "state")


def damage(mode, queries, lines):
    header, answers = lines[0], lines[1:]
    done = False
    index_seen = 0
    for i, (q, a) in enumerate(zip(queries, answers)):
        command = q.split(" ", 1)[0]
        if mode == "index" and command == "index" and a.isdigit():
            index_seen += 1
            if index_seen == 2:
                answers[i] = str(int(a) + 1)
        elif mode == "accept" and not done and command == "open" and a.startswith("error "):
            answers[i] = "ok"
            done = True
        elif mode == "reject" and not done and command == "open" and a == "ok":
            answers[i] = "error malformed -"
            done = True
        elif mode == "rule" and a.startswith("error "):
            parts = a.split(" ")
            answers[i] = " ".join(parts[:2] + ["CONT-002" if parts[2:3] != ["CONT-002"] else "CONT-003"])
        elif mode == "never-rejects" and a.startswith("error "):
            answers[i] = "prefix levels 0 complete 1" if command == "prefix" else "ok"
        elif mode == "never-rejects" and a == "no_reader":
            answers[i] = "0 0 0" if command in ("attr", "voxel_attr", "node_attr") else "not_available"
        elif mode == "state" and command == "info" and a == "no_reader":
            answers[i] = "info depth 2 level_count 1 counters none attribute_mode leaf voxels 0 attributes 0 " \
                         "parts 1 origin 0 0 0"
        elif mode == "color" and command in ("attr", "voxel_attr", "node_attr"):
            values = a.split(" ")
            if values and values[0].isdigit():
                values[0] = str(int(values[0]) ^ 1)
                answers[i] = " ".join(values)
    if mode == "short" and answers:
        answers.pop()
    return [header] + answers


def main():
    if len(sys.argv) < 4 or sys.argv[1] not in MODES:
        print(__doc__, file=sys.stderr)
        return 1
    mode = sys.argv[1]
    rest = sys.argv[2:]
    if rest[-1] == "--profiles":
        return subprocess.call(rest)
    decoder, (file_path, queries_path, out_path) = rest[:-3], rest[-3:]
    if mode == "crash":
        os.kill(os.getpid(), signal.SIGSEGV)
    if mode == "hang":
        while True:
            time.sleep(3600)
    if mode == "unsupported":
        print("broken_decoder: pretending not to support this", file=sys.stderr)
        return 5
    status = subprocess.call(decoder + [file_path, queries_path, out_path])
    if status != 0:
        return status
    with open(queries_path) as f:
        queries = [q for q in f.read().split("\n")[1:] if q.strip() and not q.startswith("#")]
    with open(out_path) as f:
        lines = f.read().split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    with open(out_path, "w") as f:
        f.write("\n".join(damage(mode, queries, lines)) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
