"""Integrity rules for chunked outputs: fingerprints, verified parts, a lock, atomic writes.

A chunked job (a sweep's Parquet parts today; capability-map chunks and Dask tasks later)
writes each chunk as soon as it is done and, on resume, trusts only the chunks it can prove are
its own. The rules, one function or class each:

* **Fingerprints** (:func:`fingerprint`): SHA-256 over length-prefixed items, each either
  canonical JSON (sorted keys, no whitespace, ``NaN``/``Infinity`` allowed) or an array's raw
  bytes with its dtype and shape. A *job* fingerprint covers everything that determines the
  results (settings, model with URDF hash and DH table, solver parameters); a *chunk*
  fingerprint covers the job fingerprint and the chunk's own inputs (its identity, the bytes of
  its target poses and indices), so a chunk copied from another chunk or another job never
  matches.
* **Verified Parquet** (:func:`write_parquet`, :func:`read_parquet`): the fingerprint is
  stored in the file's schema metadata (key :data:`FINGERPRINT_KEY`), so it travels with the
  file. :func:`read_parquet` returns a :class:`PartCheck`, valid only when the file parses
  completely, has the expected rows and carries the expected fingerprint; anything else
  (missing, empty, truncated, not Parquet, another fingerprint) is a reason to recompute, with
  the reason in :attr:`PartCheck.problem`.
* **Atomic writes** (:func:`atomic_write`, :func:`atomic_write_text`, :func:`write_parquet`):
  a file is written under a unique temporary name next to it (ending in :data:`TMP_SUFFIX`)
  and renamed over the target with ``os.replace``, so no reader sees a partial file. A process
  killed mid-write leaves only a temporary file, which :func:`remove_temporaries` deletes (call
  it while holding the lock). There is no fsync: a file cut short by a power loss fails
  verification and is recomputed.
* **An exclusive lock** (:class:`OutputLock`): ``fcntl.flock`` on ``DIR/.arm-ik.lock``, which
  holds the owner's PID. The kernel drops the lock when its process ends, however it ends
  (return, Ctrl-C, SIGKILL), so a lock file left by a dead process never blocks. A second
  process gets :class:`~arm_ik.exceptions.OutputInUseError` at once (no waiting); the file is
  removed on release. POSIX only (``fcntl``).
* **Resources** (:func:`check_resources`): a job whose memory or disk estimate exceeds what the
  machine has (``MemAvailable``, else ``SC_AVPHYS_PAGES``; ``shutil.disk_usage``) is refused
  before it writes anything, with the estimate in the message.

Every failure to write, lock or afford raises :class:`~arm_ik.exceptions.OutputError` (or its
subclass :class:`~arm_ik.exceptions.OutputInUseError`) with a one-line message.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import json
import os
import secrets
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from arm_ik.exceptions import OutputError, OutputInUseError

FINGERPRINT_KEY = b"arm_ik.fingerprint"
"""Schema-metadata key holding a Parquet file's fingerprint (hex SHA-256)."""
LOCK_NAME = ".arm-ik.lock"
"""Name of the lock file inside a locked directory."""
TMP_SUFFIX = ".tmp"
"""Suffix of the temporary files :func:`atomic_write` renames into place."""


# --------------------------------------------------------------------------- fingerprints


def _json_default(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (Path, os.PathLike)):
        return os.fspath(value)
    if isinstance(value, enum.Enum):
        return value.value
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return dataclasses.asdict(value)
    if isinstance(value, (set, frozenset)):
        return sorted(value, key=repr)
    raise TypeError(f"cannot fingerprint a {type(value).__name__}: {value!r}")


def canonical_json(value: Any) -> bytes:
    """``value`` as canonical JSON bytes: sorted keys, no whitespace, exact floats.

    Arrays become nested lists, NumPy scalars Python numbers, paths strings, enums their value,
    dataclasses dicts; ``NaN`` and ``±inf`` are written as ``NaN``/``Infinity``.

    Raises:
        TypeError: a value of another type.
    """
    text = json.dumps(value, sort_keys=True, separators=(",", ":"), default=_json_default)
    return text.encode()


