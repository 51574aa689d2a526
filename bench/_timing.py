"""Timing helpers shared by the benchmarks: the best of several runs, in wall or CPU time.

Speed is reported as a ratio against a baseline timed the same way in the same process; the
best of ``repeat`` runs is the figure least disturbed by other loads on a shared machine.
"""
import time


def best_of(fn, repeat: int, clock=time.perf_counter) -> float:
    """Shortest duration [s] of ``repeat`` calls of ``fn()`` measured with ``clock``."""
    best = float('inf')
    for _ in range(repeat):
        t0 = clock()
        fn()
        best = min(best, clock() - t0)
    return best
