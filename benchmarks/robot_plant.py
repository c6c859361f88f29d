"""The whole-robot plant's step against MuJoCo's, same robot, same terrain, same dt.

Run: python benchmarks/robot_plant.py [--robot crab|solo12] [--steps 3000] [--dt 0.001]

Ours (:class:`uwrctl_pin.plants.robot_plant.RobotPlant`): seawater with a 0.5 m/s current
on every body (buoyancy, added mass, drag), every foot on a rough seabed (RMS 2 cm,
correlation length 0.3 m), RK4 (four stages, one compiled call per step). MuJoCo: the same
bodies and joints (an MJCF written from the Pinocchio model: free joint, hinges, one
sphere per foot, the seabed as a heightfield from ``Terrain.to_mujoco_hfield``), dry, its
default Euler integrator and also RK4. Both hold the stance with the same joint PD, computed
in Python each tick; only the step calls are timed, in CPU time of the thread
(``time.thread_time``: what a run costs, not the shared machine's preemptions), blocks of
100 steps of each engine in turn, the median of the block means.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin

from uwrctl_pin.effects.terrain import RoughSeabed, Terrain
from uwrctl_pin.effects.water.bodies import hydrodynamics_from_geometry
from uwrctl_pin.effects.water.effect import joint_tables
from uwrctl_pin.effects.water.medium import ConstantCurrent, Water
from uwrctl_pin.legs.robots import example_robot_data_share, example_robot_urdf
from uwrctl_pin.plants.robot_plant import RobotPlant, free_flyer_model

SOLO_FEET = [f"{leg}_FOOT" for leg in ("FL", "FR", "HL", "HR")]
SOLO_STANCE = [0.0, 0.8, -1.6, 0.0, 0.8, -1.6, 0.0, -0.8, 1.6, 0.0, -0.8, 1.6]


def mjcf(model: pin.Model, feet: list[str], radii: np.ndarray, terrain: Terrain, dt: float,
         mu: float, integrator: str) -> str:
    """An MJCF of the model's bodies and joints, a sphere per foot, the terrain's hfield."""
    jinfo, jconst = joint_tables(model)
    children: dict[int, list[int]] = {}
    for j in range(1, model.njoints):
        children.setdefault(int(model.parents[j]), []).append(j)
    foot_of: dict[int, list[tuple[str, np.ndarray]]] = {}
    for name, radius in zip(feet, radii, strict=True):
        frame = model.frames[model.getFrameId(name)]
        foot_of.setdefault(frame.parentJoint, []).append(
            (name, frame.placement.translation, max(float(radius), 0.005)))

    def body(j: int) -> str:
        placement = model.jointPlacements[j]
        quat = pin.Quaternion(placement.rotation).coeffs()  # x y z w
        inertia = model.inertias[j]
        rot = inertia.inertia
        parts = [f'<body name="{model.names[j]}" pos="{" ".join(map(str, placement.translation))}"'
                 f' quat="{quat[3]} {quat[0]} {quat[1]} {quat[2]}">',
                 f'<inertial pos="{" ".join(map(str, inertia.lever))}" mass="{inertia.mass}" '
                 f'fullinertia="{rot[0, 0]} {rot[1, 1]} {rot[2, 2]} {rot[0, 1]} {rot[0, 2]} '
                 f'{rot[1, 2]}"/>']
        if j == 1:
            parts.append('<freejoint name="root"/>')
        else:
            kind = "slide" if jinfo[j, 1] == 2 else "hinge"
            parts.append(f'<joint name="{model.names[j]}" type="{kind}" '
                         f'axis="{" ".join(map(str, jconst[j, 12:15]))}"/>')
        for name, point, radius in foot_of.get(j, []):
            parts.append(f'<geom name="{name}" type="sphere" size="{radius}" '
                         f'pos="{" ".join(map(str, point))}" friction="{mu} 0.005 0.0001"/>')
        parts += [body(c) for c in children.get(j, [])]
        parts.append("</body>")
        return "\n".join(parts)

    hf = terrain.to_mujoco_hfield()
    g = " ".join(map(str, model.gravity.linear))
    return (f'<mujoco><option timestep="{dt}" gravity="{g}" integrator="{integrator}"/>'
            f'<default><geom contype="1" conaffinity="1"/></default>'
            f"<asset>{hf.asset_xml()}</asset><worldbody>"
            f'{hf.geom_xml(friction=f"{mu} 0.005 0.0001")}'
            f"{body(1)}</worldbody></mujoco>")


def above_terrain(model: pin.Model, q: np.ndarray, terrain: Terrain, feet: list[str],
                  radii: np.ndarray) -> np.ndarray:
    """q raised or lowered so that its feet are 1 mm or more above the terrain below them."""
    q = q.copy()
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    lift = max(float(terrain.height(*data.oMf[model.getFrameId(f)].translation[:2]))
               - (data.oMf[model.getFrameId(f)].translation[2] - r)
               for f, r in zip(feet, radii, strict=True))
    q[2] += lift + 1e-3
    return q


def robot_setup(name: str, water: Water):
    """(model, feet, foot radii, water records, standing q) of the benchmark's robot."""
    if name == "crab":
        from uwrctl_pin.robot.bundled import crab_robot

        robot = crab_robot()
        feet = [robot.legs[n].foot for n in robot.legs]
        radii = np.array([robot.foot_radius(n) for n in robot.legs])
        records = hydrodynamics_from_geometry(robot.model, robot.collision_model)
        return robot.model, feet, radii, records, robot.standing_configuration()
    path, _ = example_robot_urdf(name)
    model, geometry = free_flyer_model(path, [example_robot_data_share()])
    records = hydrodynamics_from_geometry(model, geometry)
    # The meshes' volumes make solo12 float; scaled so that it sinks with a submerged
    # weight of 40 % of its dry weight (the crab robot's is 34 %).
    mass = sum(inertia.mass for inertia in model.inertias[1:])
    scale = 0.6 * mass / (water.density * sum(r.volume for r in records))
    for record in records:
        record.volume *= scale
    q = pin.neutral(model)
    q[7:] = SOLO_STANCE
    return model, SOLO_FEET, np.zeros(len(SOLO_FEET)), records, q


