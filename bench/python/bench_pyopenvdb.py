"""svdag.to_pyopenvdb and svdag.from_pyopenvdb: the bulk path against the
per-voxel Python loop it replaces, interleaved in one run.

    python bench/python/bench_pyopenvdb.py [--voxels N] [--repeats R]

Run with a Python that imports both svdag (installed) and pyopenvdb
(Debian's /usr/bin/python3, or a venv of it with --system-site-packages).
The scene is a coloured sphere shell; the result goes to stdout as a
Markdown table (bench/results/python.md keeps a recorded run)."""

from __future__ import annotations

import argparse
import time

import numpy as np
import pyopenvdb

import svdag
from svdag import _openvdb


def shell(voxels: int) -> np.ndarray:
    # A one-voxel-thick sphere shell: about 4 pi r^2 voxels.
    r = max(4, int(np.sqrt(voxels / (4 * np.pi))))
    n = 2 * r + 4
    g = np.indices((n, n, n)).reshape(3, -1).T
    d = np.linalg.norm(g - n / 2, axis=1)
    return g[np.abs(d - r) < 0.5].astype(np.uint32)


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--voxels", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    coords = shell(a.voxels)
    colors = (coords * 7 % 256).astype(np.uint8)
    reader = svdag.build(coords, colors).open()
    n = len(coords)
    bulk_available = svdag.openvdb_available()
    per_voxel = {"to": [], "from": []}
    bulk = {"to": [], "from": []}
    real = _openvdb._converter_writes_the_same
    for _ in range(a.repeats):
        _openvdb._converter_writes_the_same = lambda *args: False
        t, grids = timed(lambda: svdag.to_pyopenvdb(reader))
        per_voxel["to"].append(t)
        _openvdb._converter_writes_the_same = real
        if bulk_available:
            t, grids_bulk = timed(lambda: svdag.to_pyopenvdb(reader))
            bulk["to"].append(t)
            assert grids_bulk[0].activeVoxelCount() == grids[0].activeVoxelCount() == n
        t, _ = timed(lambda: svdag.from_pyopenvdb(grids[0], grids[1]))
        per_voxel["from"].append(t)
    print(f"{n} voxels (sRGB8 colours), best of {a.repeats}, pyopenvdb "
          f"{pyopenvdb.LIBRARY_VERSION if hasattr(pyopenvdb, 'LIBRARY_VERSION') else ''}\n")
    print("| call | per-voxel loop (s) | µs/voxel | bulk (s) | µs/voxel | speed-up |")
    print("|---|---:|---:|---:|---:|---:|")
    for call in ("to", "from"):
        p = min(per_voxel[call])
        if bulk[call]:
            b = min(bulk[call])
            print(f"| {call}_pyopenvdb | {p:.3f} | {p / n * 1e6:.2f} | {b:.3f} | "
                  f"{b / n * 1e6:.2f} | {p / b:.1f}x |")
        else:
            print(f"| {call}_pyopenvdb | {p:.3f} | {p / n * 1e6:.2f} | - | - | - |")


if __name__ == "__main__":
    main()
