"""Shared fixtures and hypothesis strategies.

Valid states are drawn in the transformed coordinates x ∈ X̃ and mapped through
h (SPEC §6), so every drawn z lies on the manifold and in Z̃; parameters are
drawn from physically sensible ranges.
"""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

sys.path.insert(0, os.path.dirname(__file__))

import slungload_codegen as slc  # noqa: E402

# tools/seeds.py (make seeds) raises the examples per test through this variable, to look for flakes
EXAMPLES = int(os.environ.get("SLUNGLOAD_HYPOTHESIS_EXAMPLES", "40"))
settings.register_profile(
    "default", deadline=None, max_examples=EXAMPLES, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("ci", deadline=None, max_examples=40, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else "default")

PAPER_P = slc.Params().array()


@pytest.fixture(scope="session")
def knp():
    return slc.load_kernels("numpy")


@pytest.fixture(scope="session")
def kc():
    return slc.load_kernels("c")


@pytest.fixture(scope="session", params=["numpy", "c"])
def kernels(request):
    return slc.load_kernels(request.param)


def unit(a, b):
    """Unit vector with polar angle a from e3 and azimuth b."""
    return np.array([np.sin(a) * np.cos(b), np.sin(a) * np.sin(b), np.cos(a)])


@st.composite
def params(draw):
    w1 = draw(st.floats(0.2, 0.8))
    return np.array([
        draw(st.floats(0.1, 2.0)),  # m
        draw(st.floats(0.5, 3.0)),  # m1
        draw(st.floats(0.5, 3.0)),  # m2
        draw(st.floats(0.3, 1.5)),  # l1
        draw(st.floats(0.3, 1.5)),  # l2
        w1,
        1.0 - w1,
        draw(st.sampled_from([9.81, 3.7, 12.0])),
    ])


@st.composite
def transformed_states(draw, theta=(0.08, np.pi / 4 - 0.05), psi=(-np.pi / 2 + 0.1, np.pi / 2 - 0.1)):
    """x = (p, v, n, ω, θ, ω_θ, ψ, ω_ψ) in X̃ with ω ⊥ n."""
    f = lambda lo, hi: draw(st.floats(lo, hi))  # noqa: E731
    p = np.array([f(-3, 3) for _ in range(3)])
    v = np.array([f(-2, 2) for _ in range(3)])
    n = unit(f(0, 0.6), f(-np.pi, np.pi))
    w = np.array([f(-1.5, 1.5) for _ in range(3)])
    w -= n * (n @ w)
    return np.concatenate([p, v, n, w, [f(*theta), f(-1, 1), f(*psi), f(-1, 1)]])


@st.composite
def states(draw, paper_params=False):
    """(z, P) with z = h(x) on the manifold and in Z̃."""
    P = PAPER_P.copy() if paper_params else draw(params())
    x = draw(transformed_states())
    z = slc.load_kernels("numpy").state_transform_inverse(x, P)
    return z, P


INPUTS = st.lists(st.floats(-30, 30), min_size=6, max_size=6).map(np.array)  # u or ν


def rel_err(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))
