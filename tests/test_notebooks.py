"""The notebooks run top to bottom, agree with their percent-format sources, carry no outputs, and
their prose holds: every figure a sentence relies on is checked here, against independent truth
where there is one (closed-form ballistics, the request itself, the robot's limits).

Each notebook is executed once per session with nbclient in a fresh kernel, in small mode
(``TOSSOPT_NOTEBOOK_SMALL=1`` shrinks their grids), from a temporary directory so the files they
write (``_out/``) stay out of the checkout. After its last cell, a probe cell in the same kernel
prints, as JSON, the values named in :data:`PROBES`; the tests below read them.
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import tempfile
import time
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import nbformat
import numpy as np
import pytest
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

from tossopt import ballistics, load_robot

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = ROOT / "notebooks"
CELL_TIMEOUT = 600  # s per cell: a guard against a hung kernel, not a speed test (that is for benchmarks)
NOTEBOOK_FILES = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb"))
MARKER = "notebook figures: "

# What each notebook's tests read from its kernel after the last cell: name -> expression.
PROBES = {
    "01_projectile_motion": {
        "release": "release", "target": "target", "line_of_sight": "line_of_sight", "rows": "rows",
        "cheapest": "cheapest", "least_speed": "float(min(speeds))", "g": "GRAVITY", "refusal": "refusal",
    },
    "02_plan_one_throw": {
        "target": "list(target)",
        "release": "[list(release.position), list(release.velocity)]",
        "approach_angle": "plan.approach_angle",
        "shares": "[np.abs(d).max(axis=0) / limit for d, limit in ((dq, limits.velocity), "
                  "(ddq, limits.acceleration), (dddq, limits.jerk))]",
        "within_range": "bool(np.all((q >= limits.position_lower) & (q <= limits.position_upper)))",
        "planned_miss": "planned_miss",
        "simulated_miss": "result.xy_error",
        "far": "[type(far).__name__, far.reason, far.max_distance, far.feasible_angles]",
        "steep": "[type(steep).__name__, steep.reason, steep.max_distance, steep.feasible_angles]",
        "middle": "[middle, middle_plan.approach_angle, list(middle_plan.release.position), "
                  "list(middle_plan.release.velocity)]",
        "cold": "[cold.solver.warm_started, cold.solver.iterations]",
        "warm": "[neighbour.solver.warm_started, neighbour.solver.iterations, list(neighbour.release.position), "
                "list(neighbour.release.velocity)]",
        "neighbour_target": "list(neighbour_target)",
    },
    "03_seed_comparison": {
        "targets": "targets",
        "seed_dq": "[list(r['seed']['dq']) for r in rows]",
        "seed_xy": "[r['seed']['xy'] for r in rows]",
        "tossopt": "[None if r['tossopt'] is None else [r['tossopt']['xy'], list(r['tossopt']['dq']), "
                   "list(r['tossopt']['plan'].release.position), list(r['tossopt']['plan'].release.velocity), "
                   "r['tossopt']['planned_angle']] for r in rows]",
        "refusals": "[r.get('refusal') for r in rows]",
        "seed_reached": "bool(sp.reached_target)",
    },
    "05_bring_your_own_arm": {
        "planned_miss": "planned_miss", "simulated_miss": "result.xy_error",
        "violations": "result.limit_violations()", "html_size": "html_size", "nq": "robot.nq",
        "same_as_shipped": "bool(robot.object_placement(plan.release.q).isApprox("
                           "tossopt.load_robot('panda').object_placement(plan.release.q), 1e-12))",
        "reach": "[reach, reach_verified]",
        "far": "[list(r.target) for r in [planner.plan((reach_verified, 0.0, 0.0), math.radians(-45))]][0]",
    },
    "04_goals_and_limits": {
        "goals": "list(goals)",
        "relaxed": "[list(key) for key in relaxed]",
        "shares": "shares",
        "real": "{name: getattr(p, 'reason', None) for name, p in real.items()}",
        "bin": "[bin_refusal.max_distance, math.hypot(*goals['bin at 4.24 m'][:2])]",
        "optimum": "optimum", "verified": "verified", "heights": "heights", "headings": "headings",
        "angles_deg": "angles_deg", "by_angle": "by_angle",
        "farthest": "[list(farthest.target), list(farthest.release.position), list(farthest.release.velocity), "
                    "farthest.release.speed]",
        "three_speed": "shot.release.speed",
        "seed_stroke_reach": "list(seed_stroke_reach.values())",
    },
}


def _make_notebooks():
    spec = importlib.util.spec_from_file_location("make_notebooks", ROOT / "scripts" / "make_notebooks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _probe_code(stem: str) -> str:
    items = ", ".join(f"{name!r}: {expression}" for name, expression in PROBES[stem].items())
    return f"import json as _json\nprint({MARKER!r} + _json.dumps({{{items}}}, default=lambda o: o.tolist()))"


@dataclass(frozen=True)
class Run:
    """One notebook's run: the executed notebook, its seconds, the error of the cell that failed
    (empty if none did), and the figures its probe read (None, with ``problem``, if it could not)."""

    notebook: nbformat.NotebookNode
    seconds: float
    error: str
    figures: dict | None
    problem: str


@cache
def executed(stem: str) -> Run:
    """Run one notebook in small mode, then its probe in the same kernel (once per session)."""
    notebook = nbformat.read(NOTEBOOKS / f"{stem}.ipynb", as_version=4)
    workdir = tempfile.TemporaryDirectory(prefix=f"{stem}-")
    client = NotebookClient(notebook, timeout=CELL_TIMEOUT, kernel_name="python3",
                            resources={"metadata": {"path": workdir.name}})
    env = {**os.environ, "TOSSOPT_NOTEBOOK_SMALL": "1", "MPLBACKEND": "Agg"}
    error, figures, problem = "", None, "the notebook failed before its probe ran"
    started = time.perf_counter()
    with workdir, client.setup_kernel(env=env):
        try:
            for index, cell in enumerate(notebook.cells):
                client.execute_cell(cell, index, execution_count=client.code_cells_executed + 1)
        except CellExecutionError as err:  # names the cell and shows its traceback
            error = str(err)
        seconds = time.perf_counter() - started
        if not error:
            probe = nbformat.v4.new_code_cell(_probe_code(stem))
            notebook.cells.append(probe)  # the client writes each executed cell back in place
            try:
                client.execute_cell(probe, len(notebook.cells) - 1)
                text = "".join(o.get("text", "") for o in probe.outputs if o.output_type == "stream")
                line = next((x for x in text.splitlines() if x.startswith(MARKER)), None)
                figures = None if line is None else json.loads(line[len(MARKER):])
                problem = "" if line is not None else f"the probe printed no figures: {text!r}"
            except CellExecutionError as err:
                problem = str(err)
            finally:
                notebook.cells.pop()
    print(f"{stem}: {seconds:.1f} s")
    return Run(notebook, seconds, error, figures, problem)


def figures_of(stem: str) -> dict:
    run = executed(stem)
    assert not run.error, f"{stem} failed: {run.error}"
    assert run.figures is not None, f"{stem}: reading its figures failed: {run.problem}"
    return run.figures


def closed_form_landing(release: list, target: list) -> tuple[np.ndarray, float]:
    """Where and at what angle [rad] a ball released at this state crosses the target's height."""
    crossing = ballistics.descending_crossing(np.array(release[0]), np.array(release[1]), float(target[2]))
    return crossing.position, crossing.approach_angle


