"""Every ctypes call of the package: the generated kernels, the checks and the C steppers.

The rest of the runtime calls the C backend only through this module: the struct mirrors of
``slungload_stop`` and ``slungload_plant``, the kernels' point and batch calls, and the steppers:
:func:`run` allocates one run's samples and returns them with the stop record, :func:`run_into`
writes a run into buffers the caller owns (the batches).
"""

from __future__ import annotations

import ctypes
import threading

import numpy as np

from ..artifacts import generated_dir
from ..layout import METHODS, SIM_OUTCOMES, STATUS, ZBAR, U, V, Z
from ..layout import P as P_
from . import capi

__all__ = ["CStop", "CPlant", "CCables", "CCableEvent", "run_hybrid", "STRUCTS", "loads", "load", "kernel_impl", "kernel_point", "kernel_checked", "domain_ok", "state_ok", "run",
           "run_into", "BAD_ARGUMENT"]

BAD_ARGUMENT = SIM_OUTCOMES["BAD_ARGUMENT"]


# the structs and signatures of runtime/c/slungload_runtime.h, read from the generated header
_HEADER = capi.header_text(str(generated_dir() / "slungload_kernels.h"))
STRUCTS = capi.structs(_HEADER)
CStop = STRUCTS["slungload_stop"]  #: ctypes mirror of slungload_stop
CPlant = STRUCTS["slungload_plant"]  #: ctypes mirror of slungload_plant
CCables = STRUCTS["slungload_cables"]  #: ctypes mirror of slungload_cables
CCableEvent = STRUCTS["slungload_cable_event"]  #: ctypes mirror of slungload_cable_event


def loads(path: str) -> bool:
    """True when the shared library at ``path`` loads (the build cache's check of a cached file)."""
    try:
        ctypes.CDLL(path)
    except OSError:
        return False
    return True


def load(path: str):
    """The compiled library at ``path``, with the signatures of the hand-written runtime declared."""
    lib = ctypes.CDLL(path)
    declare(lib)
    return lib


def kernel_impl(lib, meta, point, suffix: str = ""):
    """The batch call of one kernel: (arrays, batch) -> (outputs, first failing index or None).
    ``suffix="_checked"``: the checked batch (inputs finite, Z~, outputs finite, in C), which stops at
    its first failure."""
    fn = getattr(lib, f"slungload_{meta['name']}_batch{suffix}")
    fn.restype = ctypes.c_long
    fn.argtypes = [ctypes.c_long] + [ctypes.c_void_p, ctypes.c_long] * len(meta["inputs"]) + [ctypes.c_void_p] * len(
        meta["outputs"]
    )

    def impl(arrays, batch, into=None):
        if batch == ():  # one state: the point function, no stride bookkeeping
            outs, status = point(list(arrays.values()))
            if into is not None:
                for dest, o in zip(into, outs):
                    dest[...] = o
                outs = into
            return outs, (() if status else None)
        n = int(np.prod(batch, dtype=np.int64))
        args = [n]
        keep = []
        for a in meta["inputs"]:
            arr = arrays[a["name"]]
            size = a["size"]
            if arr.shape[:-1] == batch:
                arr = np.ascontiguousarray(arr)
                stride = size
            elif arr.size == size:
                arr = np.ascontiguousarray(arr.reshape(size))
                stride = 0
            else:
                arr = np.ascontiguousarray(np.broadcast_to(arr, batch + (size,)))
                stride = size
            keep.append(arr)
            args += [arr.ctypes.data, stride]
        outs = into if into is not None else [np.empty(batch + tuple(o["shape"])) for o in meta["outputs"]]
        args += [o.ctypes.data for o in outs]
        if n == 0:
            return outs, None
        status = fn(*args)
        first = tuple(int(i) for i in np.unravel_index(status - 1, batch)) if status else None
        return outs, first

    return impl


def kernel_point(lib, meta, suffix: str = ""):
    """One-point calls through per-thread scratch buffers whose addresses are known in advance:
    copying a few numbers in and out is cheaper than taking ctypes pointers of fresh arrays.
    ``suffix="_checked"``: the kernel's checked entry (inputs finite, Z~, outputs finite, in C)."""
    fn = getattr(lib, f"slungload_{meta['name']}{suffix}")
    fn.restype = ctypes.c_int
    fn.argtypes = [ctypes.c_void_p] * (len(meta["inputs"]) + len(meta["outputs"]))
    in_sizes = [a["size"] for a in meta["inputs"]]
    shapes = [tuple(o["shape"]) for o in meta["outputs"]]
    local = threading.local()

    def scratch():
        ins = [np.empty(n) for n in in_sizes]
        outs = [np.empty(s) for s in shapes]
        local.buffers = (ins, outs, [a.ctypes.data for a in ins] + [o.ctypes.data for o in outs])
        return local.buffers

    def point(arrays):
        try:
            ins, outs, addresses = local.buffers
        except AttributeError:
            ins, outs, addresses = scratch()
        for buf, a in zip(ins, arrays):
            buf[...] = a
        status = fn(*addresses)
        return [o.copy() for o in outs], status

    return point




