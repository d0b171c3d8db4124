"""Collect the study sweeps (results/study/*) into docs/study/: figures and a markdown table."""

import json
import shutil
import sys
from pathlib import Path

src, dst = Path(sys.argv[1]), Path(sys.argv[2])
dst.mkdir(parents=True, exist_ok=True)
lines = []
for study in sorted(p for p in src.iterdir() if p.is_dir()):
    info = json.loads((study / "summary.json").read_text())
    lines.append(f"- **{info['name']}**: {info['runs']} runs, outcomes {info['status_counts']}, "
                 f"lowest tension {info['min_tension_overall']:.3f} N")
    for png in study.glob("map_*.png"):
        shutil.copy(png, dst / f"{study.name}_{png.name}")
    if study.name == "mismatch_wind":
        import csv

        rows = list(csv.DictReader(open(study / "results.csv")))
        lines.append("")
        lines.append("| load mass factor | wind on the load [N] | final error [cm] | peak error [cm] | status |")
        lines.append("|---|---|---|---|---|")
        for r in rows:
            lines.append(f"| {float(r['load_mass_factor']):.1f} | {float(r['wind_x']):.0f} | "
                         f"{100 * float(r['final_error']):.1f} | {100 * float(r['peak_error']):.1f} | {r['status']} |")
(dst / "summary.md").write_text("\n".join(lines) + "\n")
print("\n".join(lines))
