"""Tests of the Ray executor: a small grid on a local Ray cluster gives the local pool's records.

The cluster tests skip without Ray (``pip install 'tossopt[ray]'``); the checks of the choice of
executor and the error without Ray run everywhere.
"""

from __future__ import annotations

import os
import sys
from dataclasses import asdict
from typing import Any

import pytest

from tossopt.cli import main as cli_main
from tossopt.errors import ExecutorUnavailable, InvalidRequest
from tossopt.eval.cluster import connect, require_ray
from tossopt.eval.executors import check_executor, check_workers, max_workers, run_pool
from tossopt.eval.grids import REACH_APPROACH, grid_targets, reach_grid
from tossopt.eval.robustness import run_robustness
from tossopt.eval.run import run_grid

TIMES = {"plan_time", "sim_time", "wall_time"}
"""Fields that measure how long something took: the only ones a run on another executor may change."""


def outcome(records: list[Any]) -> list[str]:
    """Every field of every record but the measured times, exactly (``repr`` keeps every bit of a float, and NaN)."""
    return [repr({k: v for k, v in asdict(r).items() if k not in TIMES}) for r in records]


def test_an_unknown_executor_or_an_address_without_ray_is_refused():
    with pytest.raises(InvalidRequest, match="'local', 'ray'"):
        check_executor("dask")
    with pytest.raises(InvalidRequest, match="needs executor='ray'"):
        check_executor("local", "auto")
    with pytest.raises(InvalidRequest, match="non-empty"):
        check_executor("ray", " ")
    with pytest.raises(InvalidRequest, match="four per CPU"):
        check_workers(max_workers() + 1, "ray")  # a cluster started here is this machine
    assert check_workers(max_workers() + 1, "ray", "auto") == max_workers() + 1


def test_without_ray_the_ray_executor_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(ExecutorUnavailable, match=r"tossopt\[ray\]") as caught:
        require_ray()
    assert isinstance(caught.value, ImportError)
    with pytest.raises(ExecutorUnavailable, match="executor='local'"):
        run_pool(len, [(0,)], executor="ray")


def test_without_ray_the_command_line_says_so_in_its_own_words(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)
    assert cli_main(["eval", "--small", "--executor", "ray"]) == 2
    err = capsys.readouterr().err
    assert "tossopt[ray]" in err and "--executor local" in err
    assert cli_main(["eval", "--small", "--ray-address", "auto"]) == 2
    assert "--executor ray" in capsys.readouterr().err


@pytest.fixture(scope="module")
def cluster() -> Any:
    """A local Ray cluster of 2 CPUs for this module's tests, its workers importing this tossopt."""
    ray = pytest.importorskip("ray")
    if ray.is_initialized():
        ray.shutdown()
    yield connect(None, 2)
    ray.shutdown()


def test_a_local_clusters_workers_import_this_tossopt_at_normal_priority(cluster):
    # Ray's default worker niceness (15) lets any other load on the machine take the workers' CPU.
    import tossopt

    def where() -> tuple[str, int]:
        import os

        import tossopt

        return tossopt.__file__, os.nice(0)

    source, niceness = cluster.get(cluster.remote(where).remote())
    assert source == tossopt.__file__
    assert niceness == os.nice(0)


@pytest.mark.slow
def test_a_grid_on_a_local_ray_cluster_gives_the_local_pools_records(cluster):
    targets, approach = grid_targets("seed", small=True)
    targets = targets[:3]
    local = run_grid(targets, "tossopt", approach, workers=2, progress=False)
    on_ray = run_grid(targets, "tossopt", approach, workers=2, progress=False, executor="ray")
    assert [r.index for r in on_ray] == [0, 1, 2]
    assert sum(r.planned for r in local) >= 2  # a grid of refusals would prove little
    assert outcome(on_ray) == outcome(local)


@pytest.mark.slow
def test_a_robustness_run_on_a_local_ray_cluster_gives_the_local_pools_records(cluster):
    targets = reach_grid(small=True)[:2]
    scenarios = ("none", "random")
    local = run_robustness(targets, REACH_APPROACH, scenarios, workers=2, progress=False)
    on_ray = run_robustness(targets, REACH_APPROACH, scenarios, workers=2, progress=False, executor="ray")
    assert len(local) == 2 * 2 * 3  # targets × scenarios × controllers (closed loop included)
    assert any(r.landed for r in local)
    assert outcome(on_ray) == outcome(local)


@pytest.mark.slow
def test_the_reach_map_on_a_local_ray_cluster_prints_what_one_process_prints(cluster, capsys):
    command = ["reach", "--heights", "0", "--heading-step", "180", "--quick"]
    assert cli_main(command) == 0
    here = capsys.readouterr().out
    assert cli_main([*command, "--executor", "ray", "--workers", "2"]) == 0
    assert capsys.readouterr().out == here
    assert "reach problem's optimum" in here
