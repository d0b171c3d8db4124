"""No compiled code passes through a shared folder (issue 33): what an attacker plants is refused.

The build cache (kernels, fast-call extension, trajectory jets, MuJoCo steps) compiles and loads only in
a private folder (ours, mode 0700, not a link, below ancestors nobody else can rename it in), from
copies of the sources written there exclusively; anything else is an UnsafeFolderError.
"""

from __future__ import annotations

import os
import stat
import tempfile

import pytest
import sympy as sp

import slungload_codegen as slc
from slungload_codegen.kernels import build as cbuild
from slungload_codegen.kernels.private import check_file, private_folder, write_new
from slungload_codegen.sim import trajectory_c

ROOT_USER = os.geteuid() == 0
SMALL_C = {"one.c": b"double slungload_one(void) { return 1.0; }\n"}


def _compile(monkeypatch, cache):
    monkeypatch.setenv("SLUNGLOAD_CACHE_DIR", str(cache))
    return cbuild.compile_cached("slungload-test", SMALL_C, [], [], "a test library")


def test_a_new_cache_folder_is_made_private(tmp_path, monkeypatch):
    lib = _compile(monkeypatch, tmp_path / "deep" / "cache")
    assert stat.S_IMODE(os.stat(tmp_path / "deep" / "cache").st_mode) == 0o700
    assert lib.parent == tmp_path / "deep" / "cache" and check_file(lib)
    # an older release's cache of ours (0755: nobody else may write it) is tightened, not refused
    old = tmp_path / "old"
    old.mkdir(mode=0o755)
    os.chmod(old, 0o755)
    _compile(monkeypatch, old)
    assert stat.S_IMODE(os.stat(old).st_mode) == 0o700


def test_a_planted_link_is_refused(tmp_path, monkeypatch):
    target = tmp_path / "elsewhere"
    target.mkdir(mode=0o700)
    (tmp_path / "cache").symlink_to(target)
    with pytest.raises(slc.UnsafeFolderError, match=r"cache is a symbolic link .*refusing to compile or load code"):
        _compile(monkeypatch, tmp_path / "cache")
    assert list(target.iterdir()) == []  # nothing was written through the link


def test_a_folder_others_may_write_is_refused(tmp_path, monkeypatch):
    shared = tmp_path / "shared"
    shared.mkdir()
    os.chmod(shared, 0o777)
    with pytest.raises(slc.UnsafeFolderError, match=r"shared is writable by others \(mode 777\)"):
        _compile(monkeypatch, shared)
    assert list(shared.iterdir()) == []


def test_another_users_folder_is_refused(tmp_path, monkeypatch):
    if ROOT_USER:  # plant it as another user would: a folder of nobody's, open to all as the attack had it
        foreign = tmp_path / "foreign"
        foreign.mkdir()
        os.chown(foreign, 65534, 65534)
        os.chmod(foreign, 0o700)
    else:  # a folder that is root's, which no other user owns
        foreign = tempfile.gettempdir()
    with pytest.raises(slc.UnsafeFolderError, match=r"belongs to .*uid (65534|0)"):
        _compile(monkeypatch, foreign)


def test_a_folder_in_a_folder_others_may_write_is_refused(tmp_path, monkeypatch):
    parent = tmp_path / "open"
    parent.mkdir()
    os.chmod(parent, 0o777)  # no sticky bit: anyone may rename our folder away and put theirs in its place
    with pytest.raises(slc.UnsafeFolderError, match=r"which others may write \(mode 777, no sticky bit\)"):
        _compile(monkeypatch, parent / "cache")


def test_the_planted_fallback_folder_is_refused(tmp_path, monkeypatch):
    """The attack of issue 33: the cache is unusable, and another user planted the per-user fallback in
    $TMPDIR with mode 777 and a library at its name; it was used and the library dlopen'ed."""
    (tmp_path / "afile").write_text("x")  # the cache folder is a file: the fallback is used
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    planted = tmp / f"slungload_codegen-{os.getuid()}"
    planted.mkdir()
    os.chmod(planted, 0o777)
    with pytest.raises(slc.UnsafeFolderError, match=r"the fallback cache folder .* is writable by others"):
        _compile(monkeypatch, tmp_path / "afile")
    os.chmod(planted, 0o700)  # once it is private (ours, 0700) it serves
    assert _compile(monkeypatch, tmp_path / "afile").parent == planted


def test_a_library_others_may_write_is_rebuilt_not_loaded(tmp_path, monkeypatch):
    lib = _compile(monkeypatch, tmp_path / "cache")
    os.chmod(lib, 0o666)
    before = lib.stat().st_ino
    assert not check_file(lib)
    again = _compile(monkeypatch, tmp_path / "cache")
    assert again == lib and check_file(again) and again.stat().st_ino != before


def test_files_are_created_exclusively(tmp_path):
    folder = private_folder(tmp_path / "p")
    victim = tmp_path / "victim"
    victim.write_text("keep me")
    (folder / "x.c").symlink_to(victim)
    with pytest.raises(FileExistsError):
        write_new(folder, "x.c", b"int evil;")
    assert victim.read_text() == "keep me"


def test_the_trajectory_jets_write_nothing_outside_the_private_folder(tmp_path, monkeypatch):
    """Issue 33's attack: the jets' C went to $TMPDIR/slungload-jets-{pid}-{hash}.c through open(path, "w");
    a planted link there was overwritten, a planted file had C appended before the compile."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    monkeypatch.setenv("SLUNGLOAD_CACHE_DIR", str(tmp_path / "cache"))
    victim = tmp_path / "victim"
    victim.write_text("keep me")
    t = sp.Symbol("t", real=True)
    flat = [sp.cos(t + k) for k in range(6)]
    import hashlib

    old_name = f"slungload-jets-{os.getpid()}-{hashlib.sha256(trajectory_c.c_source(flat, t).encode()).hexdigest()[:24]}.c"
    (tmp / old_name).symlink_to(victim)
    built = trajectory_c.compile_jets(flat, t, (6,))
    assert victim.read_text() == "keep me"
    assert sorted(p.name for p in tmp.iterdir()) == [old_name]  # nothing new in the shared folder
    if built is not None:  # the extension is there: the jets run, from the private folder
        call, kernel, lib = built
        assert abs(call(kernel, (0.5,))[0] - float(sp.cos(0.5))) < 1e-15
        assert os.path.dirname(lib._name) == str(tmp_path / "cache")
