"""The tree planners' progress hook: the growing tree while they search, through solve too."""

import threading
import time

import numpy as np
import pytest
from small_maps import make_config, random_problem

from workbench.core.planning.pipeline import solve, tree_progress
from workbench.core.planning.planners import guided_rrtstar, rrtstar

PLANNERS = [(guided_rrtstar, guided_rrtstar.plan_guided_rrtstar), (rrtstar, rrtstar.plan_rrtstar)]


@pytest.mark.parametrize("module, plan", PLANNERS, ids=["ipc", "rrtstar"])
def test_the_hook_sees_the_tree_grow_and_changes_nothing(module, plan, monkeypatch):
    # Period 0: a report at every clock check (every 32 iterations), independent of the
    # machine's speed, so the count of reports is deterministic.
    monkeypatch.setattr(module, "PROGRESS_PERIOD_S", 0.0)
    problem, cfg = random_problem(2, 0.25), make_config()
    seen = []
    with_hook = plan(problem, cfg, np.random.default_rng(3), progress=seen.append)
    without = plan(problem, cfg, np.random.default_rng(3))
    assert with_hook.success, with_hook.reason
    assert np.array_equal(with_hook.path_xy, without.path_xy)  # the search is the same
    assert len(seen) >= 3
    sizes = [len(e) for e in seen]
    assert sizes == sorted(sizes) and sizes[-1] > sizes[0]  # nodes are only ever added
    assert all(e.ndim == 3 and e.shape[1:] == (2, 2) for e in seen)
    assert sizes[-1] <= len(with_hook.tree_edges)
    # Each report is the tree at that moment: its newest edge ends at a node of the final tree.
    final_nodes = {tuple(p) for p in with_hook.tree_edges[:, 1]}
    assert all(tuple(e[-1, 1]) in final_nodes for e in seen if len(e))


@pytest.mark.parametrize("module, plan", PLANNERS, ids=["ipc", "rrtstar"])
def test_reports_are_spaced_by_the_period(module, plan):
    problem = random_problem(2, 0.25)
    cfg = make_config(**{"global_planner.converge_iterations": 100_000, "global_planner.max_nodes": 4000})
    stamps = []
    plan(problem, cfg, np.random.default_rng(0), progress=lambda e: stamps.append(time.perf_counter()))
    assert len(stamps) >= 2  # a search of several hundred milliseconds
    assert np.min(np.diff(stamps)) >= module.PROGRESS_PERIOD_S


def test_solve_passes_the_callback_of_its_thread_and_only_there(monkeypatch):
    monkeypatch.setattr(guided_rrtstar, "PROGRESS_PERIOD_S", 0.0)
    problem, cfg = random_problem(2, 0.25), make_config()
    here, elsewhere = [], []
    with tree_progress(here.append):
        other = threading.Thread(target=lambda: solve(problem, "ipc", cfg, np.random.default_rng(0)))
        other.start()
        other.join()
        assert not here  # another thread's plan does not report to this thread's callback
        solve(problem, "ipc", cfg, np.random.default_rng(0))
    assert here
    n = len(here)
    solve(problem, "ipc", cfg, np.random.default_rng(0))  # outside the block: no reports
    solve(problem, "ipc", cfg, np.random.default_rng(0), progress=elsewhere.append)  # explicit
    assert len(here) == n and elsewhere
    # A planner without a tree ignores the callback.
    with tree_progress(here.append):
        assert solve(problem, "astar", cfg, np.random.default_rng(0)).success
    assert len(here) == n
