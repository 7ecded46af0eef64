"""One IO toolkit: atomic writes that honour the umask, one JSON policy and reader, the Parquet options.

Every file sortie writes appears under its final name only once it is whole: the data goes to a
hidden temporary file in the same folder, which is given the permissions an ordinary ``open``
would give under the process's umask and renamed over the target. A durable write (the default)
also fsyncs the file before the rename and the folder after it, so the file survives a crash of
the machine; without it (``durable=False``: everything a run writes) the file still survives the
death of the process, since the kernel holds what was written (docs/architecture.md,
"Durability", has the measurements).

JSON policy (one for every file and every ``--json``): strict JSON, so NaN and ±infinity are
written as ``null``; numeric mapping keys become strings (as ``json.dumps`` makes them); NumPy scalars and arrays become numbers and lists, tuples lists, paths and
enums strings, complex numbers ``{"real": …, "imag": …}`` (:func:`json_complex`), objects with
``to_dict()`` their dict.

Only the standard library (and sortie's errors) is imported here; pyarrow is imported by the Parquet writer itself.
"""

from __future__ import annotations

import contextlib
import dataclasses
import enum
import errno
import json
import math
import os
import shlex
import stat
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any, BinaryIO

from sortie.errors import OutputError, SortieError

# Parquet written by sortie: no dictionary encoding (sampled floats rarely repeat: measured 6x
# faster to write and smaller, 20 signals x 8000 samples).
PARQUET_OPTIONS: Mapping[str, Any] = {"use_dictionary": False}
# Committed reference histories: byte-stream split before zstd shrinks float64 histories by about
# a fifth (measured 2.10 -> 1.73 MB for pss-aileron-doublet, 24001 x 24); values round-trip bit for bit.
ARCHIVE_PARQUET_OPTIONS: Mapping[str, Any] = {"compression": "zstd", "compression_level": 19,
                                              "use_dictionary": False, "use_byte_stream_split": True}


DISK_FULL_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT})  # no space left, disk quota exceeded


def is_disk_full(exc: BaseException) -> bool:
    """Whether ``exc`` says the disk (or the user's quota) is full."""
    return isinstance(exc, OSError) and exc.errno in DISK_FULL_ERRNOS


def disk_full_error(path: Path | str, exc: OSError) -> OSError:
    """The project's error for a file that did not fit: one line naming it (errno kept)."""
    reason = "no space left on device" if exc.errno == errno.ENOSPC else "disk quota exceeded"
    error = OutputError(f"{path}: {reason}; expected room for it on that disk: free space or write elsewhere "
                        f"(every file written before is whole)")
    error.errno = exc.errno
    return error


@contextlib.contextmanager
def atomic_write(path: Path | str, durable: bool = True) -> Iterator[BinaryIO]:
    """Open a binary file that appears at ``path`` only once the ``with`` block has written it.

    If the block raises, the temporary file is removed and ``path`` is left as it was. With
    ``durable`` the file and its folder are fsynced (on disk even if the machine crashes).

    Raises
    ------
    OutputError
        The disk is full (:func:`disk_full_error`: names ``path``).
    """
    path = Path(path)
    try:
        handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        if is_disk_full(exc):
            raise disk_full_error(path, exc) from None
        raise
    try:
        with os.fdopen(handle, "wb") as file:
            yield file
            file.flush()
            os.fchmod(file.fileno(), 0o666 & ~current_umask())  # mkstemp makes 0600
            if durable:
                os.fsync(file.fileno())
        os.replace(temporary, path)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(temporary)
        if is_disk_full(exc) and not isinstance(exc, SortieError):  # not one a nested write already named
            raise disk_full_error(path, exc) from None
        raise
    if durable:
        fsync_dir(path.parent)


def write_bytes(path: Path | str, data: bytes, durable: bool = True) -> Path:
    """Write ``data`` to ``path`` atomically (:func:`atomic_write`); returns the path."""
    with atomic_write(path, durable) as file:
        file.write(data)
    return Path(path)


def write_text(path: Path | str, text: str, durable: bool = True) -> Path:
    """Write ``text`` as UTF-8 to ``path`` atomically; returns the path."""
    return write_bytes(path, text.encode("utf-8"), durable)


def write_files(folder: Path | str, files: Mapping[str, str]) -> list[Path]:
    """Write each relative path -> text of ``files`` under ``folder`` (making folders); returns the paths."""
    written = []
    for relative, text in files.items():
        path = Path(folder) / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        written.append(write_text(path, text))
    return written


def write_json(path: Path | str, value: Any, durable: bool = True) -> Path:
    """Write ``value`` as JSON (:func:`to_json`) to ``path`` atomically; returns the path."""
    return write_text(path, to_json(value), durable)


def read_json(path: Path | str, error: type[Exception], what: str) -> Any:
    """The JSON value in ``path``, read as UTF-8.

    ``what`` names what the file should hold, for the message ("a meta.json written by sortie").

    Raises
    ------
    FileNotFoundError
        There is no ``path`` (the caller says what its absence means).
    error
        The file cannot be read or is not valid JSON; one line naming the file and why.
    """
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise
    except OSError as exc:
        raise error(f"{path}: cannot read the file ({exc.strerror or exc}); expected {what}") from None
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as exc:
        reason = "nested too deeply" if isinstance(exc, RecursionError) else str(exc)
        raise error(f"{path}: not valid JSON ({reason}); expected {what}") from None


def to_json(value: Any) -> str:
    """``value`` as indented strict JSON text with a final newline, by the module's policy."""
    return json.dumps(jsonable(value), indent=2, allow_nan=False, ensure_ascii=False) + "\n"


