"""The sweeps and the PSO on a real Dask cluster: same rows as serial and the process pool,
and a worker killed mid-sweep costs no row."""

import csv
import threading
import time

import numpy as np
import pytest
from loopback_cluster import LoopbackCluster

from workbench.bench.executors import DaskBackend
from workbench.bench.planning import plan_trial
from workbench.bench.runner import read_partial, run_trials
from workbench.cli import main


def _is_timing(column: str) -> bool:
    """Wall-clock columns (planning_time_s, fields_time_s, stage_time_<stage>_s, ...)."""
    return column.endswith("time_s") or column.startswith("stage_time_")


SWEEP = ["bench", "planning", "--densities", "25", "--trials", "4", "--planners", "ipc"]


def sweep_rows(out, *where) -> list[dict]:
    # Counts bound every plan's work, so the rows depend on the seeds alone, not on load.
    assert main([*SWEEP, "--out", str(out), *where]) == 0
    with (out / "planning_trials.csv").open() as f:
        return [{k: v for k, v in r.items() if not _is_timing(k)} for r in csv.DictReader(f)]


def test_serial_pool_local_cluster_and_loopback_cluster_give_the_same_rows(tmp_path):
    serial = sweep_rows(tmp_path / "serial")
    assert len(serial) == 4 and all(r["reason"] != "" or r["success"] == "True" for r in serial)
    assert sweep_rows(tmp_path / "pool", "--workers", "2") == serial
    assert sweep_rows(tmp_path / "local", "--scheduler", "local:2") == serial
    with LoopbackCluster(workers=2) as cluster:
        assert sweep_rows(tmp_path / "loopback", "--scheduler", cluster.address) == serial
    assert not list(tmp_path.rglob("*.partial.csv"))  # a finished sweep leaves only its outputs


def test_a_worker_killed_mid_sweep_costs_no_row(tmp_path):
    from distributed import Client

    from workbench.config import Config, config_to_dict

    specs = [{"density": 25.0, "map_seed": 2_500 + t, "seed": 0, "planners": ["ipc"], "config": config_to_dict(Config()),
              "start": (2.0, 2.0), "goal": (55.0, 54.0)} for t in range(6)]
    partial = tmp_path / "trials.partial.csv"
    with LoopbackCluster(workers=2) as cluster:
        result: list = []
        with DaskBackend(Client(cluster.address)) as backend:
            sweep = threading.Thread(target=lambda: result.extend(run_trials(plan_trial, specs, backend=backend,
                                                                              partial=partial)))
            sweep.start()
            deadline = time.monotonic() + 60
            while len(read_partial(partial)) < 1 and time.monotonic() < deadline:
                time.sleep(0.05)
            cluster.kill_worker(0)  # busy with its next trial by now: that one is lost mid-run
            sweep.join(timeout=120)
    assert not sweep.is_alive()
    assert len(result) == len(specs)
    assert [rows[0]["map_seed"] for rows in result] == [s["map_seed"] for s in specs]
    assert all("error" not in rows[0] for rows in result)  # rescheduled, not recorded as failed


def test_pso_on_the_cluster_tunes_to_the_same_values_as_the_pool():
    from workbench.bench.tuning import tune_controller
    from workbench.config import Config

    pool = tune_controller("fixed", Config(), particles=2, iterations=1, workers=2, seed=3, progress=False)
    with LoopbackCluster(workers=2) as cluster:
        from distributed import Client

        with DaskBackend(Client(cluster.address)) as backend:
            dask = tune_controller("fixed", Config(), particles=2, iterations=1, backend=backend, seed=3, progress=False)
    np.testing.assert_array_equal(dask.best_position, pool.best_position)
    np.testing.assert_array_equal(dask.history_best, pool.history_best)


@pytest.mark.parametrize("bad", ["foo", "local:0", "tcp://host", "http://h:1"])
def test_a_bad_scheduler_address_is_bad_input(tmp_path, capsys, bad):
    assert main([*SWEEP, "--out", str(tmp_path), "--scheduler", bad]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --scheduler") and "Traceback" not in err


def test_an_unreachable_scheduler_is_bad_input(tmp_path, capsys, monkeypatch):
    import socket

    from workbench.bench import executors

    monkeypatch.setattr(executors, "CONNECT_TIMEOUT_S", 1.0)
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    assert main([*SWEEP, "--out", str(tmp_path), "--scheduler", f"tcp://127.0.0.1:{port}"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: cannot reach the Dask scheduler") and "Traceback" not in err
    assert not list(tmp_path.iterdir())
