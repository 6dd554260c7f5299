"""Map files carry their start and goal; a map without them gets the farthest free pair."""

import re
from pathlib import Path

import numpy as np
import pytest

from workbench.config import Config
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.maps.mapgen import BUILTIN_MAPS
from workbench.core.maps.mapio import read_ros_endpoints, save_ros_map
from workbench.errors import InputError
from workbench.sim.episode import Episode
from workbench.sim.scenario import load_scenario

MAPS = Path(__file__).resolve().parents[2] / "maps"


def _room(tmp_path, endpoints=None, name="room.yaml"):
    occ = np.zeros((60, 120), bool)
    occ[:3, :] = occ[-3:, :] = True
    occ[:, :3] = occ[:, -3:] = True
    occ[20:40, 55:65] = True
    save_ros_map(OccupancyGrid(occ, 0.1), tmp_path / name, endpoints=endpoints)
    return tmp_path / name


def test_shipped_maps_carry_the_start_and_goal_of_the_maps_readme():
    table = {m.group(1): (m.group(2), m.group(3)) for m in
             re.finditer(r"^\| `([\w-]+)` \|[^|]*\|[^|]*\| \(([^)]*)\) \| \(([^)]*)\) \|", (MAPS / "README.md").read_text(), re.M)}
    assert set(table) == set(BUILTIN_MAPS)
    for name, (start, goal) in table.items():
        ends = read_ros_endpoints(MAPS / f"{name}.yaml")
        assert ends["start"] == tuple(float(v) for v in start.split(","))
        assert ends["goal"] == tuple(float(v) for v in goal.split(","))
        sc = load_scenario(MAPS / f"{name}.yaml")
        assert (sc.start_xy, sc.goal_xy, sc.start_from, sc.goal_from) == (ends["start"], ends["goal"], "map file", "map file")


def test_a_map_without_endpoints_gets_the_farthest_free_pair(tmp_path):
    sc = load_scenario(_room(tmp_path))
    assert sc.start_from == sc.goal_from == "farthest free pair"
    assert abs(sc.start_xy[0] - sc.goal_xy[0]) > 8.0  # the room's two far ends
    frame = Episode(sc, "ipc", Config(), display=False).frame()
    assert frame.status == "running" and frame.t_s == 0.0


def test_one_given_endpoint_is_kept_and_the_other_found(tmp_path):
    sc = load_scenario(_room(tmp_path, {"goal": (10.0, 3.0)}))
    assert sc.goal_xy == (10.0, 3.0) and sc.goal_from == "map file"
    assert sc.start_from == "farthest free pair"


@pytest.mark.parametrize("value, message", [("[1.0]", "field 'start' must be"), ("[a, 2]", "field 'start' must be"),
                                            ("[0.1, 0.1]", "start .* inside an obstacle")])
def test_a_bad_endpoint_key_is_refused_naming_it(tmp_path, value, message):
    path = _room(tmp_path)
    path.write_text(path.read_text() + f"start: {value}\n")
    with pytest.raises(InputError, match=message):
        load_scenario(path)


def test_command_line_endpoints_are_checked(tmp_path):
    sc = load_scenario(_room(tmp_path))
    moved = sc.with_endpoints((2.0, 3.0), (9.0, 3.0))
    assert (moved.start_xy, moved.goal_xy, moved.start_from) == ((2.0, 3.0), (9.0, 3.0), "command line")
    with pytest.raises(InputError, match=r"--start \(50, 3\) is off the map \[0, 12\] x \[0, 6\] m"):
        sc.with_endpoints((50.0, 3.0), None)
    with pytest.raises(InputError, match=r"--goal \(6, 3\) is inside an obstacle"):
        sc.with_endpoints(None, (6.0, 3.0))


@pytest.mark.parametrize("name", ["warehouse", "office"])
def test_shipped_maps_start_free_and_reach_the_goal(name):
    result = Episode(load_scenario(MAPS / f"{name}.yaml"), "ipc", Config(), display=False).run_to_end()
    assert result.success, result.reason
