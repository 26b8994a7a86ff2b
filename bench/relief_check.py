#!/usr/bin/env python3
"""External check of a relievo relief export, independent of relievo's own code.

Loads the textured GLB and OBJ with trimesh (its own glTF/OBJ/MTL readers and UV conventions)
and the STL, and renders them with a small numpy rasteriser (orthographic, z-buffer, bilinear
texture lookup):

- front, unlit, at the size of the stroke folder's `painting.png`: PSNR and mean absolute error
  against `painting.png` (also with 3x3 samples per pixel box-filtered, as a viewer that does
  not sample at pixel centres sees it), the share of pixels where nothing is hit, and the share where the
  background plate is hit although `labels.png` puts a stroke there;
- the raised area (projected area whose front-most surface is above `--eps` mm) of each
  textured mesh and of the STL, on a 4x supersampled grid;
- optionally (`--views DIR`) lit renders from a few angles (with the files' own normals) and
  close-ups (flat-shaded from the triangles, and with the files' normals), to look at.

Usage: python3 bench/relief_check.py out/relief [--views out/relief_check] [--json]
Needs: pip install numpy pillow trimesh
"""

import argparse
import json
import math
import os
import sys

import numpy as np
from PIL import Image
import trimesh


def _rgba(img):
    """A PIL image as float RGBA in [0, 1] (sRGB values)."""
    return np.asarray(img.convert("RGBA"), dtype=np.float64) / 255.0


def load_glb(path):
    """Parts of a glTF binary read by trimesh: name, vertices (mm), faces, uv (v up, trimesh's
    convention), RGBA texture, whether the material blends."""
    scene = trimesh.load(path, force="scene", process=False)
    parts, textures = [], {}
    for node in scene.graph.nodes_geometry:
        transform, gname = scene.graph[node]
        g = scene.geometry[gname]
        v = trimesh.transformations.transform_points(g.vertices, transform) * 1000.0
        uv = getattr(g.visual, "uv", None)
        mat = getattr(g.visual, "material", None)
        img = getattr(mat, "baseColorTexture", None)
        if id(img) not in textures:
            textures[id(img)] = None if img is None else _rgba(img)
        # The file's NORMAL attribute (trimesh keeps it as the vertex normals).
        nrm = trimesh.transformations.transform_points(g.vertex_normals, transform, translate=False)
        parts.append(
            {
                "name": str(gname),
                "n": None if nrm is None else np.asarray(nrm, dtype=np.float64),
                "v": np.asarray(v, dtype=np.float64),
                "f": np.asarray(g.faces, dtype=np.int64),
                "uv": None if uv is None else np.asarray(uv, dtype=np.float64),
                "tex": textures[id(img)],
                "blend": str(getattr(mat, "alphaMode", "OPAQUE") or "OPAQUE").upper() == "BLEND",
            }
        )
    return parts


def load_obj(path):
    """Parts of a Wavefront OBJ (own reader: trimesh renames `o`/`g` objects): one per `o`,
    `vt` with v up as the format says, the `map_Kd` texture of the MTL (and `map_d`: blend)."""
    base = os.path.dirname(path)
    vs, vts, vns = [], [], []
    objects = []  # (name, [(vi, ti) * 3 per face])
    mtl = {}
    cur_mtl = None
    for line in open(path):
        t = line.split()
        if not t or t[0].startswith("#"):
            continue
        if t[0] == "v":
            vs.append([float(x) for x in t[1:4]])
        elif t[0] == "vt":
            vts.append([float(x) for x in t[1:3]])
        elif t[0] == "vn":
            vns.append([float(x) for x in t[1:4]])
        elif t[0] == "o":
            objects.append([t[1] if len(t) > 1 else "", [], None])
        elif t[0] == "usemtl":
            cur_mtl = t[1]
            if objects:
                objects[-1][2] = cur_mtl
        elif t[0] == "mtllib":
            name = None
            for ml in open(os.path.join(base, t[1])):
                m = ml.split()
                if not m:
                    continue
                if m[0] == "newmtl":
                    name = m[1]
                    mtl[name] = {}
                elif name and m[0] in ("map_Kd", "map_d", "d"):
                    mtl[name][m[0]] = m[-1]
        elif t[0] == "f":
            if not objects:
                objects.append(["", [], cur_mtl])
            corners = []
            for c in t[1:]:
                idx = c.split("/")
                vi = int(idx[0])
                ti = int(idx[1]) if len(idx) > 1 and idx[1] else 0
                ni = int(idx[2]) if len(idx) > 2 and idx[2] else 0
                corners.append(
                    (
                        vi - 1 if vi > 0 else len(vs) + vi,
                        ti - 1 if ti > 0 else len(vts) + ti,
                        ni - 1 if ni > 0 else len(vns) + ni,
                    )
                )
            for k in range(1, len(corners) - 1):
                objects[-1][1].append((corners[0], corners[k], corners[k + 1]))
    vs, vts = np.array(vs, float), np.array(vts, float) if vts else None
    vns = np.array(vns, float) if vns else None
    textures, parts = {}, []
    for name, faces, m in objects:
        if not faces:
            continue
        info = mtl.get(m, {})
        tname = info.get("map_Kd")
        if tname not in textures:
            textures[tname] = _rgba(Image.open(os.path.join(base, tname))) if tname else None
        fa = np.array(faces)  # (n, 3, 3)
        # Expand to per-corner vertices so each corner keeps its own uv.
        n = len(fa)
        v = vs[fa[:, :, 0].reshape(-1)]
        uv = vts[fa[:, :, 1].reshape(-1)] if vts is not None else None
        nrm = vns[fa[:, :, 2].reshape(-1)] if vns is not None else None
        parts.append(
            {
                "name": name,
                "n": nrm,
                "v": v,
                "f": np.arange(3 * n).reshape(n, 3),
                "uv": uv,
                "tex": textures[tname],
                "blend": "map_d" in info or float(info.get("d", 1)) < 1,
            }
        )
    return parts


