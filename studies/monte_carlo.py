"""Study: a Monte Carlo of the realistic loop on MuJoCo.

``python studies/monte_carlo.py [OUT_DIR] [N]`` (``make study`` runs it into docs/study/) flies the
paper's scenario (10 s) N times (default 1,000) as a sweep (``slc.sweep``, one process per CPU):

* rigid-body quadrotors with their default rotors and motors and the geometric inner loop
  (``MujocoPlant(vehicles="rigid")``), flown by the attitude controller at 100 Hz;
* Dryden turbulence of light intensity (MIL-HDBK-1797), its own seed per run, acting through drag
  on the vehicles and the load;
* the sensor 5 ms late, with 1 mm (and 1 mm/s) Gaussian noise;
* the load's mass drawn uniformly within ±10 % of the controller's model;

and, beside it, N/5 runs of the same in still air (no turbulence, no drag), which shows what the
wind does.  The engine runs its steps in C (``engine="auto"``) at a 1 ms step (the sweep key ``engine_step``),
ten times the plant's default 0.1 ms.  The study measures what that costs: a few of the runs again at
0.1 ms, side by side.  It writes ``monte_carlo.png`` (the ECDFs of the final error, |ψ(10 s)|, the
least tension and the time a cable was slack) and ``monte_carlo.md`` (their quantiles, the outcomes,
the time per run, and the time of the loop it replaces: the Python loop at 0.1 ms, measured here).
"""

from __future__ import annotations

import os
import resource
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

import slungload_codegen as slc
from slungload_codegen.layout import X, Z
from slungload_codegen.outputs.plots import _plt
from slungload_codegen.studies.runs import build_run, initial_state

SPEC = {
    "name": "monte-carlo", "t_final": 10.0, "sample": "random", "seed": 2026, "chunk_size": 5,
    "plant": "mujoco", "vehicles": "rigid", "turbulence": "dryden", "turbulence_intensity": "light",
    "fixed": {"control_rate": 100.0, "sensor_latency": 0.005, "noise_std": 1e-3, "engine_step": 1e-3},
    "axes": {"load_mass_factor": {"low": 0.9, "high": 1.1}},
}
PANELS = (("final_error", 100.0, "final error |p(10 s) − p*(10 s)| [cm]"),
          ("final_psi_deg", 1.0, "|ψ(10 s)| [deg]"),
          ("min_tension", 1.0, "least tension over the run [N]"),
          ("slack_time", 1000.0, "time a cable was slack [ms]"))
STILL = {**SPEC, "name": "monte-carlo-still-air", "turbulence": "none"}
RUNS = Path("results/study/monte_carlo")  # the sweeps' folders (make study removes results/study first)
CHECKS = 2  # runs of each set flown again at the plant's default 0.1 ms step, and on the Python loop


def _cpu_children() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def replay(spec, params, engine_step: float, engine: str) -> tuple[dict, float]:
    """One run of the sweep again, with another engine step and loop: its numbers and its CPU time."""
    ctrl, x, plant, sampling = build_run(spec, {**params, "engine_step": engine_step})
    start = time.process_time()
    res = slc.simulate(ctrl, initial_state(ctrl, x), t_final=spec["t_final"], plant=plant, engine=engine, **sampling)
    cpu = time.process_time() - start
    err = float(np.linalg.norm(res.z[-1, Z.p] - ctrl.trajectory.position(res.t[-1])))
    return {"final_error": err, "final_psi_deg": float(np.degrees(res.x[-1, X.psi])),
            "min_tension": float(res.tensions.min())}, cpu


