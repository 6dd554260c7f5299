import pytest

from workbench.config import Config
from workbench.errors import InputError
from workbench.sim.methods import METHOD_NAMES, method_config, method_spec


def test_no_adapt_ablation_is_the_adaptive_tracker_with_eq6_switched_off():
    spec = method_spec("ipc-no-adapt")
    cfg = method_config("ipc-no-adapt", Config())
    full = method_config("ipc", Config())
    assert spec.controller == method_spec("ipc").controller == "adaptive"
    assert (cfg.fuzzy.lambda_y, cfg.fuzzy.lambda_psi, cfg.fuzzy.lambda_v) == (0.0, 0.0, 0.0)
    # everything else, the PSO-tuned gains and the observer included, is ipc's
    assert cfg.tracker == full.tracker
    assert cfg.risk == full.risk


def test_no_risk_ablation_drops_the_risk_terms_only():
    cfg = method_config("ipc-no-risk", Config())
    assert (cfg.risk.lambda2, cfg.risk.lambda3, cfg.global_planner.beta) == (0.0, 0.0, 0.0)
    assert cfg.tracker == method_config("ipc", Config()).tracker


def test_unknown_method_lists_the_valid_ones():
    with pytest.raises(InputError) as err:
        method_spec("ipc-fast")
    assert all(name in str(err.value) for name in METHOD_NAMES)
