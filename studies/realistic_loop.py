"""Study: the paper's controller in a realistic loop, on the MuJoCo engine.

``python studies/realistic_loop.py [OUT_DIR]`` (``make study`` runs it into docs/study/) runs the
paper's scenario (SPEC §9, 10 s) five ways and writes ``realistic_loop.png``,
``realistic_gust.png`` and ``realistic_loop.md``:

* ideal: continuous feedback on our model (RK4, 10 ms);
* sampled: a 100 Hz zero-order hold on our model (0.1 ms RK4 substeps);
* MuJoCo, point masses: the same 100 Hz hold on the engine, vehicles driven by the forces u_i;
* MuJoCo, rigid bodies: quadrotors with thrust along body z and an inner 1 kHz attitude loop,
  flown by the attitude controller (SPEC §8) at 100 Hz;
* the attitude controller on our model, sampled at 100 Hz (the rigid bodies' ideal);
* a gust: 6 N upwards on the load for 0.3 s from t = 4 s (more than its weight) on the MuJoCo
  point-mass plant, where the cables go slack and re-tighten; on our model with taut cables it ends
  the run, with hybrid cables (SPEC §11) they go slack and re-tighten as on MuJoCo.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import slungload_codegen as slc
from slungload_codegen.layout import X, Z
from slungload_codegen.outputs.plots import _plt

RATE = 100.0
GUST = dict(force=(0.0, 0.0, 6.0), start=4.0, duration=0.3)


def runs():
    P = slc.Params()
    ctrl, att = slc.PaperController(P), slc.AttitudeController(P)
    z0, zbar0 = slc.paper_initial_state(P), slc.paper_initial_state(P, attitude=True)
    gust = slc.gust(**GUST)
    return ctrl, {
        "ideal (continuous, our model)": slc.simulate(ctrl, z0, t_final=10.0),
        "sampled 100 Hz (our model)": slc.simulate(ctrl, z0, t_final=10.0, control_rate=RATE, substeps=100),
        "MuJoCo point masses, 100 Hz": slc.simulate(ctrl, z0, t_final=10.0, control_rate=RATE,
                                                    plant=slc.MujocoPlant()),
        "attitude loop, sampled 100 Hz (our model)": slc.simulate(att, zbar0, t_final=10.0, control_rate=RATE,
                                                                  substeps=100),
        "MuJoCo rigid quadrotors, 100 Hz": slc.simulate(att, zbar0, t_final=10.0, control_rate=RATE,
                                                        plant=slc.MujocoPlant(vehicles="rigid")),
        "gust on MuJoCo point masses": slc.simulate(slc.PaperController(P, off_manifold="project"), z0,
                                                    t_final=10.0, control_rate=RATE, plant=slc.MujocoPlant(force=gust)),
        "gust on our model": slc.simulate(ctrl, z0, t_final=10.0, control_rate=RATE, substeps=100,
                                          plant=slc.Plant(force=gust)),
        "gust on our model, hybrid cables": slc.simulate(slc.PaperController(P, off_manifold="project"), z0,
                                                         t_final=10.0, control_rate=RATE,
                                                         plant=slc.Plant(force=gust, cables="hybrid")),
    }


def row(name, res, ctrl):
    err = np.linalg.norm(res.z[:, Z.p] - ctrl.trajectory.position(res.t), axis=1)
    gamma = getattr(res, "gamma", None)
    slack = res.slack
    return {
        "run": name, "status": str(res.status),
        "final_error_cm": 100 * err[-1], "theta_deg": np.degrees(res.x[-1, X.theta]),
        "psi_deg": np.degrees(res.x[-1, X.psi]), "min_tension_N": float(res.tensions.min()),
        "max_gamma_after_3s_deg": float(np.degrees(gamma[res.t >= 3.0]).max()) if gamma is not None else None,
        "slack": "–" if slack is None else (f"{len(slack)} intervals, {min(s.start for s in slack):.2f}–"
                                            f"{max(s.end for s in slack):.2f} s, worst "
                                            f"{100 * max(s.max_shortening for s in slack):.2f} cm" if slack else "none"),
        "wall_s": res.wall_time,
    }


def main(out_dir="docs/study") -> int:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ctrl, results = runs()
    rows = [row(name, res, ctrl) for name, res in results.items()]

    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for j, (name, res) in enumerate(list(results.items())[:5]):
        err = np.linalg.norm(res.z[:, Z.p] - ctrl.trajectory.position(res.t), axis=1)
        style = dict(ls="--", lw=2.5) if j == 1 else dict(lw=1.2)  # under MuJoCo's point masses (they agree)
        axes[0].semilogy(res.t, 100 * np.maximum(err, 1e-6), label=name, **style)
        axes[1].plot(res.t, np.degrees(res.x[:, X.psi]), label=name, **style)
    axes[0].set(xlabel="t [s]", ylabel="|p − p*| [cm]", title="position error")
    axes[1].set(xlabel="t [s]", ylabel="ψ [deg]", title="yaw of the cable plane", ylim=(-5, 60))
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "realistic_loop.png", dpi=120)
    plt.close(fig)

    res, ours = results["gust on MuJoCo point masses"], results["gust on our model"]
    hybrid = results["gust on our model, hybrid cables"]
    calm = results["MuJoCo point masses, 100 Hz"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    dev = np.linalg.norm(res.z[:, Z.p] - calm.z[:, Z.p], axis=1)
    axes[0].plot(res.t, 100 * dev, label="MuJoCo (slack-capable cables)")
    axes[0].plot(hybrid.t, 100 * np.linalg.norm(hybrid.z[:, Z.p] - calm.z[:, Z.p], axis=1), ls="--",
                 label="our model, hybrid cables")
    axes[0].axvline(ours.status.time, color="k", ls=":", label=f"our model, taut cables, stops: {ours.status.code.value}")
    axes[1].plot(res.t, res.tensions[:, 0], label="T1")
    axes[1].plot(res.t, res.tensions[:, 1], label="T2")
    axes[1].plot(hybrid.t, hybrid.tensions[:, 0], "k:", lw=0.8, label="T1, T2 hybrid model")
    axes[1].plot(hybrid.t, hybrid.tensions[:, 1], "k:", lw=0.8)
    for ax in axes:
        for s in res.slack:
            ax.axvspan(s.start, s.end, color=("C3" if s.cable == 1 else "C4"), alpha=0.25, lw=0)
        ax.axvspan(GUST["start"], GUST["start"] + GUST["duration"], color="0.8", alpha=0.4, lw=0, zorder=0)
        ax.set_xlim(3, 8)
    axes[0].set(xlabel="t [s]", ylabel="load displaced by the gust [cm]",
                title="6 N gust on the load, 4.0–4.3 s (grey): |p − p without gust|")
    axes[1].set(xlabel="t [s]", ylabel="tension [N] (engine)", title="tensions; shaded: cable 1 / 2 slack")
    axes[0].legend(fontsize=8)
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "realistic_gust.png", dpi=120)
    plt.close(fig)

    def fmt(v, spec):
        return "–" if v is None else format(v, spec)

    lines = ["# The controller in a realistic loop (studies/realistic_loop.py)", "",
             f"Paper scenario, 10 s, controller at {RATE:g} Hz (zero-order hold) unless continuous; MuJoCo "
             f"{slc.sim.mujoco.MUJOCO_VERSION}, RK4 at 0.1 ms, cables as tendons [0, l_i]. Gust: "
             f"{GUST['force'][2]:g} N up on the load for {GUST['duration']:g} s from t = {GUST['start']:g} s.", "",
             "| run | status | final error [cm] | θ(10 s) [deg] | ψ(10 s) [deg] | min tension [N] | "
             "max γ after 3 s [deg] | slack | wall [s] |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['run']} | {r['status']} | {r['final_error_cm']:.3f} | {r['theta_deg']:.3f} | "
                     f"{r['psi_deg']:.4f} | {r['min_tension_N']:.3f} | {fmt(r['max_gamma_after_3s_deg'], '.3f')} | "
                     f"{r['slack']} | {r['wall_s']:.2f} |")
    (out / "realistic_loop.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
