"""Bad input raises the documented error, with a message that names the argument."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import slungload_codegen as slc

P = slc.Params()
Z0 = slc.paper_initial_state(P)
U0 = np.array([0.0, 0.0, 20.0, 0.0, 0.0, 30.0])


def test_wrong_shapes(kernels):
    with pytest.raises(slc.ShapeError, match=r"z is expected to have shape \(\.\.\., 18\); got \(17,\)"):
        kernels.tensions(Z0[:17], U0, P)
    with pytest.raises(slc.ShapeError, match=r"u is expected to have shape \(\.\.\., 6\); got \(\)"):
        kernels.tensions(Z0, 3.0, P)
    with pytest.raises(slc.ShapeError, match=r"P is expected to have shape \(\.\.\., 8\); got \(7,\)"):
        kernels.tensions(Z0, U0, P.array()[:7])
    with pytest.raises(slc.ShapeError, match=r"batch shapes do not broadcast: z \(3,\), u \(4,\)"):
        kernels.tensions(np.tile(Z0, (3, 1)), np.tile(U0, (4, 1)), P)
    with pytest.raises(slc.ShapeError, match="not a rectangular array"):
        kernels.tensions([[1.0] * 18, [1.0] * 17], U0, P)
    with pytest.raises(TypeError, match=r"tensions\(\) takes 3 arguments \(z, u, P\); got 2"):
        kernels.tensions(Z0, U0)


def test_wrong_dtypes(kernels):
    with pytest.raises(slc.DTypeError, match="u must be real numbers; got dtype complex128"):
        kernels.tensions(Z0, U0 + 0j, P)
    with pytest.raises(slc.DTypeError, match="z must be real numbers; got dtype <U"):
        kernels.tensions(["a"] * 18, U0, P)
    with pytest.raises(slc.DTypeError, match="z must be real numbers; got dtype bool"):
        kernels.tensions(np.ones(18, bool), U0, P)
    with pytest.raises(slc.DTypeError, match="z must be real numbers; got dtype object"):
        kernels.tensions(np.array([None] * 18), U0, P)
    # integers, float32 and lists are converted
    a = kernels.tensions(list(Z0), U0.astype(np.float32), P)
    b = kernels.tensions(Z0, U0.astype(np.float32).astype(float), P)
    assert np.array_equal(a, b)
    assert kernels.tensions(Z0, np.array([0, 0, 20, 0, 0, 30]), P).dtype == np.float64


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_inputs(kernels, bad):
    z = Z0.copy()
    z[3] = bad
    with pytest.raises(slc.NonFiniteError, match=r"z holds a non-finite value \(.*\) at index \(3,\)"):
        kernels.state_transform(z, P)


def test_parameter_constraints(kernels):
    Pa = P.array()
    for j, msg in ((0, "mass m must be positive"), (3, "cable length l1 must be positive"),
                   (5, "weight w1 must be positive")):
        bad = Pa.copy()
        bad[j] = -0.1
        with pytest.raises(slc.ParameterError, match=msg):
            kernels.tensions(Z0, U0, bad)
    bad = Pa.copy()
    bad[5] = 0.5
    with pytest.raises(slc.ParameterError, match=r"w1 \+ w2 must be 1; got 1\.1"):
        kernels.tensions(Z0, U0, bad)
    with pytest.raises(slc.ParameterError, match=r"P: mass m2 must be positive; got -1\.0 at batch index \(1,\)"):
        kernels.tensions(Z0, U0, np.stack([Pa, np.where(np.arange(8) == 2, -1.0, Pa)]))
    with pytest.raises(slc.ParameterError, match="Params: mass m must be positive"):
        slc.Params(m=0)
    with pytest.raises(slc.ParameterError, match="Params.l1 must be a real number; got 'long'"):
        slc.Params(l1="long")
    with pytest.raises(slc.ParameterError, match=r"w1 \+ w2 must be 1"):
        slc.Params(w1=0.5)
    with pytest.raises(slc.ParameterError, match=r"theta_star must lie in \(0, pi/4\)"):
        slc.Gains(theta_star=1.0)
    with pytest.raises(slc.ParameterError, match="gain k_p must be positive"):
        slc.Gains(k_p=-1)
    with pytest.raises(slc.ShapeError, match="P must be Params or an array"):
        kernels.tensions(Z0, U0, slc.Gains())


def _state(n1, n2, l1=P.l1, l2=P.l2):
    z = np.zeros(18)
    n1, n2 = np.asarray(n1, float), np.asarray(n2, float)
    z[3:6] = l1 * n1 / np.linalg.norm(n1)
    z[6:9] = l2 * n2 / np.linalg.norm(n2)
    return z


def test_check_state_names_the_violated_condition():
    slc.check_state(Z0, P)
    z = Z0.copy()
    z[3:6] *= 1.04
    with pytest.raises(slc.DomainError, match=r"off the constraint manifold: \|p1 - p\| = 0\.52, expected l1 = 0\.5"):
        slc.check_state(z, P)
    z = Z0.copy()
    z[12:15] = z[3:6]  # vehicle 1 moving along its cable
    with pytest.raises(slc.DomainError, match=r"\(v1 - v\)\.\(p1 - p\) = .*, expected 0"):
        slc.check_state(z, P)
    with pytest.raises(slc.DomainError, match=r"theta = 1\.751 rad is outside \(0, pi/4\)"):
        slc.check_state(_state([0.6, 0.1, 0.5], [-0.6, 0, 0.5]), P)
    with pytest.raises(slc.DomainError, match=r"\|delta\| = .*: .*psi is undefined"):
        slc.check_state(_state([0.1, 0.1, 1], [0.1, 0.1, 1]), P)
    with pytest.raises(slc.DomainError, match=r"n2\.e3 = -0\.0287.*cable 2 must point up"):
        slc.check_state(_state([1, 0.0, 0.05], [1, 0.3, -0.03]), P)
    with pytest.raises(slc.DomainError, match=r"at batch index \(1,\)"):
        slc.check_state(np.stack([Z0, _state([0.6, 0.1, 0.5], [-0.6, 0, 0.5])]), P)
    assert slc.check_state(np.stack([Z0, Z0]), P).shape == (2, 18)


def test_kernels_outside_the_domain_raise_instead_of_returning_nan(kernels):
    z = _state([0.1, 0.1, 1], [0.1, 0.1, 1.0])  # cables on top of each other: θ = 0, ψ undefined
    with pytest.raises(slc.DomainError, match=r"input_transform: z is outside the domain Z~: \|delta\| = "):
        kernels.input_transform(z, np.ones(6), P)
    with pytest.raises(slc.DomainError, match=r"psi_flow: .*\|delta\|"):
        kernels.psi_flow(z, P)


def test_the_least_squares_solve_reports_a_singular_B_R(kernels):
    """Below the Python checks, the kernel itself reports failure (a status), never returns garbage."""
    Pe = P.array()
    Pe[4] = Pe[3]  # equal cables, so n1 == n2 exactly: B_R is not finite
    z = _state([0.1, 0.1, 1], [0.1, 0.1, 1.0], Pe[3], Pe[4])
    args = [np.ascontiguousarray(a, dtype=float) for a in (z, np.ones(6), Pe)]
    with pytest.raises(slc.DomainError, match="input_transform: z is outside the domain Z~"):
        kernels.input_transform.unchecked(*args)
    # and where the domain holds but B_R is not finite (here: a NaN parameter), the solve says so
    bad = args[2].copy()
    bad[0] = np.nan
    with pytest.raises(slc.SingularTransformError, match="B_R is rank-deficient or not finite"):
        kernels.input_transform.unchecked(Z0.copy(), args[1], bad)


def test_unknown_backend():
    with pytest.raises(ValueError, match=r"backend must be one of \('c', 'numpy'\); got 'fortran'"):
        slc.load_kernels("fortran")


def test_without_a_c_compiler_the_c_backend_says_so_and_numpy_works(tmp_path):
    code = (
        "import slungload_codegen as slc\n"
        "try:\n"
        "    slc.load_kernels('c')\n"
        "except slc.CompilerError as e:\n"
        "    print('CompilerError:', e)\n"
        "k = slc.load_kernels('numpy')\n"
        "print('numpy ok', k.tensions(slc.paper_initial_state(), [0, 0, 20, 0, 0, 30], slc.Params()).shape)\n"
    )
    env = dict(os.environ, CC="definitely-not-a-compiler", SLUNGLOAD_CACHE_DIR=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         cwd=Path(__file__).parent, check=True).stdout
    assert "CompilerError: the C backend needs a C compiler, and none was found" in out
    assert "load_kernels('numpy') or PaperController(..., backend='numpy')" in out
    assert "numpy ok (2,)" in out
