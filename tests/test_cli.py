"""Tests of the ``tossopt`` command line: every bad request is one line on stderr, exit status 2,
checked before any planning, simulation or evaluation, and said in the command's own words."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import tossopt
from tossopt import cli
from tossopt.cli import commands, reach, text
from tossopt.errors import InfeasibleThrow


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    """``tossopt argv`` in this process: its exit status, stdout and stderr."""
    try:
        code = cli.main(argv)
    except SystemExit as exc:  # argparse's own exits
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def assert_refused(code: int, err: str, *words: str) -> None:
    """Exit status 2, one line on stderr, no traceback, and each of ``words`` in it."""
    assert code == 2, err
    assert "Traceback" not in err
    assert err.endswith("\n") and err.count("\n") == 1, f"expected one line, got {err!r}"
    for word in words:
        assert word in err, f"{word!r} not in {err!r}"


@pytest.fixture
def no_work(monkeypatch: pytest.MonkeyPatch) -> None:
    """Fail the test if the command gets as far as planning, reaching or evaluating."""

    def started(*args: object, **kwargs: object) -> None:
        raise AssertionError("the work started before the arguments were checked")

    from tossopt.eval import command

    monkeypatch.setattr(commands, "plan_request", started)
    monkeypatch.setattr(reach, "reach_optimum", started)
    monkeypatch.setattr(command, "run_grid", started)
    monkeypatch.setattr(command, "perturbed_main", started)


def _bad_paths(tmp_path: Path) -> dict[str, str]:
    read_only = tmp_path / "read-only"
    read_only.mkdir()
    read_only.chmod(0o555)
    file = tmp_path / "a-file"
    file.write_text("")
    return {
        "empty": "",
        "proc": "/proc/tossopt-test.png",
        "missing directory": str(tmp_path / "missing" / "out.png"),
        "a directory": str(tmp_path),
        "inside a file": str(file / "out.png"),
        "read-only directory": str(read_only / "out.png"),
        "read-only file system": "/sys/tossopt-test.png",
    }


OUTPUTS = [
    (["throw", "1.5", "0.8", "0.0"], "--html"),
    (["reach"], "--png"),
    (["eval", "--small"], "--json"),
    (["eval", "--small"], "--markdown"),
    (["eval", "--small"], "--png"),
]


@pytest.mark.parametrize(("command", "option"), OUTPUTS, ids=[f"{c[0]} {o}" for c, o in OUTPUTS])
@pytest.mark.parametrize("kind", ["empty", "proc", "missing directory", "a directory", "inside a file",
                                  "read-only directory", "read-only file system"])
def test_an_output_path_that_cannot_be_written_is_refused_before_any_work(command, option, kind, tmp_path, capsys,
                                                                         no_work):
    if kind == "read-only directory" and os.geteuid() == 0:
        pytest.skip("root writes into read-only directories (the read-only file system case stands in)")
    if kind == "read-only file system" and os.access("/sys", os.W_OK) and os.geteuid() != 0:
        pytest.skip("no read-only /sys here")
    path = _bad_paths(tmp_path)[kind]
    code, out, err = run([*command, option, path], capsys)
    assert_refused(code, err, option)
    assert out == ""


def test_a_png_option_wants_a_png_file(tmp_path, capsys, no_work):
    code, _, err = run(["reach", "--png", str(tmp_path / "map.jpg")], capsys)
    assert_refused(code, err, "--png", ".png")


@pytest.mark.parametrize(("argv", "words"), [
    (["reach", "--heading-step", "0"], ["--heading-step", "above 0"]),
    (["reach", "--heading-step", "-45"], ["--heading-step", "above 0"]),
    (["reach", "--heading-step", "400"], ["--heading-step", "at most 360"]),
    (["reach", "--heading-step", "nan"], ["--heading-step", "finite"]),
    (["reach", "--heights", "nan"], ["--heights", "finite"]),
    (["reach", "--heights", "0", "inf"], ["--heights", "finite"]),
    (["reach", "--heights", "50"], ["--heights", "20 m"]),
    (["reach", "--approach-deg", "0"], ["--approach-deg", "horizontal"]),
    (["plan", "1.5", "0.8", "0", "--approach-deg", "-90"], ["--approach-deg", "-90", "above -90"]),
    (["plan", "1.5", "0.8", "0", "--approach-deg", "0"], ["horizontal", "descending"]),
    (["plan", "1.5", "0.8", "0", "--approach-deg", "10"], ["rising", "-10"]),
    (["plan", "1.5", "0.8", "0", "--approach-deg", "nan"], ["finite"]),
    (["plan", "1.5", "0.8", "0", "--approach-min-deg", "-10", "--approach-max-deg", "-30"],
     ["--approach-min-deg -10", "--approach-max-deg -30"]),
    (["plan", "1.5", "0.8", "0", "--approach-max-deg", "5"], ["--approach-max-deg", "rising"]),
    (["plan", "1.5", "0.8", "0", "--approach-min-deg", "-95"], ["--approach-min-deg", "-89 and 0"]),
    (["plan", "1.5", "0.8", "0", "--approach-max-deg", "-89.5"], ["--approach-max-deg", "-89 and 0"]),
    (["plan", "1.5", "0.8", "0", "--approach-deg", "-45", "--approach-max-deg", "-30"], ["not both"]),
    (["plan", "1.5", "0.8", "0", "--budget", "0"], ["--budget", "'none'"]),
    (["plan", "1.5", "0.8", "0", "--budget", "lots"], ["--budget", "'none'"]),
    (["plan", "nan", "0.8", "0"], ["argument x", "finite"]),
    (["plan", "1.5", "0.8", "0", "--robot", "ur10"], ["--robot", "iiwa7"]),
    (["plan", "1.5", "0.8", "0", "--limits", "loose"], ["--limits", "datasheet"]),
    (["throw", "1.5", "0.8", "0", "--stroke", "whip"], ["--stroke", "free"]),
    (["eval", "--grid", "moon"], ["--grid", "reach"]),
    (["eval", "--workers", "0"], ["--workers", "at least 1"]),
    (["eval", "--workers", "100000"], ["--workers 100000", "per CPU"]),
    (["eval", "--perturb", "gravity x2"], ["--perturb", "'all'", "'sensor noise'"]),
    (["eval", "--perturb-seed", "-1"], ["--perturb-seed", "0 or more"]),
    (["eval", "--closed-loop"], ["--closed-loop", "--perturb"]),
    (["eval", "--perturb", "random", "--method", "seed"], ["--perturb", "--method seed"]),
    (["eval", "--robot", "xarm7", "--method", "seed"], ["--method seed", "--robot iiwa7", "--robot xarm7",
                                                        "--method tossopt"]),
    (["eval", "--robot", "panda", "--method", "both", "--small"], ["--method both", "--robot panda"]),
    ([], ["COMMAND"]),
])
def test_a_malformed_request_is_one_line_in_the_commands_words(argv, words, capsys, no_work):
    code, out, err = run(argv, capsys)
    assert_refused(code, err, *words)
    for python in ("np.radians", "budget=None", "limits=", " rad", "None"):
        assert python not in err, f"{python!r} speaks Python (or radians) to a command-line user: {err!r}"


def test_library_messages_are_told_in_options():
    message = ("no throw found that arrives at between -60.0° and -30.0° at this heading and height within the "
               "search budget (plan(..., budget=None) searches without a bound). Try a closer target, or "
               "limits='seed' (not physical).")
    told = cli.cli_message(message)
    assert "--budget none searches without a bound" in told and "--limits seed (not physical)" in told
    assert "arrives between -60.0°" in told
    assert "budget=None" not in told and "limits='" not in told and "at between" not in told


def test_a_refused_throw_is_one_line_that_names_options_not_arguments(capsys):
    code, out, err = run(["plan", "6", "0", "0", "--approach-deg", "-45"], capsys)
    assert_refused(code, err, "tossopt plan: cannot throw")
    assert out == ""
    for python in ("budget=None", "limits='", "np.radians", "at between"):
        assert python not in err


def test_printed_numbers_never_show_a_negative_zero():
    assert text.number(-1e-9, 4) == "0.0000" and text.number(-0.00004, 4) == "0.0000"
    assert text.number(-0.00006, 4) == "-0.0001" and text.number(-2.5, 1) == "-2.5"
    assert text.vector([3.2, -1e-12, -0.0], 4) == "(3.2000, 0.0000, 0.0000)"


def _stub_plan() -> SimpleNamespace:
    limits = SimpleNamespace(name="datasheet")
    return SimpleNamespace(
        target=np.array([3.2, 0.0, 0.0]), landing=np.array([3.2, -1e-13, -2e-16]), approach_angle=-0.8,
        flight_time=0.72, stroke="free", robot=SimpleNamespace(name="iiwa7", limits=limits),
        release=SimpleNamespace(time=0.47, position=np.array([0.38, -1e-9, 0.42]), speed=5.07, fraction=0.56,
                                throw_time=0.48),
        checks=SimpleNamespace(landing_error=1e-12, max_speed_ratio=1.0, max_torque_ratio=0.79,
                               release_sensitivity=3.71, release_jitter=0.0, jitter_shift=0.0),
        trajectory=SimpleNamespace(duration=0.89),
        solver=SimpleNamespace(total_time=0.3, iterations=22, status="Solve_Succeeded", starts_tried=2),
    )


def _stub_result() -> SimpleNamespace:
    return SimpleNamespace(landed=True, released=True, landing=np.array([3.2001, -4e-6, 0.0]), xy_error=0.0004,
                           angle_error=-1e-9)


def test_a_described_plan_and_simulation_show_no_negative_zero():
    shown = text.describe_plan(_stub_plan()) + "\n" + text.describe_simulation(_stub_result())
    assert "-0.0" not in shown
    assert "landing       (3.2000, 0.0000, 0.0000) m" in shown


def test_play_prints_the_simulated_landing_and_how_to_stop_once(monkeypatch, capsys):
    waited = []

    class FakePlayback:
        def __enter__(self) -> FakePlayback:
            return self

        def __exit__(self, *exc: object) -> None:
            pass

        def wait(self) -> None:
            waited.append(True)

    def fake_play(shown: object, *, plan: object) -> FakePlayback:
        print("tossopt playback at http://127.0.0.1:7000/static/ (Ctrl-C to stop)")  # as tossopt.viz.play does
        return FakePlayback()

    import tossopt.viz

    monkeypatch.setattr(commands, "plan_request", lambda args, request: _stub_plan())
    monkeypatch.setattr(tossopt, "simulate", lambda plan: _stub_result())
    monkeypatch.setattr(tossopt.viz, "play", fake_play)
    code, out, err = run(["play", "3.2", "0", "0"], capsys)
    assert code == 0 and waited == [True]
    assert (out + err).count("Ctrl-C") == 1
    assert "simulated     landing (3.2001, 0.0000, 0.0000) m" in out


def test_plan_json_names_its_units_and_gives_the_approach_in_degrees_too(capsys):
    import json

    code, out, _ = run(["plan", "1.5", "0.8", "0", "--approach-deg", "-45", "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    assert data["approach_angle_deg"] == pytest.approx(-45.0, abs=0.1)
    assert data["approach_angle"] == pytest.approx(math.radians(data["approach_angle_deg"]))
    assert data["approach_angle_request_deg"] == pytest.approx([-45.0, -45.0])
    assert data["units"]["approach_angle"] == "rad" and data["units"]["release.dq"] == "rad/s"
    assert data["units"]["target"] == "m"


# --- the compiled-code cache --------------------------------------------------------------------


@pytest.fixture
def compiling(monkeypatch: pytest.MonkeyPatch):
    """``codegen.compile_all`` stands in for compiles that take ``seconds`` (or until ``release`` is set)."""
    import threading

    from tossopt import codegen

    state = SimpleNamespace(calls=0, seconds=0.0, release=threading.Event())

    def compile_all(timeout: float | None = None) -> bool:
        state.calls += 1
        state.release.wait(state.seconds)
        return True

    monkeypatch.setattr(codegen, "compile_all", compile_all)
    monkeypatch.setattr(cli, "NOTE_AFTER", 0.02)
    monkeypatch.setattr(commands, "plan_request", lambda args, request: _stub_plan())
    yield state
    state.release.set()


@pytest.mark.parametrize(("seconds", "terminal", "noted"), [(0.3, True, True), (0.3, False, False), (0.0, True, False)])
def test_plan_waits_for_the_compiles_and_says_so_on_a_terminal_only_while_they_run(seconds, terminal, noted, compiling,
                                                                                  capsys, monkeypatch):
    compiling.seconds = seconds
    monkeypatch.setattr(sys.stderr, "isatty", lambda: terminal)
    code, out, err = run(["plan", "3.2", "0", "0"], capsys)
    assert code == 0 and compiling.calls == 1
    assert "landing       (3.2000, 0.0000, 0.0000) m" in out and cli.COMPILING_NOTE not in out
    assert err == (cli.COMPILING_NOTE + "\n" if noted else "")


def test_a_refused_throw_still_leaves_the_cache_but_play_does_not_wait(compiling, capsys, monkeypatch):
    def refuse(args: object, request: object) -> None:
        raise InfeasibleThrow("cannot throw that far. Try limits='seed'.")

    monkeypatch.setattr(commands, "plan_request", refuse)
    code, _, err = run(["plan", "9", "0", "0"], capsys)
    assert code == 2 and compiling.calls == 1 and err.count("\n") == 1
    code, _, _ = run(["play", "9", "0", "0"], capsys)
    assert code == 2 and compiling.calls == 1


def _default_sigint() -> None:
    """In a child about to run: SIGINT as at a terminal (a background job starts with it ignored)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_while_waiting_for_the_compiles_exits_130_without_a_traceback(compiling, capsys):
    import _thread
    import threading

    compiling.seconds = 60.0
    # Ctrl-C reaches Python only where SIGINT is not ignored (a background job's is): as at a terminal.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        threading.Timer(0.2, _thread.interrupt_main).start()
        code, out, err = run(["plan", "3.2", "0", "0"], capsys)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert code == 130 and compiling.calls == 1
    assert err == "tossopt: interrupted\n" and "landing" in out


