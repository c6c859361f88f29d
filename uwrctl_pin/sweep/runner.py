"""Monte Carlo sweeps on Dask: thousands of runs of one scenario under dispersed parameters.

:func:`sweep` runs every run of a :class:`~uwrctl_pin.sweep.spec.SweepSpec` that its
output folder does not hold yet, on a Dask ``distributed`` cluster: by default a
``LocalCluster`` of processes, one thread each, one per core; or any scheduler
(``tcp://host:8786``) or ``Client`` given. Each task is one run (:func:`run_one`): it draws
the run's parameters from its own seed, builds the scenario (mapping paths) and the plant's
perturbed model (mismatch paths), simulates, and returns one row. The client writes rows as
they arrive (:class:`~uwrctl_pin.sweep.store.SweepStore`), so a sweep killed at any
moment resumes where it stopped. A worker that dies is replaced by Dask and its runs are
scheduled again; a run's row is written once, by the client, when its result arrives.
"""

from __future__ import annotations

import contextlib
import copy
import enum
import json
import logging
import math
import numbers
import os
import signal
import time
import warnings
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from ..exceptions import UwrctlError
from ..legs.leg import Leg
from ..scenario.spec import Scenario, leg_from_spec, parse_scenario, run_scenario
from .spec import RunPlan, SweepSpec, SweepSpecError, load_sweep_spec
from .store import (
    METRIC_COLUMNS,
    SweepStore,
    SweepStoreWarning,
    check_folder,
    param_column,
)

__all__ = ["Execution", "SweepOutcome", "sweep", "run_one", "run_with_result", "rerun",
           "default_workers", "connect", "stays_in_process", "IN_PROCESS_SECONDS"]

#: Rows kept in memory before a part is written, and the longest wait between parts [s].
FLUSH_ROWS = 64
FLUSH_SECONDS = 2.0

#: The most estimated work [s of one core] that ``Execution.AUTO`` runs in this process
#: rather than on a new LocalCluster. Starting one costs 1-2 s of wall time before its first
#: row on an idle 2-core machine and 10-21 s on a loaded one, and each worker then loads the
#: compiled kernels (about 1 s of CPU); the summary waits for the cluster's shutdown as well.
#: Below this much work a cluster of two cannot finish first (docs/sweeps.md, "Where the
#: runs run").
IN_PROCESS_SECONDS = 10.0


class Execution(enum.StrEnum):
    """Where a sweep's runs run."""

    #: In this process while the work left is estimated below :data:`IN_PROCESS_SECONDS`
    #: (from the runs done here so far), else on the cluster (started then); a given
    #: client or scheduler is always used.
    AUTO = "auto"
    #: Always on Dask: the given client or scheduler, else a new LocalCluster.
    CLUSTER = "cluster"
    #: In this process, one run after the other, without Dask.
    SERIAL = "serial"


def stays_in_process(times: list[float], left: int) -> bool:
    """Whether ``Execution.AUTO`` runs the next run here, given the runs done here so far.

    ``times``: wall times [s] of the runs this process did, in order; ``left``: runs still
    to do. The first run loads the compiled kernels and is not typical of the others, so
    the estimate is the mean of the later ones (the first, until there is a second):
    ``left * mean <= IN_PROCESS_SECONDS``.
    """
    if left <= 0:
        return True
    if not times:
        return True  # nothing measured yet: one run here tells how long runs take
    typical = times[1:] or times
    return left * (sum(typical) / len(typical)) <= IN_PROCESS_SECONDS


# Nominal legs a worker has loaded, by leg table and source (a sweep loads its leg once).
_LEGS: dict[str, Leg] = {}


