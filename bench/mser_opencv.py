#!/usr/bin/env python3
"""Times OpenCV's MSER (cv2.MSER_create() defaults, detectRegions) on the inputs of
`nodes/strokes/benches/mser.rs`: the BGR2GRAY grey of data/bench/*_512.png and starry_night_512
upscaled 2x by pixel replication (1024x640). Prints the median of 5 runs (after one warm-up) per
image, and the region count. Skips itself (exit 0) when cv2 is not installed.

    pip install 'opencv-python-headless>=5.1'
    python3 bench/mser_opencv.py
"""
import pathlib
import statistics
import sys
import time

try:
    import cv2
    import numpy as np
except ImportError:
    print("mser_opencv: cv2 not installed, skipping")
    sys.exit(0)

ROOT = pathlib.Path(__file__).resolve().parents[1]


def gray(name):
    return cv2.cvtColor(cv2.imread(str(ROOT / "data/bench" / (name + ".png"))), cv2.COLOR_BGR2GRAY)


def main():
    cv2.setNumThreads(1)
    inputs = [(n, gray(n)) for n in ("sunflowers_512", "starry_night_512", "sakai_flowers_512")]
    big = np.repeat(np.repeat(gray("starry_night_512"), 2, axis=0), 2, axis=1)
    inputs.append(("starry_night_1024", np.ascontiguousarray(big)))
    mser = cv2.MSER_create()
    print("OpenCV %s" % cv2.__version__)
    for name, g in inputs:
        regions, _ = mser.detectRegions(g)
        times = []
        for _ in range(5):
            t = time.perf_counter()
            mser.detectRegions(g)
            times.append(time.perf_counter() - t)
        print("%-20s %4dx%-4d %5d regions  median %.2f ms" % (
            name, g.shape[1], g.shape[0], len(regions), 1e3 * statistics.median(times)))


if __name__ == "__main__":
    main()
