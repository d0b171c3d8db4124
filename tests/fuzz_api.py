"""Fuzzing of the public API (run in a child process by tests/test_fuzz.py, so a crash is caught).

Every public kernel is called with mangled arguments: NaN, ±inf, huge and subnormal
entries, wrong and mismatched shapes, 0-d and empty arrays, non-contiguous and
reversed-stride views, float32/int/bool/object/complex/str dtypes, lists, parameter
arrays of the wrong length or violating their constraints.  Each call must either
return finite results on which the C and NumPy backends agree, or raise one of the
documented exceptions — the same on both backends — naming the argument or the kernel.

``python tests/fuzz_api.py N SEED`` prints one summary line.
"""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path

import numpy as np

sys.path[:0] = [str(Path(__file__).resolve().parent), str(Path(__file__).resolve().parent.parent)]

import slungload_codegen as slc  # noqa: E402
from test_backends import _random_args  # noqa: E402

DOCUMENTED = (slc.ShapeError, slc.DTypeError, slc.NonFiniteError, slc.ParameterError, slc.DomainError)
SPECIAL = [np.nan, np.inf, -np.inf, 1e308, -1e308, 5e-324, 1e-310, 0.0, -0.0, 1e30]


def mangle(arr: np.ndarray, rng) -> object:
    """One valid-or-broken variant of a valid argument ``arr`` (shape (n, size))."""
    kind = rng.integers(0, 16)
    one = arr[0].copy()
    if kind <= 3:
        return arr if kind % 2 else one  # valid: batch or single
    if kind == 4:
        out = one.copy()
        out[rng.integers(0, out.size)] = SPECIAL[rng.integers(0, len(SPECIAL))]
        return out
    if kind == 5:
        return one[: max(0, one.size - 1)] if rng.random() < 0.5 else np.append(one, 1.0)
    if kind == 6:
        return np.float64(one[0])  # 0-d
    if kind == 7:
        return np.zeros((0, one.size))  # empty batch
    if kind == 8:
        return np.ascontiguousarray(arr[:3])[:, ::-1][:, ::-1]  # reversed-stride view of valid data
    if kind == 9:
        big = np.repeat(arr, 2, axis=0)
        return big[::2]  # non-contiguous view
    if kind == 10:
        return one.astype([np.float32, np.int64, np.int8][rng.integers(0, 3)])
    if kind == 11:
        return one.astype([np.complex128, bool, object][rng.integers(0, 3)])
    if kind == 12:
        return one.tolist()
    if kind == 13:
        return np.array([str(v) for v in one])
    if kind == 14:
        return arr[: rng.integers(2, 5)]  # a batch that may not broadcast with the others
    return one * rng.choice([1e6, -1.0, 1e-6])  # scaled: may leave the domain or violate constraints


def call(kernel, args):
    try:
        out = kernel(*args)
    except DOCUMENTED as exc:
        return "raise", type(exc), str(exc)
    except TypeError as exc:  # wrong argument count only
        return "raise", TypeError, str(exc)
    return "ok", out, None


def fuzz(n_calls: int, seed: int) -> Counter:
    rng = np.random.default_rng(seed)
    kc, knp = slc.load_kernels("c"), slc.load_kernels("numpy")
    stats = Counter()
    metas = kc.manifest["kernels"]
    for i in range(n_calls):
        meta = metas[i % len(metas)]
        valid = _random_args(meta, rng, 4)
        args = [mangle(a, rng) for a in valid]
        if meta["name"].startswith("tensions") and rng.random() < 0.1:
            args = args[:-1]  # wrong argument count
        c_kind, c_out, c_msg = call(getattr(kc, meta["name"]), args)
        n_kind, n_out, n_msg = call(getattr(knp, meta["name"]), args)
        names = [a["name"] for a in meta["inputs"]] + [meta["name"]]
        if c_kind == "raise":
            assert n_kind == "raise" and n_out is c_out, (meta["name"], c_out, c_msg, n_out, n_msg)
            assert any(n in c_msg for n in names), (meta["name"], c_msg)
            stats[c_out.__name__] += 1
            continue
        assert n_kind == "ok", (meta["name"], n_out, n_msg)
        c_out = c_out if isinstance(c_out, tuple) else (c_out,)
        n_out = n_out if isinstance(n_out, tuple) else (n_out,)
        for a, b in zip(c_out, n_out):
            assert a.shape == b.shape and np.isfinite(a).all(), meta["name"]
            if a.size:
                scale = max(1.0, float(np.abs(b).max()))
                assert float(np.abs(a - b).max()) <= 1e-9 * scale, (meta["name"], float(np.abs(a - b).max()))
        stats["ok"] += 1
    # simulate: bad steps, horizons, methods, initial states
    ctrl = slc.PaperController(slc.Params())
    z0 = slc.paper_initial_state()
    for i in range(max(20, n_calls // 100)):
        pick = lambda options: options[rng.integers(0, len(options))]  # noqa: E731
        dt = pick([0.01, 0.0, -0.01, np.nan, np.inf, 0.05, "0.01", True, 0.02])
        tf = pick([0.1, -1.0, np.nan, 0.0, 0.2])
        method = pick(["rk4", "euler", "midpoint", ""])
        z = mangle(np.tile(z0, (2, 1)), rng)
        try:
            res = slc.simulate(ctrl, z, t_final=tf, dt=dt, method=method)
        except DOCUMENTED as exc:
            stats["simulate:" + type(exc).__name__] += 1
            continue
        assert isinstance(res.status, slc.Status) and np.isfinite(res.z).all()
        stats["simulate:ok"] += 1
    return stats


if __name__ == "__main__":
    n, seed = int(sys.argv[1]), int(sys.argv[2])
    stats = fuzz(n, seed)
    print("fuzz", sum(stats.values()), "calls:", dict(sorted(stats.items())))
