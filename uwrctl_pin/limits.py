"""Size limits: what the package refuses before it starts work it could not finish.

Every input that sets an amount of work or memory is bounded here, in one place, and
``docs/errors.md`` lists them. A refusal is a :class:`~uwrctl_pin.exceptions.ParameterError`
(or :class:`~uwrctl_pin.exceptions.ScenarioError` for a scenario file) that says how much
the input asked for and what the limit is.
"""

from __future__ import annotations

import math
import numbers
import os
import stat
from pathlib import Path

from .exceptions import ParameterError, UwrctlError

__all__ = [
    "MAX_SUBSTEPS",
    "MAX_PLANT_STEPS",
    "MAX_REPLAY_FRAMES",
    "MAX_NUMBER_TEXT",
    "MAX_EXPONENT",
    "MAX_SCENARIO_BYTES",
    "MAX_BENCH_REPEAT",
    "MAX_BENCH_SECONDS",
    "MAX_BENCH_BUSY",
    "MAX_TERRAIN_CELLS",
    "MAX_SWEEP_RUNS",
    "MAX_GAIT_NODES",
    "MAX_WALK_NODES",
    "RUN_BYTES_PER_TICK_AND_JOINT",
    "MIN_RUN_TICKS",
    "MIN_SWING_TICKS",
    "MAX_ROBOT_JOINT_STEPS",
    "MAX_COMPILED_LEGS",
    "LEG_MODEL_BYTES",
    "robot_run_bytes",
    "check_robot_run",
    "RK4_ACCURACY",
    "RK4_STABILITY",
    "check_run_ticks",
    "available_memory",
    "run_bytes",
    "format_bytes",
    "check_run_size",
    "check_replay_frames",
    "check_terrain_grid",
    "MAX_TERRAIN_HEIGHT",
    "read_text_file",
]

#: RK4 sub-steps per control tick (a 1 ms tick at the limit is a 1 us RK4 step).
MAX_SUBSTEPS = 1000
#: Control ticks x sub-steps of one run (about an hour of CPU at 3 us per step).
MAX_PLANT_STEPS = 10**9
#: Frames of one replay (an HTML replay or a live view): 55 min at 30 fps.
MAX_REPLAY_FRAMES = 100_000
#: Characters of one arithmetic number string in a scenario (``"4*pi/5"``).
MAX_NUMBER_TEXT = 100
#: Largest |exponent| of ``**`` in such a string.
MAX_EXPONENT = 64
#: Size of a scenario file [bytes].
MAX_SCENARIO_BYTES = 1_000_000
#: Repetitions of ``uwrctl bench``.
MAX_BENCH_REPEAT = 1000
#: Seconds of 1 kHz ticks per case of ``uwrctl bench --only realtime`` (``--seconds``).
MAX_BENCH_SECONDS = 600.0
#: Spinning processes ``uwrctl bench --busy`` starts beside the real-time loop.
MAX_BENCH_BUSY = 64
#: Grid nodes of one terrain heightfield (a rough seabed's FFT grid included): 32 MB of
#: heights, e.g. 20 x 20 m at 1 cm.
MAX_TERRAIN_CELLS = 4_000_000
#: Largest |height| [m] of a terrain: a level, a staircase's top, a rough field's RMS and
#: any node of its grid (10 km, deeper than the deepest sea). Beyond, the heights lose the
#: millimetres a contact needs and 1e308 overflows to inf.
MAX_TERRAIN_HEIGHT = 1.0e4
#: Runs of one sweep (samples x grid cells x controllers): about 12 CPU-days at 1 s a run;
#: the plan, the task list and the table stay below a GB.
MAX_SWEEP_RUNS = 10**6
#: Nodes of a gait's foot path (its IK is solved at every node before the run).
MAX_GAIT_NODES = 10_000
#: Grid nodes x legs of a robot's walking plan (one IK solve and one static balance each,
#: before the run: 0.25-0.5 ms each, so up to 5 minutes of precompute): 30 s at 5 ms on six
#: legs is 3.9e4.
MAX_WALK_NODES = 600_000
#: Bytes a run holds per control tick and joint: 8 logged signals, the fault tables and
#: the result's copies, 8 bytes each (plus one time stamp per tick).
RUN_BYTES_PER_TICK_AND_JOINT = 8 * 18

