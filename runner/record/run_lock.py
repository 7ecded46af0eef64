"""One run at a time in a run directory: ``run.lock`` names the process that owns it.

The lock is a file made with ``O_EXCL`` holding the owner's pid, host and start time. A second
run into the same directory is refused with a message naming the owner and the command that
clears the lock; a stale lock is taken over: one whose process is gone (killed, crashed), or one
that cannot be read (empty or garbage: its writer died while writing it) and is older than
:data:`UNREADABLE_LOCK_STALE_S`. A lock that cannot be written whole (a full disk) is removed, so
it never wedges the folder. A ``run.json`` still saying ``running`` with no live owner is a killed
run (:func:`sortie.runner.record.run_record.read_run_record` says so).
"""

from __future__ import annotations

import contextlib
import datetime as dt
import os
import shlex
import socket
import time
from collections.abc import Iterator
from pathlib import Path

from sortie.errors import OutputError
from sortie.io import disk_full_error, is_disk_full, read_json, to_json

LOCK_FILE = "run.lock"
# A lock is written in one call right after it is made: one still unreadable after this long has no writer.
UNREADABLE_LOCK_STALE_S = 5.0


def lock_owner(run_dir: Path) -> dict | None:
    """The owner recorded in ``run_dir/run.lock`` (pid, host, started_utc), or None when there is no lock."""
    try:
        owner = read_json(Path(run_dir) / LOCK_FILE, OutputError, "a run lock")
    except FileNotFoundError:
        return None
    except OutputError:
        return {}  # being written, or garbage: an owner we cannot name
    return owner if isinstance(owner, dict) else {}


def owner_alive(owner: dict) -> bool:
    """Whether the lock's process still runs (a lock from another host is taken to be alive)."""
    pid, host = owner.get("pid"), owner.get("host")
    if not isinstance(pid, int) or isinstance(pid, bool) or pid <= 0:
        return False
    if host != socket.gethostname():
        return True
    try:
        os.kill(pid, 0)
    except (ProcessLookupError, OverflowError):  # gone, or a pid no process can have
        return False
    except PermissionError:
        return True
    return True


def _lock_holder(run_dir: Path) -> str | None:
    """Who holds ``run_dir``'s lock, in words; None when no live process does (no lock, or a stale one)."""
    lock = Path(run_dir) / LOCK_FILE
    owner = lock_owner(run_dir)
    if owner is None:
        return None
    if owner == {}:
        try:
            age_s = time.time() - os.lstat(lock).st_mtime
        except FileNotFoundError:
            return None
        if age_s >= UNREADABLE_LOCK_STALE_S:
            return None
        return f"an unreadable {LOCK_FILE} written {age_s:.1f} s ago: a run writing it now, or left by one that died"
    if not owner_alive(owner):
        return None
    return f"process {owner.get('pid')} on {owner.get('host')}, started {owner.get('started_utc')}"


def _identity(lock: Path) -> tuple[int, int, int] | None:
    """Which file ``lock`` is (device, inode, change time), or None when there is none."""
    try:
        status = os.lstat(lock)
    except FileNotFoundError:
        return None
    return status.st_dev, status.st_ino, status.st_mtime_ns


def in_use(run_dir: Path) -> bool:
    """Whether a live process owns ``run_dir``."""
    return _lock_holder(run_dir) is not None


@contextlib.contextmanager
def own_run_directory(run_dir: Path) -> Iterator[None]:
    """Own ``run_dir`` inside the block (it must exist); a stale lock is taken over.

    Raises
    ------
    OutputError
        Another live process owns it: the message names the pid, host and start time, and the
        command that removes the lock if that process is no run. Or the lock cannot be written
        (a full disk: the message says so, and no lock is left).
    """
    lock = Path(run_dir) / LOCK_FILE
    for _ in range(3):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY | os.O_NOFOLLOW, 0o644)
            break
        except FileExistsError:
            judged = _identity(lock)
            holder = _lock_holder(run_dir)
            if holder is not None:
                raise OutputError(f"{run_dir}: in use by another run ({holder}); expected a run directory no other "
                                  f"run is writing: wait for it, or give another --out (if no run is writing it, "
                                  f"remove the lock: rm {shlex.quote(str(lock))})") from None
            if judged is not None and _identity(lock) == judged:  # stale, and not replaced by a run meanwhile
                with contextlib.suppress(FileNotFoundError):
                    lock.unlink()
        except OSError as exc:
            if is_disk_full(exc):
                raise disk_full_error(lock, exc) from None
            raise
    else:
        raise OutputError(f"{run_dir}: could not take {LOCK_FILE} (other runs keep taking it); expected a run "
                          f"directory no other run is writing")
    owner = {"pid": os.getpid(), "host": socket.gethostname(),
             "started_utc": dt.datetime.now(dt.UTC).isoformat(timespec="seconds")}
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as file:
            file.write(to_json(owner))
    except BaseException as exc:  # a lock not written whole is no lock: it would wedge the folder
        with contextlib.suppress(FileNotFoundError):
            lock.unlink()
        if is_disk_full(exc):
            raise disk_full_error(lock, exc) from None
        raise
    try:
        yield
    finally:
        with contextlib.suppress(FileNotFoundError):
            lock.unlink()
