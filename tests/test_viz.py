"""Playback (meshcat, checked in headless Chromium) and figures (matplotlib) of a throw.

The throw here is built without the planner (the stroke below with Ruckig timing, the ball's
path from Pinocchio's kinematics and closed-form ballistics), so these tests check the viewer
and the figures, not the planner.
"""

from __future__ import annotations

import base64
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from PIL import Image

from tossopt import ballistics, load_robot
from tossopt.trajectory import ThrowTrajectory
from tossopt.viz import Camera, default_camera, figures, meshcat_server, motion_of, play, playback, save_html
from tossopt.viz import seed_cost as seed
from tossopt.viz.motion import finger_opening, reference_motion
from tossopt.viz.scene import DEFAULT_FPS

Q_PRE = np.array([-2.95, -1.81, -1.33, 1.71, -0.17, -0.3, 0.93])
Q_POST = np.array([-2.51, -1.38, -1.78, 1.14, 0.43, 0.5, 0.93])
LAM, TAU = 0.5, 0.336

CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run", "--enable-unsafe-swiftshader",
    "--window-size=1024,768", "--virtual-time-budget=1500",
]


# --- fixtures -----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def robot():
    return load_robot("iiwa7", "datasheet")


@pytest.fixture(scope="module")
def plan(robot):
    """A Plan-shaped throw: the stroke above, released at λ, landing where it crosses z = 0."""
    trajectory = ThrowTrajectory.build(Q_PRE, Q_POST, LAM, TAU, robot.limits)
    q, dq, _ = trajectory.at(trajectory.release_time)
    position, velocity = robot.object_state(q, dq)
    crossing = ballistics.descending_crossing(position, velocity, 0.0)
    assert crossing is not None, "the fixture stroke must throw the ball down to the floor"
    release = SimpleNamespace(q=q, dq=dq, position=position, velocity=velocity, time=trajectory.release_time)
    return SimpleNamespace(
        release=release, flight_time=crossing.time, approach_angle=crossing.approach_angle,
        landing=crossing.position, target=crossing.position, trajectory=trajectory, robot=robot,
    )


@pytest.fixture(scope="module")
def sim_result(plan):
    """A SimResult-shaped record of the plan, the sim's layout: settling at t < 0, no ``.plan``.

    The "measured" joints lag the references by 2 ms, so simulated and planned curves differ.
    """
    dt = 1e-3
    times = np.arange(-0.2, plan.trajectory.duration + 0.3, dt)
    joint_count = int(np.searchsorted(times, plan.trajectory.duration)) + 1
    joint_times = times[:joint_count]
    references, ref_velocities, _, _ = plan.trajectory.sample(np.clip(joint_times, 0.0, plan.trajectory.duration))
    measured, velocities, _, _ = plan.trajectory.sample(np.clip(joint_times - 2e-3, 0.0, plan.trajectory.duration))
    motion = motion_of(plan)
    ball = np.column_stack([np.interp(np.clip(times, 0.0, None), motion.times, c) for c in motion.ball_positions.T])
    opening = finger_opening(plan.robot, joint_times - plan.release.time)
    return SimpleNamespace(
        times=times, ball_positions=ball, joint_positions=measured, joint_velocities=velocities,
        joint_references=references, finger_positions=np.column_stack([opening, opening]),
        planned_release_time=plan.release.time, target=plan.target, landing=ball[-1],
        limits=plan.robot.limits, _ref_velocities=ref_velocities,
    )


# --- headless Chromium --------------------------------------------------------------------------


def chromium() -> str:
    """The Chromium binary; skip without it, except in CI, where its absence is a failure."""
    binary = shutil.which("chromium")
    if binary is None:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail("chromium is not installed: CI must install the Debian package 'chromium'")
        pytest.skip("chromium is not installed (apt-get install -y chromium)")
    return binary


