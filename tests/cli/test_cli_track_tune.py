import json
import tomllib

import pytest

from workbench.cli import main as _run
from workbench.cli import track


def test_track_json_prints_the_metrics(capsys):
    assert _run(["track", "--reference", "straight", "--controller", "fixed", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in track.PRINTED_METRICS:
        assert key in out
    assert out["mean_tracking_error_m"] < 0.05 and out["collided"] is False


@pytest.mark.parametrize(
    "argv",
    [
        ["track", "--reference", "zigzag"],
        ["track", "--reference", "missing.csv"],
    ],
)
def test_track_bad_reference_exit_2(argv):
    assert _run(argv) == 2


def test_track_gain_outside_bounds_exit_2(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[tracker]\nk_y = 4.0\n")
    assert _run(["track", "--reference", "straight", "--config", str(cfg)]) == 2
    cfg.write_text("[pid]\nkp_psi = 0.1\n")
    assert _run(["track", "--reference", "straight", "--controller", "pid", "--config", str(cfg)]) == 2


def test_tune_writes_config_history_and_plot(tmp_path, capsys):
    out = tmp_path / "tuned.toml"
    rc = _run(["tune", "--controller", "pid", "--particles", "2", "--iterations", "1", "--out", str(out), "--json"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["tuned_J"] <= summary["default_J"]
    cfg = tomllib.loads(out.read_text())
    assert cfg["pid"]["kp_y"] == pytest.approx(summary["parameters"]["pid.kp_y"])
    assert set(cfg) == {"pid"} and len(cfg["pid"]) == 7  # only the tuned keys: a partial config
    assert out.read_text().startswith("# workbench tune --controller pid --particles 2 --iterations 1")
    # it loads as a --config on top of the defaults
    assert _run(["track", "--reference", "straight", "--controller", "pid", "--config", str(out)]) == 0
    lines = (tmp_path / "tuned_history.csv").read_text().splitlines()
    assert lines[0] == "iteration,best_J,mean_J" and len(lines) == 3
    assert (tmp_path / "tuned_history.png").read_bytes()[:4] == b"\x89PNG"


def test_track_follows_a_family_member(capsys):
    assert _run(["track", "--reference", "family:4", "--controller", "fixed", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["reference"] == "family:4" and out["collided"] is False and out["reached_end"] is True


@pytest.mark.parametrize("refs", ["jump,zigzag", "family:9-3", "family:", "jump,jump", "my.csv"])
def test_tune_bad_references_exit_2_and_write_nothing(tmp_path, refs, capsys):
    out = tmp_path / "t.toml"
    assert _run(["tune", "--controller", "fixed", "--references", refs, "--out", str(out)]) == 2
    assert capsys.readouterr().err.startswith("error: --references")
    assert list(tmp_path.iterdir()) == []


def test_tune_on_family_members_names_them_in_the_file(tmp_path):
    out = tmp_path / "t.toml"
    assert _run(["tune", "--controller", "fixed", "--particles", "1", "--iterations", "1",
                 "--references", "straight,family:2", "--out", str(out)]) == 0
    text = out.read_text()
    assert "--references straight,family:2" in text and "references straight, family:2" in text


def test_tuning_the_adaptive_law_holds_the_gains_of_its_config_and_writes_them_beside_its_own(tmp_path):
    base = tmp_path / "fixed.toml"
    base.write_text("[tracker]\nk_y = 3.0\nk_psi = 2.5\nk_v = 0.8\ndu_weight = 0.5\n")
    out = tmp_path / "adaptive.toml"
    assert _run(["tune", "--controller", "adaptive", "--particles", "2", "--iterations", "1",
                 "--references", "straight", "--config", str(base), "--out", str(out)]) == 0
    tuned = tomllib.loads(out.read_text())
    # K_nom as the config had it, untouched by the swarm
    assert {k: tuned["tracker"][k] for k in ("k_y", "k_psi", "k_v", "du_weight")} == {
        "k_y": 3.0, "k_psi": 2.5, "k_v": 0.8, "du_weight": 0.5}
    assert {"jump_limit_fraction", "observer_gain", "observer_gain_y"} <= set(tuned["tracker"])
    # the scheduler is off in that config: its parameters are neither tuned nor written
    assert "fuzzy" not in tuned
    base.write_text(base.read_text() + "[fuzzy]\nscheduling = true\n")
    assert _run(["tune", "--controller", "adaptive", "--particles", "2", "--iterations", "1",
                 "--references", "straight", "--config", str(base), "--out", str(out)]) == 0
    assert {"e_scale", "ec_scale", "lambda_y", "lambda_psi", "lambda_v"} <= set(tomllib.loads(out.read_text())["fuzzy"])
