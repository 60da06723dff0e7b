"""The batched queries release the GIL and are correct from many threads."""

from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import svdag
from conftest import unique_last


def ticks_in_first_half(call) -> int:
    """Runs call() in a thread and counts how often this thread gets to run
    during the first half of the call: never, if the call holds the GIL."""
    started, done = threading.Event(), threading.Event()
    window = []

    def worker() -> None:
        started.set()
        t0 = time.perf_counter()
        call()
        window.append((t0, time.perf_counter()))
        done.set()

    thread = threading.Thread(target=worker)
    thread.start()
    started.wait()
    stamps = []
    while not done.is_set():
        stamps.append(time.perf_counter())
    thread.join()
    t0, t1 = window[0]
    assert t1 - t0 > 0.02, "the call was too fast to tell"
    return sum(1 for t in stamps if t0 < t < (t0 + t1) / 2)


def test_queries_release_the_gil(rng):
    coords = rng.integers(0, 256, size=(20000, 3), dtype=np.uint32)
    reader = svdag.build(coords, depth=8).open()
    # Random (unsorted) points are the slow path: long enough to watch.
    points = rng.integers(0, 256, size=(800_000, 3), dtype=np.uint32)
    released = ticks_in_first_half(lambda: reader.contains(points))
    # The method tells: a C call that keeps the GIL (sum over a list) lets
    # this thread run not once in the first half of it.
    big = list(range(10_000_000))
    held = ticks_in_first_half(lambda: sum(big))
    assert released > 1000, f"only {released} ticks while the query ran"
    assert held < released / 10


def test_concurrent_queries_agree(rng):
    coords = rng.integers(0, 128, size=(30000, 3), dtype=np.uint32)
    colors = rng.integers(0, 256, size=(30000, 3), dtype=np.uint8)
    ucoords, ucolors = unique_last(coords, colors)
    reader = svdag.build(ucoords, ucolors, depth=7, lod=True, threads=2).open()
    expected_found = reader.contains(coords)
    expected_level4 = reader.colors_at(coords, level=4)

    def job(k: int):
        if k % 3 == 0:
            return "found", reader.contains(coords)
        if k % 3 == 1:
            return "colors", reader.colors_at(ucoords)
        return "level4", reader.colors_at(coords, level=4)

    with ThreadPoolExecutor(max_workers=4) as pool:
        for kind, result in pool.map(job, range(12)):
            if kind == "found":
                np.testing.assert_array_equal(result, expected_found)
            elif kind == "colors":
                np.testing.assert_array_equal(result, ucolors)
            else:
                np.testing.assert_array_equal(result, expected_level4)


def test_close_from_another_thread_is_safe(rng):
    coords = rng.integers(0, 64, size=(5000, 3), dtype=np.uint32)
    reader = svdag.build(coords, depth=6).open()
    points = rng.integers(0, 64, size=(400_000, 3), dtype=np.uint32)
    results = []

    def query() -> None:
        try:
            results.append(reader.contains(points))
        except svdag.InvalidArgumentError:  # closed before the query began
            pass

    worker = threading.Thread(target=query)
    worker.start()
    reader.close()  # the running query keeps its own hold on the file
    worker.join()
    assert len(results) in (0, 1)  # it either ran or found the reader closed
    if results:
        assert results[0].sum() > 0


def test_builder_is_serialised_between_threads(rng):
    b = svdag.Builder(7)
    chunks = [rng.integers(0, 128, size=(20000, 3), dtype=np.uint32) for _ in range(8)]
    with ThreadPoolExecutor(max_workers=4) as pool:
        list(pool.map(b.add_voxels, chunks))
    with b.open() as r:
        everything = np.concatenate(chunks)
        assert r.voxel_count == len(np.unique(everything, axis=0))
        assert r.contains(everything).all()
