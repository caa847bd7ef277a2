"""Tests of tossopt.export: each file read back with its own library equals the plan's samples to
the last digit, the samples keep every limit, and unsafe trajectories are refused.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import sys

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

import tossopt
from tossopt.cli import main as cli_main
from tossopt.export import ControllerTrajectory, check_safe, controller_trajectory, safety_violations
from tossopt.export.gripper import MEASURED
from tossopt.export.ros import GRIPPER_TOPIC, TRAJECTORY_TOPIC, TRAJECTORY_TYPE, yaml_float
from tossopt.trajectory import ThrowTrajectory

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


@pytest.fixture(scope="module")
def plan():
    return tossopt.plan((1.8, 0.6, 0.0), approach_angle=np.radians(-45))


@pytest.fixture(scope="module")
def samples(plan):
    return controller_trajectory(plan, 1000)


def message_from_fields(msgtype: str, fields: dict):
    """Build a ROS 2 message from YAML fields as ``ros2 topic pub`` does (rosidl's
    ``set_message_fields``): every key must be a field of the type, nested messages from mappings."""
    cls = TYPESTORE.types[msgtype]
    names = {f.name: f for f in dataclasses.fields(cls) if f.name != "__msgtype__"}
    assert set(fields) <= set(names), f"{msgtype} has no field {set(fields) - set(names)}"
    values = {}
    for name, value in fields.items():
        kind = str(names[name].type)
        if isinstance(value, dict):
            values[name] = message_from_fields(kind.replace("__", "/"), value)
        elif kind.startswith("list[") and "__" in kind:
            values[name] = [message_from_fields(kind[5:-1].replace("__", "/"), v) for v in value]
        elif "ndarray" in kind:
            assert all(isinstance(v, float) for v in value), f"{name}: not all floats: {value[:3]}"
            values[name] = np.array(value, dtype=float)
        else:
            values[name] = value
    missing = set(names) - set(values)
    assert not missing or msgtype == TRAJECTORY_TYPE, f"{msgtype} misses {missing}"
    return cls(**values)


def read_csv(path):
    with open(path, newline="") as file:
        lines = file.read().splitlines()
    comments = [line for line in lines if line.startswith("#")]
    rows = list(csv.reader(line for line in lines if not line.startswith("#")))
    return comments, rows[0], np.array([[float(v) for v in row] for row in rows[1:]])


def test_the_csv_reads_back_to_the_last_digit_with_named_columns_and_the_gripper_command(plan, samples, tmp_path):
    plan.export(tmp_path / "throw.csv")
    comments, header, table = read_csv(tmp_path / "throw.csv")
    n = len(samples.joint_names)
    assert header[0] == "time [s]" and header[1] == "iiwa_joint_1 position [rad]"
    assert header[1 + n] == "iiwa_joint_1 velocity [rad/s]" and header[-2] == "iiwa_joint_7 acceleration [rad/s^2]"
    assert np.array_equal(table[:, 0], samples.times)
    for k, values in enumerate((samples.positions, samples.velocities, samples.accelerations)):
        assert np.array_equal(table[:, 1 + k * n:1 + (k + 1) * n], values)
    assert any(repr(samples.gripper.time) in line for line in comments)
    gripper = table[:, -1]
    first = int(np.argmax(gripper))
    assert set(gripper) == {0.0, 1.0} and np.all(gripper[first:] == 1)
    assert abs(samples.times[first] - samples.gripper.time) <= 0.5e-3  # the tick nearest the command


def test_the_csv_read_back_stays_within_every_joint_limit_at_the_export_rate(plan, tmp_path):
    plan.export(tmp_path / "throw.csv", rate_hz=500)
    _, _, table = read_csv(tmp_path / "throw.csv")
    limits, n = plan.robot.limits, plan.robot.nq
    t, q, dq, ddq = table[:, 0], table[:, 1:1 + n], table[:, 1 + n:1 + 2 * n], table[:, 1 + 2 * n:1 + 3 * n]
    assert np.allclose(np.diff(t), 1 / 500, rtol=0, atol=1e-12)
    assert np.all(q >= limits.position_lower) and np.all(q <= limits.position_upper)
    slack = 1 + 1e-9
    assert np.all(np.abs(dq) <= limits.velocity * slack) and np.all(np.abs(ddq) <= limits.acceleration * slack)
    for x, limit in ((q, limits.velocity), (dq, limits.acceleration), (ddq, limits.jerk)):  # what a controller sees
        assert np.all(np.abs(np.diff(x, axis=0)) * 500 <= limit * slack)
    assert np.array_equal(q[0], plan.trajectory.q_pre) and not np.any(dq[0]) and not np.any(ddq[0])
    assert not np.any(dq[-1]) and not np.any(ddq[-1]) and t[-1] >= plan.trajectory.duration > t[-2]


def test_the_json_reads_back_to_the_last_digit(plan, samples, tmp_path):
    plan.export(tmp_path / "throw.json")
    document = json.loads((tmp_path / "throw.json").read_text())
    assert document["joint_names"] == list(samples.joint_names) and document["rate_hz"] == 1000
    for key in ("times", "positions", "velocities", "accelerations", "q_pre"):
        assert np.array_equal(np.array(document[key]), getattr(samples, key)), key
    assert document["gripper"]["open_command_time"] == samples.gripper.time
    assert document["units"]["accelerations"] == "rad/s^2"


def test_the_yaml_is_a_joint_trajectory_message_as_ros2_topic_pub_reads_it(plan, samples, tmp_path):
    plan.export(tmp_path / "throw.yaml")
    text = (tmp_path / "throw.yaml").read_text()
    fields = yaml.safe_load(text)
    message = message_from_fields(TRAJECTORY_TYPE, fields)
    TYPESTORE.serialize_cdr(message, TRAJECTORY_TYPE)  # a complete, well-typed message
    assert message.joint_names == [f"iiwa_joint_{k}" for k in range(1, 8)]
    for key in ("positions", "velocities", "accelerations"):
        assert np.array_equal(np.array([getattr(p, key) for p in message.points]), getattr(samples, key)), key
    ns = [p.time_from_start.sec * 10**9 + p.time_from_start.nanosec for p in message.points]
    assert ns == [round(t * 1e9) for t in samples.times]
    assert f"command open at t = {samples.gripper.time!r} s" in text.split("\nheader")[0]


def test_yaml_floats_keep_a_dot_so_that_pyyaml_reads_them_as_floats():
    for value in (1e-05, 5e-324, 1e16, -2.5e-07, 0.1, -0.0):
        assert yaml.safe_load(yaml_float(value)) == value and isinstance(yaml.safe_load(yaml_float(value)), float)


def test_the_mcap_holds_the_message_and_the_gripper_command_to_the_last_digit(plan, samples, tmp_path):
    path = tmp_path / "throw.mcap"
    plan.export(path)
    assert path.is_file() and not [p for p in tmp_path.iterdir() if p != path]  # no bag folder left behind
    with Reader(path) as reader:
        read = {c.topic: TYPESTORE.deserialize_cdr(raw, c.msgtype) for c, _, raw in reader.messages()}
        assert {c.topic: c.msgtype for c in reader.connections} == {
            TRAJECTORY_TOPIC: TRAJECTORY_TYPE, GRIPPER_TOPIC: "builtin_interfaces/msg/Duration"}
    message = read[TRAJECTORY_TOPIC]
    assert list(message.joint_names) == list(samples.joint_names) and len(message.points) == samples.times.size
    for key in ("positions", "velocities", "accelerations"):
        assert np.array_equal(np.array([getattr(p, key) for p in message.points]), getattr(samples, key)), key
    command = read[GRIPPER_TOPIC]
    assert command.sec * 10**9 + command.nanosec == round(samples.gripper.time * 1e9)


def test_the_open_command_is_the_simulated_compensated_release_command(plan, samples):
    result = tossopt.simulate(plan)
    assert samples.gripper.delay == result.opening_delay
    assert samples.gripper.time == pytest.approx(result.open_command_time, abs=1e-9)
    assert samples.gripper.time == plan.release.time - samples.gripper.delay
    given = controller_trajectory(plan, 1000, opening_delay=0.02)
    assert given.gripper.time == plan.release.time - 0.02 and given.gripper.source == "given by the caller"


def test_a_trajectory_faster_than_the_limits_is_refused_and_nothing_is_written(plan, tmp_path):
    t = plan.trajectory
    fast = ThrowTrajectory.build(t.q_pre, t.q_post, t.release_fraction, t.throw_time / 2,
                                 dataclasses.replace(plan.robot.limits, velocity=plan.robot.limits.velocity * 3,
                                                     acceleration=plan.robot.limits.acceleration * 3))
    corrupted = dataclasses.replace(plan, trajectory=fast)
    with pytest.raises(tossopt.UnsafeTrajectory, match="velocity of A") as refused:
        corrupted.export(tmp_path / "fast.csv", opening_delay=0.0)
    assert any("acceleration" in v for v in refused.value.violations)
    assert not (tmp_path / "fast.csv").exists()


def test_a_trajectory_that_does_not_start_or_end_at_rest_is_refused(plan, samples):
    start = dataclasses.replace(samples, q_pre=samples.q_pre + 0.01)
    assert any("first point is 0.01 rad from q_pre" in v for v in safety_violations(start, plan.robot.limits))
    moving = samples.velocities.copy()
    moving[-1] = 0.1
    with pytest.raises(tossopt.UnsafeTrajectory, match="last point is not at rest"):
        check_safe(dataclasses.replace(samples, velocities=moving), plan.robot)
    jumped = samples.positions.copy()
    jumped[100:, 1] += 0.01  # 0.01 rad in 1 ms: 10 rad/s between two points
    assert any("mean velocity between points of A2" in v
               for v in safety_violations(dataclasses.replace(samples, positions=jumped), plan.robot.limits))
    check_safe(samples, plan.robot)  # the plan's own samples pass


def test_a_plan_under_the_relaxed_seed_limits_is_checked_against_the_datasheet(plan):
    far = tossopt.plan((4.0, 0.0, 0.0), approach_angle=np.radians(-45), limits="seed")
    with pytest.raises(tossopt.UnsafeTrajectory, match="'seed' limits are not physical"):
        check_safe(controller_trajectory(far, 1000, opening_delay=0.0), far.robot)


def test_a_wrong_suffix_rate_or_delay_is_refused_before_anything_is_written(plan, tmp_path):
    with pytest.raises(tossopt.InvalidRequest, match=r"\.csv, \.json, \.yaml"):
        plan.export(tmp_path / "throw.txt")
    for rate in (0, -5, float("nan"), 1e6):
        with pytest.raises(tossopt.InvalidRequest, match="rate_hz"):
            plan.export(tmp_path / "throw.csv", rate_hz=rate)
    with pytest.raises(tossopt.InvalidRequest, match="outside the"):
        plan.export(tmp_path / "throw.csv", opening_delay=5.0)
    with pytest.raises(tossopt.InvalidRequest, match="cannot write"):
        plan.export(tmp_path / "missing" / "throw.csv", opening_delay=0.0)
    assert list(tmp_path.iterdir()) == []


def test_without_rosbags_the_mcap_says_how_to_install_it(plan, samples, tmp_path, monkeypatch):
    from tossopt.export import write_samples

    monkeypatch.setitem(sys.modules, "rosbags.rosbag2", None)
    with pytest.raises(tossopt.InvalidRequest, match=r"needs the rosbags package: pip install 'tossopt\[ros\]'"):
        write_samples(samples, tmp_path / "throw.mcap")


def test_a_controller_trajectory_checks_its_shapes(samples):
    with pytest.raises(tossopt.InvalidRequest, match="positions must have shape"):
        dataclasses.replace(samples, positions=samples.positions[:, :6])
    assert isinstance(samples, ControllerTrajectory) and not samples.positions.flags.writeable


def test_the_command_line_exports_the_plan_it_prints(tmp_path, capsys):
    path = tmp_path / "throw.json"
    assert cli_main(["plan", "1.8", "0.6", "0", "--approach-deg", "-45", "--export", str(path),
                     "--export-rate", "500", "--json"]) == 0
    out = capsys.readouterr()
    printed, written = json.loads(out.out), json.loads(path.read_text())
    assert written["rate_hz"] == 500 and written["q_pre"] == printed["q_pre"]
    assert f"wrote {path}" in out.err
    assert cli_main(["plan", "1.8", "0.6", "0", "--export", str(tmp_path / "throw.txt")]) == 2


def test_the_throw_command_exports_the_gripper_command_its_simulation_gave(tmp_path, capsys):
    path = tmp_path / "throw.yaml"
    assert cli_main(["throw", "1.8", "0.6", "0", "--approach-deg", "-45", "--export", str(path)]) == 0
    out = capsys.readouterr().out
    shown = float(out.split("gripper open command at t = ")[1].split(" s")[0])
    text = path.read_text()
    written = float(text.split("command open at t = ")[1].split(" s")[0])
    assert round(written, 4) == shown and MEASURED in text and f"wrote {path}" in out
    assert len(yaml.safe_load(text)["points"]) > 500
