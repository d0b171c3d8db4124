"""Replace ``generated/`` all at once: a run killed at any point leaves it as it was or complete."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

__all__ = ["write"]


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two directories (Linux renameat2 RENAME_EXCHANGE); False where unsupported."""
    import ctypes
    import ctypes.util

    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    AT_FDCWD, RENAME_EXCHANGE = -100, 2
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    return renameat2(AT_FDCWD, os.fsencode(a), AT_FDCWD, os.fsencode(b), RENAME_EXCHANGE) == 0


def write(out_dir: Path, files: dict[str, str]) -> list[str]:
    """Replace ``out_dir`` by exactly ``files``, all at once.

    Everything is written (and flushed) into a sibling temporary folder, which is then
    swapped with ``out_dir`` in one atomic rename: a run killed at any point leaves
    ``out_dir`` either as it was or complete.  (Where the atomic swap is unsupported, files
    are moved in one by one: each is complete, the set may mix old and new until rerun.)
    Returns the names that changed.
    """
    out_dir = Path(out_dir)
    old = {p.name: p.read_text(encoding="utf-8") for p in out_dir.iterdir() if p.is_file()} if out_dir.is_dir() else {}
    changed = sorted({n for n, t in files.items() if old.get(n) != t} | (set(old) - set(files)))
    if out_dir.is_dir() and not changed:
        return []
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    _remove_stale(out_dir)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.new-{os.getpid()}-", dir=out_dir.parent))
    try:
        os.chmod(tmp, 0o777 & ~_umask())
        for name, text in files.items():
            with open(tmp / name, "w", encoding="utf-8") as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())
        if not out_dir.exists():
            os.replace(tmp, out_dir)
        elif not _exchange(tmp, out_dir):
            for name in files:
                os.replace(tmp / name, out_dir / name)
            for name in set(old) - set(files):
                (out_dir / name).unlink()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)  # after a swap: the old content
    return changed


def _remove_stale(out_dir: Path) -> None:
    """Remove ``.NAME.new-PID-*`` folders that a killed run left beside ``out_dir`` (PID no longer alive;
    an older run's folder without a PID is stale too)."""
    for stale in out_dir.parent.glob(f".{out_dir.name}.new-*"):
        pid = stale.name[len(f".{out_dir.name}.new-"):].split("-")[0]
        if not (pid.isdigit() and _pid_alive(int(pid))):
            shutil.rmtree(stale, ignore_errors=True)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
