"""Finite differences that carry their own error estimate.

Every property test that compares an exact derivative (a derived kernel) with a finite difference
takes its tolerance from here, not from a constant: a fixed bound is wrong for the draws where the
function's higher derivatives are large (near the domain's edges, or where the commanded rates
are), and then a test fails at random (issue 38: u̇_cl's reference off by 1.6e-6 at rates ~950).

A central difference ``D(h) = (f(h) − f(−h)) / 2h`` errs by ``c₂h² + c₄h⁴ + …``; one Richardson step
``R(h) = (4 D(h/2) − D(h)) / 3`` removes the ``h²`` term, so ``R(h) − exact ≈ c h⁴``.  The value
returned is ``R(h/2)`` and its truncation bound is ``|R(h) − R(h/2)|``: in the asymptotic range that
is ``15/16`` of ``R(h)``'s error, i.e. 15 times ``R(h/2)``'s own, so the bound holds with room where
the truncation is smooth, and it grows exactly where the function does what a fixed constant missed.

To it is added the differences' rounding.  Each value of ``f`` errs by at most ``δ``: four times the
noise of ``f`` measured at seven points ``1e-4 h`` apart (:func:`noise`, Moré & Wild's ECnoise), and
never less than ``ULPS · ε`` of the values' scale (1 at least: the states are O(1), so a value near 0
still carries an absolute rounding).  A central difference at ``h`` divides ``2δ`` by ``2h`` (``4δ``
by ``h²`` for the second difference), so with the Richardson weights ``R(h/2)`` carries at most
``(4·4 + 2)/3 = 6`` units of ``δ/h`` (``(4·64 + 16)/3 < 91`` units of ``δ/h²``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

EPS = float(np.finfo(float).eps)
ULPS = 64  # the floor of a value's rounding, in units of ε of its scale
PROBE = 1e-4  # the noise probe's spacing, in units of h: there the smooth part's third differences vanish


@dataclass(frozen=True)
class Estimate:
    """A finite-difference derivative ``value`` and a bound ``error`` on ``|value − exact|`` (max norm)."""

    value: np.ndarray
    error: float

    def check(self, exact, rounding: float = ULPS * EPS) -> tuple[bool, str]:
        """Whether ``exact`` (the derivative under test) is within the bound, and a message saying by how much.

        ``rounding`` is the relative accuracy of ``exact`` itself (its own evaluation's rounding)."""
        exact = np.asarray(exact, float)
        gap = float(np.max(np.abs(exact - self.value), initial=0.0))
        bound = self.error + rounding * max(1.0, float(np.max(np.abs(exact), initial=0.0)))
        return gap <= bound, f"|exact − finite difference| = {gap:.3g} > the difference's error bound {bound:.3g}"


def _largest(values) -> float:
    return max(float(np.max(np.abs(v), initial=0.0)) for v in values)


def noise(values: np.ndarray) -> float:
    """The evaluation noise (standard deviation) of ``f`` from its values at 7 equispaced points so
    close that its smooth part's third differences vanish: for independent errors of deviation σ,
    ``E[(Δ³f)²] = 20 σ²`` (ECnoise at order 3).  The largest over ``f``'s entries."""
    d3 = np.diff(values.reshape(len(values), -1), 3, axis=0)
    return float(np.sqrt(np.mean(d3**2, axis=0) / 20).max(initial=0.0))


def _richardson(f, h, difference, rounding_units):
    """``difference`` at h, h/2, h/4 combined (module docstring); ``f`` may return a tuple of arrays,
    and then one Estimate per entry is returned."""
    steps = (0.0, h, -h, h / 2, -h / 2, h / 4, -h / 4)
    probes = tuple(k * PROBE * h for k in range(1, 7))
    raw = {s: f(s) for s in steps + probes}
    many = isinstance(raw[0.0], tuple | list)
    out = []
    for i in range(len(raw[0.0]) if many else 1):
        values = {s: np.asarray(v[i] if many else v, float) for s, v in raw.items()}
        R1 = (4 * difference(values, h / 2) - difference(values, h)) / 3
        R2 = (4 * difference(values, h / 4) - difference(values, h / 2)) / 3
        sigma = noise(np.stack([values[0.0]] + [values[s] for s in probes]))
        delta = max(4 * sigma, ULPS * EPS * max(1.0, _largest(values.values())))
        out.append(Estimate(R2, float(np.max(np.abs(R1 - R2), initial=0.0)) + rounding_units * delta))
    return out if many else out[0]


def derivative(f, h: float):
    """d/ds f(s) at s = 0, as ``R(h/2)`` with the bound ``|R(h) − R(h/2)|`` plus rounding (module docstring).

    ``f`` returns an array, or a tuple of arrays (then a list of Estimates, one per entry)."""
    return _richardson(f, h, lambda v, s: (v[s] - v[-s]) / (2 * s), 6 / h)


def second_derivative(f, h: float):
    """d²/ds² f(s) at s = 0 from the second central difference, with one Richardson step (as above)."""
    return _richardson(f, h, lambda v, s: (v[s] - 2 * v[0.0] + v[-s]) / (s * s), 91 / h**2)


def assert_agrees(exact, estimate: Estimate, rounding: float = ULPS * EPS, what: str = ""):
    """``exact`` within ``estimate``'s own error bound (see :meth:`Estimate.check`)."""
    ok, message = estimate.check(exact, rounding)
    assert ok, f"{what}: {message}" if what else message
