"""The NumPy backend's calls of the generated kernels (the twin of :mod:`.clib` for C): a batch call,
a one-point call and the check of Z~, in the shapes :class:`~.loader.Kernel` uses."""

from __future__ import annotations

import numpy as np

from ..arrays import first_index

__all__ = ["kernel_impl", "kernel_point", "domain_ok"]


def kernel_impl(fn, meta):
    """The batch call of one kernel: (arrays, batch, into) -> (outputs, first failing index or None)."""
    composite = meta["composite"]

    def impl(arrays, batch, into=None):
        result = fn(*arrays.values())
        if composite:
            *outs, status = result
            first = first_index(np.asarray(status) != 0)
        else:
            outs, first = (result if isinstance(result, tuple) else (result,)), None
        shapes = [batch + tuple(o["shape"]) for o in meta["outputs"]]
        if into is None:
            return [np.broadcast_to(r, shape).copy() for r, shape in zip(outs, shapes)], first
        for dest, r, shape in zip(into, outs, shapes):
            dest[...] = np.broadcast_to(r, shape)
        return into, first

    return impl


def kernel_point(fn, meta):
    """One-point calls: (arrays) -> (outputs, status)."""
    composite = meta["composite"]

    def point(arrays):
        result = fn(*arrays)
        if composite:
            *outs, status = result
            return list(outs), int(status)
        return (list(result) if isinstance(result, tuple) else [result]), 0

    return point


def domain_ok(module):
    """The generated module's own check of Z~ on one state."""
    def domain_ok(z, P):
        return bool(module.domain_ok(z))

    return domain_ok
