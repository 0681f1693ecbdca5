"""The one float-to-integer conversion for the integer routing codes (OR-Tools, PyVRP).

Costs (flight times, energies) are rounded up and limits (deadlines, batteries) down,
so a plan that keeps the integer limits keeps the real ones too.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

TIME_SCALE = 1000.0
"""Integer units per second."""

ENERGY_SCALE = 10.0
"""Integer units per joule."""

BIG = 2**52
"""What an infinite value becomes (and the most any value becomes)."""


def scaled(value: ArrayLike, scale: float, up: bool) -> NDArray[np.int64]:
    """``value * scale`` as integers: ceil for costs (``up``), floor for limits."""
    x = np.asarray(value, dtype=float) * scale
    x = np.where(np.isfinite(x), x, BIG)
    out = np.ceil(x - 1e-9) if up else np.floor(x + 1e-9)
    return np.minimum(out, BIG).astype(np.int64)
