"""Study: a Monte Carlo of the realistic loop on MuJoCo, the paper's law and the rejecting law side by side.

``python studies/monte_carlo.py [OUT_DIR] [N]`` (``make study`` runs it into docs/study/) flies the
paper's scenario (10 s) as sweeps (``slc.sweep``, one process per CPU) on

* rigid-body quadrotors with their default rotors and motors and the geometric inner loop
  (``MujocoPlant(vehicles="rigid")``), their airframe's drag on, flown by the attitude controller at 100 Hz;
* the sensor 5 ms late, with 1 mm (and 1 mm/s) Gaussian noise;
* the load's and the vehicles' masses each drawn uniformly within ±10 % of the controller's model;

in four airs, each flown by both laws (``rejection = "none"``, the paper's, and ``"observer"``,
docs/math.md §12), with the same draws for both: light Dryden turbulence (MIL-HDBK-1797, its own seed
per run; N runs), moderate turbulence (N/5), a mean wind of 0–5 m/s along x (N/5) and still air
(N/5), and light turbulence and still air with the load's mass alone drawn (N/5 each); and light turbulence once more with ``rejection = "integral"`` (N/5), the alternative the
observer was chosen over.  The engine runs its steps in C at a 1 ms step (the sweep key
``engine_step``; the plant's default is 0.1 ms).  It writes ``monte_carlo.png`` (the ECDFs of the
final error, |ψ(10 s)|, the least tension and the peak thrust) and ``monte_carlo.md`` (quantiles,
outcomes, time per run).
"""

from __future__ import annotations

import os
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

import slungload_codegen as slc
from slungload_codegen.outputs.plots import _plt

BASE = {
    "t_final": 10.0, "sample": "random", "seed": 2026, "chunk_size": 5, "plant": "mujoco", "vehicles": "rigid",
    "fixed": {"control_rate": 100.0, "sensor_latency": 0.005, "noise_std": 1e-3, "engine_step": 1e-3},
    "axes": {"load_mass_factor": {"low": 0.9, "high": 1.1}, "vehicle_mass_factor": {"low": 0.9, "high": 1.1}},
}
AIRS = {  # name: (the spec's words and axes, the share of N runs)
    "light": ({"turbulence": "dryden", "turbulence_intensity": "light"}, 1.0),
    "moderate": ({"turbulence": "dryden", "turbulence_intensity": "moderate"}, 0.2),
    "mean wind": ({"axes": {**BASE["axes"], "mean_wind_x": {"low": 0.0, "high": 5.0}}}, 0.2),
    "still": ({}, 0.2),
    # the issue's sets: the load's mass alone drawn, the vehicles' the model's
    "light, load mass only": ({"turbulence": "dryden", "turbulence_intensity": "light",
                               "axes": {"load_mass_factor": BASE["axes"]["load_mass_factor"]}}, 0.2),
    "still, load mass only": ({"axes": {"load_mass_factor": BASE["axes"]["load_mass_factor"]}}, 0.2),
}
LAWS = ("none", "observer")
PANELS = (("final_error", 100.0, "final error |p(10 s) − p*(10 s)| [cm]", True),
          ("final_psi_deg", 1.0, "|ψ(10 s)| [deg]", True),
          ("min_tension", 1.0, "least tension over the run [N]", False),
          ("peak_thrust", 1.0, "peak thrust [N]", False))
RUNS = Path("results/study/monte_carlo")  # the sweeps' folders (make study removes results/study first)
LAW_NAMES = {"none": "paper's law", "observer": "rejecting law (observer)", "integral": "rejecting law (integral)"}


def spec_of(air: str, law: str, n: int) -> dict:
    words, share = AIRS[air]
    return {**BASE, **words, "rejection": law, "n": max(1, int(round(n * share))),
            "name": f"monte-carlo-{air.replace(', ', '-').replace(' ', '-')}-{law}"}


def _values(rows, key, scale):
    v = np.abs(np.array([r[key] for r in rows], dtype=float)) * scale
    return v[np.isfinite(v)]


