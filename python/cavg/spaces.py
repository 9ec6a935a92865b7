"""The spaces of the env: gymnasium.spaces.Box when gymnasium is importable, else ``Box`` below,
which has the part of gymnasium's Box interface that wrappers and learners use."""

import numpy as np

try:  # gymnasium is optional: never required, used when present
    from gymnasium.spaces import Box as _GymBox
except ImportError:  # pragma: no cover - depends on the machine
    _GymBox = None

HAVE_GYMNASIUM = _GymBox is not None


def check_seed(seed, what="seed"):
    """``seed`` as a Python int >= 0, or None; ValueError for anything else (NaN, a float with a
    fraction, a bool, a complex, a string, a negative number)."""
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer, float,
                                                                    np.floating)):
        raise ValueError(f"{what}: expected a non-negative integer, got {seed!r} "
                         f"({type(seed).__name__})")
    if isinstance(seed, (float, np.floating)):
        if not np.isfinite(seed) or float(seed) != int(seed):
            raise ValueError(f"{what}: expected a non-negative integer, got {seed!r}")
    value = int(seed)
    if value < 0 or value >= 2**64:
        raise ValueError(f"{what}: expected an integer in [0, 2^64), got {value}")
    return value


class Box:
    """A box of float32 values with gymnasium's Box interface: ``low``, ``high``, ``shape``,
    ``dtype``, ``seed(seed)``, ``np_random`` (a numpy Generator), ``sample()`` from that
    generator, and ``contains(x)``, which checks the shape, the dtype (castable to the space's
    without loss) and the bounds."""

    def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
        self.dtype = np.dtype(dtype)
        if shape is None:
            shape = np.shape(low)
        self.shape = tuple(int(s) for s in shape)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()
        self._np_random = None
        if seed is not None:
            self.seed(seed)

    @property
    def np_random(self):
        """The space's generator (made unseeded on first use, as gymnasium does)."""
        if self._np_random is None:
            self.seed()
        return self._np_random

    def seed(self, seed=None):
        """Seeds the space's generator; returns ``[seed]`` (gymnasium's convention)."""
        seed = check_seed(seed)
        if seed is None:
            seed = int(np.random.SeedSequence().entropy % 2**63)
        self._np_random = np.random.default_rng(seed)
        return [seed]

    def sample(self, mask=None):
        """A uniform sample in [low, high] from the space's generator."""
        if mask is not None:
            raise ValueError("Box.sample: masks are not supported for a Box")
        return self.np_random.uniform(self.low, self.high).astype(self.dtype)

    def contains(self, x):
        if not isinstance(x, np.ndarray):
            try:
                x = np.asarray(x, dtype=self.dtype)
            except (ValueError, TypeError):
                return False
        return bool(np.can_cast(x.dtype, self.dtype) and x.shape == self.shape
                    and np.all(x >= self.low) and np.all(x <= self.high))

    def __contains__(self, x):
        return self.contains(x)

    def is_bounded(self, manner="both"):
        below, above = bool(np.all(np.isfinite(self.low))), bool(np.all(np.isfinite(self.high)))
        return {"both": below and above, "below": below, "above": above}[manner]

    def __eq__(self, other):
        return (isinstance(other, Box) and self.shape == other.shape
                and self.dtype == other.dtype and np.array_equal(self.low, other.low)
                and np.array_equal(self.high, other.high))

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


def make_box(low, high, shape):
    """A float32 box: gymnasium's when importable, else the module's."""
    low = np.broadcast_to(np.asarray(low, dtype=np.float32), shape)
    high = np.broadcast_to(np.asarray(high, dtype=np.float32), shape)
    if _GymBox is not None:
        return _GymBox(low=low.copy(), high=high.copy(), shape=tuple(shape), dtype=np.float32)
    return Box(low, high, shape)
