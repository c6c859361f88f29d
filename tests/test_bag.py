"""ROS 2 bags (``--bag``): read back by an independent reader, value for value.

The bag is written by rosbags (uwrctl_pin.results.bag) and read here by mcap-ros2-support
(``mcap_ros2.reader``: the ``mcap`` package's reader and its own CDR decoder, built from
the message definitions the file carries), so a wrong type, field or order shows.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")
mcap_ros2_reader = pytest.importorskip("mcap_ros2.reader")

REPO = Path(__file__).resolve().parents[1]


def read_bag(path: Path) -> dict[str, list]:
    """Every message of the bag by topic, in log order: (log_time_ns, schema, message)."""
    topics: dict[str, list] = defaultdict(list)
    for item in mcap_ros2_reader.read_ros2_messages(str(path)):
        assert item.channel.message_encoding == "cdr"
        assert item.schema.encoding == "ros2msg"
        assert item.publish_time_ns == item.log_time_ns
        topics[item.channel.topic].append((item.log_time_ns, item.schema.name, item.ros_msg))
    return dict(topics)


def expected_stamps(t: np.ndarray) -> list[int]:
    """Simulated time from 0 at the epoch, rounded to the nanosecond (docs/hardware.md)."""
    return [round(x * 1e9) for x in t.tolist()]


def field(messages: list, get) -> np.ndarray:
    return np.array([get(message) for _, _, message in messages], dtype=float)


def check_stamps(messages: list, t: np.ndarray, schema: str) -> None:
    stamps = expected_stamps(t)
    assert len(messages) == len(t)
    assert [log for log, _, _ in messages] == stamps
    assert {name for _, name, _ in messages} == {schema}
    header = [m.header if hasattr(m, "header") else m.transforms[0].header
              for _, _, m in messages]
    assert [h.stamp.sec * 1_000_000_000 + h.stamp.nanosec for h in header] == stamps


# The bag holds the same float64 numbers as trajectory.npz, serialized a second time (CDR
# float64 is IEEE 754 binary64, as numpy's), so every comparison below is exact equality.
def check_joints(topics: dict, t, names, q, v, effort, q_d, v_d, bound) -> None:
    for topic in ("/joint_states", "/reference", "/envelope"):
        check_stamps(topics[topic], t, "sensor_msgs/msg/JointState")
        assert all(list(m.name) == list(names) for _, _, m in topics[topic])
        assert all(m.header.frame_id == "" for _, _, m in topics[topic])
    states, reference, envelope = (topics[k] for k in ("/joint_states", "/reference",
                                                       "/envelope"))
    np.testing.assert_array_equal(field(states, lambda m: m.position), q)
    np.testing.assert_array_equal(field(states, lambda m: m.velocity), v)
    np.testing.assert_array_equal(field(states, lambda m: m.effort), effort)
    np.testing.assert_array_equal(field(reference, lambda m: m.position), q_d)
    np.testing.assert_array_equal(field(reference, lambda m: m.velocity), v_d)
    np.testing.assert_array_equal(field(envelope, lambda m: m.position), bound)
    assert all(len(m.effort) == 0 for _, _, m in reference)
    assert all(len(m.velocity) == 0 and len(m.effort) == 0 for _, _, m in envelope)


def check_wrench(messages: list, t: np.ndarray, force: np.ndarray) -> None:
    check_stamps(messages, t, "geometry_msgs/msg/WrenchStamped")
    assert all(m.header.frame_id == "world" for _, _, m in messages)
    wrench = [m.wrench for _, _, m in messages]
    np.testing.assert_array_equal([[w.force.x, w.force.y, w.force.z] for w in wrench], force)
    assert all((w.torque.x, w.torque.y, w.torque.z) == (0.0, 0.0, 0.0) for w in wrench)


def test_a_leg_runs_bag_holds_trajectory_npz(cli, tmp_path):
    # crab-walk: 300 ticks of a leg with a foot contact (its force is logged)
    status, out, err = cli("run", "crab-walk", "--duration", "0.3", "--quiet", "--no-figures",
                           "--bag", "--out", "run")
    assert status == 0, err
    folder = tmp_path / "run"
    assert "run.mcap" in out
    import json

    assert json.loads((folder / "manifest.json").read_text())["files"]["bag"] == "run.mcap"
    data = np.load(folder / "trajectory.npz")
    t = data["t"]
    assert len(t) == 300 and t[0] == 0.0
    topics = read_bag(folder / "run.mcap")
    check_joints(topics, t, data["joint_names"].tolist(), data["q"], data["v"],
                 data["tau_applied"], data["q_d"], data["v_d"], data["bound"])
    force = data["extra/contact_force"]
    assert force.shape == (300, 1, 3) and np.any(force != 0.0)
    check_wrench(topics["/contact/point_0"], t, force[:, 0, :])
    assert set(topics) == {"/joint_states", "/reference", "/envelope", "/contact/point_0"}


def test_a_robot_walks_bag_holds_trajectory_npz(cli, tmp_path):
    status, out, err = cli("walk", "crab-robot-walk", "--duration", "0.3", "--no-replay",
                           "--bag", "--out", "walk")
    assert status == 0, err
    folder = tmp_path / "walk"
    data = np.load(folder / "trajectory.npz")
    t, q, legs = data["t"], data["q"], data["legs"].tolist()
    assert len(t) > 20
    topics = read_bag(folder / "walk.mcap")
    assert set(topics) == {"/joint_states", "/reference", "/envelope", "/tf",
                           *(f"/contact/{leg}" for leg in legs)}
    check_joints(topics, t, data["joint_names"].tolist(), q[:, 7:], data["v"][:, 6:],
                 data["tau"], data["q_d"], data["v_d"], data["bound"])
    tf = topics["/tf"]
    check_stamps(tf, t, "tf2_msgs/msg/TFMessage")
    from uwrctl_pin.robot import crab_robot

    base = crab_robot().base_frame
    assert all(len(m.transforms) == 1 for _, _, m in tf)
    frames = [m.transforms[0] for _, _, m in tf]
    assert {(f.header.frame_id, f.child_frame_id) for f in frames} == {("world", base)}
    np.testing.assert_array_equal(
        [[f.transform.translation.x, f.transform.translation.y, f.transform.translation.z]
         for f in frames], q[:, 0:3])
    np.testing.assert_array_equal(  # pinocchio's quaternion order (x, y, z, w) is ROS's
        [[f.transform.rotation.x, f.transform.rotation.y, f.transform.rotation.z,
          f.transform.rotation.w] for f in frames], q[:, 3:7])
    force = data["foot_force"]
    assert np.any(force[:, :, 2] > 0.0)  # feet on the ground
    for i, leg in enumerate(legs):
        check_wrench(topics[f"/contact/{leg}"], t, force[:, i, :])


def test_an_interrupted_bag_leaves_no_file(tmp_path):
    from uwrctl_pin.results.bag import BagContent, write_bag

    n, p = 400, 2
    t = np.arange(n) * 1e-3
    rows = np.random.default_rng(1).normal(size=(n, p))

    class Trap(np.ndarray):  # the 300th foot force interrupts the write (Ctrl-C)
        def __getitem__(self, k):
            if isinstance(k, int) and k == 300:
                raise KeyboardInterrupt
            return super().__getitem__(k)

    force = np.zeros((n, 3)).view(Trap)
    content = BagContent(t=t, joint_names=("a", "b"), position=rows, velocity=rows,
                         effort=rows, q_d=rows, v_d=rows, bound=rows + 5.0,
                         contacts={"/contact/foot": force})
    with pytest.raises(KeyboardInterrupt):
        write_bag(content, tmp_path / "run.mcap")
    assert list(tmp_path.iterdir()) == []  # no bag, no temporary file or folder
    (tmp_path / "run.mcap").write_bytes(b"old")
    with pytest.raises(KeyboardInterrupt):
        write_bag(content, tmp_path / "run.mcap")
    assert [f.name for f in tmp_path.iterdir()] == ["run.mcap"]
    assert (tmp_path / "run.mcap").read_bytes() == b"old"  # its old self, not half a bag
    whole = write_bag(BagContent(t=t, joint_names=("a", "b"), position=rows, velocity=rows,
                                 effort=rows, q_d=rows, v_d=rows, bound=rows),
                      tmp_path / "run.mcap")
    assert len(read_bag(whole)["/joint_states"]) == n
    assert [f.name for f in tmp_path.iterdir()] == ["run.mcap"]


def test_topic_tokens_and_stamps():
    from uwrctl_pin.exceptions import InputError
    from uwrctl_pin.results.bag import stamps_ns, topic_token

    assert topic_token("L1") == "L1"
    assert topic_token("front left/foot") == "front_left_foot"
    assert topic_token("1") == "leg_1"
    assert topic_token("__") == "leg"
    assert stamps_ns(np.array([0.0, 1e-3, 1.5, 2.000000001])).tolist() == \
        [0, 1_000_000, 1_500_000_000, 2_000_000_001]
    with pytest.raises(InputError, match=">= 0"):
        stamps_ns(np.array([-1e-3, 0.0]))


BLOCK_ROSBAGS = textwrap.dedent("""
    import sys
    class _Blocker:
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] == "rosbags":
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
            return None
    sys.meta_path.insert(0, _Blocker())
""")


@pytest.mark.parametrize("argv", [
    ["run", "paper-4.1", "--duration", "0.1", "--quiet", "--bag", "--out", "OUT"],
    ["walk", "crab-robot-walk", "--duration", "0.1", "--no-replay", "--bag", "--out", "OUT"],
])
def test_bag_without_the_extra_is_one_line(tmp_path, argv):
    argv = [str(tmp_path / "out") if a == "OUT" else a for a in argv]
    code = BLOCK_ROSBAGS + f"from uwrctl_pin.cli import main\nsys.exit(main({argv!r}))\n"
    result = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True,
                            text=True, timeout=600)
    assert result.returncode == 2, result.stdout + result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("uwrctl: error: ROS 2 bags (--bag) need uwrctl_pin[bag]")
    assert "pip install 'uwrctl_pin[bag]'" in lines[0]
    assert not (tmp_path / "out").exists()  # refused before running: nothing written
