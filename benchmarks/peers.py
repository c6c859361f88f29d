"""The 20 s paper-4.1 closed loop in uwrctl_pin and in two peer libraries (docs/performance.md).

Run: pip install -e ".[peers]"; python benchmarks/peers.py [--repeat 3] [--duration 20]

Each library runs a 20 s closed loop on the paper's two-link leg (Sect. 4: M, C, g of the
printed theta_1..theta_5, g = 9.8) from Sect. 4.1's initial state q(0) = (4 pi/5, -2 pi/3),
v(0) = 0, tracking Sect. 4.1's reference q_d = (pi/20 sin(pi t) + pi/10, pi/15 sin(pi t)),
with Sect. 4.1's actuator fault at 10 s (rho = 0.6, tau_b = (15, 5) N m, (2)) and the 5 %
disturbance omega = c/(1 - c) tau_actual, at a 1 ms control period (zero-order hold) with
each library's own dynamics and integration. The numbers the peers use (initial state,
reference, fault, disturbance, dt) are read from the bundled scenario, not retyped.

What each row computes (they are NOT the same controller; the ratio is of the cost of a
20 s closed loop at 1 kHz, each library with its own dynamics and integrator):

- ``uwrctl_pin compiled`` / ``uwrctl_pin python``: ``simulate(..., engine=...)`` on
  ``load_scenario("paper-4.1")`` with its duration set to 20 s: the nonsingular PPTSMC
  (Sect. 3.2, IT2FNN, envelope (46)), Pinocchio/numba RK4, one RK4 step per tick; the
  metrics and event checks included.
- ``opensmc``: its ``TwoLinkArm`` plant with the leg's parameters (link 1 as the bundled
  URDF's equivalent: m' = 2.04 kg at 0.25 m, I = 0.0825 kg m^2, so M, C, g are the printed
  ones) integrated by its own ``Simulator`` (fixed-step RK4, the controller called once per
  step). opensmc has no multi-joint terminal SMC; its closest law is ``NFTSMC`` (nonsingular
  fast terminal SMC, a single channel for x'' = u): one ``NFTSMC`` per joint gives the
  joint's error acceleration and the torque is computed with the plant's own model,
  tau = M(q) (q_d'' + u) + C(q, v) v + g(q) (an ``opensmc.core.Controller`` subclass here).
  The fault and disturbance act on the torque inside the plant's ``dynamics``.
- ``roboticstoolbox loop``: a ``DHRobot`` of two ``RevoluteDH`` links with the same
  parameters; computed-torque PD through its ``rne`` (C extension), tau = rne(q, v,
  q_d'' - Kp e - Kd e'), Kp = 400, Kd = 40, held over each 1 ms tick; the plant is RK4
  written here on its ``accel`` (Walker-Orin: ``rne`` calls and a solve), four per tick.
- ``roboticstoolbox fdyn``: the same robot and law through ``fdyn`` (SciPy's adaptive RK45,
  ``max_step`` = 1 ms), the torque function called at every stage of the integrator
  (continuous-time control, no hold): its own integration loop.

Both peers' models are checked against the leg's Pinocchio forward dynamics before the
timing. Timing: ``time.process_time`` of one whole run (controller and plant construction,
the loop, the logs), the libraries interleaved, best of ``--repeat``, after a short warm-up
run of each (numba's cache, imports). Each run's tracking error is printed: the largest
|e_i| just before the fault (t in [onset - 1 s, onset)) and over the last second; a run
that stops early, is not finite or ends with |e| > 1 rad is reported as diverged and gets
no ratio.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib.metadata import version

import numpy as np
import roboticstoolbox as rtb
from opensmc.controllers import NFTSMC
from opensmc.core import Controller as OpensmcController
from opensmc.plants import TwoLinkArm
from opensmc.simulator import Simulator

from uwrctl_pin.scenario.spec import Scenario, load_scenario
from uwrctl_pin.scenario.world import build_plant, world_reference
from uwrctl_pin.sim.simulator import simulate

SCENARIO = "paper-4.1"
#: Computed-torque PD of the roboticstoolbox rows: wn = 20 rad/s, critically damped.
KP, KD = 400.0, 40.0
#: NFTSMC gains per joint (opensmc's defaults, k1 raised from 10 to 40 so that the fault's
#: bias leaves an error of a few hundredths of a rad rather than tenths).
NFTSMC_GAINS = {"alpha": 5.0, "beta": 2.0, "gamma": 1.4, "k1": 40.0, "k2": 3.0,
                "rho": 0.714, "eta": 1.0, "delta": 1e-6}
DIVERGED_RAD = 1.0


@dataclass(frozen=True)
class Case:
    """The numbers of the run that the peers need, read from the scenario."""

    q0: np.ndarray
    v0: np.ndarray
    amplitude: np.ndarray
    frequency: np.ndarray
    phase: np.ndarray
    offset: np.ndarray
    onset: float
    effectiveness: float
    bias: np.ndarray
    disturbance_gain: float
    dt: float
    duration: float

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q_d, q_d', q_d'' of the sinusoid at t."""
        arg = self.frequency * t + self.phase
        s, c = np.sin(arg), np.cos(arg)
        return (self.amplitude * s + self.offset, self.amplitude * self.frequency * c,
                -self.amplitude * self.frequency**2 * s)

    def applied(self, t: float, tau: np.ndarray) -> np.ndarray:
        """Torque reaching the joints: the fault (2) from its onset, then 1/(1 - c) (omega)."""
        if t >= self.onset - 1e-9:
            tau = self.effectiveness * tau + self.bias
        return (1.0 + self.disturbance_gain) * tau


