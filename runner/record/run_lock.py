"""One run at a time in a run directory: ``run.lock`` names the process that owns it.

The lock is a file made with ``O_EXCL`` holding the owner's pid, host and start time. A second
run into the same directory is refused with a message naming the owner; a lock whose process is
gone (killed, crashed) is stale and taken over. A ``run.json`` still saying ``running`` with no
live owner is a killed run (:func:`sortie.runner.record.run_record.read_run_record` says so).
"""

from __future__ import annotations

import contextlib
import datetime as dt
import os
import socket
from collections.abc import Iterator
from pathlib import Path

from sortie.errors import OutputError
from sortie.io import read_json, to_json

LOCK_FILE = "run.lock"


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
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def in_use(run_dir: Path) -> bool:
    """Whether a live process owns ``run_dir``."""
    owner = lock_owner(run_dir)
    return owner is not None and (owner == {} or owner_alive(owner))


@contextlib.contextmanager
def own_run_directory(run_dir: Path) -> Iterator[None]:
    """Own ``run_dir`` inside the block (it must exist); a stale lock is taken over.

    Raises
    ------
    OutputError
        Another live process owns it: the message names the pid, host and start time.
    """
    lock = Path(run_dir) / LOCK_FILE
    for _ in range(3):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            break
        except FileExistsError:
            owner = lock_owner(run_dir)
            if owner is None:
                continue  # released meanwhile
            if owner == {} or owner_alive(owner):
                who = (f"process {owner.get('pid')} on {owner.get('host')}, started {owner.get('started_utc')}"
                       if owner else "a process that is writing its lock now")
                raise OutputError(f"{run_dir}: in use by another run ({who}); expected a run directory no other "
                                  f"run is writing: wait for it, or give another --out") from None
            with contextlib.suppress(FileNotFoundError):  # stale: its process is gone
                lock.unlink()
    else:
        raise OutputError(f"{run_dir}: could not take {LOCK_FILE} (other runs keep taking it); expected a run "
                          f"directory no other run is writing")
    owner = {"pid": os.getpid(), "host": socket.gethostname(),
             "started_utc": dt.datetime.now(dt.UTC).isoformat(timespec="seconds")}
    with os.fdopen(fd, "w", encoding="utf-8") as file:
        file.write(to_json(owner))
    try:
        yield
    finally:
        with contextlib.suppress(FileNotFoundError):
            lock.unlink()
