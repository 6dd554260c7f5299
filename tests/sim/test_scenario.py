"""Scenario files: built-ins load by name, bad input gets a one-line error naming the field."""

import numpy as np
import pytest

from workbench.errors import InputError
from workbench.sim.scenario import load_scenario, scenario_names

HALL = """
name = "t"
time_limit_s = 20.0
[map]
size_m = [6.0, 4.0]
resolution_m = 0.1
rectangles = [[2.5, 0.2, 3.0, 1.5]]
[start]
xy = [1.0, 2.0]
heading_rad = 0.0
[goal]
xy = [5.0, 2.0]
"""


def _write(tmp_path, text):
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


def test_builtin_scenarios_load_by_name():
    names = scenario_names()
    for n in ("known-static", "unknown-intrusion", "dynamic-crossing", "random-nav"):
        assert n in names
    hall = load_scenario("known-static")
    assert hall.grid.size_m == pytest.approx((14.0, 10.0))
    assert hall.start_xy == (1.2, 5.0) and hall.goal_xy == (12.8, 5.0)
    assert load_scenario("unknown-intrusion").events[0].kind == "add_rectangle"
    assert load_scenario("dynamic-crossing").events[0].kind == "spawn_mover"


def test_random_nav_is_seeded_with_three_movers_in_the_speed_range():
    a = load_scenario("random-nav", density=0.2, seed=3)
    b = load_scenario("random-nav", density=0.2, seed=3)
    c = load_scenario("random-nav", density=0.2, seed=4)
    assert a.grid.size_m == pytest.approx((60.0, 60.0))
    assert abs(a.grid.occupied.mean() - 0.2) < 0.01
    assert np.array_equal(a.grid.occupied, b.grid.occupied) and not np.array_equal(a.grid.occupied, c.grid.occupied)
    assert len(a.movers) == 3
    speeds = [np.hypot(*m.velocity_xy) for m in a.movers]
    assert all(0.2 <= s <= 0.8 for s in speeds)
    assert [m.position_xy for m in a.movers] == [m.position_xy for m in b.movers]
    assert a.start_xy == (2.0, 2.0) and a.goal_xy == (55.0, 54.0)


def test_a_file_by_path(tmp_path):
    sc = load_scenario(_write(tmp_path, HALL))
    assert sc.name == "t" and sc.time_limit_s == 20.0
    assert sc.grid.shape == (40, 60)
    assert sc.grid.is_occupied(np.array([2.7, 1.0])) and not sc.grid.is_occupied(np.array([2.7, 2.5]))


def test_unknown_name_lists_the_valid_ones():
    with pytest.raises(InputError, match="known-static.*random-nav|valid"):
        load_scenario("no-such-scenario")


