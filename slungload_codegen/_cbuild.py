"""Build the generated C into a shared library, cached by content hash.

The cache key covers the C sources, the compiler command and its version, so
a stale library is never loaded after ``make derive``.  The library is
compiled into a temporary file and moved into place, which makes concurrent
builds (two processes, or two threads) safe: the last rename wins and every
loader sees a complete file.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from functools import cache
from pathlib import Path

from .errors import CompilerError

CFLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-fno-math-errno")
SOURCES = ("slungload_kernels.c", "slungload_kernels.h")


def cache_dir() -> Path:
    """``$SLUNGLOAD_CACHE_DIR``, else ``$XDG_CACHE_HOME/slungload_codegen``, else ``~/.cache/slungload_codegen``."""
    if os.environ.get("SLUNGLOAD_CACHE_DIR"):
        return Path(os.environ["SLUNGLOAD_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "slungload_codegen"


@cache
def find_compiler() -> tuple[str, str]:
    """The C compiler (``$CC``, else cc, gcc, clang) and its ``--version`` text."""
    candidates = [os.environ["CC"]] if os.environ.get("CC") else ["cc", "gcc", "clang"]
    for cc in candidates:
        path = shutil.which(cc)
        if path is None:
            continue
        try:
            out = subprocess.run([path, "--version"], capture_output=True, text=True, timeout=60)
        except (OSError, subprocess.SubprocessError):
            continue
        if out.returncode == 0:
            return path, out.stdout
    raise CompilerError(
        "the C backend needs a C compiler, and none was found (looked for "
        + ", ".join(candidates)
        + "; set $CC to choose one). load_kernels('numpy') works without one."
    )


def build(src_dir: Path) -> Path:
    """Compile ``src_dir``'s generated C (if not cached) and return the path of the library."""
    cc, version = find_compiler()
    h = hashlib.sha256()
    for name in SOURCES:
        h.update(name.encode() + b"\0" + (src_dir / name).read_bytes() + b"\0")
    h.update(" ".join((cc,) + CFLAGS).encode() + b"\0" + version.encode() + sys.platform.encode())
    key = h.hexdigest()[:24]
    lib = cache_dir() / f"libslungload-{key}.so"
    if lib.exists():
        return lib
    lib.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".build-", suffix=".so", dir=lib.parent)
    os.close(fd)
    try:
        cmd = [cc, *CFLAGS, "-o", tmp, str(src_dir / "slungload_kernels.c"), "-lm"]
        out = subprocess.run(cmd, capture_output=True, text=True)
        if out.returncode != 0:
            raise CompilerError(f"compiling the generated C failed ({' '.join(cmd)}):\n{out.stderr}")
        os.replace(tmp, lib)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return lib