@pytest.mark.slow
def test_ctrl_c_during_a_real_compile_exits_130_and_leaves_only_whole_cache_entries(tmp_path):
    import hashlib
    import pty
    import select
    import shutil
    import signal
    import time

    if shutil.which("gcc") is None:
        pytest.skip("no gcc: nothing compiles")
    cache = tmp_path / "cache"
    master, child = pty.openpty()  # a terminal, so that the command says it is compiling
    env = {**os.environ, "TOSSOPT_CACHE": str(cache)}
    for name in ("TOSSOPT_COMPILE", "TOSSOPT_NO_COMPILE"):  # compile in the background, as by default
        env.pop(name, None)
    process = subprocess.Popen([sys.executable, "-m", "tossopt.cli", "plan", "1.5", "0.8", "0", "--approach-deg",
                                "-45"], stdin=child, stdout=child, stderr=child, env=env, start_new_session=True,
                               preexec_fn=_default_sigint)
    os.close(child)
    seen = b""
    deadline = time.monotonic() + 120
    while cli.COMPILING_NOTE.encode() not in seen and time.monotonic() < deadline and process.poll() is None:
        if select.select([master], [], [], 0.5)[0]:
            seen += os.read(master, 4096)
    assert cli.COMPILING_NOTE.encode() in seen, seen.decode(errors="replace")
    os.killpg(process.pid, signal.SIGINT)  # what Ctrl-C does to the foreground process group
    assert process.wait(60) == 130
    while select.select([master], [], [], 0.5)[0]:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the other end is closed
            break
        if not chunk:
            break
        seen += chunk
    os.close(master)
    text = seen.decode(errors="replace")
    assert "tossopt: interrupted" in text and "Traceback" not in text
    entries = list(cache.iterdir()) if cache.exists() else []  # made by the first compile that finished
    for library in (p for p in entries if p.suffix == ".so"):  # an interrupted compile leaves nothing
        checksum = library.with_name(library.name + ".sha256")
        assert checksum.read_text().strip() == hashlib.sha256(library.read_bytes()).hexdigest()
    indexes = [p for p in entries if "-index-" in p.name]  # each names a library, written whole
    assert all(p.read_text().endswith(".so") and "/" not in p.read_text() for p in indexes)
    assert not [p for p in entries if p.suffix not in (".so", ".sha256") and p not in indexes]