def case_of(scenario: Scenario) -> Case:
    """The peers' Case of a scenario (a sinusoid, one step fault on all joints)."""
    (fault,) = scenario.faults
    if fault.ramp or fault.recovery is not None or fault.joints is not None:
        raise SystemExit(f"peers.py handles one step fault on every joint, got {fault}")
    ref = scenario.reference
    return Case(q0=np.array(scenario.q0, float), v0=np.array(scenario.v0, float),
                amplitude=np.array(ref.amplitude, float), frequency=np.array(ref.frequency, float),
                phase=np.array(ref.phase, float), offset=np.array(ref.offset, float),
                onset=fault.onset, effectiveness=fault.effectiveness,
                bias=np.array(fault.bias, float), disturbance_gain=scenario.disturbance.gain,
                dt=scenario.settings.dt, duration=scenario.settings.duration)


@dataclass(frozen=True)
class Run:
    """A run's sampled tracking error and whether it went to the end."""

    t: np.ndarray
    e: np.ndarray
    completed: bool


# ------------------------------------------------------------------------------------ ours
def run_ours(scenario: Scenario, engine: str) -> Run:
    """simulate(engine=...) on the scenario, as run_scenario builds it."""
    leg = scenario.build_leg()
    settings = scenario.settings
    result = simulate(scenario.make_controller(), world_reference(scenario.world, leg,
                      scenario.reference), scenario.q0, scenario.v0, settings=settings,
                      faults=scenario.faults, disturbance=scenario.disturbance,
                      window=scenario.window, plant=build_plant(scenario.world, leg, settings),
                      engine=engine)
    if result.info["engine"] != engine:
        raise AssertionError(f"asked for engine {engine}, ran {result.info['engine']}")
    return Run(result.t, result.e, bool(result.metrics.get("completed", True)))


# --------------------------------------------------------------------------------- opensmc
class FaultyTwoLinkArm(TwoLinkArm):
    """opensmc's two-link arm with the run's actuator fault and disturbance on the torque."""

    def __init__(self, case: Case, **parameters: float):
        super().__init__(**parameters)
        self.case = case
        self.tick_time = 0.0  # set by the controller each tick: the fault acts at tick times

    def dynamics(self, t, x, u, d=None):
        return super().dynamics(t, x, self.case.applied(self.tick_time, u), d)


class JointwiseNFTSMC(OpensmcController):
    """One opensmc NFTSMC per joint on the error dynamics, torque from the plant's model."""

    def __init__(self, case: Case, **gains: float):
        super().__init__()
        self.case = case
        self.joints = [NFTSMC(dt=case.dt, **gains) for _ in range(2)]

    def compute(self, t, x, xref, plant=None, **kwargs):
        q1, v1, q2, v2 = x
        _, _, a_d = self.case.reference(t)
        u = np.empty(2)
        s = np.empty(2)
        for i, law in enumerate(self.joints):
            u[i], info = law.compute(t, x[2 * i:2 * i + 2], xref[2 * i:2 * i + 2])
            s[i] = info["s"]
        plant.tick_time = t  # the fault acts at tick times, as in uwrctl_pin
        tau = (plant.mass_matrix(q1, q2) @ (a_d + u) + plant.coriolis_vector(q1, q2, v1, v2)
               + plant.gravity_vector(q1, q2))
        return tau, {"s": s}

    def reset(self):
        for law in self.joints:
            law.reset()


