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
# # 4 · The paper's goals, the three-pointer, and what the real robot can do
#
# The seed paper showed its arm throwing into bins 1.41, 4.24 and 7.07 m away, into a high goal
# 4 m up and a low goal 4 m down, and a basketball three-pointer from 7.25 m to a hoop 3 m up.
# Its simulated iiwa 7 had no real joint limits. This notebook
#
# 1. plans those throws under tossopt's `limits="seed"` profile (relaxed limits that are **not
#    physical**; they exist to compare with the seed) and plays the three-pointer;
# 2. asks for the same throws under the iiwa 7's **datasheet** limits and reads the planner's
#    explanations of why most are impossible;
# 3. maps how far the real robot can throw, by heading, height and approach angle.
#
# **Small mode.** With `TOSSOPT_NOTEBOOK_SMALL=1` (CI sets it) the reach maps use fewer headings,
# heights and angles; about a minute in all. The full maps take a few minutes.

# %%
# %matplotlib inline
import html
import math
import os
import time
from pathlib import Path

import numpy as np
from IPython.display import HTML, display
from matplotlib.figure import Figure

import tossopt
from tossopt.baselines import seed_plan
from tossopt.planner import get_planner
from tossopt.viz import figures, save_html

SMALL = os.environ.get("TOSSOPT_NOTEBOOK_SMALL") == "1"
OUT = Path("_out")
OUT.mkdir(exist_ok=True)
print("small mode" if SMALL else "full mode")

# %% [markdown]
# ## The goals
#
# Coordinates are the paper's (metres, robot base at the origin). The paper gives the
# three-pointer's distance and height but not its direction; here it is thrown at heading 135°,
# the direction of the seed's target grid. Like the seed, we ask for an approach of −45° or steeper.

# %%
THREE = 7.25 / math.sqrt(2)
goals = {
    "bin at 1.41 m": (-1.0, 1.0, 0.0),
    "bin at 4.24 m": (-3.0, 3.0, 0.0),
    "bin at 7.07 m": (-5.0, 5.0, 0.0),
    "high goal": (-1.0, 1.0, 4.0),
    "low goal": (-3.0, -3.0, -4.0),
    "three-pointer": (-THREE, THREE, 3.0),
}
approach = (math.radians(-89.0), math.radians(-45.0))
for name, goal in goals.items():
    print(f"{name:>14}: {goal}, {math.hypot(goal[0], goal[1]):.2f} m out, {goal[2]:+.0f} m up")

# %% [markdown]
# ## Under the seed's (relaxed) limits
#
# Three planners per goal:
#
# * `tossopt.plan(..., limits="seed")`, free stroke (every joint may move);
# * the same with `stroke="seed"`: the seed's own A4/A6 stroke, solved by tossopt's machinery
#   (jerk-limited ramps, exact checks);
# * the seed's own planner, `seed_plan` (differential evolution on its stroke; for the
#   three-pointer the paper widened the stroke to q4 2.1 → 0.6, q6 −1.95 → −0.3).
#
# `diagnose=False` returns a refusal at once, without the explanation (that comes below).

# %%
seed_robot = tossopt.load_robot("iiwa7", "seed")
datasheet = tossopt.load_robot("iiwa7", "datasheet")
THREE_POINTER_STROKE = {"pre": (0, 0, 0, 2.1, 0, -1.95, 0), "post": (0, 0, 0, 0.6, 0, -0.3, 0)}

