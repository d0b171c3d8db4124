"""Load the generated kernels (C or NumPy backend) behind one validated API.

The wrappers are built from ``generated/manifest.json``: no hand-written code
per kernel.  Each wrapper converts and checks its arguments (dtype, shape,
finiteness, parameter constraints), broadcasts the batch axes, calls the
backend, and raises a named error when a kernel fails (ū outside the domain)
or returns non-finite values for finite inputs.
"""

from __future__ import annotations

import threading
from functools import cache
from pathlib import Path

import numpy as np

from ..arrays import all_finite, as_real_array, batch_shape, first_index
from ..artifacts import generated_dir, manifest_at, numpy_module_at
from ..errors import AttitudeLawError, DomainError, SingularTransformError, SlungloadError
from ..layout import STATUS, Z
from ..layout import P as P_
from ..params import Gains, Params, gain_array, known_valid, param_array
from . import build, clib, fastcall, nplib
from .outputs import check_into, out_arrays
from .validate import state_violation, state_violation_at, transformed_state_violation

__all__ = ["load_kernels", "Kernels", "generated_dir"]

BACKENDS = ("c", "numpy")


def _convert(arg: dict, value):
    name, size = arg["name"], arg["size"]
    if name == "P":
        return param_array(value, name)
    if name == "gains":
        return gain_array(value, name)
    return as_real_array(value, name, size)


