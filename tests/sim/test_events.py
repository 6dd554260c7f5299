"""The run's one event stream: what the episode records is what `run --json` prints."""

import json

import numpy as np

import workbench.cli as cli
from workbench.config import Config, with_value
from workbench.core.events import Event, event_level
from workbench.sim.commands import AddMover, PaintCells
from workbench.sim.episode import Episode


def test_run_json_prints_the_episode_s_event_stream(capsys, tmp_path):
    # A search capped at 5 iterations fails every plan: each attempt and its reason is an event.
    (tmp_path / "capped.toml").write_text("[global_planner]\nmax_iterations = 5\n")
    cfg = with_value(Config(), "global_planner.max_iterations", 5)
    result = Episode("known-static", "rrtstar-pid", cfg, seed=0, display=False).run_to_end()
    assert all(isinstance(e, Event) for e in result.events)
    failed = [e for e in result.events if e.kind == "replan_end" and "failed" in e.text]
    assert len(failed) >= 2 and all("no path found (iteration cap reached" in e.text for e in failed)
    assert all(event_level(e) == "warning" for e in failed)
    assert event_level(result.events[-1]) == "error"  # the run ends without reaching the goal

    code = cli.main(["run", "--scenario", "known-static", "--method", "rrtstar-pid", "--config",
                     str(tmp_path / "capped.toml"), "--json"])
    printed = json.loads(capsys.readouterr().out)["events"]
    assert code == 1
    assert all(set(e) == {"t_s", "kind", "text"} for e in printed)
    assert printed == [e.as_dict() for e in result.events]  # the same stream


def test_monitor_holds_and_releases_are_events():
    result = Episode("dynamic-crossing", "hybrid-astar-mpc", Config(), seed=0, display=False).run_to_end()
    holds = [e for e in result.events if e.kind == "hold"]
    releases = [e for e in result.events if e.kind == "release"]
    assert holds and len(releases) >= len(holds) - 1
    stopped = result.log["stopped"] > 0
    t = result.log["t"]
    # Each hold starts at a control period in which the monitor held the robot.
    for h in holds:
        assert stopped[int(np.argmin(np.abs(t - h.t_s)))], h
    for h, r in zip(holds, releases):
        assert h.t_s < r.t_s


def test_edits_in_the_page_are_world_events():
    ep = Episode("known-static", "ipc", Config(), seed=0, display=False)
    ep.submit(PaintCells((5, 5, 6), (40, 41, 40)))
    ep.submit(AddMover((5.0, 2.0), (0.3, 0.0), 0.3))
    ep.tick()
    world = [e.text for e in ep.frame().events if e.kind == "world"]
    assert world == ["3 cells painted", "mover added at (5.00, 2.00)"]
