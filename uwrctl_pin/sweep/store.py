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
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from ..files import atomic_path, atomic_write_text
from .spec import SweepSpec, SweepSpecError

__all__ = ["METRIC_COLUMNS", "TIMING_COLUMNS", "SweepStore", "table_schema", "param_column"]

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

_TYPES = {"float": pa.float64(), "string": pa.string(), "bool": pa.bool_()}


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

    Raises:
        SweepSpecError: The folder holds another sweep (a different fingerprint), or another
            client is writing it now.
    """

    def __init__(self, out: str | os.PathLike, spec: SweepSpec):
        self.out = Path(out)
        self.spec = spec
        self.schema = table_schema(spec)
        self.parts = self.out / "parts"
        self.table_path = self.out / "results.parquet"
        self.parts.mkdir(parents=True, exist_ok=True)
        record = self.out / "sweep.json"
        fingerprint = spec.fingerprint()
        if record.is_file():
            old = json.loads(record.read_text(encoding="utf-8"))
            if old.get("fingerprint") != fingerprint:
                raise SweepSpecError(
                    f"{self.out} holds another sweep ('{old.get('name')}', fingerprint "
                    f"{str(old.get('fingerprint'))[:12]}); give a new --out or remove it")
        else:
            atomic_write_text(record, json.dumps(spec.describe(), indent=2, default=str) + "\n")
        self._lock = _lock(self.out / ".lock")
        # Temporary files of writes interrupted by a kill: never renamed, never read.
        for folder in (self.out, self.parts):
            for stale in folder.glob(".*.parquet"):
                stale.unlink(missing_ok=True)
        self._counter = 0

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

    def table(self) -> pa.Table:
        """Every run written so far, one row per run id, sorted by run id."""
        tables = [pq.read_table(path, schema=self.schema)
                  for path in [self.table_path, *self._part_files()] if path.is_file()]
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
        merged = self._part_files()
        table = self.table()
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
