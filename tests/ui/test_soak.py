"""A one-minute soak: after a warm-up (every action and method done once), a minute of
actions every second must not grow the server's memory (the 30-minute figures come from
`python -m workbench.ui.measure soak`). In a fresh process, so the RSS is the workbench's
alone, not what earlier tests left in the test runner."""

import json
import subprocess
import sys

SOAK = """
import json
from workbench.ui.soak import run_soak, rows_as_dicts
rows = run_soak(1.0, every_s=1.0, sample_s=5.0, speed=10.0, browser=False, scenario="known-static", warmup_s=40.0)
print(json.dumps(rows_as_dicts(rows)))
"""


def test_a_minute_of_actions_does_not_grow_the_memory():
    from workbench.ui.soak import SoakRow, slope_mb_per_min

    run = subprocess.run([sys.executable, "-c", SOAK], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    rows = [SoakRow(**r) for r in json.loads(run.stdout.strip().splitlines()[-1])]
    slope = slope_mb_per_min(rows)
    growth = rows[-1].rss_mb - rows[0].rss_mb
    assert rows[-1].exceptions == 0
    assert rows[-1].actions >= 30  # the actions ran
    # Before the checker caches were tied to their maps, every painted map stayed.
    assert slope < 10.0 and growth < 0.1 * rows[0].rss_mb, [(r.t_s, r.rss_mb) for r in rows]
