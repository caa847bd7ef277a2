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
# # 1 · Projectile motion and the launch angle of Appendix A
#
# Once the gripper lets go, the ball is a projectile: nothing the robot does afterwards matters.
# Every throw tossopt plans is therefore a question about one point and one velocity, the
# **release state**. This notebook works through the maths that turns "land on this target at this
# angle" into a release velocity, using `tossopt.ballistics`, which implements the seed paper's
# equations (§III-A, eqs. 1–9, and Appendix A).
#
# You will see
#
# 1. the arcs from one release point to one target, one per launch angle (eqs. 1–6);
# 2. Appendix A's formula for the launch angle that arrives at a chosen approach angle, checked
#    against a direct computation;
# 3. its two surprising properties, checked numerically: it is **symmetric** (swap the launch and
#    approach angles and it still holds) and it **does not depend on g**;
# 4. when no arc exists at all.
#
# Conventions (as in the seed and in tossopt): SI units; `dx` is the horizontal distance and `dy`
# the height change from release to target; angles are measured from the horizontal, positive
# upwards, so a ball arriving from above has a *negative* approach angle. No air drag.
#
# Nothing here needs the robot.

# %%
# %matplotlib inline
import math

import numpy as np
from IPython.display import display
from matplotlib.figure import Figure

from tossopt import ballistics
from tossopt.ballistics import GRAVITY

print(f"g = {GRAVITY} m/s²")

# %% [markdown]
# ## The arcs from one release point to one target
#
# Take a release point 1.1 m above the floor and a target 2.5 m away on the floor, so `dx = 2.5`
# and `dy = −1.1`. For a launch angle θ, eq. 5 gives the flight time and eq. 6 the launch speed:
#
# $$T = \sqrt{\tfrac{2\,(dx\tan\theta - dy)}{g}}, \qquad v_0 = \frac{dx}{T\cos\theta}.$$
#
# `ballistics.release_velocity` chains eqs. 5–9 into a 3D velocity and `ballistics.position`
# (eqs. 1–2) samples the path.

# %%
release = np.array([0.0, 0.0, 1.1])
target = np.array([2.5, 0.0, 0.0])
dx, dy = ballistics.planar_displacement(release, target)
line_of_sight = math.atan2(dy, dx)  # the angle of the straight line from release to target
print(f"dx = {dx:.2f} m, dy = {dy:.2f} m, line of sight {math.degrees(line_of_sight):.2f}°")

figure = Figure(figsize=(9, 4.5), layout="constrained")
ax = figure.subplots()
rows = []
for launch_deg in (-20, 0, 20, 40, 60, 75):
    theta = math.radians(launch_deg)
    v0 = ballistics.release_velocity(release, target, theta)
    T = ballistics.flight_time(dx, dy, theta)
    path = ballistics.position(release, v0, np.linspace(0.0, T, 200))
    arrive = ballistics.approach_angle(v0, T)
    ax.plot(path[:, 0], path[:, 2], label=f"launch {launch_deg:+d}°, arrives {math.degrees(arrive):+.1f}°")
    rows.append((launch_deg, np.linalg.norm(v0), T, math.degrees(arrive)))
ax.plot(*release[[0, 2]], "ko")
ax.plot(*target[[0, 2]], "rx", markersize=12, mew=3)
ax.set_xlabel("horizontal distance [m]")
ax.set_ylabel("height [m]")
ax.set_aspect("equal")
ax.grid(alpha=0.3)
ax.legend(fontsize="small", loc="upper right")
ax.set_title("Every arc from the release point (●) to the target (×)")
display(figure)

print(f"{'launch [deg]':>12} {'speed [m/s]':>12} {'flight [s]':>11} {'approach [deg]':>15}")
for launch_deg, speed, T, arrive in rows:
    print(f"{launch_deg:>12d} {speed:>12.2f} {T:>11.3f} {arrive:>15.1f}")

