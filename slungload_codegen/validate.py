"""Checks that a state lies on the constraint manifold and in the controller domain Z̃.

SPEC §2: the manifold is ``|p_i − p| = l_i``, ``(v_i − v)ᵀ(p_i − p) = 0``.
SPEC §4: the domain Z̃ is ``|δ| > 0``, ``0 < θ < π/4``, ``n_iᵀe3 > 0``, ``n1ᵀn2 > 0``;
numerically ``|δ|`` and ``θ`` must exceed :data:`DEGENERACY_TOL` (1e-4 rad).
"""

from __future__ import annotations

import math

import numpy as np

from .arrays import as_real_array, batch_shape, first_index
from .errors import DomainError
from .params import param_array

__all__ = ["check_state", "state_violation", "state_violation_at", "transformed_state_violation", "state_ok",
           "MANIFOLD_TOL"]

MANIFOLD_TOL = 1e-6
# |delta| and theta below this are degenerate. cond(B_R) grows like 1/theta^2 (~1e8 at 1e-4 rad
# for the paper's parameters, ~3e15 at 2e-8): below it u-bar carries no correct digits and the C
# and NumPy QRs, rounding differently, disagree on whether B_R is singular.
DEGENERACY_TOL = 1e-4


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
    p, v = z[..., 0:3], z[..., 9:12]
    n = []
    for i, (lname, li) in enumerate((("l1", P[..., 3]), ("l2", P[..., 4])), start=1):
        r = z[..., 3 * i : 3 * i + 3] - p
        dv = z[..., 9 + 3 * i : 12 + 3 * i] - v
        dist = np.linalg.norm(r, axis=-1)
        if not manifold:
            n.append(r / dist[..., None])
            continue
        where = first_index(np.abs(dist - li) > tol * li)
        if where is not None:
            return (where, "z is off the constraint manifold",
                    f"|p{i} - p| = {dist[where]:.6g}, expected {lname} = {np.broadcast_to(li, dist.shape)[where]:.6g}")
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
        n.append(r / dist[..., None])
    if not domain:
        return None
    n1, n2 = n
    c = np.einsum("...j,...j->...", n1, n2)
    theta = np.arccos(np.clip(c, -1.0, 1.0))
    delta = np.hypot(n1[..., 0] - n2[..., 0], n1[..., 1] - n2[..., 1])
    checks = (
        (~(delta > DEGENERACY_TOL),
         lambda w: f"|delta| = {delta[w]:.3g}: the cables' horizontal difference vanishes, psi is undefined"),
        (~((theta > DEGENERACY_TOL) & (theta < np.pi / 4)), lambda w: f"theta = {theta[w]:.4g} rad is outside (0, pi/4)"),
        (~(n1[..., 2] > 0), lambda w: f"n1.e3 = {n1[..., 2][w]:.4g}: cable 1 must point up from the load (> 0)"),
        (~(n2[..., 2] > 0), lambda w: f"n2.e3 = {n2[..., 2][w]:.4g}: cable 2 must point up from the load (> 0)"),
        (~(c > 0), lambda w: f"n1.n2 = {c[w]:.4g} must be > 0"),
    )
    for bad, message in checks:
        where = first_index(bad)
        if where is not None:
            return where, "z is outside the domain Z~", message(where)
    return None


def transformed_state_violation(x, theta_max: float = np.pi / 4, tol: float = MANIFOLD_TOL) -> str | None:
    """The first violated condition of X~ (SPEC §6): ``|n| = 1``, ``0 < theta < theta_max``; or None."""
    nn = np.linalg.norm(x[..., 6:9], axis=-1)
    where = first_index(np.abs(nn - 1) > tol)
    if where is not None:
        at = f" at batch index {where}" if where else ""
        return f"x is outside X~{at}: |n| = {nn[where]:.6g}, expected 1"
    th = x[..., 12]
    where = first_index(~((th > 0) & (th < theta_max)))
    if where is not None:
        at = f" at batch index {where}" if where else ""
        bound = "pi/4" if theta_max == np.pi / 4 else f"{theta_max:.6g}"
        return f"x is outside X~{at}: theta = {th[where]:.4g} rad is outside (0, {bound})"
    return None


def state_ok(z, P, tol: float = MANIFOLD_TOL, manifold: bool = True) -> bool:
    """True when one state (18,) satisfies every condition of :func:`state_violation` (fast scalar math).

    With ``manifold=False`` only the domain conditions of SPEC §4 are checked.
    """
    z, P = z.tolist(), P.tolist()
    px, py, pz, vx, vy, vz = z[0], z[1], z[2], z[9], z[10], z[11]
    n = []
    for i, li in ((1, P[3]), (2, P[4])):
        rx, ry, rz = z[3 * i] - px, z[3 * i + 1] - py, z[3 * i + 2] - pz
        dist = math.sqrt(rx * rx + ry * ry + rz * rz)
        if manifold:
            dx, dy, dz = z[9 + 3 * i] - vx, z[10 + 3 * i] - vy, z[11 + 3 * i] - vz
            if not abs(dist - li) <= tol * li:
                return False
            s = max(1.0, abs(dx), abs(dy), abs(dz))  # scaled: a huge velocity cannot overflow the bound
            dx, dy, dz = dx / s, dy / s, dz / s
            if not abs(rx * dx + ry * dy + rz * dz) <= tol * li * max(1.0 / s, math.sqrt(dx * dx + dy * dy + dz * dz)):
                return False
        if not dist > 0:
            return False
        n.append((rx / dist, ry / dist, rz / dist))
    (ax, ay, az), (bx, by, bz) = n
    c = ax * bx + ay * by + az * bz
    theta = math.acos(min(1.0, max(-1.0, c)))
    return bool(
        math.hypot(ax - bx, ay - by) > DEGENERACY_TOL
        and DEGENERACY_TOL < theta < math.pi / 4
        and az > 0
        and bz > 0
        and c > 0
    )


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
    z = as_real_array(z, "z", 18)
    P = param_array(P)
    batch = batch_shape({"z": z, "P": P})
    z = np.broadcast_to(z, batch + (18,))
    P = np.broadcast_to(P, batch + (8,))
    message = state_violation(z, P, tol, domain)
    if message is not None:
        raise DomainError(message)
    return np.asarray(z)