# -- the notebooks and their sources ---------------------------------------------------------------
def test_there_are_at_least_four_notebooks_each_with_its_source_and_probe():
    names = [path.stem for path in NOTEBOOK_FILES]
    assert len(names) >= 4
    assert sorted(PROBES) == names
    assert sorted(p.stem for p in _make_notebooks().sources()) == names


def test_every_notebook_is_what_its_percent_source_generates():
    make = _make_notebooks()
    for source in make.sources():
        committed = source.with_suffix(".ipynb").read_text()
        assert committed == make.render(source), (
            f"{source.with_suffix('.ipynb').name} differs from {source.name}: run python scripts/make_notebooks.py"
        )


def test_the_percent_reader_splits_cells_and_restores_magics():
    text = "# header\n\n# %% [markdown]\n# # Title\n#\n# text\n\n# %%\n# %matplotlib inline\nx = 1\n\n# %%\ny = 2\n"
    notebook = _make_notebooks().read_percent(text)
    assert [c.cell_type for c in notebook.cells] == ["markdown", "code", "code"]
    assert notebook.cells[0].source == "# Title\n\ntext"
    assert notebook.cells[1].source == "%matplotlib inline\nx = 1"
    assert notebook.cells[2].source == "y = 2"
    with pytest.raises(ValueError, match="before the first"):
        _make_notebooks().read_percent("x = 1\n# %%\n")