relaxed = {}
print(f"{'goal':>14} | {'free stroke':>24} | {'seed stroke':>24} | {'seed_plan (DE)':>24}")
print(f"{'':>14} | {'speed  approach  joints':>24} | {'speed  approach  joints':>24} | {'speed  approach  joints':>24}")
for name, goal in goals.items():
    cells = []
    for stroke in ("free", "seed"):
        try:
            plan = get_planner("iiwa7", "seed", stroke).plan(goal, approach, diagnose=False)
        except tossopt.InfeasibleThrow:
            cells.append(f"{'not found':>24}")
            continue
        relaxed[name, stroke] = plan
        ratio = np.max(np.abs(plan.release.dq) / datasheet.limits.velocity)
        cells.append(f"{plan.release.speed:5.1f}  {math.degrees(plan.approach_angle):7.1f}°  {ratio:5.1f}×")
    options = THREE_POINTER_STROKE if name == "three-pointer" else {}
    sp = seed_plan(goal, seed_robot, **options)
    ratio = np.max(np.abs(sp.release_dq) / datasheet.limits.velocity)
    note = "" if sp.reached_target else " (missed)"
    cells.append(f"{np.linalg.norm(sp.release_velocity):5.1f}  {math.degrees(sp.approach_angle):7.1f}°  {ratio:5.1f}×{note}")
    print(f"{name:>14} | " + " | ".join(cells))
print("\nspeed: ball at release [m/s]; joints: peak joint speed / iiwa 7 datasheet limit")

# %% [markdown]
# Every goal can be thrown if the joints may go fast enough: up to several times the iiwa 7's
# datasheet speeds ("joints" column). Two observations:
#
# * The free stroke needs far less joint speed than the seed's A4/A6 stroke for the same goal,
#   about a third as much for the bins, because it spreads the work over all the joints. That is why
#   tossopt reaches about 3 m under the real limits, where the seed's stroke reaches far less (computed in the reach section below).
# * At the time of writing, the free stroke finds no throw for the high goal or the three-pointer
#   from cold starts ("not found"), although throws exist: the seed's stroke is a special case of
#   the free stroke, and with it tossopt finds them. The free problem's start strokes are built
#   for targets the real robot can reach, and these are far outside. This is a gap in the
#   planner's starts, not a limit of the robot.
#
# ### The three-pointer
#
# Here is the three-pointer as planned (seed limits, seed stroke). The playback shows the plan, not
# a simulation: at these speeds the seed profile's motors (3000 N·m) have nothing to do with a
# real iiwa.

# %%
shot = relaxed.get(("three-pointer", "seed")) or relaxed.get(("three-pointer", "free"))
if shot is None:
    print("no three-pointer plan was found above")
else:
    print(f"release at {np.round(shot.release.position, 2)} m, {shot.release.speed:.2f} m/s, flight {shot.flight_time:.2f} s, "
          f"arrives at {math.degrees(shot.approach_angle):.1f}°, lands {1e3 * shot.checks.landing_error:.2f} mm from the hoop")
    print("joint speeds at release / datasheet limit: "
          + ", ".join(f"A{j + 1} {abs(shot.release.dq[j]) / datasheet.limits.velocity[j]:.1f}×" for j in range(7)))
    page = save_html(shot, OUT / "three_pointer.html")
    display(HTML(f'<div><iframe srcdoc="{html.escape(page.read_text())}" width="100%" height="480" '
                 'style="border: 1px solid #ccc"></iframe></div>'))

# %% [markdown]
# ## Under the real limits
#
# Now the same goals under `limits="datasheet"`, letting the planner explain each refusal. An
# explanation costs a few seconds: the planner solves a reach problem (the farthest throw at that
# heading and height) and an approach-angle range problem.

# %%
def attempt(name, goal, **options):
    started = time.perf_counter()
    try:
        plan = tossopt.plan(goal, approach, **options)
    except tossopt.InfeasibleThrow as err:
        print(f"✗ {name} ({time.perf_counter() - started:.1f} s): {err}\n")
        return None
    print(f"✓ {name}: {plan.release.speed:.2f} m/s, approach {math.degrees(plan.approach_angle):.1f}°, "
          f"peak joint speed {plan.checks.max_speed_ratio:.0%} of the limit, torque {plan.checks.max_torque_ratio:.0%}\n")
    return plan


real = {name: attempt(name, goal) for name, goal in goals.items()}

# %% [markdown]
# Only the near bin and the low goal are real throws. The messages give the binding limits
# (mostly joint speed), the farthest distance at that heading and height, and the approach angles
# that would work. Here is one of them as attributes, ready for a program:

