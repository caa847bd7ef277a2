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
# # 3 · tossopt against the seed's method
#
# The seed project ("Throwing in Drake", MIT 6.881, 2020) threw with the same arm, using a simpler
# recipe:
#
# * a **fixed stroke**: joint A1 turns the arm to the target's heading, then joints A4 and A6
#   sweep at constant speed from `q_pre` to `q_post` over τ seconds. The sweep starts as a
#   velocity step from rest, with no ramp;
# * release at the fraction λ of the stroke, with (τ, λ) chosen by differential evolution to make
#   the predicted arc pass through the target's height at the target's distance, arriving at
#   −45° or steeper (its eq. 15, Fig. 4);
# * a gripper that opens when the measured launch angle passes the planned one plus a threshold,
#   with commands at 20 Hz;
# * **no joint limits**: its simulated robot had placeholder limits.
#
# tossopt plans every joint's motion under the real (datasheet) limits, with jerk-limited ramps,
# a clean-release condition and independent checks, and releases at the planned instant.
# `tossopt.baselines.seed_plan` rebuilds the seed's planner faithfully, on the same robot model.
#
# This notebook throws both at targets from the seed's grid (its Fig. 5: integer points in
# [−5, −1] × [1, 5] × [−3, 3] m) and compares:
#
# 1. the landing errors in simulation (a table and two maps);
# 2. the seed's cost landscape (its Fig. 4);
# 3. the joint speeds each method needs, against the real iiwa 7's limits.
#
# **Small mode.** With `TOSSOPT_NOTEBOOK_SMALL=1` in the environment (the tests set it) the grid
# shrinks to four of its targets. The cells print how long they took.

# %%
# %matplotlib inline
import math
import os
import time
from pathlib import Path

import numpy as np
from IPython.display import display
from matplotlib.figure import Figure

import tossopt
from tossopt.baselines import seed_plan
from tossopt.baselines.seed_sim import SeedThrow, simulate_seed
from tossopt.planning.planner import get_planner
from tossopt.viz import figures

SMALL = os.environ.get("TOSSOPT_NOTEBOOK_SMALL") == "1"
OUT = Path("_out")
OUT.mkdir(exist_ok=True)
print("small mode: 4 targets" if SMALL else "full mode")

# %% [markdown]
# ## The targets and the ground rules
#
# The seed's best published figure is an RMS landing error of 0.187 m over the 28 targets of its
# grid within 3 m of the base (horizontally), with its launch-angle threshold at +3°.
# The full grid here is those 28 (heights −3 to +3 m) plus four farther targets at floor height.
# Notebook 4 maps how far the real iiwa 7 can throw; tossopt refuses a target it finds no throw
# for instead of planning one the robot cannot make.
#
# Both methods get the seed's request: arrive at −45° or steeper.
#
# * **tossopt**: `limits="datasheet"`, its free stroke, simulated with its compensated release.
# * **seed**: its planner on its stroke, and in simulation its velocity-step motion and
#   launch-angle release at +3°. Its robot uses the `"seed"` limits profile, since the seed
#   enforced none: limits far beyond the real arm's (printed below), not physical. Its speeds are
#   compared with the datasheet further down.
#
# Both run in the same MuJoCo scene: the same arm, fingers, ball and 1 kHz computed-torque
# control.

# %%
if SMALL:
    targets = np.array([(-1, 1, 0), (-2, 2, 0), (-1, 2, 1), (-3, 3, 0)], dtype=float)
else:
    near = [(x, y, z) for x in (-1, -2) for y in (1, 2) for z in range(-3, 4)]
    targets = np.array(near + [(-3, 1, 0), (-3, 3, 0), (-4, 2, 0), (-5, 5, 0)], dtype=float)
approach = (math.radians(-89.0), math.radians(-45.0))  # "at most −45°", the seed's bound
print(f"{len(targets)} targets, horizontal distances "
      f"{np.hypot(targets[:, 0], targets[:, 1]).min():.2f}–{np.hypot(targets[:, 0], targets[:, 1]).max():.2f} m")

datasheet = tossopt.load_robot("iiwa7", "datasheet")
seed_robot = tossopt.load_robot("iiwa7", "seed")
for robot in (datasheet, seed_robot):
    limits = robot.limits
    print(f"{limits.name:>9} limits: joint speeds {np.degrees(limits.velocity.min()):.0f}–"
          f"{np.degrees(limits.velocity.max()):.0f}°/s, "
          f"torques {limits.effort.min():.0f}–{limits.effort.max():.0f} N·m")

# %% [markdown]
# `tossopt.simulate` reads a plan through a few names: a target, an approach angle, a release
# state, a trajectory with `at(t)` / `sample(times)`, and a robot. `tossopt.baselines.seed_sim`
# wraps a `SeedPlan` in those names (`SeedThrow.from_seed_plan`). The seed's motion is a constant
# joint velocity over `[0, τ]`, a step from rest, so the reference acceleration is zero and the
# controller's feedback has to absorb the steps at both ends, as Drake's inverse-dynamics
# controller did for the seed. `simulate_seed` runs it with the seed's launch-angle release.
#
# ## Throw at every target
#
# tossopt's planner is asked as `tossopt.plan` would be: a refusal comes with its diagnosis,
# which costs the planner a few extra solves (notebook 4 reads those explanations).