# the cheapest arc: scan the launch angle finely, from just above the line of sight to vertical
scan = np.radians(np.arange(math.degrees(line_of_sight) + 0.01, 90.0, 0.01))
speeds = [np.linalg.norm(ballistics.release_velocity(release, target, theta)) for theta in scan]
cheapest = float(scan[int(np.argmin(speeds))])
print(f"\nleast speed {min(speeds):.3f} m/s, at launch {math.degrees(cheapest):.2f}° (0.01° scan); "
      f"45° + line of sight / 2 = {45 + math.degrees(line_of_sight) / 2:.2f}°")

# %% [markdown]
# Each launch angle gives exactly one arc, and each arc arrives at its own angle: the steeper the
# launch, the steeper the arrival and the longer the flight. The speed is least neither for the
# flattest nor for the steepest launch: it falls, then rises again. The scan finds the cheapest
# launch where the classic result puts it, halfway between the line of sight and the vertical
# (the last line above). So if you want the ball to *arrive* at, say, −60° (into a bin, over a
# rim), you must choose the launch angle that produces it. That is Appendix A.
#
# ## Appendix A: the launch angle for a desired approach angle
#
# Write the path as a parabola in the vertical plane. Its height at distance `x` is
# $y(x) = x\tan\theta - \frac{g x^2}{2 v_0^2\cos^2\theta}$, and its slope at the target is
# $\tan\theta_\text{land} = \tan\theta - \frac{g\,dx}{v_0^2\cos^2\theta}$. Eliminating the speed
# between `y(dx) = dy` and that slope gives eq. 21:
#
# $$\tan\theta_\text{launch} = \frac{2\,dy}{dx} - \tan\theta_\text{land}.$$
#
# Check it: for many requested approach angles, compute the launch angle with
# `launch_angle_for_approach`, fly that arc with eqs. 5–6 and measure the angle it actually
# arrives at.

# %%
requested = np.radians(np.linspace(-85.0, -30.0, 56))
worst = 0.0
for land in requested:
    launch = ballistics.launch_angle_for_approach(dx, dy, land)
    v0 = ballistics.release_velocity(release, target, launch)
    crossing = ballistics.descending_crossing(release, v0, target[2])
    worst = max(worst, abs(crossing.approach_angle - land), float(np.linalg.norm(crossing.position - target)))
print(f"{len(requested)} requested approach angles from -85° to -30°:")
print(f"worst |arrival angle − request| or |landing − target|: {worst:.1e} (rad or m)")
assert worst < 1e-9

# %% [markdown]
# The arc lands on the target at the requested angle to rounding error.
#
# ### Symmetry
#
# The seed's Appendix A notes that eq. 21 "is symmetric in θ_launch and θ_land, meaning the inverse
# relation just swaps the two θs": written as $\tan\theta_\text{launch} + \tan\theta_\text{land} =
# 2\,dy/dx$, the same map $f(\theta) = \arctan(2\,dy/dx - \tan\theta)$ takes an approach angle to
# its launch angle *and* a launch angle to its approach angle, so $f(f(\theta)) = \theta$. In words:
# the mean of the two slopes is the slope of the line of sight.
#
# Check the inverse direction numerically: fly arcs at chosen *launch* angles (eqs. 5–6, no
# Appendix A involved), measure where they cross the target height and at what angle, and compare
# with $f$(launch angle).

# %%
def eq21(theta: float) -> float:
    """Eq. 21 as a map between the two angles [rad] for this dx, dy."""
    return math.atan(2 * dy / dx - math.tan(theta))


print(f"{'launch [deg]':>12} {'flown arrival [deg]':>20} {'f(launch) [deg]':>16} {'f(f(launch)) [deg]':>19}")
worst = 0.0
for i, launch_deg in enumerate(np.linspace(-15.0, 80.0, 20)):
    launch = math.radians(launch_deg)
    v0 = ballistics.release_velocity(release, target, launch)
    flown = ballistics.descending_crossing(release, v0, target[2]).approach_angle
    worst = max(worst, abs(flown - eq21(launch)), abs(eq21(eq21(launch)) - launch))
    if i % 5 == 0:  # print every fifth row
        print(f"{launch_deg:>12.1f} {math.degrees(flown):>20.4f} {math.degrees(eq21(launch)):>16.4f} "
              f"{math.degrees(eq21(eq21(launch))):>19.4f}")
