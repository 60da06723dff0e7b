"""svdag.to_pyopenvdb and svdag.from_pyopenvdb: the bulk paths (through the
converter library) against the per-voxel Python loops they replace,
interleaved in one run. from_pyopenvdb is timed on the coloured BoolGrid
that to_pyopenvdb returns and on a level-set sphere of about as many
active voxels (its surface voxels selected).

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
    # A one-voxel-thick sphere shell: about 4 pi r^2 voxels, found one
    # x-slab at a time (the whole cube of a 2M-voxel shell is 500M cells).
    r = max(4, int(np.sqrt(voxels / (4 * np.pi))))
    n = 2 * r + 4
    yz = np.indices((n, n)).reshape(2, -1).T
    slabs = []
    for x in range(n):
        d = np.sqrt((x - n / 2) ** 2 + ((yz - n / 2) ** 2).sum(axis=1))
        hit = yz[np.abs(d - r) < 0.5]
        slabs.append(np.column_stack([np.full(len(hit), x), hit]))
    return np.concatenate(slabs).astype(np.uint32)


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
    # A narrow-band sphere has about 4 pi r^2 * 6 active voxels (3 each side).
    sphere = pyopenvdb.createLevelSetSphere(radius=float(np.sqrt(n / (24 * np.pi))))
    calls = ("to_pyopenvdb", "from_pyopenvdb", "from_pyopenvdb (level-set surface)")
    per_voxel = {c: [] for c in calls}
    bulk = {c: [] for c in calls}
    counts = {calls[0]: n, calls[1]: n, calls[2]: sphere.activeVoxelCount()}
    real_to = _openvdb._converter_writes_the_same
    real_from = _openvdb._bulk_read_possible
    for _ in range(a.repeats):
        _openvdb._converter_writes_the_same = lambda *args: False
        _openvdb._bulk_read_possible = lambda *args: False
        t, grids = timed(lambda: svdag.to_pyopenvdb(reader))
        per_voxel[calls[0]].append(t)
        t, loop_colored = timed(lambda: svdag.from_pyopenvdb(grids[0], grids[1]))
        per_voxel[calls[1]].append(t)
        t, loop_surface = timed(lambda: svdag.from_pyopenvdb(sphere))
        per_voxel[calls[2]].append(t)
        _openvdb._converter_writes_the_same = real_to
        _openvdb._bulk_read_possible = real_from
        if bulk_available:
            t, grids_bulk = timed(lambda: svdag.to_pyopenvdb(reader))
            bulk[calls[0]].append(t)
            assert grids_bulk[0].activeVoxelCount() == grids[0].activeVoxelCount() == n
            t, colored = timed(lambda: svdag.from_pyopenvdb(grids[0], grids[1]))
            bulk[calls[1]].append(t)
            t, surface = timed(lambda: svdag.from_pyopenvdb(sphere))
            bulk[calls[2]].append(t)
            # The same files either way.
            assert colored.to_bytes() == loop_colored.to_bytes()
            assert surface.to_bytes() == loop_surface.to_bytes()
    print(f"{n} voxels (sRGB8 colours) and a level-set sphere of {counts[calls[2]]} active "
          f"voxels, best of {a.repeats}, pyopenvdb "
          f"{pyopenvdb.LIBRARY_VERSION if hasattr(pyopenvdb, 'LIBRARY_VERSION') else ''}\n")
    print("| call | voxels read | per-voxel loop (s) | µs/voxel | bulk (s) | µs/voxel | speed-up |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for call in calls:
        p, m = min(per_voxel[call]), counts[call]
        if bulk[call]:
            b = min(bulk[call])
            print(f"| {call} | {m} | {p:.3f} | {p / m * 1e6:.2f} | {b:.3f} | "
                  f"{b / m * 1e6:.2f} | {p / b:.1f}x |")
        else:
            print(f"| {call} | {m} | {p:.3f} | {p / m * 1e6:.2f} | - | - | - |")


if __name__ == "__main__":
    main()
