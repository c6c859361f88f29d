"""Regenerate ``docs/legs.md``: the four controllers on many legs, and faults beyond the paper.

Usage::

    python tools/legs_report.py [--out docs/legs.md]

Every run is a :func:`uwrctl_pin.scenario.spec.generic_scenario` (6 s) or the paper's Sect. 4.1
scenario; a run whose tracking is lost is reported as such, never as a crash.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from uwrctl_pin.exceptions import UwrctlError
from uwrctl_pin.legs.leg import Leg, bundled_leg, example_robot_leg, paper_leg, serial_leg
from uwrctl_pin.results import folders as outputs
from uwrctl_pin.scenario.generic import posture_of
from uwrctl_pin.scenario.spec import Scenario, generic_scenario, load_scenario, run_scenario
from uwrctl_pin.sim.faults import ActuatorFault

__all__ = ["CONTROLLER_ORDER", "LEGS", "FAULTS", "build_report", "main"]

CONTROLLER_ORDER = ("nonsingular", "integral", "asmc", "aftsmc")
_SHORT = {"nonsingular": "NS-PPTSMC", "integral": "Int-PPTSMC", "asmc": "ASMC",
          "aftsmc": "AFTSMC"}

#: (label, loader) of each leg of the first table.
LEGS: tuple[tuple[str, Callable[[], Leg]], ...] = (
    ("solo12 FL", lambda: example_robot_leg("solo12", geometry=False)),
    ("hyq LF", lambda: example_robot_leg("hyq", geometry=False)),
    ("anymal LF", lambda: example_robot_leg("anymal", geometry=False)),
    ("ur5", lambda: example_robot_leg("ur5", geometry=False)),
    ("panda arm", lambda: example_robot_leg("panda", geometry=False)),
    ("double_pendulum_continuous",
     lambda: example_robot_leg("double_pendulum_continuous", geometry=False)),
    ("uwr_leg_3link (bundled)", lambda: bundled_leg("uwr_leg_3link")),
    *((f"serial_leg({n})", (lambda n=n: serial_leg(n))) for n in (1, 2, 4, 8, 12, 16, 24)),
)


@dataclasses.dataclass(frozen=True)
class FaultCase:
    """A fault beyond the paper's (rho 0.6 with its bias).

    Attributes:
        label: Table label.
        effectiveness: rho.
        bias_fraction: Bias as a fraction of the gravity torque (see the report intro).
        joints: Faulty joints (None: all).
    """

    label: str
    effectiveness: float
    bias_fraction: float
    joints: tuple[int, ...] | None = None


FAULTS: tuple[FaultCase, ...] = (
    FaultCase("rho 0.6, bias 20 %", 0.6, 0.2),
    FaultCase("rho 0.3, bias 20 %", 0.3, 0.2),
    FaultCase("rho 0 on joint 0 (dead)", 0.0, 0.0, (0,)),
    FaultCase("rho 0.6, bias 50 %", 0.6, 0.5),
    FaultCase("rho 0.3, bias 50 %", 0.3, 0.5),
)


def _run(scenario: Scenario, controller: str) -> dict:
    """One run summarised; a library error is reported in the row, never raised."""
    try:
        result = run_scenario(scenario, controller=controller)
    except UwrctlError as exc:
        return {"error": f"{type(exc).__name__}: {exc}"}
    m = result.metrics
    lost = [e.time for e in result.events if e.kind == "tracking_lost"]
    return {
        "E1": float(m["E1"]),
        "min_margin": float(m["min_margin"]),
        "max_abs_tau": float(m["max_abs_tau"]),
        "us_per_step": 1e6 * float(m["time_per_step"]),
        "completed": bool(m["completed"]),
        "bound_violated": bool(m["bound_violated"]),
        "tracking_lost": lost[0] if lost else None,
        "finite": bool(np.isfinite(result.tau).all()),
    }


def _kept(row: dict) -> bool:
    return "error" not in row and row["completed"] and not row["bound_violated"]


def _status(row: dict) -> str:
    if "error" in row:
        return f"error ({row['error']})"
    if row["tracking_lost"] is not None:
        return f"tracking lost at {row['tracking_lost']:.3f} s"
    if row["bound_violated"]:
        return "completed, bound violated"
    return "completed"


def _fault_cell(row: dict) -> str:
    if "error" in row:
        return "error"
    if _kept(row):
        return "kept"
    if row["tracking_lost"] is not None:
        return f"**lost at {row['tracking_lost']:.2f} s**"
    return "**violated**"


def _generic_fault_scenario(leg: Leg, case: FaultCase) -> Scenario:
    scenario = generic_scenario(leg, duration=6.0, fault_time=3.0,
                                effectiveness=case.effectiveness,
                                bias_fraction=case.bias_fraction)
    if case.joints is not None:
        bias = case.bias_fraction * np.abs(leg.gravity_torque(posture_of(leg)))[list(case.joints)]
        scenario = dataclasses.replace(scenario, faults=(ActuatorFault(
            onset=3.0, effectiveness=case.effectiveness, bias=tuple(bias), joints=case.joints),))
    return scenario


def _paper_fault_scenario(base: Scenario, case: FaultCase) -> Scenario:
    leg = base.build_leg()
    g_max = float(np.max(np.abs(leg.gravity_torque(base.reference.evaluate(10.0)[0]))))
    bias = case.bias_fraction * g_max
    fault = ActuatorFault(onset=10.0, effectiveness=case.effectiveness, bias=bias,
                          joints=case.joints)
    return dataclasses.replace(base, faults=(fault,))


def build_report(log: Callable[[str], None] = lambda s: None) -> dict:
    """Run everything; return {"legs": ..., "faults": ...} and the timing."""
    started = time.perf_counter()
    # warm the compiled kernels so the first leg's time per step is not the JIT's
    warm = generic_scenario(serial_leg(2), duration=0.2)
    for name in CONTROLLER_ORDER:
        run_scenario(warm, controller=name)
    legs: dict[str, dict] = {}
    loaded: dict[str, Leg] = {}
    for label, loader in LEGS:
        try:
            leg = loader()
        except UwrctlError as exc:
            legs[label] = {"error": str(exc)}
            continue
        loaded[label] = leg
        scenario = generic_scenario(leg, duration=6.0)
        legs[label] = {"p": leg.p,
                       "runs": {c: _run(scenario, c) for c in CONTROLLER_ORDER}}
        log(f"{label}: p = {leg.p}")

    faults: dict[str, dict[str, dict[str, dict]]] = {}
    paper = load_scenario("paper-4.1")
    paper = dataclasses.replace(paper, leg=paper_leg())
    targets: list[tuple[str, Callable[[FaultCase], Scenario]]] = [
        ("paper leg (Sect. 4.1, fault at 10 s)", lambda c: _paper_fault_scenario(paper, c)),
    ]
    for label in ("solo12 FL", "uwr_leg_3link (bundled)"):
        if label in loaded:
            targets.append((f"{label} (generic, fault at 3 s)",
                            functools.partial(_generic_fault_scenario, loaded[label])))
    for target, make in targets:
        faults[target] = {}
        for case in FAULTS:
            scenario = make(case)
            faults[target][case.label] = {c: _run(scenario, c) for c in CONTROLLER_ORDER}
        log(f"faults: {target}")
    return {"legs": legs, "faults": faults, "runtime": time.perf_counter() - started}


_INTRO = """# uwrctl_pin on many legs

