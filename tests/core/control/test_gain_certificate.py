import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from workbench.config import Config, with_value
from workbench.core.control.error_model import error_model, gain_matrix
from workbench.core.control.reference_family import family_member
from workbench.core.control.tracker import AdaptiveTracker


def _tracker(**values):
    cfg = Config()
    # gains like the PSO's (the defaults are too weak for P to certify any band around them)
    # and the scheduler on (fuzzy.scheduling), whose band the certificate bounds
    for key, value in {"fuzzy.scheduling": True, "tracker.k_y": 1.64, "tracker.k_psi": 2.2, "tracker.k_v": 1.36,
                       **values}.items():
        cfg = with_value(cfg, key, value)
    return AdaptiveTracker(cfg)


CTRL = _tracker()
V_LO, V_HI = CTRL.scheduled_v


def _V(e, P):
    return float(e @ P @ e)


def test_the_certified_band_is_inside_the_configured_one_and_not_empty_here():
    wide = _tracker(**{"fuzzy.certified_band": False})
    for i in range(3):
        assert wide.k_lo[i] <= CTRL.k_lo[i] < CTRL.k_nom[i] < CTRL.k_hi[i] <= wide.k_hi[i]
    assert 0.0 < V_LO < V_HI


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 500), start=st.integers(0, 10_000), gain_seed=st.integers(0, 2**32 - 1),
       e0=st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.floats(-0.3, 0.3)))
def test_no_gain_schedule_inside_the_band_lets_v_grow_on_the_error_model(seed, start, gain_seed, e0):
    """Eq. 7's e'Pe along a family member's speeds and curvatures: wherever the fixed gains
    make it decrease (the certified speeds), ANY gains in the band do too, so the fuzzy
    scheduler cannot make V grow over a window where fixed gains keep it bounded."""
    ref = family_member(seed).trajectory
    i = np.arange(start % len(ref), len(ref), 4)[:300]
    v, kappa = ref.v_mps[i], ref.kappa_1pm[i]
    rng = np.random.default_rng(gain_seed)
    lo, hi = np.array(CTRL.k_lo), np.array(CTRL.k_hi)
    gains = lo + (hi - lo) * rng.integers(0, 2, size=(len(i), 3))  # the band's corners: the hardest switching
    e_s = e_f = np.array(e0)
    for k in range(len(i)):
        if not V_LO <= v[k] <= V_HI:
            continue  # the tracker holds the fixed gains there
        A, B = error_model(float(v[k]), float(kappa[k]), CTRL.T, CTRL.tau)
        nxt_f = (A - B @ gain_matrix(*CTRL.k_nom)) @ e_f
        nxt_s = (A - B @ gain_matrix(*gains[k])) @ e_s
        assert _V(nxt_f, CTRL.P) <= _V(e_f, CTRL.P) * (1 + 1e-9) + 1e-15
        assert _V(nxt_s, CTRL.P) <= _V(e_s, CTRL.P) * (1 + 1e-9) + 1e-15
        e_f, e_s = nxt_f, nxt_s


def test_outside_the_certified_speeds_the_tracker_uses_the_fixed_gains():
    from workbench.core.trajectory import Trajectory
    from workbench.core.types import RobotState

    n = 200
    x = np.arange(n) * 0.02
    slow = 0.5 * V_LO
    ref = Trajectory(x / slow, x, np.zeros(n), np.zeros(n), np.full(n, slow), np.zeros(n))
    state = CTRL.initial_state(ref)
    for k in range(50):  # a large error, which would raise the gains if they were scheduled
        _, state = CTRL.step(state, RobotState(k * CTRL.T, slow * k * CTRL.T, 0.3, 0.0, slow, 0.0), ref)
    assert state.gains == CTRL.k_nom
