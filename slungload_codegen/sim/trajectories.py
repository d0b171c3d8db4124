"""Desired load trajectories p*(t) with their first four time derivatives ("jets").

The controller kernels take the jets ``(p*, p*⁽¹⁾, p*⁽²⁾, p*⁽³⁾, p*⁽⁴⁾)`` as an
input, so one generated controller serves every trajectory (SPEC §7 needs
p* four times differentiable).

* :func:`paper` — the trajectory of the paper's Fig. 3 (SPEC §9).
* :func:`from_sympy` — any SymPy expression in t; derivatives are taken symbolically.
* :func:`from_waypoints` — a quintic interpolating spline (C⁴) through waypoints, at rest at both ends.
* :func:`hover` — a constant position.
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from ..arrays import as_numbers, as_real_array
from ..errors import NonFiniteError, ParameterError, ShapeError
from . import trajectory_c

__all__ = ["Trajectory", "paper", "from_sympy", "from_waypoints", "hover"]

ORDER = 4  # highest derivative the fully actuated controller needs
MAX_ORDER = 5  # the attitude loop (SPEC §8) differentiates u_cl once more


class Trajectory:
    """Base class: subclasses implement :meth:`jets`."""

    def jets(self, t, order: int = ORDER) -> np.ndarray:
        """``(p*, p*⁽¹⁾, …, p*⁽ᵒʳᵈᵉʳ⁾)`` at time(s) ``t``: shape ``np.shape(t) + (order + 1, 3)``."""
        if not 0 <= order <= MAX_ORDER:
            raise ParameterError(f"order must lie in 0..{MAX_ORDER}; got {order}")
        if isinstance(t, float) and math.isfinite(t):  # one time (ctrl(t, z)): no array round trip if it can
            out = self._scalar_jets(t)
            if out is not None:
                return out[: order + 1]
        return self._jets(_time(t))[..., : order + 1, :]

    def _jets(self, t: np.ndarray) -> np.ndarray:
        """All MAX_ORDER + 1 jets at the (validated) times t."""
        raise NotImplementedError

    def _scalar_jets(self, t: float):
        """All jets (MAX_ORDER + 1, 3) at one finite time, or None to take the array path."""
        return None

    def position(self, t) -> np.ndarray:
        """``p*(t)``, shape ``np.shape(t) + (3,)``."""
        return self.jets(t)[..., 0, :]

    def __call__(self, t) -> np.ndarray:
        return self.position(t)


# what a trajectory's derivatives must not hold: a jump's or kink's derivative (DiracDelta), a derivative
# SymPy cannot take (floor, ceiling, frac, Mod), a step or a sign
_NOT_SMOOTH = (sp.DiracDelta, sp.Derivative, sp.Heaviside, sp.sign, sp.floor, sp.ceiling, sp.frac, sp.Mod)


def _time(t) -> np.ndarray:
    a = as_numbers(t)
    if a is None:
        raise ParameterError(f"t must be real numbers of seconds (not strings, booleans or complex numbers); got "
                             f"{t!r:.80}")
    if not np.isfinite(a).all():
        raise ParameterError(f"t must be finite; got {t!r:.80}")
    return a


class SympyTrajectory(Trajectory):
    """A trajectory given as a SymPy 3-vector in ``t``; jets by symbolic differentiation."""

    def __init__(self, expr, t: sp.Symbol):
        expr = sp.Matrix(expr)
        if expr.shape != (3, 1):
            raise ShapeError(f"a trajectory must be a 3-vector expression in t; got shape {expr.shape}")
        extra = expr.free_symbols - {t}
        if extra:
            raise ParameterError(f"the trajectory expression has symbols other than {t}: {sorted(map(str, extra))}")
        self.expr, self.t = expr, t
        derivs = [expr]
        for _ in range(MAX_ORDER):
            derivs.append(derivs[-1].diff(t))
        self.derivatives = derivs
        flat = [e for d in derivs for e in d]
        for k, d in enumerate(derivs):
            rough = sorted({str(type(f).__name__) for e in d for f in e.atoms(*_NOT_SMOOTH)})
            if rough:  # a jump or a kink: SymPy's derivative is a DiracDelta, or it cannot take one
                raise ParameterError(
                    f"the trajectory {list(expr)} is not smooth enough: its derivative of order {k} holds "
                    f"{', '.join(rough)} (from Abs, sign, Heaviside, Max/Min, floor, ceiling or Mod), and the "
                    f"laws need p* {MAX_ORDER} times continuously differentiable; write it with smooth functions")
        undefined = [e for e in flat if e.has(sp.zoo, sp.oo, -sp.oo, sp.nan)]
        if undefined:
            where = "for every t" if not undefined[0].free_symbols else "for some t"  # a constant, or a piece of it
            raise ParameterError(f"the trajectory {list(expr)} or one of its first {MAX_ORDER} derivatives is "
                                 f"undefined or infinite {where} (nan, zoo or oo): {undefined[0]}")
        self._flat = flat
        self._hot = 0  # single-time calls so far; at trajectory_c.HOT_CALLS the jets are compiled to C
        self._c = None  # (call, kernel, lib) of the compiled jets, once compiled
        self._f = sp.lambdify(t, flat, modules="numpy", cse=True)
        # one time (the hot path of ctrl(t, z)): the math module's scalar functions, ~10x cheaper than
        # NumPy's on a float; where they refuse (a complex or overflowing value) the NumPy path decides
        self._f_scalar = sp.lambdify(t, flat, modules="math", cse=True)

    def _jets(self, t) -> np.ndarray:
        with np.errstate(all="ignore"):  # a value that is not finite is reported by the caller, not warned
            if t.ndim == 0:  # one time: the lambdified values are scalars (the hot path of ctrl(t, z))
                fast = self._scalar_jets(float(t))
                if fast is not None:
                    return fast
                try:  # on a float a square root of a negative number is complex: "not real" below
                    out = np.asarray(self._f(float(t))).reshape(MAX_ORDER + 1, 3)
                except ZeroDivisionError:  # a pole: inf, as in an array of times (the caller reports it)
                    out = np.asarray(self._f(t)).reshape(MAX_ORDER + 1, 3)
            else:
                try:
                    values = self._f(t)
                except OverflowError:  # an exact rational too large for a float
                    raise NonFiniteError(f"the trajectory {list(self.expr)} or its derivatives overflow a "
                                         "float") from None
                vals = [np.broadcast_to(np.asarray(v), t.shape) for v in values]
                out = np.stack(vals, axis=-1).reshape(t.shape + (MAX_ORDER + 1, 3))
        if np.iscomplexobj(out):
            bad = np.abs(out.imag) > 0
            if bad.any():
                where = np.argwhere(bad)[0]
                at = float(t[tuple(where[:-2])]) if t.ndim else float(t)
                raise ParameterError(f"the trajectory {list(self.expr)} is not real at t = {at:g} s: "
                                     f"{out[tuple(where)]} (a square root or log of a negative number?)")
            out = out.real
        return np.asarray(out, dtype=float)

    def _scalar_jets(self, t: float):
        if self._c is not None:  # compiled (trajectory_c.py); None: not finite, the paths below decide
            out = self._c[0](self._c[1], (t,))
            if out is not None:
                return out
        elif self._hot is not None:
            self._hot += 1
            if self._hot >= trajectory_c.HOT_CALLS:
                self._c, self._hot = trajectory_c.compile_jets(self._flat, self.t, (MAX_ORDER + 1, 3)), None
        try:
            vals = self._f_scalar(t)
            finite = math.isfinite(sum(vals))  # inf, nan (or inf - inf) anywhere make the sum not finite
        except (ValueError, OverflowError, TypeError, ZeroDivisionError):  # complex, huge: the NumPy path says
            return None
        return np.array(vals, dtype=float).reshape(MAX_ORDER + 1, 3) if finite else None

    def __repr__(self):
        return f"SympyTrajectory({list(self.expr)})"


def from_sympy(expr, t: sp.Symbol | None = None) -> SympyTrajectory:
    """A trajectory from a SymPy 3-vector expression in ``t`` (the symbol named ``t`` if not given).

    >>> import sympy as sp
    >>> t = sp.Symbol("t")
    >>> traj = from_sympy([t, t**2, 1], t)
    >>> traj.jets(1.0)[1]   # velocity at t = 1
    array([1., 2., 0.])
    """
    if t is None:
        t = sp.Symbol("t", real=True)
        syms = sp.Matrix(expr).free_symbols
        named = [s for s in syms if s.name == "t"]
        if named:
            t = named[0]
    return SympyTrajectory(expr, t)


def paper(radius=2, period=10, height=sp.Rational(1, 2), amplitude=sp.Rational(3, 10)) -> SympyTrajectory:
    """SPEC §9: ``p*(t) = (2 cos(πt/5), 2 sin(πt/5), 0.5 + 0.3 sin(πt/2.5))`` m.

    The family it belongs to, for studies: a circle of ``radius`` [m] flown in ``period`` [s],
    at ``height`` [m] with a vertical oscillation of ``amplitude`` [m] twice per lap.
    """
    for name, value in (("radius", radius), ("period", period), ("height", height), ("amplitude", amplitude)):
        if not (isinstance(value, (int, float, sp.Rational)) and np.isfinite(float(value))):
            raise ParameterError(f"trajectory {name} must be a finite number; got {value!r}")
    if not float(period) > 0:
        raise ParameterError(f"trajectory period must be positive; got {period!r}")
    with np.errstate(over="ignore"):
        top = np.float64(2 * np.pi / float(period)) ** MAX_ORDER * 32 * max(abs(float(radius)), abs(float(amplitude)), 1.0)
    if not np.isfinite(top):
        raise ParameterError(f"trajectory period = {period!r} s is too short: the reference's derivatives up to "
                             f"order {MAX_ORDER} (~ (2 pi/period)^{MAX_ORDER}) overflow a float")
    t = sp.Symbol("t", real=True)
    # rational=True: the float's own value (nsimplify alone rounds 1e-300 to 0, a period of zero)
    w = 2 * sp.pi / sp.nsimplify(period, rational=True)
    R, h, a = (sp.nsimplify(v, rational=True) for v in (radius, height, amplitude))
    return SympyTrajectory([R * sp.cos(w * t), R * sp.sin(w * t), h + a * sp.sin(2 * w * t)], t)


class SplineTrajectory(Trajectory):
    """Quintic interpolating spline through waypoints (C⁴), with zero velocity and acceleration at the ends.

    Its fifth derivative (used by the attitude loop only) is piecewise constant.

    Before the first and after the last waypoint the trajectory holds still.
    """

    def __init__(self, times, points):
        from scipy.interpolate import make_interp_spline

        times = np.asarray(times, dtype=float)
        points = as_real_array(points, "points", 3)
        if times.ndim != 1 or points.shape != (times.size, 3):
            raise ShapeError(f"waypoints need times (n,) and points (n, 3); got {times.shape} and {points.shape}")
        if times.size < 2 or not np.all(np.diff(times) > 0) or not np.isfinite(times).all():
            raise ParameterError("waypoint times must be finite, strictly increasing, and at least two")
        rest = [(1, np.zeros(3)), (2, np.zeros(3))]
        self.times, self.points = times, points
        self.spline = make_interp_spline(times, points, k=5, bc_type=(rest, rest))
        self._derivs = [self.spline.derivative(k) if k else self.spline for k in range(MAX_ORDER + 1)]

    def _jets(self, t) -> np.ndarray:
        tc = np.clip(t, self.times[0], self.times[-1])
        out = np.stack([d(tc) for d in self._derivs], axis=-2)
        outside = (t < self.times[0]) | (t > self.times[-1])
        if np.any(outside):
            out[outside, 1:, :] = 0.0
        return out


def from_waypoints(times, points) -> SplineTrajectory:
    """A C⁴ quintic spline through ``points`` (n, 3) at ``times`` (n,), at rest at both ends."""
    return SplineTrajectory(times, points)


class ConstantTrajectory(Trajectory):
    def __init__(self, point):
        self.point = as_real_array(point, "point", 3).reshape(3)

    def _jets(self, t) -> np.ndarray:
        out = np.zeros(t.shape + (MAX_ORDER + 1, 3))
        out[..., 0, :] = self.point
        return out


def hover(point) -> ConstantTrajectory:
    """Hold the load at a constant ``point`` (3,)."""
    return ConstantTrajectory(point)
