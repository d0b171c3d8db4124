"""Result folders written whole or not at all: a temporary folder beside the target, moved into
place once complete; a folder this tool did not write is never replaced."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from ..errors import SlungloadError
from ..process import pid_alive

__all__ = ["MARKER", "check_out_dir", "write_outputs"]


MARKER = ".slungload-result"  # written into every folder this tool writes; --force replaces only those


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _clean_stale(parent: Path, name: str) -> None:
    """Remove ``.NAME.tmp-PID-*`` / ``.NAME.old-PID-*`` folders left by a run that was killed (PID is gone)."""
    for kind in ("tmp", "old"):
        for stale in parent.glob(f".{name}.{kind}-*"):
            pid = stale.name[len(f".{name}.{kind}-"):].split("-")[0]
            if not (pid.isdigit() and pid_alive(int(pid))):
                shutil.rmtree(stale, ignore_errors=True)


def check_out_dir(out: Path, force: bool) -> Path:
    """Refuse an ``--out`` that cannot hold a result: a file, a dangling symlink, a folder this tool did
    not write (even with ``--force``), or an existing result without ``--force``."""
    out = Path(out)
    if out.is_symlink() and not out.exists():
        raise SlungloadError(f"--out {out} is a dangling symbolic link (to {os.readlink(out)}); remove it or "
                             "choose another folder")
    if out.exists() and not out.is_dir():
        raise SlungloadError(f"--out {out} is a file, not a folder")
    resolved = out.resolve()
    if resolved in (Path.cwd().resolve(), Path.home().resolve(), Path(resolved.anchor)):
        raise SlungloadError(f"--out {out} is the current, home or root folder; write the result into a folder "
                             "of its own")
    if out.exists():
        if not force:
            raise SlungloadError(f"{out} exists; pass --force to replace it")
        if any(out.iterdir()) and not (out / MARKER).exists():
            raise SlungloadError(f"{out} exists and was not written by slungload (it has no {MARKER} file): "
                                 "refusing to replace it, even with --force; choose another folder")
    return out


def write_outputs(out: Path, force: bool, write) -> None:
    """Call ``write(tmp_dir)`` and move tmp_dir to ``out`` once it is complete.

    ``out`` is refused as :func:`check_out_dir` says; the new folder gets the umask's mode (not
    mkdtemp's 0700) and a :data:`MARKER` file.  Folders left behind by a killed run are removed on
    the next run; a write that fails (a full disk, a read-only folder) raises SlungloadError."""
    out = check_out_dir(out, force)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        _clean_stale(out.parent, out.name)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-{os.getpid()}-", dir=out.parent))
    except OSError as exc:
        raise SlungloadError(f"cannot write into {out.parent}: {exc.strerror or exc}") from None
    try:
        write(tmp)
        (tmp / MARKER).write_text("written by slungload; `slungload simulate --force` may replace this folder\n")
        os.chmod(tmp, 0o777 & ~_umask())
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-{os.getpid()}-", dir=out.parent))
            os.replace(out, old / "x")
            os.replace(tmp, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, out)
    except OSError as exc:
        raise SlungloadError(f"cannot write the result to {out}: {exc.strerror or exc}"
                             + (f" ({exc.filename})" if exc.filename else "")) from None
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