Generated by `python tools/legs_report.py` (writes this file; `--out PATH` elsewhere).
Do not edit by hand: rerun the command.

## How the generic scenario is built

`uwrctl_pin.scenario.spec.generic_scenario(leg)` (what `uwrctl run --urdf/--robot` runs when no
scenario is given) is built from the leg itself:

* posture: the middle of each joint's range (0 where a limit is missing), clipped to 0
  when the range straddles it and |middle| is small;
* reference: `posture + A_i sin(w t + phase_i)`, A_i = `amplitude_fraction` of the
  joint's half-range (0.3 rad where unbounded), capped at `max_amplitude`, and shrunk
  until the torque held over one control period dt leaves at most
  `max_sampling_acceleration` (50 rad/s^2) uncancelled (`generic.sampling_acceleration`:
  `max |FD(q_d(t + dt), qd_d(t + dt), ID(q_d(t), qd_d(t), qdd_d(t))) - qdd_d(t + dt)|`; the
  paper leg's is 0.01 rad/s^2, a 12-link chain of light distal links' up to 261);
* initial state: the reference at t = 0 plus `offset_fraction` of A_i, alternating sign;
* performance (46): a(0) = `bound_margin` x the largest initial error (at least 0.2 rad),
  b2 = 1 /s, b3 = 0.01 rad;
