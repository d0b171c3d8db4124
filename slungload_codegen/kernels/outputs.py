"""Caller-supplied outputs of a kernel call (``kernel(*args, out=...)``): the checks of the arrays
the outputs are written into, each failure named."""

from __future__ import annotations

import numpy as np

from ..errors import DTypeError, ParameterError, ShapeError

__all__ = ["out_arrays", "check_into"]


def out_arrays(name: str, outputs: list, out) -> tuple:
    """``out`` as a tuple of one array per output of kernel ``name`` (a TypeError where it is not)."""
    given = (out,) if isinstance(out, np.ndarray) else tuple(out) if isinstance(out, (tuple, list)) else None
    names = [o["name"] for o in outputs]
    if given is None or len(given) != len(names):
        want = "an array" if len(names) == 1 else f"a tuple of {len(names)} arrays"
        raise DTypeError(f"{name}(..., out=...): out must be {want} ({', '.join(names)}); got {out!r:.80}")
    return given


def check_into(name: str, outputs: list, given: tuple, batch: tuple, arrays: dict) -> list:
    """The arrays ``given`` for the outputs of a call with batch shape ``batch`` and inputs ``arrays``:
    float64, of the outputs' shapes, writeable and C-contiguous, overlapping no input and each other."""
    for meta, o in zip(outputs, given):
        want = batch + tuple(meta["shape"])
        if not isinstance(o, np.ndarray):
            raise DTypeError(f"{name}: out {meta['name']} must be a NumPy array; got {type(o).__name__}")
        if o.dtype != np.float64:
            raise DTypeError(f"{name}: out {meta['name']} must have dtype float64; got {o.dtype}")
        if o.shape != want:
            raise ShapeError(f"{name}: out {meta['name']} must have shape {want}; got {o.shape}")
        if not (o.flags.c_contiguous and o.flags.writeable):
            raise ParameterError(f"{name}: out {meta['name']} must be a writeable C-contiguous array")
        for input_name, a in arrays.items():
            if np.may_share_memory(o, a):
                raise ParameterError(f"{name}: out {meta['name']} overlaps the input {input_name}")
    if any(np.may_share_memory(a, b) for i, a in enumerate(given) for b in given[i + 1:]):
        raise ParameterError(f"{name}: the out arrays overlap each other")
    return list(given)
