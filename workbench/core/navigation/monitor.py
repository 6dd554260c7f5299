"""The collision monitor every method shares: the last check of each command before the plant.

Planners and trackers aim for clearance; this guarantees it. Each control period
:func:`safe_command` rolls the command out through the actuator model
(:func:`actuated_rollout`) and, if braking after it would bring the footprint closer
than :func:`wall_margin_m` to a wall (or a mover's predicted disc closer than
``supervisor.mover_stop_margin_m``), substitutes a turn on the spot, a short back-off or
a stop. References are planned to keep the same wall margin (``planning.solve`` smooths
against a footprint grown by it), or the monitor would stop the robot on its own path::

    cmd, held = safe_command(Command(0.5, 0.0), (x, y, psi), fields, movers, cfg, robot_vw=(v, w))
"""

from __future__ import annotations

import math

import numpy as np

from workbench.config import Config
from workbench.core.footprint import robot_radius_m
from workbench.core.maps.fields import StaticFields
from workbench.core.safety import command_hold_s, wall_margin_m
from workbench.core.types import Command


def footprint_points(config: Config, spacing_m: float = 0.05) -> np.ndarray:
    """Points on the footprint's outline in the body frame, at most ``spacing_m`` apart.

    Dense enough that an obstacle corner cannot slip between two points unseen.
    """
    hl, hw = 0.5 * config.robot.length_m, 0.5 * config.robot.width_m
    nl = max(int(math.ceil(2 * hl / spacing_m)), 1) + 1
    nw = max(int(math.ceil(2 * hw / spacing_m)), 1) + 1
    along = np.linspace(-hl, hl, nl)
    across = np.linspace(-hw, hw, nw)
    edges = [np.column_stack([along, np.full(nl, hw)]), np.column_stack([along, np.full(nl, -hw)]),
             np.column_stack([np.full(nw, hl), across]), np.column_stack([np.full(nw, -hl), across])]
    return np.unique(np.vstack(edges).round(6), axis=0)


def actuated_rollout(pose_xyp, vw_now, goals: np.ndarray, hold_s: np.ndarray, horizon_s: float, config: Config,
                     dt_s: float = 0.04, travel_limit_m: np.ndarray | None = None):
    """Poses of the robot driving each candidate command through the actuator model.

    The plant does not take a command at once: velocities follow it with the first-order
    lag ``actuator_tau_s`` and the rate limits ``a_max_mps2`` / ``alpha_max_radps2`` (a robot
    at rest commanded (0.4, -1.5) first drives almost straight, because the turn rate
    builds up slower than the speed). Candidate k holds ``goals[k]`` (v, w) for
    ``hold_s[k]`` (or until it has covered ``travel_limit_m[k]``), then brakes to (0, 0).
    Loops over the few time steps only; candidates are vectorized::

        xs, ys, ps, t = actuated_rollout((x, y, psi), (v, w), np.array([[0.5, 0.0]]), np.array([0.05]), 1.0, cfg)

    Returns (xs, ys, psi) of shape (K, T) and the times t (T,).
    """
    rb = config.robot
    goals = np.asarray(goals, float).reshape(-1, 2)
    k = len(goals)
    hold = np.broadcast_to(np.asarray(hold_s, float), (k,))
    limit = np.full(k, math.inf) if travel_limit_m is None else np.broadcast_to(np.asarray(travel_limit_m, float), (k,))
    steps = max(int(math.ceil(horizon_s / dt_s)), 1)
    lag = 1.0 - math.exp(-dt_s / rb.actuator_tau_s) if rb.actuator_tau_s > 0 else 1.0
    dv_max, dw_max = rb.a_max_mps2 * dt_s, rb.alpha_max_radps2 * dt_s
    out = np.empty((3, k, steps))
    # Plain floats: a few candidates times a few dozen steps is faster than numpy here.
    for j in range(k):
        x, y, p = float(pose_xyp[0]), float(pose_xyp[1]), float(pose_xyp[2])
        v, w = float(vw_now[0]), float(vw_now[1])
        g_v = min(max(float(goals[j, 0]), -rb.v_max_mps), rb.v_max_mps)
        g_w = min(max(float(goals[j, 1]), -rb.w_max_radps), rb.w_max_radps)
        h, lim, travelled = float(hold[j]), float(limit[j]), 0.0
        row_x, row_y, row_p = out[0, j], out[1, j], out[2, j]
        for i in range(steps):
            on = i * dt_s < h and travelled < lim
            v += min(max(lag * ((g_v if on else 0.0) - v), -dv_max), dv_max)
            w += min(max(lag * ((g_w if on else 0.0) - w), -dw_max), dw_max)
            x += v * math.cos(p) * dt_s
            y += v * math.sin(p) * dt_s
            p += w * dt_s
            travelled += abs(v) * dt_s
            row_x[i], row_y[i], row_p[i] = x, y, p
    return out[0], out[1], out[2], dt_s * np.arange(1, steps + 1)