class Kernel:
    """One generated kernel with its argument checks.  Call it like the generated function."""

    def __init__(self, meta: dict, backend: str, impl, point, domain_ok, checked=None, fast=None):
        self.meta = meta
        self._fast_call, self._fast_kernel = fast if fast is not None else (None, None)  # kernels/fastcall.py
        # the one-call fast paths: one state of exact float64 arrays (C: slungload_<name>_checked), and
        # batches whose checks (Z~, finite outputs) run in C (slungload_<name>_batch_checked)
        self._checked, self._checked_batch = checked if checked is not None else (None, None)
        self._fast_sig = tuple((a["size"], a["name"]) for a in meta["inputs"])
        self._domain_ok = domain_ok  # (z, P) -> bool for one state: the backend's own check of Z~
        self.name = meta["name"]
        self.backend = backend
        self._impl = impl
        self._point = point
        self.inputs = meta["inputs"]
        self.outputs = meta["outputs"]
        self.__doc__ = _docstring(meta)
        self.__name__ = self.name

    def __repr__(self):
        args = ", ".join(a["name"] for a in self.inputs)
        return f"<slungload kernel {self.name}({args}) [{self.backend}]>"

    def __call__(self, *args, out=None):
        if self._fast_call is not None and out is None:  # one state, in the extension: None asks for the rest
            result = self._fast_call(self._fast_kernel, args)
            if result is not None:
                return result
        if out is not None:
            return self._call_into(args, out)
        if self._checked is not None and len(args) == len(self._fast_sig):
            outs = self._fast(args)
            if outs is not None:
                return outs[0] if len(outs) == 1 else tuple(outs)
        self._check_arity(args)
        if self._checked_batch is not None:
            outs = self._fast_batch(args)
            if outs is not None:
                return outs[0] if len(outs) == 1 else tuple(outs)
        outs = self._full(args)
        return outs[0] if len(outs) == 1 else tuple(outs)

    def _check_arity(self, args):
        if len(args) != len(self.inputs):
            names = ", ".join(a["name"] for a in self.inputs)
            raise TypeError(f"{self.name}() takes {len(self.inputs)} arguments ({names}); got {len(args)}")

    def _full(self, args, into=None):
        """The full path: it converts and checks in argument order, and words the first error;
        ``into``, a function of the batch shape, gives the arrays to write the outputs into."""
        arrays = {a["name"]: _convert(a, v) for a, v in zip(self.inputs, args)}
        batch = batch_shape(arrays)
        if not self.meta["composite"]:  # composites check the domain themselves (status 3)
            self._check_domain(arrays, batch)
        given = into(batch, arrays) if into is not None else None
        if self.backend == "c":  # C raises no floating-point warnings
            outs, first_failure = self._impl(arrays, batch, given)
        else:
            with np.errstate(all="ignore"):
                outs, first_failure = self._impl(arrays, batch, given)
        if first_failure is not None:
            item = [np.ascontiguousarray(np.broadcast_to(a, batch + a.shape[-1:])[first_failure]) for a in arrays.values()]
            with np.errstate(all="ignore"):
                status = self._point(item)[1]
            raise _status_error(self.name, status, first_failure, dict(zip(arrays, item)))
        for o, out in zip(self.outputs, outs):
            if not all_finite(out):
                index = first_index(~np.isfinite(out))
                raise DomainError(
                    f"{self.name}: output {o['name']} is not finite at index {index} although every input is: "
                    "the state is outside the domain where this kernel is defined (slc.check_state(z, P) says why)"
                )
        return outs

    def _call_into(self, args, out):
        """``kernel(*args, out=...)``: the outputs written into the caller's arrays (one array, or a
        tuple of one per output), checked first (:mod:`.outputs`); returns them.  Where the kernel
        raises, their contents are unspecified."""
        self._check_arity(args)
        given = out_arrays(self.name, self.outputs, out)

        def into(batch, arrays):
            return check_into(self.name, self.outputs, given, batch, arrays)

        outs = self._fast_batch(args, into) if self._checked_batch is not None else None
        if outs is None:
            outs = self._full(args, into)
        return outs[0] if len(outs) == 1 else tuple(outs)

    def _fast(self, args):
        """One state, every argument an exact 1-D float64 array of its size (P and gains known valid,
        or Params/Gains): one C call checks the inputs' finiteness, Z~ and the outputs' finiteness.
        None when the arguments or any check ask for the full path, which then says what is wrong."""
        arrays = []
        for a, (size, name) in zip(args, self._fast_sig):
            if type(a) is np.ndarray:
                if a.dtype != np.float64 or a.shape != (size,):
                    return None
                if name in ("P", "gains") and not known_valid(a, name):
                    return None
            elif name == "P" and type(a) is Params:
                a = a._array
            elif name == "gains" and type(a) is Gains:
                a = a._array
            else:
                return None
            arrays.append(a)
        outs, status = self._checked(arrays)
        return None if status else outs

    def _fast_batch(self, args, into=None):
        """A batch through the C checked batch, which checks the inputs' finiteness, Z~ and the
        outputs' finiteness: float64 arrays of the right width (other than P and gains, validated as
        always) go as they are, the others converted and checked as on the full path.  None when
        anything asks for the full path (a bad argument, one state, an empty batch, where C checks
        nothing, or a failed check), which then checks in argument order and words the error."""
        arrays = {}
        try:
            for meta, a in zip(self.inputs, args):
                name = meta["name"]
                if (name not in ("P", "gains") and type(a) is np.ndarray and a.dtype == np.float64 and a.ndim
                        and a.shape[-1] == meta["size"]):
                    arrays[name] = a  # its finiteness is checked in C
                else:
                    arrays[name] = _convert(meta, a)
            batch = batch_shape(arrays)
        except SlungloadError:  # the full path reports the first bad argument, in order
            return None
        if batch == () or 0 in batch:
            return None
        if into is None:
            outs, first_failure = self._checked_batch(arrays, batch)
        else:
            outs, first_failure = self._checked_batch(arrays, batch, into(batch, arrays))
        return outs if first_failure is None else None

    def _check_domain(self, arrays, batch):
        requires = self.meta.get("requires", "")
        if not requires:
            return
        with np.errstate(all="ignore"):  # huge inputs may overflow the norms: the check still says no
            self._check_domain_of(requires, arrays, batch)

    def _check_domain_of(self, requires, arrays, batch):
        if requires == "z_domain":
            z = arrays["z"] if "z" in arrays else arrays["zbar"][..., : Z.size]
            P = arrays["P"]
            if batch == () and self._domain_ok(z, P):
                return
            z = np.broadcast_to(z, batch + z.shape[-1:])
            P = np.broadcast_to(P, batch + P.shape[-1:])
            message = state_violation(z, P, manifold=False)
        else:  # "x_domain": X~ of SPEC §6; "x_law_domain": also theta < pi/4, where the theta law lives
            x = arrays["x"]
            x = np.broadcast_to(x, batch + x.shape[-1:])
            message = transformed_state_violation(x, np.pi / 4 if requires == "x_law_domain" else np.pi)
        if message is not None:
            raise DomainError(f"{self.name}: {message}")

    def unchecked(self, *arrays):
        """Evaluate one point with no argument checks: the fast path for inner loops.

        Every argument must be a C-contiguous float64 array of exactly the documented size
        (no batch axes).  Returns the outputs; raises :class:`SingularTransformError` where
        the kernel reports a failure, but does not check the outputs for finiteness.
        """
        with np.errstate(all="ignore"):
            outs, status = self._point(arrays)
        if status:
            raise _status_error(self.name, status, (), dict(zip((a["name"] for a in self.inputs), arrays)))
        return outs[0] if len(outs) == 1 else tuple(outs)


def _status_error(name: str, status: int, index, item: dict) -> Exception:
    """The exception for a kernel's status code (SLUNGLOAD_* of the generated header) at one batch item;
    the code itself is its ``status`` attribute."""
    exc = _status_exception(name, status, index, item)
    exc.status = status
    return exc


def _status_exception(name: str, status: int, index, item: dict) -> Exception:
    at = f" at batch index {index}" if index else ""
    if status == STATUS["ATTITUDE_UNDEFINED"]:
        return AttitudeLawError(f"{name}: the attitude law is undefined{at}: r_i.n_i <= 0 or |u_cl,i| = 0 (SPEC §8)")
    if status == STATUS["OUTSIDE_DOMAIN"]:
        z = item["z"] if "z" in item else item["zbar"][: Z.size]
        with np.errstate(all="ignore"):
            found = state_violation_at(np.asarray(z, float), np.asarray(item["P"], float), manifold=False)
        detail = f": {found[2]}" if found else ""
        return DomainError(f"{name}: z is outside the domain Z~{at}{detail}")
    return SingularTransformError(
        f"{name}: B_R is rank-deficient or not finite{at}: the state is outside the domain Z-tilde of the input "
        "transformation (slc.check_state(z, P) says why)"
    )


