"""The rolling closed loop of Fig. 4: triggers, local reconstruction, global replanning, eq. 12.

Every planning period (20 Hz) the navigator calls :meth:`Supervisor.update` with what the
robot senses. While the path ahead is clear the robot keeps tracking the main path.
Three triggers start a local replan (section 3.2):

- ``obstacle_ahead`` / ``gap_narrowing``: the clearance at the reference ahead (within
  ``supervisor.lookahead_m``) fell inside the inflated obstacles, or fell by more than
  ``gap_narrowing_m`` below what it was when the reference was planned and below the
  local planner's safety distance;
- ``mover_ahead``: a mover's constant-velocity prediction comes within
  ``mover_safety_m`` of the robot's footprint (its circumscribed disc) as the robot
  advances along the reference over the prediction horizon;
- ``tracking_error``: the lateral error predicted half a second ahead exceeds
  ``tracking_error_trigger_m``.

A local reconstruction replaces the affected section: candidates are a local plan of
the method's own planner inside a window around the section (movers' near-future discs
marked as obstacles, their full prediction in the risk field), the best rollouts of the
eq. 11 velocity-space planner joined back to the path, and the previous solution
(warm start). Each candidate is joined to the remaining main path, the joined waypoints
are B-spline smoothed into one reference, and the joint cost of eq. 12 picks the one
handed to the tracker. After ``failures_before_global`` failed local corrections in a
row the main path is replanned from the current pose. Baselines run with
``local_reconstruction=False``: every trigger replans globally from the current pose (a
standard replan-on-blockage policy)::

    sup = Supervisor(config, plan_fn, rng, local_reconstruction=True, local_plan_fn=plan_local)
    out = sup.start(0.0, robot_state, fields, movers, goal_xy)
    out = sup.update(t_s, robot_state, fields, movers, e_y=..., e_psi=...)
    out.reference, out.events
    out = sup.replan(t_s, robot_state, fields, movers, "user request")   # a global plan now
    sup.reconfigure(new_config)                                          # plan and judge with it from now on
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from workbench.config import Config
from workbench.core.events import event
from workbench.core.footprint import robot_radius_m
from workbench.core.geometry import closest_sample, wrap_angle
from workbench.core.maps.fields import StaticFields
from workbench.core.maps.grid import OccupancyGrid
from workbench.core.planning.braking import brake_safe
from workbench.core.planning.margins import centred_waypoints, clearance_deficit
from workbench.core.planning.planners.base import PlanProblem, PlanResult
from workbench.core.planning.smoothing import retimed, smooth_path
from workbench.core.safety import reference_checker
from workbench.core.trajectory import Trajectory
from workbench.core.types import RobotState
from workbench.core.validity import validity_checker
from workbench.errors import InputError, PlanningError

PlanFn = Callable[[PlanProblem, np.random.Generator, Config], PlanResult]

# What building one candidate reference may raise (bad waypoints, a planner's complaint,
# scipy on a degenerate spline). A candidate that fails drops out; anything else is a bug
# and surfaces.
_CANDIDATE_ERRORS = (InputError, PlanningError, ValueError)
# Arc-length spacing of the remaining main path when it is re-smoothed after a join:
# dense enough to keep its shape, sparse enough that smoothing stays cheap.
_JOIN_SPACING_M = 0.5
# Reconstructions start with a short straight piece along the robot's heading so the
# new reference leaves the robot the way it is already going (no heading jump).
_LEAD_IN_M = 0.3
# The first metres of a reconstruction may lie inside the inflation (where the robot is).
_FREE_START_M = 0.5
# Added to the eq. 12 cost of a local candidate that leaves a mover conflict in place.
_UNRESOLVED_COST = 1e3


@dataclass(frozen=True)
class Trigger:
    kind: str  # obstacle_ahead | gap_narrowing | mover_ahead | tracking_error
    first_index: int  # the affected section of the reference
    last_index: int
    detail: str = ""


@dataclass(frozen=True, eq=False)
class SupervisorOutput:
    reference: Trajectory | None  # what the tracker follows; None: nothing to follow yet
    events: tuple = ()  # (t_s, kind, detail)
    changed: bool = False  # the reference was replaced this period
    trigger: Trigger | None = None
    plan: PlanResult | None = None  # the last plan (tree, raw path) for display
    local: object | None = None  # the last eq. 11 LocalPlan (rollouts) for display
    planning_time_s: float = float("nan")
    v_cap_mps: float = math.inf  # yielding to a mover: the speed that still stops before the crossing


@dataclass
class _Memory:
    """Mutable loop state, owned by one Supervisor."""

    reference: Trajectory | None = None
    planned_clearance_m: np.ndarray | None = None
    arc_m: np.ndarray | None = None
    index: int = 0
    failures: int = 0
    global_failures: int = 0
    last_attempt_t_s: float = -math.inf
    previous_section_xy: np.ndarray | None = None  # warm start: last chosen local section
    plan: PlanResult | None = None
    local: object | None = None
    plan_count: int = 0
    active_kind: str | None = None
    yield_stop_arc_m: float | None = None  # yielding: stop before this arc length of the reference
    events: list = field(default_factory=list)


class Supervisor:
    """Fig. 4: keep tracking, reconstruct locally on a trigger, replan globally after failures."""

    def __init__(self, config: Config, plan_fn: PlanFn, rng: np.random.Generator, *,
                 local_reconstruction: bool = True, local_plan_fn=None,
                 mover_block_horizon_s: float = 1.0, keep_margins: bool = False):
        self.config = config
        self.plan_fn = plan_fn
        self.rng = rng
        self.local_reconstruction = local_reconstruction
        self.local_plan_fn = local_plan_fn
        # Movers are marked as obstacles for replans over this much of their prediction
        # (0: where they are now, as a costmap's obstacle layer does).
        self.mover_block_horizon_s = mover_block_horizon_s
        # Move every adopted reference toward the preferred clearance where the free
        # space allows (workbench.core.planning.margins).
        self.keep_margins = keep_margins
        self.goal_xy = (0.0, 0.0)
        self.m = _Memory()

    @property
    def window_config(self) -> Config:
        """The config of windowed local plans: node and iteration caps sized for a few metres."""
        from workbench.config import with_value

        sv, gp = self.config.supervisor, self.config.global_planner
        cfg = with_value(self.config, "global_planner.max_nodes", min(gp.max_nodes, sv.local_max_nodes))
        return with_value(cfg, "global_planner.max_iterations", min(gp.max_iterations, sv.local_max_iterations))

    @property
    def reference(self) -> Trajectory | None:
        return self.m.reference

    @property
    def plan_count(self) -> int:
        return self.m.plan_count

    # --- entry points --------------------------------------------------------------
    def start(self, t_s: float, robot: RobotState, fields: StaticFields, movers, goal_xy) -> SupervisorOutput:
        """The first global plan from the robot's pose to the goal."""
        self.goal_xy = (float(goal_xy[0]), float(goal_xy[1]))
        self.m = _Memory()
        ok = self._global_replan(t_s, robot, fields, tuple(movers), reason="initial")
        return self._output(changed=ok)

    def update(self, t_s: float, robot: RobotState, fields: StaticFields, movers=(),
               e_y: float = 0.0, e_psi: float = 0.0) -> SupervisorOutput:
        """One planning period: check triggers, reconstruct or replan if needed."""
        movers = tuple(movers)
        m = self.m
        if m.reference is None:
            # Retry with a growing pause (0.5, 1, 2, 4, 8 s) so a planner that keeps failing
            # does not spend its whole budget every period.
            wait = min(self.config.supervisor.replan_cooldown_s * 2 ** min(m.global_failures, 4), 8.0)
            if t_s - m.last_attempt_t_s >= wait:
                ok = self._global_replan(t_s, robot, fields, movers, reason="no_path")
                return self._output(changed=ok)
            return self._output()
        m.index = closest_sample(m.reference.x_m, m.reference.y_m, robot.x_m, robot.y_m, m.index)
        if m.yield_stop_arc_m is not None and (
                not movers or mover_conflicts(m.reference, m.index, robot, movers, self.config) is None):
            # The crossing is clear at full speed again: release the yield.
            m.yield_stop_arc_m = None
            self._event(t_s, "replan_end", "yield released")
        trig = detect_trigger(m.reference, m.arc_m, m.index, m.planned_clearance_m, robot, fields, movers,
                              e_y, e_psi, self.config, stop_arc_m=m.yield_stop_arc_m)
        if trig is None:
            m.active_kind = None
            return self._output()
        if trig.kind != m.active_kind:  # one event per trigger, not one per period it holds
            self._event(t_s, "trigger", f"{trig.kind}: {trig.detail}")
        m.active_kind = trig.kind
        cooldown = min(self.config.supervisor.replan_cooldown_s * 2 ** min(m.global_failures, 4), 8.0)
        if t_s - m.last_attempt_t_s < cooldown:
            return self._output(trigger=trig)
        if self.local_reconstruction and m.failures < self.config.supervisor.failures_before_global:
            ok = self._local_replan(t_s, robot, fields, movers, trig)
            if not ok:
                m.failures += 1
                if m.failures >= self.config.supervisor.failures_before_global:
                    ok = self._global_replan(t_s, robot, fields, movers, reason=f"{m.failures} failed local corrections")
        else:
            ok = self._global_replan(t_s, robot, fields, movers, reason=trig.kind)
        return self._output(changed=ok, trigger=trig)

    def replan(self, t_s: float, robot: RobotState, fields: StaticFields, movers, reason: str) -> SupervisorOutput:
        """A global plan from the robot's pose now (asked for from outside: a user, a changed
        planning config, a robot held in place too long); ``reason`` goes into the event."""
        ok = self._global_replan(t_s, robot, fields, tuple(movers), reason)
        return self._output(changed=ok)

    def reconfigure(self, config: Config) -> None:
        """Plan, trigger and judge candidates with ``config`` from now on; the current
        reference stays until the next replan."""
        self.config = config

    # --- internals -----------------------------------------------------------------
    def _event(self, t_s: float, kind: str, detail: str = "") -> None:
        self.m.events.append(event(t_s, kind, detail))

    def _output(self, changed: bool = False, trigger: Trigger | None = None) -> SupervisorOutput:
        events = tuple(self.m.events)
        self.m.events = []
        plan = self.m.plan
        m = self.m
        v_cap = math.inf
        if m.yield_stop_arc_m is not None and m.reference is not None:
            room = m.yield_stop_arc_m - float(m.arc_m[m.index])
            v_cap = math.sqrt(2.0 * self.config.robot.a_max_mps2 * max(room, 0.0))
        return SupervisorOutput(reference=m.reference, events=events, changed=changed, trigger=trigger,
                                plan=plan, local=m.local,
                                planning_time_s=plan.planning_time_s if plan is not None else float("nan"),
                                v_cap_mps=v_cap)

    def _adopt(self, reference: Trajectory, fields: StaticFields, movers=(), centre: bool = True) -> None:
        """Hand ``reference`` to the tracker. ipc first moves it toward the preferred
        clearance, unless ``centre`` is False (a re-timed copy of the current reference,
        which has been moved already)."""
        m = self.m
        if self.keep_margins and centre:
            reference = self._with_margins(reference, fields, movers)
        m.reference = reference
        m.arc_m = reference.arc_m
        m.planned_clearance_m = fields.clearance_at(reference.xy)
        m.index = 0
        m.plan_count += 1
        m.yield_stop_arc_m = None

    def _with_margins(self, traj: Trajectory, fields: StaticFields, movers=()) -> Trajectory:
        """``traj`` moved toward the preferred clearance (same start, speed and goal), if that
        is valid (off the inflation, footprint clear) and has less clearance deficit.
        Movers count as obstacles where replans mark them (``mover_block_horizon_s``)."""
        cfg = self.config
        discs = mover_discs(movers, self.mover_block_horizon_s, cfg)
        pts = centred_waypoints(traj, fields, cfg, discs)
        if pts is None:
            return traj
        try:
            cand = brake_safe(smooth_path(pts, fields, cfg, v_start_mps=max(float(traj.v_mps[0]), 0.0),
                                          footprint=reference_checker(fields, cfg)), fields, cfg)
        except _CANDIDATE_ERRORS:  # no smooth curve through the moved points: keep the reference
            return traj
        if len(cand) < 2 or not _reference_clear(cand, fields, (), None, cfg) or \
                not validity_checker(fields, cfg.robot).poses_free_exact(cand.xy, cand.psi_rad).all():
            return traj
        skip = cfg.supervisor.centre_ramp_m
        before, low_before = clearance_deficit(traj, fields, cfg, skip_m=skip, discs=discs)
        after, low_after = clearance_deficit(cand, fields, cfg, skip_m=skip, discs=discs)
        if after >= before or low_after < low_before - 0.005:
            return traj
        if movers and mover_conflicts(cand, 0, None, movers, cfg) is not None and \
                mover_conflicts(traj, 0, None, movers, cfg) is None:
            return traj  # the move would walk into a mover's predicted way
        return cand

    def _global_replan(self, t_s, robot: RobotState, fields: StaticFields, movers, reason: str) -> bool:
        m = self.m
        m.last_attempt_t_s = t_s
        self._event(t_s, "replan_start", f"global ({reason})")
        blocked = fields_with_movers(fields, movers, self.mover_block_horizon_s, self.config)
        start = (robot.x_m, robot.y_m)
        if not validity_checker(blocked).state_free(*start):
            # The robot stands inside a mover's marked disc (or an inflated border): plan
            # from the static map so the robot still gets a way out.
            blocked = fields
        problem = PlanProblem(fields=blocked, start_xy=start, goal_xy=self.goal_xy,
                              start_heading_rad=robot.psi_rad, movers=movers)
        t0 = time.perf_counter()
        try:
            result = self.plan_fn(problem, self.rng, self.config)
        except _CANDIDATE_ERRORS as exc:  # a planner's input complaint (start in obstacle) is a failed replan here
            result = PlanResult(False, np.zeros((0, 2)), time.perf_counter() - t0, reason=str(exc))
        m.plan = result
        traj = result.trajectory if result.success else None
        if traj is not None and robot.v_mps > 0.05:
            # Planners start from rest; the robot is moving: restart the profile at its speed.
            traj = _resmooth(traj.xy, fields, self.config, robot.v_mps) or traj
        if traj is None:
            m.global_failures += 1
            self._event(t_s, "replan_end", f"global failed: {result.reason or 'no trajectory'}")
            return False
        m.global_failures = 0
        self._adopt(traj, fields, movers)
        m.failures = 0
        m.previous_section_xy = None
        self._event(t_s, "replan_end", f"global ok ({result.planning_time_s:.3f} s)")
        return True

    def _local_replan(self, t_s, robot: RobotState, fields: StaticFields, movers, trig: Trigger) -> bool:
        m, sv = self.m, self.config.supervisor
        m.last_attempt_t_s = t_s
        self._event(t_s, "replan_start", f"local ({trig.kind})")
        t0 = time.perf_counter()
        ref, arc = m.reference, m.arc_m
        robot_xy = np.array([robot.x_m, robot.y_m])
        base_rejoin = float(arc[trig.last_index]) + sv.rejoin_ahead_m
        rejoins = sorted({int(min(np.searchsorted(arc, base_rejoin + k * sv.rejoin_ahead_m), len(arc) - 1))
                          for k in range(sv.local_candidates)})
        blocked = fields_with_movers(fields, movers, self.mover_block_horizon_s, self.config)
        sections: list[tuple[str, np.ndarray, int]] = []

        # (a) the method's planner inside a window around the affected section.
        for k, r in enumerate(rejoins):
            goal = ref.xy[r]
            lo = np.minimum(robot_xy, ref.xy[m.index:r + 1].min(axis=0)) - sv.local_window_margin_m
            hi = np.maximum(robot_xy, ref.xy[m.index:r + 1].max(axis=0)) + sv.local_window_margin_m
            window = crop_fields(blocked, lo, hi)
            if not validity_checker(window).points_free(np.array([robot_xy, goal])).all():
                continue
            problem = PlanProblem(fields=window, start_xy=(robot.x_m, robot.y_m), goal_xy=(float(goal[0]), float(goal[1])),
                                  start_heading_rad=robot.psi_rad, movers=movers)
            try:
                res = self.plan_fn(problem, self.rng, self.window_config)
            except _CANDIDATE_ERRORS:  # this window has no local plan; the other candidates remain
                continue
            if res.success and len(res.path_xy) >= 2:
                m.plan = res
                sections.append((f"window{k}", np.asarray(res.path_xy, float), r))

        # (b) the best eq. 11 rollouts, joined back to the path where they end.
        if self.local_plan_fn is not None:
            for name, sec, r in self._rollout_sections(robot, fields, movers, ref, arc):
                sections.append((name, sec, r))

        # (c) warm start: the previous solution, from where the robot is now.
        if m.previous_section_xy is not None and len(m.previous_section_xy) >= 2:
            prev = m.previous_section_xy
            ahead = _ahead_of(prev, robot_xy, robot.psi_rad)
            if len(ahead) >= 1:
                end = prev[-1]
                r = closest_sample(ref.x_m, ref.y_m, float(end[0]), float(end[1]))
                sections.append(("previous", np.vstack([robot_xy, ahead]), r))

        best, best_cost, best_sec, best_name = None, math.inf, None, ""
        n_extra = 0
        if trig.kind == "mover_ahead":
            # Yield in time: the same path, slowed so the movers have crossed when the robot gets there.
            slow = yield_by_timing(ref, arc, m.index, robot, movers, self.config)
            if slow is not None:
                n_extra += 1
                cost = joint_cost(slow, robot, fields, movers, self.config) + self._unresolved(slow, robot, movers)
                if cost < best_cost:
                    best, best_cost, best_sec, best_name = slow, cost, None, "slow down"
            # Yield in place: stop short of the crossing until it clears.
            n_extra += 1
            stop = yield_stop_arc(ref, arc, m.index, trig.first_index, movers, self.config)
            if stop is not None:
                cost = joint_cost(ref, robot, fields, movers, self.config, stop_arc_m=stop)
                if cost < best_cost:
                    best, best_cost, best_sec, best_name = ref, cost, None, "yield"
                    yield_arc = stop
        for name, sec, r in sections:
            traj = self._join(sec, r, robot, fields)
            if traj is None or not _reference_clear(traj, fields, movers, robot, self.config):
                continue
            cost = joint_cost(traj, robot, fields, movers, self.config) + self._unresolved(traj, robot, movers)
            if cost < best_cost:
                best, best_cost, best_sec, best_name = traj, cost, sec, name
        dt = time.perf_counter() - t0
        n = len(sections) + n_extra
        if best is None:
            self._event(t_s, "replan_end", f"local failed ({n} candidates, {dt:.3f} s)")
            return False
        m.failures = 0
        if best_name == "yield":
            # Keep the path, slow down to stop short of the crossing until it clears.
            m.yield_stop_arc_m = yield_arc
        elif best_name == "slow down":
            self._adopt(best, fields, centre=False)
        else:
            self._adopt(best, fields, movers)
            m.previous_section_xy = best_sec
        self._event(t_s, "replan_end", f"local ok ({best_name}, J={best_cost:.2f}, {n} candidates, {dt:.3f} s)")
        return True

    def _unresolved(self, candidate: Trajectory, robot: RobotState, movers) -> float:
        """Extra eq. 12 cost of a candidate along which a mover would trigger again at once:
        any candidate that resolves the conflict beats every one that does not."""
        if movers and mover_conflicts(candidate, 0, robot, movers, self.config) is not None:
            return _UNRESOLVED_COST
        return 0.0

    def _rollout_sections(self, robot: RobotState, fields, movers, ref: Trajectory, arc: np.ndarray):
        """Sections from the two best valid rollouts of the velocity-space planner (eq. 11)."""
        m = self.m
        target = ref.xy[int(min(np.searchsorted(arc, arc[m.index] + self.config.supervisor.lookahead_m), len(arc) - 1))]
        try:
            lp = self.local_plan_fn((robot.x_m, robot.y_m, robot.psi_rad), robot.v_mps, robot.w_radps, fields,
                                    self.config, target_xy=tuple(target), reference_xy=ref.xy,
                                    reference_psi=ref.psi_rad, movers=movers)
        except _CANDIDATE_ERRORS:  # no rollout candidates this time; the other candidates remain
            return []
        m.local = lp
        scores = np.where(np.asarray(lp.valid), np.asarray(lp.scores, float), -np.inf)
        order = np.argsort(-scores)[:2]
        out = []
        for j in order:
            if not np.isfinite(scores[j]):
                continue
            roll = np.asarray(lp.rollouts[j])[:, :2]
            end = roll[-1]
            k = closest_sample(ref.x_m, ref.y_m, float(end[0]), float(end[1]))
            r = int(min(np.searchsorted(arc, arc[k] + self.config.supervisor.rejoin_ahead_m), len(arc) - 1))
            if r <= m.index:
                continue
            out.append((f"rollout{int(j)}", np.vstack([[robot.x_m, robot.y_m], roll[:: max(len(roll) // 4, 1)], end]), r))
        return out

    def _join(self, section_xy: np.ndarray, rejoin_index: int, robot: RobotState, fields) -> Trajectory | None:
        """Section + lead-in + remaining path after the rejoin point, B-spline smoothed as one."""
        ref = self.m.reference
        tail = ref.xy[rejoin_index:]
        step = max(int(round(_JOIN_SPACING_M / max(np.mean(np.diff(self.m.arc_m)), 1e-6))), 1)
        tail = np.vstack([tail[::step], ref.xy[-1:]])
        start = np.array([robot.x_m, robot.y_m])
        lead = start + _LEAD_IN_M * np.array([math.cos(robot.psi_rad), math.sin(robot.psi_rad)])
        pts = [start]
        free = validity_checker(fields)
        if free.state_free(lead[0], lead[1]) and free.segments_free(start, lead)[0]:
            pts.append(lead)
        sec = np.asarray(section_xy, float)
        # Drop section points behind the lead-in.
        sec = sec[np.hypot(*(sec - start).T) > _LEAD_IN_M + 1e-6] if len(pts) == 2 else sec[1:]
        waypoints = np.vstack([np.asarray(pts), sec, tail])
        ahead = _drop_start(waypoints)  # the robot's own spot may lie inside the inflation
        if len(ahead) >= 2 and not free.polyline_free(ahead):
            return None
        return _resmooth(waypoints, fields, self.config, robot.v_mps)


# --- triggers ---------------------------------------------------------------------------


def detect_trigger(reference: Trajectory, arc_m: np.ndarray, index: int, planned_clearance_m: np.ndarray,
                   robot: RobotState, fields: StaticFields, movers, e_y: float, e_psi: float,
                   config: Config, stop_arc_m: float | None = None) -> Trigger | None:
    """The first trigger that holds now, or None (see the module docstring).

    ``stop_arc_m``: the robot is yielding and will stop there; movers are judged against
    that plan (the robot waits at the stop point), not against full speed.
    """
    sv = config.supervisor
    inflation = config.map.inflation_radius_m
    j = int(np.searchsorted(arc_m, arc_m[index] + sv.lookahead_m)) + 1
    sl = slice(index, min(j, len(arc_m)))
    xy = reference.xy[sl]
    now = fields.clearance_at(xy)
    blocked = now <= inflation + 1e-9
    if blocked.any():
        k = np.flatnonzero(blocked)
        return Trigger("obstacle_ahead", index + int(k[0]), index + int(k[-1]),
                       f"blocked {arc_m[index + k[0]] - arc_m[index]:.2f} m ahead")
    narrowed = (planned_clearance_m[sl] - now > sv.gap_narrowing_m) & (now < config.local_planner.min_safety_m)
    if narrowed.any():
        k = np.flatnonzero(narrowed)
        return Trigger("gap_narrowing", index + int(k[0]), index + int(k[-1]),
                       f"clearance {now[k].min():.2f} m, planned {planned_clearance_m[sl][k].min():.2f} m")
    if movers:
        hit = mover_conflicts(reference, index, robot, movers, config, stop_arc_m=stop_arc_m, arc_m=arc_m)
        if hit is not None:
            first, last, gap = hit
            return Trigger("mover_ahead", first, last, f"predicted gap {gap:.2f} m")
    predicted = e_y + robot.v_mps * math.sin(e_psi) * 0.5
    if abs(predicted) > sv.tracking_error_trigger_m:
        return Trigger("tracking_error", index, index, f"predicted e_y {predicted:+.2f} m")
    return None


def mover_conflicts(reference: Trajectory, index: int, robot: RobotState, movers, config: Config,
                    stop_arc_m: float | None = None, arc_m: np.ndarray | None = None):
    """(first, last, gap_m) of reference indices where a predicted mover meets the robot, else None.

    The robot is predicted along the reference's own timing from where it is now; each
    mover at constant velocity; the gap is mover surface to the robot's circumscribed disc.
    """
    sv = config.supervisor
    n = max(int(round(config.local_planner.horizon_s / sv.prediction_dt_s)), 1)
    tau = np.arange(n + 1) * sv.prediction_dt_s
    t_ref = reference.t_s[index] + tau
    if stop_arc_m is not None:
        arc_m = reference.arc_m if arc_m is None else arc_m
        k = int(min(np.searchsorted(arc_m, stop_arc_m), len(arc_m) - 1))
        t_ref = np.minimum(t_ref, max(reference.t_s[k], reference.t_s[index]))
    rx = np.interp(t_ref, reference.t_s, reference.x_m)
    ry = np.interp(t_ref, reference.t_s, reference.y_m)
    pos = np.array([m.position_xy for m in movers], float)
    vel = np.array([m.velocity_xy for m in movers], float)
    rad = np.array([m.radius_m for m in movers], float)
    mx = pos[:, 0, None] + vel[:, 0, None] * tau[None, :]
    my = pos[:, 1, None] + vel[:, 1, None] * tau[None, :]
    gap = np.hypot(mx - rx[None, :], my - ry[None, :]) - rad[:, None] - robot_radius_m(config)
    bad = gap < sv.mover_safety_m
    if not bad.any():
        return None
    steps = np.flatnonzero(bad.any(axis=0))
    near = [closest_sample(reference.x_m, reference.y_m, float(rx[s]), float(ry[s]), index)
            for s in (steps[0], steps[-1])]
    return max(min(near), index), max(near), float(gap.min())


def yield_stop_arc(reference: Trajectory, arc_m: np.ndarray, index: int, conflict_index: int, movers,
                   config: Config) -> float | None:
    """Arc length at which to wait for movers to cross: short of every sample their
    predicted discs (over the horizon, plus the footprint and the safety distance)
    sweep, or None if the robot cannot stop before it (then yielding is no option).
    """
    sv = config.supervisor
    tau = np.arange(0.0, config.local_planner.horizon_s + 1e-9, sv.prediction_dt_s)
    lo = index
    hi = int(min(np.searchsorted(arc_m, arc_m[index] + sv.lookahead_m + 2.0), len(arc_m)))
    xy = reference.xy[lo:hi]
    reach = robot_radius_m(config) + sv.mover_safety_m
    swept = np.zeros(len(xy), bool)
    for mv in movers:
        p = np.asarray(mv.position_xy) + np.outer(tau, mv.velocity_xy)
        d = np.min(np.hypot(xy[:, None, 0] - p[None, :, 0], xy[:, None, 1] - p[None, :, 1]), axis=1)
        swept |= d < mv.radius_m + reach
    if not swept.any():
        return None
    first = lo + int(np.argmax(swept))
    stop = float(arc_m[first]) - 0.1
    if stop <= float(arc_m[index]):
        return None
    return stop


def yield_by_timing(reference: Trajectory, arc_m: np.ndarray, index: int, robot: RobotState, movers,
                    config: Config) -> Trajectory | None:
    """The reference from the robot on, slowed so that it reaches the movers' crossing after they left it.

    Each mover is predicted at constant velocity over ``supervisor.yield_horizon_s``; the
    crossing is the stretch of the path that a predicted disc comes within the robot's
    circumradius plus ``mover_safety_m`` of (as the mover_ahead trigger measures), and
    it is clear from the last moment any disc is that close. Before the crossing the
    speed is capped by the highest constant value that arrives there no earlier (found
    by bisection on the re-timed profile); from there on the path's own profile
    resumes. None when slowing cannot help: the robot is already in the crossing, or it
    does not clear within the horizon (a mover coming along the path; then the stop
    yield or a detour), or the unslowed reference already arrives late enough.
    """
    sv, rb = config.supervisor, config.robot
    dt = sv.prediction_dt_s
    tau = np.arange(0.0, sv.yield_horizon_s + 1e-9, dt)
    hi = int(min(np.searchsorted(arc_m, arc_m[index] + sv.lookahead_m + 2.0), len(arc_m)))
    xy = reference.xy[index:hi]
    reach = robot_radius_m(config) + sv.mover_safety_m
    blocked = np.zeros((len(xy), len(tau)), bool)
    for mv in movers:
        p = np.asarray(mv.position_xy) + np.outer(tau, mv.velocity_xy)
        d = np.hypot(xy[:, None, 0] - p[None, :, 0], xy[:, None, 1] - p[None, :, 1])
        blocked |= d < mv.radius_m + reach
    rows = blocked.any(axis=1)
    busy = blocked.any(axis=0)
    if not rows.any() or rows[0] or busy[-1]:
        return None
    first = int(np.argmax(rows))
    t_clear = float(tau[np.flatnonzero(busy)[-1]]) + dt
    tail = Trajectory.from_array(reference.as_array()[index:])
    s = arc_m[index:] - arc_m[index]
    before = s < s[first]
    v0 = max(float(robot.v_mps), 0.0)
    # The robot brakes to the cap at a_max; it cannot be there at once.
    braking = np.sqrt(np.maximum(v0**2 - 2.0 * rb.a_max_mps2 * s, 0.0))

    # The reference's own speeds stay upper limits (narrow passages, curves), as far as
    # the robot, perhaps faster now than planned, can brake to them.
    own = np.maximum(tail.v_mps, braking)

    def arrival(cap: float) -> tuple[float, Trajectory]:
        cand = retimed(tail, config, np.minimum(np.where(before, np.maximum(cap, braking), np.inf), own), v0)
        return float(cand.t_s[first] - cand.t_s[0]), cand

    t_fast, _ = arrival(rb.v_max_mps)
    if t_fast >= t_clear:
        return None
    lo, hi_v = 0.02, rb.v_max_mps
    t_slow, best = arrival(lo)
    if t_slow < t_clear:
        return None
    for _ in range(12):
        mid = 0.5 * (lo + hi_v)
        t_mid, cand = arrival(mid)
        if t_mid >= t_clear:
            lo, best = mid, cand
        else:
            hi_v = mid
    return best


def mover_discs(movers, horizon_s: float, config: Config) -> np.ndarray:
    """(K, 3) x, y, radius of each mover's disc along its prediction over ``horizon_s``
    (the positions replans mark as occupied, ``fields_with_movers``)."""
    steps = np.arange(0.0, horizon_s + 1e-9, max(config.risk.prediction_step_s, 0.05)) if horizon_s > 0 else np.zeros(1)
    rows = [np.column_stack([mv.position_xy[0] + steps * mv.velocity_xy[0],
                             mv.position_xy[1] + steps * mv.velocity_xy[1],
                             np.full(len(steps), mv.radius_m)]) for mv in movers]
    return np.vstack(rows) if rows else np.zeros((0, 3))


# --- fields helpers -------------------------------------------------------------------------


def crop_fields(fields: StaticFields, lo_xy, hi_xy) -> StaticFields:
    """The fields inside a world box (cells outside count as off the map = blocked)."""
    g = fields.grid
    lo = np.maximum(g.world_to_cell(np.asarray(lo_xy, float)), 0)
    hi = np.minimum(g.world_to_cell(np.asarray(hi_xy, float)) + 1, (g.width, g.height))
    c0, r0 = int(lo[0]), int(lo[1])
    c1, r1 = int(max(hi[0], c0 + 2)), int(max(hi[1], r0 + 2))
    c1, r1 = min(c1, g.width), min(r1, g.height)
    sl = (slice(r0, r1), slice(c0, c1))
    origin = (g.origin_xy[0] + c0 * g.resolution_m, g.origin_xy[1] + r0 * g.resolution_m)
    sub = OccupancyGrid(g.occupied[sl], g.resolution_m, origin)
    return StaticFields(grid=sub, inflated=fields.inflated[sl].copy(), clearance_m=fields.clearance_m[sl].copy(),
                        occupancy_risk=fields.occupancy_risk[sl].copy(), passage_risk=fields.passage_risk[sl].copy(),
                        inflation_radius_m=fields.inflation_radius_m)


def fields_with_movers(fields: StaticFields, movers, horizon_s: float, config: Config) -> StaticFields:
    """Static fields with each mover's disc marked occupied along its prediction over ``horizon_s``.

    Only the cells near the movers are touched (a window per mover), so this is cheap on
    large maps. Clearance becomes the distance to the nearer of wall and disc.
    """
    if not movers:
        return fields
    g = fields.grid
    res = g.resolution_m
    inflation = fields.inflation_radius_m
    steps = np.arange(0.0, horizon_s + 1e-9, max(config.risk.prediction_step_s, 0.05)) if horizon_s > 0 else np.zeros(1)
    occ = g.occupied.copy()
    inflated = fields.inflated.copy()
    clearance = fields.clearance_m.copy()
    occupancy = fields.occupancy_risk.copy()
    passage = fields.passage_risk.copy()
    reach = inflation + config.risk.occupancy_decay_m * 3
    for mv in movers:
        p = np.asarray(mv.position_xy) + np.outer(steps, mv.velocity_xy)
        lo = g.world_to_cell(p.min(axis=0) - mv.radius_m - reach)
        hi = g.world_to_cell(p.max(axis=0) + mv.radius_m + reach) + 1
        c0, r0 = max(int(lo[0]), 0), max(int(lo[1]), 0)
        c1, r1 = min(int(hi[0]), g.width), min(int(hi[1]), g.height)
        if c0 >= c1 or r0 >= r1:
            continue
        xs = g.origin_xy[0] + (np.arange(c0, c1) + 0.5) * res
        ys = g.origin_xy[1] + (np.arange(r0, r1) + 0.5) * res
        d = np.min(np.hypot(xs[None, None, :] - p[:, 0, None, None], ys[None, :, None] - p[:, 1, None, None]), axis=0)
        d = np.maximum(d - mv.radius_m, 0.0)
        sl = (slice(r0, r1), slice(c0, c1))
        occ[sl] |= d <= 0.0
        clearance[sl] = np.minimum(clearance[sl], d)
        inflated[sl] |= d <= inflation + 1e-9
        occupancy[sl] = np.maximum(occupancy[sl], np.where(d <= inflation, 1.0,
                                                           np.exp(-np.maximum(d - inflation, 0) / config.risk.occupancy_decay_m)))
        passage[sl] = np.where(inflated[sl], 1.0, passage[sl])
    return StaticFields(grid=OccupancyGrid(occ, res, g.origin_xy), inflated=inflated, clearance_m=clearance,
                        occupancy_risk=occupancy, passage_risk=passage, inflation_radius_m=inflation)


# --- eq. 12 ---------------------------------------------------------------------------------


def joint_cost(candidate: Trajectory, robot: RobotState, fields: StaticFields, movers, config: Config,
               stop_arc_m: float | None = None) -> float:
    """Eq. 12 for one candidate reference: sum over N_p predicted steps of J_g + xi e'Qe + nu du'Rdu.

    The robot is predicted tracking the candidate with the tracker's law (feedforward
    plus the nominal gains) on the unicycle model. J_g^tau is eq. 10's integrand at the
    predicted point: alpha * step length + beta * Phi_t (static risk plus each mover's
    risk at its position predicted for tau) + gamma * |kappa| + zeta / (clearance + eps).
    The arc length of the candidate left after the horizon enters as alpha * length, so
    short predictions do not favour long detours. Infeasible predictions cost inf.
    ``stop_arc_m`` evaluates yielding: the same path with the speed capped so that the
    robot stops at that arc length (the error to the reference speed is then paid in e_v).
    """
    sv, gp, tr, rb, rk = config.supervisor, config.global_planner, config.tracker, config.robot, config.risk
    dt = sv.prediction_dt_s
    x, y, psi, v = robot.x_m, robot.y_m, robot.psi_rad, max(robot.v_mps, 0.0)
    w_prev, v_prev = robot.w_radps, v
    static_phi = fields.static_risk(rk)
    pos = np.array([m.position_xy for m in movers], float).reshape(-1, 2)
    vel = np.array([m.velocity_xy for m in movers], float).reshape(-1, 2)
    rad = np.array([m.radius_m for m in movers], float)
    r_robot = robot_radius_m(config)
    idx = 0
    total = 0.0
    arc = candidate.arc_m
    for k in range(1, sv.prediction_steps + 1):
        idx = closest_sample(candidate.x_m, candidate.y_m, x, y, idx)
        pr = candidate.psi_rad[idx]
        c, s = math.cos(pr), math.sin(pr)
        e_y = -s * (x - candidate.x_m[idx]) + c * (y - candidate.y_m[idx])
        e_psi = wrap_angle(psi - pr)
        v_ref, kappa = float(candidate.v_mps[idx]), float(candidate.kappa_1pm[idx])
        e_v = v - v_ref
        v_cmd = float(np.clip(v_ref - tr.k_v * e_v, 0.0, rb.v_max_mps))
        w_cmd = float(np.clip(v_ref * kappa - tr.k_y * max(v_ref, 0.1) * e_y - tr.k_psi * e_psi, -rb.w_max_radps, rb.w_max_radps))
        if stop_arc_m is not None:
            v_cmd = min(v_cmd, math.sqrt(2.0 * rb.a_max_mps2 * max(stop_arc_m - arc[idx], 0.0)))
        v_cmd = float(np.clip(v_cmd, v - rb.a_max_mps2 * dt, v + rb.a_max_mps2 * dt))
        nx, ny = x + v_cmd * math.cos(psi) * dt, y + v_cmd * math.sin(psi) * dt
        psi += w_cmd * dt
        step_len = math.hypot(nx - x, ny - y)
        x, y, v = nx, ny, v_cmd
        p = np.array([x, y])
        clear = float(fields.clearance_at(p))
        if clear <= fields.inflation_radius_m * 0.5:
            return math.inf
        phi = float(fields.grid.lookup(static_phi, p, outside=rk.lambda1))
        if len(pos):
            mp = pos + vel * (k * dt)
            dist = np.hypot(*(mp - p).T)
            if np.any(dist - rad - r_robot < sv.mover_stop_margin_m):
                return math.inf
            sigma = rad + rk.mover_sigma_m + rk.mover_sigma_growth_mps * k * dt
            phi += rk.lambda2 * float(np.max(np.exp(-dist**2 / (2 * sigma**2))))
        free = max(clear - fields.inflation_radius_m, 0.0)
        j_g = gp.alpha * step_len + gp.beta * phi * step_len + gp.gamma * abs(kappa) * step_len + gp.zeta / (free + gp.epsilon_m) * step_len
        e_q = tr.q1 * e_y**2 + tr.q2 * e_psi**2 + tr.q3 * e_v**2
        du_r = tr.r1 * (w_cmd - w_prev) ** 2 + tr.r2 * ((v_cmd - v_prev) / dt * dt) ** 2
        total += j_g + sv.xi * e_q + sv.nu * du_r
        w_prev, v_prev = w_cmd, v_cmd
    idx = closest_sample(candidate.x_m, candidate.y_m, x, y, idx)
    return total + gp.alpha * float(arc[-1] - arc[idx])


# --- candidate references ---------------------------------------------------------------


def _drop_start(pts: np.ndarray) -> np.ndarray:
    """The polyline from the point _FREE_START_M along it (the robot's own spot is exempt)."""
    seg = np.hypot(*np.diff(pts, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    if arc[-1] <= _FREE_START_M:
        return pts[-1:]
    k = int(np.searchsorted(arc, _FREE_START_M))
    t = (_FREE_START_M - arc[k - 1]) / max(seg[k - 1], 1e-12)
    first = pts[k - 1] + t * (pts[k] - pts[k - 1])
    return np.vstack([first, pts[k:]])


def _ahead_of(points: np.ndarray, xy: np.ndarray, psi: float) -> np.ndarray:
    """The points lying ahead of the pose (positive along the heading, beyond the lead-in)."""
    d = points - xy
    along = d[:, 0] * math.cos(psi) + d[:, 1] * math.sin(psi)
    return points[along > _LEAD_IN_M]


def _resmooth(waypoints: np.ndarray, fields: StaticFields, config: Config, v_start: float) -> Trajectory | None:
    try:
        traj = brake_safe(smooth_path(waypoints, fields, config, v_start_mps=max(float(v_start), 0.0)), fields, config)
    except _CANDIDATE_ERRORS:  # degenerate joined waypoints: this candidate drops out
        return None
    if len(traj) < 2 or not _reference_clear(traj, fields, (), None, config):
        return None
    return traj


def _reference_clear(traj: Trajectory, fields: StaticFields, movers, robot: RobotState, config: Config) -> bool:
    """A candidate must be free of inflated obstacles past its first half metre.

    The start may sit inside the inflation (the robot was pushed close to a wall); mover
    conflicts are judged by the eq. 12 prediction, which rejects contacts.
    """
    arc = traj.arc_m
    return bool(validity_checker(fields).points_free(traj.xy[arc > _FREE_START_M]).all())
