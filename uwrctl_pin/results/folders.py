"""Run folders on disk, written as a whole, and the Table 2 comparison of Sect. 4.3.

A run folder holds:

- ``manifest.json``: what was run (scenario, controller and its gains, leg and how to
  rebuild it, joints, dt, duration, events, the run's info, the files of the folder);
- ``metrics.json``: what came out (E1, E2, T0, margins, chattering, the window, ...);
- ``trajectory.npz``: the sampled signals; and the figures (``errors.png``, ...);
- ``run.mcap`` (``uwrctl run --bag``): the same signals as a ROS 2 bag (:mod:`.bag`).

Folders written before the split (one ``metrics.json`` holding both) are still read.

A folder is written as a whole: everything goes into a hidden staging folder beside it,
which then replaces the old folder in two renames (signals held back in between), so a
reader sees the old run or the new one, never a mixture (two runs into one ``--out`` at
once: the last one wins, whole; a rerun without figures leaves no old PNG). A folder that
exists and is not a run folder is refused rather than replaced.

JSON is strict: a non-finite number (an infinite T0, a NaN) is written as ``null``.
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import re
import shutil
import stat
import tempfile
import zipfile
import zlib
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import InputError, UwrctlError
from ..files import atomic_path, json_ready
from ..interrupts import deferred_signals
from ..sim.result import SimulationResult

if TYPE_CHECKING:
    from ..scenario.spec import Scenario

__all__ = [
    "FIGURES_SKIPPED",
    "plots_available",
    "PAPER_TABLE2",
    "MANIFEST",
    "METRICS",
    "TRAJECTORY",
    "RUN_ARRAYS",
    "atomic_path",
    "safe_name",
    "staged_folder",
    "check_output_folder",
    "OWN_FILES",
    "to_json",
    "write_json",
    "write_run",
    "load_run",
    "read_result",
    "compare_controllers",
    "table2_markdown",
]

#: File names of a run folder.
MANIFEST, METRICS, TRAJECTORY = "manifest.json", "metrics.json", "trajectory.npz"
#: Arrays every ``trajectory.npz`` holds, shape (N,) for ``t`` and (N, p) for the others
#: (``v_d`` may be absent in folders of older versions).
RUN_ARRAYS = ("t", "q", "v", "q_d", "e", "bound", "tau", "tau_applied")
#: Version of the run-folder layout written by :func:`write_run`.
RUN_FORMAT = 2

#: Table 2 of the paper: E1, E2, T0 [s] of the four controllers in Sect. 4.3.
PAPER_TABLE2: dict[str, dict[str, float]] = {
    "asmc": {"E1": 0.1076, "E2": 0.1026, "T0": 1.820},
    "aftsmc": {"E1": 0.09460, "E2": 0.05569, "T0": 0.3950},
    "nonsingular": {"E1": 0.01394, "E2": 0.005406, "T0": 0.6100},
    "integral": {"E1": 0.01240, "E2": 0.0001272, "T0": 1.095},
}

_LABELS = {"asmc": "ASMC", "aftsmc": "AFTSMC", "nonsingular": "Nonsingular PPTSMC",
           "integral": "Integral PPTSMC", "ctpd": "Computed-torque PD"}

_UNSAFE = re.compile(r"[^A-Za-z0-9._+-]+")


def safe_name(text: Any, default: str = "run") -> str:
    """``text`` as one harmless path component (for folders named after a scenario or robot).

    Anything but letters, digits and ``. _ + -`` becomes ``_``, runs of dots become one
    and leading dots go, so a
    name such as ``/elsewhere/x`` or ``../../x`` can never point outside the output root.
    """
    name = re.sub(r"\.{2,}", ".", _UNSAFE.sub("_", str(text))).strip("_").lstrip(".")[:100]
    return name or default


def to_json(data: Any) -> str:
    """Strict JSON text of ``data`` (numpy values converted, non-finite numbers as null)."""
    return json.dumps(json_ready(data), indent=2, allow_nan=False) + "\n"


def write_json(data: dict[str, Any], path: str | os.PathLike) -> Path:
    """Write strict JSON (:func:`to_json`) atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(to_json(data), encoding="utf-8")
    return Path(path)


