"""Several methods in lockstep: same world, same sim time, every edit in every episode in the same tick."""

import numpy as np
import pytest
from compare_paths import points_ahead_on_every_path

from workbench.config import Config
from workbench.errors import InputError
from workbench.sim.commands import PaintCells, Reset, SetMethods, SetParam, SetStart, Undo
from workbench.sim.compare import MAX_COMPARED, LockstepEpisodes, LockstepFrame, check_methods
from workbench.sim.episode import Episode
from workbench.sim.scenario import load_scenario
from workbench.ui.editing import brush_cells

TWO = ("ipc", "rrtstar-pid")


@pytest.fixture(scope="module")
def hall():
    return load_scenario("known-static")


def test_methods_are_checked():
    assert check_methods([" ipc", "dwa-fixed"]) == ("ipc", "dwa-fixed")
    with pytest.raises(InputError, match="twice"):
        check_methods(["ipc", "ipc"])
    with pytest.raises(InputError, match="unknown method"):
        check_methods(["ipc", "nope"])
    five = ["ipc", "rrtstar-pid", "hybrid-astar-mpc", "dwa-fixed", "ipc-no-risk"]
    assert len(check_methods(five)) == 5
    with pytest.raises(InputError, match=f"at most {MAX_COMPARED}"):
        check_methods(five, MAX_COMPARED)


def test_all_methods_stand_at_the_same_sim_time_on_one_world(hall):
    run = LockstepEpisodes(hall, TWO + ("dwa-fixed",), Config(), seed=1, display=False)
    assert run.methods == TWO + ("dwa-fixed",)
    for _ in range(12):
        run.tick()
        times = {ep.plant.time_s for ep in run.episodes}
        assert len(times) == 1
    frame = run.frame()
    assert isinstance(frame, LockstepFrame) and frame.methods == run.methods
    assert [f.t_s for f in frame.lanes] == [frame.t_s] * 3
    grids = [ep.grid.occupied for ep in run.episodes]
    assert all(np.array_equal(grids[0], g) for g in grids[1:])
    movers = [np.array([m.position_xy for m in ep.plant.world.mover_states()]).reshape(-1, 2) for ep in run.episodes]
    assert all(np.array_equal(movers[0], m) for m in movers[1:])
    assert set(frame.telemetry["lanes"]) == set(run.methods)


def test_control_frames_come_once_per_control_step_with_every_lane(hall):
    run = LockstepEpisodes(hall, TWO, Config(), seed=0)
    seen = []
    run.frame_listener = seen.append
    for _ in range(5):
        run.tick()
    times = [f.t_s for f in seen]
    assert np.allclose(np.diff(times), 0.02)  # 50 Hz control, across tick boundaries
    assert all(isinstance(f, LockstepFrame) and {g.t_s for g in f.lanes} == {f.t_s} for f in seen)


def test_one_method_publishes_its_episodes_own_frames(hall):
    run = LockstepEpisodes(hall, ("ipc",), Config(), seed=0)
    seen = []
    run.frame_listener = seen.append
    run.tick()
    assert seen and all(type(f).__name__ == "Frame" for f in seen)
    assert run.frame() is run.episodes[0].frame()


def test_a_paint_reaches_every_episode_in_the_same_tick_and_both_replan(hall):
    run = LockstepEpisodes(hall, TWO, Config(), seed=2, display=False)
    for _ in range(20):
        run.tick()
    cells = [brush_cells(run.grid, xy, 0.5) for xy in points_ahead_on_every_path(run.frame())]
    rows, cols = (tuple(np.concatenate(axis)) for axis in zip(*cells))
    before = [len(ep.events) for ep in run.episodes]
    t_paint = run.frame().t_s
    run.submit(PaintCells(rows, cols, True))
    run.tick()
    for ep in run.episodes:
        assert ep.grid.occupied[rows, cols].all()
        assert ep.fields.grid.occupied[rows, cols].all()
    replans = [[e for e in ep.events[n:] if e[1] == "replan_start"] for ep, n in zip(run.episodes, before)]
    assert all(replans), replans
    assert replans[0][0][0] == replans[1][0][0] == pytest.approx(t_paint)
    run.submit(Undo())
    run.tick()
    assert not any(ep.grid.occupied[rows, cols].any() for ep in run.episodes)


def test_a_parameter_goes_to_all_and_only_the_methods_that_read_it_change(hall):
    run = LockstepEpisodes(hall, ("ipc", "ipc-no-adapt"), Config(), seed=0, display=False)
    run.submit(SetParam("fuzzy.scheduling", True))
    run.tick()
    assert all(ep.config.fuzzy.scheduling for ep in run.episodes)
    # ipc-no-adapt holds eq. 6 off whatever the switch says.
    assert run.episodes[1].navigator.config.fuzzy.scheduling is False
    assert run.episodes[0].navigator.config.fuzzy.scheduling is True


def test_a_refused_edit_is_reported_once_and_changes_nothing(hall):
    run = LockstepEpisodes(hall, TWO, Config(), seed=0, display=False)
    wall = hall.grid.cell_to_world(np.argwhere(hall.grid.occupied)[0][::-1])
    run.submit(SetStart(tuple(wall)))
    with pytest.raises(InputError) as info:
        run.tick()
    assert str(info.value).count("inside an obstacle") == 1
    assert all(ep.scenario.start_xy == hall.start_xy for ep in run.episodes)


def test_set_methods_restarts_every_method_on_the_edited_world(hall):
    run = LockstepEpisodes(hall, ("ipc",), Config(), seed=0, display=False)
    rows, cols = brush_cells(run.grid, (7.0, 8.5), 0.3)
    run.submit(PaintCells(rows, cols, True))
    run.submit(SetParam("risk.lambda1", 2.0))
    for _ in range(3):
        run.tick()
    run.submit(SetMethods(("dwa-fixed", "ipc")))
    run.apply_commands()
    assert run.methods == ("dwa-fixed", "ipc") and run.frame().t_s == 0.0
    for ep in run.episodes:
        assert ep.grid.occupied[rows, cols].all() and ep.config.risk.lambda1 == 2.0
    for bad in (("ipc", "bogus"), ("ipc", "rrtstar-pid", "hybrid-astar-mpc", "dwa-fixed", "ipc-no-risk")):
        run.submit(SetMethods(bad))
        with pytest.raises(InputError):
            run.apply_commands()
    assert run.methods == ("dwa-fixed", "ipc")
    run.submit(Reset())
    run.apply_commands()
    assert run.frame().t_s == 0.0


def test_lockstep_results_are_the_separate_runs(tmp_path):
    sc = load_scenario("dynamic-crossing")
    together = LockstepEpisodes(sc, ("ipc", "dwa-fixed"), Config(), seed=3, display=False).run_to_end()
    for result in together:
        alone = Episode(load_scenario("dynamic-crossing"), result.method, Config(), seed=3, display=False).run_to_end()
        assert result.success == alone.success and result.reason == alone.reason
        assert result.metrics == alone.metrics
        assert np.array_equal(result.log["x"], alone.log["x"]) and np.array_equal(result.log["cmd_w"], alone.log["cmd_w"])
        assert [e[:2] for e in result.events] == [e[:2] for e in alone.events]