@pytest.mark.parametrize("change, message", [
    (("xy = [1.0, 2.0]", "xy = [2.7, 1.0]"), "start .* inside an obstacle"),
    (("[goal]\nxy = [5.0, 2.0]", "[goal]\nxy = [9.0, 2.0]"), "goal .* off the map"),
    (("[goal]\nxy = [5.0, 2.0]", "[goal]"), "missing field 'goal.xy'"),
    (("[start]", "[starts]"), r"unknown key 'starts' \(did you mean 'start'\?\)"),
    # a typo is refused, not run with the default
    (("time_limit_s", "time_limt_s"), r"unknown key 'time_limt_s' \(did you mean 'time_limit_s'\?\)"),
    (("heading_rad", "headng_rad"), r"unknown key 'start.headng_rad' \(did you mean 'heading_rad'\?\)"),
    (("[goal]\nxy = [5.0, 2.0]", "[goal]\nx = 5"), r"unknown key 'goal.x'"),
    # wrong types get their one line, never a traceback
    (("resolution_m = 0.1", 'resolution_m = "fine"'), r"map.resolution_m must be a number"),
    (("rectangles = [[2.5, 0.2, 3.0, 1.5]]", "rectangles = [[0, 0, inf, inf]]"), r"map.rectangles\[0\] must be finite"),
    (("rectangles = [[2.5, 0.2, 3.0, 1.5]]", "rectangles = 5"), r"map.rectangles must be a list"),
    (("rectangles = [[2.5, 0.2, 3.0, 1.5]]", 'rectangles = [["a", 0, 1, 1]]'), r"map.rectangles\[0\] must be \[x0"),
    (("xy = [1.0, 2.0]", "xy = [true, 2.0]"), r"start.xy must be \[x, y\]"),
    (("xy = [1.0, 2.0]", "xy = [1e300, 2.0]"), r"start .* off the map"),
    (('name = "t"', "name = 5"), r"name must be a string"),
    (('name = "t"', 'random_movers = 5\nname = "t"'), r"random_movers must be a table"),
    (('name = "t"', 'movers = 5\nname = "t"'), r"movers must be a list"),
    (('name = "t"', 'events = [5]\nname = "t"'), r"events\[0\] must be a table"),
    # bounded work: the hall's cells, the sim time
    (("size_m = [6.0, 4.0]", "size_m = [1e300, 4.0]"), r"over the limit .*WORKBENCH_MAX_CELLS"),
    (("resolution_m = 0.1", "resolution_m = 0.001"), r"over the limit .*WORKBENCH_MAX_CELLS|too few"),
    (("time_limit_s = 20.0", "time_limit_s = 1e300"), r"time_limit_s must be a number in \[0.1, 3600\]"),
])
def test_bad_input_names_the_problem(tmp_path, change, message):
    with pytest.raises(InputError, match=message):
        load_scenario(_write(tmp_path, HALL.replace(*change)))


def test_mover_inside_a_wall_is_rejected(tmp_path):
    text = HALL + "[[movers]]\nxy = [2.7, 1.0]\nvelocity_xy = [0.0, 0.5]\n"
    with pytest.raises(InputError, match=r"movers\[0\].*inside a wall"):
        load_scenario(_write(tmp_path, text))


def test_event_without_a_time_or_distance_is_rejected(tmp_path):
    text = HALL + '[[events]]\nkind = "add_rectangle"\nrect = [3.5, 1.5, 4.0, 2.5]\n'
    with pytest.raises(InputError, match=r"events\[0\].t_s"):
        load_scenario(_write(tmp_path, text))


@pytest.mark.parametrize("mover, message", [
    ("xy = [4.0, 3.0]\nwaypoints = 7\nspeed_mps = 0.5", r"movers\[0\].waypoints must be a list"),
    ("xy = [4.0, 3.0]\nvelocity_xy = [1e300, 0.0]", r"movers\[0\].velocity_xy must be at most"),
    ("xy = [4.0, 3.0]\nvelocity = [0.0, 0.5]", r"unknown key 'movers\[0\].velocity' \(did you mean 'velocity_xy'\?\)"),
    # a mover on the start: the run would collide at its first step
    ("xy = [1.3, 2.0]\nvelocity_xy = [0.0, 0.5]", r"movers\[0\] .* overlaps the robot at the start"),
])
def test_bad_movers_are_refused(tmp_path, mover, message):
    with pytest.raises(InputError, match=message):
        load_scenario(_write(tmp_path, HALL + "[[movers]]\n" + mover + "\n"))


def test_a_mover_clear_of_the_start_is_accepted(tmp_path):
    sc = load_scenario(_write(tmp_path, HALL + "[[movers]]\nxy = [4.0, 3.0]\nvelocity_xy = [0.0, 0.5]\n"))
    assert sc.movers[0].position_xy == (4.0, 3.0)


def test_the_cell_limit_is_configurable(tmp_path, monkeypatch):
    path = _write(tmp_path, HALL)
    monkeypatch.setenv("WORKBENCH_MAX_CELLS", "1000")  # the hall has 60 x 40 = 2400
    with pytest.raises(InputError, match=r"2,400 cells, over the limit of 1,000 \(raise it with WORKBENCH_MAX_CELLS"):
        load_scenario(path)
    monkeypatch.setenv("WORKBENCH_MAX_CELLS", "3000")
    assert load_scenario(path).grid.shape == (40, 60)


def test_deeply_nested_toml_is_one_line(tmp_path):
    p = tmp_path / "deep.toml"
    p.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(InputError, match="nested too deeply"):
        load_scenario(p)