#: Names of the files this package writes into a run, walk or comparison folder (all
#: layouts); with the names its ``manifest.json`` lists under ``files``, the only entries a
#: folder may hold to be replaced (anything else is the user's: the folder is refused).
OWN_FILES = frozenset({MANIFEST, METRICS, TRAJECTORY, "errors.png", "torques.png",
                       "torque_rate.png", "foot_path.png", "contact_force.png", "water.png",
                       "walk.png", "replay.html", "table2.json", "table2.md", "run.mcap",
                       "walk.mcap"})


def _listed_files(folder: Path) -> set[str]:
    """The plain file names the folder's ``manifest.json`` lists under ``files``."""
    from ..limits import read_text_file

    try:
        files = json.loads(read_text_file(folder / MANIFEST, "manifest")).get("files", {})
    except (UwrctlError, ValueError, AttributeError):
        return set()
    values = files.values() if isinstance(files, dict) else ()
    return {v for v in values if isinstance(v, str) and v == Path(v).name
            and not v.startswith(".")}


class _StaleListingError(Exception):
    """An entry listed a moment ago is gone: the listing is stale, take it again."""


def _foreign_entry(folder: Path, entries: set[str]) -> str | None:
    """The first entry of ``folder`` this package did not write, or None.

    Ours: a file of :data:`OWN_FILES` or of the manifest's listing, a hidden temporary file
    of one of them (``.metrics.json.x1y2.json``, left by a killed writer) and, in a
    comparison folder, a controller's run folder that holds nothing else.
    """
    own = OWN_FILES | _listed_files(folder)
    for name in sorted(entries):
        path = folder / name
        try:  # one lstat per entry: a concurrent writer may swap the folder between calls
            mode = os.lstat(path).st_mode
        except FileNotFoundError:
            raise _StaleListingError(name) from None  # moved since the listing
        is_file, is_dir = stat.S_ISREG(mode), stat.S_ISDIR(mode)
        if not (is_file or is_dir):  # a symlink, a device, a FIFO: never ours
            return name
        if is_file and (name in own or (name.startswith(".") and any(
                name.startswith(f".{mine}.") for mine in own))):
            continue
        if is_dir and name in _LABELS:
            try:
                inner = {entry.name for entry in os.scandir(path)}
            except OSError:
                return name
            if MANIFEST in inner or METRICS in inner:
                foreign = _foreign_entry(path, inner)
                if foreign is None:
                    continue
                return f"{name}/{foreign}"
        return name
    return None


def _refusal(folder: Path, markers: tuple[str, ...]) -> str | None:
    """Why ``folder`` may not be replaced, or None: absent, empty, or holding only ours.

    A concurrent writer may move the folder aside and delete it while it is listed (its
    files then seem to be missing): a listing counts only if the same folder is still there
    after it, else it is taken again.
    """
    for _ in range(20):
        try:
            before = folder.stat()
            if not stat.S_ISDIR(before.st_mode):
                return "a file"
            entries = {entry.name for entry in os.scandir(folder)}
            after = folder.stat()
        except FileNotFoundError:
            if not folder.exists():
                return None  # gone meanwhile: nothing of the user's to keep
            continue
        if (before.st_dev, before.st_ino) == (after.st_dev, after.st_ino):
            if not entries:
                return None
            if not any(name in entries for name in markers):
                return f"a folder without {' or '.join(markers)}"
            try:
                foreign = _foreign_entry(folder, entries)
            except _StaleListingError:
                continue
            return None if foreign is None else \
                f"a folder holding {foreign!r}, which uwrctl did not write"
    return "a folder that keeps changing"


def _protected(out: Path) -> str | None:
    """Why ``out`` may never be replaced as a whole (the root, home, the current folder)."""
    try:
        where, cwd, home = out.resolve(), Path.cwd().resolve(), Path.home().resolve()
    except (OSError, RuntimeError):
        return None
    if where == Path(where.anchor):
        return "the root folder"
    if where == cwd:
        return "the current folder"
    if where in cwd.parents:
        return "a parent of the current folder"
    if where == home:
        return "the home folder"
    return None