def screenshot(url: str, out: Path) -> np.ndarray:
    """Render ``url`` in headless Chromium (WebGL through SwiftShader) and return its RGB pixels."""
    # Headless Chromium now and then hangs on exit, or before rendering: stop it after a while
    # (its whole process group) and try again; a screenshot already written counts.
    for _ in range(3):
        with tempfile.TemporaryDirectory() as profile:
            proc = subprocess.Popen(
                [chromium(), *CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--screenshot={out}", url],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
            )
            try:
                proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        if out.is_file() and out.stat().st_size > 0:
            break
    assert out.is_file(), f"chromium wrote no screenshot of {url}"
    return np.asarray(Image.open(out).convert("RGB"))


def robot_orange_pixels(rgb: np.ndarray) -> int:
    """Pixels with the robot's orange (URDF rgba 1, 0.42, 0.04) under any lighting."""
    hsv = np.asarray(Image.fromarray(rgb).convert("HSV"), dtype=float)
    hue, saturation, value = hsv[..., 0] * 360 / 255, hsv[..., 1] / 255, hsv[..., 2] / 255
    return int(np.sum((hue >= 10) & (hue <= 35) & (saturation > 0.6) & (value > 0.3)))


def changed_fraction(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.mean(np.abs(a.astype(int) - b.astype(int)).max(axis=2) > 30))


@pytest.fixture(scope="module")
def empty_scene(tmp_path_factory, plan):
    """A screenshot of an empty meshcat scene, exported the same way and seen from the same camera."""
    folder = tmp_path_factory.mktemp("empty")
    html = folder / "empty.html"
    with meshcat_server() as vis:
        default_camera(motion_of(plan).resampled(DEFAULT_FPS)).apply(vis)
        html.write_text(vis.static_html())
    return screenshot(html.as_uri(), folder / "empty.png")


# --- motion -------------------------------------------------------------------------------------


def test_ball_rides_in_the_hand_until_release_then_follows_the_ballistic_arc(plan, robot):
    motion = motion_of(plan)
    before = motion.times < plan.release.time - 1e-9
    k = int(np.flatnonzero(before)[len(np.flatnonzero(before)) // 2])
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, motion.joint_positions[k])
    np.testing.assert_allclose(motion.ball_positions[k], data.oMf[robot.object_frame_id].translation, atol=1e-12)
    k = int(np.searchsorted(motion.times, plan.release.time + 0.5 * plan.flight_time))
    t = motion.times[k] - plan.release.time
    g = ballistics.GRAVITY
    expected = plan.release.position + t * plan.release.velocity - [0.0, 0.0, 0.5 * g * t**2]
    np.testing.assert_allclose(motion.ball_positions[k], expected, atol=1e-12)
    np.testing.assert_allclose(motion.ball_positions[-1], plan.landing, atol=1e-9)


def test_fingers_hold_the_ball_until_release_and_then_open_fully(plan, robot):
    motion = motion_of(plan)
    held = motion.times < plan.release.time
    np.testing.assert_allclose(motion.finger_positions[held], robot.ball.radius)
    assert np.all(np.diff(motion.finger_positions[~held, 0]) >= 0)
    assert motion.finger_positions[-1, 0] == pytest.approx(robot.gripper["stroke_per_finger"])
    # 1 cm of opening from rest at 5 m/s² takes sqrt(2 * 0.01 / 5) = 63 ms.
    opened = finger_opening(robot, np.array([math.sqrt(2 * 0.01 / 5.0)]))[0] - robot.ball.radius
    assert opened == pytest.approx(0.01, abs=1e-12)


def test_a_sim_result_without_a_plan_recovers_the_planned_release_from_its_references(plan, sim_result):
    motion = motion_of(sim_result)
    assert motion.simulated
    np.testing.assert_allclose(motion.release_position, plan.release.position, atol=1e-9)
    np.testing.assert_allclose(motion.release_velocity, plan.release.velocity, atol=1e-4)
    np.testing.assert_allclose(motion.arc[-1], plan.landing, atol=1e-4)
    # Joints stop before the ball does: the arm's last pose is held to the end.
    assert len(motion.joint_positions) == len(sim_result.times)
    np.testing.assert_array_equal(motion.joint_positions[-1], sim_result.joint_positions[-1])


# --- playback -----------------------------------------------------------------------------------


def test_exported_playback_is_self_contained_under_3_mb_and_stops_its_server(plan, tmp_path, monkeypatch):
    servers = []
    start = playback._start_server

    def recording_start():
        vis = start()
        servers.append(vis.window.server_proc)
        return vis

    monkeypatch.setattr(playback, "_start_server", recording_start)
    path = save_html(plan, tmp_path / "throw.html")  # how long it takes is benchmarks/viz_export.py's question
    html = path.read_text()
    assert path.stat().st_size <= 3_000_000
    assert len(servers) == 1 and servers[0].poll() is not None, "save_html left its meshcat server running"
    assert "<script src" not in html and "<link" not in html, "the page must not load anything from outside"
    # The scene is embedded as msgpack commands: one of them is the real-time animation.
    commands = [umsgpack.unpackb(base64.b64decode(blob))
                for blob in re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)]
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    ball = clips["/meshcat/tossopt/throw/ball"]
    assert any(path.startswith("/meshcat/tossopt/robot/visuals/wsg_left_finger") for path in clips)
    last_key = ball["tracks"][0]["keys"][-1]["time"]
    motion = motion_of(plan)
    assert last_key / ball["fps"] == pytest.approx(motion.duration, abs=1.0 / ball["fps"])


def test_exported_playback_shows_the_robot_in_headless_chromium(plan, tmp_path, empty_scene):
    html = save_html(plan, tmp_path / "throw.html", loop=False)
    shot = screenshot(html.as_uri(), tmp_path / "throw.png")
    assert shot.shape == empty_scene.shape
    assert changed_fraction(shot, empty_scene) > 0.01
    assert robot_orange_pixels(empty_scene) < 100
    assert robot_orange_pixels(shot) > 800, "the robot's orange links are not on the page"


def test_exported_playback_of_a_sim_result_shows_the_robot(sim_result, tmp_path, empty_scene):
    html = save_html(sim_result, tmp_path / "sim.html")
    shot = screenshot(html.as_uri(), tmp_path / "sim.png")
    assert robot_orange_pixels(shot) > 800


def test_live_playback_page_shows_the_robot_and_its_server_stops_afterwards(plan, tmp_path, empty_scene, capsys):
    with play(plan) as live:
        process = live.server_process
        assert live.running and live.url.startswith("http://127.0.0.1:")
        shot = screenshot(live.url, tmp_path / "live.png")
    assert live.url in capsys.readouterr().out
    assert process.poll() is not None, "the meshcat server outlived its playback"
    assert not live.running
    assert changed_fraction(shot, empty_scene) > 0.01
    assert robot_orange_pixels(shot) > 800


def test_live_playback_stops_its_server_when_the_with_block_raises(plan):
    with pytest.raises(KeyboardInterrupt), play(plan) as live:
        process = live.server_process
        raise KeyboardInterrupt
    assert process.poll() is not None


def test_live_playback_wait_returns_after_its_timeout(plan):
    with play(plan) as live:
        began = time.monotonic()
        live.wait(timeout=0.3)
        assert time.monotonic() - began >= 0.3  # it waited its timeout, and it returned
        assert live.running
        assert repr(live).startswith("Playback(http://127.0.0.1:") and ", running, " in repr(live)
    assert ", stopped, " in repr(live)
    with pytest.raises(RuntimeError, match="closed"):
        live.replay()


PLAY_AND_WAIT = """
import numpy as np
from types import SimpleNamespace
from tossopt import ballistics, load_robot
from tossopt.trajectory import ThrowTrajectory
from tossopt.viz import play

robot = load_robot()
trajectory = ThrowTrajectory.build({q_pre}, {q_post}, {lam}, {tau}, robot.limits)
q, dq, _ = trajectory.at(trajectory.release_time)
p, v = robot.object_state(q, dq)
crossing = ballistics.descending_crossing(p, v, 0.0)
release = SimpleNamespace(position=p, velocity=v, time=trajectory.release_time)
plan = SimpleNamespace(release=release, flight_time=crossing.time, landing=crossing.position,
                       target=crossing.position, trajectory=trajectory, robot=robot)
with play(plan) as live:
    print(live.server_process.pid, flush=True)
    live.wait()
print("stopped", flush=True)
"""


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_waiting_playback_stops_its_server_on_ctrl_c_and_sigterm(stop):
    script = PLAY_AND_WAIT.format(q_pre=Q_PRE.tolist(), q_post=Q_POST.tolist(), lam=LAM, tau=TAU)
    # SIGINT as at a terminal in the child (a background job starts with it ignored).
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    server_pid = None
    try:
        for line in child.stdout:
            if line.strip().isdigit():
                server_pid = int(line)
                break
        assert server_pid is not None, "the playback never started"
        time.sleep(0.3)
        child.send_signal(stop)
        out, _ = child.communicate(timeout=30)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
        alive = server_pid is not None and _alive(server_pid)
        if alive:
            os.kill(server_pid, signal.SIGKILL)  # do not leave it behind when the test fails
    assert not alive, "the meshcat server outlived its playback"
    assert "stopped" in out, "the playback did not end its wait cleanly"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def test_camera_sees_the_robot_base_and_the_target_from_the_side(plan):
    motion = motion_of(plan)
    camera = default_camera(motion)
    eye, target = np.array(camera.position), np.array(camera.target)
    to_target = motion.target[:2] / np.linalg.norm(motion.target[:2])
    look = (target - eye) / np.linalg.norm(target - eye)
    assert abs(float(look[:2] @ to_target)) < 0.5, "the camera should look across the throw"
    assert eye[2] > target[2], "the camera should look down a little"
    for point in (np.zeros(3), motion.target, motion.release_position):
        ray = (point - eye) / np.linalg.norm(point - eye)
        assert math.degrees(math.acos(float(ray @ look))) < 37.5, f"{point} is outside the 75° view"
    assert isinstance(camera, Camera)


def test_import_tossopt_loads_neither_meshcat_nor_matplotlib():
    code = "import sys, tossopt; print('meshcat' in sys.modules, 'matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


# --- figures ------------------------------------------------------------------------------------


def test_joint_figure_has_sixteen_axes_with_limits_and_the_release_line(plan, robot, tmp_path):
    out = tmp_path / "joints.png"
    figure = figures.joint_trajectories(plan, path=out)
    assert out.stat().st_size > 10_000
    assert len(figure.axes) == 16
    velocity_axes = figure.axes[1]  # A1 velocity
    levels = sorted(line.get_ydata()[0] for line in velocity_axes.get_lines() if len(set(line.get_ydata())) == 1)
    assert levels[0] == pytest.approx(-robot.limits.velocity[0])
    assert levels[-1] == pytest.approx(robot.limits.velocity[0])
    release_lines = [line for line in velocity_axes.get_lines() if len(set(line.get_xdata())) == 1]
    assert release_lines and release_lines[0].get_xdata()[0] == pytest.approx(plan.release.time)


def test_joint_figure_of_a_sim_result_draws_planned_and_simulated_curves(sim_result, tmp_path):
    out = tmp_path / "joints_sim.png"
    figure = figures.joint_trajectories(sim_result, path=out)
    assert out.stat().st_size > 10_000
    labels = [line.get_label() for line in figure.axes[0].get_lines()]
    assert labels.count("planned") == 1 and labels.count("simulated") == 1


def test_seed_cost_transform_maps_zero_to_one_and_clips_at_minus_five():
    np.testing.assert_allclose(seed.transformed_cost(np.array([0.0, math.e - 1.0, 1e9])), [1.0, 0.0, -5.0])


def test_cost_landscape_minimum_lies_where_the_seed_cost_is_minimal(robot, tmp_path):
    lams, taus = np.linspace(0.1, 0.9, 33), np.linspace(1e-3, 3.0, 61)
    grid = seed.seed_cost_grid(seed.SEED_TARGET, robot=robot, release_fractions=lams, throw_times=taus)
    figure = figures.cost_landscape(grid=grid, path=tmp_path / "cost.png")
    assert (tmp_path / "cost.png").stat().st_size > 10_000
    assert len(figure.axes) == 2  # the landscape and its colour bar
    (marker,) = [line for line in figure.axes[0].get_lines() if line.get_gid() == "minimum"]
    marked = (float(marker.get_xdata()[0]), float(marker.get_ydata()[0]))

    # Independent truth: the seed's cost from Pinocchio's frame Jacobian and eqs. 18-20 by hand.
    target = np.array(seed.SEED_TARGET)
    q_pre, q_post = seed.seed_stroke(target)
    assert q_pre[0] == pytest.approx(math.atan2(3, -3) - math.pi)
    frame = robot.object_frame_id
    data = robot.model.createData()

    def reference(lam: float, tau: float) -> float:
        q, dq = q_pre + lam * (q_post - q_pre), (q_post - q_pre) / tau
        pin.computeJointJacobians(robot.model, data, q)
        pin.framesForwardKinematics(robot.model, data, q)
        p = data.oMf[frame].translation
        v = pin.getFrameJacobian(robot.model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3] @ dq
        horizontal = math.hypot(v[0], v[1])
        t = math.hypot(*(target[:2] - p[:2])) / horizontal
        dz_hat = v[2] * t - 0.5 * ballistics.GRAVITY * t**2
        phi_hat = math.atan((v[2] - ballistics.GRAVITY * t) / horizontal)
        return (target[2] - p[2] - dz_hat) ** 2 + max(phi_hat + math.pi / 4, 0.0) ** 2

    costs = np.array([[reference(lam, tau) for lam in lams] for tau in taus])
    np.testing.assert_allclose(grid.cost, costs, rtol=1e-9, atol=1e-12)
    i, j = np.unravel_index(np.argmin(costs), costs.shape)
    assert marked == pytest.approx((lams[j], taus[i]))
    assert reference(*marked) < 1e-2
    assert reference(0.5, 3.0) > 100 * max(reference(*marked), 1e-6)


def test_reach_map_draws_one_curve_per_height_and_checks_shapes(tmp_path):
    headings = np.radians(np.arange(0, 360, 45))
    heights = np.array([0.0, 0.5, 1.0])
    distances = 2.0 + 0.3 * np.cos(headings)[None, :] - 0.5 * heights[:, None]
    distances[1, 2] = np.nan
    out = tmp_path / "reach.png"
    figure = figures.reach_map(headings, heights, distances, path=out)
    assert out.stat().st_size > 10_000
    assert len(figure.axes) == 3  # polar curves, heading x height map, colour bar
    polar = figure.axes[0]
    assert len(polar.get_lines()) == len(heights)
    np.testing.assert_allclose(polar.get_lines()[0].get_ydata()[:-1], distances[0])
    with pytest.raises(ValueError, match="shape"):
        figures.reach_map(headings, heights, distances.T)


def test_error_map_colours_each_target_by_its_error_in_millimetres(tmp_path):
    rng = np.random.default_rng(4)
    xs, ys = np.meshgrid(np.linspace(1.0, 2.5, 4), np.linspace(-1.0, 1.0, 3))
    targets = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)])
    errors = rng.uniform(0.0, 0.05, len(targets))
    errors[5] = np.nan
    out = tmp_path / "errors.png"
    figure = figures.error_map(targets, errors, path=out)
    assert out.stat().st_size > 10_000
    assert len(figure.axes) == 2
    scatter = figure.axes[0].collections[0]
    np.testing.assert_allclose(scatter.get_array(), 1e3 * np.delete(errors, 5))
    failed = figure.axes[0].collections[1]
    np.testing.assert_allclose(failed.get_offsets(), [targets[5, :2]])
    with pytest.raises(ValueError):
        figures.error_map(targets, errors[:-1])


