import pytest

from workbench.cli import main
from workbench.config import Config, field_bounds, get_value, load_config, parse_toml, to_toml, with_value
from workbench.errors import InputError


def test_defaults_are_the_papers_values():
    cfg = Config()
    assert cfg.global_planner.goal_bias == 0.18
    assert cfg.global_planner.max_nodes == 2500
    assert cfg.global_planner.rewire_radius_m == 1.2
    assert cfg.map.inflation_radius_m == 0.35
    assert (cfg.local_planner.v_samples, cfg.local_planner.w_samples) == (7, 9)
    assert cfg.local_planner.min_safety_m == 0.45
    assert (cfg.pso.particles, cfg.pso.iterations, cfg.pso.inertia, cfg.pso.c1) == (30, 120, 0.72, 1.6)
    assert cfg.tracker.k_y_range == (0.2, 3.5)
    assert (cfg.robot.length_m, cfg.robot.width_m) == (0.82, 0.58)


def test_toml_round_trip_is_identity():
    cfg = with_value(Config(), "risk.lambda1", 2.5)
    assert parse_toml(to_toml(cfg)) == cfg


def test_partial_file_fills_defaults(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("[risk]\nlambda2 = 3.0\n")
    cfg = load_config(path)
    assert cfg.risk.lambda2 == 3.0
    assert cfg.risk.lambda1 == Config().risk.lambda1


@pytest.mark.parametrize(
    "text, needle",
    [
        ("[risk]\nlamda1 = 1.0\n", "did you mean 'lambda1'"),
        ("[rsik]\nlambda1 = 1.0\n", "unknown key 'rsik'"),
        ("[risk]\nlambda1 = nan\n", "must be finite"),
        ("[risk]\nlambda1 = -1.0\n", "out of range"),
        ("[risk]\nlambda1 = 'big'\n", "must be a number"),
        ("[global_planner]\nmax_nodes = 2.5\n", "must be an integer"),
        ("[global_planner]\nmax_nodes = inf\n", "max_nodes must be an integer, got inf"),
        ("[global_planner]\nmax_nodes = nan\n", "max_nodes must be an integer, got nan"),
        ("[global_planner]\nmax_nodes = 1e300\n", "max_nodes = 1e+300 is out of range"),
        ("[tracker]\nk_y_range = [3.0, 1.0]\n", "low <= high"),
        ("[risk\n", "not valid TOML"),
        ("risk = 3\n", "must be a table"),
    ],
)
def test_bad_config_is_one_line_error(text, needle):
    with pytest.raises(InputError) as exc:
        parse_toml(text)
    assert needle in str(exc.value)
    assert "\n" not in str(exc.value)


def test_missing_file_is_input_error(tmp_path):
    with pytest.raises(InputError, match="not found"):
        load_config(tmp_path / "nope.toml")


def test_with_value_validates_and_get_value_reads():
    cfg = with_value(Config(), "global_planner.eta", 0.7)
    assert get_value(cfg, "global_planner.eta") == 0.7
    with pytest.raises(InputError):
        with_value(cfg, "global_planner.eta", 1.5)
    with pytest.raises(InputError):
        with_value(cfg, "global_planner.etaa", 0.5)


def test_field_bounds_for_sliders():
    lo, hi, _ = field_bounds("global_planner.eta")
    assert (lo, hi) == (0.0, 1.0)


def test_cli_config_defaults_parses_back(capsys):
    assert main(["config", "defaults"]) == 0
    assert parse_toml(capsys.readouterr().out) == Config()


def test_cli_config_check_bad_file_exit_2(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text("[risk]\nlambda1 = inf\n")
    assert main(["config", "check", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: config: risk.lambda1") and err.count("\n") == 1