class Runner:
    """One engine under a joint PD, stepped block by block; the step calls timed."""

    def __init__(self, step, read, q_ref, gains, dt: float) -> None:
        self.step, self.read, self.q_ref, self.gains, self.dt = step, read, q_ref, gains, dt
        self.k = 0
        self.times: list[float] = []

    def block(self, n: int) -> None:
        kp, kd = self.gains
        acc = 0.0
        for _ in range(n):
            q, v = self.read()
            tau = kp * (self.q_ref - q) - kd * v
            t0 = time.thread_time()
            self.step(self.k * self.dt, tau)
            acc += time.thread_time() - t0
            self.k += 1
        self.times.append(acc / n)

    def median_us(self) -> float:
        return 1e6 * float(np.median(self.times))


def interleaved(runners: dict[str, Runner], steps: int, block: int = 100) -> None:
    """Blocks of each engine in turn, so that the machine's load falls on all alike."""
    for _ in range(max(1, steps // block)):
        for runner in runners.values():
            runner.block(block)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="crab", choices=["crab", "solo12"])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--dt", type=float, default=1e-3)
    args = parser.parse_args()
    import mujoco

    terrain = RoughSeabed(0.02, 0.3, seed=1, extent=6.0, resolution=0.05)
    water = Water(1025.0, ConstantCurrent((0.5, 0.0, 0.0)))
    model, feet, radii, records, q_stand = robot_setup(args.robot, water)
    ours = RobotPlant(model, feet, terrain=terrain, water=water, records=records,
                      foot_radius=radii)
    q0 = above_terrain(model, q_stand, terrain, feet, radii)
    ours.reset(0.0, q0, np.zeros(model.nv))
    q_ref = q0[7:].copy()
    gains = (400.0, 8.0) if args.robot == "crab" else (5.0, 0.2)
    ours.step(0.0, np.zeros(ours.p), args.dt)  # compile (numba's cache) outside the timing
    ours.reset(0.0, q0, np.zeros(model.nv))
    runners = {"ours (seawater + current, rough seabed, RK4)": Runner(
        lambda t, tau: ours.step(t, tau, args.dt), lambda: (ours.joint_q, ours.joint_v),
        q_ref, gains, args.dt)}
    mj_data = {}
    for integrator in ("Euler", "RK4"):
        m = mujoco.MjModel.from_xml_string(mjcf(model, feet, radii, terrain, args.dt,
                                                ours.contact.mu, integrator))
        d = mujoco.MjData(m)
        # MuJoCo's free joint: position, quaternion (w x y z), world linear velocity.
        d.qpos[:3], d.qpos[3:7] = q0[:3], [q0[6], q0[3], q0[4], q0[5]]
        d.qpos[7:] = q0[7:]
        mujoco.mj_forward(m, d)
        mj_data[integrator] = d

        def mj_step(t, tau, m=m, d=d):
            d.qfrc_applied[6:] = tau
            mujoco.mj_step(m, d)

        runners[f"MuJoCo {integrator} (dry, hfield)"] = Runner(
            mj_step, lambda d=d: (d.qpos[7:].copy(), d.qvel[6:].copy()), q_ref, gains, args.dt)
    interleaved(runners, args.steps)
    ours_us = runners["ours (seawater + current, rough seabed, RK4)"].median_us()
    in_contact = int(np.sum(ours.signals()["contact_normal_force"] > 0))
    print(f"{args.robot}: nv = {model.nv}, {len(feet)} feet, {len(ours.records)} wet bodies, "
          f"dt = {args.dt} s, {args.steps} steps; at the end: feet in contact {in_contact} "
          f"(ours), contacts {mj_data['Euler'].ncon} (MuJoCo Euler), base height "
          f"{ours.q[2]:.3f} m (ours) {mj_data['Euler'].qpos[2]:.3f} m (MuJoCo)")
    for name, runner in runners.items():
        us = runner.median_us()
        print(f"  {name:<48} {us:8.1f} us/step   ours/this = {ours_us / us:5.2f}")


if __name__ == "__main__":
    main()