def jsonable(value: Any, where: str = "value") -> Any:
    """``value`` as plain JSON data by the module's policy.

    Raises
    ------
    TypeError
        A value has no JSON form, or a mapping key is not a string; the message says where.
    """
    if value is None or isinstance(value, bool):
        return value
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return json_number(value)
    if isinstance(value, str):
        return str(value)
    if isinstance(value, complex):
        return json_complex(value)
    if hasattr(value, "tolist") and hasattr(value, "dtype"):  # NumPy scalar or array
        return jsonable(value.tolist(), where)
    if isinstance(value, Path):
        return str(value)
    if hasattr(value, "to_dict"):
        return jsonable(value.to_dict(), where)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return jsonable({f.name: getattr(value, f.name) for f in dataclasses.fields(value)}, where)
    if isinstance(value, Mapping):
        plain = {}
        for key, item in value.items():
            if isinstance(key, enum.Enum):
                key = key.value
            if isinstance(key, (int, float)) and not isinstance(key, bool):
                key = str(key)  # as json.dumps does: 35.0 -> "35.0"
            if not isinstance(key, str):
                raise TypeError(f"{where}: key {key!r} is a {type(key).__name__}; JSON keys are strings")
            plain[str(key)] = jsonable(item, f"{where}.{key}")
        return plain
    if isinstance(value, (list, tuple)):
        return [jsonable(item, f"{where}[{i}]") for i, item in enumerate(value)]
    raise TypeError(f"{where}: a {type(value).__name__} ({value!r:.60}) cannot be stored in JSON")


def json_number(value: float) -> float | None:
    """A real number by the JSON policy: itself when finite, else None (JSON has no NaN or infinity)."""
    return float(value) if math.isfinite(value) else None


def json_complex(value: complex) -> dict[str, float | None]:
    """A complex number by the JSON policy, the one form every file holds: ``{"real": …, "imag": …}``."""
    value = complex(value)
    return {"real": json_number(value.real), "imag": json_number(value.imag)}


def write_parquet(table, path: Path | str, options: Mapping[str, Any] = PARQUET_OPTIONS) -> Path:
    """Write a pyarrow table or a DataFrame (without its index) to ``path`` atomically."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    if not isinstance(table, pa.Table):
        table = pa.Table.from_pandas(table, preserve_index=False)
    with atomic_write(path) as file:
        pq.write_table(table, file, **options)
    return Path(path)


def current_umask() -> int:
    """The process's umask, read without changing it where the system allows (Linux)."""
    with contextlib.suppress(OSError, ValueError):
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    mask = os.umask(0o022)  # elsewhere: set and restore (not thread-safe, but nothing here races it)
    os.umask(mask)
    return mask


def make_staging_dir(parent: Path | str, prefix: str, suffix: str) -> Path:
    """A new folder with a unique name in ``parent``, with the permissions ``mkdir`` gives under the umask.

    For a folder filled before it is renamed into place (``tempfile.mkdtemp`` alone makes it 0700).
    """
    folder = Path(tempfile.mkdtemp(dir=parent, prefix=prefix, suffix=suffix))
    os.chmod(folder, 0o777 & ~current_umask())
    return folder


def fsync_dir(path: Path | str) -> None:
    """Make a rename in ``path`` durable (POSIX); a no-op where folders cannot be opened."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def child_path(parent: Path | str, name: str, what: str) -> Path:
    """``parent / name`` when ``name`` is one safe folder name, so nothing lands outside ``parent``.

    ``what`` names the name in the message ("scenario name").

    Raises
    ------
    OutputError
        ``name`` is empty, ``.``/``..``, holds a separator, markup or control character, or is too long.
    """
    from sortie.errors import OutputError
    from sortie.schema import FOLDER_NAME_EXPECTED, folder_name_problem, show_value

    problem = folder_name_problem(name)
    if problem:
        raise OutputError(f"{parent}: {what} {show_value(name)} {problem}; expected {FOLDER_NAME_EXPECTED}")
    return Path(parent) / name


def make_dir(path: Path | str, what: str) -> Path:
    """Make folder ``path`` (and its parents) unless it exists; ``what`` names it ("--out folder").

    Raises
    ------
    OutputError
        It cannot be made: a file is in the way, no permission, an invalid name.
    """
    from sortie.errors import OutputError

    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except (OSError, ValueError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        where = f" ({exc.filename})" if isinstance(exc, OSError) and exc.filename and str(exc.filename) != str(path) else ""
        raise OutputError(f"{path}: cannot make the {what}: {reason}{where}; expected a folder that can be written") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise OutputError(f"{path}: cannot write in the {what}: permission denied; expected a folder that can be written")
    return path


def read_parquet(path: Path | str, error: type, what: str = "trace"):
    """A Parquet file as a DataFrame; raises ``error`` naming ``path`` when it is missing, empty or corrupt.

    Read with ``ParquetFile``, not ``pq.read_table``: the same table, 4x faster for a run's trace
    and without loading pyarrow's datasets library (65 MB of memory).
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        with pq.ParquetFile(path) as file:
            return file.read().to_pandas()
    except FileNotFoundError:
        raise error(f"{path}: no such {what} file") from None
    except (pa.ArrowException, OSError, ValueError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise error(f"{path}: not a readable Parquet {what} ({reason}); expected a trace written by sortie") from None


def refuse_link(path: Path, otherwise: str = "give another --out") -> None:
    """Raise OutputError when ``path`` is a symbolic link (sortie neither follows nor removes one it did
    not make); the message ends with the remedy besides removing the link, ``otherwise``."""
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return
    if stat.S_ISLNK(mode):
        raise OutputError(f"{path}: is a symbolic link (to {os.readlink(path)}); expected a real folder or file: "
                          f"sortie does not write or delete through a link it did not make: remove the link "
                          f"(rm {shlex.quote(str(path))}) or {otherwise}")
