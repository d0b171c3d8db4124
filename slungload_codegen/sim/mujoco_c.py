"""The MuJoCo plant's engine steps in C (``mujoco_steps.c`` beside this module).

Between two samples the MuJoCo plant takes ``substeps`` engine steps (10,000 per second at the
default 0.1 ms), each with the inner attitude loop at its rate, the motors, the drag and the cables'
shortening: per step that is about 20 µs of Python around a 10–15 µs ``mj_step``.  This module
compiles that loop, at first use, against the ``libmujoco`` the ``mujoco`` wheel ships and with the
wheel's own headers (so the structs are those of the Python bindings), caches it like the kernels'
library (by the source, the compiler and the MuJoCo version), and drives it through ctypes on the
bindings' own ``mjModel``/``mjData`` (their ``_address``).  The Python loop of
:mod:`~.mujoco_engine` stays the reference: the tests hold the two to 1e-9 m.

:func:`c_engine_steps` says why it cannot be used (no compiler, no headers) where it cannot; the
plant's ``engine="auto"`` then runs the Python loop, ``engine="c"`` raises that reason.
"""

from __future__ import annotations

import ctypes
from functools import cache
from pathlib import Path

import numpy as np

from ..errors import CompilerError
from ..kernels.build import compile_cached
from ..layout import V

__all__ = ["CEngineSteps", "c_engine_steps", "SOURCE"]

SOURCE = Path(__file__).resolve().parent / "mujoco_steps.c"


class _Settings(ctypes.Structure):
    """ctypes mirror of ``slungload_mj`` (mujoco_steps.c)."""

    _fields_ = [(n, ctypes.c_int) for n in ("rigid", "motors", "geometric", "inner", "substeps", "width",
                                             "has_forces", "has_drag")] + [
        ("body", ctypes.c_int * 3), ("qp", ctypes.c_int * 2), ("qv", ctypes.c_int * 2), ("om", ctypes.c_int * 2),
        ("h", ctypes.c_double), ("L", ctypes.c_double * 2),
        ("J", ctypes.c_double * 6), ("k_omega", ctypes.c_double), ("k_R", ctypes.c_double),
        ("k_Omega", ctypes.c_double), ("k_r", ctypes.c_double), ("tau_max", ctypes.c_double * 3),
        ("alloc", ctypes.c_double * 16), ("mix", ctypes.c_double * 16),
        ("k_f", ctypes.c_double), ("f_min", ctypes.c_double), ("f_max", ctypes.c_double), ("decay", ctypes.c_double),
        ("drag", ctypes.c_double * 5),
        ("thrust", ctypes.c_double * 2), ("w", ctypes.c_double * 6), ("r_star", ctypes.c_double * 6),
        ("r_k", ctypes.c_double * 6), ("u", ctypes.c_double * 6), ("has_rs", ctypes.c_int * 2),
        ("command", ctypes.c_double * 8), ("speeds", ctypes.c_double * 8), ("spun", ctypes.c_int),
    ]


def _mujoco_paths():
    import mujoco

    root = Path(mujoco.__file__).resolve().parent
    libs = sorted(root.glob("libmujoco.so*")) + sorted(root.glob("libmujoco*.dylib"))
    include = root / "include"
    if not libs or not (include / "mujoco" / "mujoco.h").is_file():
        raise CompilerError(f"the mujoco wheel at {root} has no libmujoco and include/mujoco/mujoco.h to build "
                            "the C engine steps against; run with engine='python'")
    return mujoco.__version__, libs[0], include


@cache
def _library() -> str:
    """The compiled engine steps (built once per source, compiler and MuJoCo version)."""
    version, lib, include = _mujoco_paths()
    return str(compile_cached("libslungload-mujoco", {SOURCE.name: SOURCE.read_bytes()}, ["-isystem", str(include)],
                              [str(lib), f"-Wl,-rpath,{lib.parent}", "-lm"], "the MuJoCo engine steps",
                              "Run the MuJoCo plant with engine='python'.", key=version.encode()))