#: The paper leg in opensmc's parameters (link 1: the bundled URDF's equivalent).
OPENSMC_LEG = {"m1": 2.04, "m2": 1.12, "l1": 1.0, "l2": 1.0, "lc1": 0.25, "lc2": 0.5,
               "I1": 0.0825, "I2": 0.42, "g": 9.8}


def run_opensmc(case: Case) -> Run:
    """opensmc: NFTSMC per joint + model torque on TwoLinkArm, its Simulator's RK4."""
    plant = FaultyTwoLinkArm(case, **OPENSMC_LEG)
    controller = JointwiseNFTSMC(case, **NFTSMC_GAINS)

    def ref_fn(t):
        q_d, v_d, _ = case.reference(t)
        return np.array([q_d[0], v_d[0], q_d[1], v_d[1]])

    x0 = np.array([case.q0[0], case.v0[0], case.q0[1], case.v0[1]])
    out = Simulator(dt=case.dt, T=case.duration, method="rk4").run(controller, plant, ref_fn,
                                                                    x0=x0)
    e = out["x"][:, [0, 2]] - out["xref"][:, [0, 2]]
    return Run(out["t"], e, len(out["t"]) == round(case.duration / case.dt) + 1)


# ------------------------------------------------------------------------- roboticstoolbox
def paper_dh_robot() -> rtb.DHRobot:
    """The paper leg as a roboticstoolbox DHRobot (planar, gravity along -y of the base)."""
    # DH frame i sits at the distal end of link i: the centre of mass is at -(a - c) on x.
    links = [rtb.RevoluteDH(a=1.0, m=2.04, r=[-0.75, 0.0, 0.0],
                            I=[0.002, 0.0825, 0.0825, 0.0, 0.0, 0.0]),
             rtb.RevoluteDH(a=1.0, m=1.12, r=[-0.5, 0.0, 0.0],
                            I=[0.002, 0.42, 0.42, 0.0, 0.0, 0.0])]
    robot = rtb.DHRobot(links, name="uwr_leg_2link")
    robot.gravity = [0.0, -9.8, 0.0]
    return robot


def run_rtb_loop(case: Case) -> Run:
    """roboticstoolbox: computed-torque PD via rne, 1 kHz hold, RK4 on accel."""
    robot = paper_dh_robot()
    n, dt = round(case.duration / case.dt), case.dt
    t_log, e_log = np.arange(n) * dt, np.empty((n, 2))
    x = np.r_[case.q0, case.v0]

    def f(x, tau):
        return np.r_[x[2:], robot.accel(x[:2], x[2:], tau)]

    for k in range(n):
        t = k * dt
        q, v = x[:2], x[2:]
        q_d, v_d, a_d = case.reference(t)
        e = q - q_d
        tau = case.applied(t, robot.rne(q, v, a_d - KP * e - KD * (v - v_d)))
        e_log[k] = e
        k1 = f(x, tau)
        k2 = f(x + 0.5 * dt * k1, tau)
        k3 = f(x + 0.5 * dt * k2, tau)
        k4 = f(x + dt * k3, tau)
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if not np.all(np.isfinite(x)):
            return Run(t_log[:k + 1], e_log[:k + 1], False)
    return Run(t_log, e_log, True)


def run_rtb_fdyn(case: Case) -> Run:
    """roboticstoolbox: the same law in fdyn's torque function, SciPy RK45, max_step dt."""
    robot = paper_dh_robot()

    def torque(robot, t, q, qd):
        q_d, v_d, a_d = case.reference(t)
        return case.applied(t, robot.rne(q, qd, a_d - KP * (q - q_d) - KD * (qd - v_d)))

    try:
        out = robot.fdyn(case.duration, case.q0, torque, qd0=case.v0, solver="RK45",
                         solver_args={"max_step": case.dt})
    except RuntimeError:  # the integrator failed
        return Run(np.zeros(1), np.full((1, 2), np.nan), False)
    t = np.asarray(out.t)
    q_d = case.amplitude * np.sin(np.outer(t, case.frequency) + case.phase) + case.offset
    return Run(t, np.asarray(out.q) - q_d, bool(t[-1] >= case.duration - 1e-9))


