"""Side-by-side timing for noisy shared machines.

Candidates are timed in interleaved rounds (A, B, C, A, B, C, ...) after a warm-up, and the
median per-call time of each is reported, so a burst of load on the machine hits every candidate
alike and ratios stay meaningful.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np


def calls_per_round(fn: Callable[[], object], target_s: float = 2e-3) -> int:
    """Number of calls of ``fn`` that take about ``target_s`` seconds (at least 1)."""
    fn()
    n = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        dt = time.perf_counter() - t0
        if dt >= target_s or n >= 1 << 22:
            return max(1, int(n * target_s / max(dt, 1e-9)))
        n *= 4


def compare(
    candidates: dict[str, Callable[[], object]], rounds: int = 30, target_s: float = 2e-3, warmup: int = 3
) -> dict[str, float]:
    """Median seconds per call of each zero-argument callable, timed in interleaved rounds."""
    counts = {k: calls_per_round(f, target_s) for k, f in candidates.items()}
    samples: dict[str, list[float]] = {k: [] for k in candidates}
    for r in range(warmup + rounds):
        for k, f in candidates.items():
            c = counts[k]
            t0 = time.perf_counter()
            for _ in range(c):
                f()
            dt = (time.perf_counter() - t0) / c
            if r >= warmup:
                samples[k].append(dt)
    return {k: float(np.median(v)) for k, v in samples.items()}


def fmt_time(seconds: float) -> str:
    """Human-readable time with a unit chosen for its size."""
    if seconds < 1e-6:
        return f"{seconds * 1e9:.0f} ns"
    if seconds < 1e-3:
        return f"{seconds * 1e6:.2f} µs"
    if seconds < 1.0:
        return f"{seconds * 1e3:.2f} ms"
    return f"{seconds:.2f} s"
