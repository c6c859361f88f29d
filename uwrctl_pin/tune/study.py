"""Tuning a controller's gains on a scenario with Optuna, in a persistent study.

:func:`tune` runs an Optuna study whose trials each run the scenario with sampled gains
(the search space of :mod:`~uwrctl_pin.tune.space`, scored by
:mod:`~uwrctl_pin.tune.objective`) and writes the best gain set to
``DIR/gains.toml`` with a summary and figures (:mod:`~uwrctl_pin.tune.report`).

* **Storage.** ``sqlite:///DIR/study.db`` by default, or any Optuna storage: an RDB URL
  (``postgresql://...``, ``mysql://...``) or ``journal:FILE`` (Optuna's journal file). A
  study is found again by its name: the same command resumes it, keeps its trials and adds
  trials until ``trials`` of them have finished (complete or pruned). A trial whose process
  died (on this host; it carries its host and pid) is marked failed on resume, and its
  parameters are queued again, as are those of a trial stopped by Ctrl-C: no trial is lost.
  A study made with another controller, search space, objective, robust set or scenario
  is refused (name another with ``study``).
* **Workers.** ``workers`` processes (spawned) run against the same storage. The trials
  still to run are split between them beforehand, so the total is exactly ``trials`` with no
  duplicates; each also stops once ``trials`` trials are finished or running in the study
  (Optuna's ``MaxTrialsCallback``), which bounds the total when several commands on
  several machines share a study.
* **Sampling.** The default gains are queued as trial 0 (when inside the ranges). Single
  objective: TPE with the constraints (bound kept, torque inside the effort limits) and a
  percentile pruner on the running cost (a trial worse than 3/4 of the earlier
  ones at the same tick stops; the first quarter of a run is never pruned); a trial that
  loses tracking is pruned at once. ``pareto``: NSGA-II on (E1, chattering) with the same
  constraints (Optuna cannot prune multi-objective trials on intermediate values, so only
  tracking loss stops them early). Samplers are seeded from (seed, worker, trials already in
  the study), so a resumed run does not redraw the trials it has.
* **Robust.** ``robust = K``: every trial runs on K perturbed plants (link masses and
  inertias off by up to 20 %, :mod:`~uwrctl_pin.scenario.sections.mismatch`), the same K in every
  trial; the cost is their mean, the constraints their worst.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import logging
import math
import multiprocessing
import os
import socket
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import optuna
from optuna.trial import FrozenTrial, TrialState

from ..control import CONTROLLERS, controller_class
from ..exceptions import ParameterError, SimulationError, UwrctlError
from ..scenario.sections.mismatch import seeded_errors
from ..scenario.spec import Scenario, leg_from_spec, load_scenario, run_scenario
from .gains import TunedGains, write_gains
from .objective import Evaluation, Reference, constrain, constraints_of, evaluate, score_run
from .result import TuningResult
from .space import B2, GainRange, TuningSpace, tuning_space

__all__ = ["DEFAULT_STUDY", "TuningResult", "finished_trials", "open_storage", "tune",
           "tuning_directions"]

#: Default study name.
DEFAULT_STUDY = "tune"
#: Seed of the perturbed plants of ``robust`` (the held-out checks use others).
ROBUST_SEED = 20260
#: Relative spread of the perturbed plants' link masses and inertias.
ROBUST_SPREAD = 0.2
#: States that count towards the requested number of trials.
_FINISHED = (TrialState.COMPLETE, TrialState.PRUNED)
#: Intermediate values reported per run (each is a storage write).
_REPORTS_PER_RUN = 10


def open_storage(url: str) -> optuna.storages.BaseStorage:
    """An Optuna storage from a URL: an RDB URL (``sqlite:///f.db``, ...) or ``journal:FILE``.

    Raises:
        ParameterError: Not a storage URL, an unknown database dialect, or a storage that
            cannot be opened (the message says why, in one line).
    """
    if not isinstance(url, str) or not url.strip():
        raise ParameterError(f"invalid storage URL {url!r}: give an RDB URL (e.g. "
                             f"sqlite:///DIR/study.db) or journal:FILE")
    if url.startswith("journal:"):
        path = Path(url[len("journal:"):])
        if not str(path) or str(path) == ".":
            raise ParameterError(f"invalid storage URL {url!r}: journal:FILE needs a file")
        if not path.parent.is_dir():
            raise ParameterError(f"storage {url}: folder {path.parent} does not exist")
        from optuna.storages.journal import JournalFileBackend, JournalStorage

        _check_journal(url, path)
        try:
            return JournalStorage(JournalFileBackend(str(path)))
        except OSError as exc:
            raise ParameterError(f"cannot open storage {url}: {exc}") from None
        except (ValueError, KeyError, TypeError, AttributeError) as exc:
            # Optuna replays the journal when it opens it: a file that is not one fails there
            # (JSONDecodeError, a record without its keys)
            raise ParameterError(f"storage {url}: {path} is not an Optuna journal "
                                 f"({type(exc).__name__}: {' '.join(str(exc).split())[:120]})"
                                 ) from None
    if "://" not in url:
        raise ParameterError(f"invalid storage URL {url!r}: give an RDB URL (e.g. "
                             f"sqlite:///DIR/study.db, postgresql://user@host/db) or journal:FILE")
    engine: dict[str, Any] = {}
    if url.startswith("sqlite"):
        # Several workers write to one file: wait for the lock instead of failing at once.
        engine = {"connect_args": {"timeout": 120}}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return optuna.storages.RDBStorage(url, engine_kwargs=engine)
    except Exception as exc:  # sqlalchemy raises many kinds: name the URL, keep one line
        message = " ".join(str(exc).split("\n")[0].split()) or type(exc).__name__
        raise ParameterError(f"cannot open storage {url}: {message}") from None


def _check_journal(url: str, path: Path) -> None:
    """Refuse a file that is not an Optuna journal: one JSON record with an op_code a line.

    Optuna holds back the error of a bad last line (another process may be writing it) and
    raises it only once a record follows it, i.e. in the middle of the study.
    """
    if not path.is_file():
        return
    try:
        with path.open("rb") as handle:
            for number, line in enumerate(handle, start=1):
                if not line.endswith(b"\n"):
                    break  # a record being written by another process
                try:
                    record = json.loads(line)
                except ValueError as exc:  # JSONDecodeError, UnicodeDecodeError
                    raise ParameterError(
                        f"storage {url}: {path} is not an Optuna journal (line {number}: "
                        f"{type(exc).__name__}: {' '.join(str(exc).split())[:80]})") from None
                if not isinstance(record, dict) or "op_code" not in record:
                    raise ParameterError(f"storage {url}: {path} is not an Optuna journal "
                                         f"(line {number}: a record without op_code)")
    except OSError as exc:
        raise ParameterError(f"cannot open storage {url}: {exc.strerror}") from None


def tuning_directions(pareto: bool) -> list[optuna.study.StudyDirection]:
    """Optuna directions: the cost, or (E1, chattering) for a Pareto study."""
    return [optuna.study.StudyDirection.MINIMIZE] * (2 if pareto else 1)


def finished_trials(study: optuna.Study) -> list[FrozenTrial]:
    """The trials that count towards the requested number (complete or pruned)."""
    return study.get_trials(deepcopy=False, states=_FINISHED)


@dataclass(frozen=True)
class _Job:
    """What one worker needs to run its share of trials (picklable)."""

    storage: str
    study: str
    scenario: Scenario
    controller: str
    space: TuningSpace
    base: dict[str, float]
    reference: Reference
    plants: list[dict]
    pareto: bool
    quota: int
    total: int
    seed: int
    echo: bool
    mass_check: np.ndarray | None = None


def _suggest(trial: optuna.Trial, r: GainRange) -> float:
    return trial.suggest_float(r.name, r.low, r.high, log=r.log)


def _owner() -> dict[str, Any]:
    return {"host": socket.gethostname(), "pid": os.getpid()}


def _alive(pid: Any) -> bool:
    if not isinstance(pid, int) or pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _sampler(pareto: bool, seed: int, total: int) -> optuna.samplers.BaseSampler:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        if pareto:
            return optuna.samplers.NSGAIISampler(
                seed=seed, population_size=max(4, min(20, total // 4)))
        return optuna.samplers.TPESampler(seed=seed, n_startup_trials=max(3, min(10, total // 3)))


def _pruner(pareto: bool, steps: int, total: int) -> optuna.pruners.BasePruner:
    if pareto:
        return optuna.pruners.NopPruner()
    # Stop only the clearly hopeless: worse than three quarters of the earlier trials.
    return optuna.pruners.PercentilePruner(75.0, n_startup_trials=max(3, min(5, total // 4)),
                                           n_warmup_steps=max(1, steps // 4))


def _metrics_attr(evaluation: Evaluation) -> dict[str, Any]:
    return {key: (bool(v) if isinstance(v, bool) else float(v))
            for key, v in evaluation.metrics.items()}


def _describe_trial(study: optuna.Study, trial: FrozenTrial) -> str:
    attrs = trial.user_attrs
    if trial.state == TrialState.COMPLETE:
        m = attrs.get("metrics", {})
        line = (f"trial {trial.number} complete: cost {attrs.get('cost', math.nan):.5g}, "
                f"E1 {m.get('E1', math.nan):.4g}, chattering {m.get('chattering', math.nan):.4g}, "
                f"max |tau| {m.get('max_abs_tau', math.nan):.4g}")
        if not attrs.get("feasible", False):
            bound, torque = constraints_of(trial)
            line += (f" (infeasible: bound excess {bound:.3g}, torque excess {torque:.3g})")
        return line
    if trial.state == TrialState.PRUNED:
        return f"trial {trial.number} pruned: {attrs.get('reason', 'pruned')}"
    return f"trial {trial.number} {trial.state.name.lower()}"


def _objective(job: _Job, scenario: Scenario
               ) -> Callable[[optuna.Trial], float | tuple[float, float]]:
    dt, steps = scenario.settings.dt, scenario.settings.steps
    stride = max(1, steps // _REPORTS_PER_RUN)
    owner = _owner()

    def objective(trial: optuna.Trial) -> float | tuple[float, float]:
        try:
            return run_trial(trial)
        except KeyboardInterrupt:
            # Wherever Ctrl-C lands in the trial (sampling, the run, the attributes), Optuna
            # marks it failed; this reason makes a resumed study run its parameters again.
            trial.set_user_attr("reason", "interrupted")
            raise

    def run_trial(trial: optuna.Trial) -> float | tuple[float, float]:
        trial.set_user_attr("owner", owner)
        values = {name: _suggest(trial, r) for name, r in job.space.ranges.items()}
        try:
            tuned = TunedGains.from_values(job.controller, values, base=job.base)
        except ParameterError as exc:
            constrain(trial, 1.0, 1.0)
            trial.set_user_attr("reason", f"gains rejected: {exc}")
            raise optuna.TrialPruned(f"gains rejected: {exc}") from None
        next_report = [stride]

        def watch(index: int, cost: float, ticks: int, run_steps: int) -> None:
            if job.pareto or ticks < next_report[0]:
                return
            next_report[0] = ticks + stride
            step = index * run_steps + ticks
            trial.report(cost, step)
            if trial.should_prune():
                where = f" on plant {index}" if job.plants else ""
                reason = (f"running cost {cost:.4g} at t = {ticks * dt:.3g} s{where} is worse "
                          f"than 3/4 of the earlier trials")
                constrain(trial, 0.0, 0.0)
                trial.set_user_attr("reason", reason)
                raise optuna.TrialPruned(reason)

        evaluation = evaluate(scenario, tuned, job.reference, job.space.weights,
                              plants=job.plants, watch=watch)
        trial.set_user_attr("cost", evaluation.cost)
        trial.set_user_attr("metrics", _metrics_attr(evaluation))
        constrain(trial, *evaluation.constraints)
        trial.set_user_attr("feasible", evaluation.feasible)
        if job.plants:
            trial.set_user_attr("plants", [
                {"cost": s.cost, "E1": s.metrics["E1"], "chattering": s.metrics["chattering"],
                 "max_abs_tau": s.metrics["max_abs_tau"], "completed": s.metrics["completed"]}
                for s in evaluation.scores])
        if evaluation.lost:
            reason = f"tracking lost: {evaluation.lost}"
            trial.set_user_attr("reason", reason)
            raise optuna.TrialPruned(reason)
        if job.pareto:
            return evaluation.metrics["E1"], evaluation.metrics["chattering"]
        return evaluation.cost

    return objective


class _NotInterrupted(logging.Filter):
    """Drop Optuna's report of a trial stopped by Ctrl-C (a 48-line trace and a line).

    The CLI says "interrupted" in one line, and the trial is queued again on resume. Optuna
    reports a failed trial in two records, the trace then "Trial N failed with value None.":
    the second is dropped only after the first was.
    """

    def __init__(self) -> None:
        super().__init__()
        self.dropped: str | None = None

    def filter(self, record: logging.LogRecord) -> bool:  # noqa: D102 - logging API
        message = record.getMessage()
        if record.exc_info and isinstance(record.exc_info[1], KeyboardInterrupt):
            self.dropped = message.split(" failed ")[0]  # "Trial 3"
            return False
        if self.dropped is not None and message.startswith(f"{self.dropped} failed with"):
            self.dropped = None
            return False
        return True


@contextlib.contextmanager
def _quiet_optuna() -> Iterator[None]:
    level = optuna.logging.get_verbosity()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    # The logger that reports failed trials (optuna/study/_optimize.py).
    reporter = logging.getLogger("optuna.study._optimize")
    quiet = _NotInterrupted()
    reporter.addFilter(quiet)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            yield
    finally:
        reporter.removeFilter(quiet)
        optuna.logging.set_verbosity(level)


def _run_job(job: _Job, scenario: Scenario | None = None) -> None:
    """Run one worker's share of trials (in this process)."""
    if scenario is None:
        scenario = job.scenario
        leg = scenario.build_leg()
        if job.mass_check is not None and not np.array_equal(
                leg.mass_matrix(scenario.q0), job.mass_check):
            raise SimulationError(f"worker {os.getpid()}: the leg rebuilt from "
                                  f"{scenario.leg} differs from the tuner's")
    with _quiet_optuna():
        study = optuna.load_study(
            study_name=job.study, storage=open_storage(job.storage),
            sampler=_sampler(job.pareto, job.seed, job.total),
            pruner=_pruner(job.pareto, scenario.settings.steps, job.total))
        callbacks: list = [optuna.study.MaxTrialsCallback(
            job.total, states=(*_FINISHED, TrialState.RUNNING))]
        if job.echo:
            callbacks.append(lambda s, t: print(_describe_trial(s, t), flush=True))
        study.optimize(_objective(job, scenario), n_trials=job.quota, callbacks=callbacks)


def _worker(job: _Job) -> None:
    """Entry point of a spawned worker process."""
    _run_job(job)


def _study_attrs(scenario: Scenario, space: TuningSpace, pareto: bool, robust: int,
                 reference: Reference) -> dict[str, Any]:
    return {"scenario": scenario.name, "controller": space.controller,
            "space": space.to_dict(), "pareto": pareto, "robust": robust,
            "robust_seed": ROBUST_SEED if robust else None, "reference": reference.to_dict()}


def _check_same_study(study: optuna.Study, attrs: dict[str, Any], storage: str) -> None:
    stored = study.user_attrs.get("uwrctl")
    if stored is None:
        if study.trials:
            raise ParameterError(f"study '{study.study_name}' in {storage} was not made by "
                                 f"uwrctl tune; name another with --study")
        return
    for key, value in attrs.items():
        if _jsonish(stored.get(key)) != _jsonish(value):
            if key == "reference":
                what = (f"scenario run (the default gains scored E1 = "
                        f"{stored[key].get('E1', math.nan):.6g} over "
                        f"{stored[key].get('duration', math.nan):g} s then, "
                        f"E1 = {value['E1']:.6g} over {value['duration']:g} s now)")
            else:
                what = f"{key} ({stored.get(key)!r}, now {value!r})"
            raise ParameterError(
                f"study '{study.study_name}' in {storage} was made with another {what}; "
                f"resume it with the same options or name a new study with --study")


def _jsonish(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonish(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonish(v) for v in value]
    return value


def _fail_stale_trials(study: optuna.Study, storage: optuna.storages.BaseStorage) -> list[int]:
    """Fail the trials whose process is gone; queue their parameters (and interrupted ones')."""
    host = socket.gethostname()
    study_id = storage.get_study_id_from_name(study.study_name)
    trials = study.get_trials(deepcopy=False)
    retried = {t.user_attrs.get("retry_of") for t in trials}
    again = [t for t in trials if t.state == TrialState.FAIL
             and t.user_attrs.get("reason") == "interrupted" and t.number not in retried]
    for trial in trials:
        if trial.state != TrialState.RUNNING:
            continue
        owner = trial.user_attrs.get("owner")
        # A trial is owned within microseconds of its creation: without an owner, its
        # process died right after asking for it.
        if owner is not None and (owner.get("host") != host or _alive(owner.get("pid"))):
            continue
        trial_id = storage.get_trial_id_from_study_id_trial_number(study_id, trial.number)
        try:
            storage.set_trial_user_attr(trial_id, "reason", "its process ended before it "
                                        "finished; its parameters were queued again")
            storage.set_trial_state_values(trial_id, TrialState.FAIL)
        except (RuntimeError, optuna.exceptions.UpdateFinishedTrialError):
            continue  # it finished meanwhile
        again.append(trial)
    for trial in again:
        if trial.params:
            study.enqueue_trial(trial.params, user_attrs={"retry_of": trial.number})
    return [trial.number for trial in again]


def _seed(seed: int, worker: int, existing: int) -> int:
    return int(np.random.SeedSequence([seed, worker, existing]).generate_state(1)[0])


def _base_gains(scenario: Scenario, space: TuningSpace) -> dict[str, float]:
    cls = CONTROLLERS[space.controller].Gains
    overrides = {**scenario.gains.get(space.controller, {}), **space.fixed}
    return cls.with_overrides(None, overrides).to_dict()


def _scenario_b2(scenario: Scenario) -> float | None:
    b2 = getattr(scenario.performance, "b2", None)
    if b2 is None:
        return None
    values = np.atleast_1d(np.asarray(b2, dtype=float))
    return float(values[0]) if np.all(values == values[0]) else float(np.mean(values))


def _default_params(scenario: Scenario, space: TuningSpace, base: dict[str, float]
                    ) -> dict[str, float] | None:
    params = {}
    for name, r in space.ranges.items():
        value = _scenario_b2(scenario) if name == B2 else base[name]
        if value is None or not r.contains(value):
            return None
        params[name] = value
    return params


def _portable(scenario: Scenario, leg_spec: dict[str, Any]) -> Scenario:
    """The scenario without its built leg, for a spawned worker to rebuild."""
    if leg_spec.get("source") == "<string>":
        raise ParameterError("workers > 1 rebuild the leg in each process: load it from a "
                             "URDF file, a bundled leg or an example robot (not URDF text)")
    try:
        leg_from_spec(leg_spec, scenario.source)
    except UwrctlError as exc:
        raise ParameterError(f"workers > 1 rebuild the leg in each process, and cannot: {exc}"
                             ) from None
    return dataclasses.replace(scenario, leg=dict(leg_spec))


def _wait_for_queue(job: _Job, process: Any) -> None:
    """Return once the study has no queued (WAITING) trial left, or ``process`` ended."""
    with _quiet_optuna():
        study = optuna.load_study(study_name=job.study, storage=open_storage(job.storage))
        while process.is_alive() and study.get_trials(deepcopy=False,
                                                      states=(TrialState.WAITING,)):
            process.join(0.1)


def _run_workers(jobs: list[_Job]) -> None:
    context = multiprocessing.get_context("spawn")
    processes = [context.Process(target=_worker, args=(job,), daemon=True) for job in jobs]
    try:
        # Optuna gives a queued trial (the defaults, a retried one) to the first process
        # that asks, and on SQLite two processes can both take it and run it twice
        # (optuna#4621): the first worker takes the queue alone, then the others start.
        processes[0].start()
        _wait_for_queue(jobs[0], processes[0])
        for process in processes[1:]:
            process.start()
        for process in processes:
            process.join()
    except BaseException:
        started = [process for process in processes if process.pid is not None]
        for process in started:
            if process.is_alive():
                process.terminate()
        for process in started:
            process.join()
        raise
    failed = [(i, p.exitcode) for i, p in enumerate(processes) if p.exitcode != 0]
    if failed:
        raise SimulationError("tuning worker(s) " + ", ".join(
            f"{i} (exit status {code})" for i, code in failed) + " failed; rerun the same "
            "command to resume the study")


def _check_count(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise ParameterError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _evaluate_fixed(scenario: Scenario, tuned: TunedGains, reference: Reference,
                    space: TuningSpace, plants: list[dict]) -> Evaluation:
    return evaluate(scenario, tuned, reference, space.weights, plants=plants or None,
                    stop_on_loss=False)


def tune(
    scenario: Scenario | str | os.PathLike,
    controller: str | None = None,
    trials: int = 20,
    *,
    out: str | os.PathLike,
    space: TuningSpace | None = None,
    storage: str | None = None,
    study_name: str = DEFAULT_STUDY,
    workers: int = 1,
    pareto: bool = False,
    robust: int = 0,
    seed: int = 0,
    echo: bool = False,
    figures: bool = True,
) -> TuningResult:
    """Tune a controller's gains on a scenario; write ``gains.toml``, a summary and figures.

    Args:
        scenario: The scenario the trials run (its duration sets the cost of a trial): a
            :class:`Scenario`, a bundled scenario's name or a TOML file, as ``run_scenario``.
        controller: Controller short name (default: the space's, else the scenario's).
        trials: Trials the study must hold when done (complete or pruned), >= 1; a study
            holding that many already only rewrites the outputs.
        out: Output folder (``gains.toml``, ``summary.md``, ``history.png``, ``trials.csv``
            and, with ``pareto``, ``pareto.png``, ``pareto.csv``).
        space: Search space and weights (default: derived from the controller's Gains).
        storage: Optuna storage URL (default ``sqlite:///<out>/study.db``).
        study_name: Study name in the storage.
        workers: Worker processes on this machine (>= 1).
        pareto: Minimise (E1, chattering) with NSGA-II instead of the weighted cost.
        robust: Evaluate every trial on this many perturbed plants (0: the scenario's own).
        seed: Seed of the samplers.
        echo: Print one line per finished trial on stdout (``trial N complete: ...``).
        figures: Write the PNG figures.

    Returns:
        The :class:`TuningResult`.

    Raises:
        ParameterError: Bad trials, workers, robust, storage or controller; a study of the
            same name made with other options.
        SimulationError: No trial completed (nothing to write), or a worker failed.
    """
    from .report import write_outputs

    scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    trials = _check_count("trials", trials, 1)
    workers = _check_count("workers", workers, 1)
    robust = _check_count("robust", robust, 0)
    seed = _check_count("seed", seed, 0)
    controller = controller or (space.controller if space else scenario.controller)
    controller_class(controller)
    space = space or tuning_space(controller)
    if space.controller != controller:
        raise ParameterError(f"the search space is for controller '{space.controller}', "
                             f"not '{controller}'")
    out = Path(out)
    if storage is not None:  # a storage that cannot be opened leaves no empty --out behind
        backend = open_storage(storage)
    out.mkdir(parents=True, exist_ok=True)
    url = storage or f"sqlite:///{out.resolve() / 'study.db'}"
    if storage is None:
        backend = open_storage(url)
    leg = scenario.build_leg()
    base = _base_gains(scenario, space)
    defaults = TunedGains.from_values(controller, {}, base=base)
    default_run = run_scenario(defaults.apply(scenario), controller=controller)
    reference = Reference.of(default_run)
    plants = seeded_errors(leg, robust, ROBUST_SEED, ROBUST_SPREAD) if robust else []
    attrs = _study_attrs(scenario, space, pareto, robust, reference)

    with _quiet_optuna():
        study = optuna.create_study(storage=backend, study_name=study_name,
                                    directions=tuning_directions(pareto), load_if_exists=True)
        _check_same_study(study, attrs, url)
        if "uwrctl" not in study.user_attrs:
            study.set_user_attr("uwrctl", attrs)
            params = _default_params(scenario, space, base)
            if params is not None:
                study.enqueue_trial(params, user_attrs={"defaults": True})
        _fail_stale_trials(study, backend)
        existing = len(study.get_trials(deepcopy=False))
        running = len(study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)))
        remaining = trials - len(finished_trials(study)) - running
    if remaining > 0:
        count = min(workers, remaining)
        quotas = [remaining // count + (i < remaining % count) for i in range(count)]
        jobs = [_Job(url, study_name, scenario, controller, space, base, reference, plants,
                     pareto, quota, trials, _seed(seed, i, existing), echo)
                for i, quota in enumerate(quotas)]
        if count == 1:
            _run_job(jobs[0], scenario)
        else:
            portable = _portable(scenario, default_run.info["leg_spec"])
            check = leg.mass_matrix(scenario.q0)
            _run_workers([dataclasses.replace(job, scenario=portable, mass_check=check)
                          for job in jobs])
    with _quiet_optuna():
        study = optuna.load_study(study_name=study_name, storage=backend)
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    if not complete:
        pruned = len(study.get_trials(deepcopy=False, states=(TrialState.PRUNED,)))
        raise SimulationError(f"no trial of study '{study_name}' completed ({pruned} pruned): "
                              f"widen the ranges, lengthen the run or check the scenario with "
                              f"the default gains")
    best_trial, front = _choose(complete, pareto)
    best = TunedGains.from_values(controller, best_trial.params, base=base, provenance={
        "study": study_name, "storage": url, "trial": best_trial.number,
        "cost": best_trial.user_attrs.get("cost"), "scenario": scenario.name,
        "robust_plants": robust or None})
    default_eval = Evaluation([score_run(default_run, reference, space.weights,
                                         leg.effort_limit)])
    tuned_eval = _evaluate_fixed(scenario, best, reference, space, [])
    result = TuningResult(study, best, best_trial, default_eval, tuned_eval, front, base=base)
    if robust:
        result.defaults_nominal, result.tuned_nominal = default_eval, tuned_eval
        result.defaults = _evaluate_fixed(scenario, defaults, reference, space, plants)
        result.tuned = _evaluate_fixed(scenario, best, reference, space, plants)
    result.paths = {"gains": write_gains(best, out / "gains.toml")}
    result.paths.update(write_outputs(result, out, scenario=scenario, space=space,
                                      storage=url, pareto=pareto, robust=robust,
                                      figures=figures))
    return result


def _dominates(a: Sequence[float], b: Sequence[float]) -> bool:
    return all(x <= y for x, y in zip(a, b, strict=True)) and any(
        x < y for x, y in zip(a, b, strict=True))


def _choose(complete: list[FrozenTrial], pareto: bool) -> tuple[FrozenTrial, list[FrozenTrial]]:
    """The best trial (lowest cost among the feasible, else least infeasible) and the front."""
    feasible = [t for t in complete if t.user_attrs.get("feasible")]
    pool = feasible or sorted(complete, key=lambda t: max(constraints_of(t)))[:1]
    front: list[FrozenTrial] = []
    if pareto:
        front = [t for t in pool if not any(_dominates(o.values, t.values) for o in pool)]
        front.sort(key=lambda t: t.values[0])
        pool = front
    best = min(pool, key=lambda t: (t.user_attrs.get("cost", math.inf), t.number))
    return best, front
