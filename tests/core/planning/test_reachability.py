import numpy as np
import pytest

from workbench.config import Config
from workbench.core.maps.fields import static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.planning.reachability import check_endpoints, check_reachable, free_regions, reachable
from workbench.errors import InputError, PlanningError


def _fields(occ, res=0.1):
    return static_fields(OccupancyGrid(occ, res), Config())


def _wall_with_gap(gap_cells):
    """10 m x 6 m, a wall across x = 5 m with one gap of ``gap_cells`` cells at y ~ 3 m."""
    occ = np.zeros((60, 100), bool)
    occ[:, 48:52] = True
    lo = 30 - gap_cells // 2
    occ[lo : lo + gap_cells, 48:52] = False
    return occ


def test_open_map_is_reachable():
    f = _fields(np.zeros((50, 50), bool))
    assert reachable(f, (0.5, 0.5), (4.5, 4.5))


def test_solid_wall_cuts_the_map():
    f = _fields(_wall_with_gap(0))
    assert not reachable(f, (1, 3), (9, 3))
    assert reachable(f, (1, 1), (1, 5))
    with pytest.raises(PlanningError, match="not reachable"):
        check_reachable(f, (1, 3), (9, 3))


def test_gap_must_fit_the_inflated_robot():
    # 0.35 m inflation each side: a 0.6 m gap closes, a 1.0 m gap stays open.
    assert not reachable(_fields(_wall_with_gap(6)), (1, 3), (9, 3))
    assert reachable(_fields(_wall_with_gap(10)), (1, 3), (9, 3))


def test_diagonal_touch_is_not_a_passage():
    # 1 m cells: free cells stay free under 0.35 m inflation; these two meet only at a corner.
    occ = np.zeros((3, 3), bool)
    occ[0, 1] = occ[1, 0] = True
    f = static_fields(OccupancyGrid(occ, 1.0), Config())
    assert not f.inflated[0, 0] and not f.inflated[1, 1]
    assert not reachable(f, (0.5, 0.5), (1.5, 1.5))
    assert reachable(f, (1.5, 1.5), (2.5, 0.5))


def test_blocked_or_off_map_endpoints_are_unreachable_not_errors():
    f = _fields(_wall_with_gap(20))
    assert not reachable(f, (5.0, 1.0), (9, 3))  # start on the wall
    assert not reachable(f, (1, 3), (20, 3))  # goal off the map
    assert not reachable(f, (float("nan"), 3), (9, 3))


def test_free_regions_counts_components():
    labels, n = free_regions(_fields(_wall_with_gap(0)))
    assert n == 2 and labels.shape == (60, 100)


@pytest.mark.parametrize(
    "start, goal, words",
    [
        ((-1, 3), (9, 3), ["start", "off the map"]),
        ((1, 3), (9, 7), ["goal", "off the map"]),
        ((5.0, 3.0 + 2.0), (9, 3), ["start", "inside an obstacle"]),
        ((1, 3), (5.4, 1.0), ["goal", "too close", "clearance"]),
        ((float("nan"), 3), (9, 3), ["start", "finite"]),
        ((1, 3), (9, float("inf")), ["goal", "finite"]),
        (("a", 3), (9, 3), ["start", "point"]),
    ],
)
def test_check_endpoints_names_the_problem(start, goal, words):
    f = _fields(_wall_with_gap(20))
    with pytest.raises(InputError) as info:
        check_endpoints(f, start, goal)
    msg = str(info.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg


def test_check_endpoints_accepts_free_points():
    f = _fields(_wall_with_gap(20))
    check_endpoints(f, (1, 3), (9, 3))
    check_reachable(f, (1, 3), (9, 3))
