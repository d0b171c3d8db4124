"""Sweeps: many closed-loop runs over initial conditions, gains and plant perturbations.

A sweep spec (a dict, or a TOML file for ``slungload sweep --spec``) names the axes
and how to sample them::

    name = "taut-region"
    t_final = 10.0
    dt = 0.01
    method = "rk4"
    sample = "grid"                 # or "random", with n = 1000 and seed = 0
    converge_tol = 0.02             # final tracking error [m] that counts as converged
    [axes]
    theta0_deg = {start = 5, stop = 44, num = 14}
    psi0_deg = {values = [-60, -30, 0, 30, 60]}
    [fixed]
    wind_x = 0.5
    [plot]
    x = "theta0_deg"
    y = "psi0_deg"

Axes (see :data:`AXES`): the initial cable angle and yaw and their rates, an initial offset and velocity
of the load, any gain of :class:`~slungload_codegen.Gains`, the shape of the paper's
trajectory (``traj_radius``, ``traj_period``, ``traj_height``, ``traj_amplitude``; see
:func:`~slungload_codegen.sim.trajectories.paper`), and perturbations of the true
plant (load-mass factor, wind on the load, a gust on the load: ``gust_x``, ``gust_y``, ``gust_z`` [N]
from ``gust_start`` for ``gust_duration`` [s], thrust limit, measurement noise), and the control
rate (``control_rate`` [Hz]: sampled-data control with a zero-order hold; see
:func:`~slungload_codegen.simulate`).  Every run
starts from the paper's initial state with the swept quantities changed (through the
inverse state transformation h), tracks the paper's trajectory, and yields one row:
status, stop time, minimum tension, final and peak tracking error, peak thrust.

Runs go to any :class:`concurrent.futures.Executor` in chunks (by default a thread pool
over the C stepper, which releases the GIL).  Results are written as they come, so a
rerun of the same spec into the same folder skips the runs already written, and an
interrupted sweep loses nothing it finished.  Every run is deterministic (noise is
seeded per run), so the table does not depend on the executor or the order.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import sys
import time
from concurrent.futures import Executor, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import strict_json
from ..artifacts import manifest, runtime_hash
from ..errors import ParameterError
from ..process import pid_alive, process_start
from .runs import run_chunk
from .spec import AXES, MAX_RUNS, load_spec, run_parameters, spec_hash, validate_spec  # noqa: F401

__all__ = ["sweep", "load_spec", "validate_spec", "AXES", "SweepResult", "COLUMNS"]

COLUMNS = ("run", "status", "t_stop", "min_tension", "final_error", "peak_error", "peak_thrust",
           "saturated_fraction", "final_psi_deg", "slack_time", "message")
TEXT_COLUMNS = ("status", "message")
# the outcomes a row can have (the status column); "message" says why for the last four
OUTCOMES = ("converged", "not_converged", "thrust_saturated", "invalid_initial_state", "left_domain", "slack_cable",
            "non_finite", "attitude_undefined")
@dataclass
class SweepResult:
    """The table of a sweep: ``rows`` (one dict per run, sorted by run) and the runs' parameters."""

    spec: dict
    params: list
    rows: list
    out_dir: Path | None
    computed: int  # runs computed by this call (the others were read from a previous one)

    def column(self, name) -> np.ndarray:
        if name in COLUMNS:
            return np.array([r[name] for r in self.rows])
        return np.array([p[name] for p in self.params])


# ---------------------------------------------------------------------------
# The sweep
# ---------------------------------------------------------------------------
def _read_rows(path: Path, spec_id: str) -> dict:
    """Rows already written for the spec ``spec_id``; a last line cut by an interruption (no newline) is
    dropped from the file.  Rows of another spec (or of none) are refused: a folder holds one sweep."""
    rows = {}
    if not path.exists():
        return rows
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        keep = data.rfind(b"\n") + 1
        os.truncate(path, keep)  # so that appending continues on a fresh line
        data = data[:keep]
    for r in csv.DictReader(io.StringIO(data.decode())):
        if r.get("spec") != spec_id:
            raise ParameterError(f"{path} holds rows of another sweep (spec {r.get('spec') or 'unknown'}, this one "
                                 f"{spec_id}); use another folder")
        try:
            row = {c: (r[c] if c in TEXT_COLUMNS else float(r[c])) for c in COLUMNS if c != "run"}
            row["run"] = int(r["run"])
        except (KeyError, TypeError, ValueError):
            continue
        if row["status"] not in OUTCOMES:  # not a row this tool wrote (edited by hand?): computed again
            continue
        rows[row["run"]] = row
    return rows


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with open(tmp, "w") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


