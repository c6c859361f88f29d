"""The default run of a leg nobody tuned for (issue 32, item 3; docs/legs.md).

Random serial chains written as a new user would (2 to 12 revolute joints, links 0.05-0.3 m
and 0.1-2 kg, axes cycling y, z, x, effort 500 N m, no friction) keep their envelope under
both PPTSMC with the defaults. The seeds are drawn here, not picked: a failure prints its
seed, which reproduces it.
"""

import subprocess
import sys

import numpy as np
import pytest

import uwrctl_pin as u
from uwrctl_pin.scenario import generic
from uwrctl_pin.scenario.spec import Scenario, run_scenario


def chain_urdf(n: int, seed: int, along: str = "x", effort: float = 500.0) -> str:
    """A serial chain as a new user writes it: boxes of inertia by hand, links along x or -z."""
    rng = np.random.default_rng(seed)
    lengths, masses = rng.uniform(0.05, 0.3, n), rng.uniform(0.1, 2.0, n)
    lines = [f'<robot name="chain{n}_{seed}">', '<link name="base"/>']
    parent, offset = "base", 0.0
    for k in range(n):
        length, mass, r = lengths[k], masses[k], 0.02
        across, spin = mass * (3 * r * r + length * length) / 12, mass * r * r / 2
        if along == "x":
            com, inertia, origin = (f"{length / 2} 0 0", f'ixx="{spin}" iyy="{across}" '
                                    f'izz="{across}"', f"{offset} 0 0")
        else:
            com, inertia, origin = (f"0 0 {-length / 2}", f'ixx="{across}" iyy="{across}" '
                                    f'izz="{spin}"', f"0 0 {-offset}")
        axis = {"y": "0 1 0", "z": "0 0 1", "x": "1 0 0"}["yzx"[k % 3]]
        lines += [f'<link name="l{k}"><inertial><origin xyz="{com}"/><mass value="{mass}"/>'
                  f'<inertia {inertia} ixy="0" ixz="0" iyz="0"/></inertial></link>',
                  f'<joint name="j{k}" type="revolute"><parent link="{parent}"/>'
                  f'<child link="l{k}"/><origin xyz="{origin}"/><axis xyz="{axis}"/>'
                  f'<limit lower="-3.14159" upper="3.14159" effort="{effort}" '
                  f'velocity="20"/></joint>']
        parent, offset = f"l{k}", length
    return "\n".join(lines + ["</robot>"])


def _kept(leg, controller, duration=8.0):
    result = run_scenario(Scenario.for_leg(leg, duration=duration, controller=controller))
    lost = [(e.time, e.joint) for e in result.events if e.kind == "tracking_lost"]
    return result.metrics["completed"] and not result.metrics["bound_violated"], lost


def _matrix(seeds_per_p, alongs):
    entropy = np.random.SeedSequence().entropy  # drawn, printed on failure
    rng = np.random.default_rng(entropy)
    failures = []
    for n in range(2, 13):
        for _ in range(seeds_per_p):
            seed = int(rng.integers(2**31))
            for along in alongs:
                leg = u.load_leg(chain_urdf(n, seed, along))
                for controller in ("nonsingular", "integral"):
                    kept, lost = _kept(leg, controller)
                    if not kept:
                        failures.append(f"chain_urdf({n}, {seed}, {along!r}) {controller}: "
                                        f"lost {lost}")
    assert not failures, f"(entropy {entropy})\n" + "\n".join(failures)


def test_random_chains_p2_to_12_keep_their_envelope_with_the_defaults():
    _matrix(1, ("x",))


@pytest.mark.slow
def test_random_chains_many_seeds_both_directions(request):
    # The suite runs `slow` tests by default; this matrix (220 runs) only with -m slow.
    if "slow" not in (request.config.getoption("markexpr") or ""):
        pytest.skip("the larger matrix of random chains runs with -m slow (220 runs)")
    _matrix(5, ("x", "z"))


def test_the_paper_leg_keeps_the_paper_fault_and_reference_whole():
    leg = u.paper_leg()
    scenario = Scenario.for_leg(leg, duration=8.0)
    (fault,) = scenario.faults
    assert fault.effectiveness == 0.6
    np.testing.assert_allclose(fault.bias, 0.2 * np.abs(leg.gravity_torque(
        generic.posture_of(leg))), rtol=1e-15)
    assert "; " not in scenario.description  # no note: nothing shrunk
    assert generic.fault_acceleration(leg, scenario.reference, 8.0, 0.6,
                                      np.asarray(fault.bias)).max() < 10.0


