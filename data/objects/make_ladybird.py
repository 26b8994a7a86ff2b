#!/usr/bin/env python3
"""Writes ladybird.png: a 48x40 RGBA ladybird seen from above, drawn procedurally with
16x16 supersampling per pixel (antialiased edges, transparent background). Standard library
only. Run: python3 data/objects/make_ladybird.py (writes beside this script)."""
import math
import os
import struct
import zlib

W, H, SS = 48, 40, 16


def sample(x, y):
    """Straight RGBA (0-1) of the point (x, y) in pixels, y down."""
    cx, cy = 24.0, 22.0
    # Head: a black disc in front (up).
    if math.hypot(x - cx, y - 7.5) < 6.5:
        # Two white eye spots.
        if math.hypot(x - (cx - 3.0), y - 5.5) < 1.4 or math.hypot(x - (cx + 3.0), y - 5.5) < 1.4:
            return (0.95, 0.95, 0.92, 1.0)
        return (0.04, 0.04, 0.05, 1.0)
    # Body: an ellipse, red wing cases split by a black line, black spots.
    ex, ey = (x - cx) / 19.0, (y - cy) / 16.5
    if ex * ex + ey * ey < 1.0:
        if abs(x - cx) < 0.8 and y > 10.0:
            return (0.04, 0.04, 0.05, 1.0)
        for sx, sy, r in [(-9, 16, 3.4), (9, 16, 3.4), (-11, 27, 3.0), (11, 27, 3.0), (-4, 33, 2.4), (4, 33, 2.4)]:
            if math.hypot(x - (cx + sx), y - sy) < r:
                return (0.04, 0.04, 0.05, 1.0)
        # A soft highlight towards the upper left.
        shade = 0.80 + 0.20 * max(0.0, 1.0 - math.hypot(ex + 0.45, ey + 0.45) / 0.9)
        return (0.86 * shade + 0.1 * (shade - 0.8), 0.08 * shade, 0.06 * shade, 1.0)
    return (0.0, 0.0, 0.0, 0.0)


def srgb(v):
    return 12.92 * v if v <= 0.0031308 else 1.055 * v ** (1 / 2.4) - 0.055


rows = []
for j in range(H):
    row = bytearray([0])
    for i in range(W):
        acc = [0.0, 0.0, 0.0, 0.0]
        for sj in range(SS):
            for si in range(SS):
                r, g, b, a = sample(i + (si + 0.5) / SS, j + (sj + 0.5) / SS)
                # Average premultiplied linear light.
                acc[0] += r * a
                acc[1] += g * a
                acc[2] += b * a
                acc[3] += a
        a = acc[3] / (SS * SS)
        rgb = [c / acc[3] if acc[3] > 0 else 0.0 for c in acc[:3]]
        row += bytes(round(255 * srgb(min(1.0, c))) for c in rgb) + bytes([round(255 * a)])
    rows.append(bytes(row))


def chunk(kind, data):
    c = kind + data
    return struct.pack(">I", len(data)) + c + struct.pack(">I", zlib.crc32(c) & 0xFFFFFFFF)


png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 6, 0, 0, 0))
png += chunk(b"IDAT", zlib.compress(b"".join(rows), 9)) + chunk(b"IEND", b"")
with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "ladybird.png"), "wb") as f:
    f.write(png)