# --- reach -------------------------------------------------------------------------------------


def _threshold(limit: float, holes: tuple[float, ...] = ()):
    """A stand-in for planning: throws up to ``limit`` [m] are planned, except at ``holes``."""
    asked: list[float] = []

    def plans(distance: float) -> bool:
        asked.append(distance)
        return distance <= limit + 1e-12 and not any(abs(distance - h) < 1e-9 for h in holes)

    return plans, asked


def test_verified_reach_is_the_farthest_planned_distance_to_a_centimetre():
    plans, asked = _threshold(3.163)
    assert verified(3.25, plans) == pytest.approx(3.16)
    assert all(d <= 3.25 for d in asked)
    plans, asked = _threshold(3.163)
    assert verified(3.1649, plans) == pytest.approx(3.16) and asked == [pytest.approx(3.16), pytest.approx(3.17)]
    plans, asked = _threshold(3.163)  # an optimum short of what plans: the search steps out
    assert verified(3.05, plans) == pytest.approx(3.16) and max(asked) <= 3.05 + 0.16


def test_verified_reach_is_always_a_distance_that_was_planned():
    plans, asked = _threshold(3.3, holes=(3.24, 3.25))
    found = verified(3.25, plans)
    assert plans(found) and found >= 3.2
    plans, _ = _threshold(0.0)
    assert math.isnan(verified(3.25, plans))
    assert math.isnan(verified(0.0, plans))


