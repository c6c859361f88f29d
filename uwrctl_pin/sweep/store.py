"""The results table of a sweep: one Parquet row per run, written so no kill can corrupt it.

Layout of a sweep folder::

    DIR/sweep.json          the spec's description and fingerprint (a restart must match)
    DIR/parts/part-*.parquet  rows as they arrive, each part written atomically
    DIR/results.parquet     the consolidated table (atomic), sorted by run id

Each part goes to a temporary file and is renamed into place
(:func:`uwrctl_pin.files.atomic_path`), so a part either exists whole or not at all. The
table is the union of ``results.parquet`` and the parts, one row per run id (the first seen
wins: a run written twice, by a client killed between consolidating and deleting its parts,
has identical rows). Consolidation writes the union atomically, then deletes the parts it
merged. A client killed at any moment therefore loses at most the rows it held in memory;
they are missing from the table, and the next start runs them again.

One client at a time writes a folder: the store holds an advisory lock (``flock``) on
``DIR/.lock`` while it is open; the kernel releases it when the client dies, however.

Every entry point (a run, a resume, ``--rerun``, ``--summary-only``) checks the folder's
fingerprint first, reading only (:func:`check_folder`): a folder of another spec is refused
before anything is written into it. A damaged file (an empty or truncated part, a
``results.parquet`` or ``sweep.json`` that is not ours) is named in a
:class:`SweepStoreWarning`; a writing store moves a damaged table file to ``DIR/damaged/``,
so the runs it held are missing from the table and the next run of the sweep runs them
again. A damaged ``sweep.json`` is rewritten when the table's own fingerprint (every part
and table carries it in its Arrow metadata) matches the spec, refused when it does not.
"""

from __future__ import annotations

import json
import os
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from ..files import atomic_path, atomic_write_text
from .spec import SweepSpec, SweepSpecError

__all__ = ["METRIC_COLUMNS", "TIMING_COLUMNS", "SweepStore", "SweepStoreWarning",
           "check_folder", "table_schema", "param_column"]

#: Metric columns: name -> Arrow type (from the run's ``result.metrics``).
METRIC_COLUMNS: dict[str, pa.DataType] = {
    "completed": pa.bool_(), "bound_violated": pa.bool_(), "bound_kept": pa.bool_(),
    "E1": pa.float64(), "E2": pa.float64(), "T0": pa.float64(), "min_margin": pa.float64(),
    "IAE": pa.float64(), "torque_energy": pa.float64(), "chattering": pa.float64(),
    "max_abs_tau": pa.float64(), "steps": pa.int64(), "t_end": pa.float64(),
    "saturated_ticks": pa.int64(),
}
#: Columns that measure time, the only ones that differ between two runs of the same id.
TIMING_COLUMNS = ("wall_time", "sim_time")

_TYPES = {"float": pa.float64(), "int": pa.int64(), "string": pa.string(), "bool": pa.bool_()}
#: Where a writing store moves the table files it cannot read.
DAMAGED = "damaged"
#: What reading a damaged Parquet file raises (pyarrow's errors, a file cut short, ...).
_READ_ERRORS = (pa.ArrowException, OSError, ValueError, TypeError, KeyError)


class SweepStoreWarning(UserWarning):
    """A file of a sweep folder is damaged; the message names it and what is done."""


def _table_files(out: Path) -> list[Path]:
    files = [out / "results.parquet"] if (out / "results.parquet").is_file() else []
    return files + sorted((out / "parts").glob("part-*.parquet"))


def _file_fingerprint(path: Path) -> str | None:
    """The fingerprint in a table file's Arrow metadata (None: unreadable or absent)."""
    try:
        metadata = pq.read_schema(path).metadata or {}
    except _READ_ERRORS:
        return None
    value = metadata.get(b"fingerprint")
    return value.decode("utf-8", "replace") if value is not None else None


