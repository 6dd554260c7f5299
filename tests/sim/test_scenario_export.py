"""A scenario written as a file (with its map beside it) loads back as the same scenario."""

import numpy as np
import pytest

from workbench.sim.scenario import load_scenario
from workbench.sim.scenario_export import scenario_files


@pytest.mark.parametrize("name, density", [("unknown-intrusion", None), ("dynamic-crossing", None),
                                           ("random-nav", 0.15)])
def test_written_scenario_loads_back(tmp_path, name, density):
    original = load_scenario(name, density=density, seed=4)
    for file, data in scenario_files(original, "again").items():
        (tmp_path / file).write_bytes(data)
    back = load_scenario(tmp_path / "again.toml", seed=9)  # another seed: the same movers and map
    assert np.array_equal(back.grid.occupied, original.grid.occupied)
    assert back.grid.resolution_m == original.grid.resolution_m
    assert np.allclose(back.grid.origin_xy, original.grid.origin_xy)
    assert (back.start_xy, back.goal_xy, back.start_heading_rad) == (original.start_xy, original.goal_xy,
                                                                     original.start_heading_rad)
    assert back.movers == original.movers and back.events == original.events
    assert back.time_limit_s == original.time_limit_s
