"""The MuJoCo loop's speed: one 10 s paper run of rigid quadrotors (default rotors, motors and
geometric inner loop) at 100 Hz, on the Python loop and on the C engine steps, at the default 0.1 ms
engine step and at 1 ms; CPU time, alternated rounds, the median of each.

``python benchmarks/mujoco_loop.py [ROUNDS]`` (``make bench`` runs it as its last section).
"""

from __future__ import annotations

import statistics
import sys
import time

import slungload_codegen as slc

CASES = (("Python loop, 0.1 ms", "python", 1e-4, None), ("C engine steps, 0.1 ms", "c", 1e-4, None),
         ("C engine steps, 1 ms", "c", 1e-3, None),
         ("Python loop, 0.1 ms, light Dryden + 5 ms sensor", "python", 1e-4, "air"),
         ("C engine steps, 1 ms, light Dryden + 5 ms sensor", "c", 1e-3, "air"))


def one(engine: str, step: float, air) -> float:
    P = slc.Params()
    ctrl = slc.AttitudeController(P, off_manifold="project" if air else "refuse")
    extra = dict(turbulence=slc.Dryden("light", seed=1), sensor_latency=0.005, noise_std=1e-3) if air else {}
    plant = slc.MujocoPlant(vehicles="rigid", timestep=step, **extra)
    start = time.process_time()
    res = slc.simulate(ctrl, slc.paper_initial_state(P, attitude=True), t_final=10.0, control_rate=100,
                       engine=engine, plant=plant)
    cpu = time.process_time() - start
    assert res.status.ok, res.status
    return cpu


def main(rounds: int = 3) -> dict:
    one("c", 1e-3, None)  # builds the C engine steps (and the kernels) once, outside the rounds
    times = {name: [] for name, *_ in CASES}
    for _ in range(rounds):
        for name, engine, step, air in CASES:
            times[name].append(one(engine, step, air))
    med = {name: statistics.median(v) for name, v in times.items()}
    base, air_base = med[CASES[0][0]], med[CASES[3][0]]
    print(f"   MuJoCo, rigid quadrotors, paper run 10 s at 100 Hz: CPU s per run (median of {rounds} alternated rounds)")
    for name, *_rest in CASES:
        ref = air_base if "Dryden" in name else base
        print(f"   {name:<52}{med[name]:>8.3f} s{ref / med[name]:>8.1f}x")
    return med


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:2]))
