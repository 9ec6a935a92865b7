"""The PNG reader of ParallelEnv.render(): Pillow when importable (Debian's python3-pil comes
with python3-matplotlib), else a minimal reader of 8-bit RGB/RGBA PNGs without interlacing (what
sumo-gui writes), standard library and numpy only (slow on the Average and Paeth filters)."""

import struct
import zlib

import numpy as np

try:
    from PIL import Image as _Image
except ImportError:  # pragma: no cover - depends on the machine
    _Image = None


def _unfilter(raw, height, stride, bpp):
    out = np.zeros((height, stride), dtype=np.uint8)
    prev = np.zeros(stride, dtype=np.int32)
    pos = 0
    for y in range(height):
        kind = raw[pos]
        line = np.frombuffer(raw, dtype=np.uint8, count=stride, offset=pos + 1).astype(np.int32)
        pos += stride + 1
        if kind == 0:
            cur = line
        elif kind == 1:  # Sub: a running sum per channel
            cur = np.cumsum(line.reshape(-1, bpp), axis=0).reshape(-1) & 0xFF
        elif kind == 2:
            cur = (line + prev) & 0xFF
        elif kind in (3, 4):  # Sub, Average, Paeth depend on the left neighbour: byte loop
            cur = np.zeros(stride, dtype=np.int32)
            for x in range(stride):
                left = cur[x - bpp] if x >= bpp else 0
                up = prev[x]
                if kind == 3:
                    pred = (left + up) >> 1
                else:
                    ul = prev[x - bpp] if x >= bpp else 0
                    p = left + up - ul
                    pa, pb, pc = abs(p - left), abs(p - up), abs(p - ul)
                    pred = left if pa <= pb and pa <= pc else (up if pb <= pc else ul)
                cur[x] = (line[x] + pred) & 0xFF
        else:
            raise ValueError(f"PNG: unknown filter {kind}")
        out[y] = cur
        prev = cur
    return out


def read_rgb(path):
    """The image of a PNG file as an (H, W, 3) uint8 array; ValueError if it is not a complete
    8-bit RGB/RGBA PNG (e.g. still being written)."""
    with open(path, "rb") as f:
        data = f.read()
    if _Image is not None and data.endswith(b"IEND\xaeB`\x82"):
        with _Image.open(path) as im:
            return np.asarray(im.convert("RGB"))
    return decode(data, path)


def decode(data, path="<bytes>"):
    """The standard-library reader (see the module's docstring)."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path}: not a PNG file")
    pos, idat, header, ended = 8, [], None, False
    while pos + 8 <= len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            ended = True
    if header is None or not ended:
        raise ValueError(f"{path}: incomplete PNG")
    width, height, depth, color, _, _, interlace = header
    if depth != 8 or color not in (2, 6) or interlace != 0:
        raise ValueError(f"{path}: only 8-bit RGB/RGBA PNGs without interlacing are read")
    bpp = 3 if color == 2 else 4
    rows = _unfilter(zlib.decompress(b"".join(idat)), height, width * bpp, bpp)
    return np.ascontiguousarray(rows.reshape(height, width, bpp)[:, :, :3])
