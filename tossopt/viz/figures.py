"""Figures of throws (matplotlib, drawn on the Agg canvas, saved as PNG).

Every function returns the ``matplotlib.figure.Figure`` and, given ``path``, saves it there.
Figures are built without ``pyplot``, so no global figure state is kept and any backend
(or none) works; notebooks show a returned figure with ``display(fig)``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib
import matplotlib.colors
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..errors import InvalidRequest
from ..robot import Robot
from .motion import ThrowMotion, is_sim_result, planned_motion, reference_motion, simulated_motion
from .output import writable_file
from .seed_cost import SEED_TARGET, CostGrid, seed_cost_grid, transformed_cost


def _new_figure(size: tuple[float, float]) -> Figure:
    figure = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def _checked(path: str | Path | None) -> Path | None:
    """The PNG path a figure will be saved to, checked before the figure is drawn."""
    return None if path is None else writable_file(path, "path", suffix=".png")


def _save(figure: Figure, path: str | Path | None, dpi: int = 110) -> Figure:
    if path is not None:
        figure.savefig(Path(path), dpi=dpi)
    return figure


# --- joint trajectories -------------------------------------------------------------------------


def joint_trajectories(plan_or_result: Any, *, plan: Any = None, path: str | Path | None = None,
                       dt: float = 2e-3) -> Figure:
    """Joint positions and velocities against their limits, the gripper and the ball speed.

    Two axes per arm joint (A1–A7 on a 7-joint arm): its position [rad] (left) and velocity [rad/s]
    (right) with the limits dotted; the bottom row shows the finger gap [mm] and the ball's
    speed [m/s] (like the seed's Fig. 3). The planned release instant is a vertical line. Given
    a SimResult, the simulated motion (dashed) is drawn over the planned one (solid).

    Args:
        plan_or_result: a Plan or a SimResult.
        plan: the Plan a SimResult came from, if the result does not carry it.
        path: PNG to write, if any.
        dt: sample spacing [s] of the planned curves.

    Returns:
        The figure.

    Raises:
        InvalidRequest: ``dt`` is not positive, or ``path`` cannot be written.
    """
    path = _checked(path)
    if not dt > 0 or not math.isfinite(dt):
        raise InvalidRequest(f"dt must be a positive number of seconds, got {dt!r}")
    if is_sim_result(plan_or_result):
        planned = reference_motion(plan_or_result, plan)
        simulated: ThrowMotion | None = simulated_motion(plan_or_result, plan)
    else:
        planned, simulated = planned_motion(plan_or_result, dt), None
    robot = planned.robot
    limits = robot.limits

    n = robot.nq
    figure = _new_figure((11.0, 2.0 * (n + 1)))
    axes = figure.subplots(n + 1, 2, sharex=True)
    figure.suptitle(f"{robot.name} throw to ({', '.join(f'{x:.2f}' for x in planned.target)}) m, "
                    f"{limits.name} limits")
    curves = [(planned, "planned", "-")]
    if simulated is not None:
        curves.append((simulated, "simulated", "--"))
    for j in range(n):
        ax_q, ax_dq = axes[j]
        for motion, label, style in curves:
            ax_q.plot(motion.times, motion.joint_positions[:, j], style, color="C0", label=label)
            ax_dq.plot(motion.times, motion.joint_velocities[:, j], style, color="C1", label=label)
        for ax, low, high in ((ax_q, limits.position_lower[j], limits.position_upper[j]),
                              (ax_dq, -limits.velocity[j], limits.velocity[j])):
            for value in (low, high):
                ax.axhline(value, color="0.35", linestyle=":", linewidth=1.0)
        ax_q.set_ylabel(f"A{j + 1} [rad]")
        ax_dq.set_ylabel(f"A{j + 1} [rad/s]")
    axes[0, 0].set_title("joint position (limits dotted)")
    axes[0, 1].set_title("joint velocity (limits dotted)")

    ax_grip, ax_speed = axes[n]
    for motion, label, style in curves:
        gap = 1e3 * (motion.finger_positions[:, 0] + motion.finger_positions[:, 1])
        ax_grip.plot(motion.times, gap, style, color="C2", label=label)
        speed = np.linalg.norm(np.gradient(motion.ball_positions, motion.times, axis=0), axis=1)
        ax_speed.plot(motion.times, speed, style, color="C3", label=label)
    ax_grip.axhline(2e3 * robot.ball.radius, color="0.35", linestyle=":", linewidth=1.0)
    ax_grip.set_ylabel("finger gap [mm]")
    ax_speed.set_ylabel("ball speed [m/s]")
    for ax in axes[n]:
        ax.set_xlabel("time [s]")
    for ax in axes.flat:
        ax.axvline(planned.release_time, color="k", linewidth=0.8)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize="small")
    axes[n, 0].text(planned.release_time, 0.02, " release", transform=axes[n, 0].get_xaxis_transform(),
                    fontsize="small")
    return _save(figure, path)


# --- the seed's Fig. 4 cost landscape ---------------------------------------------------------


def cost_landscape(target: Any = SEED_TARGET, *, robot: Robot | None = None, grid: CostGrid | None = None,
                   path: str | Path | None = None) -> Figure:
    """The seed's Fig. 4: the transformed cost ``f`` over (λ, τ), its minimum marked.

    Args:
        target: (3,) [m], used when ``grid`` is not given.
        robot: defaults to ``load_robot("iiwa7")``.
        grid: a precomputed ``seed_cost_grid``.
        path: PNG to write, if any.

    Returns:
        The figure: one axes (the landscape, the minimum as a white star) and its colour bar.

    Raises:
        InvalidRequest: ``path`` cannot be written.
    """
    path = _checked(path)
    grid = grid or seed_cost_grid(target, robot=robot)
    figure = _new_figure((7.0, 5.0))
    ax = figure.subplots()
    mesh = ax.pcolormesh(grid.release_fractions, grid.throw_times, transformed_cost(grid.cost),
                         shading="auto", cmap="viridis", vmin=-5.0, vmax=1.0)
    lam, tau = grid.minimum
    ax.plot([lam], [tau], marker="*", markersize=14, color="white", markeredgecolor="k", linestyle="none",
            label=f"minimum: λ = {lam:.3f}, τ = {tau:.3f} s", gid="minimum")
    ax.set_xlabel("release fraction λ")
    ax.set_ylabel("throw time τ [s]")
    ax.set_title("seed cost landscape, target ({}) m".format(", ".join(f"{x:g}" for x in grid.target)))
    ax.legend(loc="upper right", fontsize="small")
    figure.colorbar(mesh, ax=ax, label="f = 1 − min(6, log(1 + cost))")
    return _save(figure, path)


# --- reach map ----------------------------------------------------------------------------------


REACH_COLORMAP = "viridis"
"""The reach map's colours, from distance 0 (dark blue, never black) to the farthest (yellow)."""
NO_THROW_COLOR = "0.85"
"""Cells where no throw was found: light grey, hatched and labelled, never a colour of the scale."""


def reach_map(headings: Any, heights: Any, max_distances: Any, *, path: str | Path | None = None,
              title: str | None = None, optimum: Any = None,
              label: str = "farthest throw [m]") -> Figure:
    """How far the arm can throw, per heading and target height.

    Args:
        headings: (H,) throw headings [rad] from the base.
        heights: (Z,) target heights [m].
        max_distances: (Z, H) greatest horizontal throw distance [m]; NaN or ≤ 0 where no
            throw was found.
        path: PNG to write, if any (checked before drawing).
        title: figure title.
        optimum: optional (Z, H) second figure [m] (the reach problem's optimum beside the
            verified distances), drawn dashed in the polar plot.
        label: what ``max_distances`` are, for the map's title and colour bar.

    Returns:
        The figure: a polar plot (one curve per height, and one dashed per height for
        ``optimum``) and a heading × height map with its colour bar. The map's scale starts at
        0 m, so a short reach reads as short, not as missing; cells without a throw are grey,
        hatched and marked "none"; every cell is labelled with its distance.

    Raises:
        InvalidRequest: the shapes do not match, or ``path`` cannot be written.
    """
    path = _checked(path)
    headings = np.asarray(headings, dtype=float)
    heights = np.asarray(heights, dtype=float)
    distances = np.asarray(max_distances, dtype=float)
    if distances.shape != (len(heights), len(headings)):
        raise InvalidRequest(f"max_distances must have shape (len(heights), len(headings)) = "
                             f"({len(heights)}, {len(headings)}), got {distances.shape}")
    extra = None if optimum is None else np.asarray(optimum, dtype=float)
    if extra is not None and extra.shape != distances.shape:
        raise InvalidRequest(f"optimum must have the shape of max_distances, {distances.shape}, got {extra.shape}")
    shown = np.where(distances > 0, distances, np.nan)
    figure = _new_figure((12.0, 5.2))
    polar = figure.add_subplot(1, 2, 1, projection="polar")
    order = np.argsort(headings)
    closed = np.append(order, order[:1])
    for i, height in enumerate(heights):
        polar.plot(headings[closed], shown[i, closed], marker="o", markersize=3, color=f"C{i % 10}",
                   label=f"z = {round(height, 2) + 0.0:+.2f} m")
    if extra is not None:
        extra_shown = np.where(extra > 0, extra, np.nan)
        for i in range(len(heights)):
            polar.plot(headings[closed], extra_shown[i, closed], linestyle="--", linewidth=0.8, color=f"C{i % 10}",
                       gid="optimum")
        polar.plot([], [], linestyle="--", color="0.4", label="reach problem's optimum")
    polar.set_title("farthest throw [m] by heading")
    polar.legend(loc="lower left", bbox_to_anchor=(1.02, 0.0), fontsize="small")

    flat = figure.add_subplot(1, 2, 2)
    degrees = np.degrees(headings[order])
    cells = shown[:, order]
    finite = cells[np.isfinite(cells)]
    top = float(finite.max()) if finite.size else 1.0
    colormap = matplotlib.colormaps[REACH_COLORMAP].with_extremes(bad=NO_THROW_COLOR)
    mesh = flat.pcolormesh(degrees, heights, np.ma.masked_invalid(cells), shading="nearest", cmap=colormap,
                           vmin=0.0, vmax=top)
    missing = ~np.isfinite(cells)
    if missing.any():
        # Hatch the empty cells: a grey of its own, outside the colour scale.
        flat.pcolor(degrees, heights, np.ma.masked_where(~missing, np.ones_like(cells)), shading="nearest",
                    hatch="xx", cmap=matplotlib.colors.ListedColormap([NO_THROW_COLOR]), edgecolor="0.55",
                    linewidth=0.0, gid="no throw")
    for i, height in enumerate(heights):
        for k, heading in enumerate(degrees):
            value = cells[i, k]
            text = "none" if not np.isfinite(value) else f"{value:.2f}"
            dark = np.isfinite(value) and value < 0.6 * top
            flat.text(heading, height, text, ha="center", va="center", fontsize="small",
                      color="white" if dark else "black")
    flat.set_xticks(degrees)
    flat.set_xlabel("heading [deg]")
    flat.set_yticks(heights)
    flat.set_ylabel("target height [m]")
    flat.set_title(label)
    figure.colorbar(mesh, ax=flat, label="distance [m]")
    if title:
        figure.suptitle(title)
    return _save(figure, path)


# --- error map ----------------------------------------------------------------------------------


def error_map(targets: Any, errors: Any, *, path: str | Path | None = None, title: str | None = None,
              failed: Any = None) -> Figure:
    """Landing error over a grid of targets, seen from above.

    Args:
        targets: (N, 3) or (N, 2) target positions [m].
        errors: (N,) horizontal landing errors [m]; NaN where a throw failed.
        path: PNG to write, if any.
        title: axes title.
        failed: optional (N,) booleans marking targets with no throw (drawn as crosses).

    Returns:
        The figure: one axes (targets coloured by error in mm, the base at the origin) and its
        colour bar.

    Raises:
        InvalidRequest: the lengths differ, or ``path`` cannot be written.
    """
    path = _checked(path)
    targets = np.asarray(targets, dtype=float)
    errors = np.asarray(errors, dtype=float)
    if targets.ndim != 2 or targets.shape[1] not in (2, 3) or len(errors) != len(targets):
        raise InvalidRequest(f"targets must be (N, 2|3) and errors (N,), got {targets.shape} and {errors.shape}")
    if failed is not None and np.shape(failed) != errors.shape:
        raise InvalidRequest(f"failed must have one flag per target, shape {errors.shape}, got {np.shape(failed)}")
    missing = ~np.isfinite(errors) if failed is None else np.asarray(failed, dtype=bool) | ~np.isfinite(errors)
    figure = _new_figure((7.0, 6.0))
    ax = figure.subplots()
    ok = ~missing
    scatter = ax.scatter(targets[ok, 0], targets[ok, 1], c=1e3 * errors[ok], cmap="viridis", marker="s", s=60,
                         edgecolors="k", linewidths=0.3)
    if np.any(missing):
        ax.scatter(targets[missing, 0], targets[missing, 1], marker="x", color="tab:red", label="no throw")
        ax.legend(loc="best", fontsize="small")
    ax.plot([0.0], [0.0], marker="^", color="k", markersize=10, linestyle="none")
    ax.annotate("base", (0.0, 0.0), textcoords="offset points", xytext=(6, -12))
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.set_title(title or "landing error per target")
    figure.colorbar(scatter, ax=ax, label="XY error [mm]")
    return _save(figure, path)


# --- robustness ---------------------------------------------------------------------------------


def robustness_bars(rows: Any, *, path: str | Path | None = None, title: str = "") -> Figure:
    """RMS XY error [cm] per perturbation scenario, one bar per controller, on a log scale.

    Args:
        rows: :class:`tossopt.eval.RobustRow` (anything with ``scenario``, ``controller``
            and ``rms_xy_cm``).
        path: PNG to write, if any.
        title: the figure's title.

    Returns:
        The figure.
    """
    path = _checked(path)
    rows = list(rows)
    scenarios = list(dict.fromkeys(r.scenario for r in rows))
    controllers = list(dict.fromkeys(r.controller for r in rows))
    by = {(r.scenario, r.controller): r.rms_xy_cm for r in rows}
    figure = _new_figure((max(6.0, 0.9 * len(scenarios) + 2.0), 4.2))
    ax = figure.subplots()
    width = 0.8 / max(len(controllers), 1)
    x = np.arange(len(scenarios))
    for k, controller in enumerate(controllers):
        values = [by.get((s, controller), math.nan) for s in scenarios]
        ax.bar(x + (k - (len(controllers) - 1) / 2) * width, values, width, label=controller)
    ax.set_yscale("log")
    ax.set_xticks(x, scenarios, rotation=30, ha="right")
    ax.set_ylabel("RMS XY error [cm]")
    ax.grid(True, axis="y", which="both", alpha=0.3)
    ax.legend()
    ax.set_title(title or "Landing error under perturbations")
    return _save(figure, path)
