# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 5 · Bring your own arm
#
# tossopt plans throws for any arm whose first joint turns it about the vertical axis, with a
# two-finger parallel gripper. This notebook loads an arm from its URDF file, gives it its limits,
# its gripper and a ball, and then plans a throw, checks it in MuJoCo physics, plays it back and
# measures how far the arm throws.
#
# The arm here is the Franka Emika Panda as example-robot-data ships it (`panda.urdf`, meshes
# named `package://example-robot-data/…`); the steps are the same for a URDF of your own.
# (`tossopt.load_robot("panda")` gives the same robot in one line.)
#
# Files are written to `_out/` next to where the notebook runs. Each step prints how long it took.

# %%
# %matplotlib inline
import math
import time
from pathlib import Path

from IPython.display import display

import tossopt
from tossopt.description import Placement, example_robot_data_dir, example_robot_file
from tossopt.gripper import Gripper
from tossopt.planning.planner import Planner
from tossopt.viz import figures

OUT = Path("_out")
OUT.mkdir(exist_ok=True)

# %% [markdown]
# ## 1 · The URDF and where its meshes are
#
# example-robot-data is a data-only package: its files are found through the installed
# distribution. `package_dirs` tells tossopt where `package://` names point.

# %%
urdf = example_robot_file("robots/panda_description/urdf/panda.urdf")
share = example_robot_data_dir()
print(urdf.relative_to(share))

# %% [markdown]
# ## 2 · Limits, gripper and ball
#
# A URDF has no acceleration or jerk limits, and its speed limits are often placeholders, so the
# limits are given here: Franka's published figures (the FCI documentation). For an arm whose
# maker publishes no acceleration, state what you assume (see `robots/limits.json` for the UR5
# and the xArm 7).
#
# The gripper's facts go into the release check (the ball must clear the opening fingers) and the
# simulation (finger speed and force). The Franka Hand opens at 0.05 m/s per finger (Franka's
# interface limits the width's speed to 0.1 m/s), far slower than a WSG 50's 0.42 m/s. The ball
# frame is the grasp's convention: its x axis is the fingers' closing axis, its y axis points out
# of the palm. On the Panda it is added 0.1034 m
# along the hand's z axis, between the finger pads; the hand closes along its own y axis, so
# `rpy = (π/2, 0, π/2)` turns the frame's x onto the hand's y and its y onto the hand's z.
# The seed's 8 cm ball does not fit a hand that opens to 8 cm: a 5 cm ball does.

# %%
limits = tossopt.Limits(
    position_lower=[-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973],
    position_upper=[2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973],
    velocity=[2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61],
    acceleration=[15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0],
    jerk=[7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0],
    effort=[87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0],
)
hand = Gripper(
    finger_joints=("panda_finger_joint1", "panda_finger_joint2"),
    links=("panda_hand", "panda_leftfinger", "panda_rightfinger"),
    max_force=70.0, max_speed=0.05, max_acceleration=1.0, stroke_per_finger=0.04,
    palm_box={"center": (-0.0018, -0.0834, 0.0), "half_size": (0.1022, 0.046, 0.0317)},
    finger_box={"center_y": 0.00025, "half_size": (0.0076, 0.00925, 0.00875)},
)
robot = tossopt.Robot.from_urdf(
    urdf, limits=limits, gripper=hand, ball=tossopt.robot.Ball(radius=0.025, mass=0.007),
    package_dirs=[share], name="my_panda",
    object_placement=Placement("panda_hand", (0.0, 0.0, 0.1034), (math.pi / 2, 0.0, math.pi / 2)),
)
print(robot)

# %% [markdown]
# ## 3 · Plan a throw
#
# A `Planner` is built once per robot (the problem, the release table and the collision model)
# and then plans any target.

# %%
started = time.perf_counter()
planner = Planner(robot)
target = (1.5, 0.4, 0.0)
plan = planner.plan(target, math.radians(-45))
print(plan.summary())
planned_miss = plan.checks.landing_error
print(f"planned in {time.perf_counter() - started:.1f} s")

# %% [markdown]
# ## 4 · Check it in physics
#
# MuJoCo loads the same URDF (its STL collision meshes; MuJoCo cannot read the DAE visual
# meshes), drives the arm with torque motors clipped at the effort limits and the fingers with
# force-limited servos at the hand's 70 N, and opens the hand early by its measured delay.

# %%
started = time.perf_counter()
result = tossopt.simulate(plan)
print(result.summary())
print("limits exceeded:", result.limit_violations() or "none")
print(f"simulated in {time.perf_counter() - started:.1f} s")
display(figures.joint_trajectories(result, plan=plan, path=OUT / "my_panda_joints.png"))

# %% [markdown]
# ## 5 · Play it back
#
# One HTML file that opens offline in any browser. Visual meshes larger in all than
# `tossopt.viz.scene.COMPACT_MESH_BYTES` (the Panda's DAE files are) are drawn as the convex hulls
# of the collision meshes instead (the shapes the collision check uses), so the file stays small;
# `tossopt.viz.play(result)` shows the visual meshes in a live viewer.

# %%
html = tossopt.viz.save_html(result, OUT / "my_panda.html")
html_size = html.stat().st_size
print(f"{html}: {html_size / 1e6:.2f} MB")

# %% [markdown]
# ## 6 · How far does it throw?
#
# The reach problem (the throw with the target's distance set free) gives a local optimum along
# a heading, which leaves out checks a plan must pass; the verified reach is the farthest
# distance, on a 1 cm grid, that `plan()` itself plans, searched from that optimum (what
# `tossopt reach --robot panda` does over headings and heights).

# %%
from tossopt.cli.reach import verified_reach  # noqa: E402


def plans(distance: float) -> bool:
    try:
        planner.plan((distance, 0.0, 0.0), math.radians(-45))
        return True
    except tossopt.InfeasibleThrow:
        return False


started = time.perf_counter()
reach, _ = planner.max_reach(0.0, 0.0, math.radians(-45))
reach_verified = verified_reach(reach, plans)
print(f"heading 0, z = 0, -45 deg: reach problem {reach:.2f} m, verified by planning {reach_verified:.2f} m")
print(f"in {time.perf_counter() - started:.1f} s")
