"""Recordings: rows of a run in memory, streamed to disk in chunks, and read back.

A :class:`Recording` holds ``data[row, tractor, column]``. A run streams its rows to a
:class:`RecordingWriter` (:func:`open_writer`) chunk by chunk as it goes, so memory stays flat
however long the run, and a run that is killed leaves every finished chunk on disk:

- CSV (the default; any tool reads it): the header is the column names, one line per row,
  values as ``%.9g`` (:mod:`sims.csv_text`); each chunk is appended and flushed whole.
  A killed run's file ends at a finished row (a torn last line is dropped when read back).
- Parquet (``format="parquet"`` or a ``.parquet`` file name): the unit of every column in its
  field metadata (``unit``), values bitwise. A Parquet file is only readable once its footer
  is written, so while the run goes the chunks stream into ``NAME.parquet.partial`` (Arrow IPC
  stream, readable up to its last finished chunk); :meth:`RecordingWriter.close` converts it
  to ``NAME.parquet`` batch by batch (flat memory) and removes it.

:meth:`Recording.load` reads either back (also a ``.partial`` left by a killed run) and says
whether the run finished: a run writes ``summary.json`` next to its recording at the end, and
a recording read without one is marked ``complete = False`` with a warning.
"""

from __future__ import annotations

import json
import os
import warnings
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sims.csv_text import rows_text
from sims.errors import UserError

FORMATS = ("csv", "parquet")
PARTIAL_SUFFIX = ".partial"
SUMMARY_NAME = "summary.json"
#: Rows per Parquet row group when a partial file is converted.
ROW_GROUP_ROWS = 65536


class IncompleteRunWarning(UserWarning):
    """A recording read back without its ``summary.json``: the run did not finish."""


def _pyarrow():
    try:
        import pyarrow as pa
    except ImportError as err:  # pragma: no cover - a project dependency
        raise UserError("Parquet needs pyarrow: pip install pyarrow") from err
    return pa


def format_of(path: str | Path, format: str | None = None) -> str:
    """The format of ``path``: ``format`` if given (``csv`` or ``parquet``), else its
    extension (``.parquet`` is Parquet, anything else CSV)."""
    if format is not None:
        if format not in FORMATS:
            raise UserError(f"format {format!r}: allowed {', '.join(FORMATS)}")
        return format
    return "parquet" if Path(path).suffix.lower() == ".parquet" else "csv"


@dataclass
class Recording:
    """Recorded rows ``data[row, tractor, column]`` with ``columns`` (names) and, where known,
    ``units`` (column -> unit). ``complete`` is False for a recording read back from a run
    that did not finish (no ``summary.json``); ``summary`` holds that file's contents."""

    data: np.ndarray
    columns: tuple[str, ...] = ()
    units: dict[str, str] = field(default_factory=dict)
    complete: bool = True
    summary: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        if not self.columns:
            from sims.coupling import COLUMNS

            self.columns = COLUMNS

    def tractor(self, i: int = 0) -> dict[str, np.ndarray]:
        """Column name -> time series of tractor ``i``."""
        return {name: self.data[:, i, k] for k, name in enumerate(self.columns)}

    def __len__(self) -> int:
        return self.data.shape[0]

    def write(self, path: str | Path, tractor: int = 0, format: str | None = None) -> Path:
        """Write one tractor's time series to ``path`` (CSV or Parquet, see
        :func:`format_of`); returns the path written."""
        with open_writer(path, self.columns, self.units, format) as writer:
            writer.write(self.data[:, tractor, :])
        return writer.path

    def write_csv(self, path: str | Path, tractor: int = 0) -> None:
        """Write one tractor's time series as CSV (header: the column names)."""
        self.write(path, tractor, "csv")

    def to_pandas(self, tractor: int = 0) -> Any:
        """One tractor's time series as a ``pandas.DataFrame`` (needs pandas)."""
        try:
            import pandas as pd
        except ImportError as err:
            raise UserError("to_pandas needs pandas: pip install pandas") from err
        return pd.DataFrame(self.tractor(tractor))

    @classmethod
    def load(cls, path: str | Path) -> Recording:
        """Read a recording written by :class:`RecordingWriter` (CSV, Parquet, or the
        ``.partial`` file a killed Parquet run leaves); ``summary.json`` beside it, if any,
        goes to ``summary``, and without one the recording is ``complete = False`` (with an
        :class:`IncompleteRunWarning`)."""
        path = Path(path)
        partial = path.with_name(path.name + PARTIAL_SUFFIX)
        if path.name.endswith(PARTIAL_SUFFIX):
            partial, path = path, path.with_name(path.name[: -len(PARTIAL_SUFFIX)])
        if path.exists():
            if format_of(path) == "parquet":
                columns, units, data = _read_parquet(path)
            else:
                columns, units, data = _read_csv(path)
        elif partial.exists():
            columns, units, data = _read_partial(partial)
        else:
            raise UserError(f"{path}: no such recording")
        summary_path = path.parent / SUMMARY_NAME
        summary = None
        if summary_path.exists():
            summary = json.loads(summary_path.read_text(encoding="utf-8"))
        complete = summary is not None and path.exists()
        if not complete:
            warnings.warn(
                f"{path}: the run did not finish (no {SUMMARY_NAME} beside it"
                + (", only the partial file" if not path.exists() else "")
                + f"); {len(data)} rows read",
                IncompleteRunWarning,
                stacklevel=2,
            )
        return cls(data[:, None, :], columns, units, complete, summary)


