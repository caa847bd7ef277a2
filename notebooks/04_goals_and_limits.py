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
# **Small mode.** With `TOSSOPT_NOTEBOOK_SMALL=1` (the tests set it) the reach maps use fewer
# headings, heights and angles. The slow cells print how long they took.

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
from tossopt.cli import verified_reach
from tossopt.planning.planner import get_planner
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
# `diagnose=False` asks tossopt's planners for their quick search only (the release table's best
# starts): a refusal would come at once, unexplained, and might miss a throw the full search of
# `tossopt.plan` finds. The explanations come in the next section.

# %%
seed_robot = tossopt.load_robot("iiwa7", "seed")
datasheet = tossopt.load_robot("iiwa7", "datasheet")
THREE_POINTER_STROKE = {"pre": (0, 0, 0, 2.1, 0, -1.95, 0), "post": (0, 0, 0, 0.6, 0, -0.3, 0)}

relaxed, joints = {}, {}
print(f"{'goal':>14} | {'free stroke':>24} | {'seed stroke':>24} | {'seed_plan (DE)':>24}")
print(f"{'':>14} | {'speed  approach  joints':>24} | {'speed  approach  joints':>24} | {'speed  approach  joints':>24}")
started = time.perf_counter()
for name, goal in goals.items():
    cells = []
    for stroke in ("free", "seed"):
        try:
            plan = get_planner("iiwa7", "seed", stroke).plan(goal, approach, diagnose=False)
        except tossopt.InfeasibleThrow:
            cells.append(f"{'not found':>24}")
            continue
        relaxed[name, stroke] = plan
        joints[name, stroke] = ratio = np.max(np.abs(plan.release.dq) / datasheet.limits.velocity)
        cells.append(f"{plan.release.speed:5.1f}  {math.degrees(plan.approach_angle):7.1f}°  {ratio:5.1f}×")
    options = THREE_POINTER_STROKE if name == "three-pointer" else {}
    sp = seed_plan(goal, seed_robot, **options)
    ratio = np.max(np.abs(sp.release_dq) / datasheet.limits.velocity)
    note = "" if sp.reached_target else " (missed)"
    cells.append(f"{np.linalg.norm(sp.release_velocity):5.1f}  {math.degrees(sp.approach_angle):7.1f}°  "
                 f"{ratio:5.1f}×{note}")
    print(f"{name:>14} | " + " | ".join(cells))
print("\nspeed: ball at release [m/s]; joints: peak joint speed / iiwa 7 datasheet limit "
      f"({time.perf_counter() - started:.1f} s)")
shares = [joints[name, "free"] / joints[name, "seed"] for name in goals
          if (name, "free") in joints and (name, "seed") in joints]
if shares:
    print(f"the free stroke's peak joint speed is {min(shares):.0%}–{max(shares):.0%} of the seed stroke's, "
          "goal by goal")

# %% [markdown]
# Every goal can be thrown if the joints may go fast enough: the "joints" column says how many
# times the iiwa 7's datasheet speeds each throw needs. The free stroke needs less joint speed
# than the seed's A4/A6 stroke for every goal (the last line gives the share), because it spreads
# the work over all the joints. That is why tossopt throws under the real limits where the seed's
# stroke barely throws at all (the reach section below computes both).
#
# ### The three-pointer
#
# Here is the three-pointer as planned (seed limits, seed stroke). The playback shows the plan, not
# a simulation: at these speeds the seed profile's motors (their torque limits are printed below)
# have nothing to do with a real iiwa.

# %%
shot = relaxed.get(("three-pointer", "seed")) or relaxed.get(("three-pointer", "free"))
if shot is None:
    print("no three-pointer plan was found above")
else:
    print(f"release at {np.round(shot.release.position, 2)} m, {shot.release.speed:.2f} m/s, "
          f"flight {shot.flight_time:.2f} s, arrives at {math.degrees(shot.approach_angle):.1f}°, "
          f"lands {1e3 * shot.checks.landing_error:.1e} mm from the hoop")
    print("joint speeds at release / datasheet limit: "
          + ", ".join(f"A{j + 1} {abs(shot.release.dq[j]) / datasheet.limits.velocity[j]:.1f}×" for j in range(7)))
    print(f"torque limits: seed profile {seed_robot.limits.effort.max():.0f} N·m, "
          f"datasheet {datasheet.limits.effort.min():.0f}–{datasheet.limits.effort.max():.0f} N·m")
    page = save_html(shot, OUT / "three_pointer.html")
    display(HTML(f'<div><iframe srcdoc="{html.escape(page.read_text())}" width="100%" height="480" '
                 'style="border: 1px solid #ccc"></iframe></div>'))

