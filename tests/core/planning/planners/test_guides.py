"""The guides' grid searches: the band search agrees with the whole-grid search it replaces;
the length bound takes the shortest route where the footprint can drive it (turning in place
or along its smoothed curve) and tries the next shortest where it cannot."""

import numpy as np
import pytest
from scipy import ndimage

from workbench.config import Config, with_value
from workbench.core.geometry import path_length_m
from workbench.core.maps.fields import risk_field, static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.maps.mapgen import random_density_map
from workbench.core.planning.fillets import made_drivable, undrivable_poses
from workbench.core.planning.planners import cost, guides
from workbench.core.planning.planners.base import PlanProblem
from workbench.core.planning.planners.cell_graph import STEPS
from workbench.core.planning.reachability import reachable
from workbench.core.planning.smoothing_stage import smoothed
from workbench.core.planning.stages import StageClock
from workbench.core.validity import validity_checker

CFG = Config()
START, GOAL = (1.5, 1.5), (18.5, 13.5)


def _fields_and_density(seed: int, density: float):
    grid = random_density_map(density, seed, size_m=(20.0, 15.0), start_xy=START, goal_xy=GOAL)
    fields = static_fields(grid, CFG)
    return fields, cost.cost_density(fields, risk_field(fields, [], CFG.risk), CFG.global_planner)


def _graph_cost(fields, density, path_xy) -> float:
    """The path's cost on the full-resolution guide graph: each step between neighbouring
    cells weighs its length times the mean density of its two cells."""
    cells = fields.grid.world_to_cell(path_xy)
    values = density[cells[:, 1], cells[:, 0]]
    steps = np.hypot(*np.diff(cells, axis=0).T) * fields.grid.resolution_m
    return float((0.5 * (values[:-1] + values[1:]) * steps).sum())


def _band(fields, around_xy, half_width_m):
    band = np.zeros(fields.grid.shape, dtype=bool)
    cells = fields.grid.world_to_cell(around_xy)
    band[cells[:, 1], cells[:, 0]] = True
    return ndimage.maximum_filter(band, size=2 * int(np.ceil(half_width_m / fields.grid.resolution_m)) + 1)


@pytest.mark.parametrize("seed", range(6))
def test_the_band_search_finds_a_path_as_cheap_as_the_whole_grid_search_on_the_masked_density(seed):
    fields, density = _fields_and_density(seed, 0.3)
    if not reachable(fields, START, GOAL):
        pytest.skip("map without a route")
    res = fields.grid.resolution_m
    whole = guides.fine_guide(fields, density, START, GOAL)
    old_whole = guides.coarse_guide(fields, density, START, GOAL, res)
    assert whole is not None and old_whole is not None
    assert _graph_cost(fields, density, whole) == pytest.approx(_graph_cost(fields, density, old_whole), rel=1e-12)
    band = _band(fields, whole, 0.5)
    in_band = guides.fine_guide(fields, density, START, GOAL, band)
    masked = guides.coarse_guide(fields, np.where(band, density, np.inf), START, GOAL, res)
    assert in_band is not None and masked is not None
    assert _graph_cost(fields, density, in_band) == pytest.approx(_graph_cost(fields, density, masked), rel=1e-12)
    # Every step joins 8-neighbours inside the band, and the ends are start and goal.
    cells = fields.grid.world_to_cell(in_band[1:-1])
    assert band[cells[:, 1], cells[:, 0]].all() and np.isfinite(density[cells[:, 1], cells[:, 0]]).all()
    assert np.abs(np.diff(cells, axis=0)).max() == 1
    assert tuple(in_band[0]) == START and tuple(in_band[-1]) == GOAL


def test_the_band_search_finds_nothing_when_the_band_misses_start_goal_or_every_route():
    fields, density = _fields_and_density(0, 0.1)
    empty = np.zeros(fields.grid.shape, dtype=bool)
    assert guides.fine_guide(fields, density, START, GOAL, empty) is None
    ends_only = empty.copy()
    for xy in (START, GOAL):
        col, row = fields.grid.world_to_cell(np.asarray(xy))
        ends_only[row, col] = True
    assert guides.fine_guide(fields, density, START, GOAL, ends_only) is None