def main(out_dir="docs/study", n=1000) -> int:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    spec = {**SPEC, "n": int(n)}
    workers = os.cpu_count() or 1
    cpu0, wall0 = _cpu_children(), time.perf_counter()
    with ProcessPoolExecutor(max_workers=workers) as pool:  # the folders let a second call re-plot without re-running
        res = slc.sweep(spec, out_dir=RUNS / f"turbulence-{n}", executor=pool, progress=False)
    wall, cpu = time.perf_counter() - wall0, _cpu_children() - cpu0  # the workers' CPU time, once they have ended
    if res.computed < len(res.rows):
        print(f"note: {len(res.rows) - res.computed} runs were read from {RUNS}, so the times below are not this "
              "sweep's; remove the folder to measure them")
    with ProcessPoolExecutor(max_workers=workers) as pool:
        still_res = slc.sweep({**STILL, "n": max(1, int(n) // 5)}, out_dir=RUNS / f"still_air-{n}", executor=pool,
                              progress=False)
    still = still_res.rows
    rows = res.rows

    # the 1 ms engine step against the default 0.1 ms, and the loop it replaces, on the first runs of each set
    checks = []
    for name, table_spec, table_params in (("turbulence", res.spec, res.params[:CHECKS]),
                                           ("still air", still_res.spec, still_res.params[:CHECKS])):
        for p in table_params:
            fast, t_fast = replay(table_spec, p, 1e-3, "c")
            ref, t_ref = replay(table_spec, p, 1e-4, "c")
            _, t_old = replay(table_spec, p, 1e-4, "python")
            checks.append((f"{name}, run {p['run']}", fast, ref, t_fast, t_ref, t_old))

    plt = _plt()
    fig, axes = plt.subplots(1, 4, figsize=(15, 3.6))
    for ax, (key, scale, label) in zip(axes, PANELS):
        for table, colour, name in ((rows, "#264653", f"light Dryden turbulence ({len(rows)} runs)"),
                                    (still, "#e76f51", f"still air ({len(still)} runs)")):
            v = np.sort(np.abs(np.array([r[key] for r in table], dtype=float)) * scale)
            v = v[np.isfinite(v)]
            ax.step(v, np.arange(1, v.size + 1) / max(v.size, 1), where="post", color=colour, label=name)
        ax.set_xlabel(label)
        if key in ("final_error", "final_psi_deg"):
            ax.set_xscale("log")
        ax.grid(alpha=0.3)
    axes[-1].set_title("no run went slack" if not any(r["slack_time"] for r in rows + still) else "", fontsize=9)
    axes[0].set_ylabel("fraction of runs")
    axes[0].legend(fontsize=8, loc="lower right")
    fig.suptitle("rigid quadrotors with motors at 100 Hz, 5 ms sensor latency, 1 mm noise, load mass ±10 %",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(out / "monte_carlo.png", dpi=110)
    plt.close(fig)

    outcomes, calm = Counter(r["status"] for r in rows), Counter(r["status"] for r in still)
    lines = ["# Monte Carlo of the realistic loop (MuJoCo)", "",
             f"`python studies/monte_carlo.py docs/study {n}` (in `make study`): {len(rows)} runs of the paper's "
             "10 s scenario on MuJoCo's rigid-body quadrotors (default rotors and motors, the geometric inner loop), "
             "flown by the attitude controller at 100 Hz, in light Dryden turbulence (MIL-HDBK-1797, a seed per run) "
             "that acts through drag on the vehicles and the load, with the sensor 5 ms late and 1 mm (1 mm/s) noise, "
             f"and the load's mass uniform within ±10 % of the model's; beside them {len(still)} runs of the same in "
             "still air (no turbulence, no drag). Engine steps in C at 1 ms (the sweep key `engine_step`; the "
             "plant's default is 0.1 ms, compared below).", "",
             "## Outcomes", "", "| outcome | turbulence | still air |", "|---|---|---|"]
    lines += [f"| {k} | {outcomes.get(k, 0)} | {calm.get(k, 0)} |" for k in sorted(set(outcomes) | set(calm))]
    lines += ["", "`converged`: the final error is under the sweep's 2 cm; `thrust_saturated`: a thrust, torque or "
              "rotor-speed limit was active at some sample.", "",
              "## Quantiles", "", "| quantity | air | min | 5 % | 50 % | 95 % | max |", "|---|---|---|---|---|---|---|"]
    for key, scale, label in PANELS:
        for table, name in ((rows, "turbulence"), (still, "still")):
            v = np.abs(np.array([r[key] for r in table], dtype=float)) * scale
            v = v[np.isfinite(v)]
            q = np.percentile(v, [5, 50, 95]) if v.size else [np.nan] * 3
            lo, hi = (v.min(), v.max()) if v.size else (np.nan, np.nan)
            cell = label.replace("|", "\\|")  # a table cell's own bars, escaped
            lines.append(f"| {cell} | {name} | {lo:.4g} | {q[0]:.4g} | {q[1]:.4g} | {q[2]:.4g} | {hi:.4g} |")
    per_run = cpu / max(len(rows), 1)
    t_fast, t_ref, t_old = (np.mean([c[i] for c in checks]) for i in (3, 4, 5))
    lines += ["", "![ECDFs](monte_carlo.png)", "", "## Time", "",
              f"* The sweep of {len(rows)} runs: {wall:.1f} s of wall time on {workers} processes, {per_run:.3f} "
              f"CPU-s per run ({len(rows) / wall:.2f} runs per second), measured in this run.",
              f"* One run, CPU time (mean of {len(checks)}): 1 ms engine step, C engine steps {t_fast:.3f} s; 0.1 ms, "
              f"C {t_ref:.3f} s; 0.1 ms, the Python loop (`engine='python'`, the loop before the C engine steps) "
              f"{t_old:.3f} s.",
              f"* One run is {t_old / t_fast:.1f}x faster than the Python loop at 0.1 ms ({t_old / t_ref:.2f}x from "
              f"the C steps at the same step, the rest from the 1 ms step); the sweep's throughput is "
              f"{t_old / (wall / len(rows)):.1f}x that loop's run one after another.", "",
              "## What the 1 ms engine step costs", "",
              "| run | final error [cm], 1 ms / 0.1 ms | ψ(10 s) [deg], 1 ms / 0.1 ms | least tension [N], 1 ms / 0.1 ms |",
              "|---|---|---|---|"]
    for name, fast, ref, *_t in checks:
        lines.append(f"| {name} | {100 * fast['final_error']:.4f} / {100 * ref['final_error']:.4f} | "
                     f"{fast['final_psi_deg']:.5f} / {ref['final_psi_deg']:.5f} | "
                     f"{fast['min_tension']:.5f} / {ref['min_tension']:.5f} |")
    (out / "monte_carlo.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(*(sys.argv[1:2] or ["docs/study"]), *(int(a) for a in sys.argv[2:3])))