# %%
planner = get_planner("iiwa7", "datasheet")
SEED_THRESHOLD_DEG = 3.0

rows = []
started = time.perf_counter()
for target in targets:
    row = {"target": target, "distance": math.hypot(target[0], target[1])}
    sp = seed_plan(target, seed_robot)
    sim = simulate_seed(SeedThrow.from_seed_plan(sp, seed_robot), threshold_deg=SEED_THRESHOLD_DEG)
    row["seed"] = {
        "xy": sim.xy_error if sim.landed else math.nan,
        "angle": sim.angle_error if sim.landed else math.nan,
        "planned_angle": sp.approach_angle,
        "speed": float(np.linalg.norm(sp.release_velocity)),
        "speed_ratio": float(np.max(np.abs(sp.release_dq) / datasheet.limits.velocity)),
        "dq": sp.release_dq,
    }
    try:
        plan = planner.plan(target, approach)
    except tossopt.InfeasibleThrow as err:
        row["tossopt"], row["refusal"] = None, err.reason
    else:
        sim = tossopt.simulate(plan)
        row["tossopt"] = {
            "xy": sim.xy_error if sim.landed else math.nan,
            "angle": sim.angle_error if sim.landed else math.nan,
            "planned_angle": plan.approach_angle,
            "speed": plan.release.speed,
            "speed_ratio": plan.checks.max_speed_ratio,
            "dq": plan.release.dq,
            "plan": plan,
        }
    rows.append(row)
print(f"{len(rows)} targets planned and simulated by both methods in {time.perf_counter() - started:.1f} s")

# %% [markdown]
# ## The table
#
# XY error: horizontal distance from the simulated landing (the last sample above the target's
# height, as in the seed) to the target. Angle error: simulated approach angle minus the *planned*
# one (the seed's definition). Peak speed: the largest joint speed over its datasheet limit.

# %%
def cell(value, scale, digits):
    return "—" if value is None or not math.isfinite(value) else f"{scale * value:.{digits}f}"


header = (f"{'target [m]':>16} {'dist':>5} | {'seed: xy [cm]':>13} {'angle [°]':>9} {'speed/limit':>11}"
          f" | {'tossopt: xy [cm]':>16} {'angle [°]':>9} {'speed/limit':>11}")
print(header)
print("-" * len(header))
for row in rows:
    s, t = row["seed"], row["tossopt"]
    ours = (f"{cell(t['xy'], 100, 1):>16} {cell(t['angle'], 180 / math.pi, 2):>9} {t['speed_ratio']:>11.0%}"
            if t else f"{'refused (reason below)':>38}")
    print(f"{str(tuple(int(v) for v in row['target'])):>16} {row['distance']:5.2f} | "
          f"{cell(s['xy'], 100, 1):>13} {cell(s['angle'], 180 / math.pi, 2):>9} {s['speed_ratio']:>11.0%} | {ours}")

# %%
def rms(values):
    values = [v for v in values if v is not None and math.isfinite(v)]
    return math.sqrt(sum(v * v for v in values) / len(values)) if values else math.nan


near = [r for r in rows if r["distance"] <= 3.0]
both = [r for r in near if r["tossopt"] is not None]
print(f"within 3 m: {len(near)} targets; tossopt planned {len(both)} of them within the datasheet limits")
print(f"  seed,    all {len(near):2d} near targets: RMS XY {100 * rms([r['seed']['xy'] for r in near]):5.1f} cm, "
      f"RMS angle {math.degrees(rms([r['seed']['angle'] for r in near])):5.2f}°")
print(f"  seed,    the {len(both):2d} tossopt planned: RMS XY {100 * rms([r['seed']['xy'] for r in both]):5.1f} cm, "
      f"RMS angle {math.degrees(rms([r['seed']['angle'] for r in both])):5.2f}°")
print(f"  tossopt, the {len(both):2d} it planned:     RMS XY {100 * rms([r['tossopt']['xy'] for r in both]):5.1f} cm, "
      f"RMS angle {math.degrees(rms([r['tossopt']['angle'] for r in both])):5.2f}°")
print("  (the seed paper, in Drake, +3° threshold: RMS XY 18.7 cm, RMS angle 7.29°)")
refused = [r for r in rows if r["tossopt"] is None]
print(f"tossopt refused {len(refused)}:")
for r in refused:
    print(f"  {tuple(int(v) for v in r['target'])}: {r['refusal']}")
print(f"the seed's plans stay within the real joint speed limits at {sum(r['seed']['speed_ratio'] <= 1 for r in rows)}"
      f" of {len(rows)} targets")

# %% [markdown]
# The floor-height (`z = 0`) targets' errors seen from above (targets at other heights would sit on
# top of them). A red cross marks a target with no throw.

