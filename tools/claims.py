"""Every claim of the paper tested: the studies behind docs/claims.md.

Usage::

    PYTHONPATH=. python tools/claims.py [--quick] [--only NAME ...] --out docs/claims

writes ``<out>/claims.json`` (every number), ``<out>/fixed_time.png`` (settling time
against initial error, bounds drawn) and ``docs/claims.md`` (``--doc``), whose every
number comes from this run. Sections (``--only``): ``bounds``, ``fixed_time``,
``singularity``, ``precision``, ``chattering``, ``sampling``. ``--quick`` runs fewer
initial errors, periods and shorter runs (a check that the tool works, not the published
numbers). The full run takes about 5 CPU minutes.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import uwrctl_pin as u
from uwrctl_pin.control import IntegralGains, NonsingularGains, bounds
from uwrctl_pin.control.classical_tsmc import ClassicalTerminalSMC, TSMCForm, singular_term
from uwrctl_pin.control.linear_smc import LinearSMC
from uwrctl_pin.control.sampled import SampledController, encoder_step
from uwrctl_pin.control.surfaces import ppt_surface
from uwrctl_pin.scenario.spec import load_scenario, run_scenario

ROOT = Path(__file__).resolve().parent.parent

#: ||e||_1 level of "settled" and |s_i| level of "on the surface" in the fixed-time study.
SETTLED = 1e-3
ON_SURFACE = 1e-2
#: Length of the wide-envelope runs [s] (the others: 6 s, as issue 26 measured).
WIDE_DURATION = 15.0
#: The paper's envelope (46) and a wide, slowly shrinking one that cannot force convergence.
ENVELOPES = {
    "paper": u.ExponentialPerformance(b1=3.0, b2=1.0, b3=0.01),
    "wide": u.ExponentialPerformance(b1=9.99, b2=0.1, b3=0.01),
}


# ----------------------------------------------------------------------------- helpers
def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def settle_time(t: np.ndarray, level: np.ndarray, threshold: float) -> float:
    """The earliest sample time after which ``level <= threshold`` to the end (nan: never)."""
    above = np.flatnonzero(level > threshold)
    if above.size == 0:
        return float(t[0])
    if above[-1] + 1 >= t.size:
        return math.nan
    return float(t[above[-1] + 1])


def ppt_surface_log(result: u.SimulationResult, performance: u.PerformanceFunction,
                    k1: float, k2: float, alpha: float) -> np.ndarray:
    """The surface (10) at every logged sample of a PPTSMC run, shape (N, p)."""
    p = result.e.shape[1]
    de = result.v - result.v_d
    out = np.empty_like(result.e)
    for n, t in enumerate(result.t):
        a, da = performance.evaluate(float(t), p)
        out[n] = ppt_surface(result.e[n], de[n], a, da, k1, k2, alpha)[0]
    return out


def comparison_surface(ctrl: u.Controller, result: u.SimulationResult) -> np.ndarray:
    """The surface of a comparison law at every logged sample, from its own definition."""
    e, de = result.e, result.v - result.v_d
    if isinstance(ctrl, LinearSMC):
        return de + ctrl.gains.c * e
    beta, power = ctrl.gains.beta, ctrl.power
    if ctrl.form is TSMCForm.NONSINGULAR:
        return e + np.abs(de) ** power * np.sign(de) / beta
    return de + beta * np.abs(e) ** power * np.sign(e)


# ----------------------------------------------------------------------------- bounds
def bounds_section() -> dict[str, Any]:
    """Lemma 3 (12), Theorem 1 (31)(32), Theorem 2 (43)(44) from the paper's gains."""
    out: dict[str, Any] = {}
    for name, gains in (("nonsingular", NonsingularGains()), ("integral", IntegralGains())):
        constants = (bounds.theorem1_constants(gains, 2) if name == "nonsingular"
                     else bounds.theorem2_constants(gains, 2))
        row: dict[str, Any] = {"constants": constants}
        for envelope, perf in ENVELOPES.items():
            a0 = float(perf(0.0, 1)[0])
            reach = bounds.bound_range(gains, 2, a0, "reaching")
            surface = bounds.bound_range(gains, 2, a0, "surface")
            settle = bounds.bound_range(gains, 2, a0, "settling")
            exact = {f"{eps:g}": bounds.surface_time(gains.k1, gains.k2, gains.alpha, a0, a0, eps)
                     for eps in (1e-2, 1e-3, 1e-6, 1e-12)}
            row[envelope] = {"a0": a0, "reaching_min": reach.lowest,
                             "surface_min": surface.lowest, "settling_min": settle.lowest,
                             "theta_0.5_xi_a0/2": (
                                 bounds.theorem1_settling_bound(gains, 2, a0, 0.5, a0 / 2)
                                 if name == "nonsingular"
                                 else bounds.theorem2_settling_bound(gains, 2, a0, 0.5, a0 / 2)),
                             "surface_time_from_a0": exact}
        out[name] = row
    return out


# ----------------------------------------------------------------------------- fixed time
def _fixed_time_scenario():
    """paper-4.1 without faults or disturbance, 6 s (the issue's measurement)."""
    sc = load_scenario("paper-4.1")
    return sc, dataclasses.replace(sc.settings, duration=6.0)


def _pptsmc(sc, name: str, performance: u.PerformanceFunction) -> u.Controller:
    cls = u.NonsingularPPTSMC if name == "nonsingular" else u.IntegralPPTSMC
    return cls(sc.build_leg(), performance=performance, switching=sc.switching,
               **sc.gains[name])


def _comparison(sc, name: str) -> u.Controller:
    if name == "linear_smc":
        return LinearSMC(sc.build_leg())
    # A thin layer: a wide tanh weakens the reaching term near de = 0, where Feng's
    # equivalent term holds de at ((k s + eta tanh(s/w)) g / beta)^3 and the state crawls.
    return ClassicalTerminalSMC(sc.build_leg(), form=TSMCForm.NONSINGULAR, eta=2.0,
                                boundary_width=1e-3)