def default_workers() -> int:
    """Cores this process may use (the default size of the LocalCluster)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def _nominal_leg(leg_table: dict[str, Any], source: str) -> Leg:
    key = json.dumps([leg_table, source], sort_keys=True, default=str)
    if key not in _LEGS:
        _LEGS[key] = leg_from_spec(leg_table, source)
    return _LEGS[key]


def _row(plan: RunPlan, values: dict[str, Any], status: str, message: str,
         metrics: dict[str, Any] | None, wall: float) -> dict[str, Any]:
    row: dict[str, Any] = {"run_id": plan.run_id, "sample": plan.sample,
                           "controller": plan.controller, "seed": plan.seed,
                           "resampled": plan.resampled}
    row.update({param_column(p): v for p, v in values.items()})
    row.update(status=status, message=message)
    for name in METRIC_COLUMNS:
        row[name] = None if metrics is None else metrics.get(name)
    row["sim_time"] = None if metrics is None else metrics.get("wall_time")
    row["wall_time"] = wall
    return row


def _scenario_of(spec: SweepSpec, plan: RunPlan) -> Scenario:
    # the leg is loaded once per process (Scenario.build_leg shares equal descriptions)
    return parse_scenario(plan.mapping, spec.source)


def run_one(spec: SweepSpec, run_id: int) -> dict[str, Any]:
    """Run one run of a sweep; never raises for a bad run (its row says ``error``).

    Args:
        spec: The sweep.
        run_id: Which run (0 .. ``spec.n_runs`` - 1).

    Returns:
        The row: run id, sample, controller, seed, redraws, every sampled parameter, status
        (``completed``, ``tracking_lost``, ``rejected`` for a plant that stayed unphysical
        after ``max_resample`` redraws, ``error`` with its message), every metric and the
        wall times [s] (``wall_time`` of the whole task, ``sim_time`` of the simulation).

    Raises:
        SweepSpecError: ``run_id`` is not a run of the sweep.
    """
    return run_with_result(spec, run_id)[0]


def _plan(spec: SweepSpec, run_id: int) -> RunPlan:
    """The run's plan, its mismatch draws checked against the nominal leg."""
    nominal = _nominal_leg(spec.base.get("leg", {"source": "paper"}), spec.source) \
        if any(p.startswith("plant.") for p in spec.parameters) else None
    return spec.plan(run_id, nominal)


def run_with_result(spec: SweepSpec, run_id: int) -> tuple[dict[str, Any], Any]:
    """:func:`run_one`, also returning the SimulationResult (None if the run did not run)."""
    from ..legs.perturb import UnphysicalInertiaError
    from ..scenario.sections.mismatch import perturbed_scenario

    started = time.perf_counter()
    result = None
    plan = _plan(spec, run_id)
    try:
        scenario = _scenario_of(spec, plan)
        if plan.errors or plan.payload:  # the one plant-mismatch path (a world section)
            scenario = perturbed_scenario(scenario, plan.errors, label=f"run-{plan.run_id}",
                                          payload=plan.payload)
        result = run_scenario(scenario, controller=plan.controller)
        metrics = dict(result.metrics)
        metrics["bound_kept"] = bool(metrics["completed"] and not metrics["bound_violated"])
        metrics["t_end"] = float(result.t[-1] + result.dt) if len(result.t) else 0.0
        lost = result.events_of("tracking_lost")
        status = "completed" if metrics["completed"] else "tracking_lost"
        message = lost[0].detail if lost else ""
        metrics = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                   for k, v in metrics.items()}
        row = _row(plan, plan.values, status, message, metrics, 0.0)
    except UnphysicalInertiaError as exc:
        row = _row(plan, plan.values, "rejected", str(exc), None, 0.0)
    except (UwrctlError, ValueError, ArithmeticError, RuntimeError) as exc:
        row = _row(plan, plan.values, "error", f"{type(exc).__name__}: {exc}", None, 0.0)
    row["wall_time"] = time.perf_counter() - started
    return row, result


def _task(spec: SweepSpec, run_id: int) -> dict[str, Any]:
    """The Dask task: one run's row (numpy scalars made plain for Arrow)."""
    row = run_one(spec, run_id)
    return {k: (v.item() if isinstance(v, np.generic) else v) for k, v in row.items()}