def _docstring(meta: dict) -> str:
    lines = [meta["summary"], "", meta["equation"] + ".", "", "Parameters", "----------"]
    for a in meta["inputs"]:
        lines.append(f"{a['name']} : array_like, shape (..., {a['size']})")
        lines.append(f"    {a['doc']}")
        lines += [f"    [{i}] {e}" for i, e in enumerate(a["entries"])]
    lines.append("out : ndarray or tuple of ndarrays, optional")
    lines.append("    Arrays to write the outputs into (float64, C-contiguous, writeable, of the outputs' shapes")
    lines.append("    for the batch, overlapping no input); they are returned.  Where the kernel raises, their")
    lines.append("    contents are unspecified.")
    lines += ["", "Returns", "-------"]
    for o in meta["outputs"]:
        shape = ", ".join(["..."] + [str(s) for s in o["shape"]])
        lines.append(f"{o['name']} : ndarray, shape ({shape})")
        lines.append(f"    {o['doc']}")
    return "\n".join(lines)


# ---------------------------------------------------------------------------
# Loading
# ---------------------------------------------------------------------------
class Kernels:
    """The generated kernels of one backend, as attributes named after the math.

    Use :func:`load_kernels` to get one.  ``kernels.names`` lists them and
    ``kernels.manifest`` holds the layouts and op counts.
    """

    def __init__(self, backend: str, manifest: dict, impls: dict, lib=None, module=None):
        self.backend = backend
        self.manifest = manifest
        self.lib = lib  # the ctypes library of the C backend (None for NumPy)
        self.module = module  # the generated NumPy module (None for C)
        self.names = tuple(impls)
        self._state_ok = fastcall.function(lib, "slungload_check_state", (Z.size, P_.size), (0, 0)) if lib else None
        for name, kernel in impls.items():
            setattr(self, name, kernel)

    def state_ok(self, z: np.ndarray, P: np.ndarray) -> bool:
        """True when one float64 state (18,) is on the manifold and in Z̃, by this backend's own
        check (``slungload_check_state`` in C, :func:`~slungload_codegen.kernels.validate.state_violation`
        otherwise); the fast path of inner loops.  Use :func:`~slungload_codegen.check_state` to
        learn why not."""
        if self.lib is not None:  # the extension first (kernels/fastcall.py; None: not exact arrays)
            ok = self._state_ok[0](self._state_ok[1], (z, P)) if self._state_ok is not None else None
            return clib.state_ok(self.lib, z, P) if ok is None else ok
        with np.errstate(all="ignore"):
            return state_violation(z, P) is None

    def __repr__(self):
        return f"<slungload kernels [{self.backend}]: {', '.join(self.names)}>"

    def input_transform_condition(self, z, P) -> np.ndarray:
        """Condition number of B_R(z) (2-norm), shape ``z``'s batch.

        ū solves ``B_R u = ν̄ − A_R`` (SPEC §5); its relative error grows like this number, which
        rises without bound as the state nears the edge of Z̃ (θ → 0, |δ| → 0).  Watch it to see
        the input transformation degrade before it fails.
        """
        _, B = self.R_affine(z, P)
        return np.linalg.cond(B)


_lock = threading.Lock()


def load_kernels(backend: str = "c") -> Kernels:
    """Load the generated kernels.

    Parameters
    ----------
    backend : {"c", "numpy"}
        ``"c"`` compiles ``generated/``'s C files on first use (side by side; cached
        by content hash, see :mod:`slungload_codegen.kernels.build`) and calls it
        through ctypes; it raises :class:`~slungload_codegen.errors.CompilerError`
        when no C compiler is available.  ``"numpy"`` needs nothing but NumPy.

    Examples
    --------
    >>> import slungload_codegen as slc
    >>> k = slc.load_kernels("numpy")
    >>> k.tensions(slc.paper_initial_state(), [0, 0, 20, 0, 0, 30], slc.Params()).shape
    (2,)
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}; got {backend!r}")
    with _lock:
        return _load(backend, str(generated_dir()))


@cache
def _load(backend: str, where: str) -> Kernels:
    src = Path(where)
    manifest = manifest_at(where)
    if backend == "numpy":
        module = numpy_module_at(where)
        impls = {
            k["name"]: Kernel(k, backend, nplib.kernel_impl(getattr(module, k["name"]), k),
                              nplib.kernel_point(getattr(module, k["name"]), k), nplib.domain_ok(module))
            for k in manifest["kernels"]
        }
        return Kernels(backend, manifest, impls, module=module)
    lib = clib.load(str(build.build(src)))
    domain_ok = clib.domain_ok(lib)
    impls = {}
    for k in manifest["kernels"]:
        point = clib.kernel_point(lib, k)  # one set of per-thread scratch buffers, shared by both paths
        impls[k["name"]] = Kernel(k, backend, clib.kernel_impl(lib, k, point), point, domain_ok,
                                  clib.kernel_checked(lib, k), fastcall.register(lib, k))
    return Kernels(backend, manifest, impls, lib)
