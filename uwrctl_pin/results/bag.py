"""ROS 2 bags of a run or a walk: one MCAP file with ROS 2's own message types.

``uwrctl run --bag`` writes ``run.mcap`` and ``uwrctl walk --bag`` ``walk.mcap`` beside
``trajectory.npz``: the same float64 samples, serialized as ROS 2 messages (CDR) by
`rosbags <https://gitlab.com/ternaris/rosbags>`_ (the ``[bag]`` extra), one message per
topic and logged row:

=========================  =================================  ==============================
topic                      type                               content
=========================  =================================  ==============================
``/joint_states``          ``sensor_msgs/msg/JointState``     names, position, velocity,
                                                              effort (the torque reaching the
                                                              joints)
``/reference``             ``sensor_msgs/msg/JointState``     q_d as position, v_d as velocity
``/envelope``              ``sensor_msgs/msg/JointState``     the envelope a_i(t) of each
                                                              joint's error as position
``/tf``                    ``tf2_msgs/msg/TFMessage``         a robot's floating base: world
                                                              -> its root link
``/contact/<leg>``         ``geometry_msgs/msg/WrenchStamped`` a robot foot's world contact
                                                              force (torque zero), frame world
``/contact/point_<i>``     ``geometry_msgs/msg/WrenchStamped`` a leg run's contact points'
                                                              forces, when the plant logs them
=========================  =================================  ==============================

The envelope is a ``JointState`` rather than a ``std_msgs/msg/Float64MultiArray``: it is
stamped and names its joints, so PlotJuggler plots ``/envelope/<joint>/position`` beside
``/joint_states/<joint>/position`` and ``ros2 bag play`` replays it in step.

Time: simulated time with t = 0 s at the Unix epoch (1970-01-01 00:00:00 UTC); each
message's ``header.stamp`` and its log time in the bag are ``t`` rounded to the nanosecond
(:func:`stamps_ns`). The message types and their hashes are those of ROS 2 Jazzy
(:data:`DISTRO`); these standard messages are the same in Humble, Jazzy and Kilted.

The file is written atomically (:func:`~uwrctl_pin.files.atomic_path`): a temporary bag in
a hidden folder beside it, renamed onto the target when whole, so an interrupted write
leaves no half file.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import InputError
from ..extras import Extra, require
from ..files import atomic_path
from ..interrupts import deferred_signals

__all__ = ["BAG_RUN", "BAG_WALK", "DISTRO", "BagContent", "bag_content", "stamps_ns",
           "topic_token", "write_bag"]

#: File names of the bag in a run folder and in a walk folder.
BAG_RUN, BAG_WALK = "run.mcap", "walk.mcap"
#: The rosbags type store whose message definitions the bag carries.
DISTRO = "ros2_jazzy"
#: The frame of the world (the parent of a robot's base in ``/tf``, the contact forces').
WORLD_FRAME = "world"


@dataclass(frozen=True)
class BagContent:
    """What goes into a bag: arrays of n rows, in the run's joint and foot order.

    Attributes:
        t: Sample times (n,) [s].
        joint_names: The joints, in the arrays' column order.
        position, velocity, effort: Measured joint state (n, p); effort is the torque
            reaching the joints [N m].
        q_d, v_d: References (n, p).
        bound: The envelope a_i(t) (n, p).
        base: A floating base's pose (n, 7): position, quaternion (x, y, z, w); or None.
        base_frame: The child frame of ``/tf`` (the robot's root link).
        contacts: Contact forces (n, 3) [N, world] by topic (``/contact/L1``).
        custom_data: Strings for the bag's metadata (what ran).
    """

    t: np.ndarray
    joint_names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    q_d: np.ndarray
    v_d: np.ndarray
    bound: np.ndarray
    base: np.ndarray | None = None
    base_frame: str = "base"
    contacts: dict[str, np.ndarray] = field(default_factory=dict)
    custom_data: dict[str, str] = field(default_factory=dict)


_NOT_NAME = re.compile(r"[^A-Za-z0-9_]+")


def topic_token(name: str, default: str = "leg") -> str:
    """``name`` as one ROS 2 name token: letters, digits and single underscores.

    No digit first: ``"L1"`` stays, ``"front left"`` becomes ``front_left``, ``"1"``
    ``leg_1``.
    """
    token = re.sub(r"_{2,}", "_", _NOT_NAME.sub("_", str(name))).strip("_")
    if not token:
        return default
    return f"{default}_{token}" if token[0].isdigit() else token


def _contact_topics(names: list[str]) -> list[str]:
    """``/contact/<token>`` per name, made unique (``L1``, ``L1_2`` for a clash)."""
    topics: list[str] = []
    for name in names:
        token, n = topic_token(name), 2
        topic = f"/contact/{token}"
        while topic in topics:
            topic, n = f"/contact/{token}_{n}", n + 1
        topics.append(topic)
    return topics


def _robot_joint_positions(robot: Any, q: np.ndarray) -> np.ndarray:
    """Joint angles (n, nj) from floating configurations.

    ``q[:, 7:]`` when every joint has one coordinate, else a continuous joint's (cos, sin)
    read as its angle.
    """
    model = robot.model
    if q.shape[1] == len(robot.joint_names) + 7:
        return q[:, 7:]
    columns = []
    for j in range(2, model.njoints):
        joint = model.joints[j]
        i = joint.idx_q
        columns.append(np.arctan2(q[:, i + 1], q[:, i]) if joint.nq == 2 else q[:, i])
    return np.stack(columns, axis=1)


def bag_content(source: Any) -> BagContent:
    """The topics' data of a run.

    Of a leg run (a ``SimulationResult``) or a robot walk (a ``RobotRun``, or the
    ``WalkOutcome`` holding it).
    """
    source = getattr(source, "run", source)  # a WalkOutcome: its RobotRun
    if hasattr(source, "foot_force"):  # a robot walk
        robot = source.robot
        joints = len(robot.joint_names)
        forces = np.asarray(source.foot_force)
        topics = _contact_topics(list(source.legs))
        return BagContent(
            t=source.t, joint_names=tuple(robot.joint_names),
            position=_robot_joint_positions(robot, source.q), velocity=source.v[:, 6:],
            effort=source.tau, q_d=source.q_d, v_d=source.v_d, bound=source.bound,
            base=source.q[:, :7], base_frame=str(robot.base_frame),
            contacts={topic: forces[:, k, :] for k, topic in enumerate(topics)},
            custom_data={"uwrctl.source": "uwrctl walk", "uwrctl.robot": str(robot.name),
                         "uwrctl.legs": ",".join(source.legs),
                         "uwrctl.joints": str(joints)})
    contacts: dict[str, np.ndarray] = {}
    force = source.extras.get("contact_force")
    if force is not None:
        force = np.asarray(force)
        if force.ndim == 2:
            force = force[:, None, :]
        contacts = {f"/contact/point_{i}": force[:, i, :] for i in range(force.shape[1])}
    info = source.info
    controller = info.get("controller", {})
    return BagContent(
        t=source.t, joint_names=tuple(source.joint_names), position=source.q,
        velocity=source.v, effort=source.tau_applied, q_d=source.q_d, v_d=source.v_d,
        bound=source.bound, contacts=contacts,
        custom_data={"uwrctl.source": "uwrctl run",
                     "uwrctl.scenario": str(info.get("scenario", "")),
                     "uwrctl.leg": str(info.get("leg", "")),
                     "uwrctl.controller": str(controller.get("controller", "")
                                              if isinstance(controller, dict) else controller)})


def stamps_ns(t: np.ndarray) -> np.ndarray:
    """Simulated times [s] as int64 nanoseconds since the epoch (t = 0 s at 1970-01-01).

    Raises:
        InputError: A time is negative or not finite (no ROS time for it).
    """
    t = np.asarray(t, dtype=float)
    if not np.all(np.isfinite(t)) or np.any(t < 0):
        raise InputError("a bag's times must be finite and >= 0 s (simulated time from 0)")
    return np.rint(t * 1e9).astype(np.int64)


def _check(content: BagContent) -> None:
    n, p = len(content.t), len(content.joint_names)
    for name in ("position", "velocity", "effort", "q_d", "v_d", "bound"):
        shape = np.shape(getattr(content, name))
        if shape != (n, p):
            raise InputError(f"bag: '{name}' must have shape ({n}, {p}), got {shape}")
    if content.base is not None and np.shape(content.base) != (n, 7):
        raise InputError(f"bag: 'base' must have shape ({n}, 7), got {np.shape(content.base)}")
    for topic, force in content.contacts.items():
        if np.shape(force) != (n, 3):
            raise InputError(f"bag: '{topic}' must have shape ({n}, 3), got {np.shape(force)}")


def write_bag(source: Any, path: str | os.PathLike) -> Path:
    """Write a run's or a walk's bag (see the module docstring) to ``path``, atomically.

    Args:
        source: A ``SimulationResult``, a ``RobotRun``, a ``WalkOutcome`` or a
            :class:`BagContent`.
        path: The ``.mcap`` file (its folder is created).

    Returns:
        The path written.

    Raises:
        OptionalDependencyError: rosbags (the ``[bag]`` extra) is not installed.
        InputError: The arrays do not fit together, or a time is negative.
    """
    require(Extra.BAG)
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    content = source if isinstance(source, BagContent) else bag_content(source)
    _check(content)
    stamps = stamps_ns(content.t)
    # float64 rows as CDR's float64[] takes them (the same numbers, bit for bit)
    position, velocity, effort, q_d, v_d, bound = (
        np.ascontiguousarray(getattr(content, name), dtype=np.float64)
        for name in ("position", "velocity", "effort", "q_d", "v_d", "bound"))
    store = get_typestore(Stores(DISTRO))
    types = store.types
    Time, Header = types["builtin_interfaces/msg/Time"], types["std_msgs/msg/Header"]
    JointState = types["sensor_msgs/msg/JointState"]
    TFMessage = types["tf2_msgs/msg/TFMessage"]
    TransformStamped = types["geometry_msgs/msg/TransformStamped"]
    Transform, Vector3 = types["geometry_msgs/msg/Transform"], types["geometry_msgs/msg/Vector3"]
    Quaternion = types["geometry_msgs/msg/Quaternion"]
    WrenchStamped, Wrench = types["geometry_msgs/msg/WrenchStamped"], \
        types["geometry_msgs/msg/Wrench"]
    names = list(content.joint_names)
    empty = np.zeros(0)
    zero = Vector3(x=0.0, y=0.0, z=0.0)

    path = Path(path)
    with atomic_path(path) as tmp:
        folder = None
        try:
            with deferred_signals():  # the bag's own folder: removed whatever happens
                folder = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".bag",
                                               dir=path.parent))
            # rosbags writes a rosbag2 folder <stem>/ holding <stem>.mcap (and a
            # metadata.yaml whose content the MCAP file carries too): the file is the bag.
            writer = Writer(folder / path.stem, version=Writer.VERSION_LATEST,
                            storage_plugin=StoragePlugin.MCAP)
            writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
            for key, value in content.custom_data.items():
                writer.set_custom_data(key, value)
            with writer:
                def connect(topic: str, msgtype: str) -> Any:
                    return writer.add_connection(topic, msgtype, typestore=store)

                states = connect("/joint_states", JointState.__msgtype__)
                reference = connect("/reference", JointState.__msgtype__)
                envelope = connect("/envelope", JointState.__msgtype__)
                tf = connect("/tf", TFMessage.__msgtype__) if content.base is not None \
                    else None
                wrenches = {topic: connect(topic, WrenchStamped.__msgtype__)
                            for topic in content.contacts}

                def put(connection: Any, stamp: int, message: Any) -> None:
                    writer.write(connection, stamp,
                                 store.serialize_cdr(message, message.__msgtype__))

                for k, stamp in enumerate(stamps.tolist()):
                    sec, nanosec = divmod(stamp, 1_000_000_000)
                    when = Time(sec=sec, nanosec=nanosec)
                    header = Header(stamp=when, frame_id="")
                    put(states, stamp, JointState(
                        header=header, name=names, position=position[k],
                        velocity=velocity[k], effort=effort[k]))
                    put(reference, stamp, JointState(
                        header=header, name=names, position=q_d[k],
                        velocity=v_d[k], effort=empty))
                    put(envelope, stamp, JointState(
                        header=header, name=names, position=bound[k],
                        velocity=empty, effort=empty))
                    world = Header(stamp=when, frame_id=WORLD_FRAME)
                    if tf is not None and content.base is not None:
                        x, y, z, qx, qy, qz, qw = (float(c) for c in content.base[k])
                        put(tf, stamp, TFMessage(transforms=[TransformStamped(
                            header=world, child_frame_id=content.base_frame,
                            transform=Transform(translation=Vector3(x=x, y=y, z=z),
                                                rotation=Quaternion(x=qx, y=qy, z=qz,
                                                                    w=qw)))]))
                    for topic, connection in wrenches.items():
                        fx, fy, fz = (float(c) for c in content.contacts[topic][k])
                        put(connection, stamp, WrenchStamped(
                            header=world, wrench=Wrench(force=Vector3(x=fx, y=fy, z=fz),
                                                        torque=zero)))
            os.replace(folder / path.stem / f"{path.stem}.mcap", tmp)
        finally:
            if folder is not None:
                with deferred_signals(), contextlib.suppress(FileNotFoundError):
                    shutil.rmtree(folder)
    return path
