"""The numbers of docs/plants.md: MuJoCo against the Pinocchio plant.

Run: python benchmarks/plants_crosscheck.py [--quick]

1. Open loop: one recorded torque sequence replayed on both plants (RK4 on both, same dt,
   no contact), max |q_mujoco - q_pinocchio| over 2 s, per leg and dt; and each engine's
   error against a fine-step solution (RK4: order 4; MuJoCo's Euler: order 1).
2. The cost of one plant step on each engine.
3. Closed loop: paper-4.1 and paper-4.3 (20 s) with both PPTSMC on each plant: bound kept,
   E1, E2, T0, and the relative difference of Table 2's rows.
"""

import argparse
import time

import numpy as np

import uwrctl_pin as u
from uwrctl_pin.plants.mujoco import MujocoPlant
from uwrctl_pin.plants.pinocchio import PinocchioPlant
from uwrctl_pin.scenario.sections.plant import PlantSpec


def legs() -> dict[str, u.Leg]:
    """The cross-check's legs."""
    return {
        "uwr_leg_2link (paper)": u.paper_leg(),
        "uwr_leg_3link (crab)": u.bundled_leg("uwr_leg_3link"),
        "ur5 (p = 6)": u.example_robot_leg("ur5", geometry=False),
        "panda (p = 7, damping, locked fingers)": u.example_robot_leg("panda", geometry=False),
        "solo12 FL (9 joints locked)": u.example_robot_leg("solo12", geometry=False),
        "double_pendulum_continuous": u.example_robot_leg("double_pendulum_continuous",
                                                          geometry=False),
    }


def torque_sequence(leg: u.Leg, hold: float, duration: float, seed: int = 1):
    """(q0, torques held over ``hold`` each): PD + gravity around a sinusoid, recorded once."""
    rng = np.random.default_rng(seed)
    q0 = rng.uniform(-0.5, 0.5, leg.p)
    plant = PinocchioPlant(leg)
    plant.reset(0.0, q0, np.zeros(leg.p))
    diag = np.diag(leg.mass_matrix(q0))
    out = np.empty((int(round(duration / hold)), leg.p))
    for k in range(out.shape[0]):
        t = k * hold
        target = q0 + 0.3 * np.sin(2.0 * t + np.arange(leg.p))
        out[k] = leg.gravity_torque(plant.q) + 100 * diag * (target - plant.q) - 20 * diag * plant.v
        plant.step(t, out[k], hold)
    return q0, out


def replay(plant, q0, torques, hold: float, dt: float) -> np.ndarray:
    """Joint positions at the hold instants when ``torques`` are replayed with step dt."""
    per = int(round(hold / dt))
    plant.reset(0.0, q0, np.zeros(len(q0)))
    q = np.empty((len(torques), len(q0)))
    for k, tau in enumerate(torques):
        for i in range(per):
            plant.step(k * hold + i * dt, tau, dt)
        q[k] = plant.q
    return q


def pinocchio_plant(leg: u.Leg) -> PinocchioPlant:
    """RK4 on Pinocchio with the URDF's joint damping, as MuJoCo has it."""
    return PinocchioPlant(leg)  # the URDF's damping is the default plant's


def open_loop(duration: float = 2.0) -> None:
    """Part 1."""
    print("## Open loop, RK4 on both, same dt, 2 s: max |q_mj - q_pin| [rad]\n")
    print("| leg | p | dt = 1 ms | dt = 0.5 ms | MuJoCo Euler, 1 ms |")
    print("|---|---|---|---|---|")
    for name, leg in legs().items():
        q0, torques = torque_sequence(leg, 1e-3, duration)
        row = []
        for dt, integrator in ((1e-3, "rk4"), (5e-4, "rk4"), (1e-3, "euler")):
            q_pin = replay(pinocchio_plant(leg), q0, torques, 1e-3, dt)
            q_mj = replay(MujocoPlant(leg, integrator=integrator), q0, torques, 1e-3, dt)
            row.append(np.max(np.abs(q_mj - q_pin)))
        print(f"| {name} | {leg.p} | {row[0]:.1e} | {row[1]:.1e} | {row[2]:.1e} |")
    print("\n## Order: error against Pinocchio RK4 at dt/16 (paper leg, torques held 8 ms)\n")
    print("| dt [ms] | Pinocchio RK4 | MuJoCo RK4 | MuJoCo Euler | MuJoCo implicitfast |")
    print("|---|---|---|---|---|")
    leg = u.paper_leg()
    hold = 8e-3
    q0, torques = torque_sequence(leg, hold, duration)
    previous = None
    for dt in (8e-3, 4e-3, 2e-3, 1e-3):
        truth = replay(pinocchio_plant(leg), q0, torques, hold, dt / 16)
        errors = [np.max(np.abs(replay(plant, q0, torques, hold, dt) - truth)) for plant in (
            pinocchio_plant(leg), MujocoPlant(leg), MujocoPlant(leg, integrator="euler"),
            MujocoPlant(leg, integrator="implicitfast"))]
        ratio = "" if previous is None else " (/" + ", /".join(
            f"{p / e:.1f}" for p, e in zip(previous, errors, strict=True)) + ")"
        print(f"| {dt * 1e3:g} | " + " | ".join(f"{e:.2e}" for e in errors) + f" |{ratio}")
        previous = errors


