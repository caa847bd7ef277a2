"""Simulate planned throws on a small reachable grid and report the seed's error figures.

    python benchmarks/sim_throws.py                        # the planner and simulator as shipped
    python benchmarks/sim_throws.py --clean-release-deg 30 # a looser clean-release cone
    python benchmarks/sim_throws.py --release-dt 0         # no fine release window (1 ms throughout)

Targets: radii 1.2, 1.8 and 2.4 m at 8 headings, z = 0, approach −45°, datasheet limits, the
contact gripper. Prints and writes ``benchmarks/results/<name>.md`` and ``.json`` (default name
``sim_throws``): RMS XY error [cm], RMS approach-angle error [deg], RMS φ error [deg], the
release-state errors that trace a miss (timing, arm tracking, finger contact after separation),
limit violations and the wall time per throw, with the command line and the commit measured.

To measure a fixed commit while others edit the tree: ``git archive <commit> | tar -x -C SNAP``,
``echo <commit> > SNAP/.commit``, run with ``PYTHONPATH=SNAP`` (the table then names that commit).
Fields a given commit's ``SimResult`` lacks are reported as "–".
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import shlex
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import tossopt
from tossopt.planning.planner import Planner
from tossopt.planning.settings import ProblemSettings

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
RESULTS = HERE / "results"
RADII = (1.2, 1.8, 2.4)
HEADINGS_DEG = tuple(range(0, 360, 45))


def _where(source: Path) -> str:
    """Which tossopt was measured, without naming this machine's folders."""
    return "this checkout" if source == REPO else "an exported snapshot"


def git_state() -> dict[str, Any]:
    """The tossopt measured: its folder, commit, and whether ``tossopt/`` differs from the commit."""
    source = Path(tossopt.__file__).resolve().parent.parent
    if source != REPO or ((REPO / ".commit").is_file() and not (REPO / ".git").exists()):
        stamp = source / ".commit"
        return {"tossopt_source": _where(source), "commit": stamp.read_text().strip() if stamp.is_file() else "",
                "tossopt_dirty": False, "snapshot": True}

    def git(*args: str) -> str:
        try:
            return subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True, check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            return ""

    dirty = git("status", "--porcelain", "--untracked-files=no", "--", "tossopt")
    return {"tossopt_source": _where(source), "commit": git("rev-parse", "HEAD"), "tossopt_dirty": bool(dirty),
            "dirty_files": dirty.splitlines(), "snapshot": False}


