"""Checks that a state lies on the constraint manifold and in the controller domain Z̃.

SPEC §2: the manifold is ``|p_i − p| = l_i``, ``(v_i − v)ᵀ(p_i − p) = 0``.
SPEC §4: the domain Z̃ is ``|δ| > 0``, ``0 < θ < π/4``, ``n_iᵀe3 > 0``, ``n1ᵀn2 > 0``;
numerically ``|δ|`` and ``θ`` must exceed :data:`DEGENERACY_TOL` (1e-4 rad).
"""

from __future__ import annotations

import numpy as np

from ..arrays import as_real_array, batch_shape, first_index
from ..artifacts import numpy_module
from ..errors import DomainError
from ..layout import TOLERANCES, X, Z
from ..layout import P as P_
from ..params import param_array

__all__ = ["check_state", "state_violation", "state_violation_at", "transformed_state_violation", "project",
           "MANIFOLD_TOL", "DEGENERACY_TOL"]

MANIFOLD_TOL = TOLERANCES["MANIFOLD_TOL"]
# |delta| and theta below this are degenerate. cond(B_R) grows like 1/theta^2 (~1e8 at 1e-4 rad
# for the paper's parameters, ~3e15 at 2e-8): below it u-bar carries no correct digits and two
# solves that round differently (the C and NumPy QRs did) disagree on whether B_R is singular.
DEGENERACY_TOL = TOLERANCES["DEGENERACY_TOL"]

# how each condition of Z~ (runtime/numpy's domain_failures, the one statement of it) is worded
_DOMAIN_MESSAGES = {
    "delta": lambda v: f"|delta| = {v:.3g}: the cables' horizontal difference vanishes, psi is undefined",
    "theta": lambda v: f"theta = {v:.4g} rad is outside (0, pi/4)",
    "n1.e3": lambda v: f"n1.e3 = {v:.4g}: cable 1 must point up from the load (> 0)",
    "n2.e3": lambda v: f"n2.e3 = {v:.4g}: cable 2 must point up from the load (> 0)",
    "n1.n2": lambda v: f"n1.n2 = {v:.4g} must be > 0",
}


def state_violation(z, P, tol: float = MANIFOLD_TOL, domain: bool = True, manifold: bool = True) -> str | None:
    """The first violated condition of SPEC §2 (if ``manifold``) and §4 (if ``domain``) as a message, or None.

    ``z`` (..., 18) and ``P`` (..., 8) must already be valid float arrays.  For a batch the message
    names the batch index of the first violating state.
    """
    found = state_violation_at(z, P, tol, domain, manifold)
    if found is None:
        return None
    where, kind, detail = found
    at = f" at batch index {where}" if where else ""
    return f"{kind}{at}: {detail}"


def state_violation_at(z, P, tol: float = MANIFOLD_TOL, domain: bool = True,
                       manifold: bool = True) -> tuple[tuple, str, str] | None:
    """:func:`state_violation` as ``(batch index, kind, detail)`` of the first violating state, or None.

    ``kind`` is "z is off the constraint manifold" or "z is outside the domain Z~"; ``detail`` the
    violated condition with its value at that index.
    """
    if manifold:
        p, v = z[..., Z.p], z[..., Z.v]
        for i, (pi_, vi, li) in enumerate(((Z.p1, Z.v1, P[..., P_.l1]), (Z.p2, Z.v2, P[..., P_.l2])), start=1):
            r = z[..., pi_] - p
            dv = z[..., vi] - v
            dist = np.linalg.norm(r, axis=-1)
            where = first_index(np.abs(dist - li) > tol * li)
            if where is not None:
                return (where, "z is off the constraint manifold",
                        f"|p{i} - p| = {dist[where]:.6g}, expected l{i} = {np.broadcast_to(li, dist.shape)[where]:.6g}")
            # (v_i - v).(p_i - p) = 0 relative to max(1, |v_i - v|), with dv scaled first so that a huge
            # velocity cannot overflow the bound to inf (and so accept anything)
            s = np.maximum(1.0, np.max(np.abs(dv), axis=-1))
            dvs = dv / s[..., None]
            radial = np.einsum("...j,...j->...", dvs, r)
            scale = li * np.maximum(1.0 / s, np.linalg.norm(dvs, axis=-1))
            where = first_index(~(np.abs(radial) <= tol * scale))
            if where is not None:
                value = radial[where] * s[where]
                return where, "z is off the constraint manifold", f"(v{i} - v).(p{i} - p) = {value:.6g}, expected 0"
    if not domain:
        return None
    for name, failed, value in numpy_module().domain_failures(z):
        where = first_index(failed)
        if where is not None:
            return where, "z is outside the domain Z~", _DOMAIN_MESSAGES[name](value[where])
    return None


