"""Waiting on child processes bounded by their progress, not by the wall clock.

A loaded 2-core machine may run a compile ten times slower than an idle one; a test that gives it a
fixed number of seconds then fails for the machine's sake, not the code's.  :func:`run` and
:func:`communicate` wait as long as the process tree (the child and everything it started: the C
compiler, a browser's helpers) keeps using CPU time, and give up only after ``stall`` seconds in
which it used none: a hang, not a slow machine.  Where /proc is missing (not Linux) they fall back
to a generous wall-clock bound of ``fallback`` seconds.
"""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path

STALL = 300.0  # seconds without any CPU time used by the tree: it hangs
FALLBACK = 3600.0  # the wall-clock bound where CPU time cannot be read


def _stat(pid: int):
    """(ppid, CPU ticks of the process and its reaped children) from /proc/PID/stat, or None."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = text[text.rindex(")") + 2:].split()  # after "pid (comm) "
    return int(fields[1]), sum(int(v) for v in fields[11:15])  # ppid; utime stime cutime cstime


def tree_cpu_ticks(root: int) -> int | None:
    """The CPU ticks used so far by ``root`` and all its descendants (None without /proc)."""
    if not Path("/proc/self/stat").exists():
        return None
    stats = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            found = _stat(int(entry))
            if found is not None:
                stats[int(entry)] = found
    total, todo = 0, [root]
    seen = set()
    while todo:
        pid = todo.pop()
        if pid in seen:
            continue
        seen.add(pid)
        if pid in stats:
            total += stats[pid][1]
        todo += [p for p, (ppid, _) in stats.items() if ppid == pid]
    return total


def communicate(procs: list[subprocess.Popen], stall: float = STALL, fallback: float = FALLBACK,
                poll: float = 0.5) -> list[tuple[str, str]]:
    """``p.communicate()`` of every process, waiting while any of them makes progress.

    Raises ``subprocess.TimeoutExpired`` (after killing them) when none used CPU time for
    ``stall`` seconds, or, without /proc, after ``fallback`` seconds in all."""
    import threading

    outs: dict[int, tuple[str, str]] = {}

    def reader(i, p):
        outs[i] = p.communicate()

    threads = [threading.Thread(target=reader, args=(i, p), daemon=True) for i, p in enumerate(procs)]
    for th in threads:
        th.start()
    start = last_change = time.monotonic()
    last = None
    while any(th.is_alive() for th in threads):
        time.sleep(poll)
        ticks = [tree_cpu_ticks(p.pid) for p in procs if p.poll() is None]
        now = time.monotonic()
        if any(t is None for t in ticks):
            if now - start > fallback:
                break
            continue
        total = sum(ticks)
        if total != last:
            last, last_change = total, now
        elif now - last_change > stall:
            break
    else:
        return [outs[i] for i in range(len(procs))]
    for p in procs:
        p.kill()
    for th in threads:
        th.join()
    raise subprocess.TimeoutExpired([p.args for p in procs], stall)


def run(args, stall: float = STALL, **kwargs) -> subprocess.CompletedProcess:
    """``subprocess.run(args, capture_output=True, text=True, **kwargs)`` bounded by progress (:func:`communicate`)."""
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)
    (out, err), = communicate([proc], stall=stall)
    return subprocess.CompletedProcess(args, proc.returncode, out, err)


def wait_until(done, proc: subprocess.Popen, stall: float = STALL, poll: float = 0.002) -> None:
    """Return once ``done()`` is true; raise ``AssertionError`` if ``proc`` ends first, or
    ``subprocess.TimeoutExpired`` if its tree used no CPU time for ``stall`` seconds (it hangs)."""
    last, last_change = None, time.monotonic()
    while not done():
        if proc.poll() is not None:
            raise AssertionError(f"the process ended (code {proc.returncode}) before the awaited state")
        ticks = tree_cpu_ticks(proc.pid)
        now = time.monotonic()
        if ticks != last:
            last, last_change = ticks, now
        elif now - last_change > stall:
            proc.kill()
            raise subprocess.TimeoutExpired(proc.args, stall)
        time.sleep(poll)
