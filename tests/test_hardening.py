"""Faults and interrupted work: atomic derive, concurrent builds, threads, determinism, installs."""

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import progress
import pytest

import slungload_codegen as slc

ROOT = Path(__file__).resolve().parent.parent


def _snapshot(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in folder.iterdir()}


WRITER = textwrap.dedent("""
    import sys
    sys.path.insert(0, {root!r})
    from derive.emit import write
    sets = [{{f"file{{i}}.txt": (tag * 20000 + str(i)) for i in range(6)}} for tag in ("A", "B")]
    sets[1]["extra.txt"] = "only in B"
    k = 0
    print("ready", flush=True)
    while True:
        write(sys.argv[1], sets[k % 2])
        k += 1
""")


@pytest.mark.slow  # runs derive in a subprocess and kills it; make test-all (and CI) run it
def test_generated_folder_is_replaced_atomically_even_when_killed(tmp_path):
    """SIGKILL at random moments of repeated writes: the folder is always exactly one complete set."""
    out = tmp_path / "generated"
    script = tmp_path / "writer.py"
    script.write_text(WRITER.format(root=str(ROOT)))
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(12):
        proc = subprocess.Popen([sys.executable, str(script), str(out)], stdout=subprocess.PIPE, text=True)
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(rng.uniform(0.005, 0.15))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        if not out.exists():
            continue  # killed before the first write finished: nothing was there, nothing is
        snap = _snapshot(out)
        names = sorted(snap)
        tags = {v[:1] for k, v in snap.items() if k.startswith("file")}
        assert len(tags) == 1, f"mixed sets: {tags}"
        tag = tags.pop().decode()
        assert names == sorted([f"file{i}.txt" for i in range(6)] + (["extra.txt"] if tag == "B" else []))
        assert all(len(snap[f"file{i}.txt"]) == 20000 + 1 for i in range(6))
        seen.add(tag)
    leftovers = [p.name for p in tmp_path.iterdir() if p.name.startswith(".generated")]
    assert len(leftovers) <= 12  # temporary folders of killed runs may remain; they are never read
    assert seen, "no write completed"


@pytest.mark.slow  # interrupts real derives; make test-all (and CI) run it
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL])
def test_interrupted_make_derive_leaves_generated_intact(tmp_path, sig):
    """python -m derive stopped midway: the output folder is as it was (or complete, if it finished)."""
    out = tmp_path / "generated"
    shutil.copytree(ROOT / "generated", out)
    (out / "slungload_runtime.c").write_text("/* an older version */\n")
    before = _snapshot(out)
    proc = subprocess.Popen([sys.executable, "-m", "derive", "--quiet", "--out", str(out)], cwd=ROOT)
    time.sleep(2.0)
    proc.send_signal(sig)
    proc.wait()
    after = _snapshot(out)
    assert after == before or after == _snapshot(ROOT / "generated")


@pytest.mark.slow  # two fresh compiles in two processes; make test-all (and CI) run it
def test_two_processes_build_the_c_backend_at_once(tmp_path):
    code = ("import slungload_codegen as slc, numpy as np\n"
            "k = slc.load_kernels('c')\n"
            "z = slc.paper_initial_state()\n"
            "print(repr(k.state_transform(z, slc.Params()).tolist()))\n")
    env = dict(os.environ, SLUNGLOAD_CACHE_DIR=str(tmp_path / "cache"))
    procs = [subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, cwd=tmp_path) for _ in range(3)]
    outs = progress.communicate(procs)  # bounded by progress: a loaded machine compiles slowly
    assert all(p.returncode == 0 for p in procs), [o[1] for o in outs]
    assert len({o[0] for o in outs}) == 1
    libs = [p for p in (tmp_path / "cache").iterdir() if p.name.startswith("libslungload-") and p.suffix == ".so"]
    leftovers = [p for p in (tmp_path / "cache").iterdir() if p.name.startswith((".build-", ".objects-"))]
    assert len(libs) == 1 and not leftovers  # the kernels' one library (beside it the fast-call extension's)


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_kernels_are_thread_safe_and_deterministic(backend):
    k = slc.load_kernels(backend)
    rng = np.random.default_rng(2)
    z0 = slc.paper_initial_state()
    x = np.tile(k.state_transform(z0, slc.Params()), (64, 1))
    x[:, 0:3] += rng.normal(0, 0.3, (64, 3))
    x[:, 12] += rng.uniform(-0.1, 0.1, 64)
    zs = k.state_transform_inverse(x, slc.Params())
    jets = slc.trajectories.paper().jets(0.3).reshape(15)
    G = slc.Gains()

    def work(i):
        if i % 2:  # batched calls
            return k.closed_loop_input(zs, jets, slc.Params(), G)
        return np.stack([k.closed_loop_input(z, jets, slc.Params(), G) for z in zs])  # one point at a time

    reference = k.closed_loop_input(zs, jets, slc.Params(), G)
    with ThreadPoolExecutor(max_workers=4) as pool:
        results = list(pool.map(work, range(16)))
    for r in results:
        assert np.array_equal(r, reference)  # bit-identical, whatever the thread or the call shape


@pytest.mark.slow  # a fresh virtual environment and a wheel build (~10 s); make test-all (and CI) run it
def test_non_editable_install_in_a_fresh_environment(tmp_path):
    """pip install of a built wheel into a new virtual environment, used from another directory."""
    wheel_dir = tmp_path / "wheel"
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheel_dir), str(ROOT)],
                           capture_output=True, text=True)
    assert build.returncode == 0, build.stderr[-2000:]
    wheel = next(wheel_dir.glob("*.whl"))
    venv = tmp_path / "venv"
    base = getattr(sys, "_base_executable", sys.executable)
    subprocess.run([base, "-m", "venv", "--system-site-packages", str(venv)], check=True)
    py = venv / "bin" / "python"
    have = subprocess.run([str(py), "-c", "import numpy, scipy, sympy, matplotlib"], capture_output=True)
    if have.returncode != 0:  # the base interpreter lacks the runtime dependencies: install those (pinned) only
        pins = [ln.split("#")[0].strip() for ln in (ROOT / "requirements-dev.txt").read_text().splitlines()]
        runtime = [p for p in pins if p.split("==")[0] in ("numpy", "scipy", "sympy", "matplotlib")]
        subprocess.run([str(py), "-m", "pip", "install", "-q", *runtime], check=True)
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", str(wheel)], check=True)
    code = ("import slungload_codegen as slc, numpy as np\n"
            "print(slc.artifacts.generated_dir())\n"
            "k = slc.load_kernels('c')\n"
            "res = slc.simulate(slc.PaperController(), slc.paper_initial_state(), t_final=1.0)\n"
            "print(res.status.ok, k.tensions(slc.paper_initial_state(), [0, 0, 20, 0, 0, 30], slc.Params()))\n"
            "import importlib.resources, sys\n"
            "math = importlib.resources.files('slungload_codegen.docs').joinpath('math.md').read_text()\n"
            "print('## 7. Controllers' in math, 'jinja2' in sys.modules)\n")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "SLUNGLOAD_GENERATED_DIR")}
    env["SLUNGLOAD_CACHE_DIR"] = str(tmp_path / "cache")
    run = subprocess.run([str(py), "-c", code], cwd=elsewhere, env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-2000:]
    where, result, docs = run.stdout.splitlines()
    assert str(venv) in where and str(ROOT) not in where  # the packaged copy, not the checkout
    assert result.startswith("True")
    assert docs == "True False"  # the math ships in the wheel; the runtime never imports jinja2