def transformed_state_violation(x, theta_max: float = np.pi / 4, tol: float = MANIFOLD_TOL) -> str | None:
    """The first violated condition of X~ (SPEC §6): ``|n| = 1``, ``0 < theta < theta_max``; or None."""
    nn = np.linalg.norm(x[..., X.n], axis=-1)
    where = first_index(np.abs(nn - 1) > tol)
    if where is not None:
        at = f" at batch index {where}" if where else ""
        return f"x is outside X~{at}: |n| = {nn[where]:.6g}, expected 1"
    th = x[..., X.theta]
    where = first_index(~((th > 0) & (th < theta_max)))
    if where is not None:
        at = f" at batch index {where}" if where else ""
        bound = "pi/4" if theta_max == np.pi / 4 else f"{theta_max:.6g}"
        return f"x is outside X~{at}: theta = {th[where]:.4g} rad is outside (0, {bound})"
    return None


def check_state(z, P, tol: float = MANIFOLD_TOL, domain: bool = True) -> np.ndarray:
    """Raise :class:`DomainError` naming the violated condition if ``z`` is off the manifold or outside Z̃.

    Parameters
    ----------
    z : array_like, shape (..., 18)
        State ``(p, p1, p2, v, v1, v2)``.
    P : Params or array_like, shape (..., 8)
    tol : float
        Relative tolerance of the manifold conditions.
    domain : bool
        Also check the controller domain Z̃ of SPEC §4 (default), not only the manifold.

    Returns
    -------
    z : ndarray
        The state as a float64 array, when every condition holds.

    Examples
    --------
    >>> import numpy as np, slungload_codegen as slc
    >>> z = slc.paper_initial_state()
    >>> _ = slc.check_state(z, slc.Params())
    >>> z[3:6] *= 1.1
    >>> slc.check_state(z, slc.Params())
    Traceback (most recent call last):
    ...
    slungload_codegen.errors.DomainError: z is off the constraint manifold: |p1 - p| = 0.55, expected l1 = 0.5
    """
    z = as_real_array(z, "z", Z.size)
    P = param_array(P)
    batch = batch_shape({"z": z, "P": P})
    z = np.broadcast_to(z, batch + (Z.size,))
    P = np.broadcast_to(P, batch + (P_.size,))
    message = state_violation(z, P, tol, domain)
    if message is not None:
        raise DomainError(message)
    return np.asarray(z)


def project(z: np.ndarray, P: np.ndarray, cables=(True, True)) -> np.ndarray:
    """Project onto the manifold (SPEC §9): keep p, v; ``p_i ← p + l_i r_i/|r_i|``;
    ``v_i ← v + (l_i/|r_i|) Π(n_i)(v_i − v)`` with ``r_i = p_i − p``, for the cables ``cables``
    names (both by default; the hybrid plant projects its taut ones only, SPEC §11).

    The Python twin of ``slungload_project`` (runtime/c/domain.c); ``z`` (..., 18), ``P`` (..., 8).
    """
    z = np.array(z, dtype=float, copy=True)
    p, v = z[..., Z.p], z[..., Z.v]
    for on, pi_, vi, li in zip(cables, (Z.p1, Z.p2), (Z.v1, Z.v2), (P[..., P_.l1], P[..., P_.l2])):
        if not on:
            continue
        r = z[..., pi_] - p
        dist = np.linalg.norm(r, axis=-1)[..., None]
        n = r / dist
        dv = z[..., vi] - v
        dv = dv - n * np.sum(n * dv, axis=-1, keepdims=True)
        z[..., pi_] = p + np.asarray(li)[..., None] * n
        z[..., vi] = v + (np.asarray(li)[..., None] / dist) * dv
    return z