@dataclass
class SweepOutcome:
    """What a sweep did.

    Attributes:
        out: The sweep folder.
        table: The whole table (every run written so far).
        ran: Runs done by this call.
        skipped: Runs found done already (a resumed sweep).
        elapsed: Wall time of this call [s].
        summary: Paths of the summary files (empty when not written).
        in_process: Runs of this call that ran in this process (the rest ran on Dask).
        execution: How the runs were placed (:class:`Execution`).
    """

    out: Path
    table: pa.Table
    ran: int
    skipped: int
    elapsed: float
    summary: dict[str, Path]
    in_process: int = 0
    execution: Execution = Execution.AUTO


def connect(scheduler: Any = None, workers: int | None = None,
            timeout: float = 10.0) -> tuple[Any, Any]:
    """A Dask ``(client, cluster or None)``.

    The given Client, a scheduler address (waiting ``timeout`` seconds for it), or a new
    LocalCluster of ``workers`` processes with one thread each.

    Raises:
        SweepSpecError: An unreachable scheduler, or ``workers`` < 1.
    """
    from dask.distributed import Client, LocalCluster

    if scheduler is not None and not isinstance(scheduler, str):
        return scheduler, None
    if isinstance(timeout, bool) or not isinstance(timeout, numbers.Real) \
            or not 0 < timeout < math.inf:
        raise SweepSpecError(f"the connect timeout must be a finite number of seconds > 0, "
                             f"got {timeout!r}")
    if scheduler is not None:
        deadline = time.monotonic() + timeout
        _probe_scheduler(scheduler, timeout)
        try:
            return Client(scheduler, timeout=f"{max(deadline - time.monotonic(), 0.1)}s"), None
        except (OSError, TimeoutError, ValueError) as exc:
            raise SweepSpecError(f"cannot reach the Dask scheduler at {scheduler}: "
                                 f"{type(exc).__name__}: {exc}") from None
    n = default_workers() if workers is None else workers
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise SweepSpecError(f"workers must be an integer >= 1, got {workers!r}")
    cluster = None
    try:
        # The worker processes must not see the terminal's Ctrl-C (it goes to the whole
        # process group; each worker printed a KeyboardInterrupt trace): SIGINT is blocked
        # in this thread while the cluster starts, so its event-loop thread, and every
        # worker it spawns (also a restarted one), inherit the blocked mask. This thread's
        # mask is restored at once; a SIGINT that came meanwhile is delivered then. The
        # client closes the workers when it stops. multiprocessing's resource tracker is
        # started first: starting it unblocks SIGINT in the thread that starts it.
        from multiprocessing import resource_tracker

        resource_tracker.ensure_running()
        old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            # The scheduler serves HTTP (health, metrics) even without a dashboard, on 8787
            # by default, and warns when that port is taken: any free port, no dashboard.
            # A worker's errors are its runs' rows; the cluster's own logs (a heartbeat
            # that fails while the cluster closes) are silenced.
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.CRITICAL,
                                   scheduler_kwargs={"dashboard_address": ":0"})
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)
        return Client(cluster), cluster
    except BaseException:
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close()
        raise


#: Largest first message a Dask scheduler sends (its handshake: a small msgpack mapping).
MAX_HANDSHAKE_BYTES = 1 << 20


