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
# # 2 · Planning one throw, looking inside it, and watching it
#
# This notebook plans a single throw with the KUKA iiwa 7 under its **datasheet** (real) joint
# limits, then takes the result apart:
#
# 1. the release state: where, how fast and when the ball leaves the gripper;
# 2. the joint motion against the limits (the figure), and the plan's independent checks;
# 3. the same throw in MuJoCo physics, with a contact gripper and a real ball;
# 4. a playback you can rotate, inline in this notebook (a self-contained meshcat HTML file);
# 5. what you get for targets the robot cannot reach: an `InfeasibleThrow` that says why;
# 6. warm starts for neighbouring targets.
#
# Each step prints how long it took. Files are written to `_out/` next to where the notebook runs.

# %%
# %matplotlib inline
import html
import math
import time
from pathlib import Path

import numpy as np
from IPython.display import HTML, display

import tossopt
from tossopt import ballistics, viz
from tossopt.viz import figures

OUT = Path("_out")
OUT.mkdir(exist_ok=True)

# %% [markdown]
# ## Plan
#
# The target is 1.8 m in front and 0.6 m to the left of the robot's base, on the floor the robot
# stands on (`z = 0`). The ball should arrive at −45°, coming down. Angles are in radians
# throughout the API.

# %%
target = (1.8, 0.6, 0.0)
started = time.perf_counter()
plan = tossopt.plan(target, approach_angle=np.radians(-45))
print(f"planned in {time.perf_counter() - started:.2f} s (the first call also builds the planner: "
      "its IPOPT problem and its table of release states)")
solver = plan.solver
print(f"IPOPT: {solver.status} after {solver.iterations} iterations, from the start '{solver.start}' "
      f"({solver.starts_tried} start(s) tried)")

# %% [markdown]
# The planner scores a table of the arm's release states in closed form, and IPOPT polishes the
# best of them into a throw; `plan.solver` says which start it was and how IPOPT did.
#
# ## The release state
#
# Everything after the release is projectile motion (notebook 1). The plan's `release` holds the
# arm's joint state at that instant and the ball's state it implies.

# %%
release = plan.release
limits = plan.robot.limits
print(f"release at t = {release.time:.3f} s into a {plan.trajectory.duration:.3f} s motion")
print(f"ball at {np.round(release.position, 3)} m, velocity {np.round(release.velocity, 3)} m/s "
      f"({release.speed:.2f} m/s)")
print(f"flight {plan.flight_time:.3f} s, lands at {np.round(plan.landing, 4)} m, "
      f"approach {np.degrees(plan.approach_angle):.2f}°\n")
print("joint   q [deg]   dq [deg/s]   |dq| / limit")
for j in range(7):
    print(f"  A{j + 1}  {np.degrees(release.q[j]):8.1f}  {np.degrees(release.dq[j]):11.1f}"
          f"   {abs(release.dq[j]) / limits.velocity[j]:8.0%}")

# %% [markdown]
# Don't take the planner's word for the landing. Fly the release state with the closed form
# (`ballistics.descending_crossing`, the ball crossing the target's height on the way down):

# %%
crossing = ballistics.descending_crossing(release.position, release.velocity, target[2])
planned_miss = float(np.linalg.norm(crossing.position - target))
print(f"closed-form landing {np.round(crossing.position, 5)} m, {1e3 * planned_miss:.1e} mm "
      f"from the target, arriving at {math.degrees(crossing.approach_angle):.4f}°")

# %% [markdown]
# ## The joint motion against the limits
#
# The arm rests at `q_pre`, moves along a straight line in joint space, lets go at the fraction λ
# of the stroke and comes to rest at `q_post`. Two jerk-limited Ruckig segments move it along that
# line. In the figure the dotted lines are the limits and the vertical line is the release instant.
# The bottom row shows the finger gap (the gripper opens at release) and the ball's speed.

# %%
display(figures.joint_trajectories(plan, path=OUT / "joints.png"))

# %% [markdown]
# The same numbers, from the trajectory itself (`plan.trajectory.sample` at 1 ms): the peak of
# each quantity over the whole motion, as a share of its limit.

# %%
times = plan.trajectory.times(1e-3)
q, dq, ddq, dddq = plan.trajectory.sample(times)
print("joint   range used   peak speed   peak accel.   peak jerk")
for j in range(7):
    # the share of the limit on the side the joint moves to (the ranges straddle zero)
    used = np.maximum(q[:, j] / limits.position_upper[j], q[:, j] / limits.position_lower[j]).max()
    print(f"  A{j + 1}   {used:9.0%}   {np.abs(dq[:, j]).max() / limits.velocity[j]:10.0%}   "
          f"{np.abs(ddq[:, j]).max() / limits.acceleration[j]:10.0%}   "
          f"{np.abs(dddq[:, j]).max() / limits.jerk[j]:9.0%}")

# %% [markdown]
# ### The checks
#
# A plan is only returned once it passes checks that do not trust the optimiser: the release
# state is re-read from the trajectory, the ball from Pinocchio's numeric kinematics, the landing
# from the closed form, the joint limits over the whole motion, the joint torques from Pinocchio's
# inverse dynamics (ball included) along the sampled motion, and the clearances between the links,
# the ball and the floor from coal's distances. `plan.checks` keeps the residuals:

# %%
for key, value in plan.checks.to_dict().items():
    print(f"{key:>24}: {np.round(value, 6) if isinstance(value, list) else f'{value:.6g}'}")

