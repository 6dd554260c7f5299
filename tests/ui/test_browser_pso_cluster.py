"""`serve --scheduler ADDRESS`: "Run PSO" in real headless Chromium, its evaluations on a real Dask
cluster (scheduler and worker as separate processes on 127.0.0.1), its progress fed by completed
futures, tuning to the same gains as the same PSO in one process."""

from __future__ import annotations

import re

import pytest
from chromium import ARTIFACTS, chromium_page, require_chromium, serving
from loopback_cluster import LoopbackCluster
from test_browser import _wait

pytestmark = pytest.mark.browser
require_chromium()

METHOD, CONTROLLER = "rrtstar-pid", "pid"
PARTICLES, ITERATIONS = 2, 1  # 2 particles x 4 references: 8 runs for the swarm, 8 for its iteration


@pytest.fixture(scope="module")
def cluster():
    with LoopbackCluster(workers=1) as cluster:
        yield cluster


@pytest.fixture(scope="module")
def app(cluster):
    from workbench.ui.panels import PsoTuner

    with serving("known-static", METHOD, tuner=PsoTuner(scheduler=cluster.address)) as app:
        yield app


@pytest.fixture(scope="module")
def page(app, tmp_path_factory):
    with chromium_page(app.url, tmp_path_factory.mktemp("chromium-profile")) as pg:
        yield pg


def _executed_on_cluster(cluster) -> int:
    from distributed import Client

    with Client(cluster.address) as client:
        return sum(client.run(lambda dask_worker: dask_worker.state.executed_count).values())


def test_run_pso_on_a_cluster_from_the_page_tunes_as_one_process_does(app, page, cluster):
    from workbench.bench.tuning import tune_controller

    session = app.session
    session.set_param("pso.particles", PARTICLES)
    session.set_param("pso.iterations", ITERATIONS)
    untuned = session.config
    before = _executed_on_cluster(cluster)
    page.get_by_text("PSO tuning", exact=True).first.click()
    page.get_by_role("button", name="Run PSO").click()
    seen = set()

    def finished() -> bool:
        text = page.locator("body").inner_text()
        seen.update(int(m.group(1)) for m in re.finditer(r"(\d+) / 16 evaluations", text))
        return "Done. Best J =" in text

    assert _wait(finished, timeout=240.0), page.locator("body").inner_text()
    page.screenshot(path=str(ARTIFACTS / "browser-pso-cluster.png"))
    assert len(seen - {0}) >= 2  # the progress moved as futures completed, not only at the end
    assert _executed_on_cluster(cluster) - before >= 16  # every evaluation ran on the cluster's worker
    one_process = tune_controller(CONTROLLER, untuned, seed=0, progress=False)  # the page's PSO, serially
    assert session.config.pid == one_process.config.pid != untuned.pid
