"""Meshcat playback of a throw: live on a local server, or as one self-contained HTML file.

The arm and its fingers are drawn by Pinocchio's ``MeshcatVisualizer`` from the robot's full
model (arm joints plus both fingers); the ball, the target, the release point and the predicted
arc are meshcat objects beside it. The motion is a meshcat ``Animation`` at ``fps`` frames a
second, keyed at the motion's own times, so it plays in real time.

Both entry points run meshcat's server as a subprocess (``static_html`` asks the server for the
scene) and always stop it: ``vis.window.server_proc.kill()`` then ``wait()``, on success, on
exceptions and on Ctrl-C.
"""

from __future__ import annotations

import contextlib
import io
import signal
import threading
import time
import warnings
import webbrowser
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
import pinocchio as pin

with warnings.catch_warnings():
    # meshcat 0.3.2 imports pyzmq's deprecated zmq.eventloop.ioloop; harmless, but fatal under -W error.
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.animation
    import meshcat.geometry as mg
    import meshcat.transformations as mtf
    from pinocchio.visualize import MeshcatVisualizer

from .motion import ThrowMotion, motion_of

DEFAULT_FPS = 30.0
"""Animation frame rate [Hz]."""

LOOP_REPETITIONS = 1000
"""Repetitions of a looping HTML playback (three.js needs a finite count)."""

ROOT_NODE = "tossopt"
ROBOT_NODE = f"{ROOT_NODE}/robot"
THROW_NODE = f"{ROOT_NODE}/throw"

BALL_COLOR = 0xFFD21F
TARGET_COLOR = 0x2CA02C
RELEASE_COLOR = 0xD62AD6
ARC_COLOR = 0xFFFFFF
LANDING_COLOR = 0xE02020


@dataclass(frozen=True)
class Camera:
    """A viewpoint: the camera's ``position`` [m] and the ``target`` [m] it orbits and looks at."""

    position: tuple[float, float, float]
    target: tuple[float, float, float]

    def apply(self, vis: meshcat.Visualizer) -> None:
        """Point meshcat's default camera at ``target`` from ``position``.

        meshcat 0.3.2's orbit controls always look at the three.js origin, so the scene is
        shifted instead: tossopt's nodes, the grid and the axes move by ``-target``, and the
        camera sits at ``position - target``.
        """
        target = np.asarray(self.target, dtype=float)
        offset = np.asarray(self.position, dtype=float) - target
        shift = mtf.translation_matrix(-target)
        for node in (ROOT_NODE, "/Grid", "/Axes"):
            vis[node].set_transform(shift)
        # The camera node lives in a y-up frame rotated +90° about x: world (x, y, z) is (x, z, -y) there.
        vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(offset[0]), float(offset[2]), float(-offset[1])]
        )


def default_camera(motion: ThrowMotion) -> Camera:
    """A side view of the whole throw: robot, arc and target, seen across the throwing direction.

    The camera looks at the middle of the bounding box of the arm's joints (over the motion), the
    ball's path, the arc and the target, from the side of the base→target line, a little behind
    the robot and above, far enough that meshcat's 75° field of view holds the box.
    """
    model = motion.robot.full_model
    data = model.createData()
    joints: list[np.ndarray] = []
    for q in motion.full_configurations()[:: max(1, len(motion.times) // 12)]:
        pin.forwardKinematics(model, data, q)
        joints.extend(np.array(placement.translation) for placement in data.oMi)
    points: np.ndarray = np.vstack([np.array(joints), motion.arc, motion.target[None, :], motion.ball_positions])
    low, high = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (low + high)
    direction = np.asarray(motion.target[:2], dtype=float)
    norm = float(np.linalg.norm(direction))
    direction = direction / norm if norm > 1e-9 else np.array([1.0, 0.0])
    # Seen from this side the throw runs left to right across the screen.
    side = np.array([direction[1], -direction[0]])
    extent = float(np.linalg.norm(high - low))
    distance = max(1.4, 0.58 * extent)
    eye = centre + distance * np.array([side[0] - 0.25 * direction[0], side[1] - 0.25 * direction[1], 0.3])
    return Camera(position=(float(eye[0]), float(eye[1]), float(eye[2])),
                  target=(float(centre[0]), float(centre[1]), float(centre[2])))


def _start_server() -> meshcat.Visualizer:
    # meshcat prints its URL on start; callers print their own message instead.
    with contextlib.redirect_stdout(io.StringIO()):
        return meshcat.Visualizer()


def _stop_server(vis: meshcat.Visualizer) -> None:
    window = vis.window
    proc = getattr(window, "server_proc", None)
    if proc is not None:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=10)
        for stream in (proc.stdout, proc.stderr):
            if stream is not None:
                stream.close()
    with contextlib.suppress(AttributeError):
        window.zmq_socket.close(linger=0)


@contextlib.contextmanager
def meshcat_server() -> Iterator[meshcat.Visualizer]:
    """A meshcat server on 127.0.0.1 for the ``with`` block, killed (and waited for) on exit.

    Yields:
        A ``meshcat.Visualizer`` connected to the new server.
    """
    vis = _start_server()
    try:
        yield vis
    finally:
        _stop_server(vis)


def _visualizer(motion: ThrowMotion, vis: meshcat.Visualizer) -> MeshcatVisualizer:
    robot = motion.robot
    visual = pin.buildGeomFromUrdf(robot.full_model, str(robot.urdf_path), pin.GeometryType.VISUAL)
    viz = MeshcatVisualizer(robot.full_model, None, visual)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName=ROBOT_NODE)
    return viz


