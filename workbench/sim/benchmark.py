"""Speed of the simulation: physics step cost and a 60 s headless tracking episode.

    python -m workbench.sim.benchmark [--repeats 5] [--controller adaptive]

Prints the median over ``--repeats`` runs of (a) the cost of one physics step of a plant
with about 1000 static boxes and a mover, and (b) the wall time of a 60 s tracking
episode (default disturbances, the given controller) and its real-time factor.
A command, not a test: no thresholds here.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from workbench.config import Config
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.trajectory import Trajectory
from workbench.core.types import Command
from workbench.sim.movers import MoverSpec
from workbench.sim.plant import Plant
from workbench.sim.tracking import run_tracking

RES_M = 0.05


def wavy_reference(duration_s: float = 60.0, v_mps: float = 0.8, amplitude_m: float = 1.0, wavelength_m: float = 16.0) -> Trajectory:
    """A sine-shaped path driven at constant speed for ``duration_s`` (sampled every 2 cm)."""
    x = np.arange(0.0, duration_s * v_mps * 1.2, 0.02)
    k = 2 * np.pi / wavelength_m
    y = amplitude_m * np.sin(k * x)
    dx, dy = np.gradient(x), np.gradient(y)
    ddx, ddy = np.gradient(dx), np.gradient(dy)
    seg = np.hypot(np.diff(x), np.diff(y))
    s = np.r_[0.0, np.cumsum(seg)]
    keep = s <= duration_s * v_mps
    kappa = (dx * ddy - dy * ddx) / np.hypot(dx, dy) ** 3
    psi = np.arctan2(dy, dx)
    n = int(keep.sum())
    return Trajectory(s[keep] / v_mps, x[keep], y[keep], psi[keep], np.full(n, v_mps), kappa[keep])


def cluttered_grid(reference: Trajectory, boxes: int, seed: int = 0) -> OccupancyGrid:
    """A map around the reference with ``boxes`` separate 2 x 2-cell obstacles off the path."""
    lo = reference.xy.min(axis=0) - 4.0
    hi = reference.xy.max(axis=0) + 4.0
    w, h = np.ceil((hi - lo) / RES_M).astype(int)
    occ = np.zeros((h, w), dtype=bool)
    rng = np.random.default_rng(seed)
    # Candidate corners on a 4-cell lattice so that no two obstacles touch (no merging).
    iy, ix = np.mgrid[0 : h - 2 : 4, 0 : w - 2 : 4]
    iy, ix = iy.ravel(), ix.ravel()
    centre = lo + (np.column_stack([ix, iy]) + 1.0) * RES_M
    path_y = np.interp(centre[:, 0], reference.x_m, reference.y_m)
    free = np.abs(centre[:, 1] - path_y) > 1.5
    pick = rng.choice(np.flatnonzero(free), size=boxes, replace=False)
    for dy in (0, 1):
        for dx in (0, 1):
            occ[iy[pick] + dy, ix[pick] + dx] = True
    return OccupancyGrid(occ, RES_M, (float(lo[0]), float(lo[1])))


def physics_step_us(grid: OccupancyGrid, steps: int = 4000) -> tuple[float, float]:
    """(whole plant step, pymunk's space.step alone) in microseconds per step."""
    plant = Plant(grid, Config(), start=(0.0, 0.0, 0.0), seed=0,
                  movers=[MoverSpec.bounce((5.0, 0.0), (20.0, 0.0), 0.5)])
    command = Command(0.8, 0.1)
    t = time.perf_counter()
    for _ in range(steps):
        plant.physics_step(command)
    whole = (time.perf_counter() - t) / steps * 1e6
    space, dt = plant.world.space, plant.clock.physics_dt_s
    t = time.perf_counter()
    for _ in range(steps):
        space.step(dt)
    return whole, (time.perf_counter() - t) / steps * 1e6


def main(argv=None) -> int:
    from workbench.core.control.registry import controller_names, make_controller

    p = argparse.ArgumentParser(prog="python -m workbench.sim.benchmark", description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--controller", default="adaptive", choices=controller_names())
    p.add_argument("--boxes", type=int, default=1000)
    args = p.parse_args(argv)

    cfg = Config()
    reference = wavy_reference(60.0)
    grid = cluttered_grid(reference, args.boxes)
    plant = Plant(grid, cfg, start=(0.0, 0.0, 0.0), seed=0)
    print(f"map {grid.width} x {grid.height} cells, {plant.world.static_box_count} static boxes")

    step_us = [physics_step_us(grid) for _ in range(args.repeats)]
    whole = [w for w, _ in step_us]
    bare = [b for _, b in step_us]
    print(f"physics step (plant with {plant.world.static_box_count} boxes, 1 mover): "
          f"median {statistics.median(whole):.1f} us  (runs: {', '.join(f'{v:.1f}' for v in whole)})")
    print(f"  of which pymunk space.step alone: median {statistics.median(bare):.1f} us  "
          f"(runs: {', '.join(f'{v:.1f}' for v in bare)})")

    walls = []
    for r in range(args.repeats):
        controller = make_controller(args.controller, cfg)
        t = time.perf_counter()
        run = run_tracking(reference, controller, cfg, seed=r, grid=grid)
        walls.append(time.perf_counter() - t)
    sim_s = run.end_time_s - run.t_s[0]
    med = statistics.median(walls)
    print(f"{sim_s:.1f} s tracking episode ({args.controller}, {len(run)} control steps, reached_end={run.reached_end}): "
          f"median wall {med:.2f} s = {sim_s / med:.0f}x real time  (runs: {', '.join(f'{v:.2f}' for v in walls)})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
