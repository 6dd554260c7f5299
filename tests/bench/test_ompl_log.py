"""`bench planning --ompl-log`: the logs read back by OMPL's own parser (when the `ompl`
package is installed) and, always, by the small strict reader below."""

import csv
import math
import sqlite3
from datetime import datetime

import numpy as np
import pytest

from workbench import __version__
from workbench.bench.ompl_log import log_paths, ompl_log_text, write_ompl_logs
from workbench.cli import main

NAN = float("nan")
STARTED = datetime(2024, 5, 1, 12, 0, 0)


def synthetic_rows() -> list[dict]:
    """Two densities x two planners x two maps: a failure with NaN metrics, numpy scalars,
    stage times as flat keys on one planner and as a dict (with an awkward name) on the other."""
    rows = []
    for density in (15, 25):
        for k, map_seed in enumerate((density * 1000, density * 1000 + 1)):
            failed = density == 25 and k == 1
            common = {
                "density_pct": density, "map_seed": np.int64(map_seed), "solvable": np.bool_(True),
                "reference_length_m": 70.0 + k, "reason": "no path found within 2500 nodes; 2.1 s" if failed else "",
            }
            metrics = {
                "path_length_m": NAN if failed else 75.0 + k, "length_ratio": NAN if failed else (75.0 + k) / (70.0 + k),
                "min_clearance_m": NAN if failed else 0.5, "curvature_change_rate": NAN if failed else 0.25,
            }
            rows.append({"planner": "ipc", **common, "success": not failed, "planning_time_s": 0.25 + k,
                         **metrics, "stage_time_guide_s": 0.05, "stage_time_smooth_s": NAN if failed else 0.01})
            rows.append({"planner": "ompl-bitstar", **common, "success": np.bool_(True), "planning_time_s": np.float64(0.5 + k),
                         **{**metrics, "path_length_m": 80.0 + k}, "stage_times_s": {"solve": 0.4, "hybrid-astar search": 0.1}})
    return rows


def read_log(text: str) -> dict:
    """A strict reader of the format as OMPL's parser sees it: every count is honoured,
    every run line has one value per property and ends with "; ", each planner ends in "."."""
    lines = iter(text.splitlines())

    def field(suffix: str) -> str:
        line = next(lines)
        assert line.endswith(suffix), f"expected '... {suffix}', got {line!r}"
        return line[: -len(suffix)].strip()

    log = {"library": next(lines).split()}
    experiment = next(lines)
    assert experiment.startswith("Experiment ")
    log["experiment"] = experiment.removeprefix("Experiment ")
    log["properties"] = dict(next(lines).split(" = ") for _ in range(int(field("experiment properties"))))
    assert next(lines).startswith("Running on ") and next(lines).startswith("Starting at ")
    assert next(lines) == "<<<|"
    log["setup"] = list(iter(lines.__next__, "|>>>"))
    log["seed"] = field("is the random seed")
    log["time_limit_s"] = float(field("seconds per run"))
    log["memory_limit_mb"] = float(field("MB per run"))
    log["runs_per_planner"] = int(field("runs per planner"))
    log["total_time_s"] = float(field("seconds spent to collect the data"))
    assert int(field("enum types")) == 0
    log["planners"] = {}
    for _ in range(int(field("planners"))):
        name = next(lines)
        assert int(field("common properties")) == 0
        properties = [tuple(next(lines).rsplit(" ", 1)) for _ in range(int(field("properties for each run")))]
        runs = []
        for _ in range(int(field("runs"))):
            line = next(lines)
            assert line.endswith("; ")
            runs.append(dict(zip((p for p, _ in properties), line.split("; ")[:-1], strict=True)))
        assert next(lines) == "."
        log["planners"][name] = {"properties": properties, "runs": runs}
    assert next(lines, None) is None, "text after the last planner"
    return log


def test_structure_names_types_and_values():
    rows = synthetic_rows()
    log = read_log(ompl_log_text([r for r in rows if r["density_pct"] == 25], seed=7, time_limit_s=2.0, setup="a\nb",
                                 started=STARTED))
    assert log["library"] == ["workbench", "version", __version__]
    assert log["experiment"] == "workbench_planning_density_25%"
    assert log["properties"] == {"density_pct REAL": "25"}
    assert log["setup"] == ["a", "b"]
    assert (log["seed"], log["time_limit_s"], log["memory_limit_mb"], log["runs_per_planner"]) == ("7", 2.0, 0.0, 2)
    assert log["total_time_s"] == pytest.approx(0.25 + 1.25 + 0.5 + 1.5)
    assert list(log["planners"]) == ["workbench_ipc", "workbench_ompl-bitstar"]
    base = [("time", "REAL"), ("solved", "BOOLEAN"), ("solution length", "REAL"), ("solution clearance", "REAL"),
            ("curvature change rate", "REAL"), ("length ratio to any angle", "REAL"), ("reference length", "REAL"),
            ("map seed", "INTEGER"), ("solvable", "BOOLEAN")]
    ipc, bitstar = log["planners"]["workbench_ipc"], log["planners"]["workbench_ompl-bitstar"]
    assert ipc["properties"] == base + [("stage_time_guide_s", "REAL"), ("stage_time_smooth_s", "REAL")]
    assert bitstar["properties"] == base + [("stage_time_solve_s", "REAL"), ("stage_time_hybrid_astar_search_s", "REAL")]
    assert ipc["runs"][0] == {"time": "0.25", "solved": "1", "solution length": "75.0", "solution clearance": "0.5",
                              "curvature change rate": "0.25", "length ratio to any angle": repr(75 / 70),
                              "reference length": "70.0", "map seed": "25000", "solvable": "1",
                              "stage_time_guide_s": "0.05", "stage_time_smooth_s": "0.01"}
    failed = ipc["runs"][1]
    assert failed["solved"] == "0" and failed["solution length"] == "nan" and failed["stage_time_smooth_s"] == "nan"
    assert [r["solved"] for r in bitstar["runs"]] == ["1", "1"]


