"""Private folders for compiled code: nothing the package compiles or loads passes through a shared one.

A folder holds compiled code only when it is *private*: a real directory (not a symbolic link), owned
by this user, with no permission for anyone else (mode 0700; a folder of ours that only others may not
write, such as an older release's 0755 cache, is tightened to 0700), below ancestors that no other
user can rename it in (each owned by this user or root, and writable by others only with the sticky
bit, as /tmp is).  Anything else is refused by :class:`~slungload_codegen.errors.UnsafeFolderError`,
which names the folder, what is wrong and the way out.  Files are created exclusively (``O_EXCL``, so a
planted file or link is never opened) and renamed into place; what is loaded never left the folder.
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from ..errors import UnsafeFolderError

__all__ = ["private_folder", "write_new", "check_file", "scratch"]

_POSIX = hasattr(os, "geteuid")


def _owner(st) -> str:
    try:
        import pwd

        return f"{pwd.getpwuid(st.st_uid).pw_name} (uid {st.st_uid})"
    except (ImportError, KeyError):
        return f"uid {st.st_uid}"


def _refuse(path: Path, why: str, what: str):
    raise UnsafeFolderError(f"{what} {path} {why}: refusing to compile or load code there (another user could "
                            "plant a library in it). Remove it, or set $SLUNGLOAD_CACHE_DIR to a folder of "
                            "your own (it is created with mode 0700).")


def _check_ancestors(path: Path, what: str):
    me = os.geteuid()
    for parent in path.parents:
        st = os.stat(parent)
        if st.st_uid not in (me, 0):
            _refuse(path, f"lies in {parent}, which belongs to {_owner(st)}", what)
        if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH) and not st.st_mode & stat.S_ISVTX:
            _refuse(path, f"lies in {parent}, which others may write (mode {stat.S_IMODE(st.st_mode):o}, "
                          "no sticky bit)", what)


def private_folder(path, what: str = "the cache folder") -> Path:
    """``path`` made (mode 0700) or checked private (module docstring); raises UnsafeFolderError otherwise.

    OSError (a parent that is a file, a read-only file system) propagates: the caller decides."""
    path = Path(path)
    if not _POSIX:
        path.mkdir(parents=True, exist_ok=True)
        return path
    path.parent.mkdir(parents=True, exist_ok=True)
    path = Path(os.path.realpath(path.parent)) / path.name  # links above it are followed, it must not be one
    try:
        os.mkdir(path, 0o700)
    except FileExistsError:
        pass
    st = os.lstat(path)
    if stat.S_ISLNK(st.st_mode):
        _refuse(path, f"is a symbolic link (to {os.readlink(path)})", what)
    if not stat.S_ISDIR(st.st_mode):
        raise NotADirectoryError(f"{path} is not a directory")
    if st.st_uid != os.geteuid():
        _refuse(path, f"belongs to {_owner(st)}", what)
    if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        _refuse(path, f"is writable by others (mode {stat.S_IMODE(st.st_mode):o})", what)
    _check_ancestors(path, what)
    if stat.S_IMODE(st.st_mode) != 0o700:
        os.chmod(path, 0o700)
    return path


def write_new(folder: Path, name: str, data: bytes) -> Path:
    """``data`` in a new file ``folder/name``, created exclusively (a planted file or link there fails)."""
    path = Path(folder) / name
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o600)
    with os.fdopen(fd, "wb") as fh:
        fh.write(data)
    return path


def check_file(path: Path) -> bool:
    """True when ``path`` is a regular file of ours that nobody else may write (what we load)."""
    try:
        st = os.lstat(path)
    except OSError:
        return False
    if not stat.S_ISREG(st.st_mode):
        return False
    return not _POSIX or (st.st_uid == os.geteuid() and not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH))


def scratch(folder: Path, prefix: str) -> Path:
    """A new private scratch folder inside ``folder`` (``mkdtemp``: unpredictable, 0700)."""
    return Path(tempfile.mkdtemp(prefix=prefix, dir=folder))
