"""The sweep spec's schema: what a spec may say, checked before any run (see :mod:`slungload_codegen.studies.sweeps`).

:func:`load_spec` reads a TOML file, :func:`validate_spec` checks types, ranges and units and fills
the defaults, :func:`run_parameters` lists the runs, :func:`spec_hash` names a spec (every row of
a sweep's table carries it).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math

import numpy as np

from ..errors import ParameterError
from ..params import GAIN_NAMES, PARAM_NAMES, Params
from ..sim.setup import n_steps
from .words import BACKENDS, VEHICLES, check_plant  # noqa: F401  (BACKENDS, VEHICLES: the CLI's)

__all__ = ["AXES", "MAX_RUNS", "SPEC_KEYS", "SCENARIO_KEYS", "load_spec", "read_toml", "validate_spec", "validate_scenario",
           "run_parameters", "spec_hash"]

PARAM_UNITS = {"m": "kg", "m1": "kg", "m2": "kg", "l1": "m", "l2": "m", "w1": "1", "w2": "1", "g": "m/s^2"}
# axis -> (unit, valid range (lo, hi), exclusive bounds)
AXES = {
    "theta0_deg": ("deg", (0.0, 45.0)),
    "psi0_deg": ("deg", (-90.0, 90.0)),
    "omega_theta0": ("rad/s", (-math.inf, math.inf)),
    "omega_psi0": ("rad/s", (-math.inf, math.inf)),
    "offset_x": ("m", (-math.inf, math.inf)),
    "offset_y": ("m", (-math.inf, math.inf)),
    "offset_z": ("m", (-math.inf, math.inf)),
    "velocity_x": ("m/s", (-math.inf, math.inf)),
    "velocity_y": ("m/s", (-math.inf, math.inf)),
    "velocity_z": ("m/s", (-math.inf, math.inf)),
    "traj_radius": ("m", (-1e-300, math.inf)),
    "traj_period": ("s", (0.0, math.inf)),
    "traj_height": ("m", (-math.inf, math.inf)),
    "traj_amplitude": ("m", (-math.inf, math.inf)),
    "load_mass_factor": ("1", (0.0, math.inf)),
    "vehicle_mass_factor": ("1", (0.0, math.inf)),  # the true vehicles' masses, x the model's (the plant only)
    "load_force_x": ("N", (-math.inf, math.inf)),  # a steady force on the load
    "load_force_y": ("N", (-math.inf, math.inf)),
    "load_force_z": ("N", (-math.inf, math.inf)),
    "wind_x": ("N", (-math.inf, math.inf)),  # the earlier name of load_force_*: a force [N], not a wind speed
    "wind_y": ("N", (-math.inf, math.inf)),
    "wind_z": ("N", (-math.inf, math.inf)),
    "mean_wind_x": ("m/s", (-math.inf, math.inf)),  # a steady wind, acting through drag
    "mean_wind_y": ("m/s", (-math.inf, math.inf)),
    "mean_wind_z": ("m/s", (-math.inf, math.inf)),
    "thrust_limit": ("N", (0.0, math.inf)),
    "noise_std": ("m, m/s", (-1e-300, math.inf)),
    "gust_x": ("N", (-math.inf, math.inf)),  # a force on the load for gust_duration s from gust_start
    "gust_y": ("N", (-math.inf, math.inf)),
    "gust_z": ("N", (-math.inf, math.inf)),
    "gust_start": ("s", (-1e-300, math.inf)),
    "gust_duration": ("s", (-1e-300, math.inf)),
    "control_rate": ("Hz", (0.0, math.inf)),  # sampled-data control (instead of the spec's dt)
    "substeps": ("1", (0.5, 1e6 + 0.5)),  # plant steps per control period (with control_rate)
    "restitution": ("1", (-1e-300, 1.0 + 1e-12)),  # hybrid cables: separation speed / closing speed at a re-tightening
    "sensor_rate": ("Hz", (0.0, math.inf)),  # the sensor's readings per second (default: one per control sample)
    "sensor_latency": ("s", (-1e-300, math.inf)),  # how long after it is taken a reading reaches the controller
    "engine_step": ("s", (0.0, math.inf)),  # the MuJoCo plant's largest engine step (MujocoPlant.timestep, 1e-4)
    **{f"gain.{g}": ("", (0.0, math.pi / 4 if g == "theta_star" else math.inf)) for g in GAIN_NAMES},
    # the system itself (SPEC §1), for the controller's model and the true plant alike
    **{f"param.{n}": (PARAM_UNITS[n], (-1e-300 if n == "g" else 0.0, math.inf)) for n in PARAM_NAMES},
}
GUST_KEYS = ("gust_x", "gust_y", "gust_z", "gust_start", "gust_duration")  # one gust: the force, from, for
MAX_RUNS = 1_000_000  # the most runs one sweep spec may ask for (its rows are held in memory)
SPEC_KEYS = {"name", "t_final", "dt", "method", "sample", "n", "seed", "converge_tol", "axes", "fixed", "plot",
             "chunk_size", "attitude", "params", "plant", "vehicles", "cables", "turbulence", "turbulence_intensity",
             "airframe", "rejection", "drag"}
# keys whose value is a word, not a number: written at the top of a spec or, as a convenience, under [fixed]
WORD_KEYS = ("plant", "vehicles", "cables", "turbulence", "turbulence_intensity", "airframe", "rejection", "drag")
# the words' defaults (the defaults of both validators); not in a spec's hash: earlier folders still resume
_WORD_DEFAULTS = {"plant": "model", "vehicles": "point", "cables": "taut", "turbulence": "none",
                  "turbulence_intensity": "light", "airframe": "generic", "rejection": "none", "drag": "on"}
# a scenario (one run: ``slungload simulate --scenario FILE``) is a sweep spec without axes
# in the order a scenario file is written (``[fixed]``, a table, last)
SCENARIO_KEYS = ("name", "t_final", "dt", "method", "seed", "attitude", "plant", "vehicles", "cables", "turbulence",
                 "turbulence_intensity", "airframe", "rejection", "drag", "backend", "params", "fixed")


def read_toml(path, what: str) -> dict:
    """The table of the TOML file ``path``, or a ParameterError that starts with ``what``: a file
    that cannot be read, is not UTF-8, is not TOML or nests deeper than Python's parser can follow."""
    import tomllib

    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ParameterError(f"{what}: not a readable TOML file ({exc})") from None
    except RecursionError:
        raise ParameterError(f"{what}: its arrays or tables are nested too deeply to read (a scenario or a "
                             "sweep spec needs at most three levels: the top, a table and an axis)") from None