def kernel_checked(lib, meta):
    """The checked point and batch calls of a kernel (``slungload_<name>_checked``,
    ``…_batch_checked``), or None where the kernel has none (its domain, X~, is checked in Python only)."""
    try:
        getattr(lib, f"slungload_{meta['name']}_checked")
    except AttributeError:
        return None
    point = kernel_point(lib, meta, "_checked")
    return point, kernel_impl(lib, meta, point, "_checked")


_STATE_SCRATCH = threading.local()
_OK = STATUS["OK"]


def _one_state(z: np.ndarray, P: np.ndarray) -> tuple[int, int]:
    """The addresses of per-thread scratch copies of one state z (18,) and P (8,), any strides:
    copying 26 numbers is cheaper than taking the ctypes pointers of two arrays."""
    try:
        zb, Pb, za, Pa = _STATE_SCRATCH.buffers
    except AttributeError:
        zb, Pb = np.empty(Z.size), np.empty(P_.size)
        _STATE_SCRATCH.buffers = zb, Pb, zb.ctypes.data, Pb.ctypes.data
        za, Pa = zb.ctypes.data, Pb.ctypes.data
    zb[...] = z
    Pb[...] = P
    return za, Pa


def domain_ok(lib):
    """slungload_check_domain on one state (the arrays are float64 already, maybe not contiguous)."""
    def domain_ok(z, P):
        return lib.slungload_check_domain(*_one_state(z, P)) == _OK

    return domain_ok




def declare(lib) -> None:
    """ctypes signatures of the hand-written C of runtime/c (the checks, the projection, the steppers),
    as its header states them (:mod:`.capi`)."""
    capi.declare(lib, _HEADER, STRUCTS)


def state_ok(lib, z: np.ndarray, P: np.ndarray) -> bool:
    """slungload_check_state on one state (z (18,), P (8,) real)."""
    return lib.slungload_check_state(*_one_state(z, P)) == _OK


def state_code(lib, z: np.ndarray, P: np.ndarray) -> int:
    """slungload_check_state's outcome number on one state (STATUS: OK, OFF_MANIFOLD, …)."""
    return lib.slungload_check_state(*_one_state(z, P))


def project_one(lib, z: np.ndarray, P: np.ndarray) -> np.ndarray:
    """slungload_project on one state z (18,): the C twin of validate.project, a new array."""
    za, Pa = _one_state(z, P)
    out = np.empty(Z.size)
    lib.slungload_project(za, Pa, out.ctypes.data)
    return out


def _check(code: int, what: str) -> int:
    if code == BAD_ARGUMENT:  # the Python side checks every argument first: this is a bug
        from ..errors import SlungloadError

        raise SlungloadError(f"{what} refused its arguments (SLUNGLOAD_SIM_BAD_ARGUMENT)")
    return code


def run(lib, stepper: str, z0, jets, P, G, n_steps: int, dt: float, method: str, plant=None,
        substeps: int = 0) -> dict:
    """One run of a C stepper: ``stepper`` "fully_actuated" (slungload_simulate_plant; ``plant`` a
    :class:`~slungload_codegen.Plant` or None) or "attitude" (slungload_simulate_attitude).
    ``substeps`` 0: continuous feedback; m >= 1: sampled-data control with m plant steps per sample.

    Returns the samples (``z`` or ``zbar``, ``u`` or ``v``/``u_cl``/``r_star``, ``T``, ``saturated``),
    ``n_valid``, the outcome ``code`` (SLUNGLOAD_SIM_*) and the ``stop`` record."""
    n = n_steps + 1
    nv, stop = ctypes.c_long(0), CStop()
    z0 = np.ascontiguousarray(z0, dtype=np.float64)
    T = np.empty((n, 2))
    if stepper == "fully_actuated":
        z, u, sat = np.empty((n, Z.size)), np.empty((n, U.size)), np.zeros(n, dtype=np.uint8)
        c_plant, keep = _plant_struct(plant, P, n_steps, dt, substeps)
        code = lib.slungload_simulate_plant(n_steps, dt, METHODS[method], z0.ctypes.data, jets.ctypes.data,
                                            jets.shape[-1], P.ctypes.data, G.ctypes.data,
                                            ctypes.byref(c_plant) if c_plant is not None else None, z.ctypes.data,
                                            u.ctypes.data, T.ctypes.data, sat.ctypes.data, ctypes.byref(nv),
                                            ctypes.byref(stop))
        del keep
        out = {"z": z, "u": u, "saturated": sat}
    else:
        zbar, v, u_cl, r_star = (np.empty((n, w)) for w in (ZBAR.size, V.size, U.size, 6))
        c_plant, keep = _plant_struct(None, P, n_steps, dt, substeps)
        code = lib.slungload_simulate_attitude(n_steps, dt, METHODS[method], z0.ctypes.data, jets.ctypes.data,
                                               jets.shape[-1], P.ctypes.data, G.ctypes.data,
                                               ctypes.byref(c_plant) if c_plant is not None else None, zbar.ctypes.data,
                                               v.ctypes.data, u_cl.ctypes.data, r_star.ctypes.data, T.ctypes.data,
                                               ctypes.byref(nv), ctypes.byref(stop))
        out = {"zbar": zbar, "v": v, "u_cl": u_cl, "r_star": r_star}
    _check(code, f"the {stepper} C stepper")
    out.update(T=T, n_valid=int(nv.value), code=code, stop=stop)
    return out


