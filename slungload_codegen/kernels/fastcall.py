"""The one-state fast path of the C backend's checked calls as a CPython extension (``fastcall.c``).

Built at first use against Python's and NumPy's headers (cached like the kernels' library); where
it cannot be built (no headers, no compiler) or ``$SLUNGLOAD_FASTCALL`` is ``0``, :func:`module`
is None and the kernels call through ctypes as before.  The extension takes the happy path only
and returns None for anything else, so the results and the errors are the ctypes path's
(tests/test_fast_path.py runs the same calls both ways).
"""

from __future__ import annotations

import ctypes
import importlib.machinery
import importlib.util
import os
import sys
import sysconfig
from functools import cache
from pathlib import Path

import numpy as np

from ..errors import CompilerError
from .build import compile_cached

__all__ = ["module", "register"]

SOURCE = Path(__file__).resolve().parent / "fastcall.c"
_KINDS = {"P": 1, "gains": 2}
MAX_ARGS = 8  # FASTCALL_MAX of fastcall.c: inputs + outputs


@cache
def module():
    """The compiled extension module, or None (see the module docstring)."""
    if os.environ.get("SLUNGLOAD_FASTCALL", "1") == "0":
        return None
    include = sysconfig.get_paths().get("include") or ""
    if not os.path.exists(os.path.join(include, "Python.h")):
        return None
    key = b"\0".join([sys.version.encode(), np.__version__.encode()])
    try:
        lib = compile_cached("slungload-fastcall", {SOURCE.name: SOURCE.read_bytes()},
                             ["-std=c11", f"-I{include}", f"-I{np.get_include()}"], [], "the fast-call extension",
                             key=key)
        loader = importlib.machinery.ExtensionFileLoader("slungload_fastcall", str(lib))
        spec = importlib.util.spec_from_file_location("slungload_fastcall", str(lib), loader=loader)
        mod = importlib.util.module_from_spec(spec)
        loader.exec_module(mod)
    except (CompilerError, OSError, ImportError):
        return None
    return mod


def register(lib, meta: dict):
    """``(call, kernel)`` for the kernel's ``slungload_<name>_checked``, or None (no checked call,
    or no extension)."""
    return function(lib, f"slungload_{meta['name']}_checked", tuple(a["size"] for a in meta["inputs"]),
                    tuple(_KINDS.get(a["name"], 0) for a in meta["inputs"]),
                    tuple(tuple(o["shape"]) for o in meta["outputs"]))


def function(lib, name: str, sizes: tuple, kinds: tuple, shapes: tuple = ()):
    """``(call, kernel)`` for the C function ``name`` of ``lib`` taking arrays of ``sizes`` (each
    of ``kinds``: 0 any values, 1 valid P, 2 valid gains, 3 a Python float or a one-entry array)
    and writing arrays of ``shapes``; without
    shapes, a check whose call gives True or False.  None where the extension is not available."""
    from .. import params

    mod = module()
    fn = getattr(lib, name, None) if mod is not None else None
    if fn is None or len(sizes) + len(shapes) > MAX_ARGS:
        return None
    address = ctypes.cast(fn, ctypes.c_void_p).value
    kernel = mod.register(address, sizes, kinds, shapes, params._VALID, params._VALID_GAINS, params.Params,
                          params.Gains)
    return mod.call, kernel
