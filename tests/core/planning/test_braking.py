import numpy as np

from workbench.config import Config
from workbench.core.maps.fields import static_fields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.planning.braking import CREEP_MPS, brake_safe, brake_speed_cap, reaction_time_s
from workbench.core.trajectory import Trajectory

CFG = Config()


def _line(x0, x1, y, v):
    x = np.arange(x0, x1, 0.05)
    n = len(x)
    return Trajectory(np.arange(n) * 0.05 / v, x, np.full(n, y), np.zeros(n), np.full(n, v), np.zeros(n))


def test_speed_toward_a_wall_ahead_is_capped_to_what_braking_allows():
    occ = np.zeros((60, 100), dtype=bool)
    occ[:, 80:] = True  # wall from x = 8 m
    fields = static_fields(OccupancyGrid(occ, 0.1), CFG)
    traj = _line(1.0, 7.55, 3.0, CFG.robot.v_max_mps)
    cap = brake_speed_cap(traj, fields, CFG)
    assert np.isinf(cap[0])  # 7 m from the wall: nothing within a full-speed stop
    nose = traj.x_m + 0.5 * CFG.robot.length_m
    near = (8.0 - nose) < 0.5
    assert np.all(cap[near] < 0.8)
    # the capped speed stops within the free run: reaction travel plus braking distance
    t_r, a = reaction_time_s(CFG), CFG.robot.a_max_mps2
    stop_m = cap * t_r + cap**2 / (2 * a)
    fits = np.isfinite(cap) & (cap > CREEP_MPS)
    assert np.all(stop_m[fits] <= 8.0 - nose[fits] + 0.05)
    assert cap.min() == CREEP_MPS  # at the wall: creep, never a reference that stops itself
    safe = brake_safe(traj, fields, CFG)
    assert np.all(safe.v_mps <= np.minimum(cap, traj.v_mps) + 1e-9)
    assert np.allclose(safe.xy, traj.xy)


def test_a_reference_parallel_to_a_wall_keeps_its_speed():
    occ = np.zeros((60, 200), dtype=bool)
    occ[:25, :] = True  # wall below y = 2.5 m; the robot's side is 6 cm off it
    fields = static_fields(OccupancyGrid(occ, 0.1), CFG)
    traj = _line(2.0, 15.0, 2.5 + 0.5 * CFG.robot.width_m + 0.06, CFG.robot.v_max_mps)
    assert brake_safe(traj, fields, CFG) is traj