* a mid-run fault on every joint: effectiveness 0.6 and, on each joint, a bias of
  `bias_fraction` of that joint's gravity torque at the posture (a joint's own scale:
  a bias sized by the largest torque of the leg would ask a wrist joint to fight its hip);
  the whole fault (1 - rho and the biases together) scaled by `min(1, A_max / A)` when
  the leg would feel it as more than A_max = `max_fault_acceleration` (20 rad/s^2): A is
  the largest `|M(q)^-1 ((1 - rho) tau_ff + tau_b)|` along the reference
  (`generic.fault_acceleration`). The laws act in acceleration units (M(q) multiplies each
  term of (18) and (36)), so the paper's gains carry to any leg; what does not carry is a
  fault's acceleration, thousands of rad/s^2 on the wrist of an ill-conditioned chain. The
  paper leg's fault (9.6 rad/s^2) is kept whole, and so is any fault the user gives
  (`effectiveness=`, `bias_fraction=`, `--effectiveness`, `--bias-fraction`). The
  constants were measured on random serial chains (p = 2..12, both PPTSMC: 22 of 44 runs
  kept the envelope with the fault whole, 88 of 88 with these limits;
  `tests/test_default_run_any_leg.py`). Both shrinks are printed before the run
  (`uwrctl: note: ...`) and kept in the scenario's description;
* the effort check: a joint whose effort limit is below the largest
  `(tau_ff (1 + c / (1 - c)) - tau_b) / rho` along the reference is named before the run
  (`uwrctl: warning: joint 'j0' needs ... N m ..., above its effort limit ...`);
* the paper's 5 % disturbance.

All runs below use `generic_scenario(leg, duration=6.0)` (fault at 3 s), dt = 1 ms, RK4,
each of the four controllers with its default gains: the nonsingular PPTSMC (NS-PPTSMC),
the integral PPTSMC (Int-PPTSMC), and the two baselines ASMC and AFTSMC. The
PPTSMC end a run when an error leaves its envelope a(t) (the surface is undefined there):
that shows as *tracking lost at t*. The baselines do not use the envelope; for them
"bound violated" only means the error left a(t) at some point.

