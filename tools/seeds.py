"""Does the default suite flake?  Run its property tests under many random seeds and count the examples.

``make seeds`` (or ``python tools/seeds.py [--seeds 1-20] [--examples N]``) runs every Hypothesis
test of the default suite (``pytest -m "hypothesis and not slow"``) once per seed with
``--hypothesis-seed=N`` under the default (random) profile, reads the number of examples each test
tried from ``--hypothesis-show-statistics``, and prints one line per seed and the total.  A failure
prints the falsifying example and makes the command exit 1.  ``--examples N`` raises every test's
``max_examples`` (the ``seeds`` profile of tests/conftest.py).  docs/tests.md records its last run.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PASSING = re.compile(r"- (\d+) passing examples?, (\d+) failing examples?")


def seeds(text: str) -> list[int]:
    out = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out.extend(range(int(lo), int(hi or lo) + 1))
    return out


def run(seed: int, examples: int | None) -> dict:
    env = dict(os.environ)
    env.pop("CI", None)  # the CI profile is derandomized: a seed would change nothing
    if examples:
        env["SLUNGLOAD_HYPOTHESIS_EXAMPLES"] = str(examples)
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-m", "hypothesis and not slow",
           f"--hypothesis-seed={seed}", "--hypothesis-show-statistics"]
    start = time.perf_counter()
    out = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
    counts = [(int(a), int(b)) for a, b in PASSING.findall(out.stdout)]
    summary = out.stdout.strip().splitlines()[-1] if out.stdout.strip() else out.stderr[-500:]
    return {"seed": seed, "returncode": out.returncode, "tests": len(counts),
            "examples": sum(a + b for a, b in counts), "failing": sum(b for _, b in counts),
            "seconds": round(time.perf_counter() - start, 1), "summary": summary,
            "output": out.stdout if out.returncode else ""}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1-20", help="seeds to run, e.g. 1-20 or 3,7,11 (default 1-20)")
    ap.add_argument("--examples", type=int, default=None, help="max_examples per test (default: the profile's 40)")
    ap.add_argument("--json", help="write the table here")
    args = ap.parse_args(argv)
    rows = []
    for seed in seeds(args.seeds):
        row = run(seed, args.examples)
        rows.append(row)
        print(f"seed {seed:3d}: {row['summary']}; {row['tests']} tests tried {row['examples']} examples "
              f"({row['seconds']} s)", flush=True)
        if row["returncode"]:  # the failures themselves, not the statistics that follow them
            text = row["output"]
            start = text.find("= FAILURES =")
            print(text[start if start >= 0 else 0:][:12000])
    total = sum(r["examples"] for r in rows)
    failed = [r["seed"] for r in rows if r["returncode"]]
    print(f"{len(rows)} seeded runs, {total} examples in all; "
          + (f"FAILED under seeds {failed}" if failed else "every run passed"))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
