#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""tools/order_contrast.py on a tiny job: it renders both orders at --size, counts the
covered pixels of every frame, reports a share in [0, 1] whose count is the frames' sum,
and refuses a bad --size with exit 2.

    check_order_contrast.py XMPVO
"""
import json
import os
import subprocess
import sys
import tempfile

xmpvo = sys.argv[1]
tool = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools",
                    "order_contrast.py")
tmp = tempfile.mkdtemp(prefix="check_order_contrast_")
job = os.path.join(tmp, "job.json")
with open(job, "w") as f:
    json.dump({"mesh": "builtin:cheese,cells=8000",
               "camera": {"keyframes": [{"eye": [60, 50, 30], "target": [17, 17, 16]},
                                        {"eye": [25, 24, 9], "target": [10, 10, 20]}],
                          "frames": 3},
               "render": {"size": [640, 360], "transfer_function": "turbo",
                          "background": [0, 0, 0, 1]}}, f)


def run(*args):
    return subprocess.run([sys.executable, tool, job, "--xmpvo", xmpvo] + list(args),
                          capture_output=True, text=True)


r = run("--size", "64x36", "--json")
if r.returncode != 0:
    sys.exit("order_contrast failed (%d):\n%s%s" % (r.returncode, r.stdout, r.stderr))
out = json.loads(r.stdout)
assert out["frames"] == 3, out
assert out["covered_pixels"] > 0, out
assert all(row["covered_pixels"] <= 64 * 36 for row in out["rows"]), "--size not applied"
assert 0 <= out["share_of_covered"] <= 1, out
assert out["pixels_above"] == sum(row["pixels_above"] for row in out["rows"]), out
r = run("--size", "0x36")
assert r.returncode == 2 and "--size: expected WxH" in r.stderr, (r.returncode, r.stderr)
print("order_contrast: %d of %d covered pixels differ over %d frames; bad --size refused" %
      (out["pixels_above"], out["covered_pixels"], out["frames"]))
