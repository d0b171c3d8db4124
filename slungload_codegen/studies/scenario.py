"""Scenario files: one run described in the vocabulary of a sweep (its keys without ``[axes]``),
read (:func:`load_scenario`) and written back (:func:`scenario_toml`) so that a result's
``scenario.toml`` reruns it."""

from __future__ import annotations

import math
import tomllib
from importlib.resources import files
from pathlib import Path

from ..errors import SlungloadError
from .spec import SCENARIO_KEYS, read_toml, validate_scenario

__all__ = ["SCENARIOS", "load_scenario", "scenario_toml"]

SCENARIOS = ("paper",)  # shipped with the package (slungload_codegen/scenarios/NAME.toml)


def load_scenario(name_or_path) -> dict:
    """A scenario: a shipped one by name (``paper``) or a TOML file; checked (``validate_scenario``)."""
    text = str(name_or_path)
    if text in SCENARIOS:
        data = tomllib.loads(files("slungload_codegen").joinpath(f"scenarios/{text}.toml").read_text())
    else:
        path = Path(text)
        if not path.is_file():
            raise SlungloadError(f"unknown scenario {text!r}: not a shipped one ({', '.join(SCENARIOS)}) nor a file")
        data = read_toml(path, f"--scenario {text}")
    return validate_scenario(data)


def _toml_string(text: str) -> str:
    """A TOML basic string of ``text``: quotes, backslashes and control characters escaped, every
    other character (an emoji, outside the Basic Multilingual Plane, included) as itself (the file is
    UTF-8; JSON's surrogate-pair escapes are not TOML)."""
    out = []
    for char in text:
        if char in '"\\':
            out.append("\\" + char)
        elif ord(char) < 0x20 or ord(char) == 0x7F:
            out.append(f"\\u{ord(char):04x}")
        else:
            out.append(char)
    return '"' + "".join(out) + '"'


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return _toml_string(v)
    if isinstance(v, int):
        return str(v)
    v = float(v)
    return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf" if v < 0 else "nan")


def scenario_toml(scenario: dict) -> str:
    """A scenario as the TOML file that reproduces it (``slungload simulate --scenario FILE``): every
    key of :data:`~slungload_codegen.studies.spec.SCENARIO_KEYS`, read back by :func:`load_scenario` as
    the same scenario."""
    lines = ["# written by slungload simulate: `slungload simulate --scenario scenario.toml --out DIR` reruns it"]
    tables = [k for k in SCENARIO_KEYS if isinstance(scenario[k], dict)]  # [params], [fixed]: after the keys
    lines += [f"{k} = {_toml_value(scenario[k])}" for k in SCENARIO_KEYS if k not in tables]
    for table in tables:
        lines += ["", f"[{table}]"] + [f"{_toml_string(k)} = {_toml_value(v)}"
                                       for k, v in sorted(scenario[table].items())]
    return "\n".join(lines) + "\n"
