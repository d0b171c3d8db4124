"""Study: which gusts does the loop ride out when the cables may go slack?

``python studies/hybrid_gusts.py [OUT_DIR] [N]`` (``make study`` runs it into docs/study/) flies the
paper's scenario at 100 Hz (1 ms plant steps, RK4) on our model with hybrid cables
(``Plant(cables="hybrid")``, inelastic re-tightenings, SPEC §11) through an
upward gust on the load, F_z from 0 to 20 N for 0.02 to 1 s from t = 4 s: N x N runs (default 20 x 20
= 400) in the C stepper, one per gust.  Each run ends in one of:

* ``recovers``: it completes, both cables taut at 10 s and the load within 2 cm of p*;
* ``not_recovered``: it completes, both cables taut, but further than 2 cm;
* ``stays_slack``: it completes with a cable still slack at 10 s;
* ``left_domain`` (or another stop): the measured state left Z~, so u_cl is undefined there.

It writes ``hybrid_gusts.png`` (the outcome map, and the worst shortening and largest re-tightening
impulse over the map) and ``hybrid_gusts.md`` (the counts and the time per run, measured here).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

import slungload_codegen as slc
from slungload_codegen.layout import Z
from slungload_codegen.outputs.plots import _plt
from slungload_codegen.sim.mujoco import mujoco_available

OUTCOMES = ("recovers", "not_recovered", "stays_slack", "left_domain", "other")
COLOURS = ("#2a9d8f", "#e9c46a", "#9b5de5", "#e76f51", "#6c757d")
TOL = 0.02  # [m] the paper's tracking claim


def run(ctrl, z0, force: float, duration: float) -> dict:
    plant = slc.Plant(force=slc.gust((0.0, 0.0, force), 4.0, duration), cables="hybrid")
    res = slc.simulate(ctrl, z0, t_final=10.0, control_rate=100, plant=plant)
    n = len(res.t)
    err = float(np.linalg.norm(res.z[-1, Z.p] - ctrl.trajectory.position(res.t[-1]))) if n else np.nan
    open_at_end = any(s.end is None for s in res.slack)
    if res.status.ok:
        outcome = "stays_slack" if open_at_end else ("recovers" if err < TOL else "not_recovered")
    else:
        outcome = "left_domain" if res.status.code.value == "left_domain" else "other"
    return {"force": force, "duration": duration, "outcome": outcome, "final_error": err, "wall": res.wall_time,
            "max_shortening": max((s.max_shortening for s in res.slack), default=0.0),
            "max_impulse": max((r.impulse for r in res.retightenings), default=0.0),
            "retightenings": len(res.retightenings), "status": str(res.status)}


STICK_SPEEDS = (1e-1, 1e-2, 1e-3, 1e-4, 1e-5)


def stick_rule(ctrl, z0) -> list[str]:
    """The re-tightening rule's effect on the README's gust (6 N up, 4.0-4.3 s), and MuJoCo beside it."""
    gust = slc.gust((0.0, 0.0, 6.0), 4.0, 0.3)
    lines = ["| stick speed [m/s] | re-tightenings | both taut again [s] | worst shortening [cm] | final error [cm] |",
             "|---|---|---|---|---|"]
    plants = [(f"{s:g}" + (" (default)" if s == slc.Plant().stick_speed else ""),
               slc.Plant(force=gust, cables="hybrid", stick_speed=s)) for s in STICK_SPEEDS]
    if mujoco_available():
        plants.append(("MuJoCo, stiff tendons (0.1 ms)", slc.MujocoPlant(force=gust)))
    for label, plant in plants:
        res = slc.simulate(ctrl, z0, t_final=10.0, control_rate=100, plant=plant)
        ends = [s.end for s in res.slack]
        count = "" if res.retightenings is None else str(len(res.retightenings))
        lines.append(f"| {label} | {count} | {max(ends):.4f} | {100 * max(s.max_shortening for s in res.slack):.4f} | "
                     f"{100 * np.linalg.norm(res.z[-1, Z.p] - ctrl.trajectory.position(res.t[-1])):.5f} |")
    return lines


def main(out_dir="docs/study", n=20) -> int:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ctrl = slc.PaperController(slc.Params(), off_manifold="project")
    z0 = slc.paper_initial_state(ctrl.params)
    forces, durations = np.linspace(0.0, 20.0, n), np.linspace(0.02, 1.0, n)
    start, cpu = time.perf_counter(), time.process_time()
    rows = [run(ctrl, z0, float(f), float(d)) for d in durations for f in forces]
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    counts = {o: sum(r["outcome"] == o for r in rows) for o in OUTCOMES}

    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(14.0, 4.2))
    code = np.array([OUTCOMES.index(r["outcome"]) for r in rows]).reshape(n, n)
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch
    extent = (forces[0], forces[-1], durations[0], durations[-1])
    axes[0].imshow(code, origin="lower", aspect="auto", extent=extent, cmap=ListedColormap(COLOURS),
                   vmin=-0.5, vmax=len(OUTCOMES) - 0.5, interpolation="nearest")
    axes[0].legend(handles=[Patch(color=c, label=f"{o} ({counts[o]})") for o, c in zip(OUTCOMES, COLOURS)
                            if counts[o]], loc="upper right", fontsize=8)
    axes[0].set_title("outcome")
    for ax, key, label, scale in ((axes[1], "max_shortening", "worst shortening [cm]", 100.0),
                                  (axes[2], "max_impulse", "largest re-tightening impulse [N s]", 1.0)):
        im = ax.imshow(scale * np.array([r[key] for r in rows]).reshape(n, n), origin="lower", aspect="auto",
                       extent=extent, interpolation="nearest")
        fig.colorbar(im, ax=ax, label=label)
        ax.set_title(label)
    for ax in axes:
        ax.set_xlabel("upward gust on the load $F_z$ [N]")
        ax.set_ylabel("gust duration [s]")
        ax.axvline(slc.Params().m * slc.Params().g, color="k", lw=0.8, ls=":")  # the load's weight
    fig.suptitle("Hybrid cables: the paper's loop at 100 Hz through a gust from t = 4 s (dotted: the load's weight)")
    fig.tight_layout()
    fig.savefig(out / "hybrid_gusts.png", dpi=110)
    plt.close(fig)

    lines = [
        "# Gusts on the hybrid-cable model",
        "",
        "Written by `python studies/hybrid_gusts.py` (`make study`): the paper's scenario at 100 Hz (1 ms RK4 "
        "plant steps) on our model with hybrid cables (`Plant(cables=\"hybrid\")`, inelastic re-tightenings, "
        f"stick speed {slc.Plant().stick_speed} m/s), through an upward gust F_z on the load from t = 4 s: "
        f"{n} magnitudes from 0 to 20 N x {n} durations from 0.02 to 1 s, {len(rows)} runs in the C stepper.",
        "",
        "![outcomes, worst shortening and largest impulse](hybrid_gusts.png)",
        "",
        "| outcome | runs |",
        "|---|---|",
        *[f"| {o} | {counts[o]} |" for o in OUTCOMES],
        "",
        f"Time per run, measured in this run: **{1e3 * wall / len(rows):.1f} ms wall, {1e3 * cpu / len(rows):.1f} ms "
        f"CPU** (the trajectory's jets, the C loop and the result); the C loop alone "
        f"{1e3 * float(np.median([r['wall'] for r in rows])):.2f} ms (median of `res.wall_time`).",
        "",
        "`recovers`: completed with both cables taut at 10 s and the load within 2 cm of p*; `not_recovered`: "
        "completed, both taut, further than 2 cm; `stays_slack`: a cable still slack at 10 s; `left_domain`: the "
        "measured state left Z~ (u_cl undefined), which ends the run.",
    ]
    lines += ["", "## The re-tightening rule", "",
              "After the README's gust (6 N up on the load, 4.0-4.3 s) the cables bounce against each other's "
              "slackening, each bounce slower than the last; a re-tightening slower than the stick speed is plastic "
              "and holds both cables taut (docs/math.md, SPEC §11). Its effect, measured here:", "",
              *stick_rule(ctrl, z0)]
    worst = [r for r in rows if r["outcome"] != "recovers"]
    if worst:
        r = min(worst, key=lambda r: (r["force"], r["duration"]))
        lines += ["", f"The weakest gust the loop does not recover from: {r['force']:.2f} N for {r['duration']:.3f} s "
                      f"({r['outcome']}: {r['status']})."]
    (out / "hybrid_gusts.md").write_text("\n".join(lines) + "\n")
    print(f"hybrid gusts: {counts} in {wall:.1f} s ({1e3 * wall / len(rows):.1f} ms per run)")
    return 0


if __name__ == "__main__":
    sys.exit(main(*(sys.argv[1:2] or ["docs/study"]), *([int(sys.argv[2])] if len(sys.argv) > 2 else [])))
