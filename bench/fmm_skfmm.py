#!/usr/bin/env python3
"""Times scikit-fmm's travel_time on the problem of `nodes/relief/benches/fmm.rs`: a 1024x1024
grid, circular zero level set of radius 300 px about the centre, unit speed, both sides
marched, first and second order. Prints the median of 5 runs (after one warm-up) per order.
Skips itself (exit 0) when skfmm is not installed.

    pip install scikit-fmm
    python3 bench/fmm_skfmm.py
    cargo bench -p relievo-nodes-relief --bench fmm
"""
import statistics
import sys
import time

try:
    import numpy as np
    import skfmm
except ImportError:
    print("fmm_skfmm: skfmm not installed, skipping")
    sys.exit(0)

N = 1024


def main():
    c = (N - 1) / 2.0
    y, x = np.mgrid[0:N, 0:N].astype(np.float64)
    phi = np.hypot(x - c, y - c) - 300.0
    speed = np.ones_like(phi)
    for order in (1, 2):
        skfmm.travel_time(phi, speed, dx=1.0, order=order)
        times = []
        for _ in range(5):
            t0 = time.perf_counter()
            skfmm.travel_time(phi, speed, dx=1.0, order=order)
            times.append(time.perf_counter() - t0)
        print(f"skfmm {skfmm.__version__} travel_time 1024^2 order {order}: "
              f"median {statistics.median(times):.3f} s")


if __name__ == "__main__":
    main()