def load_spec(path) -> dict:
    """Read a TOML sweep spec (Python's tomllib) and validate it."""
    return validate_spec(read_toml(path, f"sweep spec {path}"))


def _number(value, where: str) -> float:
    """A finite real number (not a bool, not a string), as float."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{where} must be a number; got {value!r} ({type(value).__name__})")
    if not math.isfinite(value):
        raise ParameterError(f"{where} must be finite; got {value!r}")
    return float(value)


def _count(value, where: str, lo: int = 1, hi: int = MAX_RUNS) -> int:
    """An integer in [lo, hi] (not a bool, not a float)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ParameterError(f"{where} must be an integer; got {value!r} ({type(value).__name__})")
    if not lo <= value <= hi:
        raise ParameterError(f"{where} must lie in {lo}..{hi}; got {value}")
    return value


def _axis_values(name, desc) -> list:
    if isinstance(desc, (int, float)) and not isinstance(desc, bool):
        return [_number(desc, f"axis {name}")]
    if not isinstance(desc, dict):
        raise ParameterError(f"axis {name}: expected a number, {{start, stop, num}}, {{low, high}} or "
                             f"{{values = [...]}}; got {desc!r}")
    extra = set(desc) - {"values", "start", "stop", "num", "low", "high"}
    if extra:
        raise ParameterError(f"axis {name}: unknown keys {sorted(extra)}")
    if "values" in desc:
        if not isinstance(desc["values"], list):
            raise ParameterError(f"axis {name}: values must be a list of numbers; got {desc['values']!r}")
        if not desc["values"]:
            raise ParameterError(f"axis {name}: empty range (no values)")
        _count(len(desc["values"]), f"axis {name}: the number of values")
        values = [_number(v, f"axis {name}: values[{i}]") for i, v in enumerate(desc["values"])]
    elif {"start", "stop", "num"} <= set(desc):
        num = _count(desc["num"], f"axis {name}: num")
        values = list(np.linspace(_number(desc["start"], f"axis {name}: start"),
                                  _number(desc["stop"], f"axis {name}: stop"), num))
    elif {"low", "high"} <= set(desc):
        lo, hi = _number(desc["low"], f"axis {name}: low"), _number(desc["high"], f"axis {name}: high")
        if not lo < hi:
            raise ParameterError(f"axis {name}: empty range low = {lo}, high = {hi}")
        return [lo, hi]  # a range for random sampling
    else:
        raise ParameterError(f"axis {name}: expected {{start, stop, num}}, {{low, high}} or {{values}}; got {desc!r}")
    return values


