"""Many runs of the fully actuated C stepper at once, in threads (the stepper releases the GIL)."""

from __future__ import annotations

import time

import numpy as np

from ..arrays import as_real_array
from ..errors import DomainError, ParameterError, ShapeError
from ..kernels import clib
from ..kernels.validate import state_violation_at
from ..layout import U, Z
from ..params import param_array
from .control import describe
from .results import BatchResult, BatchSummary
from .setup import BATCH_MEMORY_LIMIT, check_step, check_workers, half_step_jets, n_steps
from .status import c_status

__all__ = ["simulate_batch"]


def simulate_batch(ctrl, z0s, t_final: float = 10.0, dt: float = 0.01, method: str = "rk4", P=None,
                   workers: int | None = None, keep: str = "samples"):
    """Simulate many initial states (and parameter sets) of the fully actuated loop in the generated C.

    Parameters
    ----------
    ctrl : controller
        One that declares the ``"fully_actuated"`` C stepper (:class:`PaperController`), on the C
        backend; its gains and trajectory serve every run.  Any other controller (the attitude
        loop, a foreign one) raises :class:`ParameterError`: run :func:`simulate` per state.
    z0s : array_like (runs, 18)
        Initial states, each on the manifold and in Z̃ (checked, vectorised).
    P : array_like (runs, 8) or (8,), optional
        Parameters of each run (model and controller alike); ``ctrl``'s by default.
    workers : int, optional
        Threads, a positive integer (default: the number of CPUs).  The C stepper releases the
        GIL, so runs proceed in parallel.
    keep : {"samples", "summary"}
        ``"samples"`` keeps every sample of every run; ``"summary"`` keeps per-run summaries only
        (:class:`BatchSummary`: the final state and time, the smallest tensions, the largest forces,
        the status), so memory grows with the number of runs, not their length (each thread reuses
        one run's buffers).

    Returns
    -------
    BatchResult or BatchSummary
        Per-run statuses; a run that stops does not stop the others.  With ``keep="samples"`` the
        samples of all runs are held in memory (``runs × (n_steps + 1) × 26`` doubles) and a batch
        needing more than :data:`BATCH_MEMORY_LIMIT` bytes is refused up front with the size it needs.
    """
    check_step(dt, t_final, method)
    workers = check_workers(workers)
    if keep not in ("samples", "summary"):
        raise ParameterError(f"keep must be 'samples' or 'summary'; got {keep!r}")
    spec = describe(ctrl)
    if spec.c_stepper != "fully_actuated":
        what = ("the attitude loop of AttitudeController is not batched" if spec.c_stepper == "attitude" else
                f"{type(ctrl).__name__} declares c_stepper = {spec.c_stepper!r}")
        raise ParameterError(f"simulate_batch runs the fully actuated C stepper only (PaperController); {what}: "
                             "call slc.simulate for each state")
    k = spec.kernels
    if k.lib is None:
        raise ParameterError("simulate_batch needs a controller on the C backend (load_kernels('c'))")
    z0s = as_real_array(z0s, "z0s", Z.size)
    if z0s.ndim != 2:
        raise ShapeError(f"z0s is expected to have shape (runs, 18); got {z0s.shape}")
    runs = z0s.shape[0]
    Ps = param_array(spec.P if P is None else P, "P")
    Ps = np.ascontiguousarray(np.broadcast_to(Ps, (runs, 8)) if Ps.ndim == 1 else Ps)
    if Ps.shape != (runs, 8):
        raise ShapeError(f"P is expected to have shape ({runs}, 8) or (8,); got {Ps.shape}")
    n = n_steps(t_final, dt)
    need = runs * (n + 1) * (Z.size + 6 + 2) * 8 if keep == "samples" else runs * (Z.size + 8 + 8 + 8) * 8
    if need > BATCH_MEMORY_LIMIT:
        raise ParameterError(f"simulate_batch would hold {need / 2**30:.3g} GiB of samples ({runs} runs of "
                             f"{n + 1} samples), more than BATCH_MEMORY_LIMIT = "
                             f"{BATCH_MEMORY_LIMIT / 2**30:g} GiB: split the batch or shorten the horizon")
    with np.errstate(all="ignore"):  # one vectorised check of every initial state
        found = state_violation_at(z0s, Ps)
    if found is not None:
        (r,), kind, detail = found
        raise DomainError(f"initial state of run {r}: {kind}: {detail}")

    start = time.perf_counter()
    jets = half_step_jets(spec, n, dt)
    if keep == "summary":
        return _batch_summary(k.lib, spec, np.ascontiguousarray(z0s), jets, Ps, n, dt, method, workers, start)
    z = np.full((runs, n + 1, Z.size), np.nan)
    u = np.full((runs, n + 1, 6), np.nan)
    T = np.full((runs, n + 1, 2), np.nan)
    z0s = np.ascontiguousarray(z0s)
    n_valid = np.zeros(runs, dtype=np.int64)
    statuses = [None] * runs

    def work(rows):
        for r in rows:
            nv, code, stop = clib.run_into(k.lib, z0s[r], jets, Ps[r], spec.G, n, dt, method, z[r], u[r], T[r])
            n_valid[r] = nv
            statuses[r] = c_status(code, stop, T[r], Ps[r], dt, Z.size)
            z[r, nv:] = np.nan
            u[r, nv:] = np.nan
            T[r, nv:] = np.nan

    _over_rows(runs, workers, work)
    return BatchResult(np.arange(n + 1) * dt, z, u, T, n_valid, statuses, method, float(dt), Ps,
                       time.perf_counter() - start)


def _over_rows(runs: int, workers: int, work) -> None:
    """``work(rows)`` on ``workers`` threads, each a stride of the runs (the C stepper releases the GIL)."""
    from concurrent.futures import ThreadPoolExecutor

    chunks = [range(i, runs, workers) for i in range(min(workers, runs))]
    with ThreadPoolExecutor(max_workers=max(1, len(chunks))) as pool:
        list(pool.map(work, chunks))


def _batch_summary(lib, spec, z0s, jets, Ps, n, dt, method, workers, start) -> BatchSummary:
    """simulate_batch(keep="summary"): each thread reuses one run's buffers and keeps summaries."""
    runs = len(z0s)
    final_z = np.full((runs, Z.size), np.nan)
    min_T, peak_u = np.full((runs, 2), np.nan), np.full((runs, 2), np.nan)
    n_valid = np.zeros(runs, dtype=np.int64)
    statuses = [None] * runs

    def work(rows):
        z, u, T = np.empty((n + 1, Z.size)), np.empty((n + 1, U.size)), np.empty((n + 1, 2))
        for r in rows:
            nv, code, stop = clib.run_into(lib, z0s[r], jets, Ps[r], spec.G, n, dt, method, z, u, T)
            statuses[r] = c_status(code, stop, T, Ps[r], dt, Z.size)
            n_valid[r] = nv
            if nv:
                final_z[r] = z[nv - 1]
                min_T[r] = T[:nv].min(axis=0)
                peak_u[r] = np.linalg.norm(u[:nv].reshape(nv, 2, 3), axis=2).max(axis=0)

    _over_rows(runs, workers, work)
    final_t = np.maximum(n_valid - 1, 0) * float(dt)
    return BatchSummary(final_t, final_z, n_valid, min_T, peak_u, statuses, method, float(dt), Ps,
                        time.perf_counter() - start)