def _z_up_cylinder(height: float, radius: float) -> mg.Cylinder:
    # meshcat cylinders run along y; the node transform turns them to z.
    return mg.Cylinder(height, radius)


def _draw_markers(vis: meshcat.Visualizer, motion: ThrowMotion) -> None:
    throw = vis[THROW_NODE]
    ball = motion.robot.ball.radius
    throw["ball"].set_object(mg.Sphere(ball), mg.MeshPhongMaterial(color=BALL_COLOR))
    throw["ball"].set_transform(mtf.translation_matrix(motion.ball_positions[0]))

    upright = mtf.rotation_matrix(np.pi / 2, [1.0, 0.0, 0.0])
    target = throw["target"]
    target["disc"].set_object(_z_up_cylinder(0.006, 0.12),
                              mg.MeshPhongMaterial(color=TARGET_COLOR, opacity=0.85, transparent=True))
    target["disc"].set_transform(mtf.translation_matrix(motion.target + [0.0, 0.0, 0.004]) @ upright)
    # A pole marks the target from afar; a raised target (a basket) stands on it.
    low, high = (0.0, float(motion.target[2])) if motion.target[2] > 0.05 else (0.0, 0.3)
    low += min(float(motion.target[2]), 0.0)
    target["pole"].set_object(_z_up_cylinder(high - low, 0.008), mg.MeshPhongMaterial(color=TARGET_COLOR))
    pole_centre = np.array([motion.target[0], motion.target[1], 0.5 * (low + high)])
    target["pole"].set_transform(mtf.translation_matrix(pole_centre) @ upright)

    throw["release"].set_object(mg.Sphere(0.6 * ball),
                                mg.MeshPhongMaterial(color=RELEASE_COLOR, opacity=0.6, transparent=True))
    throw["release"].set_transform(mtf.translation_matrix(motion.release_position))

    arc = np.ascontiguousarray(motion.arc.T, dtype=np.float32)
    throw["arc"]["line"].set_object(mg.Line(mg.PointsGeometry(arc), mg.LineBasicMaterial(color=ARC_COLOR)))
    # WebGL draws lines one pixel wide: beads every 8th point keep the arc visible on any screen.
    bead = mg.Sphere(0.012)
    for k, point in enumerate(motion.arc[::8]):
        throw["arc"][f"bead{k}"].set_object(bead, mg.MeshLambertMaterial(color=ARC_COLOR))
        throw["arc"][f"bead{k}"].set_transform(mtf.translation_matrix(point))
    if motion.simulated:
        throw["landing"].set_object(mg.Sphere(0.5 * ball), mg.MeshPhongMaterial(color=LANDING_COLOR))
        throw["landing"].set_transform(mtf.translation_matrix(motion.landing))


def _animation(viz: MeshcatVisualizer, motion: ThrowMotion, fps: float) -> meshcat.animation.Animation:
    model, data = viz.model, viz.data
    geometry, geometry_data = viz.visual_model, viz.visual_data
    names = [viz.getViewerNodeName(g, pin.GeometryType.VISUAL) for g in geometry.geometryObjects]
    animation = meshcat.animation.Animation(default_framerate=fps)
    configurations = motion.full_configurations()
    t0 = float(motion.times[0])
    for k, q in enumerate(configurations):
        frame = int(round((float(motion.times[k]) - t0) * fps))
        pin.forwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, geometry, geometry_data)
        with animation.at_frame(viz.viewer, frame) as frame_vis:
            # Animation tracks carry position and rotation only; mesh scale stays as first loaded.
            for name, placement in zip(names, geometry_data.oMg):
                frame_vis[name].set_transform(placement.homogeneous)
            frame_vis[THROW_NODE]["ball"].set_transform(mtf.translation_matrix(motion.ball_positions[k]))
    return animation


def build_scene(
    vis: meshcat.Visualizer, plan_or_result: Any, *, plan: Any = None, fps: float = DEFAULT_FPS,
    camera: Camera | None = None,
) -> tuple[meshcat.animation.Animation, ThrowMotion]:
    """Draw a throw into ``vis``: robot at its start pose, ball, target, release point, arc, camera.

    Args:
        vis: a connected ``meshcat.Visualizer``.
        plan_or_result: a Plan, a SimResult or a ``ThrowMotion``.
        plan: the Plan a SimResult came from, if the result does not carry it (it draws the
            predicted arc and release point; without it they come from the result's records).
        fps: animation frame rate [Hz].
        camera: viewpoint; ``default_camera`` of the motion when omitted.

    Returns:
        The animation (not yet sent: ``vis.set_animation(animation)`` plays it) and the motion,
        resampled at ``fps``.

    Raises:
        ValueError: if ``fps`` is not positive.
    """
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps} Hz")
    motion = motion_of(plan_or_result, plan).resampled(fps)
    viz = _visualizer(motion, vis)
    viz.display(motion.full_configurations()[0])
    _draw_markers(vis, motion)
    (camera or default_camera(motion)).apply(vis)
    return _animation(viz, motion, fps), motion


