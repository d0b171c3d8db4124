"""Physical parameters and controller gains (SPEC §1, §7), validated.

Both are frozen dataclasses with the paper's values as defaults; kernels also
accept plain arrays in the documented order, validated the same way.
"""

from __future__ import annotations

import math
from dataclasses import astuple, dataclass, fields

import numpy as np

from .arrays import as_real_array, first_index
from .errors import ParameterError, ShapeError
from .layout import GAINS
from .layout import P as P_

__all__ = ["Params", "Gains", "RejectionGains", "PARAM_NAMES", "GAIN_NAMES", "param_array", "gain_array"]

PARAM_NAMES = P_.names  # ("m", "m1", "m2", "l1", "l2", "w1", "w2", "g"): the generated layout
GAIN_NAMES = GAINS.names  # ("theta_star", "k_theta", ..., "k_r")
WEIGHT_TOL = 1e-12


@dataclass(frozen=True)
class Params:
    """Physical parameters P = (m, m1, m2, l1, l2, w1, w2, g) (SPEC §1).

    Defaults are the paper's values.  Masses and lengths must be positive, the
    convex weights positive with ``w1 + w2 = 1`` (to 1e-12), and ``g >= 0``.

    Examples
    --------
    >>> Params().m1
    1.4
    >>> Params(m=0.8).array()[0]
    np.float64(0.8)
    """

    m: float = 0.5
    m1: float = 1.4
    m2: float = 2.0
    l1: float = 0.5
    l2: float = 0.7
    w1: float = 0.4
    w2: float = 0.6
    g: float = 9.81

    def __post_init__(self):
        _check_real_fields(self)
        arr = validate_params(np.array(astuple(self), dtype=float), type(self).__name__)
        arr.flags.writeable = False
        object.__setattr__(self, "_array", arr)

    def array(self) -> np.ndarray:
        """The parameters as a float64 array in the order of :data:`PARAM_NAMES`."""
        return self._array.copy()


@dataclass(frozen=True)
class Gains:
    """Controller gains of SPEC §7 (and k_r of §8), the paper's values by default.

    ``theta_star`` must lie in (0, π/4); every other gain must be positive.
    """

    theta_star: float = math.pi / 6
    k_theta: float = 1.1**2
    k_omega_theta: float = 2 * 1 * 1.1
    k_psi: float = 1.2**2
    k_omega_psi: float = 2 * 0.8 * 1.2
    k_p: float = 1.5
    k_v: float = math.sqrt(2) * math.sqrt(1.5)
    s_p: float = 0.6
    s_v: float = 0.6
    beta: float = 0.1
    k_a: float = 3.0
    k_d: float = math.sqrt(2) * math.sqrt(3)
    k_Vp: float = 100.0
    k_Vd: float = 200.0
    k_r: float = 2.5  #: attitude loop (SPEC §8)

    def __post_init__(self):
        _check_real_fields(self)
        arr = validate_gains(np.array(astuple(self), dtype=float), type(self).__name__)
        arr.flags.writeable = False
        object.__setattr__(self, "_array", arr)

    def array(self) -> np.ndarray:
        """The gains as a float64 array in the order of :data:`GAIN_NAMES`."""
        return self._array.copy()


@dataclass(frozen=True)
class RejectionGains:
    """The gains of disturbance rejection (docs/math.md §12): the observer's and the integral alternative's.

    Design rule.  The observer puts each channel's estimation error at a quadruple pole ``−ω`` (discretely
    ``exp(−ω h)``), several times faster than the loop it serves and slower than what it cannot see: the
    sample rate, the sensor's latency and, on rigid vehicles, the inner attitude loop and the motors (1/τ_m =
    33 rad/s), through which every force of the law arrives late.  ``omega_p`` = 7 rad/s ≈ 6 √k_p for the
    load-velocity channels (the position loop's natural frequency √k_p = 1.22 rad/s), ``omega_a`` = 20 rad/s ≈
    7 times the angular laws' fastest (the cable angle's √(k_θ/(θ*(π/4 − θ*))) = 2.97 rad/s); ``ω h`` ≤ 0.2
    at 100 Hz and ``ω τ`` ≤ 0.1 for a 5 ms latency.  Measured on rigid vehicles with a 5 ms, 1 mm sensor
    (docs/study/monte_carlo.md): 20 rad/s on the load's channels diverges, and 10 rad/s saturates the
    rotors or loses the cable angle when the vehicles are up to 10 % lighter than the model (27 of 30
    runs in light turbulence, against 1 of 30 at 7 rad/s); 5 rad/s is steadier still and 35 % less accurate.
    ``warmup`` [s]: the law cancels ``w(t) d̂`` with a smooth ``w`` rising from 0 at the first sample to 1
    after ``warmup`` (``sim.rejection.warmup_weight``), while the observer's error from its zero start
    dies out (a high-gain observer's peaking: at 7 rad/s and 100 Hz its error on a step of d is 13 % of the
    step after 0.5 s and 4.9 % after 1 s); measured on rigid vehicles in light turbulence, without it 72 of 1,000 runs of the
    paper's scenario touched a rotor limit within their first 0.5 s.  0 cancels from the first sample.
    The law reads the observer's second derivative ŝ as it is (a low pass of it changed nothing at 7 rad/s;
    at 10 rad/s the raw ŝ excites the rigid vehicles' inner loop, one more reason for 7).  The integral
    alternative adds ``k_i_p ∫ e_p`` to the position loop (stable while ``k_i_p < k_p k_v``, Routh) and
    ``k_i_a`` times the integrals of θ − θ* and ψ to the
    angular laws.  ``d_max`` [m/s², rad/s²] bounds either estimate (about 2 g); the integrals stop while a
    thrust limit is active and on an axis whose error is beyond its loop's linear range (anti-windup).
    """

    omega_p: float = 7.0
    omega_a: float = 20.0
    warmup: float = 1.0
    k_i_p: float = 0.2
    k_i_a: float = 0.2
    d_max: float = 20.0

    def __post_init__(self):
        _check_real_fields(self)
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "warmup":
                if not (math.isfinite(v) and v >= 0):
                    raise ParameterError(f"RejectionGains.warmup must be a number of seconds >= 0; got {v!r}")
            elif not (math.isfinite(v) and v > 0):
                raise ParameterError(f"RejectionGains.{f.name} must be a positive number; got {v!r}")


