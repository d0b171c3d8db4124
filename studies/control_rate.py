"""Study: at what control rate does the paper's controller still meet the paper's claims?

``python studies/control_rate.py [OUT_DIR]`` (``make study`` runs it into docs/study/) simulates the
paper's scenario (SPEC §9, RK4, 10 s) with sampled-data control — the controller evaluated at
k/rate on the state there, its output held while the plant integrates 1 ms substeps — for rates
from 20 to 1000 Hz and with continuous feedback, and writes ``control_rate.png`` and
``control_rate.md``: the final tracking error, |θ − 30°| and |ψ| at 10 s, and the smallest tension,
against the rate, with the paper's claims (error < 2 cm, |θ − θ*| < 0.1°, |ψ| < 0.1°, tensions > 0)
marked.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import slungload_codegen as slc
from slungload_codegen.layout import X, Z
from slungload_codegen.outputs.plots import _plt

RATES = (20, 25, 30, 40, 50, 60, 75, 100, 150, 200, 300, 500, 1000)
CLAIMS = {"final_error_cm": 2.0, "theta_error_deg": 0.1, "psi_deg": 0.1}


def run(rate):
    ctrl = slc.PaperController(slc.Params())
    z0 = slc.paper_initial_state(ctrl.params)
    res = slc.simulate(ctrl, z0, t_final=10.0, control_rate=rate) if rate else slc.simulate(ctrl, z0, t_final=10.0)
    n = len(res.t)
    err = np.linalg.norm(res.z[-1, Z.p] - ctrl.trajectory.position(res.t[-1])) if n else np.nan
    return {
        "rate": rate, "status": str(res.status), "ok": res.status.ok and abs(res.t[-1] - 10.0) < 1e-9,
        "final_error_cm": 100 * err,
        "theta_error_deg": abs(np.degrees(res.x[-1, X.theta]) - 30.0) if n else np.nan,
        "psi_deg": abs(np.degrees(res.x[-1, X.psi])) if n else np.nan,
        "min_tension_N": float(res.tensions.min()) if n else np.nan,
    }


def holds(row) -> bool:
    return row["ok"] and row["min_tension_N"] > 0 and all(row[k] < v for k, v in CLAIMS.items())


def main(out_dir="docs/study") -> int:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    continuous = run(None)
    rows = [run(r) for r in RATES]
    failing = [r["rate"] for r in rows if not holds(r)]
    lowest_ok = min((r["rate"] for r in rows if holds(r) and all(holds(q) for q in rows if q["rate"] > r["rate"])),
                    default=None)

    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(9.6, 6.4), sharex=True)
    rate = np.array(RATES, float)
    panels = (("final_error_cm", "final error [cm]", 2.0), ("theta_error_deg", r"$|\theta - 30°|$ at 10 s [deg]", 0.1),
              ("psi_deg", r"$|\psi|$ at 10 s [deg]", 0.1), ("min_tension_N", "smallest tension [N]", 0.0))
    for ax, (key, label, claim) in zip(axes.ravel(), panels):
        ax.loglog(rate, [r[key] for r in rows], "o-", label="sampled (ZOH)") if key != "min_tension_N" else \
            ax.semilogx(rate, [r[key] for r in rows], "o-", label="sampled (ZOH)")
        ax.axhline(continuous[key], color="k", ls=":", lw=1, label="continuous feedback")
        if claim:
            ax.axhline(claim, color="C3", ls="--", lw=1, label="the paper's claim")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("control rate [Hz]")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Paper scenario (RK4, 10 s) under sampled-data control, plant substeps of 1 ms")
    fig.tight_layout()
    fig.savefig(out / "control_rate.png", dpi=120)

    lines = ["# Control rate against the paper's claims", "",
             "`python studies/control_rate.py` (`make study`); the paper scenario of SPEC §9, RK4, 10 s; the "
             "controller at k/rate on the state there, held (zero-order hold) over plant substeps of 1 ms.", "",
             "| rate [Hz] | final error [cm] | abs(theta - 30) [deg] | abs(psi) [deg] | min tension [N] | claims hold |",
             "|---|---|---|---|---|---|"]
    for r in rows + [dict(continuous, rate="continuous")]:
        lines.append(f"| {r['rate']} | {r['final_error_cm']:.3f} | {r['theta_error_deg']:.4f} | {r['psi_deg']:.4f} | "
                     f"{r['min_tension_N']:.3f} | {'yes' if holds(r) else 'no'} |")
    lines += ["", f"The claims hold at every rate from {lowest_ok} Hz up; they fail at {failing} Hz."
              if lowest_ok else f"The claims fail at {failing} Hz."]
    (out / "control_rate.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
