"""Walking on MuJoCo's contact against the compliant seabed (for docs/plants.md).

Run (after the walking branch merged): python benchmarks/mujoco_contact_compare.py
[SCENARIO] [--duration S] [--radius M] [--integrator NAME] [--figure PNG]

The scenario (default ``crab-walk``) must have a ``[contact]`` section: its seabed contact
effect (named ``contact``: frames ``points``, a ``seabed`` with ``height``, ``normal`` and a
treadmill ``velocity``, a law with friction ``mu``) is what the Pinocchio plant uses. The
MuJoCo twin is the same scenario with a ``[plant]`` section: engine ``mujoco``, MuJoCo's
own contact between the seabed plane and a sphere of ``radius`` centred on the first
contact point, the plane lowered by ``radius`` so that both grounds start pushing when the
foot point reaches the seabed, the treadmill as the plane's surface velocity, the same
friction coefficient; every other effect (the rig's slider, water) stays. Both runs print
the normal-force profile's statistics, the tracking metrics and the relative differences.
"""

import argparse
import dataclasses

import numpy as np

import uwrctl_pin as u
from uwrctl_pin.plants.mujoco import FootContact
from uwrctl_pin.scenario.sections.plant import PlantSpec
from uwrctl_pin.scenario.world import build_plant


def mujoco_twin(scenario: u.Scenario, radius: float, integrator: str):
    """(The scenario on MuJoCo's contact, the compliant contact effect it replaces)."""
    leg = scenario.build_leg()
    plant = build_plant(scenario.world, leg, scenario.settings)
    contacts = [e for e in getattr(plant, "effects", ()) if e.name == "contact"]
    if not contacts:
        raise SystemExit(f"scenario '{scenario.name}' has no seabed contact effect "
                         f"(a [contact] section)")
    contact = contacts[0]
    seabed = contact.seabed
    gravity = np.asarray(leg.gravity, dtype=float)
    up = -gravity / np.linalg.norm(gravity)
    normal = np.asarray(seabed.normal, dtype=float)
    if abs(normal @ up - 1.0) > 1e-9:
        raise SystemExit("MuJoCo's seabed is normal to gravity; this seabed is tilted")
    spec = PlantSpec(
        "mujoco", integrator, seabed=float(seabed.height) - radius,
        foot=FootContact(contact.points[0], radius=radius, friction=contact.model.mu),
        seabed_velocity=tuple(seabed.velocity), replace_effects=("contact",))
    return dataclasses.replace(scenario, world={**scenario.world, "plant": spec}), contact


def profile(force: np.ndarray, dt: float) -> dict[str, float]:
    """Statistics of a normal-force time series [N]."""
    on = force > 1e-6
    return {"peak [N]": float(force.max()), "mean in contact [N]":
            float(force[on].mean()) if on.any() else 0.0,
            "contact fraction": float(on.mean()),
            "impulse per s [N s/s]": float(force.sum() * dt / (len(force) * dt))}


def main() -> None:
    """Run both plants and print the comparison as Markdown."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="crab-walk")
    parser.add_argument("--duration", type=float, default=None, help="simulated time [s]")
    parser.add_argument("--radius", type=float, default=0.005, help="foot sphere [m]")
    parser.add_argument("--integrator", default="implicitfast",
                        choices=["euler", "implicitfast", "implicit", "rk4"])
    parser.add_argument("--figure", help="write the two force profiles to this PNG")
    args = parser.parse_args()
    scenario = u.load_scenario(args.scenario)
    twin, contact = mujoco_twin(scenario, args.radius, args.integrator)
    up = -scenario.build_leg().gravity / np.linalg.norm(scenario.build_leg().gravity)
    compliant = u.run_scenario(scenario, duration=args.duration)
    mujoco = u.run_scenario(twin, duration=args.duration)
    n = min(len(compliant.t), len(mujoco.t))
    f_compliant = compliant.extras["contact_normal_force"][:n, 0]
    f_mujoco = mujoco.extras["mujoco_contact_force"][:n] @ up
    dt = compliant.dt
    rows = {"compliant (Hunt-Crossley, Pinocchio RK4)": (compliant, f_compliant),
            f"MuJoCo soft contact ({args.integrator})": (mujoco, f_mujoco)}
    print(f"# {scenario.name}: {n * dt:g} s, foot '{contact.points[0]}', "
          f"MuJoCo sphere r = {args.radius} m\n")
    keys = list(profile(f_compliant, dt)) + ["E1", "E2", "bound kept"]
    print("| plant | " + " | ".join(keys) + " |")
    print("|---" * (len(keys) + 1) + "|")
    for label, (result, force) in rows.items():
        stats = profile(force, dt)
        m = result.metrics
        print(f"| {label} | " + " | ".join(f"{stats[k]:.4g}" for k in stats)
              + f" | {m['E1']:.4g} | {m['E2']:.4g} | "
              f"{m['completed'] and not m['bound_violated']} |")
    rms = float(np.sqrt(np.mean((f_mujoco - f_compliant) ** 2)))
    print(f"\nRMS difference of the normal-force profiles: {rms:.4g} N "
          f"({rms / max(f_compliant.max(), 1e-12):.3g} of the compliant peak); "
          f"correlation {np.corrcoef(f_compliant, f_mujoco)[0, 1]:.4f}")
    if args.figure:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(8, 3))
        for label, (_, force) in rows.items():
            ax.plot(compliant.t[:n], force, label=label, lw=0.8)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("normal force [N]")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(args.figure, dpi=120)
        print(f"wrote {args.figure}")


if __name__ == "__main__":
    main()
