import math

import numpy as np
import pytest

from workbench.config import Config
from workbench.core.control.reference_family import (
    HEADING_JUMP_RANGE_RAD,
    JUMP_RANGE_M,
    MAX_OFFSET_M,
    family_member,
    parse_reference_list,
)
from workbench.core.control.reference_names import reference_by_name
from workbench.errors import InputError

SEEDS = range(30)


@pytest.fixture(scope="module")
def members():
    return [family_member(s) for s in SEEDS]


def test_a_seed_draws_the_same_member_and_seeds_differ():
    a, b = family_member(7).trajectory, family_member(7).trajectory
    assert np.array_equal(a.as_array(), b.as_array())
    assert not np.array_equal(family_member(8).trajectory.xy[:50], family_member(9).trajectory.xy[:50]) or len(
        family_member(8).trajectory) != len(family_member(9).trajectory)
    assert np.array_equal(reference_by_name("family:7").as_array(), a.as_array())


def test_members_respect_the_robot_limits(members):
    cfg = Config()
    for m in members:
        t = m.trajectory
        assert np.all(np.diff(t.t_s) > 0)
        assert t.v_mps[0] == 0 and t.v_mps[-1] == 0
        assert t.v_mps.max() <= 0.85 * cfg.robot.v_max_mps + 1e-9
        assert np.max(np.abs(t.v_mps * t.kappa_1pm)) <= 0.85 * cfg.robot.w_max_radps + 1e-9
        assert np.max(t.v_mps**2 * np.abs(t.kappa_1pm)) <= cfg.smoothing.a_lat_max_mps2 + 1e-9


def test_jumps_are_where_and_as_large_as_drawn(members):
    sides, inside_curve, heading = set(), 0, 0
    for m in members:
        t = m.trajectory
        offset = 0.0
        for j in m.jumps:
            step = t.xy[j.index + 1] - t.xy[j.index]
            normal = np.array([-math.sin(t.psi_rad[j.index]), math.cos(t.psi_rad[j.index])])
            if j.kind == "sideways":
                assert JUMP_RANGE_M[0] <= abs(j.size) <= JUMP_RANGE_M[1]
                # the samples step by the jump along the left normal (plus one 2 cm sample forward)
                assert float(step @ normal) == pytest.approx(j.size, abs=0.03)
                offset += j.size
                assert abs(offset) <= MAX_OFFSET_M + 1e-9
                sides.add(np.sign(j.size))
                inside_curve += abs(t.kappa_1pm[j.index]) > 0.05
            else:
                assert HEADING_JUMP_RANGE_RAD[0] <= abs(j.size) <= HEADING_JUMP_RANGE_RAD[1]
                # the heading steps by the jump between the two samples (plus a 2 cm sample's turn)
                turn = t.psi_rad[j.index + 1] - t.psi_rad[j.index]
                assert math.remainder(turn, 2 * math.pi) == pytest.approx(j.size, abs=0.03)
                heading += 1
        assert any(j.kind == "sideways" for j in m.jumps)
    assert sides == {-1.0, 1.0} and inside_curve > 0 and heading > 0


def test_the_family_draws_speed_steps_stops_and_every_kind_of_piece(members):
    kinds = {p.split()[0] for m in members for p in m.pieces}
    assert kinds == {"straight", "arc", "lane", "s-curve"}
    assert any(np.any(m.trajectory.v_mps[1:-1] == 0) for m in members)  # a stop inside
    assert any(len({p.split("@")[1].split(",")[0] for p in m.pieces}) > 1 for m in members)  # speed steps


def test_reference_lists_expand_family_ranges_and_refuse_bad_names():
    assert parse_reference_list("jump,family:3-5,family:9") == ("jump", "family:3", "family:4", "family:5", "family:9")
    for bad in ("zigzag", "family:x", "family:5-2", "jump,jump", "", "family:1-", "my.csv"):
        with pytest.raises(InputError):
            parse_reference_list(bad)
    with pytest.raises(InputError, match="family seed"):
        reference_by_name("family:-1")
