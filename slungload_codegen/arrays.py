"""Conversion and checking of array arguments: dtype, shape, finiteness."""

from __future__ import annotations

import numbers

import numpy as np

from .errors import DTypeError, NonFiniteError, ShapeError

__all__ = ["as_real_array", "all_finite", "batch_shape", "first_index", "as_numbers"]


def as_real_array(a, name: str, size: int) -> np.ndarray:
    """``a`` as a float64 array of shape (..., size), finite; else a named error.

    Integers and floats of any width are accepted; booleans, complex numbers,
    strings and objects are not.
    """
    if type(a) is np.ndarray and a.dtype == np.float64 and a.ndim and a.shape[-1] == size and all_finite(a):
        return a  # the common case, checked in two reductions
    try:
        arr = np.asarray(a)
    except (ValueError, TypeError) as exc:  # ragged lists
        raise ShapeError(f"{name} is not a rectangular array: {exc}") from None
    if arr.dtype.kind not in "fiu":
        if arr.dtype.kind == "O" and all(
            isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_)) for x in arr.flat
        ):
            try:
                arr = arr.astype(float)
            except OverflowError:
                raise NonFiniteError(f"{name} holds an integer too large for a float64 (largest ~1.8e308); "
                                     "as a float it would be inf") from None
        else:
            raise DTypeError(f"{name} must be real numbers; got dtype {arr.dtype}")
    if arr.ndim == 0 or arr.shape[-1] != size:
        raise ShapeError(f"{name} is expected to have shape (..., {size}); got {arr.shape}")
    arr = np.asarray(arr, dtype=np.float64)
    finite = np.isfinite(arr)
    if not finite.all():
        index = first_index(~finite)
        raise NonFiniteError(f"{name} holds a non-finite value ({arr[index]}) at index {index}")
    return arr


def all_finite(a: np.ndarray) -> bool:
    """True if every entry of a float array is finite (never warns, whatever the entries)."""
    return bool(np.isfinite(a).all())


def batch_shape(named: dict[str, np.ndarray]) -> tuple:
    """Broadcast the batch (all but last) axes of the named arrays; a named error if they don't."""
    if all(a.ndim == 1 for a in named.values()):
        return ()
    try:
        return np.broadcast_shapes(*(a.shape[:-1] for a in named.values()))
    except ValueError:
        parts = ", ".join(f"{n} {a.shape[:-1]}" for n, a in named.items())
        raise ShapeError(f"batch shapes do not broadcast: {parts}") from None


def first_index(mask) -> tuple | None:
    """Index of the first True entry of ``mask`` (``()`` for a 0-d True), or None if there is none."""
    mask = np.asarray(mask)
    if mask.ndim == 0:
        return () if mask else None
    bad = np.argwhere(mask)
    return tuple(int(i) for i in bad[0]) if bad.size else None


def as_numbers(value) -> np.ndarray | None:
    """``value`` as a float64 array when it is real numbers (ints or floats, not booleans, strings,
    complex numbers or objects), else None: the constructors' type check before their range checks."""
    if isinstance(value, (str, bytes, bool, np.bool_)):
        return None
    try:
        a = np.asarray(value)
    except (TypeError, ValueError, OverflowError):
        return None
    if a.dtype.kind not in "iuf":
        return None
    with np.errstate(over="ignore"):
        return a.astype(np.float64)
