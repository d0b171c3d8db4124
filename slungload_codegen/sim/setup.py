"""What a run is before it runs, checked: its horizon and step, its sampling, the model's parameters,
the initial state and the trajectory's jets.  :func:`~.simulate.simulate`, :func:`~.batch.simulate_batch`
and the sweeps' schema (:mod:`slungload_codegen.studies.spec`) refuse a bad run here, up front."""

from __future__ import annotations

import math
import os

import numpy as np

from ..arrays import as_real_array
from ..errors import CompilerError, DomainError, NonFiniteError, ParameterError, ShapeError
from ..kernels.loader import load_kernels
from ..kernels.validate import check_state
from ..layout import ATTITUDE_JETS_WIDTH, ZBAR, U, V, X, Z
from ..params import Params, param_array

__all__ = ["METHODS", "SIM_MEMORY_LIMIT", "BATCH_MEMORY_LIMIT", "PLANT_STEP", "check_step", "n_steps",
           "sampling", "half_step_jets", "model_params", "kernels_for", "initial_state", "check_initial_state",
           "noise_refused", "check_workers"]

METHODS = ("rk4", "euler")

# The most memory one run's samples may take before simulate refuses it up front (bytes).
SIM_MEMORY_LIMIT = 4 * 2**30
# bytes per sample of a run: z, u, T, x (and zbar, v, u_cl, r*, gamma for attitude runs), plus two jet rows
_BYTES_PER_SAMPLE = (ZBAR.size + V.size + 2 * U.size + 2 + 2 + X.size + 2 * ATTITUDE_JETS_WIDTH) * 8
# The most memory simulate_batch allocates for its samples before it refuses (bytes); see simulate_batch.
BATCH_MEMORY_LIMIT = 4 * 2**30


