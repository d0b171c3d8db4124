"""JSON that every strict reader parses: no bare ``NaN`` or ``Infinity`` in anything the project writes.

Python's ``json`` writes a non-finite float as ``NaN``/``Infinity``, which is not JSON: ``JSON.parse``,
``jq`` and most other readers refuse the whole file (issue 33: a ``summary.json`` with a NaN tension).
:func:`dumps` writes such a value as ``null`` and, when the top level is an object, lists each one under
``"non_finite"``: the path of the value (``"min_tension_N[1]"``) and what it was (``"nan"``, ``"inf"``,
``"-inf"``), so a reader can tell a missing value from a non-finite one.
"""

from __future__ import annotations

import json
import math

import numpy as np

__all__ = ["dumps", "finite"]

NON_FINITE_KEY = "non_finite"


def _word(x: float) -> str:
    return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")


def finite(value, path: str = "", found: dict | None = None):
    """``value`` with every non-finite float (and NumPy scalar or array) replaced by None; each replaced
    one's path and kind goes into ``found``."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    elif isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        if found is not None:
            found[path or "$"] = _word(value)
        return None
    if isinstance(value, dict):
        return {k: finite(v, f"{path}.{k}" if path else str(k), found) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite(v, f"{path}[{i}]", found) for i, v in enumerate(value)]
    return value


def dumps(value, **kwargs) -> str:
    """``json.dumps(value, allow_nan=False, **kwargs)`` with the non-finite numbers as null (module docstring)."""
    found: dict = {}
    clean = finite(value, "", found)
    if found and isinstance(clean, dict):
        clean = {**clean, NON_FINITE_KEY: {**clean.get(NON_FINITE_KEY, {}), **found}}
    return json.dumps(clean, allow_nan=False, **kwargs)