def check_output_folder(out_dir: str | os.PathLike,
                        markers: tuple[str, ...] = (MANIFEST, METRICS)) -> Path:
    """Refuse an output folder that must not be replaced; called before any work.

    Refused: the root folder, the home folder, the current folder or one of its parents
    (replacing them would move the user's files aside), a file, and a folder that holds
    anything this package did not write (:data:`OWN_FILES`, the manifest's ``files``) or
    none of ``markers``. An absent or empty folder is fine.

    Raises:
        InputError: The message names the folder and, for a folder of the user's, one of
            its files.
    """
    out = Path(out_dir)
    protected = _protected(out)
    if protected is not None:
        raise InputError(f"output folder {out} is {protected}, which is never replaced; give "
                         f"a folder of its own (e.g. results/run)")
    why = _refusal(out, markers) if out.exists() or out.is_symlink() else None
    if why is not None:
        raise InputError(f"output folder {out} exists and is {why}; give a new or empty "
                         f"folder, or a run folder to replace")
    return out


@contextlib.contextmanager
def staged_folder(out_dir: str | os.PathLike, markers: tuple[str, ...] = (MANIFEST, METRICS)
                  ) -> Iterator[Path]:
    """Yield a hidden staging folder beside ``out_dir``; on success it replaces ``out_dir``.

    On any exception (KeyboardInterrupt and the CLI's SIGTERM included) the staging folder
    is removed and ``out_dir`` is left as it was.

    Args:
        out_dir: The folder to (re)write.
        markers: File names that make an existing folder one of ours (replaceable).

    Raises:
        InputError: ``out_dir`` is refused by :func:`check_output_folder` (a file, a
            folder holding a file of the user's or none of ``markers``, the current folder
            or a parent of it, the root or the home folder): it is not replaced.
    """
    out = check_output_folder(out_dir, markers)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = None
    try:
        with deferred_signals():
            stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".staging",
                                          dir=out.parent))
        os.chmod(stage, _folder_mode())  # mkdtemp's 0700 would leak into the result
        yield stage
        with deferred_signals():
            _swap(stage, out)
    except OSError as exc:
        # A read-only or full --out: name the user's folder, not the hidden staging one.
        named = str(exc.filename or "")
        if named.startswith(str(out.parent / f".{out.name}.")):
            inside = Path(named).relative_to(stage) if stage is not None and \
                Path(named).is_relative_to(stage) else Path()
            raise type(exc)(exc.errno, exc.strerror, str(out / inside)) from None
        raise
    finally:
        if stage is not None and stage.exists():
            with deferred_signals():
                shutil.rmtree(stage, ignore_errors=True)


def _folder_mode() -> int:
    """Permission bits a new folder gets under the current umask (0755 under 022)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o777 & ~mask


def _swap(stage: Path, out: Path) -> None:
    """Put ``stage`` where ``out`` is: move the old folder aside, rename, remove the old one.

    A concurrent writer may swap its folder in between; then the rename finds ``out``
    again and the loop moves that one aside too (the last writer wins, whole).
    """
    for _ in range(20):
        old = None
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".old", dir=out.parent))
            try:
                os.replace(out, old)  # replaces the empty placeholder folder
            except FileNotFoundError:
                old.rmdir()
                old = None
        try:
            os.rename(stage, out)
            return
        except OSError as exc:
            # A concurrent writer's folder took the place (and may be gone again already,
            # moved aside by a third): look again. Any other error is the caller's.
            if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                raise
            last = exc
        finally:
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
    raise InputError(f"cannot replace output folder {out}: other writers keep replacing it "
                     f"({last})")


#: The manifest's note when figures were asked for but matplotlib is not installed.
FIGURES_SKIPPED = "skipped: figures need uwrctl_pin[plots] (pip install 'uwrctl_pin[plots]')"


def plots_available() -> bool:
    """Whether matplotlib (the ``[plots]`` extra) can be imported."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


