"""Output folders that cannot mix or lie: one writer at a time, files that appear whole.

- :func:`folder_lock`: a lock per output folder (``DIR/.lock``, an advisory ``flock`` the
  kernel drops when its holder dies, however it dies). A second writer is refused with a
  one-line :class:`~sims.errors.UserError` naming the holder (pid, host, command, start); the
  lock of a dead process is simply taken over, and the temporary files a killed writer left
  are removed. Nested locks of one process on one folder are counted, not refused.
- :func:`write_atomic` and :func:`atomic_path`: a file is written aside (``.NAME.*.tmp`` in
  the same folder) and renamed over ``NAME``, so it is either the old file, the new one, or
  absent; never half-written. A write that fails (a full disk) removes the temporary file and
  raises a UserError naming the file; :func:`save_figure` does so for a plot.
- :func:`confirm_work`: bounds on work (a run's bytes, a sweep's points), said before it
  starts; beyond them the user must add ``--yes``.
"""

from __future__ import annotations

import json
import os
import re
import socket
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from sims.errors import UserError

LOCK_NAME = ".lock"
#: Locks this process holds: resolved folder -> [open lock file, depth].
_HELD: dict[Path, list] = {}


def _holder_text(path: Path) -> str:
    """Who holds the lock at ``path``, as the holder wrote it."""
    try:
        holder = json.loads(path.read_text(encoding="utf-8") or "{}")
    except (OSError, ValueError):
        holder = {}
    if not isinstance(holder, dict) or "pid" not in holder:
        return "another process (it has not said which yet)"
    return (
        f"pid {holder.get('pid')} on {holder.get('host', '?')}, "
        f"`{holder.get('command', '?')}`, since {holder.get('started', '?')}"
    )


#: What in a folder says a command wrote there: a sweep's settings and point files, a run's
#: recording. Both write ``summary.json``, so neither may write into the other's folder.
OUTPUT_MARKS = {
    "sweep": ("sweep.json", "points"),
    "run": (
        "timeseries.csv",
        "timeseries.parquet",
        "timeseries.csv.partial",
        "timeseries.parquet.partial",
    ),
}


def other_output(folder: Path, command: str) -> str | None:
    """``"a sweep (sweep.json)"`` if ``folder`` holds the output of the command other than
    ``command`` (``"run"`` or ``"sweep"``; the rig's recordings count as a run's), else None."""
    for other, marks in OUTPUT_MARKS.items():
        if other != command:
            for mark in marks:
                if (folder / mark).exists():
                    return f"a {other} ({mark})"
    return None


@contextmanager
def folder_lock(folder: Path) -> Iterator[None]:
    """Hold the lock of output folder ``folder`` (created if missing) while the body runs;
    a UserError naming the holder if another process writes there. (POSIX ``flock``; where
    there is none, no lock is taken.)"""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        Path(folder).mkdir(parents=True, exist_ok=True)
        yield
        return

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    key = folder.resolve()
    if key in _HELD:
        _HELD[key][1] += 1
        try:
            yield
        finally:
            _HELD[key][1] -= 1
        return
    path = folder / LOCK_NAME
    handle = path.open("a+", encoding="utf-8")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.close()
        raise UserError(
            f"{folder}: in use by another writer ({_holder_text(path)}); wait until it "
            "finishes or choose another --out"
        ) from None
    holder = {
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "command": " ".join(["tractor-sim", *sys.argv[1:]])[:200],
        "started": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
    }
    handle.seek(0)
    handle.truncate()
    handle.write(json.dumps(holder) + "\n")
    handle.flush()
    _HELD[key] = [handle, 1]
    _remove_temporaries(folder)
    try:
        yield
    finally:
        del _HELD[key]
        handle.close()  # releases the lock; the file stays (the next writer takes it over)


#: The name :func:`atomic_path` gives a temporary file: ``.NAME.<8 random>.tmp<suffix>``.
_TEMPORARY = re.compile(r"^\..+\.[a-z0-9_]{8}\.tmp(\.[^.]*)?$")


def _remove_temporaries(folder: Path) -> None:
    """Temporary files of :func:`atomic_path` a killed writer left in ``folder`` or a folder in
    it; only the lock's holder writes there, so none is in use."""
    for place in [folder, *(p for p in folder.iterdir() if p.is_dir())]:
        for stale in place.glob(".*.tmp*"):
            if _TEMPORARY.match(stale.name):
                stale.unlink(missing_ok=True)


def _write_error(path: Path, err: OSError) -> UserError:
    return UserError(f"{path}: cannot write ({err.strerror or err})")


@contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix) for the body to write; renamed to
    ``path`` when the body returns, removed if it raises. An OSError becomes a UserError
    naming ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, name = tempfile.mkstemp(
        dir=path.parent, prefix=f".{path.name}.", suffix=".tmp" + path.suffix
    )
    os.close(handle)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        raise _write_error(path, err) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_atomic(path: Path, content: str | bytes) -> None:
    """Write ``content`` (text as UTF-8) to ``path`` via a temporary file and a rename."""
    data = content.encode("utf-8") if isinstance(content, str) else content
    with atomic_path(path) as tmp:
        with tmp.open("wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


#: The most a run may write without ``--yes``, bytes (2 GB).
MAX_RUN_BYTES = 2 * 10**9
#: The most points a sweep may run without ``--yes``.
MAX_SWEEP_POINTS = 5000


def size_text(size: float) -> str:
    """``size`` bytes as ``"3.2 GB"`` (decimal units)."""
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if size >= scale:
            return f"{size / scale:.3g} {unit}"
    return f"{size:.0f} bytes"


def confirm_work(
    work: str, amount: float, limit: float, say: Callable[[float], str], yes: bool
) -> None:
    """A UserError saying ``work`` (what it will do) if ``amount`` exceeds ``limit`` and the
    user did not give ``--yes``; ``say`` writes an amount."""
    if amount > limit and not yes:
        raise UserError(f"{work}: more than {say(limit)}; add --yes to go ahead")


def save_figure(figure: Any, path: Path, **options: Any) -> Path:
    """A matplotlib ``figure`` saved to ``path`` atomically (its format from the extension);
    ``options`` go to ``savefig`` (e.g. ``dpi``)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        figure.savefig(tmp, format=path.suffix.lstrip(".") or None, **options)
    return path