class _FolderLock:
    """``out/.lock`` holding the pid and the start time of the sweep's process: one sweep at a time per
    folder.  A lock whose process is gone, or whose pid now belongs to another process (pids are
    reused: a killed sweep's pid may be any process's later), is stale and taken over."""

    def __init__(self, out: Path):
        self.path = out / ".lock"

    def __enter__(self):
        me = f"{os.getpid()} {process_start(os.getpid())}"
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                try:
                    pid, _, start = self.path.read_text().strip().partition(" ")
                    pid = int(pid or 0)
                except (OSError, ValueError):
                    pid, start = 0, ""
                live = pid and pid != os.getpid() and pid_alive(pid)
                if live and (not start or start == process_start(pid)):
                    raise ParameterError(f"{self.path.parent} is in use by another sweep (pid {pid}); wait for it "
                                         f"or use another folder (if no sweep runs there, remove {self.path})") from None
                self.path.unlink(missing_ok=True)  # stale: its process is gone, or the pid is another's now
                continue
            with os.fdopen(fd, "w") as fh:
                fh.write(me)
            return self
        raise ParameterError(f"could not take the lock {self.path}")

    def __exit__(self, *exc):
        self.path.unlink(missing_ok=True)


def _append_rows(path: Path, rows: list[dict], spec_id: str) -> None:
    new = not path.exists()
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS + ("spec",), extrasaction="ignore", lineterminator="\n")
    if new:
        writer.writeheader()
    for r in rows:
        writer.writerow({**r, "spec": spec_id})
    with open(path, "a", newline="") as fh:
        fh.write(buf.getvalue())
        fh.flush()
        os.fsync(fh.fileno())


def _progress(done, total, start, stream):
    if stream is None:
        return
    width = 30
    frac = done / total if total else 1.0
    rate = done / max(1e-9, time.perf_counter() - start)
    eta = (total - done) / rate if rate > 0 else math.inf
    stream.write(f"\r[{'#' * int(width * frac):<{width}}] {done}/{total} runs, {rate:.0f}/s, ETA {eta:.0f} s ")
    stream.flush()
    if done == total:
        stream.write("\n")


def sweep(spec, out_dir=None, executor: Executor | None = None, progress: bool | None = None,
          backend: str = "c") -> SweepResult:
    """Run a sweep (see the module docstring) and return its table.

    Parameters
    ----------
    spec : dict or path
        The sweep spec (a path is read as TOML).  Checked before any run starts.
    out_dir : path, optional
        Where ``runs.csv`` (written as runs finish), ``results.csv`` (sorted, with the run
        parameters), ``summary.json`` and the figures go.  Rerunning the same spec into the
        same folder skips the runs already written, if the same kernels (``generated/``'s source
        hash, recorded in ``spec.json``) computed them; a folder of other kernels is refused.
    executor : concurrent.futures.Executor, optional
        Where the chunks run: a Dask ``Client(...).get_executor()``, a ProcessPoolExecutor, …
        By default a thread pool with one thread per CPU (the C stepper releases the GIL).
    progress : bool, optional
        A progress bar on stderr (default: when stderr is a terminal).
    backend : {"c", "numpy"}
        The kernels every run uses (``"numpy"`` needs no C compiler, and is much slower).

    Notes
    -----
    A folder holds one sweep: every row of ``runs.csv`` carries the hash of its spec, a folder whose
    rows or ``spec.json`` belong to another spec is refused, and ``out_dir/.lock`` keeps a second
    sweep from running into the same folder at the same time.
    """
    spec = load_spec(spec) if isinstance(spec, (str, os.PathLike)) else validate_spec(dict(spec))
    if backend not in ("c", "numpy"):
        raise ParameterError(f"backend must be 'c' or 'numpy'; got {backend!r}")
    params = run_parameters(spec)
    out = Path(out_dir) if out_dir is not None else None
    if out is None:
        return _sweep(spec, params, None, executor, progress, backend)
    if out.exists() and not out.is_dir():
        raise ParameterError(f"{out} is a file, not a folder")
    out.mkdir(parents=True, exist_ok=True)
    with _FolderLock(out):
        return _sweep(spec, params, out, executor, progress, backend)