def test_reference_motion_of_a_sim_result_follows_its_recorded_references(sim_result):
    motion = reference_motion(sim_result)
    np.testing.assert_array_equal(motion.joint_positions, sim_result.joint_references)
    inner = slice(5, -5)
    np.testing.assert_allclose(motion.joint_velocities[inner], sim_result._ref_velocities[inner], atol=1e-3)


# --- reprs, lazy imports and input checks ----------------------------------------------------------


def test_a_motion_a_camera_and_a_cost_grid_have_short_readable_reprs(plan, sim_result):
    assert repr(Camera(position=(1.23456, -1e-9, 2.0), target=(0, 0, 0.5))) == \
        "Camera(position=(1.235, 0, 2), target=(0, 0, 0.5))"
    text = repr(motion_of(plan))
    assert text.startswith("ThrowMotion(iiwa7, planned, ") and "release at" in text and len(text) < 150
    assert repr(motion_of(sim_result, plan)).startswith("ThrowMotion(iiwa7, simulated, ")
    grid = seed.seed_cost_grid(release_fractions=np.linspace(0.1, 0.9, 5), throw_times=np.linspace(0.1, 1, 4))
    assert repr(grid).startswith("CostGrid(target (-3, 3, 0) m, 5 λ × 4 τ, minimum ") and "array(" not in repr(grid)


