"""Where finished run folders go when ``--out`` is a URL: an fsspec store (``s3://``, ``gs://``,
``memory://``, ...), reached with the credentials of the usual places (environment, profiles).

A run is flown into a local staging folder and its finished folder uploaded (:meth:`OutStore.put_dir`):
nothing is written half-way into the store, and no folder is shared between the machines that fly.
A plain path or a ``file://`` URL is a local folder (:func:`local_path`): runs are flown straight into it.
"""

from __future__ import annotations

import atexit
import concurrent.futures
import posixpath
import shutil
import tempfile
from pathlib import Path
from urllib.parse import urlsplit, urlunsplit

from sortie.errors import OutputError

STORE_ANSWER_TIMEOUT_S = 30.0  # how long a store has to answer the first write before the command gives up
PROBE_FILE = ".sortie-write-check"


def is_url(out: str | Path) -> bool:
    """Whether ``out`` names a store by URL (``scheme://...``) rather than a local path."""
    return isinstance(out, str) and "://" in out


def local_path(out: str | Path) -> Path | None:
    """The local folder ``out`` names (a path or a ``file://`` URL); None for any other store."""
    if not is_url(out):
        return Path(out)
    parts = urlsplit(str(out))
    return Path(parts.path) if parts.scheme in ("file", "local") else None


def shown_url(url: str) -> str:
    """``url`` without any user or password in it (``s3://key:secret@bucket`` -> ``s3://bucket``): what
    records and messages may show."""
    parts = urlsplit(url)
    if parts.username is None and parts.password is None:
        return url
    host = parts.hostname or ""
    return urlunsplit(parts._replace(netloc=host + (f":{parts.port}" if parts.port else "")))


class OutStore:
    """A folder of an fsspec store, by URL: files are written under :attr:`url` by relative path."""

    def __init__(self, url: str) -> None:
        import fsspec

        self.url = url.rstrip("/")
        try:
            self.fs, self.root = fsspec.core.url_to_fs(self.url)
        except (ImportError, ValueError) as exc:  # an unknown protocol, or one whose package is missing
            raise OutputError(f"--out: value {shown_url(url)!r}: {_one_line(exc)}; expected a plain path or a "
                              f"URL of an installed fsspec protocol (file://, memory://, s3:// with s3fs, "
                              f"gs:// with gcsfs)") from None
        self.root = self.root.rstrip("/")

    def child(self, name: str) -> OutStore:
        """The store's folder ``name`` (one path component)."""
        return OutStore(f"{self.url}/{name}")

    def path(self, relative: str) -> str:
        return posixpath.join(self.root, relative) if relative else self.root

    def child_url(self, relative: str) -> str:
        return f"{self.url}/{relative}"

    def check_writable(self, timeout_s: float = STORE_ANSWER_TIMEOUT_S) -> None:
        """Write and delete a small file under the URL, before anything is flown.

        Raises
        ------
        OutputError
            The store did not answer within ``timeout_s``, refused the credentials, or has no
            such bucket; one line, naming the URL (without credentials) and the cause.
        """
        probe = self.path(PROBE_FILE)

        def write_probe() -> None:
            self.fs.pipe_file(probe, b"sortie")
            self.fs.rm_file(probe)

        pool = concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="sortie-store-check")
        try:
            pool.submit(write_probe).result(timeout=timeout_s)
        except concurrent.futures.TimeoutError:
            raise OutputError(f"--out: value {shown_url(self.url)!r}: the store did not answer within "
                              f"{timeout_s:g} s; expected a reachable store") from None
        except Exception as exc:  # noqa: BLE001 -- any store's failure (credentials, bucket, network) is one line
            raise OutputError(f"--out: value {shown_url(self.url)!r}: cannot write to the store "
                              f"({type(exc).__name__}: {_one_line(exc)}); expected an existing bucket or "
                              f"folder and credentials that may write to it (environment or profile)") from None
        finally:
            pool.shutdown(wait=False)

    def put_dir(self, local_dir: Path, relative: str) -> str:
        """Upload the folder ``local_dir`` (recursively) to ``relative``, replacing what was there; its URL."""
        target = self.path(relative)
        if self.fs.exists(target):
            self.fs.rm(target, recursive=True)
        files = sorted(p for p in Path(local_dir).rglob("*") if p.is_file())
        self.fs.put([str(p) for p in files],
                    [posixpath.join(target, p.relative_to(local_dir).as_posix()) for p in files])
        return self.child_url(relative)

    def put_file(self, local_file: Path, relative: str) -> str:
        self.fs.put_file(str(local_file), self.path(relative))
        return self.child_url(relative)

    def read_many(self, pattern: str) -> dict[str, bytes]:
        """The files matching the glob ``pattern`` (relative), read at once: relative path -> bytes."""
        paths = self.fs.glob(self.path(pattern))
        if not paths:
            return {}
        found = self.fs.cat(paths, on_error="omit")
        return {posixpath.relpath(_strip(self.fs, p), self.root): data for p, data in found.items()}


def _strip(fs, path: str) -> str:
    return fs._strip_protocol(path).rstrip("/")


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())[:300] or type(exc).__name__


class RunOutput:
    """Where ``sortie run --out`` flies: :attr:`folder` to fly into, :meth:`keep` for each finished run folder.

    A local ``out`` is flown into in place; a store's URL is flown into a local staging folder
    (removed at exit) and each finished run folder uploaded to ``<URL>/<run name>``.
    """

    def __init__(self, out: str | Path) -> None:
        folder = local_path(out)
        self.store = None if folder is not None else OutStore(str(out))
        if self.store is None:
            self.folder = folder
            return
        self.store.check_writable()
        self.folder = Path(tempfile.mkdtemp(prefix="sortie-run-"))
        self._unstored = False  # a run folder the store did not take stays in the staging folder
        atexit.register(self._remove_staging)

    def keep(self, run_dir: Path) -> Path | str:
        """Where the finished run folder ``run_dir`` is kept: itself, or its URL once uploaded.

        Raises
        ------
        OutputError
            The upload failed; the run folder stays where it was flown, and the message says where.
        """
        if self.store is None:
            return run_dir
        try:
            url = self.store.put_dir(run_dir, Path(run_dir).name)
        except Exception as exc:  # noqa: BLE001 -- any store's failure: the run is kept locally, not lost
            self._unstored = True
            raise OutputError(f"--out: value {shown_url(self.store.url)!r}: the run folder could not be stored "
                              f"({type(exc).__name__}: {_one_line(exc)}); it is kept in {run_dir}") from None
        shutil.rmtree(run_dir, ignore_errors=True)
        return shown_url(url)

    def keep_local(self, run_dir: Path) -> Path:
        """Keep ``run_dir`` where it was flown (an interrupted run, or one the store did not take):
        a staging folder that holds one is not removed at exit."""
        if self.store is not None:
            self._unstored = True
        return run_dir

    def _remove_staging(self) -> None:
        if not self._unstored:
            shutil.rmtree(self.folder, ignore_errors=True)