def load_stl(path):
    """The STL's facets that face the viewer (+z): seen from the front, the front-most surface
    of a closed solid is always one of them, and the side walls and the bottom (a fan whose
    triangles span the whole painting) would only cost the rasteriser memory."""
    m = trimesh.load(path, force="mesh", process=False)
    v, f = np.asarray(m.vertices, float), np.asarray(m.faces)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    nz = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    return [{"name": "stl", "n": None, "v": v, "f": f[nz > 0], "uv": None, "tex": None, "blend": False}]


def rasterise(parts, width, height, rect, view=None):
    """Front-most surface per pixel centre. `rect` = (x0, y0, x1, y1) in mm maps to the image
    (y up in mm, down in the image). `view` rotates points first (3x3, applied to
    centred coordinates) for angled views. Returns arrays over hit pixels: pixel index, part,
    face, barycentrics (n, 3), depth."""
    x0, y0, x1, y1 = rect
    all_v, all_f, owner = [], [], []
    off = 0
    for k, p in enumerate(parts):
        all_v.append(p["v"])
        all_f.append(p["f"] + off)
        owner.append(np.full(len(p["f"]), k))
        off += len(p["v"])
    v = np.concatenate(all_v)
    f = np.concatenate(all_f)
    owner = np.concatenate(owner)
    if view is not None:
        c = np.array([(x0 + x1) / 2, (y0 + y1) / 2, 0.0])
        v = (v - c) @ view.T + c
    sx = (v[:, 0] - x0) / (x1 - x0) * width
    sy = (y1 - v[:, 1]) / (y1 - y0) * height
    z = v[:, 2]
    a, b, c = f[:, 0], f[:, 1], f[:, 2]
    ax, ay, bx, by, cx, cy = sx[a], sy[a], sx[b], sy[b], sx[c], sy[c]
    area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    ok = np.abs(area) > 1e-12
    ix0 = np.ceil(np.minimum(np.minimum(ax, bx), cx) - 0.5).astype(np.int64)
    ix1 = np.floor(np.maximum(np.maximum(ax, bx), cx) - 0.5).astype(np.int64)
    iy0 = np.ceil(np.minimum(np.minimum(ay, by), cy) - 0.5).astype(np.int64)
    iy1 = np.floor(np.maximum(np.maximum(ay, by), cy) - 0.5).astype(np.int64)
    ix0, iy0 = np.maximum(ix0, 0), np.maximum(iy0, 0)
    ix1, iy1 = np.minimum(ix1, width - 1), np.minimum(iy1, height - 1)
    nw, nh = ix1 - ix0 + 1, iy1 - iy0 + 1
    ok &= (nw > 0) & (nh > 0)
    tri = np.nonzero(ok)[0]
    counts = (nw[tri] * nh[tri]).astype(np.int64)
    rep = np.repeat(tri, counts)
    start = np.repeat(np.cumsum(counts) - counts, counts)
    local = np.arange(len(rep)) - start
    px = ix0[rep] + local % nw[rep]
    py = iy0[rep] + local // nw[rep]
    qx, qy = px + 0.5, py + 0.5
    ar = area[rep]
    w0 = ((bx[rep] - qx) * (cy[rep] - qy) - (by[rep] - qy) * (cx[rep] - qx)) / ar
    w1 = ((cx[rep] - qx) * (ay[rep] - qy) - (cy[rep] - qy) * (ax[rep] - qx)) / ar
    w2 = 1.0 - w0 - w1
    tol = -1e-9
    inside = (w0 >= tol) & (w1 >= tol) & (w2 >= tol)
    rep, px, py = rep[inside], px[inside], py[inside]
    bary = np.stack([w0[inside], w1[inside], w2[inside]], axis=1)
    depth = bary[:, 0] * z[a[rep]] + bary[:, 1] * z[b[rep]] + bary[:, 2] * z[c[rep]]
    pix = py * width + px
    # Front to back per pixel.
    order = np.lexsort((-depth, pix))
    pix_s = pix[order]
    rank = np.zeros(len(order), np.int64)
    if len(order):
        newpix = np.ones(len(order), bool)
        newpix[1:] = pix_s[1:] != pix_s[:-1]
        starts = np.nonzero(newpix)[0]
        rank = np.arange(len(order)) - np.repeat(starts, np.diff(np.append(starts, len(order))))
    face_off = np.cumsum([0] + [len(p["f"]) for p in parts])
    gface = rep[order]
    part = owner[gface]
    lface = gface - face_off[part]
    return pix_s, rank, part, lface, bary[order], depth[order], f[gface], v


