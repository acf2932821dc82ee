"""Shared timing helper of the perf scripts (``from benchmarks.perf.timing import timed``)."""

from __future__ import annotations

import statistics
import time


def timed(fn, repeats: int) -> dict:
    """Median, min and max wall time (s) of ``repeats`` calls of ``fn``."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return {"median_s": statistics.median(times), "min_s": min(times), "max_s": max(times), "repeats": repeats}