def _sweep(spec, params, out, executor, progress, backend) -> SweepResult:
    h = spec_hash(spec)
    kernels = manifest()["source_hash"]  # the derivation the runs are computed with
    runtime = runtime_hash()  # and the laws, plants and estimators that ran them
    done: dict = {}
    if out is not None:
        stamp = out / "spec.json"
        if stamp.exists():
            try:
                previous = json.loads(stamp.read_text())
                if not isinstance(previous, dict):
                    raise ValueError("not a table")
            except (OSError, ValueError) as exc:
                raise ParameterError(f"{stamp} is not a sweep's spec.json ({exc}); use another folder, or remove "
                                     "the folder to start over") from None
            if previous.get("hash") != h:
                raise ParameterError(f"{out} holds a different sweep (spec hash {previous.get('hash')}, this one {h}); "
                                     "use another folder")
            # rows of two derivations, or of two versions of the runtime, would mix without a word
            for key, now, whose, these in (("kernels", kernels, "other kernels (generated/ source hash", "these"),
                                           ("runtime", runtime, "another version of the runtime package (source "
                                            "hash", "this one")):
                if previous.get(key) != now:
                    was = str(previous.get(key) or "not recorded")[:12]
                    raise ParameterError(f"{out} holds runs of this sweep computed by {whose} {was}, now {now[:12]}); "
                                         f"use another folder, or remove it to compute every run with {these}")
        done = _read_rows(out / "runs.csv", h)  # refuses rows of another spec, spec.json or not
        if done and not stamp.exists():
            raise ParameterError(f"{out / 'runs.csv'} holds runs of this sweep but no spec.json records the kernels "
                                 "that computed them; use another folder, or remove it to compute every run anew")
        if not stamp.exists():
            _write_atomic(stamp, strict_json.dumps({"hash": h, "kernels": kernels, "runtime": runtime, "spec": spec}, indent=1, default=float)
                          + "\n")
    todo = [p for p in params if p["run"] not in done]
    size = max(1, int(spec["chunk_size"]))
    chunks = [todo[i : i + size] for i in range(0, len(todo), size)]
    stream = sys.stderr if (progress if progress is not None else sys.stderr.isatty()) else None
    own = executor is None
    executor = executor or ThreadPoolExecutor(max_workers=os.cpu_count() or 1)
    start = time.perf_counter()
    rows = dict(done)
    try:
        futures = [executor.submit(run_chunk, spec, c, backend) for c in chunks]
        _progress(len(rows), len(params), start, stream)
        for fut in _as_completed(futures):
            chunk_rows = fut.result()
            if out is not None:
                _append_rows(out / "runs.csv", chunk_rows, h)
            for r in chunk_rows:
                rows[r["run"]] = r
            _progress(len(rows), len(params), start, stream)
    finally:
        if own:
            executor.shutdown(wait=True, cancel_futures=True)
    ordered = [rows[p["run"]] for p in params]
    result = SweepResult(spec, params, ordered, out, computed=len(todo))
    if out is not None:
        _write_outputs(result, time.perf_counter() - start)
    return result


def _as_completed(futures):
    from concurrent.futures import as_completed

    try:
        yield from as_completed(futures)
    except TypeError:  # executors whose futures are not concurrent.futures.Future
        yield from futures


def _finite_extreme(pick, values) -> float:
    """``pick`` (min or max) of the values that are not NaN; NaN where none is (written as null)."""
    kept = [v for v in values if not math.isnan(v)]
    return float(pick(kept)) if kept else math.nan


def summary(result: SweepResult) -> dict:
    status = [r["status"] for r in result.rows]
    counts = {s: status.count(s) for s in sorted(set(status))}
    ok = [r for r in result.rows if r["status"] == "converged"]
    return {
        "name": result.spec["name"],
        "runs": len(result.rows),
        "status_counts": counts,
        "converged_fraction": len(ok) / max(1, len(result.rows)),
        "min_tension_overall": _finite_extreme(min, [r["min_tension"] for r in result.rows]),
        "worst_final_error": _finite_extreme(max, [r["final_error"] for r in result.rows]),
        "axes": {n: sorted({p[n] for p in result.params}) if result.spec["sample"] == "grid" else "random"
                 for n in result.spec["axes"]},
    }


def _write_outputs(result: SweepResult, wall: float) -> None:
    out = result.out_dir
    axes = list(result.spec["axes"]) + [k for k in result.spec["fixed"] if k not in result.spec["axes"]]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(list(COLUMNS) + axes)
    for p, r in zip(result.params, result.rows):
        writer.writerow([r[c] for c in COLUMNS] + [p[a] for a in axes])
    (out / "results.csv").write_text(buf.getvalue())
    info = summary(result)
    info["wall_time_s"] = wall
    info["computed_this_call"] = result.computed
    (out / "summary.json").write_text(strict_json.dumps(info, indent=2) + "\n")
    plot = result.spec.get("plot") or {}
    axes_swept = list(result.spec["axes"])
    x = plot.get("x", axes_swept[0])
    y = plot.get("y", axes_swept[1] if len(axes_swept) > 1 else None)
    if y is not None and result.spec["sample"] == "grid":
        from ..outputs.plots import sweep_maps

        sweep_maps(result, x, y, out)
    if result.spec["sample"] == "random":
        from ..outputs.plots import sweep_distributions

        sweep_distributions(result, out)