def _check_value(name, value):
    lo, hi = AXES[name][1]
    if not (math.isfinite(value) and lo < value < hi):
        raise ParameterError(f"axis {name}: {value} is outside its physical range ({lo}, {hi})")
    if name == "substeps" and float(value) != int(value):
        raise ParameterError(f"substeps must be a whole number of plant steps; got {value}")


def validate_spec(spec: dict) -> dict:
    """Check a sweep spec before any run starts; return it with defaults filled in."""
    if not isinstance(spec, dict):
        raise ParameterError(f"a sweep spec is a table; got {type(spec).__name__}")
    unknown = set(spec) - SPEC_KEYS
    if unknown:
        raise ParameterError(f"unknown sweep spec keys: {sorted(unknown)}; known: {sorted(SPEC_KEYS)}")
    out = {"name": "sweep", "t_final": 10.0, "dt": 0.01, "method": "rk4", "sample": "grid", "n": 100, "seed": 0,
           "converge_tol": 0.02, "axes": {}, "fixed": {}, "plot": {}, "chunk_size": 50, "attitude": False,
           "params": {}, **_WORD_DEFAULTS}
    out.update(spec)
    _settle_words(spec, out)
    for key in ("axes", "fixed"):
        if not isinstance(out[key], dict):
            raise ParameterError(f"[{key}] must be a table; got {out[key]!r}")
        for name in out[key]:
            if name not in AXES:
                raise ParameterError(f"unknown sweep axis {name!r}; known axes: {', '.join(AXES)}")
    if not out["axes"]:
        raise ParameterError("a sweep needs at least one axis under [axes]")
    weights = sorted(set(out["axes"]) & {"param.w1", "param.w2"})
    if weights:  # each run's w1 + w2 must be 1: one of them alone cannot be swept
        raise ParameterError(f"the weights cannot be sweep axes ({', '.join(weights)}): w1 + w2 must be 1; set "
                             "both under [params] (or [fixed]) instead")
    if out["sample"] not in ("grid", "random"):
        raise ParameterError(f"sample must be 'grid' or 'random'; got {out['sample']!r}")
    _check_common(out)
    check_plant(out)
    return out


def _settle_words(spec: dict, out: dict) -> None:
    """The words of a spec or scenario after its defaults: those under ``[fixed]`` lifted to the top,
    and rigid quadrotors flying the attitude controller unless ``attitude`` is given."""
    _lift_words(spec, out)
    if out["vehicles"] == "rigid" and "attitude" not in spec:
        out["attitude"] = True


def _lift_words(spec: dict, out: dict) -> None:
    """``plant``, ``vehicles`` and ``cables`` given under ``[fixed]`` move to the top (they are words, not axes)."""
    fixed = out.get("fixed")
    if not isinstance(fixed, dict):
        return
    words = {k: fixed[k] for k in WORD_KEYS if k in fixed}
    for key, value in words.items():
        if key in spec and spec[key] != value:
            raise ParameterError(f"{key} is given twice: {spec[key]!r} at the top and {value!r} under [fixed]")
        out[key] = value
    if words:
        out["fixed"] = {k: v for k, v in fixed.items() if k not in words}


def validate_scenario(spec: dict) -> dict:
    """Check a scenario (one run: the keys of a sweep spec but axes) and return it with defaults filled in."""
    if not isinstance(spec, dict):
        raise ParameterError(f"a scenario is a table; got {type(spec).__name__}")
    unknown = set(spec) - set(SCENARIO_KEYS)
    if unknown:
        raise ParameterError(f"unknown scenario keys: {sorted(unknown)}; known: {sorted(SCENARIO_KEYS)} "
                             "(the values go under [fixed], named as a sweep's axes)")
    out = {"name": "scenario", "t_final": 10.0, "dt": 0.01, "method": "rk4", "seed": 0, "fixed": {},
           "attitude": False, **_WORD_DEFAULTS, "backend": "c", "params": {}, "axes": {},
           "plot": {}, "n": 1,
           "chunk_size": 1, "converge_tol": 0.02}
    out.update(spec)
    _settle_words(spec, out)
    if not isinstance(out["fixed"], dict):
        raise ParameterError(f"[fixed] must be a table; got {out['fixed']!r}")
    for name in out["fixed"]:
        if name not in AXES:
            raise ParameterError(f"unknown scenario value {name!r}; known: {', '.join(AXES)}")
    _check_common(out)
    check_plant(out)
    return out


