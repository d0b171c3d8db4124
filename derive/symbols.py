"""Symbols of the model: state, input, parameters, gains and trajectory jets.

Every order here is the order of SPEC §1 (docs/math.md) and is the order of the arrays
that the generated kernels take.  Nothing in this module knows about C or
NumPy; the emitter maps each symbol to an array entry.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

__all__ = [
    "Arg",
    "vec3",
    "skew",
    "E3",
    "STATE",
    "INPUT",
    "NU",
    "X",
    "PARAMS",
    "GAINS",
    "JETS",
    "JETS5",
    "ZDOT",
    "XDOT",
    "NUDOT",
    "JETS_DOT",
    "ZBAR",
    "ATT_INPUT",
    "FORCES",
    "TAUT",
    "TARGET",
    "CHANNELS",
    "DHAT",
    "DHAT_RATE",
    "DHAT_ACC",
    "OBS",
    "OBSERVER",
]


def vec3(name: str) -> sp.Matrix:
    """A column of three real symbols ``name_x, name_y, name_z``."""
    return sp.Matrix(sp.symbols(f"{name}_x {name}_y {name}_z", real=True))


def skew(a: sp.Matrix) -> sp.Matrix:
    """``S(a)`` with ``S(a) b = a × b`` (SPEC §1)."""
    return sp.Matrix([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


E3 = sp.Matrix([0, 0, 1])


@dataclass(frozen=True)
class Arg:
    """One array argument of a kernel: its name, its symbols in order, and what each entry means.

    ``meanings[i]`` documents ``symbols[i]``; the argument's shape is ``(len(symbols),)``.
    ``blocks`` names its parts as ``(name, start, size)``: the layout every backend and the runtime
    index it by (emitted as ``SLUNGLOAD_<ARG>_<BLOCK>`` offsets and the manifest's ``layout``).
    """

    name: str
    symbols: tuple
    meanings: tuple
    doc: str
    blocks: tuple = ()

    @property
    def size(self) -> int:
        return len(self.symbols)

    def vector(self, start: int, stop: int) -> sp.Matrix:
        return sp.Matrix(self.symbols[start:stop])


def _arg(name: str, doc: str, entries: list[tuple[sp.Symbol, str]], blocks: list[tuple[str, int]] | None = None) -> Arg:
    """An argument from its entries; ``blocks`` as ``[(name, size), ...]`` (default: one per entry,
    named after its symbol)."""
    if blocks is None:
        blocks = [(s.name, 1) for s, _ in entries]
    starts, at = [], 0
    for block, size in blocks:
        starts.append((block, at, size))
        at += size
    if at != len(entries):
        raise ValueError(f"{name}: blocks cover {at} entries, the argument has {len(entries)}")
    return Arg(name, tuple(s for s, _ in entries), tuple(d for _, d in entries), doc, tuple(starts))


def _vec_entries(v: sp.Matrix, what: str, unit: str) -> list[tuple[sp.Symbol, str]]:
    return [(v[i], f"{what}, {'xyz'[i]} component [{unit}]") for i in range(3)]


# ---------------------------------------------------------------------------
# State z = (z_k, z_d) = (p, p1, p2, v, v1, v2) ∈ R^18 (SPEC §1)
# ---------------------------------------------------------------------------
p, p1, p2 = vec3("p"), vec3("p1"), vec3("p2")
v, v1, v2 = vec3("v"), vec3("v1"), vec3("v2")
STATE = _arg(
    "z",
    "state z = (p, p1, p2, v, v1, v2): load, vehicle 1 and vehicle 2 positions, then their velocities",
    _vec_entries(p, "load position p", "m")
    + _vec_entries(p1, "vehicle 1 position p1", "m")
    + _vec_entries(p2, "vehicle 2 position p2", "m")
    + _vec_entries(v, "load velocity v", "m/s")
    + _vec_entries(v1, "vehicle 1 velocity v1", "m/s")
    + _vec_entries(v2, "vehicle 2 velocity v2", "m/s"),
    [("p", 3), ("p1", 3), ("p2", 3), ("v", 3), ("v1", 3), ("v2", 3)],
)

# ---------------------------------------------------------------------------
# Input u = (u1, u2) ∈ R^6: the force of each vehicle
# ---------------------------------------------------------------------------
u1, u2 = vec3("u1"), vec3("u2")
INPUT = _arg(
    "u",
    "input u = (u1, u2): force applied by vehicle 1 and by vehicle 2",
    _vec_entries(u1, "vehicle 1 force u1", "N") + _vec_entries(u2, "vehicle 2 force u2", "N"),
    [("u1", 3), ("u2", 3)],
)

# ---------------------------------------------------------------------------
# Transformed input ν = (T, τ, τ_θ, τ_ψ) ∈ R^6 (SPEC §1, §5)
# ---------------------------------------------------------------------------
nu_T = sp.Symbol("nu_T", real=True)
nu_tau = vec3("nu_tau")
nu_tau_theta, nu_tau_psi = sp.symbols("nu_tau_theta nu_tau_psi", real=True)
NU = _arg(
    "nu",
    "transformed input nu = (T, tau, tau_theta, tau_psi)",
    [(nu_T, "T: thrust per unit load mass along n_N [m/s^2]")]
    + [(nu_tau[i], f"tau, {'xyz'[i]} component: angular acceleration of n_N [rad/s^2]") for i in range(3)]
    + [
        (nu_tau_theta, "tau_theta: cable-angle acceleration [rad/s^2]"),
        (nu_tau_psi, "tau_psi: yaw acceleration of the cable plane [rad/s^2]"),
    ],
    [("T", 1), ("tau", 3), ("tau_theta", 1), ("tau_psi", 1)],
)

# ---------------------------------------------------------------------------
# Transformed state x = (p, v, n, ω, θ, ω_θ, ψ, ω_ψ) ∈ R^16 (SPEC §1, §6)
# ---------------------------------------------------------------------------
xp, xv, xn, xw = vec3("xp"), vec3("xv"), vec3("xn"), vec3("xw")
x_theta, x_wtheta, x_psi, x_wpsi = sp.symbols("x_theta x_omega_theta x_psi x_omega_psi", real=True)
X = _arg(
    "x",
    "transformed state x = (p, v, n, omega, theta, omega_theta, psi, omega_psi)",
    _vec_entries(xp, "load position p", "m")
    + _vec_entries(xv, "load velocity v", "m/s")
    + _vec_entries(xn, "unit vector n = n_N", "1")
    + _vec_entries(xw, "angular velocity omega = omega_N of n", "rad/s")
    + [
        (x_theta, "theta: angle between the cables [rad]"),
        (x_wtheta, "omega_theta: its rate [rad/s]"),
        (x_psi, "psi: yaw of the cable plane [rad]"),
        (x_wpsi, "omega_psi: its rate [rad/s]"),
    ],
    [("p", 3), ("v", 3), ("n", 3), ("omega", 3), ("theta", 1), ("omega_theta", 1), ("psi", 1), ("omega_psi", 1)],
)

# ---------------------------------------------------------------------------
# Parameters P = (m, m1, m2, l1, l2, w1, w2, g) (SPEC §1)
# ---------------------------------------------------------------------------
m, m1, m2, l1, l2, w1, w2, grav = sp.symbols("m m1 m2 l1 l2 w1 w2 g", positive=True)
PARAMS = _arg(
    "P",
    "parameters P = (m, m1, m2, l1, l2, w1, w2, g)",
    [
        (m, "m: load mass [kg]"),
        (m1, "m1: vehicle 1 mass [kg]"),
        (m2, "m2: vehicle 2 mass [kg]"),
        (l1, "l1: cable 1 length [m]"),
        (l2, "l2: cable 2 length [m]"),
        (w1, "w1: convex weight of cable 1 (w1 + w2 = 1)"),
        (w2, "w2: convex weight of cable 2"),
        (grav, "g: gravitational acceleration [m/s^2]"),
    ],
)

# ---------------------------------------------------------------------------
# Gains (SPEC §7); defaults live in slungload_codegen.params.Gains
# ---------------------------------------------------------------------------
_gain_entries = [
    ("theta_star", "theta*: desired cable angle [rad]"),
    ("k_theta", "k_theta: cable-angle stiffness"),
    ("k_omega_theta", "k_omega_theta: cable-angle damping"),
    ("k_psi", "k_psi: yaw stiffness"),
    ("k_omega_psi", "k_omega_psi: yaw damping"),
    ("k_p", "k_p: bounded double integrator, position gain"),
    ("k_v", "k_v: bounded double integrator, velocity gain"),
    ("s_p", "s_p: position saturation level [m]"),
    ("s_v", "s_v: velocity saturation level [m/s]"),
    ("beta", "beta: cross term of the double-integrator Lyapunov function"),
    ("k_a", "k_a: attitude backstepping gain"),
    ("k_d", "k_d: angular-velocity gain"),
    ("k_Vp", "k_Vp: Lyapunov weight of the position subsystem"),
    ("k_Vd", "k_Vd: Lyapunov weight of the attitude subsystem"),
    ("k_r", "k_r: thrust-direction gain of the attitude loop (SPEC §8)"),
]
GAIN_SYMBOLS = {name: sp.Symbol(name, positive=True) for name, _ in _gain_entries}
GAINS = _arg(
    "gains",
    "controller gains (SPEC §7)",
    [(GAIN_SYMBOLS[name], doc) for name, doc in _gain_entries],
)

# ---------------------------------------------------------------------------
# Trajectory jets (p*, p*', p*'', p*^(3), p*^(4)) ∈ R^15
# ---------------------------------------------------------------------------
jet = [vec3(f"pd{k}") for k in range(6)]
_jet_names = ["p*", "p*^(1)", "p*^(2)", "p*^(3)", "p*^(4)", "p*^(5)"]
_jet_units = ["m", "m/s", "m/s^2", "m/s^3", "m/s^4", "m/s^5"]
JETS = _arg(
    "jets",
    "desired load trajectory and its first four time derivatives (p*, p*', p*'', p*^(3), p*^(4)) at time t",
    sum((_vec_entries(jet[k], _jet_names[k], _jet_units[k]) for k in range(5)), []),
    [(f"d{k}", 3) for k in range(5)],
)
JETS5 = _arg(
    "jets",
    "desired load trajectory and its first five time derivatives (p*, p*^(1), ..., p*^(5)) at time t",
    sum((_vec_entries(jet[k], _jet_names[k], _jet_units[k]) for k in range(6)), []),
    [(f"d{k}", 3) for k in range(6)],
)


def _rate_arg(arg: Arg, name: str) -> Arg:
    """The time derivative of an argument: same layout, symbols d<name>."""
    syms = tuple(sp.Symbol("d" + s.name, real=True) for s in arg.symbols)
    return Arg(name, syms, tuple(f"rate of: {m}" for m in arg.meanings), f"time derivative of {arg.name}", arg.blocks)


# ---------------------------------------------------------------------------
# Rates (tangents) for the forward-mode derivative kernels (SPEC §8: u_cl^(1))
# ---------------------------------------------------------------------------
ZDOT = _rate_arg(STATE, "zdot")
XDOT = _rate_arg(X, "xdot")
NUDOT = _rate_arg(NU, "nudot")
JETS_DOT = Arg(
    "jets_dot",
    tuple(sp.Symbol("d" + s.name, real=True) for s in JETS.symbols),
    tuple(JETS5.meanings[3:]),
    "time derivative of the jets: (p*^(1), ..., p*^(5))",
)

# ---------------------------------------------------------------------------
# External forces on the true plant (studies of robustness; not in the paper)
# ---------------------------------------------------------------------------
f_load, f_veh1, f_veh2 = vec3("F"), vec3("F1"), vec3("F2")
FORCES = _arg(
    "f",
    "external forces f = (F, F1, F2) on the load and on each vehicle (wind, contact, model error)",
    _vec_entries(f_load, "force on the load F", "N")
    + _vec_entries(f_veh1, "force on vehicle 1 F1", "N")
    + _vec_entries(f_veh2, "force on vehicle 2 F2", "N"),
    [("F", 3), ("F1", 3), ("F2", 3)],
)

# ---------------------------------------------------------------------------
# Hybrid cables (SPEC §11): which cables are taut, and closing-speed targets
# ---------------------------------------------------------------------------
sigma1, sigma2 = sp.symbols("sigma1 sigma2", real=True)
TAUT = _arg(
    "taut",
    "cable modes (sigma1, sigma2): 1 where cable i is taut (its constraint active), 0 where it is slack",
    [(sigma1, "sigma1: 1 if cable 1 is taut, 0 if slack"), (sigma2, "sigma2: 1 if cable 2 is taut, 0 if slack")],
)
b1_target, b2_target = sp.symbols("b1 b2", real=True)
TARGET = _arg(
    "target",
    "closing-speed targets b = (b1, b2): n_i.(v_i - v) after an impulse (-e times the closing speed)",
    [(b1_target, "b1: cable 1's n1.(v1 - v) after the impulse [m/s]"),
     (b2_target, "b2: cable 2's n2.(v2 - v) after the impulse [m/s]")],
)

# ---------------------------------------------------------------------------
# Attitude extension (SPEC §8): z̄ = (z, r1, r2), inputs (U1, U2, ω_r1, ω_r2)
# ---------------------------------------------------------------------------
r1, r2 = vec3("r1"), vec3("r2")
ZBAR = _arg(
    "zbar",
    "augmented state zbar = (z, r1, r2): z as above, then the unit thrust direction of each vehicle",
    list(zip(STATE.symbols, STATE.meanings))
    + _vec_entries(r1, "vehicle 1 thrust direction r1 (unit)", "1")
    + _vec_entries(r2, "vehicle 2 thrust direction r2 (unit)", "1"),
    [("p", 3), ("p1", 3), ("p2", 3), ("v", 3), ("v1", 3), ("v2", 3), ("r1", 3), ("r2", 3)],
)
thrust1, thrust2 = sp.symbols("U_1 U_2", real=True)
wr1, wr2 = vec3("omega_r1"), vec3("omega_r2")
ATT_INPUT = _arg(
    "v",
    "attitude-model input (U1, U2, omega_r1, omega_r2): thrusts along r_i and angular velocities of r_i",
    [(thrust1, "U1: thrust of vehicle 1 along r1 [N]"), (thrust2, "U2: thrust of vehicle 2 along r2 [N]")]
    + _vec_entries(wr1, "omega_r1: angular velocity of r1", "rad/s")
    + _vec_entries(wr2, "omega_r2: angular velocity of r2", "rad/s"),
    [("U1", 1), ("U2", 1), ("omega_r1", 3), ("omega_r2", 3)],
)

# ---------------------------------------------------------------------------
# Disturbance rejection (docs/math.md §12): the decoupled channels' accelerations, their
# estimated disturbances, the observer's state and settings
# ---------------------------------------------------------------------------
# the eight rate channels of x (SPEC §6): v (3), omega (3), omega_theta, omega_psi, whose rates are
# the regulated quantities R = (sum T_i n_i / m, tau_N, theta^(2), psi^(2)) less gravity
_CHANNEL_BLOCKS = [("v", 3), ("omega", 3), ("theta", 1), ("psi", 1)]
_CHANNEL_WHAT = (["load acceleration, " + a for a in "xyz"] + ["angular acceleration of n_N, " + a for a in "xyz"]
                 + ["cable-angle acceleration", "yaw acceleration of the cable plane"])
_CHANNEL_UNITS = ["m/s^2"] * 3 + ["rad/s^2"] * 5


def _channels(name: str, prefix: str, doc: str, what: str) -> Arg:
    syms = sp.symbols(" ".join(f"{prefix}{i}" for i in range(8)), real=True)
    return _arg(name, doc, [(s, f"{what}: {w} [{u}]") for s, w, u in zip(syms, _CHANNEL_WHAT, _CHANNEL_UNITS)],
                _CHANNEL_BLOCKS)


CHANNELS = _channels("b", "b_", "the channels' accelerations under an input: R(z, u) less gravity, in the order of "
                     "x's rates (v', omega', omega_theta', omega_psi')", "the model's")
DHAT = _channels("dhat", "dhat_", "estimated disturbances of the channels: what acts on v', omega', omega_theta', "
                 "omega_psi' beyond the model (external forces, model error)", "estimated disturbance")
DHAT_RATE = _rate_arg(DHAT, "dhat_rate")  # the estimate's rate and second derivative: the law reads d as
DHAT_ACC = _rate_arg(DHAT_RATE, "dhat_acc")  # the observer's model, d + r t + s t^2/2 between samples
_OBS_PARTS = (  # (prefix, what, the units of the v channels and of the angular ones)
    ("yhat", "rate estimate", "m/s", "rad/s"),
    ("dobs", "disturbance estimate", "m/s^2", "rad/s^2"),
    ("robs", "disturbance rate estimate", "m/s^3", "rad/s^3"),
    ("sobs", "disturbance second-derivative estimate", "m/s^4", "rad/s^4"),
)
OBS = _arg(
    "obs",
    "the disturbance observer's state: per channel (in the order of b) the rate estimate, the disturbance "
    "estimate, its rate and its second derivative",
    [(sp.Symbol(f"{prefix}_{i}", real=True), f"{what}, {_CHANNEL_WHAT[i]} channel [{lin if i < 3 else ang}]")
     for prefix, what, lin, ang in _OBS_PARTS for i in range(8)],
    [("y", 8), ("d", 8), ("r", 8), ("s", 8)],
)
obs_omega_p, obs_omega_a, obs_h = sp.symbols("omega_p omega_a h_obs", positive=True)
OBSERVER = _arg(
    "observer",
    "the observer's settings: its bandwidths and the sample period",
    [(obs_omega_p, "omega_p: bandwidth of the load-velocity channels [rad/s] (quadruple pole)"),
     (obs_omega_a, "omega_a: bandwidth of the angular channels [rad/s] (quadruple pole)"),
     (obs_h, "h: the sample period the observer steps over [s]")],
)
