"""What a throw's playback shows: the robot, ball, target, release point and arc, a camera, the animation.

The arm and its fingers are drawn by Pinocchio's ``MeshcatVisualizer`` from the robot's full
model (arm joints plus both fingers); the ball, the target, the release point and the predicted
arc are meshcat objects beside it, all under the ``tossopt`` node. The motion becomes a meshcat
``Animation`` at ``fps`` frames a second, keyed at the motion's own times, so it plays in real time.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path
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

from ..checks.geometry import convex_hulls
from ..errors import InvalidRequest
from ..robot import Robot
from .motion import ThrowMotion, motion_of

COMPACT_MESH_BYTES = 1_500_000
"""Largest total size [bytes] of visual meshes a self-contained playback embeds (files stay ≤ 3 MB)."""
DEFAULT_FPS = 30.0
"""Animation frame rate [Hz]."""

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

    def __post_init__(self) -> None:
        for name in ("position", "target"):
            value = getattr(self, name)
            try:
                point = np.asarray(value, dtype=float).reshape(3)
            except (TypeError, ValueError) as exc:
                raise InvalidRequest(f"camera {name} must be three numbers (x, y, z) [m], got {value!r}") from exc
            if not np.all(np.isfinite(point)):
                raise InvalidRequest(f"camera {name} must be finite, got {point.tolist()}")
            object.__setattr__(self, name, tuple(float(v) for v in point))

    def __repr__(self) -> str:
        def point(values: tuple[float, ...]) -> str:
            return "(" + ", ".join(f"{round(v, 3) + 0.0:g}" for v in values) + ")"

        return f"Camera(position={point(self.position)}, target={point(self.target)})"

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


def mesh_bytes(geometry: pin.GeometryModel) -> int:
    """The size [bytes] of the mesh files a geometry model draws (each file once)."""
    files = {str(g.meshPath) for g in geometry.geometryObjects if g.meshPath}
    return sum(Path(f).stat().st_size for f in files if Path(f).is_file())


def robot_geometry(robot: Robot, *, compact: bool = False) -> pin.GeometryModel:
    """What playback draws of ``robot``: the URDF's visual geometry (meshes or primitives).

    ``compact``: for a self-contained file, whose size the meshes make: if the visual meshes
    are larger than :data:`COMPACT_MESH_BYTES`, the convex hulls of the collision geometry
    instead (the shapes the collision checks use; a few hundred triangles a link).
    """
    visual = pin.buildGeomFromUrdf(robot.full_model, str(robot.urdf_path), pin.GeometryType.VISUAL)
    if not compact or mesh_bytes(visual) <= COMPACT_MESH_BYTES:
        return visual
    collision = pin.buildGeomFromUrdf(robot.full_model, str(robot.urdf_path), pin.GeometryType.COLLISION)
    convex_hulls(collision)
    for g in collision.geometryObjects:
        g.meshColor = np.array([0.85, 0.85, 0.88, 1.0])
        g.overrideMaterial = True
    return collision


def _visualizer(motion: ThrowMotion, vis: meshcat.Visualizer, compact: bool) -> MeshcatVisualizer:
    robot = motion.robot
    viz = MeshcatVisualizer(robot.full_model, None, robot_geometry(robot, compact=compact))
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
    camera: Camera | None = None, compact: bool = False,
) -> tuple[meshcat.animation.Animation, ThrowMotion]:
    """Draw a throw into ``vis``: robot at its start pose, ball, target, release point, arc, camera.

    Args:
        vis: a connected ``meshcat.Visualizer``.
        plan_or_result: a Plan, a SimResult or a ``ThrowMotion``.
        plan: the Plan a SimResult came from, if the result does not carry it (it draws the
            predicted arc and release point; without it they come from the result's records).
        fps: animation frame rate [Hz].
        camera: viewpoint; ``default_camera`` of the motion when omitted.
        compact: draw the robot as :func:`robot_geometry` does for a self-contained file.

    Returns:
        The animation (not yet sent: ``vis.set_animation(animation)`` plays it) and the motion,
        resampled at ``fps``.

    Raises:
        InvalidRequest: (a ``ValueError`` too) if ``fps`` is not positive.
    """
    if not fps > 0:
        raise InvalidRequest(f"fps must be positive, got {fps} Hz")
    motion = motion_of(plan_or_result, plan).resampled(fps)
    viz = _visualizer(motion, vis, compact)
    viz.display(motion.full_configurations()[0])
    _draw_markers(vis, motion)
    (camera or default_camera(motion)).apply(vis)
    return _animation(viz, motion, fps), motion
