#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""How much exact ordering shows in a flythrough job's pixels (standard library only).

Renders the frames of JOB twice, with the exact sorter (xmpvo) and with an approximate
one (--method, default centroid), without the audit, as float EXRs, and compares each
pair with `xmpvo diff`: a pixel counts when some channel differs by more than the
threshold (default 1/255). Prints per frame and in total the share of the covered pixels
(pixels the xmpvo frame has fragments on, from its manifest) that differ.

    tools/order_contrast.py configs/default.json [--frames 0:48:8] [--tf TF.json]
        [--size WxH] [--method centroid] [--xmpvo build/xmpvo] [--json]

--tf replaces the job's render.transfer_function with the JSON object in that file (or a
colour-map name), to choose a transfer function by measurement. --size renders smaller
frames (same cameras): the share of the covered pixels hardly depends on it (the default
job: 2.19% at 640x360, 2.20% at 160x90) and 160x90 takes a sixteenth of the pixels.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("order_contrast: %s failed (%d):\n%s%s" % (" ".join(cmd), r.returncode, r.stdout,
                                                          r.stderr))
    return r.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("job")
    ap.add_argument("--frames", default="", help="A:B[:S] as xmpvo run --frames")
    ap.add_argument("--tf", default="", help="transfer function: JSON file or colour-map name")
    ap.add_argument("--method", default="centroid")
    ap.add_argument("--size", default="", help="WxH instead of the job's render.size")
    ap.add_argument("--xmpvo", default=os.path.join(os.path.dirname(__file__), "..", "build",
                                                    "xmpvo"))
    ap.add_argument("--threshold", default=str(1 / 255))
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()

    with open(a.job) as f:
        job = json.load(f)
    job_dir = os.path.dirname(os.path.abspath(a.job))
    mesh = job["mesh"] if isinstance(job["mesh"], dict) else {"path": job["mesh"]}
    if not mesh["path"].startswith("builtin:") and not os.path.isabs(mesh["path"]):
        mesh["path"] = os.path.join(job_dir, mesh["path"])
    job["mesh"] = mesh
    render = job.setdefault("render", {})
    if a.tf:
        if os.path.exists(a.tf):
            with open(a.tf) as f:
                render["transfer_function"] = json.load(f)
        else:
            render["transfer_function"] = a.tf
    elif isinstance(render.get("transfer_function"), str) and not os.path.isabs(
            render["transfer_function"]) and os.path.exists(
                os.path.join(job_dir, render["transfer_function"])):
        render["transfer_function"] = os.path.join(job_dir, render["transfer_function"])
    render["pixel_type"] = "float"
    if a.size:
        try:
            w, h = (int(x) for x in a.size.lower().split("x"))
            if w < 1 or h < 1:
                raise ValueError
        except ValueError:
            ap.error("--size: expected WxH with positive integers, e.g. 160x90, got %r" % a.size)
        render["size"] = [w, h]
    job["audit"] = {"every": 0}
    job.pop("$schema", None)

    tmp = tempfile.mkdtemp(prefix="order_contrast_")
    manifests = {}
    for method in ("xmpvo", a.method):
        job.setdefault("sort", {})["method"] = method
        path = os.path.join(tmp, method + ".json")
        with open(path, "w") as f:
            json.dump(job, f)
        cmd = [a.xmpvo, "run", path, "--out", os.path.join(tmp, method), "--quiet", "--json"]
        if a.frames:
            cmd += ["--frames", a.frames]
        run(cmd)
        name = "manifest.json"
        if a.frames:
            name = [n for n in os.listdir(os.path.join(tmp, method)) if n.startswith("manifest")][0]
        with open(os.path.join(tmp, method, name)) as f:
            manifests[method] = json.load(f)

    rows, above, covered = [], 0, 0
    for fx, fa in zip(manifests["xmpvo"]["frames"], manifests[a.method]["frames"]):
        d = json.loads(run([a.xmpvo, "diff", os.path.join(tmp, "xmpvo", fx["file"]),
                            os.path.join(tmp, a.method, fa["file"]), "--threshold", a.threshold,
                            "--json"]))
        rows.append({"frame": fx["index"], "covered_pixels": fx["covered_pixels"],
                     "pixels_above": d["pixels_above"], "max_abs_error": d["max_abs_error"],
                     "rmse": d["rmse"],
                     "share_of_covered": d["pixels_above"] / max(1, fx["covered_pixels"])})
        above += d["pixels_above"]
        covered += fx["covered_pixels"]
    total = {"job": a.job, "method": a.method, "frames": len(rows), "pixels_above": above,
             "covered_pixels": covered, "share_of_covered": above / max(1, covered),
             "threshold": float(a.threshold), "rows": rows}
    for m in manifests.values():
        for frame in m["frames"]:
            os.remove(os.path.join(tmp, "xmpvo" if m is manifests["xmpvo"] else a.method,
                                   frame["file"]))
    if a.json:
        print(json.dumps(total, indent=1))
    else:
        for r in rows:
            print("frame %3d: %6d of %6d covered pixels (%5.1f%%) differ by more than %.4g, max %.3g"
                  % (r["frame"], r["pixels_above"], r["covered_pixels"],
                     100 * r["share_of_covered"], float(a.threshold), r["max_abs_error"]))
        print("%s vs xmpvo on %s: %d of %d covered pixels (%.2f%%) over %d frames" %
              (a.method, a.job, above, covered, 100 * total["share_of_covered"], len(rows)))


main()
