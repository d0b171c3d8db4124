"""Every number the backends and the runtime must agree on, in one place.

* the layout of each array (offsets of its named blocks), read off the arguments of
  :mod:`derive.symbols`;
* the status codes of the kernels and of ``slungload_check_state``, the outcomes and
  integration methods of the C steppers;
* the tolerances of the checks.

The emitter prints these as C ``#define``s (``SLUNGLOAD_Z_P1``, ``SLUNGLOAD_OUTSIDE_DOMAIN``, …),
as constants of the NumPy module, and as the manifest's ``constants``; the runtime
(:mod:`slungload_codegen.layout`) reads them from the manifest.  Hand-written code, in C or
Python, never writes one of these numbers itself.
"""

from __future__ import annotations

from dataclasses import dataclass

from .symbols import ATT_INPUT, DHAT, FORCES, GAINS, INPUT, JETS5, NU, OBS, OBSERVER, PARAMS, STATE, ZBAR, Arg, X

__all__ = ["Constant", "LAYOUT_ARGS", "R_BLOCKS", "STATUS", "SIM_OUTCOMES", "METHODS", "TOLERANCES", "CABLE_EVENTS",
           "HYBRID", "layout", "constants"]


@dataclass(frozen=True)
class Constant:
    name: str
    value: int | float
    doc: str


# the arrays whose layout is published; (prefix, argument).  The trajectory jets publish the
# attitude loop's six blocks d0..d5 (p*, ..., p*^(5)); the fully actuated law reads d0..d4.
LAYOUT_ARGS: tuple[tuple[str, Arg], ...] = (
    ("z", STATE), ("zbar", ZBAR), ("u", INPUT), ("nu", NU), ("x", X), ("P", PARAMS), ("gains", GAINS),
    ("jets", JETS5), ("v", ATT_INPUT), ("f", FORCES), ("dhat", DHAT), ("obs", OBS), ("observer", OBSERVER),
)
R_ROWS = 8  # rows of R = A_R + B_R u: (sum T_i n_i / m, tau_N, theta^(2), psi^(2)); checked by the emitter
# the row blocks of R (SPEC sec. 5), as offsets for indexing A_R and B_R (SLUNGLOAD_R_LOAD, ...)
R_BLOCKS = (("load", 0, 3), ("tau_N", 3, 3), ("theta", 6, 1), ("psi", 7, 1))
JETS_WIDTH = 15  # (p*, ..., p*^(4)): the fully actuated law
ATTITUDE_JETS_WIDTH = 18  # (p*, ..., p*^(5)): the attitude law differentiates u_cl once more

# Status codes of the kernels and of slungload_check_state (0 is success)
STATUS = (
    Constant("OK", 0, "success"),
    Constant("SINGULAR", 1, "B_R rank-deficient or not finite (outside Z~)"),
    Constant("OFF_MANIFOLD", 2, "| |p_i - p| - l_i | > tol l_i, or (v_i - v).(p_i - p) != 0"),
    Constant("OUTSIDE_DOMAIN", 3, "not in Z~: |delta| > 0, 0 < theta < pi/4, n_i.e3 > 0, n1.n2 > 0"),
    Constant("NOT_FINITE", 4, "a value is NaN or infinite"),
    Constant("ATTITUDE_UNDEFINED", 5, "attitude law undefined: r_i.n_i <= 0 or |u_cl,i| = 0"),
)

# Outcomes of the C steppers (slungload_simulate*)
SIM_OUTCOMES = (
    Constant("COMPLETED", 0, "reached n_steps"),
    Constant("LEFT_DOMAIN", 1, "the state left Z~ (or the manifold): u_cl is undefined"),
    Constant("SLACK_CABLE", 2, "a tension became <= 0: the taut-cable model no longer holds"),
    Constant("NON_FINITE", 3, "a state, input or tension became NaN or infinite"),
    Constant("ATTITUDE_UNDEFINED", 4, "attitude law undefined: r_i.n_i <= 0 or |u_cl,i| = 0"),
    Constant("BAD_ARGUMENT", 5, "n_steps < 0, dt not finite and > 0, an unknown method, a jets row width that "
             "is not the stepper's, a NULL array or a thrust limit that is not > 0: nothing was simulated"),
)