def _record(path: Path) -> dict[str, Any] | None:
    """``sweep.json`` as a mapping with a fingerprint; None when it is damaged."""
    try:
        old = json.loads(path.read_bytes().decode("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if not isinstance(old, dict) or not isinstance(old.get("fingerprint"), str):
        return None
    return old


def check_folder(out: str | os.PathLike, spec: SweepSpec) -> bool:
    """Refuse a folder that holds another sweep; reads only, creates nothing.

    The fingerprint of ``DIR/sweep.json`` must be the spec's; when that file is damaged,
    the fingerprints the table files carry decide.

    Returns:
        True when ``sweep.json`` is damaged but the table matches (or there is no table):
        a writing store rewrites it.

    Raises:
        SweepSpecError: ``out`` is a file, or holds another sweep (its name and fingerprint
            are given), or its ``sweep.json`` is damaged and its table is of another sweep.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise SweepSpecError(f"--out {out} is a file, not a sweep folder")
    record = out / "sweep.json"
    fingerprint = spec.fingerprint()
    if not record.exists():
        recorded = None
    else:
        old = _record(record)
        if old is not None:
            if old["fingerprint"] != fingerprint:
                raise SweepSpecError(
                    f"{out} holds another sweep ('{old.get('name')}', fingerprint "
                    f"{old['fingerprint'][:12]}); give a new --out or remove it")
            return False
        recorded = "damaged"
    for path in _table_files(out):
        found = _file_fingerprint(path)
        if found is not None and found != fingerprint:
            why = "is damaged (not a JSON object with a fingerprint) and " \
                if recorded else "is missing and "
            raise SweepSpecError(
                f"{out}: {record.name} {why}{path} holds another sweep (fingerprint "
                f"{found[:12]}); give a new --out or remove it")
    if recorded:
        warnings.warn(f"{record} is damaged (not a JSON object with a fingerprint); the "
                      f"table's fingerprint matches the spec, so it is rewritten",
                      SweepStoreWarning, stacklevel=2)
    return recorded is not None


def param_column(path: str) -> str:
    """Column name of a sampled parameter."""
    return f"param.{path}"


def table_schema(spec: SweepSpec) -> pa.Schema:
    """The Arrow schema of a sweep's table."""
    fields = [pa.field("run_id", pa.int64()), pa.field("sample", pa.int64()),
              pa.field("controller", pa.string()), pa.field("seed", pa.uint64()),
              pa.field("resampled", pa.int64())]
    fields += [pa.field(param_column(p), _TYPES[d.value_type()])
               for p, d in spec.parameters.items()]
    fields += [pa.field("status", pa.string()), pa.field("message", pa.string())]
    fields += [pa.field(name, kind) for name, kind in METRIC_COLUMNS.items()]
    fields += [pa.field(name, pa.float64()) for name in TIMING_COLUMNS]
    return pa.schema(fields, metadata={"sweep": spec.name, "fingerprint": spec.fingerprint()})


class SweepStore:
    """The folder of one sweep: its parts, its consolidated table, its fingerprint.

    Args:
        out: The sweep folder.
        spec: The sweep (its fingerprint must match the folder's, if any).
        readonly: Only read (``--summary-only``): create, lock and move nothing; a damaged
            file is skipped with a warning.

    Raises:
        SweepSpecError: The folder holds another sweep (a different fingerprint), or another
            client is writing it now.
    """

    def __init__(self, out: str | os.PathLike, spec: SweepSpec, readonly: bool = False):
        self.out = Path(out)
        self.spec = spec
        self.readonly = readonly
        self.schema = table_schema(spec)
        self.parts = self.out / "parts"
        self.table_path = self.out / "results.parquet"
        self._lock = None
        self._counter = 0
        with warnings.catch_warnings():
            # a writing store says what it does with a damaged sweep.json itself
            if not readonly:
                warnings.simplefilter("ignore", SweepStoreWarning)
            rewrite = check_folder(self.out, spec)
        if readonly:
            return
        self.parts.mkdir(parents=True, exist_ok=True)
        self._lock = _lock(self.out / ".lock")
        record = self.out / "sweep.json"
        if rewrite:
            warnings.warn(f"{record} was damaged (not a JSON object with a fingerprint) and "
                          f"is rewritten from the spec", SweepStoreWarning, stacklevel=2)
        if rewrite or not record.is_file():
            atomic_write_text(record, json.dumps(spec.describe(), indent=2, default=str) + "\n")
        # Temporary files of writes interrupted by a kill: never renamed, never read.
        for folder in (self.out, self.parts):
            for stale in folder.glob(".*.parquet"):
                stale.unlink(missing_ok=True)

    def close(self) -> None:
        """Release the folder's lock (also when the store is garbage-collected)."""
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def __enter__(self) -> SweepStore:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def _part_files(self) -> list[Path]:
        return sorted(self.parts.glob("part-*.parquet"))

    def append(self, rows: list[dict[str, Any]]) -> Path | None:
        """Write rows as one new part, atomically; returns its path (None for no rows)."""
        if not rows:
            return None
        self._counter += 1
        path = self.parts / f"part-{time.time_ns():020d}-{os.getpid()}-{self._counter}.parquet"
        table = pa.Table.from_pylist(rows, schema=self.schema)
        with atomic_path(path) as tmp:
            pq.write_table(table, tmp)
        return path

    def _read(self, path: Path) -> pa.Table | None:
        """One table file; None (and a warning naming it) when it is damaged.

        A writing store moves a damaged file to ``DIR/damaged/``: its runs are then
        missing from the table, and the sweep runs them again.

        Raises:
            SweepSpecError: The file is a table of another sweep (its fingerprint differs).
        """
        found = _file_fingerprint(path)
        if found is not None and found != self.spec.fingerprint():
            raise SweepSpecError(f"{path} holds rows of another sweep (fingerprint "
                                 f"{found[:12]}); remove it or give a new --out")
        try:
            return pq.read_table(path, schema=self.schema)
        except _READ_ERRORS as exc:
            reason = " ".join(f"{type(exc).__name__}: {exc}".split())[:200]
        if self.readonly:
            what = "its runs are left out of this summary; run the sweep again to redo them"
        else:
            damaged = self.out / DAMAGED
            damaged.mkdir(exist_ok=True)
            os.replace(path, damaged / f"{path.name}.{time.time_ns()}")
            what = f"moved to {damaged}/; the runs it held are run again"
        warnings.warn(f"{path} is damaged ({reason}); {what}", SweepStoreWarning,
                      stacklevel=3)
        return None

    def table(self) -> pa.Table:
        """Every run written so far, one row per run id, sorted by run id."""
        tables = [table for path in [self.table_path, *self._part_files()]
                  if path.is_file() and (table := self._read(path)) is not None]
        if not tables:
            return self.schema.empty_table()
        table = pa.concat_tables(tables)
        ids = table.column("run_id").to_numpy()
        _, first = np.unique(ids, return_index=True)  # sorted ids, first occurrence each
        return table.take(pa.array(first))

    def done(self) -> set[int]:
        """Run ids already in the table."""
        return set(self.table().column("run_id").to_pylist())

    def consolidate(self) -> pa.Table:
        """Merge the parts into ``results.parquet`` (atomically), then delete them."""
        if self.readonly:
            raise SweepSpecError(f"{self.out} is open read-only (a summary); it is not "
                                 f"consolidated")
        merged = self._part_files()
        table = self.table()
        merged = [path for path in merged if path.is_file()]  # a damaged part was moved
        with atomic_path(self.table_path) as tmp:
            pq.write_table(table, tmp)
        for path in merged:
            path.unlink(missing_ok=True)
        return table


def _lock(path: Path) -> Any:
    """An open file holding an exclusive flock on ``path`` (None where flock is missing)."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no guard against a second client
        return None
    handle = open(path, "a")  # noqa: SIM115 - held open for the store's lifetime
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.close()
        raise SweepSpecError(f"another uwrctl sweep is writing {path.parent} now; wait for it "
                             f"or give another --out") from None
    return handle