def test_save_html_checks_its_path_and_input_before_starting_a_server(plan, tmp_path, monkeypatch):
    from tossopt.errors import InvalidRequest

    monkeypatch.setattr(playback, "_start_server", lambda: pytest.fail("a meshcat server was started"))
    for bad, words in ((tmp_path / "missing" / "x.html", "does not exist"), (tmp_path, "is a directory"),
                       ("", "is empty")):
        with pytest.raises(InvalidRequest, match=words):
            save_html(plan, bad)
    with pytest.raises(InvalidRequest, match="fps"):
        save_html(plan, tmp_path / "x.html", fps=0)
    with pytest.raises(InvalidRequest, match="takes a Plan, a SimResult or a ThrowMotion"):
        save_html(42, tmp_path / "x.html")
    with pytest.raises(InvalidRequest, match="repetitions"):
        play(plan, repetitions=0)
    assert not (tmp_path / "x.html").exists()


def test_figures_check_their_png_path_before_drawing(tmp_path):
    from tossopt.errors import InvalidRequest

    headings, heights = np.radians([0.0, 90.0]), np.array([0.0])
    with pytest.raises(InvalidRequest, match="does not exist"):
        figures.reach_map(headings, heights, np.ones((1, 2)), path=tmp_path / "missing" / "reach.png")
    with pytest.raises(InvalidRequest, match="must end in .png"):
        figures.error_map(np.ones((2, 3)), np.ones(2), path=tmp_path / "errors.pdf")
    with pytest.raises(InvalidRequest, match="one flag per target"):
        figures.error_map(np.ones((2, 3)), np.ones(2), failed=[True])