# %% [markdown]
# ## Under the real limits
#
# Now the same goals under `limits="datasheet"`, letting the planner explain each refusal. An
# explanation costs extra solves (each refusal prints its time): the planner solves a reach
# problem (the farthest throw at that heading and height) and an approach-angle range problem.

# %%
def attempt(name, goal, **options):
    """Plan and print the throw or the refusal; returns the plan or the refusal."""
    started = time.perf_counter()
    try:
        plan = tossopt.plan(goal, approach, **options)
    except tossopt.InfeasibleThrow as err:
        print(f"✗ {name} ({time.perf_counter() - started:.1f} s): {err}\n")
        return err
    print(f"✓ {name}: {plan.release.speed:.2f} m/s, approach {math.degrees(plan.approach_angle):.1f}°, "
          f"peak joint speed {plan.checks.max_speed_ratio:.0%} of the limit, "
          f"torque {plan.checks.max_torque_ratio:.0%}\n")
    return plan


real = {name: attempt(name, goal) for name, goal in goals.items()}

# %% [markdown]
# Only the near bin and the low goal are real throws. Each refusal says why: a goal too far
# comes with the farthest throw found at its heading and height and the limits that bind there; a
# goal too high, with the news that no throw arrives there at the requested angle. Here is one
# of them as attributes, ready for a program:

# %%
try:
    tossopt.plan(goals["bin at 4.24 m"], approach)
except tossopt.InfeasibleThrow as err:
    bin_refusal = err
    print(f"reason:          {err.reason}")
    print(f"max_distance:    {err.max_distance:.2f} m (the bin is {math.hypot(*goals['bin at 4.24 m'][:2]):.2f} m out)")
    print(f"feasible_angles: {err.feasible_angles}")

# %% [markdown]
# ## How far the real robot can throw
#
# Two figures answer "how far":
#
# * `get_planner(...).max_reach(heading, height, approach_angle)` solves the **reach problem**: the
#   farthest target at a heading and height, as one local optimisation. It is fast, but it is not
#   a plan: it leaves out checks a plan must pass (the whole motion's limits, collisions, a clean
#   release), and a local solve may stop short of the true optimum.
# * The **verified** distance is one `plan()` actually plans: starting at the reach problem's
#   optimum, `tossopt.cli.verified_reach` steps out on a 1 cm grid while the planner returns a
#   checked throw (or in, until it does), to the farthest distance it plans (as `tossopt reach` does).
#
# The map shows the verified distance at −45° under datasheet limits, with the reach problem's
# optimum dashed in the polar plot; both tables are printed.

# %%
planner = get_planner("iiwa7", "datasheet")
APPROACH = math.radians(-45.0)
if SMALL:
    headings = np.radians([0.0, 120.0, 240.0])
    heights = np.array([0.0, 1.0])
else:
    headings = np.radians(np.arange(0.0, 360.0, 45.0))
    heights = np.array([-0.5, 0.0, 0.5, 1.0])


def planned_at(heading, height):
    """plans(distance): whether plan() returns a throw that far [m] at this heading and height."""
    def plans(distance):
        try:
            planner.plan((distance * math.cos(heading), distance * math.sin(heading), height), APPROACH)
        except tossopt.InfeasibleThrow:
            return False
        return True
    return plans


started = time.perf_counter()
optimum = np.array([[planner.max_reach(h, z, APPROACH)[0] for h in headings] for z in heights])
print(f"{optimum.size} reach problems in {time.perf_counter() - started:.1f} s")
started = time.perf_counter()
verified = np.array([[verified_reach(optimum[i, j], planned_at(h, z), resolution=0.01) for j, h in enumerate(headings)]
                     for i, z in enumerate(heights)])
