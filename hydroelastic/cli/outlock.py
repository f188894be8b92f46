"""One output folder, one run at a time: the lock of an ``--out`` folder or file.

Every command that writes to ``--out`` takes its lock through
:func:`hydroelastic.cli.common.out_folder` (a folder: the lock is
``<out>/.hydroelastic.lock``) or :func:`hydroelastic.cli.common.out_file` (a file:
``.<name>.lock`` beside it) before it writes anything there, a journal reset
included.  The lock file holds the owner's pid, the start time of its process,
the host and the command line.  A second run into the same ``--out`` is refused
with one line naming the first (:class:`OutputBusy`, exit 2); a lock whose
process is gone (no such pid, a zombie, or a newer process that got the pid) is
stale and taken over with a warning.  A process takes the same lock more than
once (``demo`` runs ``run`` and ``rao`` into its folder); :func:`release_all` (the
end of :func:`hydroelastic.cli.main`, and the exit of the process) removes the
locks it holds.  Checking and taking a lock happen under an exclusive
``flock`` of the folder, so two runs that start at once never both take it.
"""
from __future__ import annotations

import atexit
import contextlib
import fcntl
import json
import logging
import os
import socket
import time
from pathlib import Path

LOG = logging.getLogger(__name__)

#: the lock file of an ``--out`` folder
LOCK_NAME = ".hydroelastic.lock"

#: the command line written into the locks this process takes (set by the CLI)
COMMAND = ["hydroelastic"]

#: the locks this process holds: real path of the lock file -> its text
_HELD: dict = {}


class OutputBusy(ValueError):
    """``--out`` is being written by another run."""


def _proc_start(pid: int):
    """(state, start time in clock ticks) of a process from /proc, or None."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return fields[0], fields[19]


def _me() -> dict:
    st = _proc_start(os.getpid())
    return dict(pid=os.getpid(), start=st[1] if st else None, host=socket.gethostname(),
                command=" ".join(COMMAND).replace("\n", "\\n"),
                since=time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()))


def _alive(owner: dict) -> bool:
    """Whether the process that wrote a lock still runs (a lock of another host counts
    as alive: it cannot be checked from here)."""
    if owner.get("host") not in (None, socket.gethostname()):
        return True
    pid = owner.get("pid")
    if not isinstance(pid, int) or pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:            # another user's process: it exists
        pass
    st = _proc_start(pid)
    if st is None:
        return not os.path.isdir("/proc/self")     # no /proc: trust the signal
    state, start = st
    return state not in ("Z", "X") and (owner.get("start") in (None, start))


def _read(path: Path):
    try:
        owner = json.loads(path.read_text(encoding="utf-8", errors="replace"))
    except FileNotFoundError:
        return None
    except (OSError, ValueError):
        return {}                      # broken: treated as stale
    return owner if isinstance(owner, dict) else {}


@contextlib.contextmanager
def _folder_mutex(folder: Path):
    """An exclusive flock of the folder while a lock in it is checked and taken (none on
    a file system without flock: the lock file alone then)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        fd = None
    try:
        if fd is not None:
            with contextlib.suppress(OSError):
                fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        if fd is not None:
            os.close(fd)               # releases the flock


def hold(lock: Path, option: str = "--out", shown=None) -> None:
    """Take a lock file for this process, or refuse naming the run that holds it.

    Parameters
    ----------
    lock : path
        The lock file (its folder exists): ``<out>/.hydroelastic.lock`` or
        ``.<name>.lock`` beside an ``--out`` file.
    option : str
        The option the message names.
    shown : path, optional
        The path the message names (default the lock's folder).

    Raises
    ------
    OutputBusy
        A running process holds the lock (one line: its pid, start, command).
    """
    lock = Path(lock)
    real = os.path.realpath(lock)
    if real in _HELD:
        return
    shown = str(shown if shown is not None else lock.parent)
    me = _me()
    with _folder_mutex(lock.parent):
        owner = _read(lock)
        if owner is not None:
            if owner.get("pid") == me["pid"] and owner.get("start") == me["start"] \
                    and owner.get("host") == me["host"]:
                _HELD[real] = lock
                return
            if _alive(owner):
                raise OutputBusy(
                    f"{option} {shown!r} is in use by another run: pid {owner.get('pid')} "
                    f"since {owner.get('since', '?')} ({owner.get('command', '?')}); wait "
                    f"for it to end or give another {option} (if that run is gone, delete "
                    f"{str(lock)!r})")
            LOG.warning("%s %r: the lock of pid %s (%s) is stale (that process is gone): "
                        "taken over", option, shown, owner.get("pid", "?"),
                        owner.get("command", "?"))
        tmp = lock.with_name(f"{lock.name}.{os.getpid()}.partial")
        tmp.write_text(json.dumps(me), encoding="utf-8")
        os.replace(tmp, lock)
    _HELD[real] = lock


def holder(folder) -> dict | None:
    """The owner of the lock of an ``--out`` folder if a running process holds it."""
    owner = _read(Path(folder) / LOCK_NAME)
    return owner if owner and _alive(owner) and owner.get("pid") != os.getpid() else None


def release_all() -> None:
    """Remove the locks this process holds (those whose file still names it)."""
    me = _me()
    for real, lock in list(_HELD.items()):
        _HELD.pop(real, None)
        with contextlib.suppress(OSError):
            with _folder_mutex(lock.parent):
                owner = _read(lock)
                if owner and owner.get("pid") == me["pid"] \
                        and owner.get("start") == me["start"]:
                    lock.unlink()


atexit.register(release_all)        # a forked worker never removes its parent's locks
