"""The layout of every array and the shared constants, as the generated code has them.

Read from the manifest that ``make derive`` writes (its ``layout`` and ``constants``, from
``derive/layout.py``), so the runtime never writes an offset, a status code or a tolerance of its
own.  Blocks of one entry are indices, longer blocks slices::

    >>> from slungload_codegen.layout import Z, P, GAINS, X
    >>> Z.p1, P.l1, GAINS.k_r, X.theta
    (slice(3, 6, None), 3, 14, 12)
"""

from __future__ import annotations

from .artifacts import manifest

__all__ = ["Layout", "Z", "ZBAR", "U", "NU", "X", "P", "GAINS", "JETS", "V", "F", "DHAT", "OBS", "OBSERVER", "JETS_WIDTH",
           "ATTITUDE_JETS_WIDTH", "STATUS", "SIM_OUTCOMES", "METHODS", "TOLERANCES", "CABLE_EVENTS", "HYBRID"]


class Layout:
    """The named blocks of one array: ``layout.NAME`` is an index (one entry) or a slice."""

    def __init__(self, array: str, size: int, blocks):
        self.array = array
        self.size = size
        self.names = tuple(name for name, _, _ in blocks)
        for name, start, n in blocks:
            setattr(self, name, start if n == 1 else slice(start, start + n))

    def __repr__(self):
        return f"<layout of {self.array} ({self.size}): {', '.join(self.names)}>"


def _layouts():
    table = manifest()["layout"]
    return {name: Layout(name, t["size"], t["blocks"]) for name, t in table.items()}, table["jets"]["widths"]


_L, _widths = _layouts()
Z, ZBAR, U, NU, X, P, GAINS, JETS, V, F = (_L[n] for n in ("z", "zbar", "u", "nu", "x", "P", "gains", "jets", "v", "f"))
DHAT, OBS, OBSERVER = (_L[n] for n in ("dhat", "obs", "observer"))  # disturbance rejection (docs/math.md §12)
JETS_WIDTH = _widths["fully_actuated"]  # (p*, ..., p*^(4))
ATTITUDE_JETS_WIDTH = _widths["attitude"]  # (p*, ..., p*^(5))

_constants = manifest()["constants"]
STATUS = {name: c["value"] for name, c in _constants["status"].items()}  # kernels, check_state
SIM_OUTCOMES = {name: c["value"] for name, c in _constants["sim_outcomes"].items()}  # the C steppers
METHODS = {name.lower(): c["value"] for name, c in _constants["methods"].items()}  # "euler", "rk4"
TOLERANCES = {name: c["value"] for name, c in _constants["tolerances"].items()}
CABLE_EVENTS = {name: c["value"] for name, c in _constants["cable_events"].items()}  # hybrid cables' event kinds
HYBRID = {name: c["value"] for name, c in _constants["hybrid"].items()}  # their location and re-tightening rule
