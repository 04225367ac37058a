"""Timing helpers shared by the benchmarks."""

import time


def best_time_s(func, repeat=3):
    """Best wall time of ``repeat`` calls of ``func()`` [s] (the least disturbed by a noisy machine)."""
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        func()
        best = min(best, time.perf_counter() - start)
    return best


def report(label, skylight_s, peer_label, peer_s):
    """Print one comparison line: both times and the ratio peer / skylight (above 1: skylight faster)."""
    ratio = peer_s / skylight_s if skylight_s > 0 else float("inf")
    print(f"{label}: skylight {skylight_s:.4f} s, {peer_label} {peer_s:.4f} s, "
          f"ratio {peer_label}/skylight = {ratio:.2f}", flush=True)
    return ratio
