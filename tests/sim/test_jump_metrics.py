import numpy as np
import pytest

from workbench.core.control.reference_family import Jump
from workbench.core.trajectory import Trajectory
from workbench.sim.jump_metrics import overshoot_after_jumps_m


def _line_with_jump(offset):
    x = np.arange(0.0, 10.0, 0.02)
    y = np.where(x > 5.0, offset, 0.0)
    n = len(x)
    at = int(np.flatnonzero(x > 5.0)[0]) - 1
    return Trajectory(np.arange(n) * 0.1, x, y, np.zeros(n), np.full(n, 0.5), np.zeros(n)), Jump(at, "sideways", offset)


@pytest.mark.parametrize("offset", [0.3, -0.3])
def test_overshoot_is_the_excursion_past_the_new_line_on_either_side(offset):
    ref, jump = _line_with_jump(offset)
    x = np.linspace(4.0, 9.5, 300)
    # a lane change that goes 0.05 m past the new line, then settles back onto it
    lateral = np.where(x < 5.0, 0.0, offset * (1.0 + 0.05 / 0.3 * np.sin(np.clip((x - 5.0) / 2.0, 0, 1) * np.pi)))
    lateral = np.where(x < 5.0, 0.0, np.minimum(1.0, (x - 5.0) / 1.0) * offset) + np.where(
        (x > 6.0) & (x < 7.0), np.sign(offset) * 0.05 * np.sin((x - 6.0) * np.pi), 0.0)
    assert overshoot_after_jumps_m(np.column_stack([x, lateral]), ref, [jump]) == [pytest.approx(0.05, abs=2e-3)]
    # approaching from the old side without crossing is no overshoot
    short = np.where(x < 5.0, 0.0, np.minimum(0.9, (x - 5.0) / 1.0) * offset)
    assert overshoot_after_jumps_m(np.column_stack([x, short]), ref, [jump]) == [0.0]


def test_heading_jumps_have_no_overshoot_entry():
    ref, _ = _line_with_jump(0.2)
    assert overshoot_after_jumps_m(ref.xy, ref, [Jump(10, "heading", 0.3)]) == []