def _gap_map():
    # On this map the shortest route threads a gap the robot's centre fits through but its
    # footprint cannot turn in on the spot; the smoothing stage's curve passes it, and the
    # next shortest route is still far shorter than the cheapest one.
    start, goal = (2.0, 2.0), (18.0, 18.0)
    grid = random_density_map(0.25, 523, size_m=(20.0, 20.0), start_xy=start, goal_xy=goal)
    fields = static_fields(grid, CFG)
    density, edge_cost, _ = cost.cost_of(PlanProblem(fields, start, goal), CFG)
    guide, _ = guides.first_guide(fields, density, start, goal, CFG.global_planner)
    return fields, density, edge_cost, guide, start, goal


def test_a_shorter_route_the_footprint_cannot_drive_is_blocked_there_and_the_next_shortest_taken(monkeypatch):
    fields, density, edge_cost, guide, start, goal = _gap_map()
    gp = CFG.global_planner
    # As if no curve of the smoothing stage passed where turning in place fails either.
    monkeypatch.setattr(guides, "smoothed", lambda path, problem, config, clock: (None, "no curve", "none", None))
    no_retry = with_value(CFG, "global_planner.length_bound_routes", 1)
    once = guides.length_bounded_guide(fields, density, start, goal, guide, edge_cost, no_retry.global_planner, None, no_retry)
    assert once[1] == guides.SHORTER_UNDRIVABLE
    route, which, taut = guides.length_bounded_guide(fields, density, start, goal, guide, edge_cost, gp, None, CFG)
    assert which == "length"
    assert validity_checker(fields).polyline_free(route) and validity_checker(fields).polyline_free(taut)
    assert len(undrivable_poses(made_drivable(taut, fields, CFG), fields, CFG.robot)) == 0
    taut_guide = guides.taut(guide, edge_cost, gp, None)
    assert gp.detour_budget * path_length_m(taut) < path_length_m(taut_guide)


def test_the_length_bound_answers_a_second_plan_on_the_same_density_from_its_graphs(monkeypatch):
    fields, density, edge_cost, guide, start, goal = _gap_map()
    gp = CFG.global_planner
    graphs: dict = {}
    first = guides.length_bounded_guide(fields, density, start, goal, guide, edge_cost, gp, None, CFG, graphs)
    searches = []
    real = guides._shortest_route
    monkeypatch.setattr(guides, "_shortest_route", lambda *a: searches.append(1) or real(*a))
    again = guides.length_bounded_guide(fields, density, start, goal, guide, edge_cost, gp, None, CFG, graphs)
    assert searches == [] and again[1] == first[1]
    np.testing.assert_array_equal(again.path, first.path)
    np.testing.assert_array_equal(again.taut, first.taut)
    # another config (a slider moved) or another start is a new question
    wider = with_value(CFG, "global_planner.detour_budget", 1.5)
    guides.length_bounded_guide(fields, density, start, goal, guide, edge_cost, wider.global_planner, None, wider, graphs)
    guides.length_bounded_guide(fields, density, (2.5, 2.0), goal, guide, edge_cost, gp, None, CFG, graphs)
    assert len(searches) >= 1


def test_a_shorter_route_with_a_valid_smoothed_curve_is_taken_although_its_corners_cannot_be_turned_in_place():
    fields, density, edge_cost, guide, start, goal = _gap_map()
    no_retry = with_value(CFG, "global_planner.length_bound_routes", 1)
    gp = no_retry.global_planner
    route, which, taut = guides.length_bounded_guide(fields, density, start, goal, guide, edge_cost, gp, None, no_retry)
    assert which == "length"
    np.testing.assert_array_equal(taut, guides.taut(route, edge_cost, gp, None))  # the first route: on the map's own cost
    assert len(undrivable_poses(made_drivable(taut, fields, CFG), fields, CFG.robot)) > 0
    assert smoothed(taut, PlanProblem(fields, start, goal), CFG, StageClock())[1] == ""
    taut_guide = guides.taut(guide, edge_cost, gp, None)
    assert gp.detour_budget * path_length_m(taut) < path_length_m(taut_guide)