def safe_command(command: Command, robot_xyp, fields: StaticFields, movers, config: Config,
                 outline: np.ndarray | None = None, checker=None,
                 max_travel_m: float = math.inf, robot_vw=None) -> tuple[Command, bool]:
    """The command, or a safer one (stop, turn on the spot, back away) if it would come too close.

    Each candidate is rolled out through the actuator model (:func:`actuated_rollout`)
    from the robot's current velocities ``robot_vw`` = (v, w) (default: the command's,
    i.e. no lag). Walls: the command is held for one control period plus the actuator
    lag, then the robot brakes; the footprint must keep ``stop_margin_m`` plus the
    sensed pose's noise (2 sigma of position, and of heading at the half length) from
    every wall, and only motion that gets closer than the robot is now counts (so it can
    leave a tight spot). Failing that, a turn on the spot, then a stop. With ``checker``
    (a workbench.core.footprint FootprintChecker of the fields' grid) wall gaps are exact
    footprint distances; without it they come from the clearance field (about a cell of
    error). Movers: over the next ``mover_horizon`` the command is compared with braking,
    driving on straight and backing away; if the command comes within
    ``mover_stop_margin_m`` of a mover's predicted disc, the first wall-safe one of these
    that keeps the margin wins, and when none does, the one keeping the widest gap
    (stopping is not always safer: a mover crossing behind would walk into a stopped robot).
    ``max_travel_m``: the robot is yielding and will stop within this distance, so going
    on is predicted to end there. Returns (command, changed)::

        cmd, held = safe_command(Command(0.5, 0.0), (x, y, psi), fields, movers, cfg, robot_vw=(v, w))
    """
    sv, rb = config.supervisor, config.robot
    outline = footprint_points(config) if outline is None else outline
    v = float(command.v_mps)
    vw_now = (v, float(command.w_radps)) if robot_vw is None else (float(robot_vw[0]), float(robot_vw[1]))
    # The command acts until the next control period, and the sensed state is already
    # this old (latency plus jitter): the robot is further along than sensed.
    hold_s = command_hold_s(config)
    reaction = hold_s + rb.actuator_tau_s
    v_peak = max(abs(v), abs(vw_now[0]))
    w_peak = max(abs(command.w_radps), abs(vw_now[1]))
    brake_horizon = min(reaction + v_peak / rb.a_max_mps2 + w_peak / rb.alpha_max_radps2 + 2 * rb.actuator_tau_s, 3.0)
    margin_m = wall_margin_m(config)

    def footprint_gap(xs, ys, psi) -> np.ndarray:
        """Smallest footprint-to-wall gap of each candidate row over its poses."""
        gaps = np.empty(len(xs))
        for k in range(len(xs)):
            if checker is not None:
                gaps[k] = checker.min_distance(np.column_stack([xs[k], ys[k]]), psi[k])
            else:
                c, s = np.cos(psi[k]), np.sin(psi[k])
                px = xs[k][:, None] + c[:, None] * outline[None, :, 0] - s[:, None] * outline[None, :, 1]
                py = ys[k][:, None] + s[:, None] * outline[None, :, 0] + c[:, None] * outline[None, :, 1]
                # Clearance counts from cell centres; subtract half a cell for the obstacle's surface.
                gaps[k] = float((fields.clearance_at(np.stack([px, py], axis=-1)) - 0.5 * fields.grid.resolution_m).min())
        return gaps

    def mover_gap(xs, ys, psi, t_s) -> np.ndarray:
        """Smallest footprint-to-mover gap of each candidate row (movers at constant velocity)."""
        c, s = np.cos(psi), np.sin(psi)
        px = xs[..., None] + c[..., None] * outline[:, 0] - s[..., None] * outline[:, 1]
        py = ys[..., None] + s[..., None] * outline[:, 0] + c[..., None] * outline[:, 1]
        gap = np.full(len(xs), math.inf)
        for mv in movers:
            mx = mv.position_xy[0] + mv.velocity_xy[0] * t_s
            my = mv.position_xy[1] + mv.velocity_xy[1] * t_s
            d = np.hypot(px - mx[None, :, None], py - my[None, :, None]) - mv.radius_m
            gap = np.minimum(gap, d.reshape(len(xs), -1).min(axis=1))
        return gap

    x_now, y_now, p_now = robot_xyp
    travel_m = v_peak * (reaction + 2 * rb.actuator_tau_s) + v_peak**2 / (2 * rb.a_max_mps2)
    reach_m = robot_radius_m(config) + travel_m + margin_m + 2 * fields.grid.resolution_m
    # Only movers that could come within the margin over the mover horizon matter.
    horizon = max(1.5, brake_horizon)
    movers = tuple(mv for mv in movers
                   if math.hypot(mv.position_xy[0] - robot_xyp[0], mv.position_xy[1] - robot_xyp[1]) - mv.radius_m
                   - robot_radius_m(config) <= (rb.v_max_mps + math.hypot(*mv.velocity_xy)) * horizon + sv.mover_stop_margin_m)
    far_from_walls = float(fields.clearance_at(np.array([x_now, y_now]))) > reach_m
    if far_from_walls and not movers:
        return command, False
    limit = math.inf
    if not far_from_walls:
        clear_now = float(footprint_gap(np.array([[x_now]]), np.array([[y_now]]), np.array([[p_now]]))[0])
        # The slack only absorbs the gap's numerical error (exact footprint: ~1 mm; clearance
        # field: a cell). More lets accepted small approaches ratchet the robot into a wall
        # (each judged afresh from a noisy pose); within the slack no approach is allowed.
        slack = 0.001 if checker is not None else 0.01
        limit = min(margin_m, max(clear_now - slack, min(clear_now, slack) - 1e-4))

    def wall_safe(goals: np.ndarray, travel=None) -> np.ndarray:
        if far_from_walls:
            return np.ones(len(goals), bool)
        xs, ys, ps, _ = actuated_rollout(robot_xyp, vw_now, goals, np.full(len(goals), hold_s),
                                         brake_horizon, config, travel_limit_m=travel)
        # Poses whose centre is farther than the circumradius (plus a cell) from every wall
        # cannot come within the limit: only the rest are checked exactly.
        centre = fields.clearance_at(np.stack([xs, ys], axis=-1))
        near = centre - robot_radius_m(config) - 2 * fields.grid.resolution_m < limit
        safe = np.ones(len(goals), bool)
        for k in np.flatnonzero(near.any(axis=1)):
            sel = near[k]
            safe[k] = footprint_gap(xs[k:k + 1, sel], ys[k:k + 1, sel], ps[k:k + 1, sel])[0] >= limit
        return safe

    chosen, changed = command, False
    if not wall_safe(np.array([[v, command.w_radps]]), np.array([max_travel_m]))[0]:
        turn = Command(0.0, command.w_radps)
        back = Command(-0.25 * rb.v_max_mps, 0.0)
        if abs(command.w_radps) > 1e-6 and wall_safe(np.array([[0.0, command.w_radps]]))[0]:
            chosen = turn
        elif (v > 0.0 and abs(vw_now[0]) < 0.05 and limit < margin_m
              and wall_safe(np.array([[back.v_mps, 0.0]]))[0]):
            # Standing in a tight spot (a push or noise put it there) with the way ahead
            # closed: back off a little, so the next plan starts with room to turn.
            chosen = back
        else:
            chosen = Command(0.0, 0.0)
        changed = True
    if not movers:
        return chosen, changed
    # Movers: hold each candidate over the horizon; keep the chosen one unless it comes too close.
    back_v = -0.5 * rb.v_max_mps
    straight_v = max(abs(v), abs(vw_now[0]), 0.3 * rb.v_max_mps)
    cands = [chosen, Command(0.0, 0.0), Command(straight_v, 0.0), Command(back_v, 0.0)]
    goals = np.array([[c.v_mps, c.w_radps] for c in cands])
    travel = np.array([max_travel_m if c is command else math.inf for c in cands])
    xs, ys, ps, t_s = actuated_rollout(robot_xyp, vw_now, goals, np.full(len(cands), horizon), horizon, config,
                                       travel_limit_m=travel)
    gaps = mover_gap(xs, ys, ps, t_s)
    if gaps[0] >= sv.mover_stop_margin_m:
        return chosen, changed
    ok = np.concatenate([[True], wall_safe(goals[1:])])
    enough = ok & (gaps >= sv.mover_stop_margin_m)
    if enough.any():
        # The least change that keeps the margin: stop, else drive on, else back away
        # (backing away from a mover that stopping already avoids only costs the path).
        best = int(np.argmax(enough))
    else:
        # Nothing keeps the margin: the widest gap, the chosen command and then stopping on ties.
        best = int(np.argmax(np.where(ok, gaps - 1e-3 * np.arange(len(cands)), -math.inf)))
    if best == 0:
        return chosen, changed
    return cands[best], True
