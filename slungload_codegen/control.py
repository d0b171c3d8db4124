"""The closed-loop law u_cl(t, z) = ū(z, ν_cl(t, g(z))) of the paper (SPEC §7, paper eq. 9)."""

from __future__ import annotations

import numpy as np

from . import trajectories as _traj
from .kernels import load_kernels
from .params import Gains, Params, gain_array, param_array

__all__ = ["PaperController", "paper_initial_state"]


class PaperController:
    """The paper's controller: cable-angle law, yaw law and thrust-propelled controller (SPEC §7).

    Parameters
    ----------
    P : Params or array_like (8,)
        Model parameters the controller uses.
    gains : Gains, optional
        Controller gains (paper values by default).
    trajectory : Trajectory, optional
        Desired load trajectory (``slc.trajectories.paper()`` by default).
    backend : {"c", "numpy"}
        Kernel backend.

    Calling ``ctrl(t, z)`` returns ``u_cl(t, z)`` with shape ``z.shape``'s batch + (6,).

    Examples
    --------
    >>> import slungload_codegen as slc
    >>> ctrl = slc.PaperController(slc.Params(), backend="numpy")
    >>> ctrl(0.0, slc.paper_initial_state()).shape
    (6,)
    """

    def __init__(self, P=None, gains=None, trajectory=None, backend: str = "c"):
        self.params = P if P is not None else Params()
        self.gains = gains if gains is not None else Gains()
        self.P = param_array(self.params)
        self.G = gain_array(self.gains)
        self.trajectory = trajectory if trajectory is not None else _traj.paper()
        self.backend = backend
        self.kernels = load_kernels(backend)

    def jets(self, t) -> np.ndarray:
        """Trajectory jets flattened in the kernels' order: shape ``np.shape(t) + (15,)``."""
        j = self.trajectory.jets(t)
        return j.reshape(j.shape[:-2] + (15,))

    def nu(self, t, z) -> np.ndarray:
        """ν_cl(t, g(z)) = (T, τ, τ_θ, τ_ψ) (SPEC §7)."""
        x = self.kernels.state_transform(z, self.P)
        return self.kernels.nu_cl(x, self.jets(t), self.P, self.G)

    def __call__(self, t, z) -> np.ndarray:
        return self.kernels.closed_loop_input(z, self.jets(t), self.P, self.G)

    def unchecked(self, t: float, z: np.ndarray) -> np.ndarray:
        """``u_cl(t, z)`` for one float64 state (18,), without argument checks (inner loops)."""
        return self.kernels.closed_loop_input.unchecked(z, self.jets(t), self.P, self.G)

    def __repr__(self):
        return f"PaperController(P={self.params!r}, backend={self.backend!r})"


def paper_initial_state(P=None) -> np.ndarray:
    """The initial state of the paper's simulation (SPEC §9).

    Load at the origin, everything at rest, ``p_i = l_i n_i`` with
    ``n(a, b) = (cos b sin a, sin b, cos a cos b)``, ``n1 = n(0.1, 0.15)``, ``n2 = n(−0.1, −0.15)``.
    """
    P = param_array(P if P is not None else Params())
    if P.shape != (8,):
        raise ValueError(f"paper_initial_state takes one parameter set (8,); got {P.shape}")

    def n(a, b):
        return np.array([np.cos(b) * np.sin(a), np.sin(b), np.cos(a) * np.cos(b)])

    z = np.zeros(18)
    z[3:6] = P[3] * n(0.1, 0.15)
    z[6:9] = P[4] * n(-0.1, -0.15)
    return z
