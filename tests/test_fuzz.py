"""Thousands of fuzzed calls of the public API, in a child process: no crash, no unlisted exception,
no wrong finite answer (C checked against NumPy).  See tests/fuzz_api.py for what is mangled."""

import sys
from pathlib import Path

import progress
import pytest


@pytest.mark.parametrize("seed", [1, 2])
def test_fuzzed_public_api(seed):
    script = Path(__file__).parent / "fuzz_api.py"
    run = progress.run([sys.executable, "-W", "error::RuntimeWarning", str(script), "3000", str(seed)])
    if run.returncode < 0:
        pytest.fail(f"the fuzzed process crashed with signal {-run.returncode}:\n{run.stderr[-3000:]}")
    assert run.returncode == 0, run.stderr[-3000:]
    summary = run.stdout.strip().splitlines()[-1]
    assert summary.startswith("fuzz ") and "'ok'" in summary, summary
    calls = int(summary.split()[1])
    assert calls >= 3000
