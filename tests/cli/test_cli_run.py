"""`workbench run` with several methods: one object per method, the figures of separate runs."""

import json

import pytest

from workbench.cli import main as _run

WALL_CLOCK = ("wall_time_s", "real_time_factor")


def _comparable(row: dict) -> dict:
    """Everything but wall-clock: the timing fields, and the plan times inside event details."""
    out = {k: v for k, v in row.items() if k not in WALL_CLOCK}
    out["events"] = [(e["t_s"], e["kind"]) for e in row["events"]]
    return out


def test_several_methods_print_one_object_each_with_the_figures_of_separate_runs(capsys):
    methods = ["ipc", "ipc-no-adapt", "rrtstar-pid"]
    base = ["run", "--scenario", "dynamic-crossing", "--seed", "2", "--json"]
    rc = _run(base + ["--method", ",".join(methods)])
    together = json.loads(capsys.readouterr().out)
    assert isinstance(together, list) and [r["method"] for r in together] == methods
    assert rc == (0 if all(r["success"] for r in together) else 1)
    for row in together:
        _run(base + ["--method", row["method"]])
        alone = json.loads(capsys.readouterr().out)
        assert _comparable(row) == _comparable(alone)


def test_several_methods_record_one_file_each(tmp_path, capsys):
    out = tmp_path / "run.mcap"
    _run(["run", "--scenario", "known-static", "--seed", "2", "--method", "ipc,dwa-fixed",
          "--record", str(out)])
    assert (tmp_path / "run-ipc.mcap").stat().st_size > 0 and (tmp_path / "run-dwa-fixed.mcap").stat().st_size > 0
    assert "== ipc" in capsys.readouterr().out


@pytest.mark.parametrize("methods, message", [
    ("ipc,nope", "unknown method 'nope'"),
    ("ipc,ipc", "listed twice"),
    ("ipc,", "unknown method ''"),
])
def test_bad_method_lists_exit_2_with_one_line(capsys, methods, message):
    assert _run(["run", "--scenario", "known-static", "--method", methods]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and err.count("\n") == 1