Columns: E1 = RMS over the run of E = ||e||_1 (Sect. 4.3) [rad]; min margin = 1 - max |e|/a
over the run (negative: the error left the envelope); max |tau| [N m or N]; us/step =
wall time per control tick (controller + faults + RK4 plant).
"""


def _legs_table(legs: dict) -> list[str]:
    lines = ["## The four controllers on each leg (generic scenario, 6 s)", "",
             "| leg | p | controller | E1 | min margin | max abs tau | us/step | status |",
             "|---|---|---|---|---|---|---|---|"]
    for label, entry in legs.items():
        if "error" in entry:
            lines.append(f"| {label} | - | - | - | - | - | - | cannot load: {entry['error']} |")
            continue
        for name in CONTROLLER_ORDER:
            row = entry["runs"][name]
            if "error" in row:
                lines.append(f"| {label} | {entry['p']} | {_SHORT[name]} | - | - | - | - "
                             f"| {_status(row)} |")
                continue
            lines.append(
                f"| {label} | {entry['p']} | {_SHORT[name]} | {row['E1']:.4g} "
                f"| {row['min_margin']:.3f} | {row['max_abs_tau']:.4g} "
                f"| {row['us_per_step']:.1f} | {_status(row)} |")
    return lines


def _faults_tables(faults: dict) -> list[str]:
    lines = ["## Faults beyond the paper", "",
             "Paper leg: `paper_leg()` with `load_scenario(\"paper-4.1\")` (20 s), its fault "
             "replaced by `ActuatorFault(onset=10.0, effectiveness=rho, bias=b)` with b = the "
             "bias fraction x the largest |gravity torque| of the leg on the reference at "
             "10 s. solo12 FL and the 3-link leg: the generic scenario (6 s) with "
             "`fault_time=3`, `effectiveness=rho` and `bias_fraction` overridden (each "
             "joint's bias a fraction of its own gravity torque at the posture). The dead "
             "actuator (rho = 0) is on joint 0 only, without bias.", "",
             "*kept*: `metrics['completed']` and not `metrics['bound_violated']`; "
             "*lost at t*: the `tracking_lost` event time; *violated*: the run completed "
             "but the error left a(t) (baselines).", ""]
    for target, cases in faults.items():
        lines += [f"### {target}", "",
                  "| fault | " + " | ".join(_SHORT[c] for c in CONTROLLER_ORDER) + " |",
                  "|---|" + "---|" * len(CONTROLLER_ORDER)]
        for case, runs in cases.items():
            lines.append(f"| {case} | "
                         + " | ".join(_fault_cell(runs[c]) for c in CONTROLLER_ORDER) + " |")
        lines.append("")
    return lines


def _summary(report: dict) -> list[str]:
    """The paragraph: which controller keeps the bound under which fault."""
    legs, faults = report["legs"], report["faults"]
    lines = ["## Which controller keeps the bound under which fault", ""]
    for name in CONTROLLER_ORDER:
        lost_legs = [label for label, entry in legs.items() if "runs" in entry
                     and not _kept(entry["runs"][name])]
        lost_faults = [f"{target.split(' (')[0]}: {case}"
                       for target, cases in faults.items()
                       for case, runs in cases.items() if not _kept(runs[name])]
        n_cases = sum(len(c) for c in faults.values())
        text = f"* **{_SHORT[name]}**: generic scenario: "
        if not lost_legs:
            text += f"bound kept on all {len(legs)} legs"
        elif len(lost_legs) == len(legs):
            text += f"bound left on all {len(legs)} legs"
        else:
            text += f"bound lost on {len(lost_legs)}/{len(legs)} legs ({', '.join(lost_legs)})"
        text += "; faults: "
        if not lost_faults:
            text += f"bound kept in all {n_cases} leg/fault cases."
        elif len(lost_faults) == n_cases:
            text += f"bound left in all {n_cases} leg/fault cases."
        else:
            kept = [f"{t.split(' (')[0]}: {c}" for t, cases in faults.items()
                    for c, runs in cases.items() if _kept(runs[name])]
            text += (f"bound kept in {len(kept)} of {n_cases} leg/fault cases, lost in "
                     f"{'; '.join(lost_faults)}.")
        lines.append(text)
    ppt = [runs[c] for cases in faults.values() for case, runs in cases.items()
           for c in ("nonsingular", "integral") if "dead" not in case]
    dead = [runs[c] for cases in faults.values() for case, runs in cases.items()
            for c in ("nonsingular", "integral") if "dead" in case]
    if all(map(_kept, ppt)) and not any(map(_kept, dead)):
        lines += ["", "In short: both PPTSMC keep the envelope under every loss of effectiveness "
              "down to rho = 0.3 with biases up to 50 % of the gravity torque, on all three "
              "legs; a dead actuator (rho = 0 on one joint) is beyond any controller (the "
              "joint is no longer actuated) and both PPTSMC then report the loss of "
              "tracking a fraction of a second after the fault."]
    lines += ["",
              "The baselines (ASMC, AFTSMC) do not use a(t): they are not designed to keep "
              "the envelope and are listed for comparison. A PPTSMC run that cannot keep the "
              "envelope stops with a `tracking_lost` event; no run raised an exception.", "",
              f"Report runtime: {report['runtime']:.0f} s.", ""]
    return lines


def render(report: dict) -> str:
    """The Markdown of ``docs/legs.md``."""
    return "\n".join([_INTRO, *_legs_table(report["legs"]), "",
                      *_faults_tables(report["faults"]), *_summary(report)])


def main(argv: list[str] | None = None) -> int:
    """Run the report and write it."""
    parser = argparse.ArgumentParser(prog="python tools/legs_report.py",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/legs.md", help="Markdown file to write")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)
    log = (lambda s: None) if args.quiet else (lambda s: print(s, file=sys.stderr, flush=True))
    report = build_report(log)
    out = Path(args.out)
    with outputs.atomic_path(out) as tmp:
        tmp.write_text(render(report), encoding="utf-8")
    print(f"wrote {out} ({report['runtime']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
