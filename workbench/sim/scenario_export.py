"""A scenario written back as a scenario file (the layout ``workbench.sim.scenario`` reads).

The map goes beside it as ROS YAML + PGM; the file names it, so the pair loads with
``workbench run --scenario DIR/NAME.toml`` and ``workbench bench tracking --scenarios
DIR/NAME.toml`` on any seed::

    files = scenario_files(episode.scenario, "comparison")   # {"comparison.toml": b"...", "comparison-map.yaml": ...}

Movers are written as they stand in the scenario (random movers already drawn), so
every seed meets the same ones.
"""

from __future__ import annotations

import json

from workbench.core.maps.mapio import encode_pgm, ros_yaml_text
from workbench.sim.scenario import MoverSpec, Scenario


def scenario_files(scenario: Scenario, name: str) -> dict[str, bytes]:
    """``{NAME.toml, NAME-map.yaml, NAME-map.pgm}``: the scenario file and its map."""
    map_name = f"{name}-map"
    return {f"{name}.toml": scenario_toml(scenario, f"{map_name}.yaml").encode(),
            f"{map_name}.yaml": ros_yaml_text(scenario.grid, f"{map_name}.pgm").encode(),
            f"{map_name}.pgm": encode_pgm(scenario.grid)}


def scenario_toml(scenario: Scenario, map_file: str) -> str:
    """The scenario's TOML text with ``[map] file = map_file``."""
    lines = [f"name = {_s(scenario.name)}", f"time_limit_s = {scenario.time_limit_s!r}"]
    if scenario.description:
        lines.append(f"description = {_s(scenario.description)}")
    lines += ["", "[map]", f"file = {_s(map_file)}", "", "[start]", f"xy = {_xy(scenario.start_xy)}"]
    if scenario.start_heading_rad is not None:
        lines.append(f"heading_rad = {float(scenario.start_heading_rad)!r}")
    lines += ["", "[goal]", f"xy = {_xy(scenario.goal_xy)}"]
    for m in scenario.movers:
        lines += ["", "[[movers]]", *_mover_lines(m)]
    for e in scenario.events:
        lines += ["", "[[events]]", f"kind = {_s(e.kind)}"]
        if e.t_s is not None:
            lines.append(f"t_s = {float(e.t_s)!r}")
        if e.robot_within_m is not None:
            lines.append(f"robot_within_m = {float(e.robot_within_m)!r}")
        if e.rect_xyxy is not None:
            lines.append(f"rect = [{', '.join(repr(float(v)) for v in e.rect_xyxy)}]")
        if e.mover is not None:
            lines += ["[events.mover]", *_mover_lines(e.mover)]
    return "\n".join(lines) + "\n"


def _mover_lines(m: MoverSpec) -> list[str]:
    out = [f"xy = {_xy(m.position_xy)}", f"radius_m = {float(m.radius_m)!r}"]
    if m.waypoints_xy:
        out += [f"waypoints = [{', '.join(_xy(p) for p in m.waypoints_xy)}]", f"speed_mps = {float(m.speed_mps)!r}"]
    else:
        out.append(f"velocity_xy = {_xy(m.velocity_xy)}")
    return out


def _xy(p) -> str:
    return f"[{float(p[0])!r}, {float(p[1])!r}]"


def _s(text: str) -> str:
    return json.dumps(str(text))  # a JSON string is a valid TOML basic string