class RecordingWriter:
    """Rows of one tractor to ``path``, chunk by chunk (:meth:`write`), CSV or Parquet.

    Use as a context manager or call :meth:`close`. Each chunk is flushed to the file
    before :meth:`write` returns, so a killed run keeps every chunk handed over. With
    ``background`` a worker thread formats and writes each chunk while the caller goes on
    (the run simulates the next chunk; both release the GIL), :meth:`write` first waiting for
    the chunk before (at most one in flight). That pays only where a core is idle: on a busy
    machine the thread competes with the caller, so it is off by default.
    """

    def __init__(
        self,
        path: str | Path,
        columns: tuple[str, ...],
        units: dict[str, str] | None = None,
        format: str | None = None,
        tractor: int = 0,
        background: bool = False,
    ) -> None:
        """``columns``: the names; ``units``: column -> unit (stored in Parquet's metadata);
        ``format``: ``csv`` or ``parquet`` (default: from the extension); ``tractor``: whose
        rows :meth:`chunk` writes when the writer streams a run."""
        self.path = Path(path)
        self.tractor = tractor
        self.columns = tuple(columns)
        self.units = dict(units or {})
        self.format = format_of(self.path, format)
        self.rows = 0
        self._worker = ThreadPoolExecutor(1, "recording") if background else None
        self._pending: Future | None = None
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._stream: Any = None
        if self.format == "csv":
            self._file = self.path.open("wb")
            self._file.write((",".join(self.columns) + "\n").encode())
            self._file.flush()
        else:
            pa = _pyarrow()
            self._schema = pa.schema(
                [
                    pa.field(name, pa.float64(), metadata={"unit": self.units.get(name, "")})
                    for name in self.columns
                ],
                metadata={"units": json.dumps({c: self.units.get(c, "") for c in self.columns})},
            )
            self.partial = self.path.with_name(self.path.name + PARTIAL_SUFFIX)
            if self.path.exists():
                self.path.unlink()  # a stale file would pass for this run's
            self._file = self.partial.open("wb")
            self._stream = pa.ipc.new_stream(self._file, self._schema)

    def write(self, rows: np.ndarray) -> None:
        """Append ``rows[n, len(columns)]`` (flushed to the file when written)."""
        rows = np.array(rows, dtype=np.float64)  # a copy: the caller may reuse its buffer
        if rows.ndim != 2 or rows.shape[1] != len(self.columns):
            raise ValueError(f"rows must be [n, {len(self.columns)}], got {rows.shape}")
        if not len(rows):
            return
        self._wait()
        if self._worker is None:
            self._write_now(rows)
        else:
            self._pending = self._worker.submit(self._write_now, rows)
        self.rows += len(rows)

    def _wait(self) -> None:
        """Until the chunk in flight is written (its error raised here)."""
        if self._pending is not None:
            pending, self._pending = self._pending, None
            pending.result()

    def _write_now(self, rows: np.ndarray) -> None:
        if self.format == "csv":
            self._file.write(rows_text(rows))
        else:
            pa = _pyarrow()
            batch = pa.record_batch(
                [pa.array(np.ascontiguousarray(rows[:, k])) for k in range(rows.shape[1])],
                schema=self._schema,
            )
            self._stream.write_batch(batch)
        self._file.flush()

    def chunk(self, full: np.ndarray, recorded: np.ndarray) -> None:  # noqa: ARG002
        """As a :class:`sims.simulation.ChunkSink`: the recorded rows of the tractor."""
        self.write(recorded[:, self.tractor, :])

    def close(self) -> None:
        """Finish the file (Parquet: convert the partial stream and remove it)."""
        if self._file.closed:
            return
        try:
            self._wait()
        finally:
            if self._worker is not None:
                self._worker.shutdown()
        if self.format == "csv":
            self._file.close()
            return
        self._stream.close()
        self._file.close()
        _convert_partial(self.partial, self.path, self._schema)
        self.partial.unlink()

    def __enter__(self) -> RecordingWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_writer(
    path: str | Path,
    columns: tuple[str, ...],
    units: dict[str, str] | None = None,
    format: str | None = None,
    tractor: int = 0,
    background: bool = False,
) -> RecordingWriter:
    """A :class:`RecordingWriter` for ``path`` (see there)."""
    return RecordingWriter(path, columns, units, format, tractor, background)