METHODS = (
    Constant("EULER", 0, "z_{k+1} = project(z_k + dt Z(z_k, u_k))"),
    Constant("RK4", 1, "classical RK4, then the same projection"),
)

TOLERANCES = (
    Constant("MANIFOLD_TOL", 1e-6, "relative error of the manifold conditions |p_i - p| = l_i, (v_i - v).(p_i - p) = 0"),
    Constant("DEGENERACY_TOL", 1e-4, "|delta| and theta [rad] below this are degenerate: cond(B_R) grows like "
             "1/theta^2 (~1e8 here for the paper's parameters) and u-bar loses every digit closer to the edge"),
    Constant("RANK_TOL", 1e-12, "the solve: B_R is singular when the rows of its in-plane or out-of-plane 2 x 2 "
             "block are parallel to within RANK_TOL (the sine of their angle: rank_margin <= RANK_TOL^2)"),
)


# Hybrid cables (SPEC §11): the kinds of the cable events a run logs ...
CABLE_EVENTS = (
    Constant("EVENT_SLACK", 0, "a taut cable went slack: its tension crossed zero (or was negative at a step's start)"),
    Constant("EVENT_TAUT", 1, "a slack cable snapped taut at its length: impulse by the restitution rule"),
    Constant("EVENT_STICK", 2, "a slack cable snapped taut slower than the stick speed: plastic, held taut"),
)
# ... and the numbers of their event location and re-tightening rule
HYBRID = (
    Constant("EVENT_TOL", 1e-12, "a slack cable snaps taut at |p_i - p| = (1 + EVENT_TOL) l_i (one just released, "
             "at l_i, does not)"),
    Constant("LOCATE_TOL", 1e-13, "an event is located to a bracket of LOCATE_TOL times the plant step"),
    Constant("LOCATE_ITERATIONS", 100, "at most this many Illinois iterations per located event"),
    Constant("STICK_AFTER", 16, "after this many events in one plant step every re-tightening sticks"),
    Constant("MAX_EVENTS", 64, "more events than this in one plant step stop the run"),
)


def layout() -> dict:
    """``{array: {"size": n, "blocks": [[name, start, size], ...]}}`` for every published array."""
    out = {prefix: {"size": arg.size, "blocks": [list(b) for b in arg.blocks]} for prefix, arg in LAYOUT_ARGS}
    out["jets"]["widths"] = {"fully_actuated": JETS_WIDTH, "attitude": ATTITUDE_JETS_WIDTH}
    return out


def constants() -> dict:
    """The manifest's ``constants``: status codes, stepper outcomes and methods, tolerances."""
    def table(items):
        return {c.name: {"value": c.value, "doc": c.doc} for c in items}

    return {"status": table(STATUS), "sim_outcomes": table(SIM_OUTCOMES), "methods": table(METHODS),
            "tolerances": table(TOLERANCES), "cable_events": table(CABLE_EVENTS), "hybrid": table(HYBRID)}


def _layout_rows(prefix: str) -> list[tuple[str, str, str]]:
    """``(name, value, comment)`` of every array's size and block offsets, names led by ``prefix``."""
    rows = []
    for array, arg in LAYOUT_ARGS:
        rows.append((f"{prefix}{array.upper()}_SIZE", str(arg.size), f"entries of {arg.name}"))
        rows += [(f"{prefix}{array.upper()}_{name.upper()}", str(start), f"{name}: {size} entr{'y' if size == 1 else 'ies'}")
                 for name, start, size in arg.blocks]
    return rows