def sample(tex, uv):
    """Bilinear lookup, uv with v up (OpenGL convention), clamp to edge."""
    h, w = tex.shape[:2]
    x = uv[:, 0] * w - 0.5
    y = (1.0 - uv[:, 1]) * h - 0.5
    x = np.clip(x, 0, w - 1)
    y = np.clip(y, 0, h - 1)
    xi = np.minimum(np.floor(x).astype(int), w - 2 if w > 1 else 0)
    yi = np.minimum(np.floor(y).astype(int), h - 2 if h > 1 else 0)
    fx, fy = (x - xi)[:, None], (y - yi)[:, None]
    x1 = np.minimum(xi + 1, w - 1)
    y1 = np.minimum(yi + 1, h - 1)
    return (
        tex[yi, xi] * (1 - fx) * (1 - fy)
        + tex[yi, x1] * fx * (1 - fy)
        + tex[y1, xi] * (1 - fx) * fy
        + tex[y1, x1] * fx * fy
    )


def bounds(parts):
    v = np.concatenate([p["v"] for p in parts])
    return v[:, 0].min(), v[:, 1].min(), v[:, 0].max(), v[:, 1].max()


def shade_render(parts, width, height, rect, view=None, lit=False, bg=(1.0, 0.0, 0.0), smooth=False):
    """Colour image of the textured parts (unlit = texture colour; lit = Lambert on face normals
    with ambient 0.25, light from the upper left front), blending materials composited back to
    front over `bg`. Returns the image, the front-most part per pixel (-1: none) and the mean
    texture alpha of the front-most hits."""
    pix, rank, part, lface, bary, depth, tris, v = rasterise(parts, width, height, rect, view)
    img = np.tile(np.array(bg, float), (width * height, 1))
    hitpart = np.full(width * height, -1)
    front = rank == 0
    hitpart[pix[front]] = part[front]
    col = np.zeros((len(pix), 4))
    col[:, 3] = 1.0
    for k, p in enumerate(parts):
        m = part == k
        if not m.any():
            continue
        if p["uv"] is None or p["tex"] is None:
            col[m, :3] = 0.8
            continue
        fl = p["f"][lface[m]]
        uv = (
            bary[m, 0:1] * p["uv"][fl[:, 0]]
            + bary[m, 1:2] * p["uv"][fl[:, 1]]
            + bary[m, 2:3] * p["uv"][fl[:, 2]]
        )
        c = sample(p["tex"], uv)
        if not p["blend"]:
            c[:, 3] = 1.0
        col[m] = c
    if lit:
        a, b, c = v[tris[:, 0]], v[tris[:, 1]], v[tris[:, 2]]
        n = np.cross(b - a, c - a)
        if smooth:
            # The file's own vertex normals, interpolated (turned like the vertices).
            for k, p in enumerate(parts):
                m = part == k
                if p.get("n") is None or not m.any():
                    continue
                fl = p["f"][lface[m]]
                nn = bary[m, 0:1] * p["n"][fl[:, 0]] + bary[m, 1:2] * p["n"][fl[:, 1]] + bary[m, 2:3] * p["n"][fl[:, 2]]
                n[m] = nn if view is None else nn @ view.T
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
        n[n[:, 2] < 0] *= -1
        light = np.array([-0.45, 0.55, 1.0])
        light /= np.linalg.norm(light)
        lam = np.clip(n @ light, 0, 1)
        col[:, :3] = col[:, :3] * (0.25 + 0.75 * lam)[:, None]
    # Back to front: deepest rank first; opaque hits end the stack.
    alpha_front = float(np.mean(col[front, 3])) if front.any() else 0.0
    for r in range(int(rank.max()) if len(rank) else -1, -1, -1):
        m = rank == r
        a = col[m, 3:4]
        img[pix[m]] = col[m, :3] * a + img[pix[m]] * (1 - a)
    return img.reshape(height, width, 3), hitpart.reshape(height, width), alpha_front


