"""render(): with render_mode="rgb_array" and a display (ctest runs this file under xvfb-run) the
env runs in sumo-gui and render() returns the view after the latest step as (H, W, 3) uint8,
CAVs red and humans blue; without a display it warns once and returns None."""

import os
import subprocess
import sys
import unittest

import numpy as np

import cavg
from support import RING_V2

SHORT = ["env.warmup_steps=50", "env.horizon=10"]


def colour_pixels(frame, rgb, tol=12):
    return int(np.all(np.abs(frame.astype(int) - rgb) <= tol, axis=2).sum())


class Render(unittest.TestCase):
    def test_rgb_array_in_sumo_gui(self):
        self.assertTrue(os.environ.get("DISPLAY"), "run under xvfb-run (ctest does)")
        env = cavg.ParallelEnv(RING_V2, SHORT, render_mode="rgb_array")
        self.assertTrue(env.env.gui)
        env.reset(seed=1)
        self.assertIsNone(env.render())  # no step yet: sumo-gui draws a view while it steps
        frames = []
        while env.agents:
            env.step({a: np.array([1.0], np.float32) for a in env.agents})
            frame = env.render()
            self.assertEqual(frame.dtype, np.uint8)
            self.assertEqual(frame.ndim, 3)
            self.assertEqual(frame.shape[2], 3)
            self.assertIs(env.render(), frame)  # the same frame until the next step
            frames.append(frame)
        self.assertEqual(len(frames), 10)
        self.assertGreater(colour_pixels(frames[-1], (230, 25, 25)), 50)  # the CAVs
        self.assertGreater(colour_pixels(frames[-1], (40, 110, 255)), 10)  # the humans
        self.assertFalse(np.array_equal(frames[0], frames[-1]))  # the vehicles moved
        env.close()

    def test_without_a_display(self):
        code = ("import warnings, cavg; warnings.simplefilter('always'); "
                "e = cavg.ParallelEnv(%r, %r, render_mode='rgb_array'); e.reset(seed=1); "
                "print('frame', e.render(), e.env.gui)" % (RING_V2, SHORT))
        env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                           timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("frame None False", r.stdout)
        self.assertIn("render() will return None: no X display (DISPLAY is unset)", r.stderr)

    def test_png_reader_without_pillow(self):
        # The standard-library reader decodes every PNG row filter.
        from cavg import _png
        rng = np.random.default_rng(0)
        img = rng.integers(0, 256, size=(7, 5, 3), dtype=np.uint8)
        data = _png_bytes(img)
        np.testing.assert_array_equal(_png.decode(data), img)


def _png_bytes(img):
    """A PNG of `img` whose rows use filters 0..4 in turn (encoded here, by the spec)."""
    import struct
    import zlib
    h, w, _ = img.shape
    raw = bytearray()
    prev = np.zeros(w * 3, np.int32)
    for y in range(h):
        cur = img[y].reshape(-1).astype(np.int32)
        kind = y % 5
        out = np.zeros_like(cur)
        for x in range(w * 3):
            left = cur[x - 3] if x >= 3 else 0
            up, ul = prev[x], (prev[x - 3] if x >= 3 else 0)
            if kind == 0:
                pred = 0
            elif kind == 1:
                pred = left
            elif kind == 2:
                pred = up
            elif kind == 3:
                pred = (left + up) >> 1
            else:
                p = left + up - ul
                pa, pb, pc = abs(p - left), abs(p - up), abs(p - ul)
                pred = left if pa <= pb and pa <= pc else (up if pb <= pc else ul)
            out[x] = (cur[x] - pred) & 0xFF
        raw.append(kind)
        raw += bytes(out.astype(np.uint8))
        prev = cur

    def chunk(kind, body):
        return (struct.pack(">I", len(body)) + kind + body
                + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(bytes(raw))) + chunk(b"IEND", b""))


if __name__ == "__main__":
    unittest.main()
