"""Build the generated C into a shared library, cached by content hash, in a private folder.

The generated C is several translation units (``slungload_runtime.c`` and the kernels' parts);
they are compiled to objects side by side, one compiler per CPU, and linked into one library.

The cache key covers the C sources, the compiler command and its version, so
a stale library is never loaded after ``make derive``.  Every build happens inside the cache
folder, which must be private (:mod:`.private`: ours, mode 0700, no link; a planted or shared one is
refused with :class:`~slungload_codegen.errors.UnsafeFolderError`): the sources are copied into a
fresh scratch folder there (files created exclusively), the key is the hash of exactly the bytes
compiled, the library is linked into a temporary file and renamed into place, which makes
concurrent builds (two processes, or two threads) safe: the last rename wins and every loader sees
a complete file that never left the folder.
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

from ..errors import CompilerError, UnsafeFolderError
from .private import check_file, private_folder, scratch, write_new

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
        return check_file(path) and path.stat().st_size >= 1024 and loads(str(path))
    except OSError:
        return False


def _private_dir(preferred: Path) -> Path:
    """``preferred`` if it is (or can be made) a private writable folder, else the per-user temporary one
    (``$TMPDIR/slungload_codegen-UID``, private too).  A folder that exists but is not private is
    refused (UnsafeFolderError), never silently passed over."""
    try:
        folder = private_folder(preferred)
        if os.access(folder, os.W_OK | os.X_OK):
            return folder
    except UnsafeFolderError:
        raise
    except OSError:
        pass
    fallback = Path(tempfile.gettempdir()) / f"slungload_codegen-{os.getuid() if hasattr(os, 'getuid') else 'user'}"
    try:
        return private_folder(fallback, "the fallback cache folder")
    except OSError as exc:
        raise CompilerError(f"no writable cache directory for the C backend: {preferred} is not usable and "
                            f"{fallback} could not be created ({exc}); set $SLUNGLOAD_CACHE_DIR to a writable "
                            "folder. " + _NUMPY_HINT) from None


def build(src_dir: Path) -> Path:
    """Compile ``src_dir``'s generated C (if not cached) and return the path of the library.

    A cached library that is truncated or does not load is rebuilt; a cache directory that is
    not a writable folder (``$SLUNGLOAD_CACHE_DIR`` pointing at a file, a read-only folder) falls
    back to a per-user temporary folder; one that is not private raises
    :class:`~slungload_codegen.errors.UnsafeFolderError`; a compiler that exits 0 without writing a
    usable library raises :class:`CompilerError`.
    """
    files = sources(src_dir)
    if not files:
        raise CompilerError(f"no generated C (slungload_*.c) in {src_dir}; run `make derive`. " + _NUMPY_HINT)
    texts = {path.name: path.read_bytes() for path in files + [Path(src_dir) / HEADER]}
    return compile_cached("libslungload", texts, [], ["-lm"], "the generated C", _NUMPY_HINT)


def _run(cmd: list[str], what: str, hint: str):
    try:
        out = subprocess.run(cmd, capture_output=True, text=True)
    except OSError as exc:
        raise CompilerError(f"could not run the C compiler {cmd[0]}: {exc}. " + hint) from None
    if out.returncode != 0:
        raise CompilerError(f"compiling {what} failed ({' '.join(cmd)}):\n{out.stderr}\n" + hint)


def _compile_objects(cc: str, parts: list[Path], flags: list[str], hint: str, what: str) -> list[str]:
    """Each of ``parts`` compiled to an object beside it, one compiler per CPU at a time."""
    from concurrent.futures import ThreadPoolExecutor

    base = [f for f in CFLAGS if f != "-shared"]
    jobs = sorted(((p, p.with_suffix(".o")) for p in parts), key=lambda job: -job[0].stat().st_size)  # longest first
    with ThreadPoolExecutor(max_workers=max(1, min(len(parts), os.cpu_count() or 1))) as pool:
        list(pool.map(lambda job: _run([cc, *base, *flags, "-c", str(job[0]), "-o", str(job[1])], what, hint), jobs))
    return [str(obj) for _, obj in jobs]


def compile_cached(prefix: str, texts: dict[str, bytes], flags: list[str], libs: list[str], what: str,
                   hint: str = "", key: bytes = b"") -> Path:
    """The shared library ``{prefix}-{hash}.so`` of the C files ``texts`` (name -> bytes; the ``.c``
    ones are compiled with ``flags``, side by side, and linked with ``libs``), compiled unless cached.

    The hash covers exactly those bytes, ``flags``, ``libs``, ``key`` (what else the build depends on,
    such as a library's version), the compiler command, its version and the platform.  The files are
    written into a fresh scratch folder of the private cache folder and compiled there (module
    docstring); ``what`` and ``hint`` name the sources and the way out in the errors."""
    cc, version = find_compiler()
    h = hashlib.sha256(key + b"\0")
    for name in sorted(texts):
        h.update(name.encode() + b"\0" + texts[name] + b"\0")
    h.update("\0".join((cc,) + CFLAGS + tuple(flags) + ("--",) + tuple(libs)).encode() + b"\0" + version.encode()
             + sys.platform.encode())
    name = f"{prefix}-{h.hexdigest()[:24]}.so"
    folder = _private_dir(cache_dir())
    lib = folder / name
    if _usable_library(lib):
        return lib
    work = scratch(folder, ".build-")
    try:
        for file_name, data in texts.items():
            write_new(work, file_name, data)
        objects = _compile_objects(cc, [work / n for n in sorted(texts) if n.endswith(".c")], flags, hint, what)
        out = work / "lib.so"
        _run([cc, *CFLAGS, "-o", str(out), *objects, *libs], what, hint)
        if not _usable_library(out):
            raise CompilerError(f"the C compiler {cc} exited 0 but did not write a loadable library "
                                f"({cc} ... -o {out}); check $CC. " + hint)
        os.replace(out, lib)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return lib
