"""Mutation testing: does the test suite notice a wrong formula, a wrong index, a wrong check?

``make mutation`` (or ``python tools/mutation.py [--jobs N] [--only NAME ...]``) applies one
single-term mutation at a time (a sign flip, a dropped term, swapped indices, a shifted row, a
weakened check) in a scratch copy of the repository and runs the default test suite there
(``pytest -m "not slow" -x``), recording whether a test failed (the mutant is *killed*) or not (it
*survived*).  The mutants cover the derivation (``derive/controllers.py``, ``derive/transforms.py``),
the C runtime copied into generated/ (``runtime/c/domain.c``, ``runtime/c/stepper.c``) and the
runtime package (the loop, the plant, the results, linearize, validate).  A mutant of a file that
feeds generated/ is re-derived first: if its generated kernels are byte-identical to the unmutated
ones it is *equivalent* (it changes no kernel) and is not run; one that does not derive is
*invalid* (a broken mutant, not a kill).  It prints one line per mutant, the kill rate over the
non-equivalent mutants, and the survivors; ``--json FILE`` writes the table.

It first runs the unmutated suite in a scratch copy and stops if that fails (a suite that fails
anyway would make every mutant look killed).  Not part of ``make test``: each mutant costs a
derive (~15 s, derived files only) and a suite run (up to ~3 min; ``-x`` stops at the first failure).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
C, T = "derive/controllers.py", "derive/transforms.py"
DOMAIN_C, STEPPER_C = "runtime/c/domain.c", "runtime/c/stepper.c"
MODEL, CONTROL = "slungload_codegen/sim/model_plant.py", "slungload_codegen/sim/control.py"
PLANT, RESULTS = "slungload_codegen/sim/plant.py", "slungload_codegen/sim/results.py"
LINEARIZE, VALIDATE = "slungload_codegen/sim/linearize.py", "slungload_codegen/kernels/validate.py"
LOOP = "slungload_codegen/sim/loop.py"
CABLES, HYBRID_C = "derive/cables.py", "runtime/c/hybrid.c"
HYBRID, SLACK = "slungload_codegen/sim/hybrid.py", "slungload_codegen/sim/slack.py"
ATT, MJ_C = "slungload_codegen/sim/attitude_loop.py", "slungload_codegen/sim/mujoco_steps.c"
MOTORS, AIRFRAMES = "slungload_codegen/sim/motors.py", "slungload_codegen/sim/airframes.py"
FLOW, LAYOUT, SUMMARY = "derive/flow.py", "derive/layout.py", "slungload_codegen/sim/summary.py"
TURB, SCENE, VIEWER = "slungload_codegen/sim/turbulence.py", "slungload_codegen/outputs/scene.py", "slungload_codegen/outputs/viewer.py"
FASTCALL_C, MJ_ENGINE = "slungload_codegen/kernels/fastcall.c", "slungload_codegen/sim/mujoco_engine.py"
PRIVATE, STRICT = "slungload_codegen/kernels/private.py", "slungload_codegen/strict_json.py"
REJ, REJ_SIM = "derive/rejection.py", "slungload_codegen/sim/rejection.py"
SETUP, ANIMATION = "slungload_codegen/sim/setup.py", "slungload_codegen/outputs/animation.py"
# files whose text becomes generated/ (a mutant there is re-derived and may be equivalent); the
# runtime package's own files are used as they are
DERIVED = ("derive/", "runtime/", "templates/")

# (name, file, exact text, replacement): each text occurs exactly once in its file (checked).
MUTANTS = [
    # --- cable angle and yaw laws (SPEC §7) ---
    ("tau_theta: sign of the barrier", C, "tau_theta = -G[\"k_theta\"]", "tau_theta = G[\"k_theta\"]"),
    ("tau_theta: pi/4 - theta -> theta - pi/4", C, "(quarter - x_theta)", "(x_theta - quarter)"),
    ("tau_theta: drop the damping", C, "] * x_wtheta", "] * 0"),
    ("tau_psi: sin(2 psi) -> sin(psi)", C, "-G[\"k_psi\"] * sp.sin(2 * x_psi)", "-G[\"k_psi\"] * sp.sin(x_psi)"),
    ("tau_psi: sign of the damping", C, "- G[\"k_omega_psi\"] * x_wpsi", "+ G[\"k_omega_psi\"] * x_wpsi"),
    # --- bounded double integrator ---
    ("U: sign of k_v sigma(e_v)", C, "- kv * saturation(s_v, e_v) + gamma", "+ kv * saturation(s_v, e_v) + gamma"),
    ("U: drop gamma", C, "- kv * saturation(s_v, e_v) + gamma", "- kv * saturation(s_v, e_v)"),
    ("U: s_p <-> s_v in sigma(e_p)", C, "-kp * saturation(s_p, e_p)", "-kp * saturation(s_v, e_p)"),
    ("V: sign of the beta cross term", C, "+ beta * saturation(s_p, e_p)[j]", "- beta * saturation(s_p, e_p)[j]"),
    ("V: drop e_v^2/2", C, "+ e_v[j] ** 2 / 2", "+ 0"),
    ("b: (dV/de_v) x n -> n x (dV/de_v)", C, "b = skew(dV_dev) * n", "b = -skew(dV_dev) * n"),
    # --- the subsystem's flow used for U1, U2, b1 ---
    ("flow: v_dot sign of gravity", C, "T * n - grav * E3", "T * n + grav * E3"),
    ("flow: n_dot = n x w", C, "skew(w) * n, jet[1]", "-skew(w) * n, jet[1]"),
    ("flow: gamma_dot uses p*'' instead of p*'''", C, "jet[2], jet[3], jet[4])", "jet[2], jet[2], jet[4])"),
    # --- backstepping ---
    ("w_c: sign of k_a S(n_c) n", C, "w_c = w_nc - ka * Snc * n", "w_c = w_nc + ka * Snc * n"),
    ("w_c: drop (|U|/k_Vp) b", C, "w_c = w_nc - ka * Snc * n + (nU / kVp) * b", "w_c = w_nc - ka * Snc * n"),
    ("w_nc: S(n_c) U1 -> S(U1) n_c", C, "w_nc = Snc * U1 / nU", "w_nc = skew(U1) * n_c / nU"),
    ("tau_nc: factor 2 -> 1", C, "- 2 * UU1 * U1 / nU**3", "- UU1 * U1 / nU**3"),
    ("tau_nc: drop the U2 term", C, "Snc * (U2 / nU - 2", "Snc * (0 * U2 / nU - 2"),
    ("w_c1: drop k_a S(S(w_nc) n_c) n", C, "- ka * skew(skew(w_nc) * n_c) * n\n", "\n"),
    ("w_c1: sign of k_a S(n_c) S(w) n", C, "- ka * Snc * skew(w) * n", "+ ka * Snc * skew(w) * n"),
    ("w_c1: drop UU1/(|U| k_Vp) b", C, "+ UU1 / (nU * kVp) * b\n", "\n"),
    ("w_c1: drop (|U|/k_Vp) b1", C, "+ (nU / kVp) * b1\n", "\n"),
    ("tau: sign of (k_Vp/k_Vd) S(n) n_c", C, "+ (kVp / kVd) * Sn * n_c", "- (kVp / kVd) * Sn * n_c"),
    ("tau: drop (w_c.n) S(n) w_c", C, "inner = w_c1 + (w_c.T * n)[0] * Sn * w_c", "inner = w_c1"),
    ("tau: sign of k_d (w - w_c)", C, "- kd * (w - w_c)", "+ kd * (w - w_c)"),
    ("tau: k_Vp <-> k_Vd", C, "(kVp / kVd) * Sn", "(kVd / kVp) * Sn"),
    ("tau: drop the projection", C, "tau = inner - n * (n.T * inner)[0]", "tau = inner"),
    ("T: U.n -> |U|", C, "T = (U.T * n)[0]", "T = norm(U)"),
    # --- transforms (SPEC §4-6) ---
    ("N: w1 <-> w2", T, " = flow_derivatives(w1 * n1 + w2 * n2, M)", " = flow_derivatives(w2 * n1 + w1 * n2, M)"),
    ("closed-form u-bar: N's w1 <-> w2", T, "cable_flow_derivatives(w1 * n1 + w2 * n2, M)",
     "cable_flow_derivatives(w2 * n1 + w1 * n2, M)"),
    ("psi: d = n1 - n2 -> n1 + n2", T, "differentiated.\n    d = n1 - n2\n", "differentiated.\n    d = n1 + n2\n"),
    ("A_R: tensions on n2 -> n1", T, "(M.T_A[0] * n1 + M.T_A[1] * n2) / m", "(M.T_A[0] * n1 + M.T_A[1] * n1) / m"),
    ("B_R: sign of the first block", T, "(n1 * M.T_B[0, :] + n2 * M.T_B[1, :]) / m", "-(n1 * M.T_B[0, :] + n2 * M.T_B[1, :]) / m"),
    ("nu_bar: drop the projection of tau", T, "tau - nvec * (nvec.T * tau)[0]", "tau"),
    ("nu_bar: tau_theta <-> tau_psi", T, "sp.Matrix(nu[4:6]))", "sp.Matrix([nu[5], nu[4]]))"),
    ("g: theta rate <-> psi rate", T, "theta.f, theta.f1, psi.f, psi.f1)", "theta.f, psi.f1, psi.f, theta.f1)"),
    ("h: alpha branch sign", T, "alpha = kappa * a / q + b * r / sp.sqrt(q)", "alpha = kappa * a / q - b * r / sp.sqrt(q)"),
    ("h: n2 = N + w1 d", T, "n2 = N - w1 * d", "n2 = N + w1 * d"),
    # --- the C runtime: domain and stepper (copied verbatim into generated/) ---
    ("C domain: drop n2.e3 > 0", DOMAIN_C, "r[0][2] > 0.0 && r[1][2] > 0.0", "r[0][2] > 0.0"),
    ("C domain: theta < pi/4 -> theta < pi/3", DOMAIN_C, "c > SLUNGLOAD_COS_QUARTER_PI", "c > 0.5"),
    ("C manifold: drop the radial-velocity condition", DOMAIN_C,
     "        if (!(fabs(radial) <= SLUNGLOAD_MANIFOLD_TOL", "        if (0 && !(fabs(radial) <= SLUNGLOAD_MANIFOLD_TOL"),
    ("C stepper: forces a half step early", STEPPER_C, "L->forces + SLUNGLOAD_F_SIZE * (2 * k * m)",
     "L->forces + SLUNGLOAD_F_SIZE * (2 * k * m + 1)"),
    # --- hybrid cables (SPEC §11): the derived modes and impulse, the C and Python plant steps ---
    ("cables: drop the coupling c of two taut cables", CABLES, "(1 - s2), s1 * s2 * c", "(1 - s2), 0 * s1 * s2 * c"),
    ("cables: a slack cable keeps its tension", CABLES, "solve(s1 * fs1, s2 * fs2)", "solve(fs1, s2 * fs2)"),
    ("cables: the impulse pushes vehicle 1 the wrong way", CABLES, "v1a = v1 - k1 * j1 * n1", "v1a = v1 + k1 * j1 * n1"),
    ("hybrid C: events only at step ends", HYBRID_C, "if (b - a <= SLUNGLOAD_HYBRID_LOCATE_TOL * H->h) break;",
     "break;"),
    ("hybrid C: restitution's sign", HYBRID_C, "target[i] = -H->cables->restitution * s;",
     "target[i] = H->cables->restitution * s;"),
    ("hybrid C: no stick rule", HYBRID_C, "if (s < H->cables->stick_speed || count", "if (count"),
    ("hybrid Python: events only at step ends", HYBRID, "if b - a <= LOCATE_TOL * self.h:", "if True:"),
    ("hybrid Python: the other cable is never released", HYBRID, "if both[other] and J[other] + pull[other] < 0:",
     "if False:"),
    ("slack report: deep means 10x deeper", SLACK, "s.max_shortening >= depth", "s.max_shortening >= 10 * depth"),
    # --- the Python loop, the plant, the results, linearize, validate ---
    ("model plant: noise projected with the plant's cables", MODEL, "project(z + self.noise[k], self.P)",
     "project(z + self.noise[k], self.Pt)"),
    ("model plant: forces a half step early", MODEL, "        if self.drag is None:\n            return self.F[j]",
     "        if self.drag is None:\n            return self.F[min(j + 1, len(self.F) - 1)]"),
    ("control: the kept output aliases the controller's", CONTROL, "arr = np.array(out, copy=True)",
     "arr = np.asarray(out)"),
    ("control: the controller writes into the loop's state", CONTROL, "ctrl(t, z.copy())", "ctrl(t, z)"),
    ("loop: continuous feedback's stages read the sample's jets row", LOOP, "2 * k + round(2 * c))", "2 * k)"),
    ("plant: thrust limit scales by the wrong vehicle", PLANT, "u[block] *= limits[i] / norm",
     "u[block] *= limits[1 - i] / norm"),
    ("plant: the gust lasts one sample more", PLANT, "(t < self.start + self.duration)",
     "(t <= self.start + self.duration)"),
    ("results: tension labels swapped", RESULTS, 'TENSION_LABELS = ("T1", "T2")', 'TENSION_LABELS = ("T2", "T1")'),
    ("linearize: drop d(dv.r)/dp from the constraint Jacobian", LINEARIZE,
     "C[2 + row, pi_], C[2 + row, Z.p] = dv, -dv", "C[2 + row, pi_] = dv"),
    ("validate: manifold tolerance x 100", VALIDATE, "np.abs(dist - li) > tol * li", "np.abs(dist - li) > 100 * tol * li"),
    # --- the rigid vehicles' SO(3) inner loop, its C twin, the motors, the airframes ---
    ("SO(3): a zero-order hold on r*", ATT, "b3d = rotate_about(w_star, s, r_star)", "b3d = r_star.copy()"),
    ("SO(3): drop Lee's S(Omega) R^T R_d Omega_d feed-forward", ATT,
     "ff = np.cross(Om, J * Om) - J * (np.cross(Om, R.T @ (R_d @ Om_d)))", "ff = np.cross(Om, J * Om)"),
    ("SO(3): e_R with the wrong sign", ATT, "e_R = 0.5 * _vee(R_d.T @ R - R.T @ R_d)", "e_R = 0.5 * _vee(R.T @ R_d - R_d.T @ R)"),
    ("MuJoCo C: the motors' lag the other way", MJ_C, "(S->speeds[a] - S->command[a]) * S->decay",
     "(S->speeds[a] - S->command[a]) * (1.0 - S->decay)"),
    ("MuJoCo C: 90 % of the vehicles' drag", MJ_C, "F[3 + 3 * i + a] + (-D[a]", "F[3 + 3 * i + a] + (-0.9 * D[a]"),
    ("MuJoCo C: e_R's x and y swapped", MJ_C, "eR[0] = 0.5 * A[7];\n    eR[1] = 0.5 * A[2];",
     "eR[0] = 0.5 * A[2];\n    eR[1] = 0.5 * A[7];"),
    ("motors: the mixer's yaw column sign", MOTORS, "[c, -c, c, -c]", "[c, c, -c, -c]"),
    # --- speed, round 3 (issue 26) ---
    ("forward mode: an intermediate's rate dropped", FLOW, "        rate[sym] = dsym", "        rate[sym] = 0 * dsym"),
    ("fused u_cl: sin(2 psi) with a wrong denominator", C, "(d[0] ** 2 + d[1] ** 2)", "(d[0] ** 2 + 2 * d[1] ** 2)"),
    ("header defaults in the reverse order", LAYOUT, "repr(v) for v in defaults(cls, names)",
     "repr(v) for v in reversed(defaults(cls, names))"),
    ("summary: a chunk's stop at the chunk's own time", SUMMARY, "substeps, offset=first)", "substeps, offset=0)"),
    ("summary: valid samples of the last chunk only", SUMMARY, "n_valid = first + nv", "n_valid = nv"),
    ("airframe: the body's inertia ignored", AIRFRAMES, 'inertia = np.tile(np.asarray(b["inertia"], dtype=float), (2, 1))',
     "inertia = None"),
    # --- trust, round 4 (issue 33): one class each of what the suite did not check against a truth ---
    # a spectrum checked with the code's own scale lengths
    ("Dryden: the scale lengths' 0.000823 -> 0.00823", TURB, "f = 0.177 + 0.000823 * h", "f = 0.177 + 0.00823 * h"),
    ("Dryden: sigma_w = 0.1 W20 -> 0.11 W20", TURB, "sigma_w = 0.1 * INTENSITIES", "sigma_w = 0.11 * INTENSITIES"),
    # limits clipped on their lower side
    ("motors: the rotors' idle speed not a floor", MOTORS, "f = np.clip(f, self.k_f * self.omega_min**2,",
     "f = np.clip(f, 0.0,"),
    ("MuJoCo C: torques unclipped below -limit", MJ_C, "clipped[a] = tau[a] < -S->tau_max[a] ? -S->tau_max[a] :",
     "clipped[a] = tau[a] < -S->tau_max[a] ? tau[a] :"),
    ("MuJoCo Python: torques unclipped below -limit", MJ_ENGINE, "clipped = np.clip(tau, -self.tau_max, self.tau_max)",
     "clipped = np.clip(tau, None, self.tau_max)"),
    ("MuJoCo C: rotor thrust unclipped below f_min", MJ_C, "f[a] = x < S->f_min ? S->f_min :", "f[a] = x < S->f_min ? x :"),
    # the fast path's shape checks
    ("fastcall.c: an input's length not checked", FASTCALL_C, "PyArray_NDIM(arr) != 1 || PyArray_DIM(arr, 0) != size ||",
     "PyArray_NDIM(arr) != 1 ||"),
    ("fastcall.c: 0-d arrays taken", FASTCALL_C, "PyArray_NDIM(arr) != 1 || PyArray_DIM", "PyArray_NDIM(arr) > 1 || PyArray_DIM"),
    # drawing geometry that must be a rotation
    ("scene: the body's x axis off the rotation", SCENE, "b1 = np.stack([1 - ky * ky * w, kx * ky * w, -ky], axis=1)",
     "b1 = np.stack([1 - ky * ky * w, kx * ky * w, ky], axis=1)"),
    ("scene: half a turn about y at the pole", SCENE, "b1[down], b2[down] = [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]",
     "b1[down], b2[down] = [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]"),
    # documented caps
    ("viewer: MAX_FRAMES 2000 -> 1000", VIEWER, "MAX_FRAMES = 2000", "MAX_FRAMES = 1000"),
    ("viewer: the last sample not kept", VIEWER, "        idx = np.append(idx, n - 1)", "        idx = idx"),
    ("batch: BATCH_MEMORY_LIMIT 4 -> 8 GiB", SETUP, "BATCH_MEMORY_LIMIT = 4 * 2**30", "BATCH_MEMORY_LIMIT = 8 * 2**30"),
    ("summary: no cap on keep='summary'", "slungload_codegen/sim/simulate.py", "    if n > SUMMARY_MAX_STEPS:",
     "    if False:"),
    # the hybrid plant's measurements where the plant is not the model
    ("hybrid Python: measurements projected with the plant's cables", HYBRID,
     "project(z if self.noise is None else z + self.noise[k], self.P))",
     "project(z if self.noise is None else z + self.noise[k], self.Pt))"),
    ("hybrid C: measurements projected with the plant's cables", HYBRID_C, "slungload_project(H.noise ? zm : zk, P, zp);",
     "slungload_project(H.noise ? zm : zk, H.Pt, zp);"),
    # an accumulation rule's threshold
    ("hybrid: STICK_AFTER 16 -> 24 events", LAYOUT, 'Constant("STICK_AFTER", 16,', 'Constant("STICK_AFTER", 24,'),
    ("hybrid Python: sticks one event late", HYBRID, "if s < self.stick_speed or count >= STICK_AFTER:",
     "if s < self.stick_speed or count > STICK_AFTER:"),
    # cables never push (Moreau's closure), in both engines
    ("hybrid C: the stick closure may push", HYBRID_C, "for (j = 0; j < 2; ++j) pull[j] = both[j] != 0.0 ? T[j] * H->h : 0.0;",
     "for (j = 0; j < 2; ++j) pull[j] = both[j] != 0.0 ? 0.0 * T[j] : 0.0;"),
    ("hybrid Python: the stick closure logs the instant's impulse", HYBRID,
     "        self.events.append((t, i + 1, kind, float(J[i] + pull[i]), float(J[other] + pull[other]), s, short))",
     "        self.events.append((t, i + 1, kind, float(J[i]), float(J[other]), s, short))"),
    # private folders, strict JSON, animations
    ("private: a folder others may write is used", PRIVATE, "    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):\n        _refuse(path, f\"is writable",
     "    if False:\n        _refuse(path, f\"is writable"),
    ("private: a link is followed", PRIVATE, "    if stat.S_ISLNK(st.st_mode):", "    if False:"),
    ("strict JSON: NaN kept as NaN", STRICT, "    if isinstance(value, float) and not math.isfinite(value):", "    if False:"),
    ("animation: a non-finite sample drawn", ANIMATION, "    if bad.any():\n        k = int(np.argmax(bad))",
     "    if False:\n        k = int(np.argmax(bad))"),
    # --- disturbance rejection (docs/math.md §12) ---
    ("rejection: the observer's k2 with 12 q^2", REJ, "(11 * q**2 + 14 * q + 11)", "(12 * q**2 + 14 * q + 11)"),
    ("rejection: the prediction without the input's b", REJ, "h * (b[i] + d[i])", "h * d[i]"),
    ("rejection: d-hat added to the jets, not cancelled", REJ, "jet[k][j] - part[j]", "jet[k][j] + part[j]"),
    ("rejection: the estimate's rate not in the jets", REJ, "((2, d), (3, r), (4, a))", "((2, d), (4, a))"),
    ("rejection: d-hat_omega cancelled without Pi(n)", REJ, "tau_bias = d_w - n * (n.T * d_w)[0]", "tau_bias = d_w"),
    ("rejection: the disturbance's flow without vehicle 1's cable", REJ, "acc1 = d_v + l1 * (g1 * K.e[0] + b1 * K.a)",
     "acc1 = d_v"),
    ("rejection runtime: no anti-windup", REJ_SIM, "        if self.limited:  # anti-windup", "        if False:  # anti-windup"),
    ("rejection runtime: the estimate unbounded", REJ_SIM, "return np.clip(dhat, -self.gains.d_max, self.gains.d_max)",
     "return dhat"),
    ("rejection: the estimate's second derivative not in the jets", REJ, "((2, d), (3, r), (4, a))", "((2, d), (3, r))"),
    ("rejection runtime: no warm-up", REJ_SIM, "w, dw, ddw = warmup_weight(self.t + h - self.t0, self.gains.warmup)",
     "w, dw, ddw = 1.0, 0.0, 0.0"),
    ("rejection runtime: the product rule's 2 dropped", REJ_SIM, "w * a + 2 * dw * r + ddw * d", "w * a + dw * r + ddw * d"),
    ("rejection runtime: the integral's sign", REJ_SIM, "self.gains.k_i_p * e_p, 0.0)", "-self.gains.k_i_p * e_p, 0.0)"),
]

IGNORE = shutil.ignore_patterns(".venv", ".git", "results", "build", ".pytest_cache", ".hypothesis", "__pycache__",
                                ".generated.new-*")


def _generated_bytes(root: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted((root / "generated").iterdir()) if p.suffix in (".c", ".h", ".py")}


def run_mutant(mutant, python: str, baseline: dict[str, bytes], keep: bool = False, suite: tuple = ()) -> dict:
    name, rel, old, new = mutant
    work = Path(tempfile.mkdtemp(prefix="slungload-mutant-"))
    start = time.perf_counter()
    try:
        repo = work / "repo"
        shutil.copytree(ROOT, repo, ignore=IGNORE)
        if rel is not None:  # None: the unmutated baseline
            path = repo / rel
            text = path.read_text()
            if text.count(old) != 1:
                return {"name": name, "file": rel, "outcome": "not_applied", "detail": f"text found {text.count(old)}x"}
            path.write_text(text.replace(old, new))
        # CI=1: hypothesis's derandomized profile, so that a kill does not depend on the draw
        env = dict(os.environ, PYTHONHASHSEED="0", SLUNGLOAD_CACHE_DIR=str(work / "cache"), CI="1")
        env.pop("SLUNGLOAD_GENERATED_DIR", None)
        derived = rel is None or rel.startswith(DERIVED)
        if derived:
            derive = subprocess.run([python, "-m", "derive"], cwd=repo, env=env, capture_output=True, text=True)
            if derive.returncode != 0:
                # a mutant that does not derive is a broken mutant, not a test that caught a wrong formula
                return {"name": name, "file": rel, "outcome": "invalid", "detail": "derive failed: "
                        + (derive.stderr.strip().splitlines() or ["?"])[-1][:200],
                        "seconds": time.perf_counter() - start}
        if rel is not None and derived and _generated_bytes(repo) == baseline:
            return {"name": name, "file": rel, "outcome": "equivalent", "detail": "generated kernels unchanged",
                    "seconds": time.perf_counter() - start}
        tests = subprocess.run([python, "-m", "pytest", "-q", "-x", "-m", "not slow", "-p", "no:cacheprovider",
                                "-p", "no:randomly", *suite], cwd=repo, env=env, capture_output=True, text=True)
        failed = [ln for ln in tests.stdout.splitlines() if ln.startswith(("FAILED", "ERROR"))]
        outcome = "survived" if tests.returncode == 0 else "killed"
        return {"name": name, "file": rel, "outcome": outcome, "detail": failed[0][:200] if failed else "",
                "seconds": time.perf_counter() - start}
    finally:
        if not keep:
            shutil.rmtree(work, ignore_errors=True)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--jobs", type=int, default=1, help="mutants run at once (each runs the suite)")
    parser.add_argument("--only", nargs="*", help="run only the mutants whose name contains one of these")
    parser.add_argument("--json", type=Path, help="write the table here")
    parser.add_argument("--python", default=sys.executable, help="the interpreter with the test dependencies")
    parser.add_argument("--tests", nargs="*", default=[], metavar="PATH",
                        help="run these test files on each mutant instead of the whole default suite (quicker; "
                             "a mutant they miss may still be killed by the others)")
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error(f"--jobs must be >= 1; got {args.jobs}")
    mutants = [m for m in MUTANTS if not args.only or any(o in m[0] for o in args.only)]
    if not mutants:
        parser.error("--only matches no mutant")
    baseline = _generated_bytes(ROOT)
    suite = tuple(args.tests)
    base = run_mutant(("baseline (no mutation)", None, "", ""), args.python, baseline, suite=suite)
    if base["outcome"] != "survived":  # the unmutated suite must pass in a scratch copy, or no kill means anything
        print(f"the unmutated suite fails in a scratch copy ({base['detail'] or base['outcome']}): fix that first")
        return 2
    print(f"baseline: the unmutated suite passes in a scratch copy ({base['seconds']:.0f} s)")
    files = sorted({m[1] for m in mutants})
    what = f"{len(suite)} test files" if suite else "the default suite"
    print(f"{len(mutants)} mutants of {len(files)} files; {what} runs on each ({args.jobs} at a time)", flush=True)
    rows = []

    def one(m):
        row = run_mutant(m, args.python, baseline, suite=suite)
        print(f"  {row['outcome']:<11} {row['name']}  {row.get('detail', '')}", flush=True)
        return row

    with ThreadPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, mutants))
    counted = [r for r in rows if r["outcome"] in ("killed", "survived")]
    killed = sum(r["outcome"] == "killed" for r in counted)
    survivors = [r["name"] for r in counted if r["outcome"] == "survived"]
    print(f"\nkill rate: {killed}/{len(counted)} mutants that change a kernel"
          f" ({sum(r['outcome'] == 'equivalent' for r in rows)} equivalent,"
          f" {sum(r['outcome'] == 'not_applied' for r in rows)} not applied,"
          f" {sum(r['outcome'] == 'invalid' for r in rows)} invalid)")
    print("survivors: " + (", ".join(survivors) if survivors else "none"))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 1 if survivors or any(r["outcome"] in ("not_applied", "invalid") for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