def _brute_crossings(passable, f):
    """Block pairs joined by a step of the fine search, by looking at every fine step."""
    h, w = passable.shape
    ny, nx = -(-h // f), -(-w // f)
    joined = set()
    for r in range(h):
        for c in range(w):
            for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
                r2, c2 = r + dr, c + dc
                if not (0 <= r2 < h and 0 <= c2 < w and passable[r, c] and passable[r2, c2]):
                    continue
                if dr and dc and not (passable[r, c2] and passable[r2, c]):
                    continue  # the fine search's diagonal needs both side cells
                a, b = (r // f, c // f), (r2 // f, c2 // f)
                if a != b:
                    joined |= {(a, b), (b, a)}
    return ny, nx, joined


@pytest.mark.parametrize(("seed", "f"), [(0, 3), (1, 2), (2, 4), (3, 1)])
def test_blocks_are_joined_exactly_where_a_fine_step_crosses_between_them(seed, f):
    rng = np.random.default_rng(seed)
    passable = rng.random((13, 17)) < 0.6  # sides that are not whole blocks too
    ny, nx, joined = _brute_crossings(passable, f)
    steps = guides._block_crossings(passable, f, ny, nx)
    found = {((i, j), (i + dy, j + dx)) for k, (dy, dx) in enumerate(STEPS)
             for i, j in zip(*np.nonzero(steps[k]))}
    assert found == joined


def test_the_pooled_guide_does_not_pass_between_blocks_whose_cells_never_meet():
    # Two free strips, one above the other, with a wall between them, inside the same
    # blocks: each block has free cells, but no fine step crosses from the lower strip to
    # the upper one there. The only way up is at the right end.
    occ = np.zeros((30, 60), dtype=bool)
    occ[14, :57] = True  # one cell thick: both strips share the blocks of rows 12-14
    grid = OccupancyGrid(occ, 0.1)
    passable = ~occ
    value = np.where(passable, 1.0, np.inf)
    fields = type("F", (), {"grid": grid})()
    path = guides.coarse_guide(fields, value, (0.5, 0.5), (0.5, 2.5), 0.3, pooled=True)
    assert path is not None and path[:, 0].max() > 5.5  # round the wall's end, not through it


def test_where_the_coarse_pooled_routes_band_misses_the_guides_finer_blocks_place_it(monkeypatch):
    # On the shipped random-25 map the pooled route on 0.6 m blocks threads blocks that no
    # chain of fine cells joins, so its band holds no route; the pooled route on the
    # guide's 0.3 m blocks places the band instead, before any wider band or whole-grid search.
    from pathlib import Path

    import workbench
    from workbench.core.maps.mapio import load_map

    grid = load_map(Path(workbench.__file__).resolve().parent.parent / "maps" / "random-25.yaml")
    fields = static_fields(grid, CFG)
    length_only = np.where(fields.inflated, np.inf, 1.0)
    start, goal = (2.0, 2.0), (55.0, 54.0)
    gp = CFG.global_planner
    bands, whole = [], []
    real_corridor, real_fine = guides.corridor_guide, guides.fine_guide
    monkeypatch.setattr(guides, "corridor_guide", lambda *a: bands.append((a[4].copy(), a[5])) or real_corridor(*a))

    def fine(*args):
        if len(args) == 4:  # no band: the whole grid
            whole.append(1)
        return real_fine(*args)

    monkeypatch.setattr(guides, "fine_guide", fine)
    route = guides._shortest_route(fields, length_only, start, goal, gp, {})
    assert route is not None and whole == []
    assert [width for _, width in bands] == [gp.corridor_half_width_m] * 2
    assert len(bands[0][0]) != len(bands[1][0])  # two pooled routes, on two block sizes
    finer = guides._shortest_route(fields, length_only, start, goal, with_value(CFG, "global_planner.length_bound_cell_m",
                                                                                gp.guide_cell_m).global_planner, {})
    np.testing.assert_array_equal(route, finer)