# %%
floor = targets[:, 2] == 0
xy_seed = np.array([r["seed"]["xy"] for r in rows])[floor]
xy_ours = np.array([r["tossopt"]["xy"] if r["tossopt"] else math.nan for r in rows])[floor]
display(figures.error_map(targets[floor], xy_seed, path=OUT / "error_map_seed.png",
                          title=f"seed's method (+{SEED_THRESHOLD_DEG:g}° release, no limits), z = 0"))
display(figures.error_map(targets[floor], xy_ours, path=OUT / "error_map_tossopt.png",
                          title="tossopt (datasheet limits), z = 0"))

# %% [markdown]
# ## The seed's cost landscape (its Fig. 4)
#
# For one target, the seed's cost is a function of just two numbers: the stroke time τ and the
# release fraction λ. The figure shows it for the seed's example target (−3, 3, 0) m, transformed
# as in the paper (`1 − min(6, log(1 + cost))`, so 1 is a perfect throw). The good throws lie
# on a thin curved valley, which is why the seed used a global optimiser. Once a throw works, the
# seed's cost subtracts τ², so its planner prefers the slowest working throw it finds to the
# lowest cost: compare its (λ, τ) with the grid's lowest cell below.

# %%
grid = figures.seed_cost_grid()
display(figures.cost_landscape(grid=grid, path=OUT / "seed_cost_landscape.png"))
sp = seed_plan(figures.SEED_TARGET, seed_robot)
lam, tau = grid.minimum
print(f"grid minimum: λ = {lam:.3f}, τ = {tau:.3f} s; differential evolution: λ = {sp.lam:.3f}, τ = {sp.tau:.3f} s "
      f"(cost {sp.cost:.1e}, {sp.evaluations} evaluations, {sp.planning_time:.2f} s)")
print(f"that throw moves A4 at {np.degrees(abs(sp.release_dq[3])):.0f}°/s and "
      f"A6 at {np.degrees(abs(sp.release_dq[5])):.0f}°/s: "
      f"{np.max(np.abs(sp.release_dq) / datasheet.limits.velocity):.1f}× the iiwa 7's datasheet limit")

# %% [markdown]
# ## Speeds against the real limits
#
# The seed's simulation enforced no joint limits, so its plans are free to ask for any speed.
# The figure shows each method's peak joint speed relative to the datasheet limit, target by
# target (sorted by distance). Above 1 (the dashed line) the real iiwa 7 could not make the throw.

# %%
order = np.argsort([r["distance"] for r in rows], kind="stable")
figure = Figure(figsize=(10, 4), layout="constrained")
ax = figure.subplots()
x = np.arange(len(rows))
ax.bar(x - 0.2, [rows[i]["seed"]["speed_ratio"] for i in order], width=0.4, label="seed's method")
ax.bar(x + 0.2, [rows[i]["tossopt"]["speed_ratio"] if rows[i]["tossopt"] else 0.0 for i in order], width=0.4,
       label="tossopt (0 = refused)")
ax.axhline(1.0, color="k", linestyle="--", linewidth=1)
ax.set_xticks(x, [f"{tuple(int(v) for v in rows[i]['target'])}" for i in order], rotation=70, fontsize="small")
ax.set_ylabel("peak joint speed / datasheet limit")
ax.set_title(f"Joint speed each throw needs (iiwa 7 datasheet: A4 {np.degrees(datasheet.limits.velocity[3]):.0f}°/s, "
             f"A6 {np.degrees(datasheet.limits.velocity[5]):.0f}°/s)")
ax.legend()
ax.grid(axis="y", alpha=0.3)
display(figure)

seed_ratios = np.array([r["seed"]["speed_ratio"] for r in rows])
seed_a4a6 = np.degrees(np.array([np.abs(r["seed"]["dq"][[3, 5]]) for r in rows]))
print(f"seed: peak joint speed {seed_ratios.min():.1f}–{seed_ratios.max():.1f}× the datasheet limit "
      f"(A4 up to {seed_a4a6[:, 0].max():.0f}°/s, A6 up to {seed_a4a6[:, 1].max():.0f}°/s)")
ours = [r["tossopt"]["speed_ratio"] for r in rows if r["tossopt"]]
print(f"tossopt: at most {max(ours):.0%} of the limit (and within acceleration, jerk and torque limits; "
      f"notebook 2 shows those checks)" if ours else "tossopt planned none of these targets")

# %% [markdown]
# ## What this shows
#
# * On the targets both planned, tossopt's simulated landings are much closer than the seed's
#   method's, simulated the same way (the RMS lines above; the paper's own figure is printed
#   beside them). The seed's error sources are its velocity step, which the arm cannot follow
#   exactly, and a release triggered on a measured angle through a 20 Hz gripper.
# * The seed "reaches" every target of its grid only because nothing stopped its joints: most
#   of its throws need more than the iiwa 7's real joint speeds, near targets included (the
#   count and the speed lines above). tossopt stays within the real limits and refuses, with its
#   reason, the targets it finds no throw for.
# * `tossopt eval --grid seed` runs the seed's whole grid this way, with all four of its
#   release thresholds.
#
# Next: **04_goals_and_limits.ipynb**, the paper's showcase throws, and the real robot's reach.