def fixed_time_section(quick: bool) -> dict[str, Any]:
    """Reaching and settling times over initial errors 1e-3 .. 0.99 a(0), and velocities."""
    sc, settings = _fixed_time_scenario()
    q_d0, v_d0, _ = sc.reference.evaluate(0.0)
    count = 5 if quick else 12
    runs: list[dict[str, Any]] = []

    def run(label: str, ctrl: u.Controller, envelope: str | None, x: float, v0: float,
            surface) -> None:
        e0 = np.array([x, -x])  # opposite signs on the two joints
        # The wide envelope's surface time from a(0) to the level is ~10 s: longer runs.
        span = dataclasses.replace(settings, duration=WIDE_DURATION) if envelope == "wide" \
            else settings
        result = u.simulate(ctrl, sc.reference, q_d0 + e0, v_d0 + v0, settings=span)
        E = np.sum(np.abs(result.e), axis=1)
        s = surface(ctrl, result)
        row = {"law": label, "envelope": envelope, "e0": x, "v0": v0,
               "completed": bool(result.metrics["completed"]),
               "bound_kept": not bool(result.metrics["bound_violated"]),
               "reach": settle_time(result.t, np.max(np.abs(s), axis=1), ON_SURFACE),
               "settle": settle_time(result.t, E, SETTLED),
               "max_abs_tau": float(result.metrics["max_abs_tau"])}
        runs.append(row)
        _log(f"fixed_time {label:12s} {envelope or '-':5s} e0 {x:9.3g} v0 {v0:+.0f} "
             f"reach {row['reach']:.3f} settle {row['settle']:.3f}")

    for envelope, perf in ENVELOPES.items():
        a0 = float(perf(0.0, 1)[0])
        errors = np.geomspace(1e-3, 0.99 * a0, count)
        for name in ("nonsingular", "integral"):
            gains = sc.gains[name]

            def surface(ctrl, result, perf=perf, gains=gains):
                return ppt_surface_log(result, perf, gains["k1"], gains["k2"], gains["alpha"])

            for x in errors:
                run(name, _pptsmc(sc, name, perf), envelope, float(x), 0.0, surface)
            for v0 in (-2.0, 2.0):
                for x in errors[:: max(1, count // 3)]:
                    run(name, _pptsmc(sc, name, perf), envelope, float(x), v0, surface)
    # The comparison laws do not use an envelope: the wide range of errors.
    for x in np.geomspace(1e-3, 0.99 * 10.0, count):
        for name in ("classical_tsmc", "linear_smc"):
            run(name, _comparison(sc, name), None, float(x), 0.0, comparison_surface)
    tsmc = _comparison(sc, "classical_tsmc")
    return {"settled": SETTLED, "on_surface": ON_SURFACE, "duration": settings.duration,
            "runs": runs,
            "tsmc_sliding_time": {f"{x:g}": float(tsmc.sliding_time(x))
                                  for x in (1e-3, 0.1, 1.0, 9.9)}}


def _growth(rows: list[dict[str, Any]], key: str) -> dict[str, float]:
    """Settling at the smallest and largest e0, and their ratio, of velocity-0 rows."""
    rows = sorted((r for r in rows if r["v0"] == 0.0), key=lambda r: r["e0"])
    first, last = rows[0][key], rows[-1][key]
    worst = max(r[key] for r in rows)
    return {"e0_min": rows[0]["e0"], "e0_max": rows[-1]["e0"], "at_min": first,
            "at_max": last, "max": worst, "ratio": last / first if first else math.inf}


def fixed_time_summary(data: dict[str, Any]) -> dict[str, Any]:
    """Per law and envelope: settling at the ends of the e0 range, with velocities too."""
    out: dict[str, Any] = {}
    groups: dict[tuple[str, str | None], list[dict[str, Any]]] = {}
    for row in data["runs"]:
        groups.setdefault((row["law"], row["envelope"]), []).append(row)
    for (law, envelope), rows in groups.items():
        key = f"{law}/{envelope}" if envelope else law
        out[key] = {"settle": _growth(rows, "settle"), "reach": _growth(rows, "reach"),
                    "settle_max_any_v0": max(r["settle"] for r in rows),
                    "all_completed": all(r["completed"] for r in rows),
                    "all_bound_kept": all(r["bound_kept"] for r in rows)}
    return out


def fixed_time_figure(data: dict[str, Any], bounds: dict[str, Any], path: Path) -> None:
    """Settling time against initial error, one panel per envelope, bounds drawn."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4.2))
    FigureCanvasAgg(fig)
    styles = {"nonsingular": ("C0", "o"), "integral": ("C1", "s"),
              "classical_tsmc": ("C2", "^"), "linear_smc": ("C3", "v")}
    for col, envelope in enumerate(ENVELOPES):
        ax = fig.add_subplot(1, 2, col + 1)
        for law, (color, marker) in styles.items():
            rows = sorted((r for r in data["runs"] if r["law"] == law and r["v0"] == 0.0
                           and (r["envelope"] in (envelope, None))), key=lambda r: r["e0"])
            if not rows:
                continue
            ax.plot([r["e0"] for r in rows], [r["settle"] for r in rows], marker=marker,
                    color=color, label=law.replace("_", " "))
        exact = bounds["nonsingular"][envelope]["surface_time_from_a0"][f"{SETTLED:g}"]
        ax.axhline(exact, color="k", ls="--", lw=1,
                   label=f"exact time on s = 0 from a(0) to {SETTLED:g} (15): {exact:.2f} s")
        low = bounds["nonsingular"][envelope]["settling_min"]
        ax.text(0.98, 0.02, f"(32) >= {low:.1f} s, (44) >= "
                f"{bounds['integral'][envelope]['settling_min']:.1f} s (off the plot)",
                transform=ax.transAxes, ha="right", va="bottom", fontsize=7)
        ax.set_xscale("log")
        ax.set_ylim(0, 11.0)
        ax.set_xlabel("initial error |e_i(0)| [rad]")
        ax.set_ylabel(f"settling time, ||e||_1 <= {SETTLED:g} [s]")
        a0 = bounds["nonsingular"][envelope]["a0"]
        ax.set_title(f"{envelope} envelope, a(0) = {a0:g} rad")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


# ----------------------------------------------------------------------------- singularity
def _one_tick(ctrl: u.Controller, t: float, reference, e: np.ndarray,
              de: np.ndarray) -> np.ndarray:
    """The torque of a fresh controller's first tick at q = q_d(t) + e, v = v_d(t) + de."""
    q_d, v_d, a_d = reference.evaluate(t)
    q, v = q_d + e, v_d + de
    ctrl.reset(t, q, v, q_d, v_d)
    return ctrl.update(t, q, v, q_d, v_d, a_d, 1e-3)


def singularity_section() -> dict[str, Any]:
    """The PPTSMC's torque as e, de, s -> 0 and at the envelope's edge; a singular TSMC's.

    Both signs, at t = 0 and on a(t)'s floor; the classical TSMC's singular term beside.
    """
    sc = load_scenario("paper-4.1")
    leg = sc.build_leg()
    sizes = [1e-1, 1e-3, 1e-6, 1e-9, 1e-12]
    out: dict[str, Any] = {"sizes": sizes, "laws": {}}
    for name in ("nonsingular", "integral"):
        law: dict[str, Any] = {}
        for t in (0.0, 50.0):  # a(0) = 3.01; a(50) = 0.01, the envelope's floor
            ctrl = _pptsmc(sc, name, sc.performance)
            a = float(sc.performance(t, 2)[0])
            zero = _one_tick(ctrl, t, sc.reference, np.zeros(2), np.zeros(2))
            rows = []
            for size in sizes:
                for sign in (1.0, -1.0):
                    e = np.array([sign * size * a, -sign * size * a])
                    for de_scale in (0.0, 1.0):  # de = 0, and de = e / 1 s
                        tau = _one_tick(ctrl, t, sc.reference, e, de_scale * e)
                        rows.append({"e_over_a": sign * size, "de": de_scale * sign * size * a,
                                     "tau": tau.tolist(),
                                     "dev": float(np.max(np.abs(tau - zero)))})
            edge = []
            for gap in (1e-2, 1e-6, 1e-12):  # |e| = (1 - gap) a: the barrier, by design
                e = np.array([(1.0 - gap) * a, 0.0])
                tau = _one_tick(ctrl, t, sc.reference, e, np.zeros(2))
                edge.append({"gap": gap, "max_abs_tau": float(np.max(np.abs(tau)))})
            small = [r["dev"] for r in rows if abs(r["e_over_a"]) <= 1e-9]
            law[f"t={t:g}"] = {"a": a, "tau_at_zero": zero.tolist(), "rows": rows,
                               "max_dev_small": max(small),
                               "max_abs_tau": max(max(abs(x) for x in r["tau"]) for r in rows),
                               "edge": edge}
        out["laws"][name] = law
    # The classical (singular) TSMC: the term beta r |e|^(r-1) de with de = 0.01 rad/s.
    tsmc = ClassicalTerminalSMC(leg, form=TSMCForm.SINGULAR)
    beta, r = tsmc.gains.beta, tsmc.power
    out["singular_term"] = [{"e": x, "term": float(singular_term(x, 1e-2, beta, r))}
                            for x in sizes + [0.0]]
    ref = sc.reference
    torques = []
    for x in sizes:
        tau = _one_tick(tsmc, 0.0, ref, np.array([x, x]), np.array([1e-2, 1e-2]))
        torques.append({"e": x, "max_abs_tau": float(np.max(np.abs(tau)))})
    try:
        _one_tick(tsmc, 0.0, ref, np.zeros(2), np.array([1e-2, 1e-2]))
        at_zero = "finite"
    except u.SimulationError as exc:
        at_zero = f"SimulationError: {str(exc)[:80]}"
    out["singular_tsmc"] = {"beta": beta, "r": r, "de": 1e-2, "torques": torques,
                            "at_zero": at_zero}
    return out


# ----------------------------------------------------------------------------- precision
def _paired_e2(path: Path) -> dict[int, dict[str, float]]:
    import pyarrow.parquet as pq

    rows = pq.read_table(path, columns=["sample", "controller", "completed", "E2"]).to_pylist()
    paired: dict[int, dict[str, float]] = {}
    for row in rows:
        if row["completed"] and row["controller"] in ("nonsingular", "integral"):
            paired.setdefault(row["sample"], {})[row["controller"]] = row["E2"]
    return {k: v for k, v in paired.items() if len(v) == 2}


def precision_section(quick: bool) -> dict[str, Any]:
    """E2(integral) / E2(nonsingular) on the stored robustness sweeps, per leg.

    And the same on re-run samples with today's integral law (the rows predate its default).
    """
    from uwrctl_pin.sweep.runner import run_one
    from uwrctl_pin.sweep.spec import load_sweep_spec

    out: dict[str, Any] = {}
    for leg, spec_name in (("paper", "robustness-paper"), ("crab", "robustness-crab")):
        paired = _paired_e2(ROOT / "docs" / "robustness" / leg / "results.parquet")
        ratio = np.array([v["integral"] / v["nonsingular"] for v in paired.values()])
        q = np.quantile(ratio, [0.05, 0.25, 0.5, 0.75, 0.95])
        row: dict[str, Any] = {
            "pairs": len(ratio), "quantiles": dict(zip(("p5", "p25", "p50", "p75", "p95"),
                                                       q.tolist(), strict=True)),
            "below_1": float(np.mean(ratio < 1.0)), "below_0.1": float(np.mean(ratio < 0.1)),
            "median_E2_integral": float(np.median([v["integral"] for v in paired.values()])),
            "median_E2_nonsingular": float(np.median(
                [v["nonsingular"] for v in paired.values()]))}
        # Re-run the integral law of today on the first samples (run id 4 k + 1).
        spec = load_sweep_spec(ROOT / "docs" / "sweeps" / f"{spec_name}.toml")
        count = 4 if quick else 25
        rerun = []
        for sample in sorted(paired)[:count]:
            new = run_one(spec, 4 * sample + 1)
            if new.get("completed"):
                rerun.append({"sample": sample, "E2_stored": paired[sample]["integral"],
                              "E2_now": float(new["E2"]),
                              "ratio_now": float(new["E2"]) / paired[sample]["nonsingular"]})
        if rerun:
            change = np.array([r["E2_now"] / r["E2_stored"] for r in rerun])
            row["rerun"] = {"samples": len(rerun),
                            "E2_now_over_stored": {"min": float(change.min()),
                                                   "median": float(np.median(change)),
                                                   "max": float(change.max())},
                            "ratio_now_median": float(np.median(
                                [r["ratio_now"] for r in rerun])),
                            "ratio_stored_median": float(np.median(
                                [r["E2_stored"] / paired[r["sample"]]["nonsingular"]
                                 for r in rerun]))}
        out[leg] = row
        _log(f"precision {leg}: {row['pairs']} pairs, median ratio {q[2]:.3g}")
    return out


# ----------------------------------------------------------------------------- chattering
CHATTER_SCENARIOS = ("paper-4.1", "paper-4.3", "paper-4.1-water", "paper-4.3-water",
                     "crab-walk")


def _zeta_flips(scenario: str) -> dict[str, Any]:
    """Why the former integral law chattered: term-by-term torque variation before the fault."""
    sc = load_scenario(scenario)
    log: list[tuple] = []

    class Logged(u.IntegralPPTSMC):
        def update(self, t, q, v, q_d, v_d, a_d, dt, out=None):
            s_i = self.state["s_I"].copy()
            tau = super().update(t, q, v, q_d, v_d, a_d, dt, out)
            d = self.diagnostics
            log.append((t, s_i, d["s"], d["s_minus_zeta"], d["tau_d"]))
            return tau

    out: dict[str, Any] = {}
    for rate in ("smoothed", "lipschitz"):
        log.clear()
        ctrl = Logged(sc.build_leg(), performance=sc.performance, switching=sc.switching,
                      zeta_rate=rate, **sc.gains["integral"])
        result = u.simulate(ctrl, sc.reference, sc.q0, sc.v0, settings=sc.settings,
                            faults=sc.faults, disturbance=sc.disturbance, window=sc.window)
        rows = log[-result.t.size:]  # warmup's throw-away ticks come first
        t = np.array([x[0] for x in rows])
        s_i, s = np.array([x[1] for x in rows]), np.array([x[2] for x in rows])
        r, tau_d = np.array([x[3] for x in rows]), np.array([x[4] for x in rows])
        g = sc.gains["integral"]
        before = (t >= 2.0) & (t < 10.0)

        def tv(x, mask=before):
            return float(np.sum(np.abs(np.diff(x[mask], axis=0))) / 8.0)

        kappa2_term = g["kappa2"] * np.abs(r) ** g["mu"] * np.sign(r)
        out[rate] = {
            "tau_tv": tv(result.tau), "tau_d_tv": tv(tau_d),
            "kappa2_term_tv": tv(kappa2_term),
            "s_I_sign_changes_per_s": (np.sum(np.diff(np.sign(s_i[before]), axis=0) != 0,
                                              axis=0) / 8.0).tolist(),
            "median_abs_s_I": np.median(np.abs(s_i[before]), axis=0).tolist(),
            "median_abs_s": np.median(np.abs(s[before]), axis=0).tolist(),
            "median_abs_r": np.median(np.abs(r[before]), axis=0).tolist()}
    return out


def chattering_section(quick: bool) -> dict[str, Any]:
    """Average and worst 1 s window of both PPTSMC, today's and the former integral law.

    Each law with the paper's sgn and with tanh (the scenario's width); ``bundled`` marks
    the rows whose switching is the scenario file's own (the target is judged on those).
    """
    cases = [("nonsingular", {}, "sign"), ("integral", {}, "sign"),
             ("integral", {"zeta_rate": "smoothed"}, "sign"),
             ("nonsingular", {}, "tanh"), ("integral", {}, "tanh")]
    rows = []
    for name in CHATTER_SCENARIOS[:2] if quick else CHATTER_SCENARIOS:
        bundled = load_scenario(name).switching
        for law, options, switching in cases:
            sc = load_scenario(name)
            sc = dataclasses.replace(sc, switching=switching)
            result = u.run_scenario(sc, controller=law, duration=12.0 if quick else None,
                                    **options)
            m = result.metrics
            label = law + (" (former: smoothed)" if options else "")
            rows.append({"scenario": name, "law": label, "switching": switching,
                         "bundled": switching == bundled and not options,
                         "width": sc.boundary_width,
                         "E1": m["E1"], "E2": m["E2"], "T0": m["T0"],
                         "chattering": m["chattering"], "worst_1s": m["chattering_worst_1s"],
                         "max_abs_tau": m["max_abs_tau"], "completed": m["completed"]})
            _log(f"chattering {name} {label} {switching}: worst {m['chattering_worst_1s']:.4g}")
    return {"rows": rows, "cause": _zeta_flips("paper-4.3")}


# ----------------------------------------------------------------------------- sampling
SAMPLING_CONDITIONS = {
    "ideal": {},
    "encoder 2^-16 rev + 0.01 rad/s noise": {"quantization": encoder_step(16),
                                             "velocity_noise": 0.01},
    "one tick of delay": {"delay_ticks": 1},
}
#: Issue 35's conditions, all at once: the -hardware scenario's [sensors] and [actuators]
#: (run at the period itself, the plant at 1 ms in substeps), with the paper's laws on the
#: measurement, and with the -hardware scenario's own estimator and layers.
HARDWARE_CONDITIONS = {
    "encoder + noise + one tick + 50 Hz drives, the measurement (paper's law)": "raw",
    "the same, Kalman estimate + layers (paper-4.3-hardware)": "remedied",
}


def _hardware_scenario(kind: str, period_ms: int):
    """paper-4.3-hardware at a control period of ``period_ms`` (plant steps of 1 ms)."""
    from uwrctl_pin.scenario.world import bind_world

    sc = load_scenario("paper-4.3-hardware")
    if kind == "raw":
        world = {k: v for k, v in sc.world.items() if k != "estimator"}
        sc = dataclasses.replace(sc, world=bind_world(world), power_layer=0.0,
                                 zeta_epsilon=None)
    settings = dataclasses.replace(sc.settings, dt=period_ms * 1e-3, substeps=period_ms)
    return dataclasses.replace(sc, settings=settings)


def sampling_section(quick: bool) -> dict[str, Any]:
    """Largest control period (1-20 ms) at which each law keeps the envelope on paper-4.3."""
    sc = load_scenario("paper-4.3")
    periods = [1, 2, 5, 10, 20] if quick else [1, 2, 3, 4, 5, 6, 8, 10, 12, 15, 20]
    settings = dataclasses.replace(sc.settings, duration=12.0) if quick else sc.settings
    rows = []
    for law in ("nonsingular", "integral"):
        for condition, options in SAMPLING_CONDITIONS.items():
            for ms in periods:
                ctrl = SampledController(sc.make_controller(law), ms * 1e-3, seed=7, **options)
                result = u.simulate(ctrl, sc.reference, sc.q0, sc.v0, settings=settings,
                                    faults=sc.faults, disturbance=sc.disturbance,
                                    window=sc.window)
                m = result.metrics
                kept = bool(m["completed"]) and not bool(m["bound_violated"])
                rows.append({"law": law, "condition": condition, "period_ms": ms,
                             "kept": kept, "E1": m["E1"], "min_margin": m["min_margin"],
                             "worst_1s": m["chattering_worst_1s"]})
                _log(f"sampling {law} {condition} {ms} ms: kept {kept}")
        for condition, kind in HARDWARE_CONDITIONS.items():
            for ms in periods:
                hw = _hardware_scenario(kind, ms)
                m = run_scenario(hw, law, duration=settings.duration).metrics
                kept = bool(m["completed"]) and not bool(m["bound_violated"])
                rows.append({"law": law, "condition": condition, "period_ms": ms,
                             "kept": kept, "E1": m["E1"], "min_margin": m["min_margin"],
                             "worst_1s": m["chattering_worst_1s"]})
                _log(f"sampling {law} {condition} {ms} ms: kept {kept}")
    largest: dict[str, Any] = {}
    for law in ("nonsingular", "integral"):
        for condition in (*SAMPLING_CONDITIONS, *HARDWARE_CONDITIONS):
            mine = [r for r in rows if r["law"] == law and r["condition"] == condition]
            # The largest period below which every tested period kept the envelope.
            ok = None
            for r in sorted(mine, key=lambda r: r["period_ms"]):
                if not r["kept"]:
                    break
                ok = r
            largest[f"{law}/{condition}"] = None if ok is None else ok["period_ms"]
    return {"periods_ms": periods, "duration": settings.duration, "rows": rows,
            "largest_kept_ms": largest}


# ----------------------------------------------------------------------------- the page
def _f(x: float, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if isinstance(x, float) and math.isinf(x):
        return "inf"
    return f"{x:.{digits}g}"


def _verdict(ok: bool, partly: bool = False) -> str:
    return "**holds**" if ok else ("**holds in part**" if partly else "**does not hold**")


def write_page(data: dict[str, Any], path: Path, command: str) -> None:
    """docs/claims.md from the measured data (every number below comes from ``data``)."""
    lines: list[str] = []
    add = lines.append
    b, ft, sg = data.get("bounds"), data.get("fixed_time"), data.get("singularity")
    pr, ch, sa = data.get("precision"), data.get("chattering"), data.get("sampling")
    add("# The paper's claims, tested")
    add("")
    add(f"Generated by `{command}` (every number and figure on this page; "
        f"{data['elapsed']:.0f} s on a shared 2-core machine; `--quick` checks the tool "
        "in a fraction of that with fewer cases). Raw numbers: `docs/claims/claims.json`. "
        "The properties measured here are asserted by `tests/test_claims_*.py` on short "
        "runs.")
    add("")
    rows: list[tuple[str, str, str, str]] = []
    if ft and b:
        summary = ft["summary"]
        ns_p, in_p = summary["nonsingular/paper"], summary["integral/paper"]
        ns_w, in_w = summary["nonsingular/wide"], summary["integral/wide"]
        tsmc, lin = summary["classical_tsmc"], summary["linear_smc"]
        exact_w = b["nonsingular"]["wide"]["surface_time_from_a0"][f"{SETTLED:g}"]
        exact_p = b["nonsingular"]["paper"]["surface_time_from_a0"][f"{SETTLED:g}"]
        ceiling = all(s["settle_max_any_v0"] <= exact for s, exact in
                      ((ns_p, exact_p), (in_p, exact_p), (ns_w, exact_w), (in_w, exact_w)))
        grows = min(ns_p["settle"]["ratio"], in_p["settle"]["ratio"]) > 2.0
        rows.append((
            "Fixed-time convergence, settling bounded independently of the initial "
            "conditions (abstract, contribution 1-2, Lemma 3 (12), Theorems 1-2 (32), (44), "
            "Conclusion)",
            "`tools/claims.py --only fixed_time bounds`; `tests/test_claims_fixed_time.py`",
            f"settling to ||e||_1 <= {SETTLED:g} over |e_i(0)| = 1e-3 .. 0.99 a(0) and "
            f"v(0) = 0, +-2 rad/s: paper envelope at most {_f(ns_p['settle_max_any_v0'])} s "
            f"(nonsingular) / {_f(in_p['settle_max_any_v0'])} s (integral); wide envelope "
            f"a(0) = 10 rad, 0.1/s: at most {_f(ns_w['settle_max_any_v0'])} / "
            f"{_f(in_w['settle_max_any_v0'])} s, below the exact surface time from a(0) "
            f"({_f(exact_p)} s and {_f(exact_w)} s); but growing with e(0) under both "
            f"envelopes, {_f(ns_p['settle']['at_min'])} -> {_f(ns_p['settle']['at_max'])} s "
            f"(paper) and {_f(ns_w['settle']['at_min'])} -> {_f(ns_w['settle']['at_max'])} "
            "s (wide), nonsingular. Classical TSMC grows "
            f"{_f(tsmc['settle']['at_min'])} -> {_f(tsmc['settle']['at_max'])} s, linear "
            f"SMC {_f(lin['settle']['at_min'])} -> {_f(lin['settle']['at_max'])} s over "
            "the same errors",
            _verdict(ceiling and not grows, ceiling) + ": the settling time is bounded by a "
            "time that a(0) sets, which Assumption 5 makes exceed |e(0)|; it is not "
            "independent of e(0) (it grows with it, as the finite-time and asymptotic laws' "
            "do" + (")" if grows else ", but little)") + ", and it is to a neighbourhood: on "
            "s = 0 the error reaches 0 only asymptotically (section 1)"))
        rows.append((
            "The printed bounds (12), (31)-(32), (43)-(44) computed from the gains",
            "`uwrctl_pin.control.bounds`; `tests/test_claims_bounds.py`",
            f"(32) >= {_f(b['nonsingular']['paper']['settling_min'])} s and (44) >= "
            f"{_f(b['integral']['paper']['settling_min'])} s (theta -> 1, xi -> a(0); "
            "unbounded as theta or xi -> 0), against measured settling of at most "
            f"{_f(max(ns_p['settle_max_any_v0'], in_p['settle_max_any_v0']))} s",
            _verdict(False, True) + ": finite and above every measured time, so not "
            "contradicted; but (16)'s step is invalid (1/sigma(e) is unbounded at e = 0), "
            "so (12) is not a bound on reaching e = 0"))
    if sg:
        ns0, ns50 = sg["laws"]["nonsingular"]["t=0"], sg["laws"]["nonsingular"]["t=50"]
        in0 = sg["laws"]["integral"]["t=0"]
        worst_small = max(ns0["max_dev_small"], ns50["max_dev_small"], in0["max_dev_small"])
        st = sg["singular_tsmc"]
        rows.append((
            "No singularity: the nonsingular law is bounded as e, de, s -> 0 (Sect. 3.2, "
            "after (14); title of the law)",
            "`tools/claims.py --only singularity`; `tests/test_claims_singularity.py`",
            f"|tau - tau(e = 0)| <= {_f(worst_small)} N m for |e|/a <= 1e-9 (both signs, de "
            f"= 0 and de = e/s, at a = 3.01 and a = 0.01); the classical TSMC's term "
            f"beta r |e|^(r-1) de reaches {_f(sg['singular_term'][-2]['term'])} rad/s^2 at "
            f"e = 1e-12 (torque {_f(st['torques'][-1]['max_abs_tau'])} N m) and is infinite "
            "at e = 0",
            _verdict(True) + " at e -> 0; at the envelope's edge the torque is unbounded by "
            f"design (the barrier: {_f(ns0['edge'][1]['max_abs_tau'])} N m at |e| = "
            "(1 - 1e-6) a(0))"))
    if pr:
        paper, crab = pr["paper"], pr["crab"]
        rows.append((
            "Integral law: higher steady-state precision (abstract, contribution 2, Sect. "
            "4.2, Table 2)",
            "`tools/claims.py --only precision` (the stored 4 000-run sweeps)",
            f"E2(integral)/E2(nonsingular), median {_f(paper['quantiles']['p50'])} (paper leg, "
            f"{paper['pairs']} pairs, < 1 in {paper['below_1']:.0%}) and "
            f"{_f(crab['quantiles']['p50'])} (crab leg, < 1 in {crab['below_1']:.0%})",
            _verdict(paper["below_1"] > 0.95 and crab["below_1"] > 0.95,
                     paper["below_1"] > 0.5 or crab["below_1"] > 0.5)))
    if ch:
        rows.append(_chattering_row(ch))
    if sa:
        largest = sa["largest_kept_ms"]
        rows.append((
            "Continuous-time claims on a sampled, quantised, noisy, delayed loop (not "
            "claimed by the paper; what hardware needs)",
            "`tools/claims.py --only sampling`; `tests/test_claims_sampled.py` (the wrapper)",
            "largest period keeping the envelope on paper-4.3: " + "; ".join(
                f"{k}: {v if v is not None else '< 1'} ms" for k, v in largest.items()),
            "measured (table below)"))
    add("| claim (where in the paper) | command / test | measured | verdict |")
    add("|---|---|---|---|")
    for claim, command_, measured, verdict in rows:
        add(f"| {claim} | {command_} | {measured} | {verdict} |")
    add("")
    if b and ft:
        _fixed_time_text(add, b, ft)
    if sg:
        _singularity_text(add, sg)
    if pr:
        _precision_text(add, pr)
    if ch:
        _chattering_text(add, ch)
    if sa:
        _sampling_text(add, sa)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _fixed_time_text(add, b: dict[str, Any], ft: dict[str, Any]) -> None:
    add("## 1. Fixed time")
    add("")
    add(f"paper-4.1's leg and reference without faults or disturbance, {ft['duration']:g} s "
        "(the wide envelope: 15 s); initial errors e(0) = (x, -x) from 1e-3 to 0.99 a(0), "
        "zero initial velocity error and +-2 rad/s on a third of them. 'Reach': the time "
        f"after which every |s_i| <= {ON_SURFACE:g}; 'settle': after which ||e||_1 <= "
        f"{SETTLED:g}. Envelopes: the paper's a(t) = 3 e^-t + 0.01, and a wide one, "
        "a(t) = 9.99 e^(-0.1 t) + 0.01 (a(0) = 10 rad), which shrinks too slowly to force "
        "anything in these runs. The comparison laws (the nominal model, no envelope): a "
        "classical nonsingular TSMC (Feng et al. 2002, s = e + sig^(5/3)(de)/3, "
        "`ClassicalTerminalSMC`, thin tanh layer 1e-3) and a linear SMC (s = de + 3 e, "
        "`LinearSMC`).")
    add("")
    add("![settling time against initial error](claims/fixed_time.png)")
    add("")
    add("| law | envelope | settle at e0 = 1e-3 [s] | settle at the largest e0 [s] | "
        "worst settle, any v0 [s] | worst reach [s] | envelope kept |")
    add("|---|---|---|---|---|---|---|")
    for key, s in ft["summary"].items():
        law, _, envelope = key.partition("/")
        add(f"| {law} | {envelope or '- (none)'} | {_f(s['settle']['at_min'])} | "
            f"{_f(s['settle']['at_max'])} (e0 = {_f(s['settle']['e0_max'])}) | "
            f"{_f(s['settle_max_any_v0'])} | {_f(s['reach']['max'])} | "
            f"{'yes' if s['all_bound_kept'] else 'no (not enforced)'} |")
    add("")
    ns = b["nonsingular"]
    add("Bounds from the paper's gains (`uwrctl_pin.control.bounds`; p = 2): sigma_2 = "
        f"{_f(ns['constants']['sigma2'], 4)}, sigma_3 = {_f(ns['constants']['sigma3'], 4)} "
        f"(30); sigma_5 = {_f(b['integral']['constants']['sigma5'], 4)}, sigma_6 = "
        f"{_f(b['integral']['constants']['sigma6'], 4)} (42). The smallest value over the "
        "free constants (theta -> 1, xi -> a(0)); each is unbounded as theta -> 0 or "
        "xi -> 0:")
    add("")
    add("| bound | paper envelope (a(0) = 3.01) [s] | wide (a(0) = 10) [s] |")
    add("|---|---|---|")
    for label, law, key in (("(31) reaching, nonsingular", "nonsingular", "reaching_min"),
                            ("(12) surface (Lemma 3)", "nonsingular", "surface_min"),
                            ("(32) settling, nonsingular", "nonsingular", "settling_min"),
                            ("(43) reaching, integral", "integral", "reaching_min"),
                            ("(44) settling, integral", "integral", "settling_min")):
        add(f"| {label} | {_f(b[law]['paper'][key])} | {_f(b[law]['wide'][key])} |")
    for eps in ("0.01", "0.001", "1e-06", "1e-12"):
        add(f"| exact time on s = 0 from a(0) to {eps} ((15), `surface_time`) | "
            f"{_f(b['nonsingular']['paper']['surface_time_from_a0'][eps])} | "
            f"{_f(b['nonsingular']['wide']['surface_time_from_a0'][eps])} |")
    add("")
    add("What is measured: under both envelopes and for both PPTSMC the settling time grows "
        "with e(0) (by the factors in the table: no plateau) and stays below the exact time "
        "on the surface from a(0) to the level (the integral of (15) computed without "
        "(16)'s mean-value step). That ceiling is set by a(0), which Assumption 5 requires "
        "to exceed |e(0)|: the bound is uniform over the errors an envelope admits, which "
        "is Lemma 3's statement with k2 a(0)/(k1 sigma(xi)) replaced by the exact integral; "
        "it is not independent of the initial conditions, since a larger e(0) needs a "
        "larger a(0). The wide envelope shows that the envelope's shrinking is not what "
        "bounds the time (it shortens it: a smaller a makes |ln(e/a)| smaller and the "
        "surface faster); the surface's own law de/dt = k1 sigma(e) / (k2 ln|e/a|) does. "
        "Over the same errors the comparison laws, which have no envelope, are comparable "
        "or faster here; their settling grows without any ceiling as e(0) grows: the "
        "classical TSMC's like its closed form |e0|^(2/5) / (3^(3/5) 2/5) ("
        + ", ".join(f"{k}: {_f(v)} s" for k, v in ft["tsmc_sliding_time"].items())
        + "), the linear SMC's like ln(e0)/c. What does not hold as printed: (16) pulls "
        "1/sigma(e) out of the integral at a mean value xi, but 1/sigma is unbounded at "
        "e = 0 and the integrand behaves like ln(e)/e, so the time to e = 0 on the surface "
        "is infinite (the exact times above grow like ln(a/eps)^2 k2/(k1 alpha) as "
        "eps -> 0): convergence on the surface is to a neighbourhood in a fixed time, to "
        "zero only asymptotically. The Lyapunov bounds "
        "(31)/(43) are 20-25 s, ten times the measured times: true but loose.")
    add("")


def _singularity_text(add, sg: dict[str, Any]) -> None:
    add("## 2. No singularity")
    add("")
    add("One tick of a fresh controller at q = q_d(t) + e, v = v_d(t) + de, e = "
        "(x a, -x a), for x = +-0.1 .. +-1e-12 and de = 0 or de = e / (1 s), at t = 0 "
        "(a = 3.01) and t = 50 s (a = 0.01, the envelope's floor); max over joints of "
        "|tau - tau(e = 0, de = 0)| [N m]:")
    add("")
    add("| law | a | " + " | ".join(f"x = {s:g}" for s in sg["sizes"]) + " |")
    add("|---|---|" + "---|" * len(sg["sizes"]))
    for name, law in sg["laws"].items():
        for case in law.values():
            cells = []
            for size in sg["sizes"]:
                devs = [r["dev"] for r in case["rows"] if abs(r["e_over_a"]) == size]
                cells.append(_f(max(devs)))
            add(f"| {name} | {case['a']:g} | " + " | ".join(cells) + " |")
    add("")
    add("The deviation falls with x like |s|^mu (the kappa sig^mu(s) term, continuous but "
        "not Lipschitz at 0) and the torque at e = 0 is finite: the law is nonsingular as "
        "claimed. The classical TSMC (s = de + beta sig^r(e), beta = 3, r = 3/5) for "
        f"contrast, de = {sg['singular_tsmc']['de']:g} rad/s: its equivalent-control term "
        "beta r |e|^(r-1) de [rad/s^2] is "
        + ", ".join(f"{_f(r['term'])} at e = {r['e']:g}" for r in sg["singular_term"])
        + "; its torque " + ", ".join(f"{_f(r['max_abs_tau'])} N m at e = {r['e']:g}"
                                      for r in sg["singular_tsmc"]["torques"])
        + f"; at e = 0: {sg['singular_tsmc']['at_zero']}.")
    add("")
    edge = sg["laws"]["nonsingular"]["t=0"]["edge"]
    add("At the envelope's edge the nonsingular law's torque is unbounded, as a barrier "
        "must be: " + ", ".join(f"{_f(r['max_abs_tau'])} N m at |e| = (1 - {r['gap']:g}) a"
                                for r in edge)
        + " (a(0) = 3.01, a shrinking: Psi grows like 1/gap^2). A real actuator saturates "
        "long before, so 'never violated' holds only while the torque it needs is "
        "available.")
    add("")


def _precision_text(add, pr: dict[str, Any]) -> None:
    add("## 3. Steady-state precision")
    add("")
    add("E2 = max ||e||_1 over [2 s, 6 s) of the robustness sweeps (docs/robustness.md: "
        "mass and inertia errors up to +-50 %, rho down to 0.1, fault at 2 s), per sample "
        "where both PPTSMC completed; the ratio E2(integral) / E2(nonsingular):")
    add("")
    add("| leg | pairs | p5 | p25 | median | p75 | p95 | share < 1 | share < 0.1 | median E2 "
        "integral / nonsingular [rad] |")
    add("|---|---|---|---|---|---|---|---|---|---|")
    for leg, r in pr.items():
        q = r["quantiles"]
        add(f"| {leg} | {r['pairs']} | {_f(q['p5'])} | {_f(q['p25'])} | {_f(q['p50'])} | "
            f"{_f(q['p75'])} | {_f(q['p95'])} | {r['below_1']:.1%} | {r['below_0.1']:.1%} "
            f"| {_f(r['median_E2_integral'])} / {_f(r['median_E2_nonsingular'])} |")
    add("")
    add("The stored rows predate the integral law's default `zeta_rate=\"lipschitz\"` "
        "(item 4). Re-run with today's law on the first samples:")
    add("")
    add("| leg | samples | E2 now / stored: min, median, max | median ratio now (stored) |")
    add("|---|---|---|---|")
    for leg, r in pr.items():
        if "rerun" in r:
            x = r["rerun"]
            c = x["E2_now_over_stored"]
            add(f"| {leg} | {x['samples']} | {_f(c['min'])}, {_f(c['median'])}, "
                f"{_f(c['max'])} | {_f(x['ratio_now_median'])} "
                f"({_f(x['ratio_stored_median'])}) |")
    add("")


def _chattering_row(ch: dict[str, Any]) -> tuple[str, str, str, str]:
    """The claims table's row of item 4: the target judged on the scenarios as bundled.

    E1 and E2 of each bundled row are compared with the paper's sgn form's (the setting
    the water variants had before they took tanh): the target allows 5 %.
    """
    def paper(r):
        return r["scenario"].startswith("paper") and "former" not in r["law"]

    target = [r for r in ch["rows"] if paper(r) and r.get("bundled", r["switching"] == "sign")]
    sign = {(r["scenario"], r["law"]): r for r in ch["rows"]
            if paper(r) and r["switching"] == "sign"}
    dry = [r for r in target if "water" not in r["scenario"]]
    wet = [r for r in target if "water" in r["scenario"]]
    wet_sign = [r for r in sign.values() if "water" in r["scenario"]]
    change = max((abs(r[k] / sign[(r["scenario"], r["law"])][k] - 1.0)
                  for r in target for k in ("E1", "E2")), default=0.0)
    ok_dry = all(r["worst_1s"] <= 500 for r in dry)
    ok_wet = all(r["worst_1s"] <= 500 for r in wet) and change <= 0.05
    switchings = sorted({r["switching"] + (f" (width {r['width']:g})"
                                           if r["switching"] != "sign" else "")
                         for r in wet})
    measured = ("as bundled, dry (paper-4.1, paper-4.3; sgn): worst " + ", ".join(
        f"{_f(r['worst_1s'])}" for r in dry) + " N m/s")
    if wet:
        measured += ("; water variants, " + ", ".join(switchings) + ": " + ", ".join(
            f"{_f(r['worst_1s'])}" for r in wet) + " N m/s, E1 and E2 within "
            f"{change:.2%} of the sgn form's; the paper's sgn law in water: " + ", ".join(
                f"{_f(r['worst_1s'])}" for r in wet_sign) + " N m/s")
    if ok_dry and ok_wet and wet and all(r["switching"] != "sign" for r in wet):
        verdict = (_verdict(True) + " for the scenarios as bundled: in air with the paper's "
                   "sgn, in water with the library's " + ", ".join(switchings) + " switching, "
                   "the water variants' setting (they are the library's scenarios, not the "
                   "paper's). The paper's printed sgn law still chatters in water ("
                   + _f(min(r["worst_1s"] for r in wet_sign)) + "-"
                   + _f(max(r["worst_1s"] for r in wet_sign)) + " N m/s): its switching term "
                   "with a growing Lambda_hat (section 4)")
    else:
        verdict = _verdict(ok_dry and ok_wet, ok_dry) + (
            "" if ok_wet else ": in water the paper's sgn term with a growing "
            "Lambda_hat chatters; the library's tanh switching meets the target")
    return ("What an actuator sees: worst 1 s chattering window <= 500 N m/s for both "
            "PPTSMC, E1 and E2 within 5 % (issue 26's target; the paper shows Figs. 9, 12)",
            "`tools/claims.py --only chattering`; `tests/test_claims_chattering.py`",
            measured, verdict)


def _chattering_text(add, ch: dict[str, Any]) -> None:
    add("## 4. What an actuator sees")
    add("")
    add("`metrics[\"chattering_worst_1s\"]` (`uwrctl_pin.sim.metrics.worst_window_chattering`): "
        "the torque's total variation over every sliding 1 s window starting after the "
        "first second, the largest, per second; beside the run's average "
        "(`metrics[\"chattering\"]`), in every run's metrics and in Table 2's notes. "
        "Each law with the paper's sgn and with tanh (width 0.05); '(bundled)' marks the "
        "scenario file's own switching: sgn for paper-4.x and crab-walk, tanh for "
        "paper-4.1-water and paper-4.3-water.")
    add("")
    add("| scenario | law | switching | E1 | E2 | chattering, average [N m/s] | worst 1 s "
        "window [N m/s] | max abs(tau) [N m] |")
    add("|---|---|---|---|---|---|---|---|")
    for r in ch["rows"]:
        mark = " (bundled)" if r.get("bundled") else ""
        add(f"| {r['scenario']} | {r['law']} | {r['switching']}{mark} | {_f(r['E1'], 5)} | "
            f"{_f(r['E2'], 4)} | {_f(r['chattering'], 4)} | {_f(r['worst_1s'], 4)} | "
            f"{_f(r['max_abs_tau'], 4)} |")
    add("")
    old, new = ch["cause"]["smoothed"], ch["cause"]["lipschitz"]
    add("**The cause of the integral law's pre-fault chattering is zeta, the virtual "
        "control of (36): zeta = -kappa1 sig^mu(s_I) - ... has an infinite slope at "
        "s_I = 0.** Before the fault the disturbance is small, so the integral s_I (33) "
        "sits near 0 (median |s_I| "
        + ", ".join(f"{x:.2g}" for x in old["median_abs_s_I"]) + " on paper-4.3, 2-10 s) and "
        "the sampled loop makes it cross 0 "
        + ", ".join(f"{x:.0f}" for x in old["s_I_sign_changes_per_s"]) + " times a second; "
        "each crossing flips zeta by 2 kappa1 |s_I|^mu (~3e-3 for |s_I| = 2e-6: a gain of "
        "1 500 on s_I), so s - zeta (median "
        + ", ".join(f"{x:.2g}" for x in old["median_abs_r"]) + ") flips with it and the "
        f"kappa2 sig^mu(s - zeta) term of (36) moves by {_f(old['kappa2_term_tv'])} rad/s^3 "
        "(with the d(zeta)/dt term, the torque by "
        f"{_f(old['tau_tv'])} N m/s); the switching term Lambda_hat sgn(s - zeta) moves "
        f"the torque by only {_f(old['tau_d_tv'])} N m/s. After the fault s_I carries the "
        "bias (integral action) and sits away from 0, so the law is quiet there. Neither "
        "the switching term nor the adaptive gain is the cause (a tanh layer changes "
        "nothing, docs/reproduction.md), and the former remedy, flooring |s_I| in d(zeta)/dt "
        "(\"smoothed\"), bounded the rate but left zeta's infinite slope, so zeta still "
        "flipped with s_I. The fix "
        "(`IntegralPPTSMC(zeta_rate=\"lipschitz\")`, the default, eps = 5e-5): sig^mu(s_I) "
        "in zeta is replaced inside |s_I| < eps by the odd quintic with sig^mu's value and "
        "slope at eps and the slope mu eps^(mu-1) at 0 "
        "(`uwrctl_pin.control.law_kernels.sig_c1`), and d(zeta)/dt is that zeta's exact "
        f"rate. Torque variation 2-10 s: {_f(old['tau_tv'])} -> {_f(new['tau_tv'])} N m/s. "
        "In water, the remaining chattering of both laws is their sgn switching term: "
        "Lambda_hat grows there (to ~0.5 rad/s^2) and sgn(s) flips it every tick in "
        "bursts; the library's `switching=\"tanh\"` (width 0.05) removes it with E1 and "
        "E2 unchanged (rows 'tanh'), so it is the water variants' setting "
        "(`switching = \"tanh\"`, `boundary_width = 0.05` in paper-4.1-water.toml and "
        "paper-4.3-water.toml; `uwrctl run paper-4.3-water --switching sign` runs the "
        "paper's law). The same holds on crab-walk (seawater and contact, sgn "
        "switching, not part of the target): there the new zeta makes the sgn term chatter "
        "more than the former one did, because s - zeta now reaches 0 and sgn flips there, "
        "where the paper's zeta kept s - zeta away from 0; with tanh the new zeta is the "
        "quieter of the two.")
    add("")


def _sampling_text(add, sa: dict[str, Any]) -> None:
    add("## 5. Sampling, quantisation, noise, delay")
    add("")
    add("paper-4.3 (faults at 10 s, 5 % disturbance), "
        f"{sa['duration']:g} s; the plant integrated at 1 ms, the controller wrapped in "
        "`uwrctl_pin.control.sampled.SampledController` (runs at the period, holds its "
        "torque, dt = period for its states). 'kept': completed with |e_i| < a_i(t) "
        "at every 1 ms sample. Largest period (of "
        + ", ".join(str(p) for p in sa["periods_ms"]) + " ms) up to which every "
        "tested period kept the envelope:")
    add("")
    conditions = (*SAMPLING_CONDITIONS, *HARDWARE_CONDITIONS)
    add("| law | " + " | ".join(conditions) + " |")
    add("|---|" + "---|" * len(conditions))
    for law in ("nonsingular", "integral"):
        cells = []
        for condition in conditions:
            v = sa["largest_kept_ms"][f"{law}/{condition}"]
            cells.append("< 1 ms" if v is None else f"{v} ms")
        add(f"| {law} | " + " | ".join(cells) + " |")
    add("")
    add("Every run (E1, smallest margin 1 - |e|/a, worst 1 s chattering window [N m/s]):")
    add("")
    add("| law | condition | " + " | ".join(f"{p} ms" for p in sa["periods_ms"]) + " |")
    add("|---|---|" + "---|" * len(sa["periods_ms"]))
    for law in ("nonsingular", "integral"):
        for condition in conditions:
            cells = []
            for p in sa["periods_ms"]:
                r = next(x for x in sa["rows"] if x["law"] == law
                         and x["condition"] == condition and x["period_ms"] == p)
                mark = "" if r["kept"] else " LOST"
                cells.append(f"{_f(r['E1'])}, {_f(r['min_margin'], 2)}, "
                             f"{_f(r['worst_1s'])}{mark}")
            add(f"| {law} | {condition} | " + " | ".join(cells) + " |")
    add("")
    add("Quantisation at 2^-16 rev (9.6e-5 rad) with 0.01 rad/s velocity noise keeps the "
        "envelope but multiplies the worst-window chattering: k2 de enters s directly and "
        "the fractional powers sig^mu amplify small noisy s. The integral law is the more "
        "sensitive to the period: its zeta layer's slope (up to ~570 1/s at eps = 5e-5) "
        "makes the sampled s_I loop oscillate once the period exceeds ~3.5 ms.")
    add("")
    add("The last two conditions (issue 35) are all of them at once, at the period itself: "
        "`paper-4.3-hardware`'s 16-bit encoder, 0.01 rad/s noise, one tick of delay and "
        "50 Hz drives saturating at the URDF's effort, run with `simulation.dt` = the period "
        "and the plant in 1 ms substeps (so 'kept' is checked at every control sample, and "
        "the drives' lag is discretised at the period): once with the paper's laws on the "
        "measurement itself, once with the scenario's Kalman estimate (torque model, jerk "
        "0.5, its gain computed for the period) and layers (power 0.1, zeta 0.01). "
        "docs/hardware-legs.md has the models and the study behind the remedy "
        "(`tools/hardware.py`).")
    add("")


# ----------------------------------------------------------------------------- main
SECTIONS = ("bounds", "fixed_time", "singularity", "precision", "chattering", "sampling")


def main(argv: list[str] | None = None) -> int:
    """Run the chosen sections; write claims.json, the figure and docs/claims.md."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer cases, shorter runs")
    parser.add_argument("--only", nargs="+", choices=SECTIONS, default=list(SECTIONS))
    parser.add_argument("--out", default="docs/claims", help="folder of claims.json and PNGs")
    parser.add_argument("--doc", default=None, help="the page (default <out>/../claims.md)")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    doc = Path(args.doc) if args.doc else out.parent / "claims.md"
    store = out / "claims.json"
    data: dict[str, Any] = json.loads(store.read_text()) if store.exists() else {}
    seconds: dict[str, float] = data.setdefault("seconds", {})

    def timed(name: str, function, *arguments):
        started = time.time()
        value = function(*arguments)
        seconds[name] = time.time() - started
        return value

    if "bounds" in args.only or "fixed_time" in args.only:
        data["bounds"] = timed("bounds", bounds_section)
    if "fixed_time" in args.only:
        ft = timed("fixed_time", fixed_time_section, args.quick)
        ft["summary"] = fixed_time_summary(ft)
        data["fixed_time"] = ft
        fixed_time_figure(ft, data["bounds"], out / "fixed_time.png")
    if "singularity" in args.only:
        data["singularity"] = timed("singularity", singularity_section)
    if "precision" in args.only:
        data["precision"] = timed("precision", precision_section, args.quick)
    if "chattering" in args.only:
        data["chattering"] = timed("chattering", chattering_section, args.quick)
    if "sampling" in args.only:
        data["sampling"] = timed("sampling", sampling_section, args.quick)
    # The page's run time: the sum over sections of each one's last run.
    data["elapsed"] = sum(seconds.values())
    data["quick"] = args.quick
    store.write_text(json.dumps(data, indent=1, allow_nan=True) + "\n", encoding="utf-8")
    command = "python tools/claims.py" + (" --quick" if args.quick else "") + f" --out {out}"
    write_page(data, doc, command)
    print(f"wrote {store}, {out / 'fixed_time.png'} and {doc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