print(f"20 launch angles: worst |flown − f(launch)| or |f(f(θ)) − θ| = {worst:.1e} rad")
assert worst < 1e-9

launch = ballistics.launch_angle_for_approach(dx, dy, math.radians(-60.0))
mean_slope = (math.tan(launch) + math.tan(math.radians(-60.0))) / 2
print(f"line of sight {math.degrees(line_of_sight):.3f}°, atan(mean slope of launch and approach) "
      f"{math.degrees(math.atan(mean_slope)):.3f}°")

# %% [markdown]
# (`launch_angle_for_approach` itself only accepts approach angles below the line of sight, since
# those are the only ones a projectile can arrive at, so the cell above uses the bare formula.)
#
# ### No g in the formula
#
# Gravity dropped out when the speed was eliminated: the *shape* of the arc through two points
# with a given starting slope is fixed, and g only decides how fast it is traversed. On the Moon
# the same launch angle hits the same target at the same approach angle, more slowly. Fly one
# launch angle under three gravities and compare:

# %%
land = math.radians(-60.0)
launch = ballistics.launch_angle_for_approach(dx, dy, land)
figure = Figure(figsize=(9, 4), layout="constrained")
ax_path, ax_time = figure.subplots(1, 2)
print(f"launch angle for a −60° arrival: {math.degrees(launch):.3f}° (no g went into it)")
print(f"{'body':>8} {'g [m/s²]':>9} {'speed [m/s]':>12} {'flight [s]':>11} {'arrives [deg]':>14} {'v/√g':>7}")
shapes = []
for body, g in (("Moon", 1.62), ("Earth", GRAVITY), ("Jupiter", 24.79)):
    v0 = ballistics.release_velocity(release, target, launch, g=g)
    T = ballistics.flight_time(dx, dy, launch, g=g)
    crossing = ballistics.descending_crossing(release, v0, target[2], g=g)
    times = np.linspace(0.0, T, 200)
    path = ballistics.position(release, v0, times, g=g)
    shapes.append(path)
    ax_path.plot(path[:, 0], path[:, 2], linewidth=6 - 2 * len(shapes), label=body)
    ax_time.plot(times, path[:, 2], label=body)
    speed = float(np.linalg.norm(v0))
    print(f"{body:>8} {g:>9.2f} {speed:>12.3f} {T:>11.3f} {math.degrees(crossing.approach_angle):>14.6f} "
          f"{speed / math.sqrt(g):>7.4f}")
ax_path.set_title("the same path in space")
ax_path.set_xlabel("horizontal [m]")
ax_path.set_ylabel("height [m]")
ax_time.set_title("traversed at different speeds")
ax_time.set_xlabel("time after release [s]")
ax_time.set_ylabel("height [m]")
for ax in (ax_path, ax_time):
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
display(figure)
spread = max(float(np.max(np.abs(p - shapes[0]))) for p in shapes)
print(f"largest distance between the three sampled paths: {spread:.1e} m")
assert spread < 1e-9

# %% [markdown]
# The three paths coincide point for point (each sampled at 200 equal fractions of its own
# flight time); the speed scales with √g (the last column is constant) and the flight time with
# 1/√g.
#
# ## When there is no arc
#
# A projectile always arrives *below* the line of sight from release to target (its path bends
# down), so the approach must be steeper than that line. Ask for an arrival at −20°, shallower
# than this target's line of sight (printed below): there is no such arc, and
# `tossopt.ballistics` says so instead of returning a wrong angle:

# %%
print(f"line of sight {math.degrees(line_of_sight):.2f}°, requested approach -20.00°")
try:
    ballistics.launch_angle_for_approach(dx, dy, math.radians(-20.0))
except ValueError as err:
    refusal = str(err)
    print("ValueError:", refusal)

# %% [markdown]
# The planner (`tossopt.plan`) uses the same geometry, but as constraints of an optimisation
# over the whole arm: the release point and velocity come from the joint state, so the launch
# angle is not chosen by formula. Instead, the ball's arc is required to land on the target at the
# requested angle, and the joint speeds, accelerations and torques have to stay within the
# robot's limits. The independent checks of every plan use `ballistics.descending_crossing`, as above.
# Next: **02_plan_one_throw.ipynb**.