def fingerprint(*items: Any) -> str:
    """Hex SHA-256 of ``items``, in order.

    Each item is hashed with a type tag and its length, so ``("ab", "c")`` and ``("a", "bc")``
    differ: a numeric ``numpy.ndarray`` by its dtype, shape and C-order bytes; ``bytes`` as
    they are; anything else by :func:`canonical_json`.
    """
    digest = hashlib.sha256()
    for item in items:
        if isinstance(item, np.ndarray) and item.dtype.kind in "biufc":
            arr = np.ascontiguousarray(item)
            chunks = (canonical_json(["ndarray", arr.dtype.str, list(arr.shape)]), arr.tobytes())
        elif isinstance(item, (bytes, bytearray, memoryview)):
            chunks = (b'["bytes"]', bytes(item))
        else:
            chunks = (b'["json"]', canonical_json(item))
        for chunk in chunks:
            digest.update(len(chunk).to_bytes(8, "little"))
            digest.update(chunk)
    return digest.hexdigest()


# --------------------------------------------------------------------------- atomic writes


def atomic_write(path: str | Path, writer: Callable[[Path], object]) -> None:
    """Call ``writer(tmp)`` on a fresh temporary path next to ``path``, then rename it there.

    Raises:
        OutputError: the file cannot be written (the temporary file is removed).
    """
    target = Path(path)
    tmp = target.with_name(f".{target.name}.{os.getpid()}-{secrets.token_hex(4)}{TMP_SUFFIX}")
    try:
        writer(tmp)
        os.replace(tmp, target)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        raise OutputError(f"cannot write {target}: {err.strerror or err}") from None
    except BaseException:  # Ctrl-C mid-write: no temporary file is left behind
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (see :func:`atomic_write`)."""
    atomic_write(path, lambda p: p.write_text(text, encoding="utf-8"))


def remove_temporaries(directory: str | Path) -> list[Path]:
    """Delete the temporary files a killed writer left in ``directory``; returns them."""
    found = sorted(Path(directory).glob(f"*{TMP_SUFFIX}"))
    for path in found:
        path.unlink(missing_ok=True)
    return found


# --------------------------------------------------------------------------- verified parts


@dataclass(frozen=True)
class PartCheck:
    """The outcome of :func:`read_parquet`.

    Attributes:
        path: the file.
        table: its content (schema metadata removed) when valid, else ``None``.
        problem: why it cannot be trusted (``None`` when valid), e.g. ``"missing"``,
            ``"empty (0 bytes)"``, ``"unreadable (...)"``, ``"fingerprint differs ..."``.
    """

    path: Path
    table: pa.Table | None
    problem: str | None

    @property
    def valid(self) -> bool:
        """Whether the file can be trusted."""
        return self.problem is None


def write_parquet(path: str | Path, table: pa.Table, fingerprint: str) -> None:
    """Write ``table`` to ``path`` atomically with ``fingerprint`` in its schema metadata.

    Raises:
        OutputError: the file cannot be written.
    """
    metadata = dict(table.schema.metadata or {})
    metadata[FINGERPRINT_KEY] = fingerprint.encode()
    stamped = table.replace_schema_metadata(metadata)
    atomic_write(path, lambda p: pq.write_table(stamped, p))


def stored_fingerprint(path: str | Path) -> str | None:
    """The fingerprint in a Parquet file's schema metadata (reads the footer only).

    Returns:
        The fingerprint, or ``None`` when the file is unreadable or carries none.
    """
    try:
        metadata = pq.read_schema(path).metadata or {}
    except (OSError, ValueError, pa.ArrowException):
        return None
    value = metadata.get(FINGERPRINT_KEY)
    return None if value is None else value.decode(errors="replace")


def read_parquet(path: str | Path, fingerprint: str, *, num_rows: int | None = None) -> PartCheck:
    """Read a Parquet part and verify it.

    Args:
        path: the file.
        fingerprint: the fingerprint it must carry.
        num_rows: the number of rows it must have (``None``: any).

    Returns:
        A :class:`PartCheck`: valid only if the whole file decodes, carries ``fingerprint``
        and has ``num_rows`` rows.
    """
    p = Path(path)
    if not p.is_file():
        return PartCheck(p, None, "missing")
    if p.stat().st_size == 0:
        return PartCheck(p, None, "empty (0 bytes)")
    try:
        table = pq.read_table(p)
    except (OSError, ValueError, pa.ArrowException) as err:
        reason = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        return PartCheck(p, None, f"unreadable ({reason})")
    found = (table.schema.metadata or {}).get(FINGERPRINT_KEY)
    if found is None:
        return PartCheck(p, None, "carries no fingerprint")
    if found.decode(errors="replace") != fingerprint:
        return PartCheck(p, None, "fingerprint differs (written by other settings or for another "
                                  "chunk)")  # fmt: skip
    if num_rows is not None and table.num_rows != num_rows:
        return PartCheck(p, None, f"has {table.num_rows} rows, expected {num_rows}")
    return PartCheck(p, table.replace_schema_metadata(None), None)


# --------------------------------------------------------------------------- the lock


class OutputLock:
    """An exclusive, non-blocking lock on a directory (``with OutputLock(out): ...``).

    ``fcntl.flock`` on ``directory / LOCK_NAME``, which holds the owner's PID. The kernel
    releases it when the process exits by any means, so a stale file never blocks; the file is
    deleted on :meth:`release`. The directory must exist.

    Raises:
        OutputInUseError: another open lock holds it (another process, or this one).
        OutputError: the lock file cannot be created.
    """

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)
        self.path = self.directory / LOCK_NAME
        self._fd: int | None = None

    @property
    def held(self) -> bool:
        """Whether this object holds the lock."""
        return self._fd is not None

    def acquire(self) -> OutputLock:
        """Take the lock now or raise :class:`~arm_ik.exceptions.OutputInUseError`."""
        import fcntl  # POSIX only; imported here so that the module itself imports anywhere

        if self._fd is not None:
            return self
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as err:
                raise OutputError(f"cannot create lock file {self.path}: {err.strerror}") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                pid = _read_pid(fd)
                os.close(fd)
                raise OutputInUseError(self.directory, pid) from None
            # The previous holder may have deleted the file between our open and our flock:
            # then we locked a file nobody else will open; start again on the current one.
            try:
                now = os.stat(self.path)
                mine = os.fstat(fd)
                current = (now.st_dev, now.st_ino) == (mine.st_dev, mine.st_ino)
            except FileNotFoundError:
                current = False
            if current:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd
        return self

    def release(self) -> None:
        """Delete the lock file and drop the lock (nothing happens when it is not held)."""
        if self._fd is None:
            return
        fd, self._fd = self._fd, None
        try:
            self.path.unlink(missing_ok=True)  # still holding it: openers re-check the inode
        finally:
            os.close(fd)  # drops the flock

    def __enter__(self) -> OutputLock:
        return self.acquire()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.release()


def _read_pid(fd: int) -> int | None:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        text = os.read(fd, 64).decode(errors="replace").strip()
        return int(text) if text.isdigit() else None
    except OSError:
        return None


# --------------------------------------------------------------------------- resources


def available_memory() -> int | None:
    """Memory [bytes] available to a new job, or ``None`` when unknown.

    ``MemAvailable`` of ``/proc/meminfo`` (free memory plus reclaimable caches), else
    ``SC_AVPHYS_PAGES × SC_PAGE_SIZE``.
    """
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def free_disk(path: str | Path) -> int:
    """Free space [bytes] on the file system that holds (or would hold) ``path``."""
    p = Path(path).absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return int(shutil.disk_usage(p).free)


def format_bytes(n: float) -> str:
    """``n`` bytes in binary units, e.g. ``"5.0 TiB"``."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    raise AssertionError("unreachable")  # pragma: no cover


def check_resources(what: str, *, memory: float, disk: float, directory: str | Path) -> None:
    """Refuse a job whose estimated memory or disk use exceeds what is available.

    Args:
        what: the job, for the message (e.g. ``"--samples 10000000000: 2e10 targets"``).
        memory: estimated peak memory [bytes].
        disk: estimated disk use [bytes].
        directory: where the job writes.

    Raises:
        OutputError: naming the job, both estimates and what is available.
    """
    mem_free = available_memory()
    disk_free = free_disk(directory)
    if (mem_free is None or memory <= mem_free) and disk <= disk_free:
        return
    mem_text = "unknown" if mem_free is None else format_bytes(mem_free)
    raise OutputError(
        f"{what} is too large for this machine: it needs about {format_bytes(memory)} of memory "
        f"({mem_text} available) and {format_bytes(disk)} of disk ({format_bytes(disk_free)} "
        f"free at {Path(directory)}); use a smaller size"
    )