def _probe_scheduler(address: str, timeout: float) -> None:
    """Check that a ``tcp://`` address answers like a Dask scheduler, within ``timeout``.

    A Dask listener writes its handshake first: an 8-byte length, then that many bytes.
    Dask's own client waits for it without a deadline (an HTTP server, which says nothing
    until asked, hangs it) and allocates whatever length it is sent (a peer that sends
    2**61 crashes it), so this reads it first, bounded in time and size.

    Raises:
        SweepSpecError: Unreachable, silent, or sends something that is not a handshake.
    """
    import socket
    import struct

    scheme, _, location = address.rpartition("://")
    if scheme not in ("", "tcp"):
        return  # tls://, ws://, inproc://: Dask's own connection only
    host, _, port = location.rpartition(":")
    host = host.strip("[]")
    if not host or not port.isdigit():
        raise SweepSpecError(f"scheduler address {address!r} is not tcp://HOST:PORT")
    deadline = time.monotonic() + timeout

    def left() -> float:
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            raise TimeoutError
        return remaining

    try:
        with socket.create_connection((host, int(port)), timeout=left()) as sock:
            received = b""
            need = 8
            while len(received) < need:
                sock.settimeout(left())
                chunk = sock.recv(need - len(received))
                if not chunk:
                    raise SweepSpecError(f"{address} closed the connection before a Dask "
                                         f"handshake: not a Dask scheduler")
                received += chunk
                if need == 8 and len(received) == 8:
                    (length,) = struct.unpack("<Q", received)
                    if not 0 < length <= MAX_HANDSHAKE_BYTES:
                        raise SweepSpecError(
                            f"{address} sent a first message of {length} bytes, not a Dask "
                            f"handshake (at most {MAX_HANDSHAKE_BYTES}): not a Dask scheduler")
                    need = 8 + length
    except TimeoutError:
        raise SweepSpecError(f"no Dask handshake from {address} within {timeout:g} s "
                             f"(--connect-timeout): not a Dask scheduler, or not answering"
                             ) from None
    except OSError as exc:
        raise SweepSpecError(f"cannot reach the Dask scheduler at {address}: "
                             f"{exc.strerror or type(exc).__name__}") from None


def _progress(total: int, initial: int, enabled: bool) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="run", disable=None if enabled else True,
                dynamic_ncols=True, desc="sweep")


def sweep(spec: SweepSpec | str | os.PathLike, out: str | os.PathLike,
          client: Any = None, *, workers: int | None = None, serial: bool = False,
          execution: Execution | str = Execution.AUTO, progress: bool = True,
          summary: bool = True, on_rows: Callable[[list[dict[str, Any]]], None] | None = None,
          flush_rows: int = FLUSH_ROWS, connect_timeout: float = 10.0) -> SweepOutcome:
    """Run the runs of ``spec`` that ``out`` does not hold yet, and write the table.

    Args:
        spec: A SweepSpec or a spec file.
        out: The sweep folder (created; a folder of another sweep is refused).
        client: A ``dask.distributed.Client`` or a scheduler address; default a new
            LocalCluster of ``workers`` processes (default: one per core), closed at the end.
        workers: Size of the LocalCluster.
        serial: Run in this process, without Dask (``execution="serial"``).
        execution: Where the runs run (:class:`Execution`): ``auto`` (default) keeps a
            sweep whose work is estimated below :data:`IN_PROCESS_SECONDS` in this process
            and starts the LocalCluster only for a larger one; ``cluster`` always uses Dask;
            ``serial`` never. The rows are the same in each.
        progress: A progress bar on stderr (when it is a terminal).
        summary: Write ``summary.md`` and the figures (of the rows so far).
        on_rows: Called with each batch of rows right after it is written.
        flush_rows: Rows per part at most (a part is also written every
            :data:`FLUSH_SECONDS`).
        connect_timeout: Seconds to wait for a scheduler given by address.

    Returns:
        The outcome, with the whole table.

    Raises:
        SweepSpecError: A bad spec, another sweep in ``out``, an unreachable scheduler,
            an unknown ``execution``.
    """
    if not isinstance(spec, SweepSpec):
        spec = load_sweep_spec(spec)
    try:
        mode = Execution.SERIAL if serial else Execution(execution)
    except ValueError:
        raise SweepSpecError(f"execution must be one of "
                             f"{', '.join(e.value for e in Execution)}, got {execution!r}"
                             ) from None
    if mode is Execution.SERIAL and client is not None:
        raise SweepSpecError("a serial sweep runs in this process: give no client or "
                             "scheduler")
    if mode is Execution.AUTO and client is not None:
        mode = Execution.CLUSTER  # the caller's cluster is what they asked for
    started = time.perf_counter()
    # Everything that can refuse (another sweep's folder, a scheduler that does not answer)
    # is checked before anything is written into ``out``.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SweepStoreWarning)  # the writing store says it
        with SweepStore(out, spec, readonly=True) as reader:
            pending = spec.n_runs - len(reader.done())
    if mode is Execution.AUTO and workers is not None and (
            isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise SweepSpecError(f"workers must be an integer >= 1, got {workers!r}")
    dask = _Dask(client, workers, connect_timeout)
    if pending and mode is Execution.CLUSTER:
        dask.connect()
    try:
        return _sweep(spec, out, dask, mode, progress, summary, on_rows, flush_rows, started)
    finally:
        dask.close()


class _Dask:
    """The sweep's Dask client, connected when first needed; a cluster it made is closed.

    While a LocalCluster of this sweep lives, the loggers of Dask's client-side event loop
    are quiet: Ctrl-C while a call waits makes them log callback errors, and the closing
    cluster more (our own cluster's noise).
    """

    def __init__(self, client: Any, workers: int | None, timeout: float) -> None:
        self.given, self.workers, self.timeout = client, workers, timeout
        self.client: Any = None
        self.cluster: Any = None
        self._quiet: contextlib.ExitStack | None = None

    def connect(self) -> Any:
        if self.client is None:
            self.client, self.cluster = connect(self.given, self.workers, self.timeout)
            if self.cluster is not None:
                self._quiet = contextlib.ExitStack()
                self._quiet.enter_context(_quiet_cluster_logs())
        return self.client

    def close(self) -> None:
        if self.cluster is not None:
            _close(self.client, self.cluster)
        if self._quiet is not None:
            self._quiet.close()


@contextlib.contextmanager
def _quiet_cluster_logs() -> Iterator[None]:
    """The loggers of Dask's client-side event loop at CRITICAL, restored after."""
    loggers = [logging.getLogger(name) for name in ("distributed", "asyncio", "tornado")]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels, strict=True):
            logger.setLevel(level)


