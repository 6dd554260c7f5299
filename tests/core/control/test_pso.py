import numpy as np
import pytest

from workbench.config import Config, with_value
from workbench.core.control.pso import pso_minimize, tracking_cost


def _sphere(x):
    return np.sum((x - np.array([0.7, -1.2, 2.0])) ** 2, axis=1)


def _run(seed, f=_sphere, **kw):
    args = dict(particles=20, iterations=60, inertia=0.72, c1=1.6, c2=1.6)
    args.update(kw)
    return pso_minimize(f, [-3, -3, -3], [3, 3, 3], rng=np.random.default_rng(seed), **args)


def test_finds_minimum_of_known_function():
    res = _run(0)
    np.testing.assert_allclose(res.best_position, [0.7, -1.2, 2.0], atol=1e-2)
    assert res.best_cost < 1e-4
    assert np.all(np.diff(res.history_best) <= 0)
    assert len(res.history_best) == 61 and res.evaluations == 20 * 61


def test_rastrigin_2d_global_minimum():
    def rastrigin(x):
        return 10 * x.shape[1] + np.sum(x * x - 10 * np.cos(2 * np.pi * x), axis=1)

    res = pso_minimize(rastrigin, [-5.12, -5.12], [5.12, 5.12], particles=30, iterations=120, inertia=0.72,
                       c1=1.6, c2=1.6, rng=np.random.default_rng(3))
    assert res.best_cost < 1e-3


def test_deterministic_for_a_seed_and_inside_bounds():
    a, b, c = _run(5), _run(5), _run(6)
    np.testing.assert_array_equal(a.best_position, b.best_position)
    np.testing.assert_array_equal(a.history_best, b.history_best)
    assert not np.array_equal(a.history_best, c.history_best)
    seen = []

    def record(x):
        seen.append(x.copy())
        return _sphere(x)

    _run(1, f=record, iterations=10)
    allx = np.concatenate(seen)
    assert np.all(allx >= -3) and np.all(allx <= 3)


def test_initial_particle_is_evaluated_first():
    first = []

    def f(x):
        if not first:
            first.append(x[0].copy())
        return _sphere(x)

    res = _run(0, f=f, initial=np.array([[0.7, -1.2, 2.0]]), iterations=3)
    np.testing.assert_array_equal(first[0], [0.7, -1.2, 2.0])
    assert res.best_cost == 0.0


def test_tracking_cost_eq4():
    t = Config().tracker
    j = tracking_cost([0.1, 0.0], [0.0, 0.2], [0.0, 0.0], [0.0, 0.5], [1.0, 1.0], t)
    assert j == pytest.approx(t.q1 * 0.01 + t.q2 * 0.04 + t.r1 * 0.25)


def test_every_controller_has_a_tuning_space_inside_its_ranges():
    from workbench.bench.tuning import apply_position, parameter_box
    from workbench.core.control.registry import CONTROLLERS, tunable_controller_names

    scheduled = with_value(Config(), "fuzzy.scheduling", True)
    assert set(tunable_controller_names()) == {"adaptive", "fixed", "pid", "mpc"}
    space = {name: entry.space_for(scheduled) for name, entry in CONTROLLERS.items()}
    # the adaptive law holds the fixed law's four gains (its K_nom) and tunes its own parameters
    assert CONTROLLERS["adaptive"].held_parameters == tuple(p for p, _ in space["fixed"])
    own = {p for p, _ in space["adaptive"]}
    assert not own & set(CONTROLLERS["adaptive"].held_parameters)
    assert {"fuzzy.e_scale", "fuzzy.ec_scale", "fuzzy.lambda_y", "tracker.jump_limit_fraction"} <= own
    # with the scheduler off (the default) its parameters have nothing to tune
    unscheduled = {p for p, _ in CONTROLLERS["adaptive"].space_for(Config())}
    assert unscheduled == {p for p in own if not p.startswith("fuzzy.")} and "tracker.jump_limit_fraction" in unscheduled
    assert [p for p, _ in space["mpc"]][:2] == ["mpc.q_y", "mpc.q_psi"]
    for cfg in (Config(), scheduled):
        for name in tunable_controller_names():
            lo, hi, cur = parameter_box(cfg, name)
            assert np.all(lo <= cur) and np.all(cur <= hi) and np.all(lo < hi)
            tuned = apply_position(cfg, name, hi)
            assert parameter_box(tuned, name)[2] == pytest.approx(hi)


def test_tuned_toml_is_partial_and_loads():
    from workbench.bench.tuning import tuned_toml
    from workbench.config import parse_toml

    text = tuned_toml(("tracker.k_y", "fuzzy.e_scale", "mpc.q_y"), (1.5, 0.2, 30.0), "# header\n")
    assert text.startswith("# header\n") and "[pid]" not in text
    cfg = parse_toml(text)
    assert (cfg.tracker.k_y, cfg.fuzzy.e_scale, cfg.mpc.q_y) == (1.5, 0.2, 30.0)
    assert cfg.tracker.k_psi == Config().tracker.k_psi  # everything else stays default
