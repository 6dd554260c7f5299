"""The B-spline's corner repair (``smoothing._fit_curve``): how many rounds it spends."""

import numpy as np

from workbench.config import Config
from workbench.core.maps.fields import static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.planning import smoothing
from workbench.core.validity import validity_checker

CFG = Config()


def _fields_with_a_post(col: int, row: int):
    """A free 10 x 10 m room of 0.1 m cells with one cell occupied, a post."""
    occ = np.zeros((100, 100), dtype=bool)
    occ[row, col] = True
    return static_fields(OccupancyGrid(occ, 0.1), CFG)


def _counting_rounds(monkeypatch) -> list[int]:
    calls = []
    real = smoothing._RepairSamples.hit_params

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(smoothing._RepairSamples, "hit_params", counted)
    return calls


# An L-turn at (5, 5) from the west to the north.
L_TURN = np.array([[1.0, 5.0], [5.0, 5.0], [5.0, 9.0]])


def test_a_corner_only_moving_can_mend_stops_the_rounds_and_a_refit_starts_it_spent(monkeypatch):
    # A post beside the first leg (3.0-3.1, 4.8-4.9): its inflation (0.35 m) covers the leg
    # itself, which the curve follows whatever the corner's offset; only moving the
    # polyline would mend it.
    fields = _fields_with_a_post(30, 48)
    assert not validity_checker(fields).points_free(np.array([[3.05, 5.0]]))[0]
    rounds = _counting_rounds(monkeypatch)
    known: dict = {}
    first = smoothing._fit_curve(L_TURN, fields, CFG, None, known)
    assert len(rounds) > 3  # shrunk round by round down to the polyline
    assert list(known) == smoothing._corner_keys(L_TURN)
    assert known[smoothing._corner_keys(L_TURN)[0]] <= 0.01 * 0.1  # spent
    rounds.clear()
    again = smoothing._fit_curve(L_TURN, fields, CFG, None, known)
    assert len(rounds) == 1  # starts spent: one sampling finds only it touching and stops
    np.testing.assert_array_equal(again[1], first[1])  # the same curve


def test_a_corner_that_shrinking_clears_is_not_remembered(monkeypatch):
    # A post 0.8 m inside the corner (4.2-4.3, 5.8-5.9): the full offset's curve comes
    # closer to it than the 0.55 m the curve must keep, a smaller offset's does not.
    fields = _fields_with_a_post(42, 58)
    rounds = _counting_rounds(monkeypatch)
    known: dict = {}
    _, xy, _, _ = smoothing._fit_curve(L_TURN, fields, CFG, None, known)
    assert 1 < len(rounds) <= CFG.smoothing.max_repair_rounds
    assert validity_checker(fields).points_free(xy).all()
    assert known == {}  # a refit shrinks it from the full offset again, as a fresh fit does


def test_the_first_drivable_corner_is_the_one_testing_each_candidate_whole_finds():
    # A corridor 0.8 m wide (y 1.0-1.8) into a room (x 3-6, y 0.5-4.5): candidate corners
    # in the room turn freely, but those off the corridor's axis make the segment from the
    # corridor slant into its walls; others cannot turn so near the room's walls.
    occ = np.ones((60, 70), dtype=bool)
    occ[10:18, 2:30] = False
    occ[5:45, 30:60] = False
    fields = static_fields(OccupancyGrid(occ, 0.1), CFG)
    footprint = validity_checker(fields, CFG.robot).exact
    a, b = np.array([0.8, 1.4]), np.array([4.5, 4.0])
    rng = np.random.default_rng(3)
    segment_only = 0
    for centre in ([3.6, 1.4], [4.0, 1.4], [3.2, 1.4]):
        cands = np.array(centre) + rng.uniform(-0.5, 0.5, (60, 2))
        xy, psi, owner = smoothing._polyline_poses(np.broadcast_to(a, cands.shape), cands,
                                                   np.broadcast_to(b, cands.shape), 0.05)
        bad = np.bincount(owner[footprint.collides(xy, psi)], minlength=len(cands)) > 0
        first = int(np.argmin(bad))
        at = np.hypot(*(xy - cands[owner]).T) < 1e-9
        turn_bad = np.bincount(owner[at][footprint.collides(xy[at], psi[at])], minlength=len(cands)) > 0
        segment_only += int((bad & ~turn_bad)[:first].sum())
        np.testing.assert_array_equal(smoothing._first_drivable_corner(a, cands, b, footprint), cands[first])
        assert smoothing._first_drivable_corner(a, cands[bad], b, footprint) is None
    assert segment_only > 0  # some candidates before the answer turn but fail on a segment
