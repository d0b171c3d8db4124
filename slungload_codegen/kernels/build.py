"""Build the generated C into a shared library, cached by content hash.

The generated C is several translation units (``slungload_runtime.c`` and the kernels' parts);
they are compiled to objects side by side, one compiler per CPU, and linked into one library.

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

from ..errors import CompilerError

CFLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-fno-math-errno")
HEADER = "slungload_kernels.h"


def sources(src_dir: Path) -> list[Path]:
    """The generated C files of ``src_dir`` (slungload_runtime.c and the kernels' parts), as its
    manifest names them (not a glob: an old install's files beside them are not compiled)."""
    from ..artifacts import manifest_at

    return [Path(src_dir) / name for name in manifest_at(str(src_dir)).get("c_sources", [])]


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
        + "; set $CC to choose one). " + _NUMPY_HINT
    )


_NUMPY_HINT = ("Without a working C compiler use the NumPy backend: load_kernels('numpy') or "
               "PaperController(..., backend='numpy') from Python, --backend numpy on the command line.")


def _usable_library(path: Path) -> bool:
    """True when ``path`` is a complete shared library (an ELF/Mach-O file that loads)."""
    from .clib import loads

    try:
        return path.is_file() and path.stat().st_size >= 1024 and loads(str(path))
    except OSError:
        return False


def _writable_dir(preferred: Path) -> Path:
    """``preferred`` if it is (or can be made) a writable directory, else a per-user temporary one."""
    try:
        preferred.mkdir(parents=True, exist_ok=True)
        if preferred.is_dir() and os.access(preferred, os.W_OK | os.X_OK):
            return preferred
    except OSError:
        pass
    fallback = Path(tempfile.gettempdir()) / f"slungload_codegen-{os.getuid() if hasattr(os, 'getuid') else 'user'}"
    try:
        fallback.mkdir(mode=0o700, exist_ok=True)
    except OSError as exc:
        raise CompilerError(f"no writable cache directory for the C backend: {preferred} is not usable and "
                            f"{fallback} could not be created ({exc}); set $SLUNGLOAD_CACHE_DIR to a writable "
                            "folder. " + _NUMPY_HINT) from None
    return fallback


def build(src_dir: Path) -> Path:
    """Compile ``src_dir``'s generated C (if not cached) and return the path of the library.

    A cached library that is truncated or does not load is rebuilt; a cache directory that is
    not a writable folder (``$SLUNGLOAD_CACHE_DIR`` pointing at a file, a read-only folder) falls
    back to a per-user temporary folder; a compiler that exits 0 without writing a usable library
    raises :class:`CompilerError`.
    """
    h = hashlib.sha256()
    files = sources(src_dir)
    if not files:
        raise CompilerError(f"no generated C (slungload_*.c) in {src_dir}; run `make derive`. " + _NUMPY_HINT)
    for path in files + [Path(src_dir) / HEADER]:
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return compile_cached("libslungload", h.digest(), ["-lm"], "the generated C", _NUMPY_HINT,
                          parts=[str(p) for p in files])


def _compile_objects(cc: str, parts: list[str], folder: str, hint: str, what: str) -> list[str]:
    """Each of ``parts`` compiled to an object in ``folder``, one compiler per CPU at a time."""
    from concurrent.futures import ThreadPoolExecutor

    flags = [f for f in CFLAGS if f != "-shared"]
    objects = [os.path.join(folder, f"{i}-{Path(p).stem}.o") for i, p in enumerate(parts)]

    def one(job):
        src, obj = job
        cmd = [cc, *flags, "-c", src, "-o", obj]
        try:
            return cmd, subprocess.run(cmd, capture_output=True, text=True)
        except OSError as exc:
            raise CompilerError(f"could not run the C compiler {cc}: {exc}. " + hint) from None

    jobs = sorted(zip(parts, objects), key=lambda job: -os.path.getsize(job[0]))  # the longest first
    with ThreadPoolExecutor(max_workers=max(1, min(len(parts), os.cpu_count() or 1))) as pool:
        for cmd, out in pool.map(one, jobs):
            if out.returncode != 0:
                raise CompilerError(f"compiling {what} failed ({' '.join(cmd)}):\n{out.stderr}\n" + hint)
    return objects


def compile_cached(prefix: str, key: bytes, args: list[str], what: str, hint: str = "",
                   parts: list[str] = ()) -> Path:
    """The shared library ``{prefix}-{hash}.so`` of ``cc CFLAGS -o LIB args``, compiled unless cached.

    ``key`` identifies the sources (the hash adds the compiler command, its version and the
    platform); the library is compiled into a temporary file and moved into place (see the module
    docstring); ``what`` and ``hint`` name the sources and the way out in the errors.  ``parts``:
    translation units compiled to objects side by side (one compiler per CPU) and linked with ``args``."""
    cc, version = find_compiler()
    h = hashlib.sha256(key)
    h.update(" ".join((cc,) + CFLAGS).encode() + b"\0" + version.encode() + sys.platform.encode())
    name = f"{prefix}-{h.hexdigest()[:24]}.so"
    preferred = cache_dir()
    if _usable_library(preferred / name):
        return preferred / name
    folder = _writable_dir(preferred)
    lib = folder / name
    if folder != preferred and _usable_library(lib):
        return lib
    fd, tmp = tempfile.mkstemp(prefix=".build-", suffix=".so", dir=folder)
    os.close(fd)
    objects_dir = tempfile.mkdtemp(prefix=".objects-", dir=folder) if parts else None
    try:
        objects = _compile_objects(cc, list(parts), objects_dir, hint, what) if parts else []
        cmd = [cc, *CFLAGS, "-o", tmp, *objects, *args]
        try:
            out = subprocess.run(cmd, capture_output=True, text=True)
        except OSError as exc:
            raise CompilerError(f"could not run the C compiler {cc}: {exc}. " + hint) from None
        if out.returncode != 0:
            raise CompilerError(f"compiling {what} failed ({' '.join(cmd)}):\n{out.stderr}\n" + hint)
        if not _usable_library(Path(tmp)):
            raise CompilerError(f"the C compiler {cc} exited 0 but did not write a loadable library "
                                f"({' '.join(cmd)}); check $CC. " + hint)
        os.replace(tmp, lib)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if objects_dir:
            shutil.rmtree(objects_dir, ignore_errors=True)
    return lib