#: Control ticks a run must hold at least: over fewer, no envelope, margin, distance or
#: divergence can be judged (a dt = 2 s tick on a 1.5 s walk carried the body 5,546 km
#: and was judged "end", every margin 1.000).
MIN_RUN_TICKS = 10
#: Control ticks a walk's swing must hold at least (a step frequency the loop can follow):
#: the crab's 0.4 s swing at 1 ms is 400.
MIN_SWING_TICKS = 10
#: RK4's stability limit on the negative real axis: a mode of angular frequency omega
#: [rad/s] is integrated stably while omega h <= 2.785 (h the RK4 step).
RK4_STABILITY = 2.785
#: |s| h at which RK4 still follows a decaying mode e^(s h) closely: its amplification
#: 1 + z + z^2/2 + z^3/6 + z^4/24 at z = -1 is 0.375 against e^-1 = 0.368 (2 %); at
#: z = -2 it is 0.333 against 0.135. A walk's plant is integrated in steps this fine on
#: its fastest contact mode (scenario.robot_walk.plant_substeps).
RK4_ACCURACY = 1.0


def check_run_ticks(duration: float, dt: float, error: type[UwrctlError] = ParameterError,
                    where: str = "") -> float:
    """Refuse a run of fewer than :data:`MIN_RUN_TICKS` ticks (dt >= duration included).

    Returns the tick count ``duration / dt`` (a float: it may be huge).

    Raises:
        error: The message names duration and dt and what would hold enough ticks.
    """
    ticks = duration / dt
    if not ticks >= MIN_RUN_TICKS * (1.0 - 1e-9):
        why = ("dt is not shorter than the duration" if dt >= duration else
               f"the run holds {ticks:.3g} ticks")
        raise error(
            f"{where}duration = {duration:.4g} s at dt = {dt:.4g} s: {why}; a run needs at "
            f"least {MIN_RUN_TICKS} ticks to be judged (duration >= {MIN_RUN_TICKS * dt:.4g} "
            f"s, or dt <= {duration / MIN_RUN_TICKS:.4g} s)")
    return ticks

#: Integration steps x joints of one robot run (ticks x substeps x joints): the compiled
#: crab loop costs about 5-6 us per joint and tick (18 joints, 7-20x real time at 1 ms;
#: the Python loop on 50 legs 9.6 us), so 10^9 is about 1.5-2.5 hours of CPU.
MAX_ROBOT_JOINT_STEPS = 10**9
#: Legs of a robot the compiled engine runs: it specialises its loop on the leg count and
#: compiles it on first use for longer as legs grow (measured cold: 16 s at 10 legs, 22 s
#: at 16, 55 s at 24, 150 s at 50); beyond, engine="auto" runs the Python loop (1.4 ms a
#: tick on 50 legs) and "compiled" is refused before anything is compiled.
MAX_COMPILED_LEGS = 12
#: Memory of one leg of a walk (its fixed-base model, controller, IK, plan rows and
#: clearance shapes), measured on crab legs: 6 to 50 legs took 11.7 to 14.4 MB each.
LEG_MODEL_BYTES = 15_000_000


def robot_run_bytes(rows: int | float, nq: int, nv: int, joints: int, legs: int) -> float:
    """Memory [bytes] of a robot run's log of ``rows`` rows and of its result's copies.

    Per row: time, q, v, six joint signals (commands, torques, references, envelope, the
    error), per foot its force, position and stance, the body plan and the command; twice
    (the log and the result cut from it).
    """
    per_row = 1 + nq + nv + 6 * joints + 7 * legs + 10
    return 2.0 * 8.0 * float(rows) * per_row


