"""The one way benchmarks time things: the median wall time over repeats, after a warm-up."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable


def median_seconds(work: Callable[[], object], repeats: int, *, warm_up: bool = True) -> float:
    """Median wall time of ``work()`` over ``repeats`` calls, in seconds (one untimed call first
    when ``warm_up``, so caches and lazy imports are not counted)."""
    if warm_up:
        work()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return statistics.median(times)