def environment() -> dict[str, Any]:
    import mujoco
    return {"python": sys.version.split()[0], "platform": platform.platform(), "mujoco": mujoco.__version__,
            "numpy": np.__version__, "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            **git_state()}


def field(result: Any, name: str) -> Any:
    """``result.<name>``, or NaN where this commit's SimResult has no such field."""
    return getattr(result, name, math.nan)


def norm(value: Any) -> float:
    array = np.asarray(value, dtype=float)
    return float(np.linalg.norm(array)) if array.size and np.all(np.isfinite(array)) else math.nan


def rms(values: list[float]) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if values else math.nan


def cell(value: Any, digits: int = 3) -> str:
    if isinstance(value, float):
        return "–" if not math.isfinite(value) else f"{value:.{digits}f}"
    return str(value)


def table(headers: list[str], rows: list[list[Any]], digits: int = 3) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    lines += ["| " + " | ".join(cell(v, digits) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clean-release-deg", type=float, default=None,
                        help="planner's clean-release cone [deg] (default: the planner's own)")
    parser.add_argument("--release", default="compensated", choices=("compensated", "seed"))
    parser.add_argument("--threshold-deg", type=float, default=0.0)
    parser.add_argument("--release-dt", type=float, default=None,
                        help="physics step in the release window [s]; 0 for none (default: simulate's)")
    parser.add_argument("--name", default="sim_throws", help="result file stem in benchmarks/results/")
    args = parser.parse_args()
    command = "python benchmarks/sim_throws.py" + "".join(" " + shlex.quote(a) for a in sys.argv[1:])

    robot = tossopt.load_robot("iiwa7", "datasheet")
    settings = ProblemSettings()
    if args.clean_release_deg is not None:
        settings = ProblemSettings(clean_release_angle=math.radians(args.clean_release_deg))
    planner = Planner(robot, settings=settings)
    sim_kwargs: dict[str, Any] = {"release": args.release, "threshold_deg": args.threshold_deg}
    if args.release_dt is not None:
        sim_kwargs["release_dt"] = args.release_dt if args.release_dt > 0 else None
    env = environment()

    per_target: list[dict[str, Any]] = []
    for radius in RADII:
        for heading_deg in HEADINGS_DEG:
            heading = math.radians(heading_deg)
            target = np.array([radius * math.cos(heading), radius * math.sin(heading), 0.0])
            row: dict[str, Any] = {"radius": radius, "heading_deg": heading_deg, "target": target}
            try:
                plan = planner.plan(target, approach_angle=math.radians(-45))
            except tossopt.TossoptError as error:
                row["refused"] = str(error).splitlines()[0]
                per_target.append(row)
                continue
            started = time.perf_counter()
            result = tossopt.simulate(plan, **sim_kwargs)
            wall = time.perf_counter() - started
            contact_after = field(result, "free_flight_time") - field(result, "separation_time")
            row.update(
                landed=bool(result.landed), xy_error=float(result.xy_error), angle_error=float(result.angle_error),
                heading_error=float(result.heading_error), range_error=float(result.range_error),
                release_time_error=float(result.release_time_error), opening_delay=float(result.opening_delay),
                release_velocity_error=norm(result.release_velocity_error),
                release_slip_velocity=norm(result.release_slip_velocity),
                tracking_velocity=norm(field(result, "release_tracking_velocity")),
                contact_after_separation=float(contact_after),
                grip_friction_use=float(field(result, "grip_friction_use")),
                release_load=np.asarray(field(result, "release_load"), dtype=float),
                limit_violations=result.limit_violations(), wall_time=wall,
            )
            per_target.append(row)
            print(f"  r={radius} m, {heading_deg:3d}°: {result.summary()}, {wall:.2f} s", flush=True)

    done = [r for r in per_target if "refused" not in r]
    landed = [r for r in done if r["landed"]]
    recontact = sum(r["contact_after_separation"] > 1.5e-3 for r in landed)
    violations = sum(bool(r["limit_violations"]) for r in done)
    deg = math.degrees
    summary = {
        "targets": len(per_target), "simulated": len(done), "refused": len(per_target) - len(done),
        "landed": len(landed),
        "rms_xy_error_cm": 100 * rms([r["xy_error"] for r in landed]),
        "worst_xy_error_cm": 100 * max((r["xy_error"] for r in landed), default=math.nan),
        "rms_angle_error_deg": deg(rms([r["angle_error"] for r in landed])),
        "rms_heading_error_deg": deg(rms([r["heading_error"] for r in landed])),
        "worst_heading_error_deg": deg(max((abs(r["heading_error"]) for r in landed), default=math.nan)),
        "mean_release_velocity_error_mm_s": 1e3 * float(np.mean([r["release_velocity_error"] for r in landed])),
        "mean_tracking_velocity_error_mm_s": 1e3 * float(np.mean([r["tracking_velocity"] for r in landed])),
        "finger_contact_after_separation": recontact,
        "throws_with_limit_violations": violations,
        "mean_wall_time_s": float(np.mean([r["wall_time"] for r in done])),
        "max_wall_time_s": float(max(r["wall_time"] for r in done)),
    }

    dirty = " (tossopt/ had uncommitted changes)" if env.get("tossopt_dirty") else ""
    if env.get("snapshot"):
        dirty = " (exported snapshot of that commit)"
    lines = [
        "# Simulated throws on the reachable grid", "",
        f"`{command}` — commit `{env['commit'][:10]}`{dirty}, {env['date_utc']}, Python {env['python']}, "
        f"MuJoCo {env['mujoco']}.", "",
        f"Targets: radii {', '.join(str(r) for r in RADII)} m × {len(HEADINGS_DEG)} headings, z = 0, approach −45°, "
        f"iiwa7 datasheet limits, contact gripper, `{args.release}` release. "
        "Required: RMS XY ≤ 2 cm, RMS angle ≤ 1°, φ ≤ 0.05°, no limit exceeded, ≤ 1 s per throw.", "",
        table(["simulated (refused)", "landed", "RMS XY [cm]", "worst XY [cm]", "RMS angle [°]", "RMS φ [°]",
               "worst φ [°]", "finger contact after separation", "limit violations", "wall mean / max [s]"],
              [[f"{summary['simulated']} ({summary['refused']})", summary["landed"], summary["rms_xy_error_cm"],
                summary["worst_xy_error_cm"], summary["rms_angle_error_deg"], summary["rms_heading_error_deg"],
                summary["worst_heading_error_deg"], recontact, violations,
                f"{summary['mean_wall_time_s']:.2f} / {summary['max_wall_time_s']:.2f}"]]),
        "", "## Per target", "",
        "Release Δt: separation minus planned release (the ball leaves contact after the effective release). "
        "‖Δv‖: ball velocity at separation minus the plan's release velocity (timing included). "
        "Arm ‖Δv‖: grasp-frame velocity from the measured joints at separation minus the plan's at that instant.",
        "",
        table(["r [m]", "heading [°]", "XY [cm]", "angle [°]", "φ [°]", "release Δt [ms]", "delay [ms]",
               "‖Δv‖ [mm/s]", "arm ‖Δv‖ [mm/s]", "contact after sep. [ms]", "wall [s]"],
              [[r["radius"], r["heading_deg"], r.get("refused", "")] if "refused" in r else
               [r["radius"], r["heading_deg"], 100 * r["xy_error"], deg(r["angle_error"]), deg(r["heading_error"]),
                1e3 * r["release_time_error"], 1e3 * r["opening_delay"], 1e3 * r["release_velocity_error"],
                1e3 * r["tracking_velocity"], 1e3 * r["contact_after_separation"], r["wall_time"]]
               for r in per_target]),
    ]
    markdown = "\n".join(lines) + "\n"
    print(markdown)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / f"{args.name}.md").write_text(markdown)
    data = {"command": command, "environment": env, "summary": summary, "per_target": per_target}
    (RESULTS / f"{args.name}.json").write_text(json.dumps(_jsonable(data), indent=1) + "\n")
    print(f"wrote {RESULTS / (args.name + '.md')} and .json")


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, (np.integer, np.bool_)):
        return value.item()
    return value


if __name__ == "__main__":
    main()