def test_reach_map_scale_starts_at_zero_without_black_and_marks_cells_without_a_throw():
    import matplotlib.colors

    headings, heights = np.radians([0.0, 90.0, 180.0]), np.array([0.0, 0.5])
    distances = np.array([[3.2, 3.1, 2.2], [2.9, np.nan, 0.0]])
    figure = figures.reach_map(headings, heights, distances, optimum=distances + 0.05)
    mesh = figure.axes[1].collections[0]
    assert mesh.norm.vmin == 0.0 and mesh.norm.vmax == pytest.approx(3.2)
    lowest = np.array(matplotlib.colors.to_rgb(mesh.cmap(0.0)))
    assert lowest.max() > 0.25, "the low end of the scale must not read as black"
    labels = [t.get_text() for t in figure.axes[1].texts]
    assert labels.count("none") == 2 and "2.20" in labels
    assert [c.get_gid() for c in figure.axes[1].collections].count("no throw") == 1
    dashed = [line for line in figure.axes[0].get_lines() if line.get_gid() == "optimum"]
    assert len(dashed) == len(heights)


def test_import_tossopt_viz_output_loads_neither_meshcat_nor_matplotlib():
    code = ("import sys, tossopt.viz.output, tossopt.viz; "
            "print(sorted(m for m in ('meshcat', 'matplotlib') if m in sys.modules)); "
            "print('play' in dir(tossopt.viz))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split("\n")[:2] == ["[]", "True"]


@pytest.mark.parametrize(("call", "words"), [
    (lambda robot: Camera(position=(1.0, 2.0), target=(0.0, 0.0, 0.0)), ["camera position", "three numbers"]),
    (lambda robot: Camera(position=(1.0, 2.0, 3.0), target=(0.0, math.nan, 0.0)), ["camera target", "finite"]),
    (lambda robot: seed.seed_cost(robot, (-3.0, 3.0, 0.0), 0.5, 0.0), ["throw_time", "positive"]),
    (lambda robot: seed.seed_stroke((1.0, 2.0)), ["target", "three numbers"]),
    (lambda robot: seed.seed_cost_grid((-3.0, 3.0, 0.0), robot=robot, throw_times=[0.5, -1.0]),
     ["throw_times", "positive"]),
])
def test_the_viewer_and_figure_helpers_check_their_input_with_a_typed_error(robot, call, words):
    from tossopt.errors import InvalidRequest

    with pytest.raises(InvalidRequest) as refused:
        call(robot)
    for word in words:
        assert word in str(refused.value)
