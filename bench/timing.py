"""Timing helpers for the benchmark: best-of-N wall time, rows of the table."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field


@dataclass
class Row:
    """One line of the benchmark table.

    section : groups rows that are compared with each other.
    name : what was measured.
    seconds : best wall time of one call (scaled to the full task when ``scale`` != 1).
    baseline : name of the row in the same section that ``ratio`` divides by.
    scale : the measured call did 1/scale of the task (peers timed on a subset).
    extra : other figures (errors, counts, memory), printed and saved as they are.
    floor : name of the row in the same section that times the least work the job
        needs (the table prints ``seconds`` over that row's as "x floor").
    runs : how many runs ``seconds`` is the best of (0: not stated).
    """

    section: str
    name: str
    seconds: float
    baseline: str | None = None
    scale: float = 1.0
    extra: dict = field(default_factory=dict)
    floor: str | None = None
    runs: int = 0


def best_time(fn: Callable[[], object], repeat: int = 5, min_time: float = 0.0) -> float:
    """Best wall time in seconds of ``fn()`` over ``repeat`` calls (at least one call;
    more while the total stays under ``min_time``)."""
    best = float("inf")
    total = 0.0
    count = 0
    while count < repeat or total < min_time:
        start = time.perf_counter()
        fn()
        elapsed = time.perf_counter() - start
        best = min(best, elapsed)
        total += elapsed
        count += 1
        if count >= 1000:
            break
    return best


def best_of(
    fns: dict[str, Callable[[], object]], runs: int = 7, number: int = 1, clock: Callable[[], float] = time.perf_counter
) -> dict[str, float]:
    """Best time in seconds of one call of each function, over ``runs`` rounds in one
    process. Each round calls every function in turn (``number`` calls each, the time
    divided by ``number``: for calls of microseconds), so a slow spell of a noisy machine
    falls on all of them alike and the ratio of two bests compares like with like.
    ``clock``: wall time by default; ``time.thread_time`` (this thread's CPU time) leaves
    out the time other processes hold the cores, for single-threaded candidates.
    """
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(max(1, runs)):
        for name, fn in fns.items():
            start = clock()
            for _ in range(number):
                fn()
            best[name] = min(best[name], (clock() - start) / number)
    return best