def _close(client: Any, cluster: Any) -> None:
    """Close a LocalCluster this module made, quietly (its workers may be gone already).

    Closed after Ctrl-C, the in-process scheduler logs the tasks it was handling (a scatter
    that lost its worker) as errors, and asyncio the futures nobody awaits any more: noise
    of a shutdown we asked for (the loggers are quiet meanwhile, :func:`_quiet_cluster_logs`).
    """
    import gc

    with _quiet_cluster_logs():
        with contextlib.suppress(Exception):
            client.close()
        with contextlib.suppress(Exception):
            cluster.close()
        gc.collect()  # the abandoned tasks are reported when collected: now, quietly


def _sweep(spec: SweepSpec, out: str | os.PathLike, dask: _Dask, mode: Execution,
           progress: bool, summary: bool,
           on_rows: Callable[[list[dict[str, Any]]], None] | None, flush_rows: int,
           started: float) -> SweepOutcome:
    store = SweepStore(out, spec)
    store.consolidate()
    done = store.done()
    todo = [i for i in range(spec.n_runs) if i not in done]
    ran = 0
    here: list[float] = []  # wall times of the runs done in this process
    buffer: list[dict[str, Any]] = []
    last_flush = time.monotonic()

    def flush() -> None:
        nonlocal last_flush
        if buffer:
            store.append(buffer)
            if on_rows is not None:
                on_rows(list(buffer))
            buffer.clear()
        last_flush = time.monotonic()

    bar = _progress(spec.n_runs, len(done), progress)
    finished = False
    try:
        for row in _rows(spec, todo, dask, mode, here):
            buffer.append(row)
            ran += 1
            bar.update(1)
            if len(buffer) >= flush_rows or time.monotonic() - last_flush >= FLUSH_SECONDS:
                flush()
        finished = True
    finally:
        # Also on Ctrl-C: the rows already received are kept.
        flush()
        bar.close()
        if not finished:
            store.close()
    table = store.consolidate()
    store.close()
    paths: dict[str, Path] = {}
    if summary and table.num_rows:
        from .summary import write_summary

        paths = write_summary(table, spec, store.out)
    if mode is Execution.AUTO:
        mode = Execution.CLUSTER if dask.client is not None else Execution.SERIAL
    return SweepOutcome(out=store.out, table=table, ran=ran, skipped=len(done),
                        elapsed=time.perf_counter() - started, summary=paths,
                        in_process=len(here), execution=mode)


