"""The C runtime's API, read from the one place that states it: ``runtime/c/slungload_runtime.h``,
copied verbatim into ``generated/slungload_kernels.h``.

:func:`structs` turns every ``typedef struct { ... } NAME;`` of the header into a
``ctypes.Structure`` and :func:`prototypes` every function declaration into its ctypes return
and argument types, so the ctypes side is built from the header and never restated by hand.
The header's C subset is small: scalar fields and arguments (``int``, ``long``, ``double``),
fixed arrays sized by a ``SLUNGLOAD_*`` constant or a number, and pointers (to a struct of the
header: a typed pointer; ``long *``: a pointer to a ``c_long``; any other: an address, ``c_void_p``).
"""

from __future__ import annotations

import ctypes
import re
from functools import cache
from pathlib import Path

__all__ = ["header_text", "constants", "structs", "prototypes", "declare"]

_SCALARS = {"int": ctypes.c_int, "long": ctypes.c_long, "double": ctypes.c_double, "void": None,
            "unsigned char": ctypes.c_ubyte}
_STRUCT = re.compile(r"typedef struct \{(?P<body>[^}]*)\}\s*(?P<name>\w+)\s*;", re.S)
_FIELD = re.compile(r"^\s*(?P<type>(?:const\s+)?[\w ]+?)\s*(?P<ptr>\*?)\s*(?P<name>\w+)(?:\[(?P<size>\w+)\])?\s*;", re.M)
_PROTO = re.compile(r"^(?P<ret>(?:const |unsigned )?\w+)\s+(?P<name>slungload_\w+)\((?P<args>[^)]*)\);", re.M)
_DEFINE = re.compile(r"^#define (SLUNGLOAD_\w+) (-?\d+)\b", re.M)


RUNTIME_BANNER = "Copied verbatim from runtime/c/slungload_runtime.h"


@cache
def header_text(path: str) -> str:
    """The runtime's part of the generated header at ``path`` (from its banner on; the layout
    constants before it are kept for the array sizes), comments removed."""
    text = Path(path).read_text()
    if RUNTIME_BANNER not in text:
        raise ValueError(f"{path} has no part copied from runtime/c/slungload_runtime.h")
    head, runtime = text.split(RUNTIME_BANNER, 1)
    # to the generated lanes' declarations that the template puts after it (internal, not the API)
    runtime = runtime.split("*/", 1)[1].split("\n#if SLUNGLOAD_LANES_AVX\n", 1)[0]
    defines = "\n".join(line for line in head.splitlines() if line.startswith("#define SLUNGLOAD_"))
    return defines + "\n" + re.sub(r"/\*.*?\*/", "", runtime, flags=re.S)


def constants(text: str) -> dict[str, int]:
    """The integer ``#define SLUNGLOAD_* N`` of the header."""
    return {name: int(value) for name, value in _DEFINE.findall(text)}


def _scalar(ctype: str):
    ctype = ctype.replace("const ", "").strip()
    if ctype not in _SCALARS:
        raise ValueError(f"the C runtime API uses a type this reader does not know: {ctype!r}")
    return _SCALARS[ctype]


def structs(text: str) -> dict[str, type]:
    """``name -> ctypes.Structure`` of every ``typedef struct`` of the header, fields in order."""
    sizes = constants(text)
    out = {}
    for m in _STRUCT.finditer(text):
        fields = []
        for f in _FIELD.finditer(m.group("body")):
            ctype, pointer, name, size = f.group("type"), f.group("ptr"), f.group("name"), f.group("size")
            base = ctypes.c_void_p if pointer else _scalar(ctype)
            if size is not None:
                base = base * (int(size) if size.isdigit() else sizes[size])
            fields.append((name, base))
        out[m.group("name")] = type(m.group("name"), (ctypes.Structure,),
                                    {"_fields_": fields, "__doc__": f"ctypes mirror of {m.group('name')} (C header)"})
    return out


def _argument(decl: str, known: dict):
    decl = " ".join(decl.split())
    if "*" not in decl:
        return _scalar(decl.rsplit(" ", 1)[0])
    base = decl.split("*")[0].replace("const ", "").strip()
    if base in known:
        return ctypes.POINTER(known[base])
    if base == "long":
        return ctypes.POINTER(ctypes.c_long)
    return ctypes.c_void_p


def prototypes(text: str, known: dict | None = None) -> dict[str, tuple]:
    """``name -> (restype, [argtypes])`` of every function the header declares."""
    known = structs(text) if known is None else known
    out = {}
    for m in _PROTO.finditer(text):
        args = [a for a in (s.strip() for s in m.group("args").split(",")) if a and a != "void"]
        out[m.group("name")] = (_scalar(m.group("ret")), [_argument(a, known) for a in args])
    return out


def declare(lib, text: str, known: dict) -> None:
    """Set the ctypes signature of every function of the header on the loaded library ``lib``."""
    for name, (restype, argtypes) in prototypes(text, known).items():
        fn = getattr(lib, name)
        fn.restype, fn.argtypes = restype, argtypes
