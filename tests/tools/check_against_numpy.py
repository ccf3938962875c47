#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""ctest `numpy_reference`: xmpvo's splat and reference images against the NumPy ray caster
of raycast_reference.py (which shares nothing with xmpvo), every pixel within 1/255, for an
opaque and a translucent transfer function, eyes outside and inside, integer eyes, on small
meshes. Exits 77 (ctest: skipped) with a message when NumPy is missing."""
import json
import os
import subprocess
import sys
import tempfile

try:
    import numpy  # noqa: F401
except ImportError:
    print("numpy_reference: SKIPPED: NumPy is not installed for /usr/bin/python3 "
          "(apt-get install python3-numpy)")
    sys.exit(77)

HERE = os.path.dirname(os.path.abspath(__file__))
XMPVO = sys.argv[1]
LIMIT = 1 / 255

TFS = {
    "translucent": {"points": [[0, 0.1, 0.2, 0.9, 0.02], [0.4, 0.1, 0.9, 0.8, 0.1],
                               [0.7, 1.0, 0.9, 0.1, 0.2], [1, 0.9, 0.1, 0.05, 0.4]]},
    "opaque": {"points": [[0, 0.0, 0.1, 1.0, 0.3], [0.3, 0.0, 1.0, 0.3, 0.9],
                          [0.6, 1.0, 1.0, 0.0, 0.5], [1, 1.0, 0.0, 0.0, 0.99]]},
}
# (mesh, eye, target, up, fov, size): outside and inside, integer and half-integer eyes;
# square images put the diagonal rays exactly in the Kuhn grid's faces.
VIEWS = [
    ("builtin:box,cells=1000", [-20, 3, 2], [3, 3, 2], [0, 0, 1], 30, [24, 24]),
    ("builtin:box,cells=1000", [2.5, 2.5, -10], [2.5, 2.5, 3], [0, 1, 0], 40, [24, 24]),
    ("builtin:box,cells=1000", [3, 2, 2], [0, 5, 4], [0, 0, 1], 80, [32, 24]),
    ("builtin:cheese,cells=1500", [30, -22, 18], [8, 8, 8], [0, 0, 1], 40, [32, 24]),
]


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode not in (0, 1):
        sys.exit(f"failed ({r.returncode}): {' '.join(cmd)}\n{r.stdout}\n{r.stderr}")
    return r.stdout


def main():
    worst = 0.0
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        meshes = {}
        for mesh, eye, target, up, fov, size in VIEWS:
            if mesh not in meshes:
                path = os.path.join(tmp, f"mesh{len(meshes)}.vtk")
                run([XMPVO, "convert", mesh, "--out", path])
                meshes[mesh] = path
            for name, tf in TFS.items():
                tf_path = os.path.join(tmp, f"{name}.json")
                with open(tf_path, "w") as f:
                    json.dump(tf, f)
                view = ["--eye", ",".join(map(str, eye)), "--target", ",".join(map(str, target)),
                        "--up", ",".join(map(str, up)), "--fov", str(fov),
                        "--size", f"{size[0]}x{size[1]}"]
                ref = os.path.join(tmp, "numpy.pfm")
                subprocess.run(
                    [sys.executable, os.path.join(HERE, "raycast_reference.py"), meshes[mesh],
                     "--tf", tf_path, "--field", "scalar", "--eye", *map(str, eye), "--target",
                     *map(str, target), "--up", *map(str, up), "--fov", str(fov), "--size",
                     *map(str, size), "--background", "0.05", "0.05", "0.1", "1", "--out", ref],
                    check=True)
                for how in (["--method", "xmpvo"], ["--reference"]):
                    img = os.path.join(tmp, "xmpvo.exr")
                    run([XMPVO, "render", meshes[mesh], *view, *how, "--field", "scalar", "--tf",
                         tf_path, "--background", "0.05,0.05,0.1,1", "--float", "--out", img])
                    d = json.loads(run([XMPVO, "diff", img, ref, "--json"]))
                    err = d["max_abs_error"]
                    worst = max(worst, err)
                    line = f"{mesh} eye {eye} {name} {how[-1]}: max abs error {err:.3g}"
                    print(line)
                    if not err <= LIMIT:
                        failures.append(line)
    print(f"worst {worst:.3g} (limit {LIMIT:.3g})")
    if failures:
        sys.exit("over 1/255:\n" + "\n".join(failures))


if __name__ == "__main__":
    main()