def check_robot_run(ticks: float, substeps: int, legs: int, joints: int, nq: int, nv: int,
                    log_every: int, error: type[UwrctlError] = ParameterError,
                    where: str = "") -> dict[str, float]:
    """Refuse a robot run whose work or memory is beyond the limits, before any work.

    The estimate (returned): integration steps x joints (:data:`MAX_ROBOT_JOINT_STEPS`),
    the log's memory and the legs' models (:data:`LEG_MODEL_BYTES` each) against the
    available memory. ``ticks`` may be a float (inf included: refused).

    Raises:
        error: The message gives the amount asked for and the limit.
    """
    work = float(ticks) * substeps * joints
    if not work <= MAX_ROBOT_JOINT_STEPS:
        raise error(
            f"{where}a run of {ticks:.4g} ticks x {substeps} substeps on {joints} joints "
            f"({legs} legs) is {work:.3g} joint steps, more than the limit "
            f"{MAX_ROBOT_JOINT_STEPS:.0e}; shorten the duration, lengthen dt or walk a "
            f"robot with fewer joints")
    rows = math.floor(ticks / log_every) + 2
    # the log, and the torque command at every tick (the actuator metrics' control rate)
    log = robot_run_bytes(rows, nq, nv, joints, legs) + 8.0 * float(ticks) * joints
    models = float(legs) * LEG_MODEL_BYTES
    have = available_memory()
    if log + models > have:
        raise error(
            f"{where}a run of {ticks:.4g} ticks on {legs} legs ({joints} joints) needs "
            f"{format_bytes(log + models)} of memory ({format_bytes(log)} of log, "
            f"{format_bytes(models)} for the legs' models), more than the "
            f"{format_bytes(have)} available; shorten the duration, log less often or walk "
            f"a robot with fewer legs")
    return {"ticks": float(ticks), "joint_steps": work, "log_bytes": log,
            "model_bytes": models}


def available_memory() -> int:
    """Memory the system can give a new allocation without swapping [bytes].

    ``MemAvailable`` of ``/proc/meminfo`` (Linux), else the free physical pages.
    """
    try:
        with open("/proc/meminfo", encoding="ascii") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, AttributeError):
        return 2**34  # unknown: assume 16 GiB


def run_bytes(steps: int, p: int) -> int:
    """Memory [bytes] a run of ``steps`` ticks on ``p`` joints needs for its record."""
    return int(steps) * (RUN_BYTES_PER_TICK_AND_JOINT * int(p) + 16)