def run_hybrid(lib, z0, jets, P, G, n_steps: int, dt: float, method: str, plant, substeps: int,
               refuse_slack: bool, max_events: int = 1024) -> dict:
    """One run of slungload_simulate_hybrid (``plant`` a Plant with ``cables="hybrid"``): the samples,
    the cable modes ``taut`` (n, 2), the cable log ``events`` as tuples ``(t, cable, kind, impulse,
    other_impulse, speed, shortening)``, ``open_shortening``, ``n_valid``, the outcome ``code`` and the ``stop``.
    A log longer than ``max_events`` runs again with room for all of it."""
    n = n_steps + 1
    z0 = np.ascontiguousarray(z0, dtype=np.float64)
    c_plant, keep = _plant_struct(plant, P, n_steps, dt, substeps)
    cables = CCables(float(plant.restitution), float(plant.stick_speed), int(bool(refuse_slack)))
    while True:
        z, u, T = np.empty((n, Z.size)), np.empty((n, U.size)), np.empty((n, 2))
        sat, taut = np.zeros(n, dtype=np.uint8), np.zeros((n, 2), dtype=np.uint8)
        events, n_events, short = (CCableEvent * max_events)(), ctypes.c_long(0), np.zeros(2)
        nv, stop = ctypes.c_long(0), CStop()
        code = lib.slungload_simulate_hybrid(n_steps, dt, METHODS[method], z0.ctypes.data, jets.ctypes.data,
                                             jets.shape[-1], P.ctypes.data, G.ctypes.data, ctypes.byref(c_plant),
                                             ctypes.byref(cables), z.ctypes.data, u.ctypes.data, T.ctypes.data,
                                             sat.ctypes.data, taut.ctypes.data, events, max_events,
                                             ctypes.byref(n_events), short.ctypes.data, ctypes.byref(nv),
                                             ctypes.byref(stop))
        _check(code, "slungload_simulate_hybrid")
        if n_events.value <= max_events:
            break
        max_events = int(n_events.value)
    del keep
    log = [(e.t, e.cable, e.kind, e.impulse, e.other_impulse, e.speed, e.shortening) for e in events[: n_events.value]]
    return {"z": z, "u": u, "T": T, "saturated": sat, "taut": taut, "events": log, "open_shortening": short,
            "n_valid": int(nv.value), "code": code, "stop": stop}


def _plant_struct(plant, model_P, n_steps, dt, substeps: int = 0):
    """The slungload_plant struct for a Plant and a sampling (None and continuous: a NULL plant), and the
    arrays it points to.  With m substeps the forces are sampled at t = j dt/(2m)."""
    if plant is None:
        if not substeps:
            return None, None
        return CPlant(None, None, None, (ctypes.c_double * 2)(np.inf, np.inf), substeps), None
    m = max(1, substeps)
    P, F, noise = plant.true_params(model_P), plant.forces(n_steps * m, dt / m), plant.noise(n_steps)
    s = CPlant(P.ctypes.data if plant.params is not None else None,
               F.ctypes.data if F is not None else None,
               noise.ctypes.data if noise is not None else None,
               (ctypes.c_double * 2)(*plant.limits()), substeps)
    return s, (P, F, noise)


def run_into(lib, z0, jets, P, G, n_steps: int, dt: float, method: str, z, u, T):
    """One slungload_simulate run into the given (n, ·) buffers; returns ``(n_valid, code, stop)``."""
    nv, stop = ctypes.c_long(0), CStop()
    code = lib.slungload_simulate(n_steps, dt, METHODS[method], z0.ctypes.data, jets.ctypes.data, jets.shape[-1],
                                  P.ctypes.data, G.ctypes.data, z.ctypes.data, u.ctypes.data, T.ctypes.data,
                                  ctypes.byref(nv), ctypes.byref(stop))
    _check(code, "slungload_simulate")
    return int(nv.value), code, stop