# ------------------------------------------------------------------------------ the checks
def check_models(scenario: Scenario) -> float:
    """Largest difference of the peers' forward dynamics from the leg's (Pinocchio)."""
    leg = scenario.build_leg()
    arm, robot = TwoLinkArm(**OPENSMC_LEG), paper_dh_robot()
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(5):
        q, v, tau = rng.uniform(-3, 3, 2), rng.uniform(-2, 2, 2), rng.uniform(-20, 20, 2)
        ours = leg.forward_dynamics(q, v, tau)
        theirs = (arm.dynamics(0.0, np.array([q[0], v[0], q[1], v[1]]), tau)[[1, 3]],
                  robot.accel(q, v, tau))
        worst = max(worst, *(float(np.abs(a - ours).max()) for a in theirs))
    return worst


def errors(run: Run, onset: float, duration: float) -> tuple[float, float, bool]:
    """Max |e| over [onset - 1, onset) and over the last second; and whether it diverged."""
    def worst(lo, hi):
        mask = (run.t >= lo - 1e-9) & (run.t < hi - 1e-9)
        return float(np.abs(run.e[mask]).max()) if mask.any() else float("nan")

    before, final = worst(onset - 1.0, onset), worst(duration - 1.0, duration + 1.0)
    diverged = (not run.completed or not np.all(np.isfinite(run.e))
                or not final <= DIVERGED_RAD)
    return before, final, diverged


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    parser.add_argument("--duration", type=float, default=20.0, help="simulated time [s]")
    args = parser.parse_args()
    scenario = load_scenario(SCENARIO)
    scenario = dataclasses.replace(
        scenario, settings=dataclasses.replace(scenario.settings, duration=args.duration))
    case = case_of(scenario)
    print(f"peer models against the leg's forward dynamics: max |qdd difference| = "
          f"{check_models(scenario):.1e} rad/s^2")
    runners: dict[str, tuple[str, Callable[[Scenario], Run]]] = {
        "uwrctl_pin compiled": ("nonsingular PPTSMC, RK4 (numba)",
                                lambda s: run_ours(s, "compiled")),
        "uwrctl_pin python": ("nonsingular PPTSMC, RK4 (Python loop, Pinocchio)",
                              lambda s: run_ours(s, "python")),
        "opensmc": ("NFTSMC per joint + model torque, Simulator RK4",
                    lambda s: run_opensmc(case_of(s))),
        "roboticstoolbox loop": ("computed-torque PD (rne), RK4 on accel",
                                 lambda s: run_rtb_loop(case_of(s))),
        "roboticstoolbox fdyn": ("computed-torque PD (rne) in fdyn, SciPy RK45",
                                 lambda s: run_rtb_fdyn(case_of(s))),
    }
    short = dataclasses.replace(scenario, settings=dataclasses.replace(scenario.settings,
                                                                       duration=0.05))
    for _, run in runners.values():  # warm up: numba's cache, first calls
        run(short)
    best = {name: float("inf") for name in runners}
    results: dict[str, Run] = {}
    for _ in range(args.repeat):  # interleaved, so a neighbour's burst hits every library
        for name, (_, run) in runners.items():
            start = time.process_time()
            results[name] = run(scenario)
            best[name] = min(best[name], time.process_time() - start)
    ours_c, ours_p = best["uwrctl_pin compiled"], best["uwrctl_pin python"]
    print(f"\n{args.duration:g} s at {1e3 * case.dt:g} ms, CPU seconds (time.process_time), "
          f"best of {args.repeat}\n")
    print(f"| library | what runs | CPU [s] for {args.duration:g} s | / ours compiled "
          f"| / ours python | max abs(e) before the fault [rad] | max abs(e), last 1 s [rad] |")
    print("|---|---|---|---|---|---|---|")
    for name, (what, _) in runners.items():
        before, final, diverged = errors(results[name], case.onset, case.duration)
        if diverged:
            print(f"| {name} | {what} | diverged | - | - | {before:.2e} | {final:.2e} |")
            continue
        cpu = best[name]
        print(f"| {name} | {what} | {cpu:.3f} | {cpu / ours_c:.1f} | {cpu / ours_p:.2f} "
              f"| {before:.2e} | {final:.2e} |")
    packages = ("uwrctl_pin", "opensmc", "roboticstoolbox-python", "spatialmath-python", "pin",
                "numba", "numpy", "scipy")
    print("\nversions: " + ", ".join(f"{p} {version(p)}" for p in packages)
          + f", Python {platform.python_version()}")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load average {', '.join(f'{x:.1f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
