"""Where the generated sources are, and the two things the runtime reads from them directly: the
manifest (kernels, layout, constants) and the NumPy module."""

from __future__ import annotations

import importlib.util
import json
import os
import threading
from functools import cache
from pathlib import Path

__all__ = ["generated_dir", "manifest", "numpy_module", "runtime_hash"]

_lock = threading.Lock()


def generated_dir() -> Path:
    """Where the generated sources are: ``$SLUNGLOAD_GENERATED_DIR``, the checkout's ``generated/``,
    or the copy installed as package data."""
    env = os.environ.get("SLUNGLOAD_GENERATED_DIR")
    if env:
        return Path(env)
    here = Path(__file__).resolve().parent
    checkout = here.parent / "generated"
    if (checkout / "manifest.json").exists():
        return checkout
    installed = here / "generated"
    if (installed / "manifest.json").exists():
        return installed
    raise FileNotFoundError(f"no generated kernels found (looked in {checkout} and {installed}); run `make derive`")


def source_hash(folder: Path) -> str:
    """SHA-256 of a package folder's sources (``*.py``, ``*.c``, ``*.toml``, ``*.html``, by path and bytes; its
    ``generated/`` copy excluded)."""
    import hashlib

    digest = hashlib.sha256()
    for path in sorted(Path(folder).rglob("*")):
        rel = path.relative_to(folder)
        if path.suffix in (".py", ".c", ".toml", ".html") and rel.parts[0] != "generated" and path.is_file():
            digest.update(rel.as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


@cache
def runtime_hash() -> str:
    """:func:`source_hash` of this runtime package: what, beside the kernels, computed a result.  A sweep
    keeps it so that rows computed by another version of the laws, plants or estimators are never mixed in
    (read once per process)."""
    return source_hash(Path(__file__).resolve().parent)


@cache
def manifest_at(where: str) -> dict:
    """The manifest of the generated folder ``where`` (read once per folder)."""
    return json.loads((Path(where) / "manifest.json").read_text())


def manifest() -> dict:
    """The manifest of :func:`generated_dir` (read once per folder)."""
    return manifest_at(str(generated_dir()))


@cache
def numpy_module_at(where: str):
    """The generated NumPy module of the folder ``where`` (imported once per folder)."""
    spec = importlib.util.spec_from_file_location("slungload_generated_kernels", Path(where) / "slungload_kernels.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def numpy_module():
    """The generated NumPy module of :func:`generated_dir` (imported once per folder)."""
    with _lock:
        return numpy_module_at(str(generated_dir()))
