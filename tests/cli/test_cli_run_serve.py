"""`run` and `serve` refuse what would fail late, and say what they expose."""

import json
from pathlib import Path

import pytest

from workbench.cli import main as _run
from workbench.cli.serve import exposure_warning

WALLED = """
name = "walled"
time_limit_s = 1.0
[map]
size_m = [6.0, 4.0]
resolution_m = 0.1
rectangles = [[2.8, 0.0, 3.2, 4.0]]
[start]
xy = [1.0, 2.0]
[goal]
xy = [5.0, 2.0]
"""


def test_a_run_that_misses_its_goal_prints_its_result_and_exits_1(tmp_path, capsys):
    scenario = tmp_path / "walled.toml"
    scenario.write_text(WALLED)  # the goal lies behind a wall across the hall
    assert _run(["run", "--scenario", str(scenario), "--method", "dwa-fixed", "--json"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out["success"] is False and out["reason"]


def test_a_record_path_that_cannot_be_written_is_refused_before_the_run(tmp_path, capsys):
    scenario = tmp_path / "walled.toml"
    scenario.write_text(WALLED.replace("time_limit_s = 1.0", "time_limit_s = 3600.0"))  # would run an hour
    assert _run(["run", "--scenario", str(scenario), "--record", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: cannot write recording") and "is a directory" in err and "Traceback" not in err


@pytest.mark.parametrize("argv, message", [
    (["serve", "--recordings", "/dev/null"], "--recordings must be a directory"),
    (["serve", "--scenario", "/dev/zero.toml"], "not found"),
])
def test_serve_refuses_bad_paths_before_starting(argv, message, capsys):
    assert _run(argv) == 2
    assert message in capsys.readouterr().err


def test_listening_beyond_loopback_prints_a_plain_warning_and_the_address():
    for host in ("127.0.0.1", "localhost", "::1", "127.0.0.2"):
        assert exposure_warning(host, 8080) == ""
    text = exposure_warning("0.0.0.0", 8080)
    assert text.startswith("warning: listening on all interfaces (0.0.0.0) port 8080")
    assert "anyone who can reach this port can drive the robot and edit the map and the config" in text.lower()
    assert "http://10.1.2.3:9000" in exposure_warning("10.1.2.3", 9000)


def test_replay_paths_from_the_page_are_untrusted(tmp_path):
    from workbench.errors import InputError
    from workbench.ui.replay import recording_names, recording_path

    folder = tmp_path / "recordings"
    folder.mkdir()
    (folder / "a.mcap").write_bytes(b"x")
    (folder / "notes.txt").write_text("not listed")
    (folder / "sub.mcap").mkdir()  # a directory is not a recording
    (tmp_path / "outside.mcap").write_text("SHELL=/bin/sh")
    (folder / "out.mcap").symlink_to(tmp_path / "outside.mcap")
    assert recording_names(folder) == ("a.mcap", "out.mcap")
    assert recording_path(folder, "a.mcap") == (folder / "a.mcap").resolve()
    for name in ("/etc/passwd", "../outside.mcap", "notes.txt", "sub.mcap", "/proc/self/environ", 5):
        with pytest.raises(InputError, match="no recording"):
            recording_path(folder, name)
    with pytest.raises(InputError, match="leads out of the recordings folder"):
        recording_path(folder, "out.mcap")
    with pytest.raises(InputError, match="serve --recordings DIR"):
        recording_path(None, "a.mcap")


def test_the_scenario_dropdown_opens_only_what_it_offers():
    from types import SimpleNamespace

    from workbench.errors import WorkbenchError
    from workbench.ui.panels import Panels

    loaded = []
    panel = SimpleNamespace(scenario=SimpleNamespace(value="/etc/passwd", options=("known-static",)),
                            session=SimpleNamespace(load_scenario=loaded.append))
    event = SimpleNamespace(client=object())
    with pytest.raises(WorkbenchError, match="not a listed scenario"):
        Panels._on_scenario(panel, event)
    panel.scenario.value = "known-static"
    Panels._on_scenario(panel, event)
    assert loaded == ["known-static"] and Path("/etc/passwd").name not in loaded
