"""Shared timing helper for the benchmarks: best of several repeats, wall clock."""

import platform
import time

import numpy as np


def best_of(fn, repeat: int = 15):
    """Run ``fn`` ``repeat`` times; return (best wall time in s, last result)."""
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def machine() -> str:
    import os

    return (f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
            f"Python {platform.python_version()}, numpy {np.__version__}")