def test_one_file_per_density(tmp_path):
    assert log_paths(tmp_path / "p.log", [25.0]) == {25.0: tmp_path / "p.log"}
    written = write_ompl_logs(tmp_path / "logs" / "p.log", synthetic_rows(), seed=0, time_limit_s=2.0, setup="s",
                              started=STARTED)
    assert written == [tmp_path / "logs" / "p-density15.log", tmp_path / "logs" / "p-density25.log"]
    assert [read_log(p.read_text())["experiment"] for p in written] == ["workbench_planning_density_15%",
                                                                          "workbench_planning_density_25%"]
    assert sorted(p.name for p in (tmp_path / "logs").iterdir()) == ["p-density15.log", "p-density25.log"]  # no temp files


@pytest.fixture(scope="module")
def real_run(tmp_path_factory):
    """One tiny real sweep (one map, two planners, ~3 s): its CSV rows and its OMPL log."""
    out = tmp_path_factory.mktemp("bench")
    log = out / "planning.log"
    argv = ["bench", "planning", "--densities", "15", "--trials", "1", "--planners", "ipc,theta-star", "--out", str(out),
            "--ompl-log", str(log)]
    assert main(argv) == 0
    return list(csv.DictReader((out / "planning_trials.csv").open())), log


def test_real_run_log_matches_its_csv(real_run):
    rows, log_path = real_run
    log = read_log(log_path.read_text())
    assert log["experiment"] == "workbench_planning_density_15%" and log["runs_per_planner"] == 1
    assert "config:" in log["setup"] and "[global_planner]" in log["setup"]
    assert list(log["planners"]) == ["workbench_ipc", "workbench_theta-star"]
    for row in rows:
        (run,) = log["planners"][f"workbench_{row['planner']}"]["runs"]
        assert run["solved"] == ("1" if row["success"] == "True" else "0")
        assert float(run["time"]) == pytest.approx(float(row["planning_time_s"]), rel=1e-5)  # the CSV keeps 6 digits
        assert run["map seed"] == row["map_seed"]


def ompl_database(tmp_path, logs) -> sqlite3.Connection:
    statistics = pytest.importorskip("ompl._benchmark_statistics", reason="the ompl package (OMPL's log parser) is not installed")
    db = tmp_path / "benchmark.db"
    statistics.readBenchmarkLog(str(db), [str(p) for p in logs], False)
    return sqlite3.connect(db)


def runs_by_planner(db: sqlite3.Connection) -> dict[str, list[tuple]]:
    query = ("SELECT plannerConfigs.name, experiments.density_pct, runs.map_seed, runs.solved, runs.time, runs.solution_length "
             "FROM runs JOIN plannerConfigs ON runs.plannerid = plannerConfigs.id "
             "JOIN experiments ON runs.experimentid = experiments.id ORDER BY runs.id")
    found: dict[str, list[tuple]] = {}
    for name, *values in db.execute(query):
        found.setdefault(name, []).append(tuple(values))
    return found


def test_ompl_parser_reads_synthetic_logs(tmp_path):
    rows = synthetic_rows()
    db = ompl_database(tmp_path, write_ompl_logs(tmp_path / "p.log", rows, seed=3, time_limit_s=2.0, setup="s", started=STARTED))
    assert db.execute("SELECT name, density_pct, runcount, timelimit, seed FROM experiments").fetchall() == [
        ("workbench_planning_density_15%", 15.0, 2, 2.0, "3"), ("workbench_planning_density_25%", 25.0, 2, 2.0, "3")]
    expected: dict[str, list[tuple]] = {}
    for r in rows:
        length = r["path_length_m"] if math.isfinite(r["path_length_m"]) else None  # NaN reads back as NULL
        expected.setdefault(f"workbench_{r['planner']}", []).append(
            (float(r["density_pct"]), int(r["map_seed"]), int(r["success"]), float(r["planning_time_s"]), length))
    assert runs_by_planner(db) == expected
    (stages,) = db.execute("SELECT stage_time_hybrid_astar_search_s FROM runs WHERE stage_time_solve_s IS NOT NULL LIMIT 1")
    assert stages == (0.1,)


def test_ompl_parser_reads_real_run(tmp_path, real_run):
    rows, log_path = real_run
    found = runs_by_planner(ompl_database(tmp_path, [log_path]))
    assert sorted(found) == ["workbench_ipc", "workbench_theta-star"]
    for row in rows:
        ((density, map_seed, solved, time_s, _),) = found[f"workbench_{row['planner']}"]
        assert (density, map_seed, solved) == (15.0, int(row["map_seed"]), int(row["success"] == "True"))
        assert time_s == pytest.approx(float(row["planning_time_s"]), rel=1e-5)


@pytest.mark.parametrize("kind", ["under a file", "a directory"])
def test_unwritable_log_fails_before_the_sweep(tmp_path, capsys, kind):
    blocker = tmp_path / "blocker"
    blocker.write_text("a file, not a directory")
    log = blocker / "planning.log" if kind == "under a file" else tmp_path
    out = tmp_path / "out"
    code = main(["bench", "planning", "--densities", "15", "--trials", "1", "--planners", "ipc", "--out", str(out),
                 "--ompl-log", str(log)])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert err.startswith("error: cannot write OMPL log") and "\n" not in err
    assert not out.exists()  # the sweep never ran
    assert sorted(p.name for p in tmp_path.iterdir()) == ["blocker"]  # no log, no probe left behind
