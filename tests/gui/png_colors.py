#!/usr/bin/env python3
"""Checks a sumo-gui screenshot: decodes the PNG with the standard library only (zlib) and asserts
that it is not blank and that both vehicle colours of `cavg replay` appear (CAVs red, humans blue).

usage: png_colors.py FILE.png [--min-pixels N]     exit 0 = ok, 1 = check failed (one line why)
       png_colors.py --selftest
"""

import struct
import sys
import zlib

CAV_RGB = (230, 25, 25)
HUMAN_RGB = (40, 110, 255)
TOLERANCE = 10  # sumo-gui draws flat colours; brake lights (255, 51, 0) stay outside


def read_png(path):
    """(width, height, rows) with rows a list of bytes objects, RGB or RGBA 8-bit."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path}: not a PNG file")
    pos, idat, ihdr = 8, [], None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
    if ihdr is None:
        raise ValueError(f"{path}: no IHDR chunk")
    width, height, depth, ctype, _, _, interlace = ihdr
    if depth != 8 or ctype not in (2, 6) or interlace != 0:
        raise ValueError(f"{path}: unsupported PNG (bit depth {depth}, colour type {ctype}, "
                         f"interlace {interlace}); expected 8-bit RGB/RGBA")
    bpp = 3 if ctype == 2 else 4
    raw = zlib.decompress(b"".join(idat))
    stride = width * bpp
    rows, prev = [], bytearray(stride)
    for y in range(height):
        ftype = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        if ftype == 1:
            for i in range(bpp, stride):
                line[i] = (line[i] + line[i - bpp]) & 255
        elif ftype == 2:
            for i in range(stride):
                line[i] = (line[i] + prev[i]) & 255
        elif ftype == 3:
            for i in range(stride):
                left = line[i - bpp] if i >= bpp else 0
                line[i] = (line[i] + ((left + prev[i]) >> 1)) & 255
        elif ftype == 4:
            for i in range(stride):
                a = line[i - bpp] if i >= bpp else 0
                b = prev[i]
                c = prev[i - bpp] if i >= bpp else 0
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pred) & 255
        elif ftype != 0:
            raise ValueError(f"{path}: bad filter type {ftype} in row {y}")
        rows.append(bytes(line))
        prev = line
    return width, height, bpp, rows


def colour_counts(width, height, bpp, rows):
    counts = {}
    for line in rows:
        for x in range(0, width * bpp, bpp):
            px = line[x:x + 3]
            counts[px] = counts.get(px, 0) + 1
    return counts


def near(px, rgb):
    return all(abs(px[i] - rgb[i]) <= TOLERANCE for i in range(3))


def check(path, min_pixels=20):
    width, height, bpp, rows = read_png(path)
    counts = colour_counts(width, height, bpp, rows)
    total = width * height
    top = max(counts.values())
    if len(counts) < 3 or top > 0.995 * total:
        return f"{path}: blank ({len(counts)} colours, the commonest covers {top}/{total} pixels)"
    cav = sum(n for px, n in counts.items() if near(px, CAV_RGB))
    human = sum(n for px, n in counts.items() if near(px, HUMAN_RGB))
    if cav < min_pixels or human < min_pixels:
        return (f"{path}: vehicle colours missing: {cav} CAV-red and {human} human-blue pixels "
                f"(need {min_pixels} each)")
    print(f"{path}: {width}x{height}, {len(counts)} colours, {cav} CAV-red and {human} "
          f"human-blue pixels")
    return None


def write_png(path, width, height, pixel):
    """A minimal RGB PNG (filter 0) for the self-test."""
    raw = b"".join(b"\x00" + b"".join(bytes(pixel(x, y)) for x in range(width))
                   for y in range(height))

    def chunk(kind, body):
        return (struct.pack(">I", len(body)) + kind + body +
                struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2,
                                                                    0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def selftest():
    import tempfile
    import os
    d = tempfile.mkdtemp()
    blank, both, one = (os.path.join(d, n) for n in ("blank.png", "both.png", "one.png"))
    write_png(blank, 40, 30, lambda x, y: (255, 255, 255))
    write_png(both, 40, 30, lambda x, y: CAV_RGB if x < 10 else HUMAN_RGB if x < 20 else
              (128, 128, 128) if y < 15 else (255, 255, 255))
    write_png(one, 40, 30, lambda x, y: CAV_RGB if x < 10 else (128, 128, 128) if y < 15 else
              (255, 255, 255))
    assert check(blank) and "blank" in check(blank)
    assert check(both) is None
    assert check(one) and "missing" in check(one)
    brake = os.path.join(d, "brake.png")  # brake lights are not CAVs
    write_png(brake, 40, 30, lambda x, y: (255, 51, 0) if x < 10 else HUMAN_RGB if x < 20 else
              (255, 255, 255))
    assert check(brake) and "missing" in check(brake)
    print("selftest ok")


def main():
    if sys.argv[1:] == ["--selftest"]:
        selftest()
        return 0
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    min_pixels = int(sys.argv[3]) if len(sys.argv) > 3 and sys.argv[2] == "--min-pixels" else 20
    try:
        err = check(sys.argv[1], min_pixels)
    except (OSError, ValueError, zlib.error) as e:
        err = str(e)
    if err:
        print(err, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