def main(out_dir="docs/study", n=1000) -> int:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    n = int(n)
    workers = os.cpu_count() or 1
    tables, times = {}, {}
    runs = [(air, law) for air in AIRS for law in LAWS] + [("light", "integral")]
    for air, law in runs:
        spec = spec_of(air, law, n if law != "integral" else max(1, n // 5))
        start = time.perf_counter()
        with ProcessPoolExecutor(max_workers=workers) as pool:
            res = slc.sweep(spec, out_dir=RUNS / f"{spec['name']}-{n}", executor=pool, progress=False)
        times[air, law] = (time.perf_counter() - start, len(res.rows), res.computed)
        tables[air, law] = res.rows
        print(f"{spec['name']}: {len(res.rows)} runs in {times[air, law][0]:.1f} s", flush=True)

    plt = _plt()
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.8))
    styles = {("light", "none"): ("#e76f51", "-"), ("light", "observer"): ("#264653", "-"),
              ("still", "none"): ("#e76f51", ":"), ("still", "observer"): ("#264653", ":")}
    for ax, (key, scale, label, log) in zip(axes, PANELS):
        for (air, law), (colour, ls) in styles.items():
            v = np.sort(_values(tables[air, law], key, scale))
            ax.step(v, np.arange(1, v.size + 1) / max(v.size, 1), where="post", color=colour, ls=ls,
                    label=f"{LAW_NAMES[law]}, {air} air" if air == "still" else f"{LAW_NAMES[law]}, light Dryden")
        ax.set_xlabel(label)
        if log:
            ax.set_xscale("log")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("fraction of runs")
    axes[0].legend(fontsize=7, loc="upper left")
    fig.suptitle("rigid quadrotors with motors and drag at 100 Hz, 5 ms sensor latency, 1 mm noise, load and vehicle "
                 "masses ±10 %", fontsize=10)
    fig.tight_layout()
    fig.savefig(out / "monte_carlo.png", dpi=110)
    plt.close(fig)

    lines = ["# Monte Carlo of the realistic loop (MuJoCo): the paper's law and the rejecting law", "",
             f"`python studies/monte_carlo.py docs/study {n}` (in `make study`): the paper's 10 s scenario on "
             "MuJoCo's rigid-body quadrotors (default rotors and motors, the geometric inner loop, the airframe's "
             "drag), flown by the attitude controller at 100 Hz with the sensor 5 ms late and 1 mm (1 mm/s) noise, "
             "the load's and the vehicles' masses each uniform within ±10 % of the model's; in light and moderate "
             "Dryden turbulence (MIL-HDBK-1797, a seed per run), a mean wind uniform in 0–5 m/s along x, and "
             "still air (and light turbulence and still air once more with the load's mass alone drawn, the vehicles' "
             "the model's); each set flown by the paper's law and by the rejecting law (docs/math.md §12) on the "
             "same draws, and light turbulence by the integral alternative too. Engine steps in C at 1 ms (the "
             "sweep key `engine_step`).", "",
             "## Quantiles", "",
             "| quantity | air | law | runs | 5 % | 50 % | 95 % | max | saturated | slack |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for key, scale, label, _ in PANELS:
        for air, law in runs:
            rows = tables[air, law]
            v = _values(rows, key, scale)
            q = np.percentile(v, [5, 50, 95]) if v.size else [np.nan] * 3
            status = Counter(r["status"] for r in rows)
            slack = sum(1 for r in rows if r["slack_time"] and np.isfinite(r["slack_time"]))
            cell = label.replace("|", "\\|")
            lines.append(f"| {cell} | {air} | {LAW_NAMES[law]} | {len(rows)} | {q[0]:.4g} | {q[1]:.4g} | "
                         f"{q[2]:.4g} | {v.max() if v.size else np.nan:.4g} | {status.get('thrust_saturated', 0)} | "
                         f"{slack} |")
    lines += ["", "`saturated`: runs in which a thrust, torque or rotor-speed limit was active at some sample; "
              "`slack`: runs in which a cable went slack.", "", "## Outcomes", "",
              "| air | law | outcomes |", "|---|---|---|"]
    for air, law in runs:
        lines.append(f"| {air} | {LAW_NAMES[law]} | {dict(sorted(Counter(r['status'] for r in tables[air, law]).items()))} |")
    lines += ["", "![ECDFs](monte_carlo.png)", "", "## Time", "", "| set | runs | wall [s] | runs per second |",
              "|---|---|---|---|"]
    for (air, law), (wall, count, computed) in times.items():
        note = "" if computed == count else f" ({count - computed} read from an earlier run)"
        lines.append(f"| {air}, {LAW_NAMES[law]} | {count} | {wall:.1f}{note} | {count / wall:.2f} |")
    lines.append(f"\nOn {workers} processes; the rejecting law runs its observer and its kernels in the Python "
                 "loop at every sample (the engine steps between samples in C).")
    (out / "monte_carlo.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(*(sys.argv[1:2] or ["docs/study"]), *(int(a) for a in sys.argv[2:3])))