def format_bytes(n: float) -> str:
    """A byte count for messages: ``304 PB``, ``1.2 GB``."""
    if n != n or n == float("inf"):
        return "an unbounded amount"
    for unit, scale in (("PB", 1e15), ("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n / 1e3:.3g} kB"


def check_run_size(steps: int, p: int, substeps: int) -> None:
    """Refuse a run whose record cannot fit in memory or whose work is unbounded.

    Raises:
        ParameterError: It would need more memory than is available, or more than
            :data:`MAX_PLANT_STEPS` integration steps; the message says how much.
    """
    need = run_bytes(steps, p)
    have = available_memory()
    if need > have:
        raise ParameterError(
            f"a run of {steps:.4g} ticks on {p} joints needs {format_bytes(need)} of memory "
            f"for its record, more than the {format_bytes(have)} available; shorten the "
            f"duration or lengthen dt")
    if steps * substeps > MAX_PLANT_STEPS:
        raise ParameterError(
            f"a run of {steps:.4g} ticks x {substeps} substeps is {steps * substeps:.3g} "
            f"integration steps, more than the limit {MAX_PLANT_STEPS:.0e}; shorten the "
            f"duration, lengthen dt or use fewer substeps")


def check_replay_frames(duration: float, fps: float) -> None:
    """Refuse a replay of more than :data:`MAX_REPLAY_FRAMES` frames.

    Raises:
        ParameterError: duration x fps is over the limit (or fps is not a positive number).
    """
    if not (isinstance(fps, numbers.Real) and fps > 0 and fps == fps and fps != float("inf")):
        raise ParameterError(f"fps must be a positive number, got {fps!r}")
    frames = duration * fps + 1
    if frames > MAX_REPLAY_FRAMES:
        raise ParameterError(
            f"a replay of {duration:.4g} s at {fps:.4g} fps has {frames:.3g} frames, more than "
            f"the limit {MAX_REPLAY_FRAMES}; lower --fps")


def check_terrain_grid(extent: tuple[float, float], resolution: float, pad: float = 0.0
                       ) -> tuple[int, int]:
    """Grid nodes (nx, ny) covering ``extent`` [m] at ``resolution`` [m], refused over the limit.

    Called before anything is allocated; ``pad`` [m] on every side counts too (the rough
    seabed's FFT grid).

    Raises:
        ParameterError: The padded grid has more than :data:`MAX_TERRAIN_CELLS` nodes; the
            message gives the extent, the resolution and the count.
    """
    nx = math.ceil(extent[0] / resolution) + 1
    ny = math.ceil(extent[1] / resolution) + 1
    px = nx + 2 * math.ceil(pad / resolution)
    py = ny + 2 * math.ceil(pad / resolution)
    if px * py > MAX_TERRAIN_CELLS:
        raise ParameterError(
            f"terrain of {extent[0]:.4g} x {extent[1]:.4g} m at resolution {resolution:.4g} m "
            f"needs {px} x {py} = {px * py:.3g} cells, more than the limit "
            f"{MAX_TERRAIN_CELLS:.3g}; coarsen the resolution or shrink the extent")
    return nx, ny


def read_text_file(path: str | os.PathLike, what: str,
                   error: type[UwrctlError] = ParameterError) -> str:
    """The text of a small input file (a scenario, a sweep spec, a ranges file): bounded, UTF-8.

    The one reader of the package's input files. The size is checked before anything is
    read: a file that is not a regular file (a device such as ``/dev/zero``, a FIFO, a
    folder; also through a symlink) is refused without reading it, and at most
    :data:`MAX_SCENARIO_BYTES` + 1 bytes are ever read (a file that grows while it is
    read is refused too).

    Args:
        path: The file.
        what: What it is, for the message ("sweep spec").
        error: The exception class raised.

    Raises:
        error: The file is missing, unreadable or not a regular file, larger than
            :data:`MAX_SCENARIO_BYTES`, or not UTF-8 (the message gives the byte and its
            offset).
    """
    path = Path(path)
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):  # before open: a FIFO's open blocks
            raise error(f"{what} {path} is not a regular file (a device, FIFO or folder); "
                        f"give a TOML file")
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as handle:
            info = os.fstat(handle.fileno())
            if not stat.S_ISREG(info.st_mode):  # replaced between the stat and the open
                raise error(f"{what} {path} is not a regular file (a device, FIFO or "
                            f"folder); give a TOML file")
            if info.st_size > MAX_SCENARIO_BYTES:
                raise error(f"{what} {path} is {info.st_size} bytes, more than the limit "
                            f"{MAX_SCENARIO_BYTES}")
            data = handle.read(MAX_SCENARIO_BYTES + 1)
        if len(data) > MAX_SCENARIO_BYTES:
            raise error(f"{what} {path} is more than {MAX_SCENARIO_BYTES} bytes, the limit")
    except FileNotFoundError:
        raise error(f"{what} not found: {path}") from None
    except OSError as exc:
        raise error(f"cannot read {what} {path}: {exc.strerror}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{what} {path} is not UTF-8 text (byte {exc.start}: "
                    f"{data[exc.start:exc.start + 1]!r}); TOML files are UTF-8") from None
