"""The controller's sensor: the measured state arrives at a sensor rate, a latency after it was taken.

A :class:`SensorBuffer` keeps the plant's true state at every plant step (a reading can only be
taken at one); readings are taken every ``period`` seconds (t = 0, period, 2 period, ...; default every plant
step) and become available ``latency`` seconds later.  At a control sample t_k the controller gets the latest reading
available, z(t_j) with t_j + latency <= t_k; before the first one is available (t_k < latency) it
gets the first reading, z(0).  Noise (``Plant.noise_std``) is added to it as before.  Both the
period and the latency must be whole numbers of plant steps (a reading is a plant state).
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError

__all__ = ["SensorBuffer", "sensor_steps"]


def sensor_steps(value: float, h: float, name: str) -> int:
    """``value`` [s] as a whole number of plant steps ``h`` (a named error where it is not)."""
    n = value / h
    k = round(n)
    if abs(n - k) > 1e-6 * max(1.0, n):
        raise ParameterError(f"{name} = {value!r} s must be a whole number of plant steps ({h!r} s): the sensor "
                             "reads the plant's state at its steps")
    return int(k)


class SensorBuffer:
    """The true states at the plant steps, read by a sensor of ``period`` and ``latency`` [s]
    (``period`` None: a reading at every plant step) on a plant of step ``h`` (module docstring)."""

    def __init__(self, z0, h: float, period: float | None, latency: float):
        self.h = h
        self.every = sensor_steps(period if period is not None else h, h, "the sensor period")
        self.delay = sensor_steps(latency, h, "the sensor latency")
        if self.every < 1:
            raise ParameterError(f"the sensor period must be at least one plant step ({h!r} s)")
        self.readings = [np.array(z0, dtype=float, copy=True)]  # at plant steps 0, every, 2 every, ...
        self.steps = 0

    def push(self, z) -> None:
        """The state at the end of the next plant step (kept where a reading is taken)."""
        self.steps += 1
        if self.steps % self.every == 0:
            self.readings.append(np.array(z, dtype=float, copy=True))

    def read(self, step: int) -> np.ndarray:
        """The reading the controller has at plant step ``step`` (its sample's time)."""
        taken = step - self.delay  # the latest plant step whose reading is available
        if taken <= 0:
            return self.readings[0]
        return self.readings[taken // self.every]

    @staticmethod
    def wanted(plant) -> bool:
        """Whether a plant's sensor differs from reading the state at each sample."""
        return plant is not None and (plant.sensor_rate is not None or plant.sensor_latency > 0)


