"""What an evaluation reports: the Fig. 5 table in Markdown, the JSON of every throw, and figures."""

from __future__ import annotations

import math
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from .grids import approach_text
from .metrics import NEAR_DISTANCE, RECONTACT, Row, ThrowRecord, number_text, point_text, summarize
from .run import make_throw, simulate_throw

JSON_UNITS = ("SI: lengths and errors [m] (targets, distances, xy_error, range_error, release_position_error, "
              "near_distance), times [s], velocities [m/s], angles [rad]; a key ending in _deg is in degrees, _cm in "
              "centimetres, _mm in millimetres, _ms in milliseconds, _mm_s in mm/s, _s in seconds; a *_ratio or "
              "*_fraction is a share")
"""What the ``units`` entry of ``tossopt eval --json`` says."""


def markdown_table(rows: list[Row]) -> str:
    """The Fig. 5 table in Markdown (XY in cm, angles in degrees; "≤ 3 m" = within 3 m of the base)."""
    num = number_text
    head = ("| method | release | planned | landed | RMS XY [cm] | RMS angle [°] | RMS φ [°] "
            "| ≤ 3 m: RMS XY [cm] | RMS angle [°] | RMS φ [°] | worst XY [cm] | short | release Δt [ms] "
            "| release Δp [mm] | release Δv [mm/s] | recontact | limit/torque violations | within datasheet speeds |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        lines.append(
            f"| {r.method} | {r.release} | {r.planned}/{r.targets} | {r.landed} | {num(r.rms_xy_cm, 2)} "
            f"| {num(r.rms_angle_deg, 2)} | {num(r.rms_phi_deg, 3)} | {num(r.near_rms_xy_cm, 2)} "
            f"| {num(r.near_rms_angle_deg, 2)} | {num(r.near_rms_phi_deg, 3)} | {num(r.worst_xy_cm, 1)} "
            f"| {num(100 * r.short_fraction, 0)}% | {num(r.mean_release_dt_ms, 1)} | {num(r.mean_release_dp_mm, 1)} "
            f"| {num(r.mean_release_dv_mm_s, 0)} | {r.recontacts} | {r.throws_with_violations} "
            f"| {r.within_datasheet}/{r.planned} |"
        )
    return "\n".join(lines)


