"""SymForce written the way its users would write this model: from the math (docs/math.md), not
from our derived expressions, and emitted with SymForce's own C++ code generator.

Z(z, u) (SPEC §2: the tensions by SymForce's symbolic 2x2 solve) and R = A_R + B_R u (SPEC §5:
N, n_N, θ, ψ differentiated along ż = Z(z, u) by SymForce's ``jacobian`` times ż, the affine split
by substitution and ``jacobian`` in u).  SymForce's C++ takes and returns Eigen matrices; the
wrappers pass our flat arrays as Eigen matrices without a copy.  It is optional (``pip install
symforce``); :func:`available` says whether it is there, and the C++ compiles against the Eigen
headers that CasADi's wheel carries.  Nothing here comes from ``derive/`` or ``generated/``:
:func:`check` compares the results with our kernels.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

SYMFORCE_KERNELS = ("vector_field", "R_affine")
# kernel -> (SymForce function name (its C++ is the CamelCase of it), inputs, outputs (name, rows, cols))
_SIGNATURES = {
    "vector_field": ("sf_vector_field", ("z", "u", "P"), (("zdot", 18, 1),)),
    "R_affine": ("sf_r_affine", ("z", "P"), (("A_R", 8, 1), ("B_R", 8, 6))),
}
_SIZES = {"z": 18, "u": 6, "P": 8}


def available() -> bool:
    try:
        import symforce  # noqa: F401
    except ImportError:
        return False
    return eigen_include() is not None


def eigen_include() -> Path | None:
    """Eigen's headers: those CasADi's wheel carries (SymForce's C++ includes <Eigen/Core>)."""
    try:
        import casadi
    except ImportError:
        return None
    path = Path(casadi.__file__).parent / "include" / "eigen3"
    return path if (path / "Eigen" / "Core").exists() else None


def version() -> str:
    import symforce

    return symforce.__version__


def _model():
    import symforce

    symforce.set_log_level("error")  # the epsilon warning: this model has no singularity to guard on Z~
    import symforce.symbolic as sf

    z, u, P = sf.Matrix(18, 1).symbolic("z"), sf.Matrix(6, 1).symbolic("u"), sf.Matrix(8, 1).symbolic("P")
    m, m1, m2, l1, l2, w1, w2, g = (P[i] for i in range(8))
    p, p1, p2, v, v1, v2 = (sf.V3(z[3 * i:3 * i + 3]) for i in range(6))
    u1, u2 = sf.V3(u[0:3]), sf.V3(u[3:6])
    e3 = sf.V3(0, 0, 1)
    n1, n2 = (p1 - p) / l1, (p2 - p) / l2
    c = n1.dot(n2)
    M = sf.Matrix22(m / m1 + 1, c, c, m / m2 + 1)
    rhs = sf.V2((m / m1) * n1.dot(u1) + m * (v1 - v).squared_norm() / l1,
                (m / m2) * n2.dot(u2) + m * (v2 - v).squared_norm() / l2)
    T = M.inv() * rhs
    a = (T[0] * n1 + T[1] * n2) / m - g * e3
    a1 = u1 / m1 - T[0] * n1 / m1 - g * e3
    a2 = u2 / m2 - T[1] * n2 / m2 - g * e3
    Z = sf.Matrix.block_matrix([[v], [v1], [v2], [a], [a1], [a2]])

    def along(f):  # d/dt f(z) along ż = Z(z, u)
        f = f if isinstance(f, sf.Matrix) else sf.Matrix([[f]])
        return f.jacobian(z) * Z

    N = w1 * n1 + w2 * n2
    N1, normN = along(N), N.norm()
    N2 = along(N1)
    nN = N / normN
    tauN = nN.cross(N2 / normN - 2 * nN.dot(N1) * N1 / normN**2)
    theta = sf.acos(c)
    d = n1 - n2
    psi = sf.atan2(2 * d[0] * d[1], d[0] ** 2 - d[1] ** 2) / 2
    R = sf.Matrix.block_matrix([[(T[0] * n1 + T[1] * n2) / m], [tauN], [along(along(theta))], [along(along(psi))]])
    A_R = R.subs({u[i]: 0 for i in range(6)})
    B_R = R.jacobian(u)
    return {"z": z, "u": u, "P": P, "vector_field": (Z,), "R_affine": (A_R, B_R)}


def generate(out_dir: Path) -> str:
    """SymForce's C++ of the kernels in ``out_dir`` and a C-callable wrapper source
    (``peer_<name>(const double **in, double **out)``, as the harness calls its peers)."""
    from symforce.codegen import Codegen, CppConfig
    from symforce.values import Values

    s = _model()
    wrappers = ["#include <Eigen/Core>"]
    for name in SYMFORCE_KERNELS:
        fn, ins, outs = _SIGNATURES[name]
        cg = Codegen(inputs=Values(**{n: s[n] for n in ins}),
                     outputs=Values(**{o: e for (o, _, _), e in zip(outs, s[name])}),
                     config=CppConfig(), name=fn)
        data = cg.generate_function(output_dir=str(out_dir), skip_directory_nesting=True)
        header = next(f for f in data.generated_files if str(f).endswith(".h"))
        wrappers.append(f'#include "{header}"')
    wrappers.append('extern "C" {')
    for name in SYMFORCE_KERNELS:
        fn, ins, outs = _SIGNATURES[name]
        # Eigen matrices of doubles are their entries, column-major: our flat inputs are vectors
        # (no copy); B_R comes back column-major and is read as such by check()
        args = [f"*reinterpret_cast<const Eigen::Matrix<double, {_SIZES[n]}, 1> *>(in[{i}])"
                for i, n in enumerate(ins)]
        args += [f"reinterpret_cast<Eigen::Matrix<double, {r}, {c}> *>(out[{k}])" for k, (_, r, c) in enumerate(outs)]
        camel = "".join(w.capitalize() for w in fn.split("_"))
        wrappers.append(f"void peer_{name}(const double **in, double **out) {{ sym::{camel}<double>({', '.join(args)}); }}")
    wrappers.append("}")
    return "\n".join(wrappers) + "\n"


def compile_object(out_dir: Path, cxxflags) -> Path:
    """The wrappers and SymForce's C++ compiled to one object file."""
    src = out_dir / "symforce_peers.cpp"
    src.write_text(generate(out_dir))
    obj = out_dir / "symforce_peers.o"
    cmd = ["c++", *cxxflags, "-std=c++14", f"-I{eigen_include()}", f"-I{out_dir}", "-c", str(src), "-o", str(obj)]
    build = subprocess.run(cmd, capture_output=True, text=True)
    if build.returncode != 0:
        raise RuntimeError(f"compiling SymForce's C++ failed:\n{build.stderr[-3000:]}")
    return obj


def check(kernels, z, u, P) -> float:
    """The largest relative difference between SymForce's port (evaluated symbolically) and our kernels."""
    s = _model()
    values = {**{s["z"][i]: z[i] for i in range(18)}, **{s["u"][i]: u[i] for i in range(6)},
              **{s["P"][i]: P[i] for i in range(8)}}
    worst = 0.0
    for name, args in (("vector_field", (z, u, P)), ("R_affine", (z, P))):
        ours = getattr(kernels, name)(*args)
        ours = ours if isinstance(ours, tuple) else (ours,)
        for a, e in zip(ours, s[name]):
            b = np.array(e.subs(values).evalf().to_numpy(), dtype=float).reshape(a.shape)
            worst = max(worst, float(np.abs(a - b).max() / (1 + np.abs(a).max())))
    return worst


if __name__ == "__main__":
    sys.path[:0] = [str(Path(__file__).resolve().parent.parent)]
    import slungload_codegen as slc

    k = slc.load_kernels("c")
    print("SymForce", version(), "agrees with ours to",
          check(k, slc.paper_initial_state(), np.array([0.3, -0.2, 20, 0.1, 0.2, 30]), slc.Params().array()))