def _check_params(out: dict) -> None:
    """``[params]``: physical parameters by name (SPEC §1), a valid set with the defaults they leave."""
    table = out["params"]
    if not isinstance(table, dict):
        raise ParameterError(f"[params] must be a table of {', '.join(PARAM_NAMES)}; got {table!r}")
    unknown = sorted(set(table) - set(PARAM_NAMES))
    if unknown:
        raise ParameterError(f"unknown [params] {unknown}; known: {', '.join(PARAM_NAMES)}")
    values = {k: _number(v, f"params {k}") for k, v in table.items()}
    Params(**values)  # positive masses and lengths, w1 + w2 = 1, g >= 0: named errors
    out["params"] = values


def _check_common(out: dict) -> None:
    """The checks a sweep spec and a scenario share."""
    _check_params(out)
    if not isinstance(out["attitude"], bool):
        raise ParameterError(f"attitude must be true or false; got {out['attitude']!r}")
    if out["method"] not in ("rk4", "euler"):
        raise ParameterError(f"method must be 'rk4' or 'euler'; got {out['method']!r}")
    for key in ("t_final", "dt", "converge_tol"):
        if _number(out[key], key) <= 0:
            raise ParameterError(f"{key} must be positive; got {out[key]!r}")
    if out["dt"] > out["t_final"]:
        raise ParameterError(f"dt = {out['dt']} s is longer than t_final = {out['t_final']} s")
    n_steps(out["t_final"], out["dt"])  # refuses a horizon whose runs would not fit in memory
    if not isinstance(out["name"], str) or not out["name"]:
        raise ParameterError(f"name must be a non-empty string; got {out['name']!r}")
    for key in ("axes", "fixed", "plot"):
        if not isinstance(out[key], dict):
            raise ParameterError(f"[{key}] must be a table; got {out[key]!r}")
    _count(out["n"], "n")
    _count(out["seed"], "seed", 0, 2**63 - 1)
    _count(out["chunk_size"], "chunk_size", 1, 100_000)
    runs = 1  # of a grid
    for name, desc in out["axes"].items():
        values = _axis_values(name, desc)
        runs *= len(values)
        if out["sample"] == "grid" and isinstance(desc, dict) and "low" in desc:
            raise ParameterError(f"axis {name}: {{low, high}} needs sample = 'random'")
        for v in values:
            _check_value(name, v)
    for name, value in out["fixed"].items():
        _check_value(name, _number(value, f"fixed {name}"))
    if out.get("sample") == "grid" and runs > MAX_RUNS:
        raise ParameterError(f"the grid has {runs:.4g} runs, more than MAX_RUNS = {MAX_RUNS}: use fewer points "
                             "or sample = 'random' with n runs")
    for key in ("x", "y"):
        axis = out["plot"].get(key)
        if axis is not None and axis not in out["axes"]:
            raise ParameterError(f"plot.{key} = {axis!r} is not one of the swept axes {sorted(out['axes'])}")


def run_parameters(spec: dict) -> list[dict]:
    """The parameters of every run, in run order (grid: row-major over the axes as listed)."""
    names = list(spec["axes"])
    if spec["sample"] == "grid":
        grids = [_axis_values(n, spec["axes"][n]) for n in names]
        combos = list(itertools.product(*grids))
    else:
        rng = np.random.default_rng(spec["seed"])
        cols = []
        for n in names:
            desc = spec["axes"][n]
            vals = _axis_values(n, desc)
            if isinstance(desc, dict) and "low" in desc:
                cols.append(rng.uniform(vals[0], vals[1], spec["n"]))
            else:
                cols.append(np.asarray(vals)[rng.integers(0, len(vals), spec["n"])])
        combos = list(zip(*cols))
    return [{"run": i, **{k: float(v) for k, v in spec["fixed"].items()},
             **{n: float(v) for n, v in zip(names, combo)}} for i, combo in enumerate(combos)]


def spec_hash(spec: dict) -> str:
    # attitude = false and no [params] are the defaults a spec had before the keys existed: its hash stays
    keep = {k: spec[k] for k in sorted(spec) if k not in ("plot", "chunk_size", "name")
            and not (k in ("attitude", "params") and not spec[k])
            and not (k in _WORD_DEFAULTS and spec[k] == _WORD_DEFAULTS[k])}
    return hashlib.sha256(json.dumps(keep, sort_keys=True, default=float).encode()).hexdigest()[:16]


