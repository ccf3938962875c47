#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""An emission-absorption ray caster for tetrahedral meshes that shares nothing with xmpvo's
renderers: NumPy only, for the check that xmpvo's images are right, not merely consistent.

Reads a VTK legacy ASCII mesh (as `xmpvo convert` writes it) and a transfer function in
xmpvo's JSON control-point format, and writes a PFM image (RGB, float) of what the
documented optical model gives: rgb and opacity piecewise linear in the scalar (ends held,
opacity clamped to 1 - 1e-6), sigma = -ln(1 - a) / unit_length (default: the bounding-box
diagonal / 50), the scalar linear in each tet; colour = integral of c sigma T along the
ray, composited over the background.

Per pixel ray (the camera as xmpvo documents it: pixel centres, vertical fov), every tet's
closed interval [t_in, t_out] along the ray comes from its barycentric coordinates; the
union of the intervals is cut at every interval end, and each piece between two cuts is
counted once (so a stretch lying in a face shared by two cells is not counted twice),
with the scalar from any tet covering it. Each piece is integrated by `--steps` slabs of
their midpoint's sigma and colour, composited exactly (error O(1/steps^2); 256 steps give
< 1e-5 on these meshes).
"""
import argparse
import json
import math
import sys

import numpy as np


def read_vtk(path):
    with open(path) as f:
        tokens = f.read().split()
    i = 0
    points = cells = None
    fields = {}
    n_points = 0
    while i < len(tokens):
        t = tokens[i].upper()
        if t == "POINTS":
            n_points = int(tokens[i + 1])
            points = np.array(tokens[i + 3:i + 3 + 3 * n_points], dtype=float).reshape(-1, 3)
            i += 3 + 3 * n_points
        elif t == "CELLS":
            n, size = int(tokens[i + 1]), int(tokens[i + 2])
            raw = np.array(tokens[i + 3:i + 3 + size], dtype=np.int64)
            i += 3 + size
            out, j = [], 0
            for _ in range(n):
                k = raw[j]
                if k == 4:
                    out.append(raw[j + 1:j + 5])
                j += k + 1
            cells = np.array(out, dtype=np.int64)
        elif t == "SCALARS":
            name = tokens[i + 1]
            i += 3
            if i < len(tokens) and tokens[i].isdigit():
                i += 1
            if tokens[i].upper() == "LOOKUP_TABLE":
                i += 2
            fields[name] = np.array(tokens[i:i + n_points], dtype=float)
            i += n_points
        else:
            i += 1
    if points is None or cells is None:
        sys.exit(f"{path}: no POINTS or CELLS")
    return points, cells, fields


def model(tf, lo, hi):
    pts = tf["points"]
    s, rgba = [], []
    for p in pts:
        if isinstance(p, dict):
            s.append(p["s"]), rgba.append(p["rgba"])
        else:
            s.append(p[0]), rgba.append(p[1:5])
    s = np.array(s, dtype=float)
    rgba = np.array(rgba, dtype=np.float32).astype(float)  # xmpvo keeps them as floats
    if not tf.get("absolute", False):
        lo, hi = tf.get("range", [lo, hi])
        s = lo + s * (hi - lo)
    rgba[:, 3] = np.minimum(rgba[:, 3], 1 - 1e-6)
    return s, rgba


def render(args):
    points, cells, fields = read_vtk(args.mesh)
    if args.field in fields:
        scalar = fields[args.field]
    elif args.field in ("x", "y", "z"):
        scalar = points[:, "xyz".index(args.field)]
    else:
        sys.exit(f"{args.mesh}: no field {args.field!r} (have {sorted(fields)})")
    with open(args.tf) as f:
        tf = json.load(f)
    xs, rgba = model(tf, scalar.min(), scalar.max())
    lo, hi = points.min(axis=0), points.max(axis=0)
    unit = tf.get("unit_length", float(np.linalg.norm(hi - lo)) / 50)

    eye, target, up = (np.array(v, dtype=float) for v in (args.eye, args.target, args.up))
    w, h = args.size
    fwd = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(fwd, up)
    right /= np.linalg.norm(right)
    upv = np.cross(right, fwd)
    ty = math.tan(args.fov * math.pi / 360)
    tx = ty * w / h

    # Barycentric coordinates as affine functions of a point: lambda = M (p - p3) for
    # lambda_0..2, lambda_3 = 1 - sum.
    P = points[cells]  # (n, 4, 3)
    A = np.transpose(P[:, :3, :] - P[:, 3:4, :], (0, 2, 1))  # columns p_k - p3
    ok = np.abs(np.linalg.det(A)) > 1e-14 * np.abs(A).max(axis=(1, 2)) ** 3
    A, P, cells_ok = A[ok], P[ok], cells[ok]
    Minv = np.linalg.inv(A)
    S = scalar[cells_ok]  # (n, 4)
    e3 = eye[None, :] - P[:, 3, :]
    lam_eye = np.einsum("nij,nj->ni", Minv, e3)
    lam_eye = np.concatenate([lam_eye, 1 - lam_eye.sum(axis=1, keepdims=True)], axis=1)
    bg = np.array(args.background, dtype=float)
    out = np.zeros((h, w, 3))
    steps = args.steps
    u = (np.arange(steps) + 0.5) / steps
    for py in range(h):
        for px in range(w):
            sx = (2.0 * (px + 0.5) / w - 1.0) * tx
            sy = (1.0 - 2.0 * (py + 0.5) / h) * ty
            d = fwd + sx * right + sy * upv
            dl = np.einsum("nij,j->ni", Minv, d)
            dl = np.concatenate([dl, -dl.sum(axis=1, keepdims=True)], axis=1)
            with np.errstate(divide="ignore", invalid="ignore"):
                r = -lam_eye / dl
            t_in = np.where(dl > 0, r, -np.inf).max(axis=1)
            t_out = np.where(dl < 0, r, np.inf).min(axis=1)
            parallel_out = ((dl == 0) & (lam_eye < 0)).any(axis=1)
            t_in = np.maximum(t_in, 0.0)
            hit = (t_out > t_in) & ~parallel_out
            idx = np.nonzero(hit)[0]
            colour = np.zeros(3)
            keep = 1.0
            if idx.size:
                a_in, a_out = t_in[idx], t_out[idx]
                cuts = np.unique(np.concatenate([a_in, a_out]))
                dn = np.linalg.norm(d)
                for c0, c1 in zip(cuts[:-1], cuts[1:]):
                    mid = 0.5 * (c0 + c1)
                    cover = idx[(a_in <= mid) & (a_out >= mid)]
                    if cover.size == 0 or c1 <= c0:
                        continue
                    k = cover[0]
                    ts = c0 + (c1 - c0) * u
                    lam = lam_eye[k][None, :] + ts[:, None] * dl[k][None, :]
                    s = lam @ S[k]
                    col = np.stack([np.interp(s, xs, rgba[:, j]) for j in range(4)], axis=1)
                    sigma = -np.log1p(-col[:, 3]) / unit
                    a = -np.expm1(-sigma * (c1 - c0) * dn / steps)
                    trans = np.concatenate([[1.0], np.cumprod(1 - a)[:-1]])
                    colour += keep * (trans[:, None] * a[:, None] * col[:, :3]).sum(axis=0)
                    keep *= np.prod(1 - a)
            out[py, px] = colour + keep * bg[:3]
    return out


def write_pfm(path, img):
    h, w, _ = img.shape
    with open(path, "wb") as f:
        f.write(f"PF\n{w} {h}\n-1.0\n".encode())
        f.write(np.flipud(img).astype("<f4").tobytes())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("mesh")
    ap.add_argument("--tf", required=True)
    ap.add_argument("--field", required=True)
    ap.add_argument("--eye", type=float, nargs=3, required=True)
    ap.add_argument("--target", type=float, nargs=3, required=True)
    ap.add_argument("--up", type=float, nargs=3, default=[0, 0, 1])
    ap.add_argument("--fov", type=float, default=45)
    ap.add_argument("--size", type=int, nargs=2, default=[48, 36])
    ap.add_argument("--background", type=float, nargs=4, default=[0, 0, 0, 1])
    ap.add_argument("--steps", type=int, default=256)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    write_pfm(args.out, render(args))


if __name__ == "__main__":
    main()
