"""Jacobians and linearizations, in the full coordinates z and in minimal coordinates.

The 18-state model lives on the 14-dimensional constraint manifold (SPEC §2: two cable lengths and
their rates), so its linearization in z has four directions no input can move: hand an 18-state pair
to LQR or MPC and it is not stabilizable.  The **chart** used here is the tangent space of the
manifold at the linearization point z*: ``z = z* + T ξ`` with ``T`` (18×14) an orthonormal basis
of the null space of the constraints' Jacobian ``C(z*)`` (4×18),

    C = ∂/∂z ( |p1 − p|² − l1²,  |p2 − p|² − l2²,  (v1 − v)ᵀ(p1 − p),  (v2 − v)ᵀ(p2 − p) ),

taken from the SVD of C (the right singular vectors of its zero singular values); the 14
coordinates ξ are the components of δz along those columns.  The minimal pair is
``(Tᵀ A T, Tᵀ B)``.  At an equilibrium of the flow the manifold is invariant, ``A T`` stays in the
tangent space, and ``Tᵀ A T`` is exactly the linearization of the flow restricted to the manifold;
elsewhere it is that to first order in the distance to z*.

Every derivative is exact: ``∂Z/∂z`` and ``∂Z/∂u`` are generated kernels (``vector_field_jacobian``,
derived symbolically), and ``∂u_cl/∂z`` comes from the forward-mode rate kernel
``closed_loop_input_rate``: the rate along ``ż = e_j`` minus the rate along ``ż = 0`` (the pure time
derivative) is column j, exact to rounding (no finite differences).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..arrays import as_numbers, as_real_array
from ..errors import ParameterError, ShapeError
from ..kernels.loader import load_kernels
from ..layout import P as P_
from ..layout import U, Z
from ..params import param_array
from .control import describe

__all__ = ["Linearization", "tangent_basis", "constraint_jacobian", "linearize", "linearize_plant", "linearize_along"]


@dataclass(frozen=True)
class Linearization:
    """``δż = A δz + B δu`` (open loop) or ``δż = A δz`` (closed loop, ``B`` None) at ``z`` (and ``u``, ``t``).

    With ``basis`` (18×14, the chart of the module docstring) ``A`` and ``B`` are in the minimal
    coordinates ξ, ``δz = basis ξ``; without it they are in z.
    """

    A: np.ndarray
    B: np.ndarray | None
    z: np.ndarray
    u: np.ndarray | None = None
    t: float | None = None
    basis: np.ndarray | None = None

    @property
    def minimal(self) -> bool:
        return self.basis is not None

    def eigenvalues(self) -> np.ndarray:
        """The eigenvalues of A, sorted by real part then imaginary part."""
        ev = np.linalg.eigvals(self.A)
        return ev[np.lexsort((ev.imag, ev.real))]


def constraint_jacobian(z, P) -> np.ndarray:
    """C(z) (4×18): the Jacobian of the manifold's constraints (module docstring)."""
    z = np.asarray(z, dtype=float)
    C = np.zeros((4, Z.size))
    for row, (pi_, vi) in enumerate(((Z.p1, Z.v1), (Z.p2, Z.v2))):
        r = z[pi_] - z[Z.p]
        dv = z[vi] - z[Z.v]
        C[row, pi_], C[row, Z.p] = 2 * r, -2 * r  # d|r|²
        C[2 + row, vi], C[2 + row, Z.v] = r, -r  # d(dv·r) / d(v_i, v)
        C[2 + row, pi_], C[2 + row, Z.p] = dv, -dv  # d(dv·r) / d(p_i, p)
    return C


def tangent_basis(z, P) -> np.ndarray:
    """T (18×14): an orthonormal basis of the manifold's tangent space at z (the chart)."""
    C = constraint_jacobian(z, P)
    _, s, vt = np.linalg.svd(C)
    if s[-1] <= 1e-12 * s[0]:
        raise ParameterError("the constraints are degenerate at z (a cable of length 0?): no chart of dimension 14")
    return vt[4:].T


def _state(z, P):
    z = as_real_array(z, "z", Z.size)
    if z.shape != (Z.size,):
        raise ShapeError(f"linearize takes one state (18,); got {z.shape}")
    P = param_array(P)
    if P.shape != (P_.size,):
        raise ShapeError(f"linearize takes one parameter set (8,); got {P.shape}")
    return np.ascontiguousarray(z), np.ascontiguousarray(P)


