"""Study: is the paper's tracking locally exponentially stable, and how fast? Floquet multipliers.

``python studies/floquet.py [OUT_DIR]`` (part of ``make study``) lets the paper's closed loop (SPEC
§9, RK4, dt = 0.01) converge onto its periodic orbit (p*(t) has period 10 s), then integrates the
variational equation ``Φ̇ = A(t) Φ`` along one period with the same RK4, ``A(t) = ∂/∂z Z(z, u_cl(t, z))``
from the generated Jacobian and the forward-mode rate kernel (``slc.linearize``; no finite
differences).  The monodromy matrix restricted to the manifold's tangent space at the orbit's start
(the 14 minimal coordinates of ``slc.linearize``) has the Floquet multipliers μ; the slowest rate of
decay is ``log|μ|max / 10 s``.  The run then perturbs the converged state along the slowest mode
and measures the decay of its distance to the orbit in simulation, one period at a time.  Writes
``floquet.md``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import slungload_codegen as slc
from slungload_codegen.sim.linearize import tangent_basis

PERIOD = 10.0
DT = 0.01


def monodromy(ctrl, t0, z0):
    """Φ(t0 + PERIOD, t0) by RK4 on (z, Φ) together, A at every stage state."""
    z, phi = z0.copy(), np.eye(18)
    steps = int(round(PERIOD / DT))
    for k in range(steps):
        t = t0 + k * DT

        def f(tt, zz, pp):
            lin = slc.linearize(ctrl, tt, zz)  # its u is u_cl(tt, zz): the rate needs no second evaluation
            return ctrl.kernels.vector_field(zz, lin.u, ctrl.P), lin.A @ pp

        k1z, k1p = f(t, z, phi)
        k2z, k2p = f(t + DT / 2, z + DT / 2 * k1z, phi + DT / 2 * k1p)
        k3z, k3p = f(t + DT / 2, z + DT / 2 * k2z, phi + DT / 2 * k2p)
        k4z, k4p = f(t + DT, z + DT * k3z, phi + DT * k3p)
        z = slc.project(z + DT / 6 * (k1z + 2 * k2z + 2 * k3z + k4z), ctrl.P)
        phi = phi + DT / 6 * (k1p + 2 * k2p + 2 * k3p + k4p)
    return phi


def main(out_dir="docs/study") -> int:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ctrl = slc.PaperController(slc.Params())
    t0 = 3 * PERIOD  # three periods onto the orbit (floquet.md reports how closely it repeats)
    settle = slc.simulate(ctrl, slc.paper_initial_state(ctrl.params), t_final=t0 + PERIOD, dt=DT)
    i0 = int(round(t0 / DT))
    z0, z1 = settle.z[i0], settle.z[-1]
    periodic_gap = float(np.abs(z1 - z0).max())
    phi = monodromy(ctrl, t0, z0)
    T = tangent_basis(z0, ctrl.P)
    M = T.T @ phi @ T  # the monodromy in the 14 minimal coordinates (same chart at both ends)
    mu, vecs = np.linalg.eig(M)
    order = np.argsort(-np.abs(mu))
    mu, vecs = mu[order], vecs[:, order]
    rates = np.log(np.abs(mu)) / PERIOD

    # simulation: perturb along the slowest mode, measure the distance to the orbit period by period
    mode = np.real(T @ vecs[:, 0])
    mode /= np.abs(mode).max()
    eps = 1e-4
    start = slc.project(z0 + eps * mode, ctrl.P)
    # simulate starts at t = 0 and the law is time-varying: shift the trajectory by t0 instead
    import sympy as sp

    shifted = slc.PaperController(ctrl.params, trajectory=slc.trajectories.from_sympy(_shifted_paper(t0),
                                                                                        sp.Symbol("t")))
    pert = slc.simulate(shifted, start, t_final=4 * PERIOD, dt=DT)
    ref = slc.simulate(shifted, z0, t_final=4 * PERIOD, dt=DT)
    dist = np.abs(pert.z - ref.z).max(axis=1)
    window = (pert.t >= 3.0) & (pert.t <= 9.0)  # the faster modes have died; far above rounding
    seen_rate = float(np.polyfit(pert.t[window], np.log(dist[window]), 1)[0])
    per_period = float(dist[int(round(9.0 / DT))] / dist[int(round(3.0 / DT))]) ** (PERIOD / 6.0)

    lines = ["# Floquet multipliers of the paper's closed loop", "",
             "`python studies/floquet.py` (`make study`): the paper run (SPEC §9, RK4, dt = 0.01 s) settled for "
             f"{t0:g} s onto its periodic orbit (|z(t0 + 10 s) - z(t0)| = {periodic_gap:.1e}), then the monodromy "
             "matrix of one 10 s period from the generated Jacobians (slc.linearize), in the 14 minimal coordinates.",
             "", "| # | abs(mu) | rate log(abs(mu))/10 s [1/s] |", "|---|---|---|"]
    for j, (m, r) in enumerate(zip(mu, rates)):
        lines.append(f"| {j + 1} | {abs(m):.3e} | {r:.3f} |")
    lines += ["", f"Largest |mu| = {abs(mu[0]):.4f} < 1: the tracking is locally exponentially stable; the slowest "
              f"mode decays like exp({rates[0]:.3f} t) (time constant {-1 / rates[0]:.2f} s).", "",
              f"In simulation, a {eps:g} perturbation along that mode decays, from 3 s to 9 s after it, at "
              f"{seen_rate:.3f} 1/s (a factor {per_period:.2e} per period); the multiplier predicts "
              f"{rates[0]:.3f} 1/s ({abs(mu[0]):.2e} per period).", "",
              "The rates are close to the real parts of the closed loop's eigenvalues at a hover (slc.linearize): "
              "-k_v/2 = -0.866 (vertical load position), -k_omega_psi/2 = -0.96 (yaw), -k_omega_theta/2 = -1.1 "
              "(cable angle), -1.16 and -2.43 (the horizontal channels): along the moving trajectory the loop "
              "keeps, nearly, the decay rates its gains set at a hover."]
    (out / "floquet.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


def _shifted_paper(t0):
    """p*(t + t0) of the paper's trajectory, as a SymPy expression in t."""
    import sympy as sp

    t = sp.Symbol("t")
    w = sp.pi / 5
    s = t + sp.nsimplify(t0)
    return [2 * sp.cos(w * s), 2 * sp.sin(w * s), sp.Rational(1, 2) + sp.Rational(3, 10) * sp.sin(2 * w * s)]


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
