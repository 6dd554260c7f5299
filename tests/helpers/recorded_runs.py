"""A real closed-loop run recorded to MCAP, for the record and replay tests."""

from __future__ import annotations

from workbench.config import Config


def record_run(directory, scenario: str, method: str = "ipc", seed: int = 0):
    """(path, EpisodeResult, Scenario) of ``scenario`` run to its end and written to ``directory``."""
    from workbench.sim.episode import Episode
    from workbench.sim.record import write_recording

    ep = Episode(scenario, method, Config(), seed, display=False)
    result = ep.run_to_end()
    path = directory / f"{scenario}-{method}.mcap"
    write_recording(path, result, ep.scenario, ep.config)
    return path, result, ep.scenario