def comparison_table(by_engine: dict[str, list[ThrowRecord]]) -> str:
    """The paper's Fig. 5 beside each engine's rows (the rebuilt seed's and tossopt's), XY in cm.

    The paper's figures are read from :mod:`tossopt.baselines.seed_paper` (data with its source).
    """
    from ..baselines.seed_paper import paper_rows

    num = number_text
    head = ("| source | method | release | landed | RMS XY [cm] | RMS angle [°] | RMS φ [°] | ≤ 3 m: RMS XY [cm] "
            "| RMS angle [°] | RMS φ [°] | short |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for p in paper_rows():
        lines.append(f"| paper (Fig. 5, its Drake) | seed | launch angle {p.threshold_deg:+g}° | — "
                     f"| {num(100 * p.rms_xy, 1)} | {num(p.rms_angle_deg, 2)} | {num(p.rms_phi_deg, 3)} "
                     f"| {num(100 * p.near_rms_xy, 1)} | {num(p.near_rms_angle_deg, 2)} "
                     f"| {num(p.near_rms_phi_deg, 3)} | — |")
    for engine, records in by_engine.items():
        for r in summarize(records):
            lines.append(f"| {ENGINE_NAMES.get(engine, engine)} | {r.method} | {r.release} | {r.landed}/{r.planned} "
                         f"| {num(r.rms_xy_cm, 1)} | {num(r.rms_angle_deg, 2)} | {num(r.rms_phi_deg, 3)} "
                         f"| {num(r.near_rms_xy_cm, 1)} | {num(r.near_rms_angle_deg, 2)} "
                         f"| {num(r.near_rms_phi_deg, 3)} | {num(100 * r.short_fraction, 0)}% |")
    return "\n".join(lines)


ENGINE_NAMES = {"mujoco": "rebuilt, MuJoCo", "drake": "rebuilt, Drake"}
"""How the comparison table names each engine's rows (in Drake the seed's are its own cell's)."""


def jsonable(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None (JSON has no NaN), through dicts and lists."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    return value


def report(records: list[ThrowRecord], *, grid: str, robot: str, limits: str, small: bool,
           approach: float | tuple[float, float], timings: dict[str, float], workers: int,
           by_engine: dict[str, list[ThrowRecord]] | None = None) -> dict[str, Any]:
    """Everything ``tossopt eval`` writes as JSON: settings, the table's rows, every throw.

    ``by_engine``: the records of each engine, when more than MuJoCo ran (``rows`` and ``throws``
    then carry an ``engine`` key, and ``paper`` the seed paper's figures with their source).
    """
    refused = [r for r in records if not r.planned]
    extra: dict[str, Any] = {}
    if by_engine is not None:
        from ..baselines.seed_paper import paper_rows, paper_source

        extra = {"engines": list(by_engine),
                 "engine_rows": [{"engine": e, **asdict(r)} for e, rs in by_engine.items() for r in summarize(rs)],
                 "engine_throws": [{"engine": e, **asdict(r)} for e, rs in by_engine.items() for r in rs],
                 "paper": {"source": paper_source(), "rows": [asdict(p) for p in paper_rows()]}}
    return jsonable({**extra,
        "grid": grid, "robot": robot, "limits": limits, "small": small, "workers": workers,
        "approach_deg": np.degrees(approach).tolist(), "approach_text": approach_text(approach),
        "near_distance": NEAR_DISTANCE, "units": JSON_UNITS,
        "wall_time_s": timings, "rows": [asdict(r) for r in summarize(records)],
        "refused": [{"target": r.target, "method": r.method, "reason": r.refusal} for r in refused],
        "throws": [asdict(r) for r in records],
    })


def markdown_report(data: dict[str, Any], rows: list[Row],
                    by_engine: dict[str, list[ThrowRecord]] | None = None) -> str:
    """The Markdown file: what was run, the table(s), and the refused targets.

    On the seed's grid, with ``by_engine``, the paper's Fig. 5 comes first beside every engine's
    rows, then each engine's full table.
    """
    times = ", ".join(f"{m} {t:.0f} s" for m, t in data["wall_time_s"].items())
    lines = [
        f"# tossopt eval: {data['grid']} grid{' (small)' if data['small'] else ''}, {data['robot']}, "
        f"{data['limits']} limits",
        "",
        f"Approach request {data.get('approach_text', data['approach_deg'])}; errors over the throws that landed; "
        f"\"≤ 3 m\": targets "
        f"within {data['near_distance']:g} m of the base; \"short\": share of landed throws that fell short; "
        f"release Δt, Δp, Δv: mean magnitudes of the ball state at separation minus the plan's release; "
        f"\"recontact\": landed throws whose ball touched the robot more than {1e3 * RECONTACT:g} ms after "
        f"leaving the fingers. Wall time on "
        f"{data['workers']} worker(s): {times}.",
        "",
    ]
    if by_engine is not None and data["grid"] == "seed":
        from ..baselines.seed_paper import paper_source

        lines += ["The paper's figures beside the rebuilt seed's and tossopt's (XY in cm; the seed's own Drake "
                  f"cell for its throws in Drake). The paper's: {paper_source()}", "", comparison_table(by_engine), ""]
    if by_engine is not None and (len(by_engine) > 1 or "mujoco" not in by_engine):
        for engine, records in by_engine.items():
            lines += [f"### {engine}", "", markdown_table(summarize(records)), ""]
    else:
        lines.append(markdown_table(rows))
    if data["refused"]:
        lines += ["", f"Refused by the planner: {len(data['refused'])} targets."]
        lines += [f"- {point_text(r['target'])} m ({r['method']}): {r['reason']}" for r in data["refused"]]
    failed = [t for t in data["throws"] if t.get("error") is not None]
    if failed:  # planned, then broke in the simulator: counted nowhere else in the table
        lines += ["", f"Failed in the simulator: {len(failed)} planned throws."]
        lines += [f"- {point_text(t['target'])} m ({t['method']}): {t['error']}" for t in failed]
    return "\n".join(lines) + "\n"


def write_figures(png: str, records: list[ThrowRecord], targets: np.ndarray, approach: Any, robot: str,
                  limits: str) -> list[str]:
    """The XY error map of each method, and the joints of its median throw, as PNG files; returns their paths.

    The first method's map is ``png`` itself, the others' beside it (``<stem>_<method>.png``); the
    median throw is planned and simulated again here for its full time series (``<stem>_joints.png``).
    """
    from ..viz.figures import error_map, joint_trajectories

    path = Path(png)
    written: list[str] = []
    for method in dict.fromkeys(r.method for r in records):
        mine = [r for r in records if r.method == method and r.threshold_deg in (None, 0.0)
                and r.gripper_period is None]
        errors = np.full(len(targets), math.nan)
        for r in mine:
            errors[r.index] = r.xy_error if r.landed else math.nan
        first = not written
        out = path if first else path.with_name(f"{path.stem}_{method}{path.suffix}")
        release = "compensated release" if method == "tossopt" else "launch-angle release 0°"
        error_map(targets, errors, path=out, failed=[not r.planned for r in sorted(
            {r.index: r for r in mine}.values(), key=lambda r: r.index)],
            title=f"XY error, {method} ({release}), {limits} limits")
        written.append(str(out))
        landed = sorted((r for r in mine if r.landed), key=lambda r: r.xy_error)
        if landed:  # the median throw, simulated again here for its full time series
            pick = landed[len(landed) // 2]
            throw = make_throw(method, np.array(pick.target), approach, robot, limits)
            result = simulate_throw(method, throw, pick.threshold_deg)
            joints = path.with_name(f"{path.stem}{'' if first else '_' + method}_joints{path.suffix}")
            joint_trajectories(result, plan=throw, path=joints)
            written.append(str(joints))
    return written