# ------------------------------------------------------------------------- reading
def _read_csv(path: Path) -> tuple[tuple[str, ...], dict[str, str], np.ndarray]:
    raw = path.read_bytes()
    header_end = raw.find(b"\n")
    if header_end < 0:
        raise UserError(f"{path}: no header line")
    columns = tuple(raw[:header_end].decode().strip().split(","))
    body = raw[header_end + 1 : raw.rfind(b"\n") + 1]  # a torn last line is dropped
    if not body.strip():
        return columns, {}, np.zeros((0, len(columns)))
    import pyarrow.csv as pcsv

    table = pcsv.read_csv(
        pa_buffer(body),
        read_options=pcsv.ReadOptions(column_names=list(columns)),
        convert_options=pcsv.ConvertOptions(
            column_types={c: _pyarrow().float64() for c in columns}
        ),
    )
    return columns, {}, _table_rows(table)


def pa_buffer(data: bytes) -> Any:
    """``data`` as a pyarrow input stream."""
    pa = _pyarrow()
    return pa.BufferReader(pa.py_buffer(data))


def _units_of(schema: Any) -> dict[str, str]:
    return {f.name: f.metadata[b"unit"].decode() for f in schema if b"unit" in (f.metadata or {})}


def _table_rows(table: Any) -> np.ndarray:
    if table.num_rows == 0:
        return np.zeros((0, table.num_columns))
    return np.column_stack([table.column(k).to_numpy() for k in range(table.num_columns)])


def _read_parquet(path: Path) -> tuple[tuple[str, ...], dict[str, str], np.ndarray]:
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    return tuple(table.column_names), _units_of(table.schema), _table_rows(table)


def _partial_batches(path: Path) -> tuple[Any, list[Any]]:
    """The schema and every whole batch of a partial stream (a torn last one is dropped)."""
    pa = _pyarrow()
    batches = []
    with path.open("rb") as f:
        reader = pa.ipc.open_stream(f)
        try:
            for batch in reader:
                batches.append(batch)
        except (pa.ArrowInvalid, OSError):
            pass
        return reader.schema, batches


def _read_partial(path: Path) -> tuple[tuple[str, ...], dict[str, str], np.ndarray]:
    pa = _pyarrow()
    schema, batches = _partial_batches(path)
    table = pa.Table.from_batches(batches, schema=schema)
    return tuple(schema.names), _units_of(schema), _table_rows(table)


def _convert_partial(partial: Path, path: Path, schema: Any) -> None:
    """The partial stream to a Parquet file, a row group at a time; atomic (temp + rename)."""
    pa = _pyarrow()
    import pyarrow.parquet as pq

    temporary = path.with_name(path.name + ".tmp")
    # No dictionary encoding: measured signals rarely repeat, and it costs 5 times the time.
    with partial.open("rb") as f, pq.ParquetWriter(temporary, schema, use_dictionary=False) as out:
        pending: list[Any] = []
        count = 0
        for batch in pa.ipc.open_stream(f):
            pending.append(batch)
            count += batch.num_rows
            if count >= ROW_GROUP_ROWS:
                out.write_table(pa.Table.from_batches(pending, schema=schema))
                pending, count = [], 0
        if pending:
            out.write_table(pa.Table.from_batches(pending, schema=schema))
    os.replace(temporary, path)