def write_run(result: SimulationResult, out_dir: str | os.PathLike, figures: bool = True,
              phase: Callable[[str], None] | None = None,
              also: Callable[[Path], dict[str, str]] | None = None) -> dict[str, Path]:
    """Write a run folder: manifest.json, metrics.json, trajectory.npz and the figures.

    The folder is written as a whole (:func:`staged_folder`): an existing run folder there
    is replaced, files included that this run does not write (old figures).

    Args:
        result: The run.
        out_dir: Its folder (created; an existing run folder is replaced).
        figures: Also draw the PNG figures.
        phase: Called with the name of each step (``"write"``, ``"figures"``,
            ``"replace"``), e.g. to print progress.
        also: Writes more files into the folder being staged and returns their names by
            kind (``uwrctl run --bag``: the ROS 2 bag, :mod:`.bag`).

    Returns:
        Paths of the files written, by kind (``manifest``, ``metrics``, ``trajectory``,
        and the figures' names).
    """
    out = Path(out_dir)
    phase = phase or (lambda name: None)
    info = result.info
    controller = info.get("controller", {})
    manifest = {
        "format": "uwrctl-run",
        "version": RUN_FORMAT,
        "dt": result.dt,
        "duration": info.get("duration"),
        "controller": controller.get("controller") if isinstance(controller, dict)
        else controller,
        "controller_settings": controller,
        "engine": info.get("engine"),  # which engine ran the ticks (sim/engine.py)
        "scenario": info.get("scenario"),
        "leg": info.get("leg"),
        "joints": list(result.joint_names),
        "events": [event.to_dict() for event in result.events],
        "info": {k: v for k, v in info.items() if k not in ("controller",)},
    }
    phase("write")
    names: dict[str, str] = {"manifest": MANIFEST, "metrics": METRICS, "trajectory": TRAJECTORY}
    with staged_folder(out) as stage:
        write_json(result.metrics, stage / METRICS)
        with atomic_path(stage / TRAJECTORY) as tmp:
            with open(tmp, "wb") as handle:
                # numpy's stub types **kwds as if a key could be allow_pickle (a bool).
                np.savez_compressed(handle, joint_names=np.array(result.joint_names),
                                    **result.arrays())  # type: ignore[arg-type]
        if figures and not plots_available():
            # the core has no matplotlib: the run's data is whole; its figures need [plots]
            manifest["figures"] = FIGURES_SKIPPED
            figures = False
        if figures:
            phase("figures")
            from .figure_file import drawing
            from .figures import plot_run, plot_torque_rate
            from .walking_figures import plot_walking
            from .water_figures import plot_water

            # Signals wait while matplotlib draws (figure_file.drawing): it turned an
            # interrupt into its own traceback (exit 1); then the staging folder goes.
            with drawing():
                drawn = dict(plot_run(result, stage))
                drawn["torque_rate"] = plot_torque_rate(result, stage / "torque_rate.png")
                drawn.update(plot_walking(result, stage))  # foot path, contact force
                drawn.update(plot_water(result, stage))  # water.png when under water
            names.update({kind: Path(path).name for kind, path in drawn.items()})
        if also is not None:
            names.update(also(stage))
        write_json({**manifest, "files": names}, stage / MANIFEST)
        phase("replace")
    return {kind: out / name for kind, name in names.items()}