@pytest.mark.parametrize("path", NOTEBOOK_FILES, ids=lambda p: p.stem)
def test_notebook_is_committed_without_outputs(path):
    notebook = nbformat.read(path, as_version=4)
    for cell in notebook.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, f"{path.name} has outputs: clear them"


@pytest.mark.parametrize("path", NOTEBOOK_FILES, ids=lambda p: p.stem)
def test_notebook_prose_names_no_removed_machinery(path):
    text = path.with_suffix(".py").read_text().lower()
    for gone in ("start library", "newton", " c loop", "from tossopt.planner import", "import tossopt.planner\n"):
        assert gone not in text, f"{path.name} mentions {gone.strip()!r}"


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOK_FILES, ids=lambda p: p.stem)
def test_notebook_runs_top_to_bottom_in_small_mode(path):
    run = executed(path.stem)
    assert not run.error, f"{path.name} failed: {run.error}"
    outputs = [o for c in run.notebook.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    # every notebook shows figures; without "%matplotlib inline" they would print as bare reprs
    assert any("image/png" in o.get("data", {}) for o in outputs), f"{path.name} rendered no figure"


# -- 01: projectile motion ------------------------------------------------------------------------
@pytest.mark.slow
def test_projectile_notebook_finds_the_cheapest_launch_where_the_closed_form_puts_it():
    f = figures_of("01_projectile_motion")
    dx = math.hypot(f["target"][0] - f["release"][0], f["target"][1] - f["release"][1])
    dy = f["target"][2] - f["release"][2]
    assert f["line_of_sight"] == pytest.approx(math.atan2(dy, dx), abs=1e-12)
    # the least launch speed to a point: v² = g (dy + √(dx² + dy²)), at 45° + half the line of sight
    assert f["least_speed"] == pytest.approx(math.sqrt(f["g"] * (dy + math.hypot(dx, dy))), rel=1e-6)
    assert math.degrees(f["cheapest"]) == pytest.approx(45.0 + math.degrees(math.atan2(dy, dx)) / 2, abs=0.02)


@pytest.mark.slow
def test_projectile_notebook_table_steepens_and_lengthens_with_the_launch_and_its_speed_dips():
    rows = figures_of("01_projectile_motion")["rows"]
    launch, speed, flight, arrival = (np.array(column) for column in zip(*rows))
    assert np.all(np.diff(launch) > 0)
    assert np.all(np.diff(flight) > 0) and np.all(np.diff(arrival) < 0)
    assert speed.argmin() not in (0, len(speed) - 1)  # least neither for the flattest nor the steepest


@pytest.mark.slow
def test_projectile_notebook_refuses_an_approach_shallower_than_the_line_of_sight():
    f = figures_of("01_projectile_motion")
    assert math.radians(-20.0) > f["line_of_sight"]
    assert "line of sight" in f["refusal"]


# -- 02: one throw ---------------------------------------------------------------------------------
@pytest.mark.slow
def test_plan_notebook_throw_lands_on_its_target_by_the_closed_form_within_its_limits():
    f = figures_of("02_plan_one_throw")
    landing, angle = closed_form_landing(f["release"], f["target"])
    assert np.linalg.norm(landing - np.array(f["target"])) < 1e-3
    assert math.degrees(angle) == pytest.approx(-45.0, abs=0.1)
    assert f["approach_angle"] == pytest.approx(angle, abs=1e-6)
    assert f["planned_miss"] < 1e-3
    assert f["within_range"]
    for shares in f["shares"]:  # speed, acceleration and jerk at 1 ms samples, as shares of the limits
        assert max(shares) <= 1.0 + 1e-6


@pytest.mark.slow
def test_plan_notebook_simulated_ball_misses_by_more_than_the_plan_but_only_slightly():
    f = figures_of("02_plan_one_throw")
    assert f["planned_miss"] < f["simulated_miss"] < 0.01


@pytest.mark.slow
def test_plan_notebook_refusals_say_what_the_prose_says_and_their_angles_plan():
    f = figures_of("02_plan_one_throw")
    kind, reason, max_distance, angles = f["far"]
    assert kind == "InfeasibleThrow" and reason.startswith("too far") and 0 < max_distance < 6.0
    assert angles is None
    kind, reason, _, angles = f["steep"]
    assert kind == "InfeasibleThrow"
    assert math.hypot(2.5, 0.5) < max_distance  # "a target closer than that reach"
    assert angles is not None and not angles[0] <= math.radians(-80) <= angles[1]
    middle, achieved, position, velocity = f["middle"]
    assert middle == pytest.approx(sum(angles) / 2)
    landing, angle = closed_form_landing([position, velocity], [2.5, 0.5, 0.0])
    assert np.linalg.norm(landing - np.array([2.5, 0.5, 0.0])) < 1e-3
    assert angle == pytest.approx(middle, abs=math.radians(0.1)) and achieved == pytest.approx(angle, abs=1e-6)


@pytest.mark.slow
def test_plan_notebook_warm_start_needs_fewer_iterations_and_lands_on_the_neighbour():
    f = figures_of("02_plan_one_throw")
    (cold_warm, cold_iterations), (warm_warm, warm_iterations, position, velocity) = f["cold"], f["warm"]
    assert not cold_warm and warm_warm
    assert warm_iterations < cold_iterations
    landing, _ = closed_form_landing([position, velocity], f["neighbour_target"])
    assert np.linalg.norm(landing - np.array(f["neighbour_target"])) < 1e-3


# -- 03: the seed's method -------------------------------------------------------------------------
@pytest.mark.slow
def test_seed_notebook_tossopt_lands_much_closer_than_the_seed_on_the_targets_both_planned():
    f = figures_of("03_seed_comparison")
    both = [i for i, t in enumerate(f["tossopt"]) if t is not None]
    assert both, "tossopt planned none of the notebook's targets"
    ours = math.sqrt(np.mean([f["tossopt"][i][0] ** 2 for i in both]))
    seeds = math.sqrt(np.mean([f["seed_xy"][i] ** 2 for i in both]))
    assert ours < seeds / 3
    for i in both:  # each tossopt plan lands on its target by the closed form, at most −45°
        _, _, position, velocity, planned = f["tossopt"][i]
        landing, angle = closed_form_landing([position, velocity], f["targets"][i])
        assert np.linalg.norm(landing - np.array(f["targets"][i])) < 1e-3
        assert angle <= math.radians(-45.0) + 1e-3 and planned == pytest.approx(angle, abs=1e-6)


@pytest.mark.slow
def test_seed_notebook_seed_needs_more_than_real_joint_speeds_mostly_and_tossopt_never():
    f = figures_of("03_seed_comparison")
    velocity = load_robot("iiwa7", "datasheet").limits.velocity
    over = [np.max(np.abs(dq) / velocity) > 1.0 for dq in f["seed_dq"]]
    distances = np.hypot(*np.array(f["targets"])[:, :2].T)
    assert sum(over) > len(over) / 2  # "most of its throws"
    assert any(o for o, d in zip(over, distances) if d < 1.5)  # "near targets included"
    assert all(np.max(np.abs(t[1]) / velocity) <= 1.0 + 1e-6 for t in f["tossopt"] if t is not None)
    assert f["seed_reached"]


@pytest.mark.slow
def test_seed_notebook_every_refusal_has_its_reason():
    f = figures_of("03_seed_comparison")
    for planned, reason in zip(f["tossopt"], f["refusals"]):
        assert (planned is None) == bool(reason)


# -- 04: the goals and the real robot's reach ------------------------------------------------------
@pytest.mark.slow
def test_goals_notebook_free_stroke_throws_every_goal_with_less_joint_speed_than_the_seed_stroke():
    f = figures_of("04_goals_and_limits")
    assert sorted(name for name, stroke in f["relaxed"] if stroke == "free") == sorted(f["goals"])
    assert len(f["shares"]) == len(f["goals"]) and max(f["shares"]) < 1.0


@pytest.mark.slow
def test_goals_notebook_under_real_limits_only_the_near_bin_and_the_low_goal_plan():
    f = figures_of("04_goals_and_limits")
    planned = [name for name, reason in f["real"].items() if reason is None]
    assert planned == ["bin at 1.41 m", "low goal"]
    # "a goal too far comes with the farthest throw found ...; a goal too high, with the news that no throw arrives"
    assert all(f["real"][name].startswith("too far") for name in ("bin at 4.24 m", "bin at 7.07 m"))
    assert all(f["real"][name].startswith("no throw arrives") for name in ("high goal", "three-pointer"))
    max_distance, bin_distance = f["bin"]
    assert 0 < max_distance < bin_distance


@pytest.mark.slow
def test_goals_notebook_verified_reach_is_planned_near_the_optimum_at_every_heading():
    f = figures_of("04_goals_and_limits")
    optimum, verified = np.array(f["optimum"]), np.array(f["verified"])
    assert np.all(verified > 0) and np.all(np.abs(verified - optimum) < 0.1 * optimum)
    # the spread along a heading row is the local solves', a few per cent, not a physical effect
    assert np.all(np.ptp(optimum, axis=1) < 0.1 * optimum.mean(axis=1))
    assert np.all(np.ptp(verified, axis=1) < 0.1 * verified.mean(axis=1))
    target, position, velocity, _ = f["farthest"]
    row = f["heights"].index(0.0)
    assert math.hypot(target[0], target[1]) == pytest.approx(verified[row, 0], abs=1e-9)
    landing, angle = closed_form_landing([position, velocity], target)
    assert np.linalg.norm(landing - np.array(target)) < 1e-3
    assert math.degrees(angle) == pytest.approx(-45.0, abs=0.1)


@pytest.mark.slow
def test_goals_notebook_reach_is_longest_between_shallow_and_steep_and_the_seed_stroke_barely_throws():
    f = figures_of("04_goals_and_limits")
    by_angle = f["by_angle"]
    assert int(np.argmax(by_angle)) not in (0, len(by_angle) - 1)
    assert max(f["seed_stroke_reach"]) < 0.5 < float(np.min(f["verified"]))
    assert f["three_speed"] > 1.5 * f["farthest"][3]


def test_bring_your_own_arm_plans_simulates_plays_back_and_verifies_its_reach():
    f = figures_of("05_bring_your_own_arm")
    assert f["nq"] == 7 and f["same_as_shipped"]  # the URDF by path is the shipped Panda
    assert f["planned_miss"] < 1e-3
    assert f["simulated_miss"] < 0.01 and f["violations"] == []
    assert f["html_size"] <= 3_000_000
    reach, verified = f["reach"]
    assert verified > 0.5 and abs(verified - reach) < 0.2 * reach
    assert f["far"][0] == pytest.approx(verified)  # the verified distance plans again
