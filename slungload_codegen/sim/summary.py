"""Long single runs in flat memory: ``simulate(..., keep="summary")``.

The fully actuated C stepper runs the run in chunks of :data:`CHUNK` steps, each from the last
sample of the one before, with the trajectory's jets of that chunk only; what is kept of the
samples is folded into a :class:`RunSummary` as they come.  The chunks' samples are the full run's
bit for bit: a chunk's first sample is the state the last chunk ended at, checked and controlled
again by the same code, and its jets are computed at the same times ``j·dt/2``
(:func:`~.setup.half_step_jets` from the chunk's first sample; tested).  So memory
is bounded by one chunk, whatever the number of steps (tested: 2·10⁵ and 8·10⁵ steps peak alike).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..kernels import clib
from ..layout import SIM_OUTCOMES, U, Z
from .setup import half_step_jets
from .status import Status, c_status

__all__ = ["RunSummary", "CHUNK", "simulate_summary"]

CHUNK = 4096  # steps per call of the C stepper (about 1 MB of buffers)


@dataclass(frozen=True)
class RunSummary:
    """One run kept as a summary (``simulate(..., keep="summary")``): memory does not grow with its length.

    ``final_z`` is the last valid sample, at ``final_t``; ``n_valid`` the number of valid samples;
    ``min_tension`` (2) the smallest tension of each cable and ``peak_force`` (2) the largest |u_i|
    over them; ``max_position_error`` the largest |p − p*(t)| [m] over them; ``status`` as for
    :func:`~slungload_codegen.simulate`; ``wall_time`` [s] the steppers' time.
    """

    final_t: float
    final_z: np.ndarray
    n_valid: int
    min_tension: np.ndarray
    peak_force: np.ndarray
    max_position_error: float
    status: Status
    wall_time: float
    controller: object = None

    def __post_init__(self):
        for name in ("final_z", "min_tension", "peak_force"):  # read-only, as every result's arrays
            a = np.array(getattr(self, name), dtype=float)
            a.flags.writeable = False
            object.__setattr__(self, name, a)

    @property
    def ok(self) -> bool:
        return self.status.ok


def simulate_summary(ctrl, spec, kernels, z0, P, n: int, dt: float, method: str, substeps: int) -> RunSummary:
    """The run of ``simulate`` on the fully actuated C stepper, chunk by chunk (see the module docstring)."""
    if spec.c_stepper != "fully_actuated" or kernels.lib is None:
        raise ParameterError("keep='summary' runs the fully actuated C stepper (PaperController on the C "
                             "backend); this controller runs elsewhere: keep='samples'")
    completed = SIM_OUTCOMES["COMPLETED"]
    z = np.ascontiguousarray(z0, dtype=np.float64)
    min_T, peak_u, max_err = np.full(2, np.inf), np.zeros(2), 0.0
    first, wall, n_valid = 0, 0.0, 0
    while True:
        steps = min(CHUNK, n - first)
        jets = half_step_jets(spec, steps, dt, first)
        start = time.perf_counter()
        out = clib.run(kernels.lib, "fully_actuated", z, jets, P, spec.G, steps, dt, method, None, substeps)
        wall += time.perf_counter() - start
        nv = out["n_valid"]
        skip = 1 if first > 0 else 0  # a chunk's first sample is the last one of the chunk before
        if nv > skip:
            zs, us, Ts = out["z"][skip:nv], out["u"][skip:nv], out["T"][skip:nv]
            min_T = np.minimum(min_T, Ts.min(axis=0))
            forces = np.linalg.norm(us.reshape(-1, 2, U.size // 2), axis=-1)
            peak_u = np.maximum(peak_u, forces.max(axis=0))
            target = jets[0::2][skip:nv, 0:3]
            max_err = max(max_err, float(np.linalg.norm(zs[:, 0:3] - target, axis=-1).max()))
        if nv:
            z = np.ascontiguousarray(out["z"][nv - 1])
            n_valid = first + nv
        if out["code"] != completed or first + steps == n:
            status = c_status(out["code"], out["stop"], out["T"], P, dt, Z.size, substeps, offset=first)
            break
        first += steps
    return RunSummary(final_t=(n_valid - 1) * dt if n_valid else 0.0, final_z=z, n_valid=n_valid,
                      min_tension=min_T, peak_force=peak_u, max_position_error=max_err, status=status,
                      wall_time=wall, controller=ctrl)