def _read_json(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise InputError(f"cannot read {path}: {exc}") from None
    if not isinstance(data, dict):
        raise InputError(f"{path} must hold a JSON object, got {type(data).__name__}")
    return data


def load_run(run_dir: str | os.PathLike) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Read a run folder: (manifest merged with metrics, arrays), validated.

    Reads the current layout (manifest.json + metrics.json) and the older one (one
    metrics.json holding both). The result's keys: those of the manifest (dt, duration,
    controller, scenario, leg, joints, events, info), ``metrics`` (the metrics), and the
    metrics' keys at the top level too, as the old single file had them.

    Raises:
        InputError: Not a run folder, or a file that is missing, truncated, corrupt, of
            the wrong type or inconsistent (the message names the file and the key).
    """
    run_dir = Path(run_dir)
    manifest_path, metrics_path = run_dir / MANIFEST, run_dir / METRICS
    npz_path = run_dir / TRAJECTORY
    if not run_dir.is_dir():
        raise InputError(f"{run_dir} is not a run directory (no such folder)")
    for path in (metrics_path, npz_path):
        if not path.is_file():
            raise InputError(f"{run_dir} is not a run directory: {path.name} is missing")
    metrics = _read_json(metrics_path)
    if manifest_path.is_file():
        manifest = _read_json(manifest_path)
        record = {**metrics, **manifest, "metrics": metrics}
    else:  # a folder from before the split: metrics.json is the manifest
        record = {**metrics, "metrics": metrics}
    _check_manifest(record, run_dir)
    arrays = _read_arrays(npz_path)
    _check_arrays(arrays, npz_path, len(record.get("joints") or ()) or None)
    return record, arrays


def _check_manifest(record: dict[str, Any], run_dir: Path) -> None:
    where = f"run directory {run_dir}"
    dt = record.get("dt", 1e-3)
    if isinstance(dt, bool) or not isinstance(dt, int | float) or not (
            math.isfinite(dt) and dt > 0):
        raise InputError(f"{where}: 'dt' must be a positive number, got {dt!r}")
    for key, kind in (("info", dict), ("events", list), ("joints", list)):
        if key in record and not isinstance(record[key], kind):
            raise InputError(f"{where}: '{key}' must be a JSON {kind.__name__}, "
                             f"got {record[key]!r:.60}")
    info = record.get("info", {})
    spec = info.get("leg_spec")
    if spec is not None and not isinstance(spec, dict):
        raise InputError(f"{where}: 'info.leg_spec' must be a JSON object, got {spec!r:.60}")
    for i, event in enumerate(record.get("events", [])):
        if not (isinstance(event, dict) and set(event) <= {"time", "kind", "joint", "detail"}
                and isinstance(event.get("time"), int | float)
                and isinstance(event.get("kind"), str)):
            raise InputError(f"{where}: events[{i}] must be an object with a numeric 'time' "
                             f"and a 'kind', got {event!r:.80}")
    if not all(isinstance(name, str) for name in record.get("joints", [])):
        raise InputError(f"{where}: 'joints' must be a list of joint names")


def _read_arrays(npz_path: Path) -> dict[str, np.ndarray]:
    try:
        with np.load(npz_path, allow_pickle=False) as data:
            return {name: data[name] for name in data.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error,
            NotImplementedError) as exc:
        raise InputError(f"cannot read {npz_path} (truncated or corrupt?): "
                         f"{type(exc).__name__}: {exc}") from None
    except AttributeError:  # np.load of a non-zip file returns a bare array or garbage
        raise InputError(f"cannot read {npz_path}: not an .npz archive") from None


def _check_arrays(arrays: dict[str, np.ndarray], path: Path, p: int | None) -> None:
    if not isinstance(arrays, dict):
        raise InputError(f"cannot read {path}: not an .npz archive")
    missing = [name for name in RUN_ARRAYS if name not in arrays]
    if missing:
        raise InputError(f"{path} lacks the array(s) {', '.join(missing)}")
    t = arrays["t"]
    if t.ndim != 1 or t.dtype.kind != "f" or len(t) == 0:
        raise InputError(f"{path}: 't' must be a non-empty float vector, got shape {t.shape} "
                         f"{t.dtype}")
    n = len(t)
    p = p or (arrays["q"].shape[1] if arrays["q"].ndim == 2 else None)
    for name in (*RUN_ARRAYS[1:], "v_d"):
        if name not in arrays:
            continue
        x = arrays[name]
        if x.shape != (n, p) or x.dtype.kind != "f":
            raise InputError(f"{path}: '{name}' must be a float array of shape ({n}, {p}), "
                             f"got {x.shape} {x.dtype}")
    if not np.all(np.isfinite(t)):
        raise InputError(f"{path}: 't' holds NaN or inf")


def read_result(run_dir: str | os.PathLike, leg: Any = None) -> SimulationResult:
    """A :class:`SimulationResult` from a run folder, with its leg rebuilt (for the viewer).

    Args:
        run_dir: The run folder.
        leg: The run's leg; default rebuilt from the ``leg_spec`` the folder records.

    Raises:
        InputError: As :func:`load_run`.
        URDFError, ScenarioError: The leg recorded in the folder cannot be rebuilt.
    """
    from ..scenario.spec import leg_from_spec
    from ..sim.result import Event

    record, arrays = load_run(run_dir)
    info = record.get("info", {})
    if leg is None:
        leg = leg_from_spec(info.get("leg_spec") or {"source": "paper"})
    if arrays["q"].shape[1] != leg.p:
        raise InputError(f"run directory {run_dir}: trajectory has {arrays['q'].shape[1]} "
                         f"joints, its leg '{leg.name}' has {leg.p}")
    events = [Event(**e) for e in record.get("events", [])]
    return SimulationResult(
        **{name: arrays[name] for name in RUN_ARRAYS},
        v_d=arrays.get("v_d", np.zeros_like(arrays["q"])), joint_names=leg.joint_names,
        dt=float(record.get("dt", 1e-3)), events=events, metrics=record["metrics"],
        info=info, leg=leg,
        extras={name.removeprefix("extra/"): value for name, value in arrays.items()
                if name.startswith("extra/")},
    )


def compare_controllers(scenario: Scenario | str | os.PathLike,
                        controllers: Sequence[str] = tuple(_LABELS),
                        progress: Callable[[str], Callable[[float], None] | None] | None = None
                        ) -> dict[str, SimulationResult]:
    """Run one scenario with each controller (Table 2 of Sect. 4.3), in Table 2's order.

    Args:
        scenario: A Scenario, a shipped scenario name or a TOML path.
        controllers: Controller names.
        progress: ``progress(name)`` returns the progress callback of that controller's run.
    """
    from ..scenario.spec import load_scenario, run_scenario

    if isinstance(scenario, str | os.PathLike):
        scenario = load_scenario(scenario)
    return {name: run_scenario(scenario, controller=name,
                               progress=None if progress is None else progress(name))
            for name in controllers}


def table2_markdown(results: dict[str, SimulationResult], window_definition: str = "") -> str:
    """Table 2 with the paper's values beside ours, as Markdown."""
    lines = [
        "| Algorithm | E1 (paper) | E1 (ours) | E2 (paper) | E2 (ours) | T0 [s] (paper) "
        "| T0 [s] (ours) |",
        "|---|---|---|---|---|---|---|",
    ]
    for name in _LABELS:
        if name not in results:
            continue
        ours = results[name].metrics
        paper = {key: f"{value:.4g}" for key, value in PAPER_TABLE2.get(name, {}).items()}
        lines.append(
            f"| {_LABELS[name]} | {paper.get('E1', '-')} | {ours['E1']:.4g} "
            f"| {paper.get('E2', '-')} | {ours['E2']:.4g} | {paper.get('T0', '-')} "
            f"| {ours['T0']:.4g} |"
        )
    notes = [f"{_LABELS.get(name, name)}: {r.metrics['window_note']}"
             for name, r in results.items() if r.metrics.get("window_note")]
    if window_definition:
        lines += ["", f"Window: {window_definition}"]
    # An actuator sees the worst second, which the run's average can hide (docs/claims.md).
    chattering = [f"{_LABELS.get(name, name)} {r.metrics['chattering']:.4g} / "
                  f"{r.metrics['chattering_worst_1s']:.4g}"
                  for name, r in results.items() if "chattering_worst_1s" in r.metrics]
    if chattering:
        lines += ["", "Chattering [N m/s], run average / worst 1 s window after the first "
                  "second: " + "; ".join(chattering)]
    if notes:
        lines += ["", "Note: " + "; ".join(notes)]
    return "\n".join(lines) + "\n"
