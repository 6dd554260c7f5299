"""Sim time: control and planning ticks in physics steps, the divisibility check."""

import pytest

from workbench.config import Config, with_value
from workbench.errors import InputError
from workbench.sim.clock import SimClock


def test_default_rates_in_physics_steps():
    clock = SimClock.from_config(Config().sim)
    assert clock.steps_per_control == 4  # 20 ms / 5 ms, despite 0.02 / 0.005 != 4.0 in floats
    assert clock.control_period_s == pytest.approx(0.02)
    control = [n for n in range(100) if clock.is_control_tick(n)]
    planning = [n for n in range(100) if clock.is_planning_tick(n)]
    assert control == list(range(0, 100, 4))
    assert planning == list(range(0, 100, 10))  # 20 Hz = every 50 ms


def test_planning_rate_that_is_not_a_multiple_of_the_step_takes_the_next_step():
    clock = SimClock.from_config(with_value(Config(), "sim.planning_hz", 30.0).sim)
    ticks = [n for n in range(40) if clock.is_planning_tick(n)]
    assert ticks == [0, 7, 14, 20, 27, 34]  # first step at or after k / 30 s


def test_time_is_a_step_count_not_a_running_sum():
    clock = SimClock.from_config(Config().sim, t0_s=2.0)
    assert clock.time_s(0) == 2.0
    assert clock.time_s(12000) == 2.0 + 12000 * 0.005


@pytest.mark.parametrize("dt", [0.007, 0.003, 0.03])
def test_a_step_that_does_not_divide_the_control_period_is_an_input_error(dt):
    with pytest.raises(InputError, match="does not divide the control period"):
        SimClock.from_config(with_value(Config(), "sim.physics_dt_s", dt).sim)