@cache
def _functions():
    lib = ctypes.CDLL(_library())
    p = ctypes.c_void_p
    lib.slungload_mj_attitude.argtypes = [p, p, ctypes.POINTER(_Settings), ctypes.c_double]
    lib.slungload_mj_attitude.restype = ctypes.c_int
    lib.slungload_mj_apply.argtypes = [p, ctypes.POINTER(_Settings), p, p, ctypes.c_long]
    lib.slungload_mj_apply.restype = None
    lib.slungload_mj_advance.argtypes = [p, p, ctypes.POINTER(_Settings), ctypes.c_long, p, p, p, p]
    lib.slungload_mj_advance.restype = ctypes.c_int
    return lib


def c_engine_steps() -> str | None:
    """None where the C engine steps build and load here, else the reason they do not."""
    try:
        _functions()
    except (CompilerError, OSError, ImportError) as exc:
        return str(exc)
    return None


class CEngineSteps:
    """The C engine steps of one :class:`~.mujoco_engine.MujocoEngine` (its settings copied once)."""

    def __init__(self, engine):
        self.lib = _functions()
        e = engine
        S = self.S = _Settings()
        S.rigid, S.motors = int(e.rigid), int(e.motors is not None)
        S.geometric = int(e.rigid and e.quad.loop == "geometric")
        S.inner, S.substeps, S.width = e.inner, e.m, e.width
        S.has_forces, S.has_drag = int(e.forces is not None), int(e.drag is not None)
        S.body[:] = e.bodies
        S.qp[:] = [s.start for s in e.qp]
        S.qv[:] = [s.start for s in e.qv]
        if e.rigid:
            S.om[:] = [s.start for s in e.omega]
        S.h, S.L[:] = e.h, list(e.L)
        S.J[:] = np.asarray(e.J, dtype=float).ravel().tolist()
        S.k_omega, S.k_R, S.k_Omega, S.k_r = e.quad.k_omega, e.quad.k_R, e.quad.k_Omega, float(e.k_r)
        S.tau_max[:] = list(e.tau_max)
        if e.motors is not None:
            mo = e.motors
            A = mo.allocation
            S.alloc[:], S.mix[:] = A.ravel().tolist(), np.linalg.inv(A).ravel().tolist()
            S.k_f, S.f_min, S.f_max = mo.k_f, mo.k_f * mo.omega_min**2, mo.k_f * mo.omega_max**2
            S.decay = float(np.exp(-e.h / mo.tau))
        if e.drag is not None:
            D1, D2 = e.drag.vehicle(0), e.drag.vehicle(1)
            S.drag[:] = [D1[0], D2[0], D1[2], D2[2], float(e.drag.load)]
        self.model, self.data = e.model._address, e.data._address
        self.forces = e.forces.ctypes.data if e.forces is not None else None
        self.wind = e.wind.ctypes.data if e.wind is not None else None
        self._keep = (e.forces, e.wind)  # the arrays the pointers point into

    def hold(self, thrust, out, r_star, r1, r2) -> None:
        """The sample the inner loop flies until the next one."""
        S = self.S
        S.thrust[:] = [float(thrust[0]), float(thrust[1])]
        S.w[:] = np.concatenate([out[V.omega_r1], out[V.omega_r2]]).tolist()
        rs = np.asarray(r_star, dtype=float)
        S.has_rs[:] = [int(np.isfinite(rs[0:3]).all()), int(np.isfinite(rs[3:6]).all())]
        S.r_star[:] = np.where(np.isfinite(rs), rs, 0.0).tolist()
        S.r_k[:] = np.concatenate([r1, r2]).tolist()

    def inputs(self, u) -> None:
        self.S.u[:] = [float(v) for v in u]

    def attitude(self, s: float) -> bool:
        return bool(self.lib.slungload_mj_attitude(self.model, self.data, ctypes.byref(self.S), s))

    def apply(self, row: int) -> None:
        self.lib.slungload_mj_apply(self.data, ctypes.byref(self.S), self.forces, self.wind, row)

    def advance(self, k: int, shortening: np.ndarray, states: np.ndarray | None) -> bool:
        """The ``substeps`` engine steps of sample k; False where the state is no longer finite."""
        bad = self.lib.slungload_mj_advance(self.model, self.data, ctypes.byref(self.S), k, self.forces, self.wind,
                                            shortening.ctypes.data, None if states is None else states.ctypes.data)
        return not bad