print(f"verified by planning in {time.perf_counter() - started:.1f} s")
for label, table in (("reach problem's optimum [m]", optimum), ("verified: planned by plan() [m]", verified)):
    print(f"\n{label:<32}" + "  ".join(f"{math.degrees(h):5.0f}°" for h in headings))
    for z, line in zip(heights, table):
        print(f"  z = {z:+.1f} m" + " " * 21 + "  ".join("     —" if not d > 0 else f"{d:6.2f}" for d in line))
display(figures.reach_map(headings, heights, verified, optimum=optimum, path=OUT / "reach_map.png",
                          label="farthest throw planned [m]",
                          title="iiwa 7, datasheet limits, approach −45°: verified "
                                "(dashed: the reach problem's optimum)"))
seed_planner = get_planner("iiwa7", "datasheet", "seed")
seed_stroke_reach = {angle: seed_planner.max_reach(0.0, 0.0, angle)[0] for angle in (APPROACH, None)}
for angle, distance in seed_stroke_reach.items():
    print(f"for comparison, the seed's A4/A6 stroke under the same limits (heading 0°, z = 0, "
          f"{'any approach angle' if angle is None else 'approach −45°'}): reach problem's optimum "
          + (f"{distance:.2f} m" if distance > 0 else "none (it found no throw)"))

# %% [markdown]
# Joint A1 turns the whole arm, so the robot's reach should not depend on the heading: the spread
# along a row of the tables is the local solves stopping at different optima. The verified
# distance is at most the reach problem's optimum, where its search starts. What matters is the
# height and the approach angle: steep arrivals need high, slow arcs, and shallow ones need speed
# along the floor, so the reach is longest in between. Reach against the approach angle, at floor
# height:

# %%
angles_deg = [-30.0, -45.0, -70.0] if SMALL else [-20.0, -30.0, -45.0, -60.0, -70.0, -80.0]
started = time.perf_counter()
by_angle = [planner.max_reach(0.0, 0.0, math.radians(a))[0] for a in angles_deg]
print(f"{len(angles_deg)} reach problems in {time.perf_counter() - started:.1f} s (the reach problem's optimum, "
      "not verified):")
print("  " + ", ".join(f"{a:.0f}°: {d:.2f} m" for a, d in zip(angles_deg, by_angle)))
figure = Figure(figsize=(6, 3.5), layout="constrained")
ax = figure.subplots()
ax.plot(angles_deg, by_angle, "o-")
for a, d in zip(angles_deg, by_angle):
    ax.annotate(f"{d:.2f} m", (a, d), textcoords="offset points", xytext=(0, 6), ha="center", fontsize="small")
ax.set_xlabel("approach angle [deg]")
ax.set_ylabel("reach problem's optimum [m]")
ax.set_title("iiwa 7, datasheet limits, heading 0°, z = 0")
ax.grid(alpha=0.3)
display(figure)

# %% [markdown]
# ## What the real iiwa 7 can and cannot do
#
# Plan the farthest verified throw along the floor once more, and set its release speed beside
# the three-pointer's (planned above under the seed's limits):

# %%
i, j = list(heights).index(0.0), 0
farthest = planner.plan((verified[i, j] * math.cos(headings[j]), verified[i, j] * math.sin(headings[j]), 0.0), APPROACH)
print(f"farthest verified throw along the floor at −45°: {verified[i, j]:.2f} m, ball leaves at "
      f"{farthest.release.speed:.2f} m/s, peak joint speed {farthest.checks.max_speed_ratio:.0%} of the limit")
if shot is not None:
    print(f"the three-pointer (seed limits): {shot.release.speed:.2f} m/s at release, "
          f"{shot.release.speed / farthest.release.speed:.1f}× that speed")

# %% [markdown]
# * **Can**: throw the ball along the floor at −45° as far as the verified map shows, in every
#   direction mapped, within every joint speed, acceleration, jerk and torque limit (notebook 2
#   shows the checks). It can also throw downwards, as into the low goal 4 m below.
# * **Cannot**: the seed's far bins, the high goal (4 m up) or the three-pointer. The
#   three-pointer needs far more release speed than the robot's farthest throw along the floor
#   (the ratio above). No joint motion changes that, so the planner says no and explains why rather
#   than plan a throw the robot cannot make.
# * The seed's published far throws were possible only because its simulation enforced no joint
#   limits. `limits="seed"` reproduces them for comparison, and is labelled not physical for that reason.
