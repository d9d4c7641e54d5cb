"""The road's profile (pure numpy): what the ground contact of the model and the manoeuvres'
numbers of the post-processor both read (docs/model.md section 17)."""

from __future__ import annotations

import numpy as np


def bump_profile(x: np.ndarray, height: float, length: float, start: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """A half-cosine bump across the road: its height (m) and slope dh/dx at x (any shape, m).

    h(x) = height (1 - cos(2 pi (x - start) / length)) / 2 for start <= x <= start + length,
    0 elsewhere (C1: zero height and slope at both ends, ``height`` at the middle)."""
    s = (np.asarray(x, float) - start) / length
    on = (s >= 0.0) & (s <= 1.0)
    k = 2 * np.pi
    h = np.where(on, 0.5 * height * (1.0 - np.cos(k * s)), 0.0)
    slope = np.where(on, 0.5 * height * k / length * np.sin(k * s), 0.0)
    return h, slope