def verified(optimum: float, plans) -> float:
    return cli.verified_reach(optimum, plans)


class _FakePlanner:
    """Reaches 3.25 m (its optimum), but plans only throws up to 3.163 m."""

    def max_reach(self, heading: float, height: float, angle: float) -> tuple[float, np.ndarray]:
        return 3.25, np.zeros(3)

    def plan(self, target: np.ndarray, angle: float, *, diagnose: bool) -> object:
        if math.hypot(target[0], target[1]) > 3.163:
            raise InfeasibleThrow("too far")
        return object()


def test_reach_labels_the_verified_distance_and_the_reach_problems_optimum(monkeypatch, capsys, tmp_path):
    import tossopt.planning.planner as planning

    monkeypatch.setattr(planning, "get_planner", lambda robot, limits, stroke: _FakePlanner())
    png = tmp_path / "reach.png"
    code, out, err = run(["reach", "--heights", "0", "--heading-step", "180", "--png", str(png)], capsys)
    assert code == 0, err
    verified_part, optimum_part = out.split("reach problem's optimum")
    assert "'tossopt plan' plans, verified by planning it" in verified_part
    assert "3.16" in verified_part and "3.25" not in verified_part
    assert "3.25" in optimum_part and "local optimum" in optimum_part
    assert png.read_bytes()[:4] == b"\x89PNG"
    code, out, _ = run(["reach", "--heights", "0", "--heading-step", "180", "--quick"], capsys)
    assert code == 0 and "verified" not in out and "3.25" in out


