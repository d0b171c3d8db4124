"""The colours every output of a run shares: the figures, ``viewer.html`` and the animations.

Each body has one colour everywhere (:data:`COLORS`); a cable is coloured by its tension on the
:data:`TENSION_STOPS` colour map (viridis, from 0 N to the run's largest tension), and drawn dashed
grey (:data:`COLORS` ``"slack"``) where it is slack.
"""

from __future__ import annotations

import numpy as np

__all__ = ["COLORS", "TENSION_STOPS", "tension_rgb", "rgb"]

COLORS = {
    "load": "#000000",
    "vehicle1": "#d62728",
    "vehicle2": "#1f77b4",
    "desired": "#888888",
    "trail": "#2ca02c",
    "thrust": "#ff9900",
    "slack": "#999999",
    "stop": "#9b2226",
    "grid": "#e4e4e4",
}
# viridis at 0, 1/8, ..., 1 (matplotlib's values, rounded to 8 bits)
TENSION_STOPS = ("#440154", "#472d7b", "#3b528b", "#2c728e", "#21918c", "#28ae80", "#5ec962", "#addc30", "#fde725")


def rgb(color: str) -> np.ndarray:
    """``"#rrggbb"`` as an (3,) array of 0..255 integers."""
    return np.array([int(color[i:i + 2], 16) for i in (1, 3, 5)])


_STOPS = np.array([rgb(c) for c in TENSION_STOPS], dtype=float)


def tension_rgb(share) -> np.ndarray:
    """The colour (..., 3) of tensions at ``share`` = T / T_max in [0, 1] (clipped), linear between the
    stops: the same formula as the viewer's."""
    s = np.clip(np.asarray(share, dtype=float), 0.0, 1.0) * (len(TENSION_STOPS) - 1)
    i = np.minimum(np.floor(s).astype(int), len(TENSION_STOPS) - 2)
    f = (s - i)[..., None]
    return np.rint(_STOPS[i] * (1 - f) + _STOPS[i + 1] * f).astype(int)
