#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""tools/contact_sheet.py on previews xmpvo wrote: the sheet has the tiled size, each tile
holds its frame's pixels (alpha dropped), and frames of different sizes are refused with
exit 2 and no sheet.

    check_contact_sheet.py XMPVO
"""
import os
import subprocess
import sys
import tempfile

xmpvo = sys.argv[1]
tools = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools")
sys.path.insert(0, tools)
import contact_sheet  # noqa: E402

tmp = tempfile.mkdtemp(prefix="check_contact_sheet_")


def render(name, size, eye):
    out = os.path.join(tmp, name)
    r = subprocess.run([xmpvo, "render", "builtin:cheese,cells=8000", "--eye", eye, "--target",
                        "10,10,10", "--size", size, "--tf", "turbo", "--out", out + ".exr",
                        "--png", out + ".png"], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("render failed (%d):\n%s%s" % (r.returncode, r.stdout, r.stderr))
    return out + ".png"


frames = [render("a", "24x16", "40,30,20"), render("b", "24x16", "-20,30,40"),
          render("c", "24x16", "30,-20,-10")]
sheet = os.path.join(tmp, "sheet.png")
tool = os.path.join(tools, "contact_sheet.py")
r = subprocess.run([sys.executable, tool, sheet] + frames + ["--columns", "2", "--gap", "1"],
                   capture_output=True, text=True)
assert r.returncode == 0, (r.returncode, r.stderr)
w, h, rows = contact_sheet.read_png(sheet)
assert (w, h) == (2 * 24 + 1, 2 * 16 + 1), (w, h)
for n, path in enumerate(frames):
    _, _, tile = contact_sheet.read_png(path)
    x0, y0 = (n % 2) * 25, (n // 2) * 17
    for y in range(16):
        assert rows[y0 + y][3 * x0:3 * (x0 + 24)] == tile[y], "tile %d row %d" % (n, y)
assert any(any(r) for r in rows[:16]), "the first frame is all black: nothing was rendered"
assert not any(rows[16]), "the gap row must be black"
assert not any(any(r[3 * 25:]) for r in rows[17:]), "the empty fourth slot must be black"

# --shrink 2 averages 2 x 2 blocks: each tile pixel is the rounded mean of its block.
small = os.path.join(tmp, "small.png")
r = subprocess.run([sys.executable, tool, small, frames[0], "--shrink", "2"],
                   capture_output=True, text=True)
assert r.returncode == 0, (r.returncode, r.stderr)
sw, sh, srows = contact_sheet.read_png(small)
assert (sw, sh) == (12, 8), (sw, sh)
_, _, tile = contact_sheet.read_png(frames[0])
for y in range(8):
    for x in range(12):
        for c in range(3):
            block = [tile[2 * y + j][3 * (2 * x + i) + c] for j in (0, 1) for i in (0, 1)]
            assert srows[y][3 * x + c] == (sum(block) + 2) // 4, (x, y, c)

bad = os.path.join(tmp, "bad.png")
r = subprocess.run([sys.executable, tool, bad, frames[0], render("d", "20x16", "40,30,20")],
                   capture_output=True, text=True)
assert r.returncode == 2 and "all frames must have one size" in r.stderr, (r.returncode, r.stderr)
assert not os.path.exists(bad), "a refused sheet must not be written"
print("contact_sheet: 3 frames tiled into %dx%d, pixels match; mismatched sizes refused" % (w, h))
