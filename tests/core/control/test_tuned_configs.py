import pytest

from workbench.config import Config, with_value
from workbench.core.control.tuned_configs import TUNED_DIR, tuned_path, with_tuned
from workbench.errors import InputError


def test_overlays_only_the_tuned_keys(tmp_path):
    path = tmp_path / "pid.toml"
    path.write_text("# tuned\n[pid]\nkp_y = 2.0\nki_y = 0.1\n")
    base = with_value(Config(), "robot.v_max_mps", 1.0)
    cfg = with_tuned(base, "pid", path)
    assert (cfg.pid.kp_y, cfg.pid.ki_y) == (2.0, 0.1)
    assert cfg.pid.kd_y == base.pid.kd_y and cfg.robot.v_max_mps == 1.0  # the rest of cfg is kept


@pytest.mark.parametrize("text", ["[pid]\nkp_y = 200.0\n", "[pid]\nnope = 1.0\n", "[nope]\nx = 1\n", "not toml ="])
def test_bad_files_are_input_errors(tmp_path, text):
    path = tmp_path / "t.toml"
    path.write_text(text)
    with pytest.raises(InputError):
        with_tuned(Config(), "pid", path)
    with pytest.raises(InputError, match="workbench tune"):
        with_tuned(Config(), "pid", tmp_path / "missing.toml")


def test_repository_tuned_files_load_when_present():
    assert tuned_path("mpc") == TUNED_DIR / "mpc.toml"
    for name in ("adaptive", "fixed", "pid", "mpc"):
        if tuned_path(name).exists():
            with_tuned(Config(), name)  # valid keys, values inside their bounds


def test_a_value_the_user_chose_wins_over_the_tuned_one(tmp_path):
    from workbench.config import Config, with_value
    from workbench.core.control.tuned_configs import with_tuned

    path = tmp_path / "t.toml"
    path.write_text("[tracker]\nk_y = 2.5\nk_psi = 3.0\n")
    mine = with_value(Config(), "tracker.k_y", 1.7)
    cfg = with_tuned(mine, "adaptive", path=path)
    assert cfg.tracker.k_y == 1.7  # chosen by the user
    assert cfg.tracker.k_psi == 3.0  # still the default, so the tuned value applies