# %%
try:
    tossopt.plan(goals["bin at 4.24 m"], approach)
except tossopt.InfeasibleThrow as err:
    print(f"reason:          {err.reason}")
    print(f"max_distance:    {err.max_distance:.2f} m (the bin is {math.hypot(*goals['bin at 4.24 m'][:2]):.2f} m out)")
    print(f"feasible_angles: {err.feasible_angles}")

# %% [markdown]
# ## How far the real robot can throw
#
# `get_planner(...).max_reach(heading, height, approach_angle)` solves for the farthest target at a
# heading and height. The reach map shows it over headings and heights, at −45°, under datasheet
# limits.

# %%
planner = get_planner("iiwa7", "datasheet")
if SMALL:
    headings = np.radians([0.0, 120.0, 240.0])
    heights = np.array([0.0, 1.0])
else:
    headings = np.radians(np.arange(0.0, 360.0, 45.0))
    heights = np.array([-0.5, 0.0, 0.5, 1.0])
started = time.perf_counter()
reach = np.array([[planner.max_reach(h, z, math.radians(-45.0))[0] for h in headings] for z in heights])
print(f"{reach.size} reach problems in {time.perf_counter() - started:.1f} s")
print("max distance [m]   " + "  ".join(f"{math.degrees(h):5.0f}°" for h in headings))
for z, line in zip(heights, reach):
    print(f"  z = {z:+.1f} m       " + "  ".join(f"{d:6.2f}" for d in line))
display(figures.reach_map(headings, heights, reach, path=OUT / "reach_map.png",
                          title="iiwa 7, datasheet limits, approach −45°"))
seed_stroke_reach = get_planner("iiwa7", "datasheet", "seed").max_reach(0.0, 0.0, math.radians(-45.0))[0]
print("for comparison, the seed's A4/A6 stroke under the same limits (heading 0°, z = 0): "
      + (f"{seed_stroke_reach:.2f} m" if seed_stroke_reach > 0 else "the reach problem found no throw"))

# %% [markdown]
# The answer hardly depends on the heading, since joint A1 turns the whole arm. What matters is
# the height and the approach angle: steep arrivals need high, slow arcs, and shallow ones need
# speed along the floor. Reach against the approach angle, at floor height:

# %%
angles_deg = [-30.0, -45.0, -70.0] if SMALL else [-20.0, -30.0, -45.0, -60.0, -70.0, -80.0]
started = time.perf_counter()
by_angle = [planner.max_reach(0.0, 0.0, math.radians(a))[0] for a in angles_deg]
print(f"{len(angles_deg)} reach problems in {time.perf_counter() - started:.1f} s")
figure = Figure(figsize=(6, 3.5), layout="constrained")
ax = figure.subplots()
ax.plot(angles_deg, by_angle, "o-")
for a, d in zip(angles_deg, by_angle):
    ax.annotate(f"{d:.2f} m", (a, d), textcoords="offset points", xytext=(0, 6), ha="center", fontsize="small")
ax.set_xlabel("approach angle [deg]")
ax.set_ylabel("max throw distance [m]")
ax.set_title("iiwa 7, datasheet limits, heading 0°, z = 0")
ax.grid(alpha=0.3)
display(figure)

# %% [markdown]
# ## What the real iiwa 7 can and cannot do
#
# * **Can**: throw the ball about 3 m along the floor at −45°, in any direction, within
#   every joint speed, acceleration, jerk and torque limit (notebook 2 shows the checks). It can
#   also throw downwards, as into the low goal 4 m below.
# * **Cannot**: the seed's far bins (4.24 and 7.07 m), the high goal (4 m up) or the
#   three-pointer. At the real joint speeds the ball leaves at about 4 m/s; the three-pointer
#   needs about 10 m/s. No joint motion changes that, so the planner says no and explains why
#   rather than plan a throw the robot cannot make.
# * The seed's published far throws were possible only because its simulation enforced no joint
#   limits. `limits="seed"` reproduces them for comparison, and is labelled not physical for that reason.
