"""The robot's pose lattice: where the disc model passes a junction the rectangle cannot
turn in, the lattice finds the route the rectangle can drive, or says there is none."""

import dataclasses

import numpy as np

from workbench.config import Config
from workbench.core.maps.fields import static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.planning import planners as registry
from workbench.core.planning.fillets import drivable
from workbench.core.planning.lattice import lattice_route
from workbench.core.planning.pipeline import solve
from workbench.core.planning.planners.base import PlanProblem, PlanResult
from workbench.core.planning.reachability import reachable

CFG = Config()  # the 0.82 x 0.58 m robot, 0.35 m inflation
RES = 0.1
START, GOAL = (1.0, 1.35), (6.4, 6.6)


def _carved(size_m, *free_boxes) -> OccupancyGrid:
    """A map all occupied but the boxes (x0, x1, y0, y1) in metres."""
    h, w = int(round(size_m[1] / RES)), int(round(size_m[0] / RES))
    occupied = np.ones((h, w), dtype=bool)
    for x0, x1, y0, y1 in free_boxes:
        occupied[int(round(y0 / RES)):int(round(y1 / RES)), int(round(x0 / RES)):int(round(x1 / RES))] = False
    return OccupancyGrid(occupied, RES)


# Corridors 0.7 m wide: the rectangle drives along them, but where two meet at a right
# angle it can neither turn in place (that takes a free disc of its 0.5 m circumradius) nor
# swing round the corner (at 0.8 m it can, in steps of the lattice's headings). Rooms of
# 1.6 m let it turn.
ROOM_START = (0.2, 1.8, 0.6, 2.2)
ROOM_GOAL = (5.6, 7.2, 5.8, 7.4)
EAST = (1.8, 6.7, 1.0, 1.7)  # from the start room to a tight corner at (6.35, 1.35)
NORTH = (6.0, 6.7, 1.7, 5.8)  # from that corner up to the goal room
TIGHT = (ROOM_START, EAST, NORTH, ROOM_GOAL)
# the way round, 0.8 m wide: north from the start room, a room to turn in, east to the goal room
ROUND = (ROOM_START, (0.6, 1.4, 2.2, 5.8), (0.2, 1.8, 5.8, 7.4), (1.8, 5.6, 6.2, 7.0), ROOM_GOAL)
SIZE = (8.0, 8.0)


def test_no_lattice_route_through_a_corner_the_rectangle_cannot_turn():
    fields = static_fields(_carved(SIZE, *TIGHT), CFG)
    assert reachable(fields, START, GOAL)  # the disc model passes the corner
    assert lattice_route(fields, START, GOAL, CFG.robot) is None


def test_the_lattice_route_is_one_the_robot_can_drive_and_turns_only_where_there_is_room():
    fields = static_fields(_carved(SIZE, *TIGHT, *ROUND), CFG)
    route = lattice_route(fields, START, GOAL, CFG.robot)
    assert route is not None
    np.testing.assert_allclose(route[0], START)
    np.testing.assert_allclose(route[-1], GOAL)
    assert drivable(route, fields, CFG.robot) == ""
    # it goes round: the tight corner's quarter is never entered
    assert not np.any((route[:, 0] > 5.0) & (route[:, 1] < 3.0))


def _always(path_xy):
    """A planner that finds the same route on every search, whatever is blocked."""
    def plan(problem, config, rng):
        return PlanResult(True, np.asarray(path_xy, dtype=float), 0.0, stats={})
    return plan


def test_where_every_route_a_planner_finds_is_undrivable_ipc_drives_the_lattice_route(monkeypatch):
    fields = static_fields(_carved(SIZE, *TIGHT, *ROUND), CFG)
    problem = PlanProblem(fields, START, GOAL)
    through_the_corner = [START, (6.35, 1.35), GOAL]
    for name in ("ipc", "rrtstar"):
        entry = registry.PLANNERS[name]
        monkeypatch.setitem(registry.PLANNERS, name, dataclasses.replace(entry, plan=_always(through_the_corner)))
    ipc = solve(problem, "ipc", CFG, np.random.default_rng(0))
    assert ipc.success, ipc.reason
    assert ipc.stats["smoothing"] == "arc fillets (footprint lattice)"
    assert "lattice" in ipc.stats["stage_times_s"]
    assert drivable(ipc.path_xy, fields, CFG.robot) == ""
    # a planner registered without the lattice keeps its failure
    other = solve(problem, "rrtstar", CFG, np.random.default_rng(0))
    assert not other.success and "lattice" not in other.reason


def test_where_the_lattice_has_no_route_the_failure_says_so(monkeypatch):
    fields = static_fields(_carved(SIZE, *TIGHT), CFG)
    entry = registry.PLANNERS["ipc"]
    monkeypatch.setitem(registry.PLANNERS, "ipc", dataclasses.replace(entry, plan=_always([START, (6.35, 1.35), GOAL])))
    result = solve(PlanProblem(fields, START, GOAL), "ipc", CFG, np.random.default_rng(0))
    assert not result.success
    assert result.reason.endswith("the footprint lattice has no route either")


def _with_guide_route(path_xy, guide_route):
    """A planner that finds ``path_xy`` and reports how its guide chose the route."""
    def plan(problem, config, rng):
        return PlanResult(True, np.asarray(path_xy, dtype=float), 0.0, stats={"guide_route": guide_route})
    return plan


def test_a_far_longer_plan_kept_because_the_shorter_routes_failed_the_guides_tests_gives_way_to_the_lattice(monkeypatch):
    # An open room: the planner's route round two sides is valid but 1.4 times the
    # diagonal. Where the guide says it kept that route only because the shorter ones
    # failed its footprint tests, the lattice's route replaces it; where the cost chose
    # it, it stands.
    from workbench.core.geometry import path_length_m
    from workbench.core.planning.planners.guides import SHORTER_UNDRIVABLE

    fields = static_fields(_carved(SIZE, (0.0, 8.0, 0.0, 8.0)), CFG)
    problem = PlanProblem(fields, (1.0, 1.0), (7.0, 7.0))
    round_two_sides = [(1.0, 1.0), (1.0, 7.0), (7.0, 7.0)]
    entry = registry.PLANNERS["ipc"]
    monkeypatch.setitem(registry.PLANNERS, "ipc", dataclasses.replace(entry, plan=_with_guide_route(round_two_sides, SHORTER_UNDRIVABLE)))
    kept_undrivable = solve(problem, "ipc", CFG, np.random.default_rng(0))
    assert kept_undrivable.success, kept_undrivable.reason
    assert kept_undrivable.stats["smoothing"] == "arc fillets (footprint lattice)"
    assert kept_undrivable.stats["path_length_m"] < 0.8 * path_length_m(np.array(round_two_sides))
    monkeypatch.setitem(registry.PLANNERS, "ipc", dataclasses.replace(entry, plan=_with_guide_route(round_two_sides, "cost")))
    chosen = solve(problem, "ipc", CFG, np.random.default_rng(0))
    assert chosen.success and chosen.stats["smoothing"] == "b-spline"
    assert "lattice" not in chosen.stats["stage_times_s"]