def linearize_plant(P, z, u, minimal: bool = False, backend: str = "c") -> Linearization:
    """The open-loop model's ``(A, B) = (∂Z/∂z, ∂Z/∂u)`` at ``(z, u)``; ``minimal=True``: in the chart.

    Examples
    --------
    >>> import numpy as np, slungload_codegen as slc
    >>> P = slc.Params(); z = slc.paper_initial_state(P)
    >>> lin = slc.linearize_plant(P, z, slc.PaperController(P)(0.0, z), minimal=True)
    >>> lin.A.shape, lin.B.shape
    ((14, 14), (14, 6))
    """
    z, P = _state(z, P)
    u = as_real_array(u, "u", U.size)
    A, B = load_kernels(backend).vector_field_jacobian(z, u, P)
    if not minimal:
        return Linearization(A, B, z, u)
    T = tangent_basis(z, P)
    return Linearization(T.T @ A @ T, T.T @ B, z, u, basis=T)


def _paper_law(ctrl, what: str) -> None:
    """Refuse, with a ParameterError, a controller whose law these exact derivatives do not cover."""
    spec = describe(ctrl)
    if spec.c_stepper != "fully_actuated" or spec.kernels is None:
        raise ParameterError(f"{what} differentiates the paper's fully actuated law (PaperController) exactly; "
                             f"{ctrl!r} is not one (for another law, linearize_plant gives the open loop's "
                             "(A, B) and its own Jacobian closes it)")


def _time(t) -> float:
    """``t`` as a finite float, or a named error (a string, a complex number, an array)."""
    a = as_numbers(t)
    if a is None or a.shape != () or not np.isfinite(a):
        raise ParameterError(f"t must be one finite real number of seconds; got {t!r:.80}")
    return float(a)


def input_jacobian(ctrl, t: float, z) -> np.ndarray:
    """∂u_cl/∂z (6×18) of the paper's fully actuated law at time t (exact, forward mode)."""
    _paper_law(ctrl, "input_jacobian")
    t = _time(t)
    z, P = _state(z, ctrl.P)
    k = ctrl.kernels
    j = ctrl.trajectory.jets(t, order=5)
    jets = np.ascontiguousarray(j.reshape(18))
    rates = np.vstack([np.zeros(Z.size), np.eye(Z.size)])  # ż = 0, then ż = e_j
    _, udot = k.closed_loop_input_rate(np.broadcast_to(z, (Z.size + 1, Z.size)), rates, jets, P, ctrl.G)
    return (udot[1:] - udot[0]).T


def linearize(ctrl, t: float, z, minimal: bool = False) -> Linearization:
    """The closed loop's ``A = ∂/∂z Z(z, u_cl(t, z)) = ∂Z/∂z + ∂Z/∂u ∂u_cl/∂z`` at ``(t, z)``.

    ``minimal=True`` gives it in the 14 coordinates of the chart (module docstring).  At an equilibrium
    (a hover, ``slc.trajectories.hover(point)``) its eigenvalues contain those the gains put on the
    decoupled subsystems: ``s² + k_ωθ s + k_θ/(θ*(π/4 − θ*))`` (cable angle), ``s² + k_ωψ s + 2 k_ψ``
    (yaw) and ``s² + k_v s + k_p`` (the vertical load position); tested.

    Examples
    --------
    >>> import slungload_codegen as slc
    >>> ctrl = slc.PaperController(slc.Params())
    >>> lin = slc.linearize(ctrl, 0.0, slc.paper_initial_state(), minimal=True)
    >>> lin.A.shape
    (14, 14)
    """
    _paper_law(ctrl, "linearize")
    t = _time(t)
    z, P = _state(z, ctrl.P)
    K = input_jacobian(ctrl, t, z)
    u = ctrl(float(t), z)
    A, B = ctrl.kernels.vector_field_jacobian(z, u, P)
    A = A + B @ K
    if not minimal:
        return Linearization(A, None, z, u, float(t))
    T = tangent_basis(z, P)
    return Linearization(T.T @ A @ T, None, z, u, float(t), basis=T)


def linearize_along(ctrl, res, every: int = 1) -> list[Linearization]:
    """The open-loop pairs along a run of ``ctrl`` (``res = slc.simulate(ctrl, ...)``), in minimal
    coordinates at every ``every``-th sample: ``(A_k, B_k)`` about ``(z(t_k), u_cl(t_k))``, the time-varying
    model a tracking LQR or an MPC about the paper trajectory needs (each with its own chart)."""
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise ParameterError(f"every must be a positive integer; got {every!r}")
    kernels = describe(ctrl).kernels
    backend = kernels.backend if kernels is not None else "c"
    return [linearize_plant(ctrl.P, res.z[k], res.u[k], minimal=True, backend=backend)
            for k in range(0, len(res.t), every)]