def depth_map(parts, width, height, rect):
    pix, rank, _, _, _, depth, *_ = rasterise(parts, width, height, rect)
    d = np.full(width * height, -np.inf)
    d[pix[rank == 0]] = depth[rank == 0]
    return d.reshape(height, width)


def rot(yaw_deg, pitch_deg):
    y, p = math.radians(yaw_deg), math.radians(pitch_deg)
    ry = np.array([[math.cos(y), 0, math.sin(y)], [0, 1, 0], [-math.sin(y), 0, math.cos(y)]])
    rx = np.array([[1, 0, 0], [0, math.cos(p), -math.sin(p)], [0, math.sin(p), math.cos(p)]])
    return rx @ ry


def save(img, path):
    Image.fromarray((np.clip(img, 0, 1) * 255 + 0.5).astype(np.uint8)).save(path)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir", help="output folder of a relief graph (relief.glb, relief.obj, relief.stl, strokes/)")
    ap.add_argument("--painting", help="painting to compare with (default DIR/strokes/painting.png)")
    ap.add_argument("--labels", help="label map (default DIR/strokes/labels.png)")
    ap.add_argument("--eps", type=float, default=1e-3, help="raised: front surface above this, mm")
    ap.add_argument("--views", help="write renders (front unlit, lit angles, close-ups) here")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    a = ap.parse_args()
    d = a.dir
    painting_path = a.painting or os.path.join(d, "strokes", "painting.png")
    pimg = Image.open(painting_path)
    parr = np.asarray(pimg)
    scale = 65535.0 if parr.dtype == np.uint16 else 255.0
    painting = parr[..., :3].astype(np.float64) / scale
    ph, pw = painting.shape[:2]
    labels = None
    lpath = a.labels or os.path.join(d, "strokes", "labels.png")
    if os.path.exists(lpath):
        labels = np.asarray(Image.open(lpath)).astype(np.int64)
    res = {"painting": painting_path, "size": [pw, ph]}
    # The ceiling of the 3x3 figure: a quad textured with the painting itself, sampled alike.
    k = 3
    ys, xs = np.mgrid[0 : ph * k, 0 : pw * k]
    quv = np.stack([((xs + 0.5) / (pw * k)).ravel(), (1 - (ys + 0.5) / (ph * k)).ravel()], axis=1)
    quad = sample(painting, quv).reshape(ph, k, pw, k, 3).mean(axis=(1, 3))
    res["quad_psnr_3x_box_db"] = float(-10 * math.log10(max(float(np.mean((quad - painting) ** 2)), 1e-20)))
    meshes = {
        "glb": load_glb(os.path.join(d, "relief.glb")),
        "obj": load_obj(os.path.join(d, "relief.obj")),
    }
    stl = load_stl(os.path.join(d, "relief.stl"))
    rect = bounds(meshes["obj"])
    res["rect_mm"] = [float(x) for x in rect]
    ss = 4
    for name, parts in meshes.items():
        img, hit, alpha = shade_render(parts, pw, ph, rect)
        err = img - painting
        mse = float(np.mean(err**2))
        r = {
            "psnr_db": float(-10 * math.log10(max(mse, 1e-20))),
            "mae_255": float(np.mean(np.abs(err)) * 255),
            "no_hit_pct": float(np.mean(hit < 0) * 100),
            "triangles": int(sum(len(p["f"]) for p in parts)),
            "parts": len(parts),
            "front_alpha": alpha,
        }
        if labels is not None and labels.shape == (ph, pw):
            bgk = [k for k, p in enumerate(parts) if "background" in p["name"]]
            on_bg = np.isin(hit, bgk)
            r["plate_through_pct"] = float(np.mean(on_bg & (labels != 0)) * 100)
        # An external viewer need not sample at pixel centres: render at 3x3 samples per pixel
        # (bilinear texture lookups between texel centres) and box-filter back to the
        # painting's size.
        big, _, _ = shade_render(parts, pw * k, ph * k, rect)
        box = big.reshape(ph, k, pw, k, 3).mean(axis=(1, 3))
        r["psnr_3x_box_db"] = float(-10 * math.log10(max(float(np.mean((box - painting) ** 2)), 1e-20)))
        dm = depth_map(parts, pw * ss, ph * ss, rect)
        r["raised_mm2"] = float(np.sum(dm > a.eps) * (rect[2] - rect[0]) * (rect[3] - rect[1]) / (pw * ph * ss * ss))
        res[name] = r
        if a.views:
            os.makedirs(a.views, exist_ok=True)
            save(img, os.path.join(a.views, f"{name}_front_unlit.png"))
            save(np.abs(err) * 4, os.path.join(a.views, f"{name}_front_err_x4.png"))
    dm = depth_map(stl, pw * ss, ph * ss, rect)
    res["stl"] = {
        "raised_mm2": float(np.sum(dm > a.eps) * (rect[2] - rect[0]) * (rect[3] - rect[1]) / (pw * ph * ss * ss)),
        "front_facing_triangles": int(len(stl[0]["f"])),
    }
    for name in meshes:
        res[name]["raised_vs_stl_pct"] = 100 * (res[name]["raised_mm2"] / max(res["stl"]["raised_mm2"], 1e-12) - 1)
    if a.views:
        parts = meshes["glb"]
        big = 3
        for yaw, pitch in [(-35, 0), (35, 0), (0, 45), (-50, 25)]:
            img, _, _ = shade_render(parts, pw * big, ph * big, _pad(rect, 0.15), rot(yaw, pitch), lit=True, smooth=True)
            save(img, os.path.join(a.views, f"glb_lit_yaw{yaw}_pitch{pitch}.png"))
        # Close-ups: the middle quarter of the painting, at 8 px per painting pixel.
        x0, y0, x1, y1 = rect
        cw, ch = (x1 - x0) / 4, (y1 - y0) / 4
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        crop = (cx - cw / 2, cy - ch / 2, cx + cw / 2, cy + ch / 2)
        z = 8 * pw // 4
        for yaw, pitch in [(0, 0), (-40, 30)]:
            for smooth in (False, True):
                img, _, _ = shade_render(parts, z, int(z * ch / cw), crop, rot(yaw, pitch), lit=True, smooth=smooth)
                kind = "smooth" if smooth else "flat"
                save(img, os.path.join(a.views, f"glb_closeup_yaw{yaw}_pitch{pitch}_{kind}.png"))
    if a.json:
        print(json.dumps(res, indent=2))
    else:
        for name in meshes:
            r = res[name]
            print(
                f"{name}: PSNR {r['psnr_db']:.2f} dB (3x3 samples box-filtered: {r['psnr_3x_box_db']:.2f} dB), MAE {r['mae_255']:.2f}/255, no hit {r['no_hit_pct']:.3f} %, "
                f"plate through {r.get('plate_through_pct', float('nan')):.3f} %, front alpha {r['front_alpha']:.3f}, raised {r['raised_mm2']:.1f} mm² "
                f"({r['raised_vs_stl_pct']:+.2f} % vs STL), {r['triangles']} triangles in {r['parts']} parts"
            )
        print(f"painting quad (the 3x3 figure's ceiling): {res['quad_psnr_3x_box_db']:.2f} dB")
        print(f"stl: raised {res['stl']['raised_mm2']:.1f} mm², {res['stl']['front_facing_triangles']} front-facing triangles")


def _pad(rect, f):
    x0, y0, x1, y1 = rect
    dx, dy = (x1 - x0) * f, (y1 - y0) * f
    return (x0 - dx, y0 - dy, x1 + dx, y1 + dy)


if __name__ == "__main__":
    sys.exit(main())