for _cls, _names in ((Params, PARAM_NAMES), (Gains, GAIN_NAMES)):  # the fields follow the generated layout
    if tuple(f.name for f in fields(_cls)) != _names:
        raise ImportError(f"{_cls.__name__}'s fields are not the generated layout {_names}: rerun `make derive`")


def _check_real_fields(obj) -> None:
    for f in fields(obj):
        value = getattr(obj, f.name)
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise ParameterError(f"{type(obj).__name__}.{f.name} must be a real number; got {value!r}")
        try:
            float(value)
        except OverflowError:
            raise ParameterError(f"{type(obj).__name__}.{f.name} is an integer of {len(str(abs(int(value))))} "
                                 "digits: it does not fit in a float64 (largest ~1.8e308)") from None


def _check(ok: np.ndarray, values: np.ndarray, what: str, name: str) -> None:
    if not np.all(ok):
        index = first_index(~np.asarray(ok))
        value = values[index] if np.ndim(values) else values
        where = f" at batch index {index}" if index else ""
        raise ParameterError(f"{name}: {what}; got {float(value)!r}{where}")


# parameter and gain sets (their float64 bytes) already found valid: one set is checked once, not at
# every call of a kernel (a changed array has other bytes and is checked again)
_VALID: dict = {}
_VALID_GAINS: dict = {}


def _known(a, size: int, seen: dict) -> bool:
    return type(a) is np.ndarray and a.dtype == np.float64 and a.shape == (size,) and a.tobytes() in seen


def known_valid(a, kind: str) -> bool:
    """True when ``a`` is an exact float64 array of parameters (``kind`` "P") or gains ("gains")
    already found valid: the kernels' fast path skips checking it again."""
    if kind == "P":
        return _known(a, P_.size, _VALID)
    return _known(a, GAINS.size, _VALID_GAINS)


def _remember(a: np.ndarray, seen: dict) -> None:
    if len(seen) > 4096:  # bounded: a long sweep over many parameter sets does not grow it without end
        seen.clear()
    seen[a.tobytes()] = None


def validate_params(P, name: str = "P") -> np.ndarray:
    """Check a parameter array (..., 8) and return it as float64 (SPEC §1)."""
    if _known(P, P_.size, _VALID):
        return P
    P = as_real_array(P, name, P_.size)
    positive = [P_.m, P_.m1, P_.m2, P_.l1, P_.l2, P_.w1, P_.w2]
    if P.ndim == 1:
        values = P.tolist()
        if (min(values[j] for j in positive) > 0 and abs(values[P_.w1] + values[P_.w2] - 1) <= WEIGHT_TOL
                and values[P_.g] >= 0):
            _remember(P, _VALID)
            return P
    elif ((P[..., positive] > 0).all() and (np.abs(P[..., P_.w1] + P[..., P_.w2] - 1) <= WEIGHT_TOL).all()
          and (P[..., P_.g] >= 0).all()):
        return P  # the common case, in one pass; the checks below name what is wrong
    for j, what in ((P_.m, "mass"), (P_.m1, "mass"), (P_.m2, "mass"), (P_.l1, "cable length"), (P_.l2, "cable length"),
                    (P_.w1, "weight"), (P_.w2, "weight")):
        _check(P[..., j] > 0, P[..., j], f"{what} {PARAM_NAMES[j]} must be positive", name)
    s = P[..., P_.w1] + P[..., P_.w2]
    _check(np.abs(s - 1) <= WEIGHT_TOL, s, "w1 + w2 must be 1", name)
    _check(P[..., P_.g] >= 0, P[..., P_.g], "gravity g must be >= 0", name)
    return P


def validate_gains(G, name: str = "gains") -> np.ndarray:
    """Check a gain array (..., 15) and return it as float64 (SPEC §7)."""
    if _known(G, GAINS.size, _VALID_GAINS):
        return G
    G = as_real_array(G, name, GAINS.size)
    if (G > 0).all() and (G[..., GAINS.theta_star] < math.pi / 4).all():
        if G.shape == (GAINS.size,):
            _remember(G, _VALID_GAINS)
        return G
    th = G[..., GAINS.theta_star]
    _check((th > 0) & (th < math.pi / 4), th, "theta_star must lie in (0, pi/4)", name)
    for j, gain in enumerate(GAIN_NAMES):
        if j != GAINS.theta_star:
            _check(G[..., j] > 0, G[..., j], f"gain {gain} must be positive", name)
    return G


def param_array(P, name: str = "P") -> np.ndarray:
    """``Params`` or an array (..., 8) → validated float64 array (layout :data:`PARAM_NAMES`)."""
    if isinstance(P, Params):
        return P._array
    if isinstance(P, Gains):
        raise ShapeError(f"{name} must be Params or an array (..., 8); got Gains")
    return validate_params(P, name)


def gain_array(G, name: str = "gains") -> np.ndarray:
    """``Gains`` or an array (..., 15) → validated float64 array."""
    if isinstance(G, Gains):
        return G._array
    if isinstance(G, Params):
        raise ShapeError(f"{name} must be Gains or an array (..., 15); got Params")
    return validate_gains(G, name)