def save_html(plan_or_result: Any, path: str | Path, *, plan: Any = None, fps: float = DEFAULT_FPS,
              loop: bool = True, camera: Camera | None = None) -> Path:
    """Write a self-contained HTML playback of a throw (opens offline in any browser).

    Args:
        plan_or_result: a Plan, a SimResult or a ``ThrowMotion``.
        path: the ``.html`` file to write.
        plan: the Plan a SimResult came from, if the result does not carry it.
        fps: animation frame rate [Hz].
        loop: replay the throw over and over (else play it once; meshcat's "Animations" menu
            replays it).
        camera: viewpoint; ``default_camera`` when omitted.

    Returns:
        The path written.
    """
    path = Path(path)
    with meshcat_server() as vis:
        animation, _ = build_scene(vis, plan_or_result, plan=plan, fps=fps, camera=camera)
        vis.set_animation(animation, play=True, repetitions=LOOP_REPETITIONS if loop else 1)
        html = vis.static_html()
    path.write_text(html, encoding="utf-8")
    return path


class Playback:
    """A live meshcat playback; a context manager that stops its server on exit.

    Attributes:
        url: the viewer's address on 127.0.0.1.
        motion: the throw as played (resampled at the animation rate).
    """

    def __init__(self, vis: meshcat.Visualizer, animation: meshcat.animation.Animation,
                 motion: ThrowMotion, repetitions: int) -> None:
        self._vis: meshcat.Visualizer | None = vis
        self._animation = animation
        self._repetitions = repetitions
        self.motion = motion
        self.url: str = vis.url()
        self._proc = vis.window.server_proc

    @property
    def visualizer(self) -> meshcat.Visualizer:
        """The meshcat visualizer, for drawing more into the scene.

        Raises:
            RuntimeError: once the playback is closed.
        """
        if self._vis is None:
            raise RuntimeError("the playback is closed: its meshcat server has been stopped")
        return self._vis

    @property
    def server_process(self) -> Any:
        """The meshcat server's ``subprocess.Popen`` (kept after ``close`` to check it is gone)."""
        return self._proc

    @property
    def running(self) -> bool:
        """Whether the meshcat server process is alive."""
        return self._vis is not None and self._proc.poll() is None

    def replay(self) -> None:
        """Play the throw again from the start in every connected browser."""
        self.visualizer.set_animation(self._animation, play=True, repetitions=self._repetitions)

    def wait(self, timeout: float | None = None) -> None:
        """Block until Ctrl-C (or SIGTERM), or for ``timeout`` [s]; then the caller's ``with`` ends.

        Ctrl-C ends the wait quietly: leaving the ``with`` block then stops the server.
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        previous = None
        if threading.current_thread() is threading.main_thread():
            previous = signal.signal(signal.SIGTERM, _raise_keyboard_interrupt)
        try:
            while self.running and (deadline is None or time.monotonic() < deadline):
                time.sleep(0.1 if deadline is None else min(0.1, max(0.0, deadline - time.monotonic())))
        except KeyboardInterrupt:
            pass
        finally:
            if previous is not None:
                signal.signal(signal.SIGTERM, previous)

    def close(self) -> None:
        """Stop the meshcat server (kill, then wait for it); safe to call twice."""
        if self._vis is not None:
            vis, self._vis = self._vis, None
            _stop_server(vis)

    def __enter__(self) -> Playback:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            self.close()


def _raise_keyboard_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def play(plan_or_result: Any, *, plan: Any = None, open_browser: bool = False, fps: float = DEFAULT_FPS,
         repetitions: int = 1, camera: Camera | None = None) -> Playback:
    """Start a meshcat server on 127.0.0.1, print its URL and play the throw there.

    Use it as a context manager so the server always stops::

        with tossopt.viz.play(plan) as playback:
            playback.wait()          # until Ctrl-C

    A browser that connects later gets the whole scene and the animation from the start.

    Args:
        plan_or_result: a Plan, a SimResult or a ``ThrowMotion``.
        plan: the Plan a SimResult came from, if the result does not carry it.
        open_browser: also open the URL in the default web browser.
        fps: animation frame rate [Hz].
        repetitions: how many times the animation plays.
        camera: viewpoint; ``default_camera`` when omitted.

    Returns:
        The running ``Playback``.
    """
    vis = _start_server()
    try:
        animation, motion = build_scene(vis, plan_or_result, plan=plan, fps=fps, camera=camera)
        playback = Playback(vis, animation, motion, repetitions)
        playback.replay()
    except BaseException:
        _stop_server(vis)
        raise
    print(f"tossopt playback at {playback.url} (Ctrl-C to stop)", flush=True)
    if open_browser:
        webbrowser.open(playback.url, new=2)
    return playback