# %% [markdown]
# ## The same throw in physics
#
# `tossopt.simulate` runs the plan in MuJoCo: torque-limited motors track the joint trajectory
# at 1 kHz, two force-limited fingers hold a 4 cm ball by contact and friction, and the gripper
# is told to open early by its measured opening delay, so that the ball leaves at the planned instant.
# The ball then flies freely. The landing error is measured as the seed paper did: at the last
# sample above the target height.

# %%
started = time.perf_counter()
result = tossopt.simulate(plan)
print(f"simulated in {time.perf_counter() - started:.2f} s")
print(f"landed at {np.round(result.landing, 3)} m: {1e3 * result.xy_error:.1f} mm from the target "
      f"(the plan's closed form: {1e3 * planned_miss:.1e} mm), "
      f"approach error {math.degrees(result.angle_error):+.2f}°, "
      f"heading error {math.degrees(result.heading_error):+.3f}°")
print(f"ball state at separation minus plan: {np.round(1e3 * result.release_position_error, 1)} mm, "
      f"{np.round(result.release_velocity_error, 3)} m/s")

# %% [markdown]
# The simulated ball misses by more than the planned one (compare the two figures on the first
# line): the fingers, the contact and the tracking of the arm all differ slightly from the ideal
# release, as the last line shows. Simulated (dashed) against planned (solid):

# %%
display(figures.joint_trajectories(result, plan=plan, path=OUT / "joints_simulated.png"))

# %% [markdown]
# ## Watch it
#
# `tossopt.viz.save_html` writes one self-contained HTML file (meshcat's viewer, the arm, the
# fingers, the ball, the predicted arc and the target, animated in real time) that opens offline
# in any browser. Below it is embedded in the notebook: drag to rotate, scroll to zoom, and use
# meshcat's "Animations" menu to replay. (`tossopt.viz.play(result)` would instead start a live
# meshcat server; this notebook avoids servers so it runs anywhere, CI included.)

# %%
started = time.perf_counter()
page = viz.save_html(result, OUT / "throw.html", plan=plan)
print(f"wrote {page} ({page.stat().st_size / 1e6:.2f} MB) in {time.perf_counter() - started:.2f} s")
display(HTML(f'<div><iframe srcdoc="{html.escape(page.read_text())}" width="100%" height="480" '
             'style="border: 1px solid #ccc"></iframe></div>'))

# %% [markdown]
# ## Targets the robot cannot reach
#
# Ask for a throw 6 m along the floor and the planner refuses with an `InfeasibleThrow`. Its
# message says which limits bind, how far the robot can throw at that heading and height, and
# which approach angles would work. The same facts are attributes, for programs. Finding them
# costs the planner extra solves (the time is printed), which it spends only when it has to refuse.

# %%
def explain(target, approach_angle, **options):
    """Plan, and print the refusal's message and attributes; returns the plan or the refusal."""
    started = time.perf_counter()
    try:
        planned = tossopt.plan(target, approach_angle, **options)
    except tossopt.InfeasibleThrow as err:
        print(f"InfeasibleThrow (diagnosed in {time.perf_counter() - started:.1f} s):\n  {err}\n")
        print(f"  .reason          {err.reason!r}")
        print(f"  .max_distance    {err.max_distance}")
        angles = err.feasible_angles
        in_degrees = None if angles is None else tuple(round(math.degrees(a), 1) for a in angles)
        print(f"  .feasible_angles {in_degrees} (deg)")
        return err
    print("planned: this one is reachable")
    return planned


far = explain((6.0, 0.0, 0.0), np.radians(-45))

# %% [markdown]
# The approach angle matters as much as the distance: steep arrivals need high, slow arcs, which
# take more speed. A target closer than that reach, at (2.5, 0.5, 0) m, is refused at −80°, and
# the error lists the approach angles that work there:

# %%
steep = explain((2.5, 0.5, 0.0), np.radians(-80))

# %% [markdown]
# Take the error at its word: a throw at the middle of that range plans.

# %%
middle = sum(steep.feasible_angles) / 2
middle_plan = tossopt.plan((2.5, 0.5, 0.0), middle)
print(f"requested {math.degrees(middle):.1f}°: planned, arriving at {math.degrees(middle_plan.approach_angle):.2f}°, "
      f"release speed {middle_plan.release.speed:.2f} m/s")

# %% [markdown]
# Malformed requests fail at once with an `InvalidRequest` that says what is allowed. The most
# common mistake is passing degrees:

# %%
try:
    tossopt.plan(target, approach_angle=-45)
except tossopt.InvalidRequest as err:
    print("InvalidRequest:", err)

# %% [markdown]
# ## Neighbouring throws: warm starts
#
# A plan can seed the next one. Plan a target 10 cm away twice, from the planner's own starts
# (cold) and warm-started from the plan above: the warm start begins next to a throw to the new
# target, so IPOPT needs fewer iterations. The two may settle on different throws; both passed
# every check.

# %%
neighbour_target = (1.9, 0.6, 0.0)
started = time.perf_counter()
cold = tossopt.plan(neighbour_target, np.radians(-45))
cold_ms = (time.perf_counter() - started) * 1e3
started = time.perf_counter()
neighbour = tossopt.plan(neighbour_target, np.radians(-45), warm_start=plan)
warm_ms = (time.perf_counter() - started) * 1e3
for name, p, ms in (("cold", cold, cold_ms), ("warm", neighbour, warm_ms)):
    print(f"{name}: {ms:4.0f} ms, start '{p.solver.start}', IPOPT iterations {p.solver.iterations:3d}, "
          f"release speed {p.release.speed:.2f} m/s")

# %% [markdown]
# Next: **03_seed_comparison.ipynb** compares these throws with the seed project's method.
