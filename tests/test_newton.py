import math

import casadi as ca
import numpy as np
import pytest

import tossopt
from tossopt import problem as pr
from tossopt.codegen import CompiledFunction
from tossopt.planner import get_planner


@pytest.fixture(scope="module")
def base():
    return tossopt.plan((1.8, 0.6, 0.0), approach_angle=np.radians(-45))


def _solve_both(base, target):
    problem = get_planner().problem
    params = pr.parameters(np.asarray(target), math.tan(math.radians(-45)), math.tan(math.radians(-45)))
    lbg, ubg = problem._bounds(True)
    newton = problem.newton.solve(base.solution, base.multipliers["lam_g"], base.multipliers["lam_x"], params,
                                  problem.lbx, problem.ubx, lbg, ubg)
    x_ipopt, _, ok, _, _ = problem.solve(base.solution, params, exact_angle=True, warm=base.multipliers,
                                         newton=False)
    return newton, x_ipopt, ok, params


def test_newton_from_a_neighbour_reaches_the_same_optimum_as_ipopt(base):
    newton, x_ipopt, ok, _ = _solve_both(base, (1.84, 0.62, 0.0))
    assert newton.success and ok
    assert newton.iterations <= 6
    # The objective is flat in some directions (its small regularising terms), so compare the
    # optimum's value tightly and the point loosely.
    f = ca.Function("f", [get_planner().problem._nlp["x"], get_planner().problem._nlp["p"]],
                    [get_planner().problem._nlp["f"]])
    params = pr.parameters(np.array([1.84, 0.62, 0.0]), -1.0, -1.0)
    assert float(f(newton.x, params)) == pytest.approx(float(f(x_ipopt, params)), abs=1e-9)
    assert np.max(np.abs(newton.x - x_ipopt)) < 1e-4


def test_newton_result_satisfies_every_constraint(base):
    newton, _, _, params = _solve_both(base, (1.84, 0.62, 0.0))
    problem = get_planner().problem
    assert problem.violation(newton.x, params, exact_angle=True) < 1e-9


def test_newton_refuses_when_the_active_set_must_change(base):
    # Far away the fastest joints must hit their limits: not the base solution's active set.
    newton, _, _, _ = _solve_both(base, (3.1, 0.0, 0.0))
    assert not newton.success


def test_compiled_function_equals_the_virtual_machine(tmp_path, monkeypatch):
    monkeypatch.setenv("TOSSOPT_CACHE", str(tmp_path))
    x = ca.SX.sym("x", 3)
    f = ca.Function("tossopt_test_fn", [x], [ca.sin(x) * ca.exp(x[0]) + ca.dot(x, x)])
    compiled = CompiledFunction(f, "test", background=False)
    if not compiled.compiled:
        pytest.skip("no C compiler on this machine")
    value = np.array([0.3, -1.2, 2.0])
    assert np.allclose(np.array(compiled(value)), np.array(f(value)), atol=1e-14, rtol=0)
    assert compiled.library.is_file()


def test_the_compiled_newton_loop_takes_the_python_loops_steps():
    """Where the Newton loop runs compiled (with the KKT functions, in one library), it gives the
    Python loop's iterates bit for bit: the same plans, iterations and failures on requests that
    converge, change their active set, diverge and need several starts."""
    newton = get_planner().problem.newton
    if not newton.wait_compiled(900) or newton._compiled_steps() is None:
        pytest.skip("no C compiler on this machine")
    rng = np.random.default_rng(12)
    requests = [((rng.uniform(0.9, 3.0) * math.cos(h), rng.uniform(0.9, 3.0) * math.sin(h), rng.uniform(-0.4, 0.4)),
                 [math.radians(-45), (math.radians(-89), math.radians(-30))][k % 2])
                for k, h in enumerate(rng.uniform(-math.pi, math.pi, 24))]

    def outcomes() -> list[tuple]:
        out = []
        for target, angle in requests:
            try:
                p = tossopt.plan(target, angle)
                out.append((p.solution.tobytes(), p.solver.iterations, p.solver.rejected))
            except tossopt.InfeasibleThrow as exc:
                out.append((None, 0, exc.reason))
        return out

    compiled = outcomes()
    try:
        newton.compiled_loop = False
        in_python = outcomes()
    finally:
        newton.compiled_loop = True
    assert compiled == in_python
    assert any(len(rejected) > 0 for _, _, rejected in compiled), "some request should need several starts"