def check_step(dt, t_final, method):
    for name, value in (("dt", dt), ("t_final", t_final)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise ParameterError(f"{name} must be a real number; got {value!r}")
        if not math.isfinite(value):
            raise ParameterError(f"{name} must be finite; got {value!r}")
    if dt <= 0:
        raise ParameterError(f"dt must be positive; got {dt!r}")
    if t_final < 0:
        raise ParameterError(f"t_final must be >= 0; got {t_final!r}")
    if method not in METHODS:
        raise ParameterError(f"method must be one of {METHODS}; got {method!r}")


def n_steps(t_final: float, dt: float, limit: bool = True) -> int:
    """The number of steps of dt in ``t_final``: the samples ``k·dt`` that do not pass ``t_final``
    (``t_final/dt`` rounded down, up to a relative 1e-9 of rounding, so 10 s of 0.01 s is 1000
    steps and a period longer than ``t_final`` is none).  Refused up front when the run would not
    fit in :data:`SIM_MEMORY_LIMIT`."""
    with np.errstate(all="ignore"):
        n = t_final / dt
    if not math.isfinite(n) or (limit and (n + 1) * _BYTES_PER_SAMPLE > SIM_MEMORY_LIMIT):
        need = "an unbounded amount" if not math.isfinite(n) else f"{(n + 1) * _BYTES_PER_SAMPLE / 2**30:.3g} GiB"
        raise ParameterError(f"t_final = {t_final!r} s with dt = {dt!r} s is {n:.4g} steps; their samples would "
                             f"need {need} of memory, more than SIM_MEMORY_LIMIT = {SIM_MEMORY_LIMIT / 2**30:g} GiB: "
                             "use a larger dt or a shorter horizon, or keep='summary' (memory flat in the steps)")
    return int(math.floor(n * (1 + 1e-9)))


def half_step_jets(spec, n: int, dt: float, first: int = 0) -> np.ndarray:
    """The controller's trajectory jets at t = j·dt/2, j = 2 first … 2 (first + n) (what the steppers
    read: the whole run, or from sample ``first`` on, a chunk of a longer run).

    Raises :class:`NonFiniteError` naming the first time where the trajectory is not finite: the
    jets are known before the steps, so a reference that turns NaN is refused up front."""
    t = np.arange(2 * first, 2 * (first + n) + 1) * (0.5 * dt)
    jets = np.ascontiguousarray(spec.jets(t), dtype=np.float64)
    bad = ~np.isfinite(jets).all(axis=-1)
    if bad.any():
        j = int(np.argmax(bad))
        raise NonFiniteError(f"the trajectory is not finite at t = {t[j]:g} s (its jets hold "
                             f"{jets[j][~np.isfinite(jets[j])][0]}): "
                             + ("nothing was simulated" if first == 0 else "the run stopped before it"))
    return jets


def kernels_for(spec):
    """The kernels the loop integrates the model with: the controller's, else C (NumPy without a compiler)."""
    if spec.kernels is not None:
        return spec.kernels
    try:
        return load_kernels("c")
    except CompilerError:
        return load_kernels("numpy")


def model_params(spec, P):
    """The controller's model: ``P`` if given, else the parameters it declares, else the paper's."""
    if P is None:
        P = spec.P
    P = param_array(P if P is not None else Params())
    if P.shape != (8,):
        raise ShapeError(f"simulate needs one parameter set P of shape (8,); got {P.shape}")
    return np.ascontiguousarray(P)


# sampled-data control: the plant's integration step is at most this (s) unless ``substeps`` says otherwise
PLANT_STEP = 1e-3


def sampling(dt, control_rate, substeps, max_step: float = PLANT_STEP):
    """``(sample period, substeps)``: continuous feedback (``control_rate`` None: ``dt``, 0 substeps)
    or sampled-data control at ``control_rate`` Hz with ``substeps`` plant steps per sample
    (default: the fewest that keep the plant step <= ``max_step``)."""
    if control_rate is None:
        if substeps is not None:
            raise ParameterError("substeps is the plant's steps per control period: give control_rate too")
        return (0.01 if dt is None else dt), 0
    if dt is not None:
        raise ParameterError(f"give dt (continuous feedback) or control_rate (samples at k/control_rate), not both; "
                             f"got dt = {dt!r}, control_rate = {control_rate!r}")
    if isinstance(control_rate, bool) or not isinstance(control_rate, (int, float, np.integer, np.floating)) \
            or not math.isfinite(control_rate) or control_rate <= 0:
        raise ParameterError(f"control_rate must be a positive number of Hz; got {control_rate!r}")
    period = 1.0 / float(control_rate)
    if substeps is None:
        substeps = max(1, math.ceil(period / max_step - 1e-9))
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or not 1 <= substeps <= 10**6:
        raise ParameterError(f"substeps must be an integer in 1..1e6; got {substeps!r}")
    return period, int(substeps)


def noise_refused(plant: str) -> ParameterError:
    """The error for measurement noise given to a controller that refuses states off the manifold."""
    return ParameterError(f"{plant}(noise_std=...) gives the controller measured states off the constraint manifold, "
                          "and this controller refuses those (off_manifold='refuse'): build it with "
                          "off_manifold='project' (PaperController(..., off_manifold='project'), "
                          "slc.controller(fn, off_manifold='project')) to let it act on each measurement's "
                          "projection onto the manifold")


def initial_state(z0, spec, P: np.ndarray) -> np.ndarray:
    """``z0`` as one float state of the controller's width, on the manifold and in Z̃ of the true
    parameters ``P`` (and with unit r_i for the attitude loop); a named error otherwise."""
    name = "z0" if spec.state_width == Z.size else "zbar0"
    z0 = as_real_array(z0, name, spec.state_width)
    if z0.shape != (spec.state_width,):
        raise ShapeError(f"{name} must be one state of shape ({spec.state_width},); got {z0.shape}"
                         + (" (simulate_batch runs many)" if spec.output == "force" else ""))
    check_initial_state(z0, P)
    return z0


def check_initial_state(z0: np.ndarray, P: np.ndarray) -> None:
    try:
        check_state(z0[: Z.size], P)
    except DomainError as exc:
        raise DomainError(f"initial state: {exc}") from None
    if z0.shape[-1] == ZBAR.size:
        for i, block in ((1, ZBAR.r1), (2, ZBAR.r2)):
            norm = float(np.linalg.norm(z0[block]))
            if abs(norm - 1) > 1e-9:
                raise DomainError(f"initial state: |r{i}| = {norm:.6g}, expected 1 (a unit thrust direction)")


def check_workers(workers) -> int:
    if workers is None:
        return os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise ParameterError(f"workers must be a positive integer (or None: one per CPU); got {workers!r}")
    return int(workers)