def closed_loop(duration: float) -> None:
    """Part 3."""
    print(f"\n## Closed loop, {duration:g} s, both PPTSMC\n")
    print("| scenario | controller | plant | bound kept | E1 | E2 | T0 [s] | wall [s] |")
    print("|---|---|---|---|---|---|---|---|")
    rows = {}
    for scenario_name in ("paper-4.1", "paper-4.3"):
        base = u.load_scenario(scenario_name)
        for controller in ("nonsingular", "integral"):
            for label, spec in (("pinocchio-rk4", None),
                                ("mujoco-rk4", PlantSpec("mujoco", "rk4")),
                                ("mujoco-euler", PlantSpec("mujoco", "euler"))):
                scenario = base if spec is None else u.Scenario(**{
                    **base.__dict__, "world": {**base.world, "plant": spec}})
                started = time.perf_counter()
                result = u.run_scenario(scenario, controller=controller, duration=duration)
                m = result.metrics
                rows[scenario_name, controller, label] = m
                print(f"| {scenario_name} | {controller} | {label} | "
                      f"{m['completed'] and not m['bound_violated']} | {m['E1']:.5g} | "
                      f"{m['E2']:.5g} | {m['T0']:.4g} | {time.perf_counter() - started:.1f} |")
    print("\n## Table 2 (paper-4.3) PPTSMC rows: MuJoCo relative to the Pinocchio plant\n")
    print("| controller | plant | E1 | E2 | T0 |")
    print("|---|---|---|---|---|")
    for controller in ("nonsingular", "integral"):
        ref = rows["paper-4.3", controller, "pinocchio-rk4"]
        for label in ("mujoco-rk4", "mujoco-euler"):
            m = rows["paper-4.3", controller, label]
            print(f"| {controller} | {label} | " + " | ".join(
                f"{(m[k] - ref[k]) / ref[k]:+.2e}" for k in ("E1", "E2", "T0")) + " |")


def step_cost(repeats: int = 3, ticks: int = 2000) -> None:
    """Part 2: wall time of one plant step (1 ms, no effects), best of ``repeats``."""
    print("\n## Cost of one 1 ms plant step [us] (best of 3 x 2000 steps)\n")
    print("| leg | p | pinocchio-rk4 | mujoco-rk4 | mujoco-euler |")
    print("|---|---|---|---|---|")
    for name, leg in legs().items():
        q0, torques = torque_sequence(leg, 1e-3, ticks * 1e-3)
        row = []
        for plant in (PinocchioPlant(leg), MujocoPlant(leg), MujocoPlant(leg, integrator="euler")):
            best = np.inf
            for _ in range(repeats):
                plant.reset(0.0, q0, np.zeros(leg.p))
                started = time.perf_counter()
                for k, tau in enumerate(torques):
                    plant.step(k * 1e-3, tau, 1e-3)
                best = min(best, (time.perf_counter() - started) / ticks)
            row.append(best * 1e6)
        print(f"| {name} | {leg.p} | " + " | ".join(f"{x:.1f}" for x in row) + " |")


def main() -> None:
    """Print the tables of docs/plants.md."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="closed loop over 12 s only")
    args = parser.parse_args()
    print(f"MuJoCo {u.plants.mujoco.require_mujoco().__version__}\n")
    open_loop()
    step_cost()
    closed_loop(12.0 if args.quick else 20.0)


if __name__ == "__main__":
    main()