def _rows(spec: SweepSpec, todo: list[int], dask: _Dask, mode: Execution,
          here: list[float]) -> Iterable[dict[str, Any]]:
    """Rows of the runs in ``todo``, in completion order.

    ``mode`` AUTO runs here while :func:`stays_in_process` says so, then connects ``dask``
    for the rest; the wall time of every run done here is appended to ``here``.
    """
    position = 0
    while position < len(todo) and (
            mode is Execution.SERIAL
            or (mode is Execution.AUTO and stays_in_process(here, len(todo) - position))):
        started = time.perf_counter()
        try:
            row = _task(spec, todo[position])
        except Exception as exc:  # noqa: BLE001 - as a run Dask gives up on: its row says so
            row = _failed_row(spec, todo[position], exc)
            row["wall_time"] = time.perf_counter() - started
        position += 1
        here.append(float(row["wall_time"]))
        yield row
    rest = todo[position:]
    if not rest:
        return
    from dask.distributed import as_completed

    client = dask.connect()
    spec_future = client.scatter(spec, broadcast=True, hash=False)
    keys = [f"uwrctl-sweep-{spec.fingerprint()[:16]}-{i}" for i in rest]
    futures = client.map(_task, [spec_future] * len(rest), rest, key=keys, pure=False)
    ids = dict(zip((f.key for f in futures), rest, strict=True))
    for future in as_completed(futures):
        try:
            row = future.result()
        except Exception as exc:  # noqa: BLE001 - a run Dask gave up on (KilledWorker)
            row = _failed_row(spec, ids[future.key], exc)
        future.release()
        yield row


def _failed_row(spec: SweepSpec, run_id: int, exc: BaseException) -> dict[str, Any]:
    plan = _plan(spec, run_id)
    row = _row(plan, plan.values, "error", f"{type(exc).__name__}: {exc}", None, float("nan"))
    return {k: (v.item() if isinstance(v, np.generic) else v) for k, v in row.items()}


def rerun(spec: SweepSpec | str | os.PathLike, run_id: int, out: str | os.PathLike,
          figures: bool = True) -> dict[str, Any]:
    """Run one run alone and write its full result folder (``uwrctl view`` reads it).

    ``out`` is usually ``DIR/run-ID`` of the sweep folder ``DIR`` (``uwrctl sweep --rerun``):
    when its parent is a sweep folder, its fingerprint must be the spec's (a rerun of another
    spec would write a run that the table beside it does not hold).

    Returns:
        Its row (equal to the sweep table's row but for the wall times); also written to
        ``out/row.json`` with the sweep's name and fingerprint.

    Raises:
        SweepSpecError: ``run_id`` is not a run of the sweep, or ``out``'s parent is the
            folder of another sweep.
    """
    from ..results.folders import write_json, write_run

    if not isinstance(spec, SweepSpec):
        spec = load_sweep_spec(spec)
    out = Path(out)
    if any((out.parent / name).exists() for name in ("sweep.json", "results.parquet", "parts")):
        check_folder(out.parent, spec)  # out's parent is a sweep folder
    spec.plan(run_id)  # an id outside the sweep is refused before any work
    row, result = run_with_result(spec, run_id)
    if result is not None:
        write_run(result, out, figures=figures)
    write_json({**copy.deepcopy(row), "sweep": spec.name, "fingerprint": spec.fingerprint()},
               out / "row.json")
    return row