def c_defines() -> list[tuple[str, str, str]]:
    """``(name, value, comment)`` of every ``#define`` the header carries, in order."""
    rows = _layout_rows("SLUNGLOAD_")
    rows.append(("SLUNGLOAD_R_ROWS", str(R_ROWS), "rows of A_R and B_R (SPEC sec. 5; 8, SPEC sec. 10.3)"))
    rows += [(f"SLUNGLOAD_R_{name.upper()}", str(start), f"rows of R: {name}, {size} entr{'y' if size == 1 else 'ies'}")
             for name, start, size in R_BLOCKS]
    rows.append(("SLUNGLOAD_JETS_WIDTH", str(JETS_WIDTH), "jets row of the fully actuated law: p*, ..., p*^(4)"))
    rows.append(("SLUNGLOAD_ATTITUDE_JETS_WIDTH", str(ATTITUDE_JETS_WIDTH), "jets row of the attitude law: p*, ..., p*^(5)"))
    rows += [(f"SLUNGLOAD_{c.name}", str(c.value), c.doc) for c in STATUS]
    rows += [(f"SLUNGLOAD_SIM_{c.name}", str(c.value), c.doc) for c in SIM_OUTCOMES]
    rows += [(f"SLUNGLOAD_{c.name}", str(c.value), c.doc) for c in METHODS]
    rows += [(f"SLUNGLOAD_{c.name}", repr(c.value), c.doc) for c in TOLERANCES]
    rows += [(f"SLUNGLOAD_{c.name}", str(c.value), c.doc) for c in CABLE_EVENTS]
    rows += [(f"SLUNGLOAD_HYBRID_{c.name}", repr(c.value), c.doc) for c in HYBRID]
    rows += _default_rows()
    return rows


def _default_rows() -> list[tuple[str, str, str]]:
    """SLUNGLOAD_DEFAULT_PARAMS and SLUNGLOAD_DEFAULT_GAINS: the runtime's defaults (the paper's values)
    as C initializers, each value printed as the shortest decimal that reads back to its double."""
    from .defaults import defaults

    rows = []
    for macro, cls, arg, array in (("PARAMS", "Params", PARAMS, "P"), ("GAINS", "Gains", GAINS, "gains")):
        names = [name for name, _, size in arg.blocks]
        if any(size != 1 for _, _, size in arg.blocks):
            raise ValueError(f"{arg.name}: the default initializer needs one block per entry")
        values = ", ".join(repr(v) for v in defaults(cls, names))
        rows.append((f"SLUNGLOAD_DEFAULT_{macro}", "{" + values + "}",
                     f"slungload_codegen.params.{cls}() (the paper's values): "
                     f"double {array}[SLUNGLOAD_{array.upper()}_SIZE] = SLUNGLOAD_DEFAULT_{macro};"))
    # the disturbance observer's bandwidths (docs/math.md §12): the observer array is (omega_p, omega_a, h)
    for name, value in zip(("omega_p", "omega_a"), defaults("RejectionGains", ["omega_p", "omega_a"])):
        rows.append((f"SLUNGLOAD_DEFAULT_{name.upper()}", repr(value),
                     f"slungload_codegen.params.RejectionGains().{name} [rad/s]: double observer[SLUNGLOAD_OBSERVER_SIZE] "
                     "= {SLUNGLOAD_DEFAULT_OMEGA_P, SLUNGLOAD_DEFAULT_OMEGA_A, h};"))
    return rows


def python_constants() -> list[tuple[str, str, str]]:
    """``(name, value, comment)`` of the NumPy module's constants, in order."""
    rows = _layout_rows("")
    rows.append(("JETS_WIDTH", str(JETS_WIDTH), "jets row of the fully actuated law"))
    rows += [(f"R_{name.upper()}", str(start), f"rows of R: {name}, {size} entr{'y' if size == 1 else 'ies'}")
             for name, start, size in R_BLOCKS]
    rows += [(c.name, str(c.value), c.doc) for c in STATUS]
    rows += [(c.name, repr(c.value), c.doc) for c in TOLERANCES]
    return rows