def test_the_verified_reach_really_plans_and_a_centimetre_farther_does_not(capsys):
    code, out, err = run(["reach", "--heights", "0", "--heading-step", "360"], capsys)
    assert code == 0, err
    rows = [line for line in out.splitlines() if line.strip().startswith("0.00")]
    verified_distance, optimum = (float(row.split()[-1]) for row in rows)
    assert verified_distance > 0.4 and abs(verified_distance - optimum) < 0.3
    tossopt.plan((verified_distance, 0.0, 0.0), math.radians(-45))  # raises if it does not
    with pytest.raises(tossopt.InfeasibleThrow):
        tossopt.plan((verified_distance + 0.01, 0.0, 0.0), math.radians(-45))


# --- help ----------------------------------------------------------------------------------------


def test_every_option_of_every_command_is_explained():
    parser = cli.build_parser()
    (commands,) = [a for a in parser._actions if a.dest == "command"]
    for name, sub in commands.choices.items():
        for action in sub._actions:
            assert action.help, f"tossopt {name} {action.option_strings or action.dest} has no help"


def test_reach_help_explains_stroke_approach_and_heights(capsys):
    code, out, _ = run(["reach", "--help"], capsys)
    assert code == 0
    out = " ".join(out.split())
    for words in ("--stroke", "A4 and A6", "--approach-deg", "default -45", "--heights", "[m]"):
        assert words in out


# --- as a program --------------------------------------------------------------------------------


@pytest.mark.parametrize("argv", [
    ["reach", "--heading-step", "0"],
    ["throw", "1.5", "0.8", "0", "--html", "/proc/tossopt-test.html"],
    ["plan", "1.5", "0.8", "0", "--approach-deg", "-90"],
])
def test_the_program_exits_2_with_one_line_and_no_traceback(argv):
    done = subprocess.run([sys.executable, "-m", "tossopt.cli", *argv], capture_output=True, text=True,
                          timeout=120, check=False)
    assert_refused(done.returncode, done.stderr)
    assert done.stdout == ""
