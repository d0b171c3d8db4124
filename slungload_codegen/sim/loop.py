"""The one Python closed loop: sample, measure, control, hold, advance, over any plant.

A plant (:class:`PlantEngine`) is what the loop drives: our model ż = Z(z, u) (nominal or
perturbed, :mod:`.model_plant`), the attitude loop's augmented model, or the MuJoCo engine
(:mod:`.mujoco_engine`).  :func:`run` is the same sample-and-hold loop for all of them:

1. ``plant.check(k)``: is the plant's true state at sample k one it can go on from?
2. ``plant.measure(k)``: the state the controller sees (its sensor, the controller's off-manifold
   policy, the projection onto the controller's manifold);
3. the controller's record at ``t_k`` (its output first), a DomainError where it is undefined;
4. ``plant.hold(k, record)``: the input it holds (thrust limits) and the tensions at the sample;
5. ``plant.sample()``: a copy of what is kept of the sample;
6. ``plant.advance(k, stage)``: to the next sample, under the held record (sampled-data
   control) or, for continuous feedback, with ``stage(c, z)`` giving the controller's record at
   RK4 stage offset c·dt (the controller evaluated at every stage).

``plant.result(samples, wall, control_rate)`` then builds the run's result from what was kept.

Each step returns None or the :class:`~.status.Status` that ends the run, built by
:func:`~.status.stop_status`.  The C stepper (``runtime/c/stepper.c``) is the same loop for our
model, compiled; the two agree to rounding (tested to 1e-12).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np

from ..errors import DomainError
from .status import Status, completed

__all__ = ["PlantEngine", "Samples", "run"]


class PlantEngine(Protocol):
    """What :func:`run` needs from a plant for one run (see the module docstring)."""

    def check(self, k: int) -> Status | None: ...

    def measure(self, k: int) -> tuple[np.ndarray | None, Status | None]: ...

    def refused(self, k: int, z_view: np.ndarray, exc: DomainError) -> Status: ...

    def hold(self, k: int, record: tuple) -> Status | None: ...

    def sample(self) -> tuple: ...

    def advance(self, k: int, stage: Callable | None) -> Status | None: ...

    def sense(self, z: np.ndarray, k: int) -> np.ndarray: ...

    def result(self, samples: "Samples", wall: float, control_rate: float | None): ...


@dataclass(frozen=True)
class Samples:
    """What :func:`run` kept: one tuple per valid sample (``plant.sample()``'s), and the stop."""

    rows: tuple
    status: Status

    def column(self, i: int, width: int) -> np.ndarray:
        """Field ``i`` of every sample as an (n, width) array."""
        return np.array([row[i] for row in self.rows], dtype=float).reshape(len(self.rows), width)


def run(plant: PlantEngine, law: Callable, n_steps: int, dt: float, continuous: bool) -> Samples:
    """Samples k = 0..n_steps of ``law`` (``law(t, z, row) -> record``, row 2k at the sample and
    2k + 2c at RK4 stage offset c) on ``plant``, one sample period ``dt`` apart."""
    rows = []
    status = completed(n_steps, dt)
    for k in range(n_steps + 1):
        t = k * dt
        stop = plant.check(k)
        if stop is None:
            z_view, stop = plant.measure(k)
        if stop is None:
            try:
                record = law(t, z_view, 2 * k)
            except DomainError as exc:
                stop = plant.refused(k, z_view, exc)
            else:
                stop = plant.hold(k, record)
        if stop is not None:
            status = stop
            break
        rows.append(plant.sample())
        if k == n_steps:
            break
        stage = None
        if continuous:
            def stage(c, zs, t=t, k=k):
                return law(t + c * dt, plant.sense(zs, k), 2 * k + round(2 * c))
        stop = plant.advance(k, stage)
        if stop is not None:
            status = stop
            break
    return Samples(tuple(rows), status)
