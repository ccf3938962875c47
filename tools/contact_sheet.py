#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Tiles a job's PNG previews into one contact sheet, to look at a whole flythrough at once.

    tools/contact_sheet.py OUT.png FRAME.png... [--columns N] [--gap PIXELS] [--shrink N]

The frames (8-bit RGBA or RGB PNGs of one size, as `output.png` and `render --png` write
them) are laid out row by row on black, alpha dropped; --shrink N first averages each
N x N block of a frame into one pixel (a 640 x 360 job's frames at 160 x 90 with 4). Standard library only (zlib), so
it runs wherever the rest of the tools do. Exit status 2 on an unreadable or mismatched
frame, naming it; the sheet is written whole or not at all.
"""
import argparse
import os
import struct
import sys
import tempfile
import zlib


class PngError(Exception):
    pass


def paeth(a, b, c):
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    return a if pa <= pb and pa <= pc else (b if pb <= pc else c)


def read_png(path):
    """(width, height, rows of RGB bytes) of an 8-bit, non-interlaced RGB(A) PNG."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise PngError("not a PNG file")
    pos, idat, header = 8, [], None
    while pos + 8 <= len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body[:13])
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
    if header is None:
        raise PngError("no IHDR chunk")
    width, height, depth, colour, _, _, interlace = header
    if depth != 8 or colour not in (2, 6) or interlace != 0:
        raise PngError("only 8-bit non-interlaced RGB or RGBA PNGs are supported "
                       "(bit depth %d, colour type %d, interlace %d)" % (depth, colour, interlace))
    bpp = 4 if colour == 6 else 3
    try:
        raw = zlib.decompress(b"".join(idat))
    except zlib.error as e:
        raise PngError("corrupt image data (%s)" % e)
    stride = width * bpp
    if len(raw) != height * (stride + 1):
        raise PngError("image data has %d bytes, expected %d" % (len(raw), height * (stride + 1)))
    rows, prev = [], bytearray(stride)
    for y in range(height):
        start = y * (stride + 1)
        kind, line = raw[start], bytearray(raw[start + 1:start + 1 + stride])
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if kind == 1:
                line[x] = (line[x] + a) & 255
            elif kind == 2:
                line[x] = (line[x] + b) & 255
            elif kind == 3:
                line[x] = (line[x] + ((a + b) >> 1)) & 255
            elif kind == 4:
                line[x] = (line[x] + paeth(a, b, c)) & 255
            elif kind != 0:
                raise PngError("unknown row filter %d in row %d" % (kind, y))
        prev = line
        rows.append(line if bpp == 3 else bytearray(v for i, v in enumerate(line) if i % 4 != 3))
    return width, height, rows


def shrink(width, height, rows, n):
    """The frame with each n x n block averaged (edges that do not fill a block dropped)."""
    out_w, out_h = width // n, height // n
    out = []
    for y in range(out_h):
        line = bytearray(3 * out_w)
        block = rows[y * n:(y + 1) * n]
        for x in range(out_w):
            for c in range(3):
                total = sum(r[3 * (x * n + i) + c] for r in block for i in range(n))
                line[3 * x + c] = (total + n * n // 2) // (n * n)
        out.append(line)
    return out_w, out_h, out


def png_bytes(width, height, rows):
    def chunk(kind, body):
        return (struct.pack(">I", len(body)) + kind + body +
                struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))
    raw = b"".join(b"\x00" + bytes(r) for r in rows)
    return (b"\x89PNG\r\n\x1a\n" +
            chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("frames", nargs="+")
    ap.add_argument("--columns", type=int, default=8)
    ap.add_argument("--gap", type=int, default=2)
    ap.add_argument("--shrink", type=int, default=1)
    a = ap.parse_args()
    if a.columns < 1 or a.gap < 0 or a.shrink < 1:
        sys.exit("contact_sheet: --columns and --shrink must be >= 1 and --gap >= 0")
    if not a.out.endswith(".png"):
        sys.exit("contact_sheet: %s: the sheet must end in .png" % a.out)
    tiles = []
    for path in a.frames:
        try:
            tiles.append(read_png(path))
        except (OSError, PngError) as e:
            print("contact_sheet: %s: %s" % (path, e), file=sys.stderr)
            sys.exit(2)
        if tiles[-1][:2] != tiles[0][:2]:
            print("contact_sheet: %s is %dx%d, the first frame %dx%d: all frames must have one "
                  "size" % ((path,) + tiles[-1][:2] + tiles[0][:2]), file=sys.stderr)
            sys.exit(2)
    if a.shrink > 1:
        if tiles[0][0] < a.shrink or tiles[0][1] < a.shrink:
            sys.exit("contact_sheet: --shrink %d is larger than the %dx%d frames" %
                     ((a.shrink,) + tiles[0][:2]))
        tiles = [shrink(w, h, rows, a.shrink) for w, h, rows in tiles]
    w, h = tiles[0][:2]
    cols = min(a.columns, len(tiles))
    grid_rows = (len(tiles) + cols - 1) // cols
    width, height = cols * w + (cols - 1) * a.gap, grid_rows * h + (grid_rows - 1) * a.gap
    sheet = [bytearray(3 * width) for _ in range(height)]
    for n, (_, _, rows) in enumerate(tiles):
        x0, y0 = (n % cols) * (w + a.gap), (n // cols) * (h + a.gap)
        for y, row in enumerate(rows):
            sheet[y0 + y][3 * x0:3 * (x0 + w)] = row
    # Written beside the target and renamed, so no half-written sheet is left behind.
    folder = os.path.dirname(os.path.abspath(a.out))
    fd, tmp = tempfile.mkstemp(prefix=".contact_sheet_", suffix=".png", dir=folder)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(png_bytes(width, height, sheet))
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp's 0600 would be surprising on a sheet
        os.replace(tmp, a.out)
    except OSError as e:
        os.unlink(tmp)
        sys.exit("contact_sheet: %s: %s" % (a.out, e))
    print("%s: %d frames, %d x %d" % (a.out, len(tiles), width, height))


if __name__ == "__main__":
    main()
