"""The method registry: each method's stack and config, and one list of names for everyone."""

import pytest

from workbench.config import Config, with_value
from workbench.core.control.registry import CONTROLLERS
from workbench.core.navigation.registry import METHODS, ablations_of, method_names, method_spec
from workbench.core.planning.planners import PLANNERS
from workbench.errors import InputError


def test_no_adapt_ablation_is_the_adaptive_tracker_with_eq6_switched_off():
    spec = method_spec("ipc-no-adapt")
    cfg = spec.config_for(Config())
    full = method_spec("ipc").config_for(Config())
    assert spec.controller == method_spec("ipc").controller == "adaptive"
    assert cfg.fuzzy.scheduling is False
    # even where ipc's config turns the scheduler on
    assert spec.config_for(with_value(Config(), "fuzzy.scheduling", True)).fuzzy.scheduling is False
    # everything else, the PSO-tuned gains and the observer included, is ipc's
    assert cfg.tracker == full.tracker
    assert cfg.risk == full.risk


def test_no_risk_ablation_drops_the_risk_terms_only():
    cfg = method_spec("ipc-no-risk").config_for(Config())
    assert (cfg.risk.lambda2, cfg.risk.lambda3, cfg.global_planner.beta) == (0.0, 0.0, 0.0)
    assert cfg.tracker == method_spec("ipc").config_for(Config()).tracker


def test_ablations_name_what_they_ablate():
    assert ablations_of("ipc") == ("ipc-no-adapt", "ipc-no-risk")
    assert all(spec.ablation_of in (None, *METHODS) for spec in METHODS.values())


def test_every_method_names_a_registered_planner_and_controller():
    for spec in METHODS.values():
        assert spec.planner in PLANNERS and spec.controller in CONTROLLERS, spec.name


def test_unknown_method_lists_the_valid_ones():
    with pytest.raises(InputError) as err:
        method_spec("ipc-fast")
    assert all(name in str(err.value) for name in method_names())
