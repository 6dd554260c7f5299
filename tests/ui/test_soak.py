"""A one-minute soak: after a warm-up (every action and method done once), a minute of
actions every second must not grow the server's memory (the 30-minute figures come from
`python -m workbench.ui.measure soak`)."""



def test_a_minute_of_actions_does_not_grow_the_memory():
    from workbench.ui.soak import run_soak, slope_mb_per_min

    rows = run_soak(1.0, every_s=1.0, sample_s=5.0, speed=10.0, browser=False, scenario="known-static",
                    warmup_s=40.0)
    slope = slope_mb_per_min(rows)
    growth = rows[-1].rss_mb - rows[0].rss_mb
    assert rows[-1].exceptions == 0
    assert rows[-1].actions >= 30  # the actions ran
    # Before the checker caches were tied to their maps, every painted map stayed.
    assert slope < 10.0 and growth < 0.1 * rows[0].rss_mb, [(r.t_s, r.rss_mb) for r in rows]