def _spinning_link():
    # One link about the vertical axis: no gravity torque, constant inertia I, no Coriolis.
    return u.load_leg("""<robot name="spin"><link name="base"/>
      <link name="arm"><inertial><origin xyz="0.1 0 0"/><mass value="2.0"/>
      <inertia ixx="0.001" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="yaw" type="revolute"><parent link="base"/><child link="arm"/>
      <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="500" velocity="10"/></joint>
      </robot>""")


def test_fault_and_sampling_accelerations_against_closed_form():
    leg = _spinning_link()
    inertia = 0.01 + 2.0 * 0.1**2  # about the joint: I_com + m d^2
    amplitude, w = 0.25, 2.0
    reference = u.sim.references.SinusoidReference([amplitude], [w], [0.0], [0.0], p=1)
    samples = generic._reference_samples(reference, 10.0)
    accelerations = amplitude * w**2 * np.abs(np.sin(w * samples))
    # (1 - rho) I qdd_d + tau_b, through 1 / I.
    got = generic.fault_acceleration(leg, reference, 10.0, 0.6, np.array([0.3]))
    np.testing.assert_allclose(got, 0.4 * accelerations.max() + 0.3 / inertia, rtol=1e-9)
    # A held torque I qdd_d(t) leaves qdd_d(t) - qdd_d(t + dt), at most 2 A w^2 sin(w dt / 2).
    dt = 1e-2
    expected = max(abs(amplitude * w**2 * (np.sin(w * (t + dt)) - np.sin(w * t)))
                   for t in samples)
    assert generic.sampling_acceleration(leg, reference, 10.0, dt) == pytest.approx(
        expected, rel=1e-9)
    assert expected <= 2 * amplitude * w**2 * np.sin(w * dt / 2) + 1e-15


def test_fault_scale_is_min_one_limit_over_worst():
    assert generic.fault_scale(np.array([5.0, 10.0]), 20.0) == 1.0
    assert generic.fault_scale(np.array([5.0, 80.0]), 20.0) == 0.25
    with pytest.raises(u.ParameterError, match="max_fault_acceleration"):
        generic.generic_fields(u.paper_leg(), max_fault_acceleration=0.0)


def test_a_shrunk_default_says_so_and_a_users_fault_is_kept(tmp_path):
    leg = u.load_leg(chain_urdf(10, 1))
    scenario = Scenario.for_leg(leg, duration=8.0)
    (fault,) = scenario.faults
    assert fault.effectiveness > 0.6 and "the fault is" in scenario.description
    whole = Scenario.for_leg(leg, duration=8.0, max_fault_acceleration=np.inf,
                             max_sampling_acceleration=np.inf)
    assert whole.faults[0].effectiveness == 0.6
    urdf = tmp_path / "chain.urdf"
    urdf.write_text(chain_urdf(10, 1, effort=5.0))
    out = subprocess.run([sys.executable, "-m", "uwrctl_pin.cli", "run", "--urdf", str(urdf),
                          "--duration", "0.05", "--out", str(tmp_path / "run")],
                         capture_output=True, text=True)
    assert "uwrctl: note: the fault is" in out.stderr
    # effort 5 N m cannot hold this arm under the fault: named before the run
    assert "uwrctl: warning: joint 'j0' needs" in out.stderr
    assert "above its effort limit 5 N m" in out.stderr
    # The user's own fault is not shrunk.
    mine = generic.generic_fields(leg, duration=8.0, effectiveness=0.5)
    assert mine["faults"][0].effectiveness == 0.5


def test_joints_without_a_range_are_said_to_be_held_still():
    # example-robot-data's double_pendulum has lower = upper = 0 on both joints
    leg = u.example_robot_leg("double_pendulum", geometry=False)
    scenario = Scenario.for_leg(leg, duration=2.0)
    assert np.all(scenario.reference.amplitude == 0.0)
    assert "have no range in the model" in scenario.description
    assert all(name in scenario.description for name in leg.joint_names)
