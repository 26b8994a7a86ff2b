#!/usr/bin/env python3
"""Times OpenCV's colour-guide guided filter (cv2.ximgproc.guidedFilter) against relievo's
(relievo_nodes_segment::guided_filter_color, through nodes/segment/examples/guided_bench.rs) on
the same input: data/bench/starry_night_512.png upscaled to 1024x1024 (bilinear) as the RGB
guide (8-bit codes / 255, float32), and the binary mask "grey > 127" of it as the filtered input;
radius 8, eps 1e-3. Prints the median of REPS runs (after one warm-up) of each, in ms and ms per
megapixel, one thread and all threads, and the largest absolute difference of the outputs, over
the whole image and away from the border (OpenCV reflects windows at the border, relievo clips
them, as He et al.'s reference code does). Skips itself (exit 0) when cv2.ximgproc is missing.

OpenCV is given the 8-bit guide (codes 0-255) with eps * 255^2, which is the same filter as a
[0, 1] guide with eps: measured with OpenCV 5.1.0, a float32 [0, 1] guide gives results that do
not depend on eps and differ from He et al.'s filter by up to 0.6 on a 64x64 test, while the
8-bit guide with the scaled eps agrees with a float64 NumPy reference to 1.5e-6 inside.

    pip install opencv-contrib-python-headless
    python3 bench/guided_opencv.py
"""
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

try:
    import cv2
    import cv2.ximgproc  # noqa: F401
    import numpy as np
except ImportError:
    print("guided_opencv: cv2.ximgproc not installed (pip install opencv-contrib-python-headless), skipping")
    sys.exit(0)

ROOT = pathlib.Path(__file__).resolve().parents[1]
RADIUS = 8
EPS = 1e-3
REPS = int(os.environ.get("REPS", "10"))
SIZE = 1024


def opencv_ms(guide, src, threads):
    cv2.setNumThreads(threads)
    eps = EPS * 255.0 * 255.0
    out = cv2.ximgproc.guidedFilter(guide, src, RADIUS, eps)
    times = []
    for _ in range(REPS):
        t = time.perf_counter()
        out = cv2.ximgproc.guidedFilter(guide, src, RADIUS, eps)
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times), out


def ours(guide_png, src_png, out_f32, threads):
    env = dict(os.environ)
    if threads:
        env["RAYON_NUM_THREADS"] = str(threads)
    exe = ROOT / "target/release/examples/guided_bench"
    line = subprocess.run(
        [str(exe), guide_png, src_png, out_f32, str(RADIUS), str(EPS), str(REPS)],
        check=True, capture_output=True, text=True, env=env).stdout.strip()
    ms = float(line.split("median ")[1].split(" ms")[0])
    return ms, line


def main():
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "relievo-nodes-segment",
                    "--example", "guided_bench"], cwd=ROOT, check=True)
    img = cv2.imread(str(ROOT / "data/bench/starry_night_512.png"))
    img = cv2.resize(img, (SIZE, SIZE), interpolation=cv2.INTER_LINEAR)
    mask = np.where(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY) > 127, 255, 0).astype(np.uint8)
    guide = img  # 8-bit, see the module docstring
    src = mask.astype(np.float32) / 255.0
    mpx = SIZE * SIZE / 1e6
    print("OpenCV %s, %dx%d RGB guide, radius %d, eps %g, median of %d" % (
        cv2.__version__, SIZE, SIZE, RADIUS, EPS, REPS))
    with tempfile.TemporaryDirectory() as tmp:
        gp, sp, op = (os.path.join(tmp, n) for n in ("guide.png", "src.png", "out.f32"))
        cv2.imwrite(gp, img)
        cv2.imwrite(sp, mask)
        for threads in (1, 0):
            cv_ms, cv_out = opencv_ms(guide, src, threads if threads else -1)
            our_ms, line = ours(gp, sp, op, threads)
            label = "1 thread" if threads else "all threads"
            print("%-11s OpenCV %8.2f ms  %7.2f ms/Mpx" % (label, cv_ms, cv_ms / mpx))
            print("%-11s relievo %7.2f ms  %7.2f ms/Mpx   (%s)" % (label, our_ms, our_ms / mpx, line))
            print("%-11s relievo / OpenCV time: %.2f" % (label, our_ms / cv_ms))
        q = np.fromfile(op, dtype="<f4").reshape(SIZE, SIZE)
        d = np.abs(q - cv_out)
        b = 2 * RADIUS
        print("max |relievo - OpenCV|: %.3g whole image, %.3g at least %d px from the border" % (
            d.max(), d[b:-b, b:-b].max(), b))


if __name__ == "__main__":
    main()
