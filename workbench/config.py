"""The parameter tree: one frozen dataclass per section, the paper's values as defaults.

Every tunable number of the project lives here, declared once with its default and its
allowed range (``bounded(default, lo, hi)``). The same tree is read from and written to
TOML, so a file exported from the browser works with every CLI command::

    cfg = load_config("tuned.toml")            # defaults for everything not in the file
    cfg = with_value(cfg, "risk.lambda1", 2.0)  # a validated copy with one value changed
    text = to_toml(cfg)

Section names follow the paper (Tables 3, 4, 5; eq. 3-12). Units are part of field names.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, get_type_hints

from workbench.errors import InputError
from workbench.fileio import parse_toml_text, read_toml


def bounded(default, lo=None, hi=None, doc: str = ""):
    """A dataclass field with an inclusive allowed range, checked on every load."""
    if isinstance(default, (list, tuple)):
        return field(default_factory=lambda: tuple(default), metadata={"lo": lo, "hi": hi, "doc": doc})
    return field(default=default, metadata={"lo": lo, "hi": hi, "doc": doc})


@dataclass(frozen=True)
class RobotConfig:
    """Table 5 platform. A different robot is one section away."""

    length_m: float = bounded(0.82, 0.05, 10.0, "footprint along the heading")
    width_m: float = bounded(0.58, 0.05, 10.0, "footprint across the heading")
    mass_kg: float = bounded(38.0, 0.1, 5000.0)
    v_max_mps: float = bounded(1.2, 0.01, 20.0, "maximum linear velocity (Table 4)")
    w_max_radps: float = bounded(1.5, 0.01, 20.0, "maximum angular velocity (Table 4)")
    a_max_mps2: float = bounded(1.0, 0.01, 50.0, "linear acceleration limit")
    alpha_max_radps2: float = bounded(3.0, 0.01, 100.0, "angular acceleration limit")
    actuator_tau_s: float = bounded(0.1, 0.0, 2.0, "first-order actuator lag time constant")
    friction_mu: float = bounded(0.8, 0.01, 5.0, "tyre-ground friction; traction force ~ mu*m*g")


@dataclass(frozen=True)
class MapConfig:
    inflation_radius_m: float = bounded(0.35, 0.0, 5.0, "obstacle safety inflation (Table 3)")


@dataclass(frozen=True)
class RiskConfig:
    """Eq. 8: Phi = lambda1*O + lambda2*D + lambda3*S."""

    lambda1: float = bounded(1.0, 0.0, 100.0, "weight of static occupancy risk O")
    lambda2: float = bounded(1.0, 0.0, 100.0, "weight of dynamic (mover) risk D")
    lambda3: float = bounded(0.5, 0.0, 100.0, "weight of passage difficulty S")
    occupancy_decay_m: float = bounded(0.6, 0.01, 10.0, "O falls off as exp(-clearance/decay)")
    prediction_horizon_s: float = bounded(2.0, 0.0, 20.0, "how far ahead movers are predicted")
    prediction_step_s: float = bounded(0.25, 0.01, 5.0, "time step of mover prediction")
    mover_sigma_m: float = bounded(0.3, 0.01, 5.0, "spread of a mover's risk at look-ahead 0")
    mover_sigma_growth_mps: float = bounded(0.25, 0.0, 5.0, "spread growth per second of look-ahead")
    narrow_passage_width_m: float = bounded(1.4, 0.0, 20.0, "passages narrower than this cost more")
    boundary_band_m: float = bounded(1.0, 0.01, 20.0, "S rises inside this band next to obstacles")


@dataclass(frozen=True)
class GlobalPlannerConfig:
    """Eq. 9-10 and Table 3."""

    eta: float = bounded(0.7, 0.0, 1.0, "guided-sampling weight of eq. 9 (the paper gives no value; 0.7 measured best)")
    guide_sigma_m: float = bounded(1.5, 0.01, 50.0, "std-dev of the Gaussian around the guide path")
    goal_bias: float = bounded(0.18, 0.0, 1.0, "Table 3")
    max_nodes: int = bounded(2500, 2, 1_000_000, "Table 3")
    rewire_radius_m: float = bounded(1.2, 0.01, 100.0, "Table 3")
    step_m: float = bounded(1.5, 0.01, 100.0, "steering distance per extension")
    goal_tolerance_m: float = bounded(0.5, 0.0, 10.0, "a node this close to the goal connects to it")
    alpha: float = bounded(1.0, 0.0, 100.0, "eq. 10 length weight")
    beta: float = bounded(0.1, 0.0, 100.0, "eq. 10 risk weight (per metre of path); larger trades length for distance from risk")
    gamma: float = bounded(0.3, 0.0, 100.0, "eq. 10 curvature weight")
    zeta: float = bounded(0.05, 0.0, 100.0, "eq. 10 clearance weight")
    epsilon_m: float = bounded(0.05, 1e-6, 10.0, "eq. 10 denominator guard")
    guide_cell_m: float = bounded(0.3, 0.05, 10.0, "cell size of the coarse grid search used as first guide")
    length_bound_cell_m: float = bounded(0.6, 0.05, 10.0, "block size of the pooled coarse grid on which the length bound first places the shortest free route (a full-resolution search in the band around it finds it exactly; where that band misses, the guide's blocks place it): blocks twice the guide's cost a quarter of its search")
    corridor_half_width_m: float = bounded(1.5, 0.1, 100.0, "when the coarse guide finds no passage, the full-resolution guide is searched this far around the pooled coarse path (a band costs a fraction of a whole-map search)")
    max_iterations: int = bounded(30_000, 1, 10_000_000, "sampling iterations of one tree search at most (with max_nodes and converge_iterations, counts bound the work, so a seed gives the same plan on any machine)")
    reroute_attempts: int = bounded(2, 0, 20, "plans again, this many times at most, around the spot where no smoothed curve of the last plan's path was valid (blocked for planning only), or through it again where it is the only way on; a randomized planner also searches the same map once more before the first block (0: no second plan at all)")
    safety_time_limit_s: float = bounded(30.0, 0.1, 3600.0, "wall-clock safety net of one plan, far above what the count bounds allow; reaching it is reported as a failure of its own, never the normal end of a search")
    preferred_clearance_m: float = bounded(0.55, 0.0, 10.0, "clearance below which the margin penalty applies (Table 3 safety distance plus rounding)")
    margin_penalty: float = bounded(8.0, 0.0, 1e4, "extra cost per metre driven closer than preferred_clearance_m (a trade of path length against clearance)")
    ring_penalty: float = bounded(200.0, 0.0, 1e6, "extra cost per metre on the cells touching inflated obstacles")
    converge_iterations: int = bounded(30, 1, 1_000_000, "stop after this many iterations without improving the best cost (the refinement pulls the path taut after the search, so a tree's late sub-percent gains rarely survive it)")
    converge_tolerance: float = bounded(0.005, 0.0, 1.0, "relative improvement of the best cost that counts as progress")
    shortcut_window: int = bounded(16, 2, 10_000, "waypoints ahead tried by each shortcut step of the final pass")
    length_bound_routes: int = bounded(6, 1, 50, "routes the length bound tries at most: the shortest free route, then, each time the footprint cannot drive the last one, the next shortest with that spot blocked (counts, not time: each try is one corridor search)")
    detour_budget: float = bounded(1.08, 1.0, 100.0, "the first guide takes the cheapest route (eq. 10) unless it is longer than this times the cheapest route in the shortest route's corridor; then it takes that one (a length bound on the cost's trade of length for clearance)")


@dataclass(frozen=True)
class SmoothingConfig:
    """Cubic B-spline and velocity profile."""

    sample_spacing_m: float = bounded(0.05, 0.005, 5.0, "arc-length spacing of reference samples")
    a_lat_max_mps2: float = bounded(0.8, 0.01, 50.0, "lateral acceleration limit of the profile")
    max_repair_rounds: int = bounded(8, 0, 100, "rounds of corner-cut repair")
    max_corner_radius_m: float = bounded(1.5, 0.01, 50.0, "largest control-point offset used to round a corner")
    keep_clearance_m: float = bounded(0.55, 0.0, 10.0, "the curve may not come closer to obstacles than its waypoint polyline does, up to this clearance")
    repair_shrink: float = bounded(0.4, 0.01, 0.99, "factor applied to a colliding corner's offset per repair round")
    turn_rate_share: float = bounded(0.8, 0.05, 1.0, "share of w_max the profile's turn rate v*kappa may use (the rest is the tracker's headroom for feedback)")
    turn_accel_share: float = bounded(0.5, 0.0, 1.0, "share of alpha_max the profile's turn-rate change v^2*dkappa/ds may use (0 = no limit)")


@dataclass(frozen=True)
class LocalPlannerConfig:
    """Eq. 11 and Table 3."""

    a: float = bounded(0.2, 0.0, 100.0, "heading term H")
    b: float = bounded(0.1, 0.0, 100.0, "velocity term V")
    c: float = bounded(0.3, 0.0, 100.0, "clearance term D")
    d: float = bounded(0.4, 0.0, 100.0, "tracking consistency term T")
    horizon_s: float = bounded(2.0, 0.1, 20.0, "Table 3")
    rollout_dt_s: float = bounded(0.1, 0.01, 1.0)
    v_samples: int = bounded(7, 1, 101, "Table 3")
    w_samples: int = bounded(9, 1, 101, "Table 3")
    min_safety_m: float = bounded(0.45, 0.0, 10.0, "Table 3")
    clearance_cap_m: float = bounded(1.5, 0.01, 100.0, "clearance beyond this scores the same in D (no weaving away from far obstacles)")
    lookahead_m: float = bounded(2.0, 0.0, 100.0, "distance ahead on the reference of the heading target H")


@dataclass(frozen=True)
class TrackerConfig:
    """Eq. 3 gains, their bounds Omega (the PSO ranges), the observer and eq. 4 weights."""

    k_y: float = bounded(1.2, 0.0, 100.0)
    k_psi: float = bounded(2.0, 0.0, 100.0)
    k_v: float = bounded(1.0, 0.0, 100.0)
    du_weight: float = bounded(0.1, 0.0, 100.0, "control-increment weight tuned by PSO")
    k_y_range: tuple[float, float] = bounded((0.2, 3.5), 0.0, 100.0)
    k_psi_range: tuple[float, float] = bounded((0.5, 4.5), 0.0, 100.0)
    k_v_range: tuple[float, float] = bounded((0.1, 2.5), 0.0, 100.0)
    du_weight_range: tuple[float, float] = bounded((0.0, 1.0), 0.0, 100.0)
    observer_gain: float = bounded(0.05, 0.0, 1.0, "disturbance observer update gain per period (heading and speed channels)")
    q1: float = bounded(10.0, 0.0, 1e6, "eq. 4 weight of e_y^2")
    q2: float = bounded(2.0, 0.0, 1e6, "eq. 4 weight of e_psi^2")
    q3: float = bounded(1.0, 0.0, 1e6, "eq. 4 weight of e_v^2")
    r1: float = bounded(0.1, 0.0, 1e6, "eq. 4 weight of d(delta)^2")
    r2: float = bounded(0.1, 0.0, 1e6, "eq. 4 weight of d(a)^2")
    observer_gain_y: float = bounded(0.005, 0.0, 1.0, "observer gain of the lateral channel (its estimate steers via heading, so it sees noise amplified)")
    observer_limit: float = bounded(0.5, 0.0, 10.0, "cap on |d_hat| per channel as a fraction of what the robot's limits change in one period")
    jump_threshold_m: float = bounded(0.1, 0.001, 100.0, "a lateral residual above this in one period is a reference jump, not a disturbance")
    heading_jumps: bool = bounded(True, doc="adaptive law: a heading residual above heading_jump_threshold_rad is a reference jump too (a kink in the path), absorbed as a lateral jump is; false: only the lateral residual detects jumps")
    heading_jump_threshold_rad: float = bounded(0.1, 0.001, 3.2, "a heading residual above this in one period (the reference turns at a kink faster than any yaw rate explains) is a reference jump, not a disturbance")
    jump_limit_fraction: float = bounded(0.7, 0.05, 1.0, "share of the robot's w_max and alpha_max the hand-over of an absorbed jump (its turn and lane change) may use")
    jump_limit_fraction_range: tuple[float, float] = bounded((0.2, 1.0), 0.05, 1.0, "PSO range of jump_limit_fraction (adaptive law only)")
    observer_gain_range: tuple[float, float] = bounded((0.0, 0.3), 0.0, 1.0, "PSO range of observer_gain (adaptive law only)")
    observer_gain_y_range: tuple[float, float] = bounded((0.0, 0.02), 0.0, 1.0, "PSO range of observer_gain_y (adaptive law only)")
    lookahead_s: float = bounded(0.1, 0.0, 5.0, "feedforward reads the reference this far ahead (leads the actuator lag)")
    jump_handover: bool = bounded(True, doc="adaptive law: a detected reference jump is handed over along a planned turn and lane change (false: the feedback meets the full jump, as the fixed law does; the jump still bypasses the observer)")
    observer_deadzone_sigma: float = bounded(2.0, 0.0, 100.0, "adaptive law: the observer's estimate is applied only beyond this many std-devs of what the sensor noise alone (disturbance.pose_noise_*, velocity_noise) makes it wander; 0 applies it all")


@dataclass(frozen=True)
class FuzzyConfig:
    """Table 2 scheduler: input normalisation and the per-channel scale Lambda of eq. 6."""

    scheduling: bool = bounded(False, doc="adaptive law: correct the gains online by eq. 6. Off by default, as the evidence has it (tuned/README.md): the correction changed the mean tracking error by under 0.2 % on the held-out reference family and on `jump`, by under 1 % in the closed-loop halls, and made it 4 % worse on random-nav; the hand-over and the observer do not need it")
    e_scale: float = bounded(0.3, 1e-6, 100.0, "error magnitude mapped to e_n = 1")
    ec_scale: float = bounded(1.0, 1e-6, 100.0, "error rate mapped to ec_n = 1")
    lambda_y: float = bounded(0.05, 0.0, 10.0)
    lambda_psi: float = bounded(0.05, 0.0, 10.0)
    lambda_v: float = bounded(0.02, 0.0, 10.0)
    gain_leak: float = bounded(0.02, 0.0, 1.0, "fraction of K - K_nominal removed per period (keeps K_tilde of eq. 7 bounded)")
    rate_filter_s: float = bounded(0.1, 0.0, 10.0, "low-pass time constant of the error rate ec (sensor noise)")
    per_channel: bool = bounded(False, doc="false: one Delta lambda from the lateral error, scaled per gain by Lambda (eq. 6); true: one inference per error channel")
    certified_band: bool = bounded(True, doc="shrink the band until eq. 7's e'Pe provably decreases on the error model for every gain in it (core/control/gain_certificate.py), and hold the fixed gains at reference speeds outside the certified range")
    band: float = bounded(0.3, 0.0, 10.0, "the scheduled gains stay within K_nom*(1 -+ band) (and Omega): a small correction near the PSO values, as section 3.1 has it")
    relax_in_steady_state: bool = bounded(False, doc="false (the paper: near-zero error and rate -> output near zero): e_n = -|e|/e_scale uses the NB..ZO half, so the gains rise with large or growing error and fall back to the PSO value; true: e_n spans all of Table 2 (|e| = 0 -> PB column), so small steady errors also lower the gains below the PSO value")
    e_scale_range: tuple[float, float] = bounded((0.02, 1.0), 1e-6, 100.0, "PSO range of e_scale (adaptive law only)")
    ec_scale_range: tuple[float, float] = bounded((0.05, 5.0), 1e-6, 100.0, "PSO range of ec_scale (adaptive law only)")
    lambda_y_range: tuple[float, float] = bounded((0.0, 0.5), 0.0, 10.0, "PSO range of lambda_y (adaptive law only)")
    lambda_psi_range: tuple[float, float] = bounded((0.0, 0.5), 0.0, 10.0, "PSO range of lambda_psi (adaptive law only)")
    lambda_v_range: tuple[float, float] = bounded((0.0, 0.2), 0.0, 10.0, "PSO range of lambda_v (adaptive law only)")


@dataclass(frozen=True)
class PsoConfig:
    """Eq. 5 settings of the paper."""

    particles: int = bounded(30, 1, 10_000)
    iterations: int = bounded(120, 1, 100_000)
    inertia: float = bounded(0.72, 0.0, 2.0)
    c1: float = bounded(1.6, 0.0, 10.0)
    c2: float = bounded(1.6, 0.0, 10.0)


@dataclass(frozen=True)
class SimConfig:
    """Time steps (Table 3, 5) and seed."""

    physics_dt_s: float = bounded(0.005, 1e-4, 0.1)
    control_hz: float = bounded(50.0, 1.0, 1000.0)
    planning_hz: float = bounded(20.0, 0.1, 1000.0)
    time_limit_s: float = bounded(120.0, 0.1, 1e5)
    seed: int = bounded(0, 0, 2**63 - 1)


@dataclass(frozen=True)
class DisturbanceConfig:
    """Simulated disturbances (workbench.sim only); ``enabled = false`` turns all off at once.

    Off means: sensed state == true state, no pulses, adhesion 1 everywhere. The defaults
    are moderate: on a straight line the robot still tracks within a few centimetres.
    """

    enabled: bool = bounded(True, doc="master switch; false = exact sensing, no pulses, full grip")
    adhesion_default: float = bounded(1.0, 0.01, 1.0, "traction scale outside the regions (1 = grip mu*m*g)")
    adhesion_regions: str = bounded(
        "", doc="rectangles of other grip, 'xmin ymin xmax ymax factor; ...' in world metres"
    )
    pulse_rate_hz: float = bounded(0.2, 0.0, 100.0, "mean rate of lateral force pulses (Poisson process)")
    pulse_force_n: tuple[float, float] = bounded(
        (250.0, 380.0), 0.0, 1e5, "pulse magnitude range; slides the robot only above its grip mu*m*g"
    )
    pulse_duration_s: tuple[float, float] = bounded((0.1, 0.25), 0.0, 10.0, "pulse duration range")
    pose_noise_xy_m: float = bounded(0.005, 0.0, 1.0, "std-dev of Gaussian noise on sensed x and y")
    pose_noise_psi_rad: float = bounded(0.005, 0.0, 1.0, "std-dev of Gaussian noise on sensed heading")
    velocity_noise_mps: float = bounded(0.01, 0.0, 1.0, "std-dev of noise on sensed linear velocity")
    yaw_rate_noise_radps: float = bounded(0.01, 0.0, 1.0, "std-dev of noise on sensed angular velocity")
    sensor_latency_s: float = bounded(0.02, 0.0, 1.0, "age of the sensed state when the controller gets it")
    sampling_jitter_s: float = bounded(0.005, 0.0, 0.5, "extra random sample age, uniform in [0, jitter]")


@dataclass(frozen=True)
class SupervisorConfig:
    """Fig. 4 rolling loop and eq. 12: replanning triggers, local reconstruction, global replans.

    Distances are from the robot's centre (the reference) to the obstacle surface, as
    the clearance field measures them. eq. 12's Q and R are the tracker's q1..q3, r1, r2.
    """

    lookahead_m: float = bounded(4.0, 0.5, 100.0, "triggers inspect the reference this far ahead of the robot")
    gap_narrowing_m: float = bounded(0.1, 0.0, 10.0, "clearance ahead falling this much below the planned one triggers")
    mover_safety_m: float = bounded(0.45, 0.0, 10.0, "predicted mover surface closer than this to the robot's path triggers (Table 3)")
    tracking_error_trigger_m: float = bounded(0.35, 0.01, 10.0, "predicted tracking error above this triggers a rejoin")
    rejoin_ahead_m: float = bounded(1.5, 0.1, 50.0, "a local reconstruction rejoins the main path this far past the blockage")
    local_window_margin_m: float = bounded(2.0, 0.2, 50.0, "margin of the local planning window around the blocked section")
    local_candidates: int = bounded(3, 1, 20, "candidate reconnections compared by eq. 12")
    failures_before_global: int = bounded(3, 1, 100, "failed local corrections before a global replan")
    replan_cooldown_s: float = bounded(0.5, 0.0, 60.0, "least sim time between two replans of the same trigger")
    xi: float = bounded(1.0, 0.0, 1e6, "eq. 12 weight of the predicted tracking error")
    nu: float = bounded(0.1, 0.0, 1e6, "eq. 12 weight of the control increments")
    prediction_steps: int = bounded(20, 1, 1000, "eq. 12 prediction steps N_p")
    prediction_dt_s: float = bounded(0.1, 0.01, 1.0, "eq. 12 prediction step length")
    sensor_range_m: float = bounded(20.0, 0.5, 1000.0, "range at which movers and new obstacles are perceived (LiDAR, Table 5)")
    goal_tolerance_m: float = bounded(0.3, 0.01, 10.0, "the goal counts as reached within this distance")
    stop_margin_m: float = bounded(0.02, 0.0, 5.0, "collision monitor: stop when braking now would still bring the footprint this close to a wall")
    mover_stop_margin_m: float = bounded(0.2, 0.0, 5.0, "collision monitor: the same for movers' predicted discs")
    stall_replan_s: float = bounded(2.0, 0.1, 600.0, "a robot held by the collision monitor this long (released and held again before it got 0.3 m away counts as one hold) replans globally")
    recovery_error_m: float = bounded(0.1, 0.001, 10.0, "recovery ends when the tracking error stays below this")
    recovery_hold_s: float = bounded(1.0, 0.0, 60.0, "... for this long")
    local_max_nodes: int = bounded(200, 2, 1_000_000, "node cap of a windowed local replan")
    local_max_iterations: int = bounded(3000, 1, 10_000_000, "sampling iterations of a windowed local replan at most")
    centre_search_m: float = bounded(0.4, 0.0, 5.0, "ipc: a reference point closer to a wall than global_planner.preferred_clearance_m may move this far sideways toward more clearance (0 = off)")
    centre_ramp_m: float = bounded(1.5, 0.0, 50.0, "ipc: that sideways shift grows from 0 at the robot to full over this much of the reference")
    yield_horizon_s: float = bounded(6.0, 0.5, 60.0, "movers are predicted this far ahead when the robot slows down to let them cross first")


@dataclass(frozen=True)
class PidConfig:
    """PID baseline on lateral and heading error (plus a PI speed loop), tuned by the same PSO."""

    kp_y: float = bounded(1.5, 0.0, 100.0, "lateral proportional gain, rad/s per m")
    ki_y: float = bounded(0.2, 0.0, 100.0, "lateral integral gain, rad/s per m s")
    kd_y: float = bounded(0.3, 0.0, 100.0, "lateral derivative gain, rad/s per m/s")
    kp_psi: float = bounded(2.0, 0.0, 100.0, "heading proportional gain, rad/s per rad")
    kd_psi: float = bounded(0.05, 0.0, 100.0, "heading derivative gain, rad/s per rad/s")
    kp_v: float = bounded(1.0, 0.0, 100.0, "speed proportional gain")
    ki_v: float = bounded(0.2, 0.0, 100.0, "speed integral gain, 1/s")
    kp_y_range: tuple[float, float] = bounded((0.2, 3.5), 0.0, 100.0)
    ki_y_range: tuple[float, float] = bounded((0.0, 1.5), 0.0, 100.0)
    kd_y_range: tuple[float, float] = bounded((0.0, 1.5), 0.0, 100.0)
    kp_psi_range: tuple[float, float] = bounded((0.5, 4.5), 0.0, 100.0)
    kd_psi_range: tuple[float, float] = bounded((0.0, 0.5), 0.0, 100.0)
    kp_v_range: tuple[float, float] = bounded((0.1, 2.5), 0.0, 100.0)
    ki_v_range: tuple[float, float] = bounded((0.0, 1.5), 0.0, 100.0)
    integral_limit: float = bounded(0.5, 0.0, 100.0, "anti-windup: cap on each integral term's share of the command (rad/s, m/s)")
    derivative_filter_s: float = bounded(0.05, 0.0, 10.0, "low-pass time constant of the derivative terms")
    curvature_feedforward: bool = bounded(False, doc="add w_ff = v_ref*kappa_ref (off: the classical PID baseline)")


@dataclass(frozen=True)
class MpcConfig:
    """Linear MPC on the linearised unicycle error model, one OSQP QP per control period."""

    horizon: int = bounded(20, 2, 200, "prediction steps at the control period")
    q_y: float = bounded(10.0, 0.0, 1e6, "stage weight of e_y^2")
    q_psi: float = bounded(2.0, 0.0, 1e6, "stage weight of e_psi^2")
    q_v: float = bounded(1.0, 0.0, 1e6, "stage weight of e_v^2")
    r_w: float = bounded(0.05, 0.0, 1e6, "weight of the angular-rate correction^2")
    r_v: float = bounded(0.05, 0.0, 1e6, "weight of the speed correction^2")
    rd_w: float = bounded(0.5, 0.0, 1e6, "weight of the angular-rate increment^2 per step")
    rd_v: float = bounded(0.5, 0.0, 1e6, "weight of the speed increment^2 per step")
    terminal_factor: float = bounded(5.0, 0.0, 1e6, "terminal state weight = factor x stage weight")
    max_iter: int = bounded(200, 10, 100000, "OSQP iteration cap (keeps the 50 Hz budget)")
    eps: float = bounded(1e-3, 1e-8, 1.0, "OSQP absolute and relative tolerance")
    q_y_range: tuple[float, float] = bounded((1.0, 200.0), 0.0, 1e6, "PSO range of q_y")
    q_psi_range: tuple[float, float] = bounded((0.1, 50.0), 0.0, 1e6, "PSO range of q_psi")
    q_v_range: tuple[float, float] = bounded((0.1, 20.0), 0.0, 1e6, "PSO range of q_v")
    r_w_range: tuple[float, float] = bounded((0.001, 1.0), 0.0, 1e6, "PSO range of r_w")
    r_v_range: tuple[float, float] = bounded((0.001, 1.0), 0.0, 1e6, "PSO range of r_v")
    rd_w_range: tuple[float, float] = bounded((0.01, 5.0), 0.0, 1e6, "PSO range of rd_w")
    rd_v_range: tuple[float, float] = bounded((0.01, 5.0), 0.0, 1e6, "PSO range of rd_v")


@dataclass(frozen=True)
class RrtStarConfig:
    """Baseline RRT* (uniform sampling, length cost); tree limits come from [global_planner]."""

    continue_after_solution: bool = bounded(True, doc="keep refining until the node cap or budget (anytime RRT*)")
    kdtree_batch: int = bounded(64, 1, 100000, "nodes added between KD-tree rebuilds (newer ones are scanned)")
    footprint_aware: bool = bounded(True, doc="edges keep the robot rectangle (heading along the edge) off obstacles, as the validation does")


@dataclass(frozen=True)
class HybridAStarConfig:
    """Baseline Hybrid A* (Dolgov et al.): forward arcs at the minimum turning radius v_max/w_max."""

    heading_bins: int = bounded(72, 4, 720, "discrete headings of the search lattice")
    cell_m: float = bounded(0.3, 0.01, 10.0, "xy cell of the search lattice (closed set)")
    step_m: float = bounded(0.6, 0.01, 10.0, "arc length of one motion primitive")
    curvature_levels: int = bounded(5, 3, 21, "odd number of curvatures from -1/r to 1/r (5: +-1/r, +-1/2r, 0)")
    turn_penalty: float = bounded(0.05, 0.0, 10.0, "extra cost per metre driven at full curvature")
    heuristic_weight: float = bounded(1.0, 1.0, 10.0, "weight of the heuristic (1: plain A*)")
    analytic_every_m: float = bounded(1.0, 0.1, 1000.0, "try the Dubins shot every 1 + h/this expansions")
    goal_headings: int = bounded(16, 1, 360, "candidate final headings (the goal heading is free)")
    start_headings: int = bounded(16, 1, 360, "start headings seeded when the problem leaves it free")
    footprint_aware: bool = bounded(True, doc="check the oriented robot rectangle at every primitive sample (Dolgov et al.)")
    max_expansions: int = bounded(20_000, 1, 100_000_000, "lattice nodes expanded at most: the count that bounds the search (2-5 s of work on a 2-core machine, the order of the other planners' caps)")


@dataclass(frozen=True)
class DwaConfig:
    """DWA-only navigation as a global baseline: the local planner driven in a kinematic sim."""

    period_s: float = bounded(0.05, 0.001, 1.0, "planning period (Table 4)")
    stuck_window_s: float = bounded(10.0, 0.1, 1000.0, "fail when the goal distance did not shrink ...")
    stuck_progress_m: float = bounded(0.5, 0.0, 100.0, "... by this much within the window")
    max_sim_time_s: float = bounded(600.0, 1.0, 1e5, "sim-time cap of one run")
    a: float = bounded(0.3, 0.0, 100.0, "eq. 11 heading weight used by the DWA baseline")
    b: float = bounded(0.4, 0.0, 100.0, "eq. 11 velocity weight used by the DWA baseline")
    c: float = bounded(0.2, 0.0, 100.0, "eq. 11 clearance weight used by the DWA baseline")
    d: float = bounded(0.1, 0.0, 100.0, "eq. 11 weight of consistency with the straight guide")
    safety_margin_m: float = bounded(0.05, 0.0, 10.0, "rollouts keep inflation radius + this from obstacles")


@dataclass(frozen=True)
class Config:
    robot: RobotConfig = field(default_factory=RobotConfig)
    map: MapConfig = field(default_factory=MapConfig)
    risk: RiskConfig = field(default_factory=RiskConfig)
    global_planner: GlobalPlannerConfig = field(default_factory=GlobalPlannerConfig)
    smoothing: SmoothingConfig = field(default_factory=SmoothingConfig)
    local_planner: LocalPlannerConfig = field(default_factory=LocalPlannerConfig)
    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    fuzzy: FuzzyConfig = field(default_factory=FuzzyConfig)
    pso: PsoConfig = field(default_factory=PsoConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    disturbance: DisturbanceConfig = field(default_factory=DisturbanceConfig)
    supervisor: SupervisorConfig = field(default_factory=SupervisorConfig)
    pid: PidConfig = field(default_factory=PidConfig)
    mpc: MpcConfig = field(default_factory=MpcConfig)
    rrtstar: RrtStarConfig = field(default_factory=RrtStarConfig)
    hybrid_astar: HybridAStarConfig = field(default_factory=HybridAStarConfig)
    dwa: DwaConfig = field(default_factory=DwaConfig)


# --- conversion -------------------------------------------------------------------


def _is_section(tp) -> bool:
    return dataclasses.is_dataclass(tp)


def config_to_dict(obj) -> dict[str, Any]:
    """The tree as plain dicts, lists and numbers (tuples become lists)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            out[f.name] = config_to_dict(value)
        elif isinstance(value, tuple):
            out[f.name] = list(value)
        else:
            out[f.name] = value
    return out


def _coerce(path: str, tp, value, meta) -> Any:
    """Check one leaf value against its declared type and range; return it typed."""
    origin = getattr(tp, "__origin__", None)
    if origin is tuple:
        if not isinstance(value, (list, tuple)) or len(value) != len(tp.__args__):
            raise InputError(f"config: {path} must be a list of {len(tp.__args__)} numbers, got {value!r}")
        items = tuple(_coerce(f"{path}[{i}]", t, v, meta) for i, (t, v) in enumerate(zip(tp.__args__, value)))
        if len(items) == 2 and items[0] > items[1]:
            raise InputError(f"config: {path} must be [low, high] with low <= high, got {list(items)}")
        return items
    if tp is bool:
        if not isinstance(value, bool):
            raise InputError(f"config: {path} must be true or false, got {value!r}")
        return value
    if tp is int:
        if (isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value)
                or float(value) != int(value)):
            raise InputError(f"config: {path} must be an integer, got {value!r}")
        value = int(value)
    elif tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"config: {path} must be a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise InputError(f"config: {path} must be finite, got {value}")
    elif tp is str:
        if not isinstance(value, str):
            raise InputError(f"config: {path} must be a string, got {value!r}")
        return value
    lo, hi = meta.get("lo"), meta.get("hi")
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        shown = f"{value:.6g}" if abs(value) >= 1e15 else value  # an integer of 1e300 has 301 digits
        raise InputError(f"config: {path} = {shown} is out of range [{lo}, {hi}]")
    return value


def _build(cls, data: dict, prefix: str):
    if not isinstance(data, dict):
        raise InputError(f"config: [{prefix}] must be a table, got {data!r}")
    hints = get_type_hints(cls)
    known = {f.name: f for f in dataclasses.fields(cls)}
    for key in data:
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            where = f"{prefix}.{key}" if prefix else key
            raise InputError(f"config: unknown key '{where}'{hint}")
    kwargs = {}
    for name, f in known.items():
        if name not in data:
            continue
        path = f"{prefix}.{name}" if prefix else name
        tp = hints[name]
        if _is_section(tp):
            kwargs[name] = _build(tp, data[name], path)
        else:
            kwargs[name] = _coerce(path, tp, data[name], f.metadata)
    return cls(**kwargs)


def config_from_dict(data: dict) -> Config:
    """A validated Config from nested dicts; missing keys take their defaults."""
    return _build(Config, data, "")


def load_config(path: str | Path | None) -> Config:
    """Read a TOML config file; ``None`` gives the defaults."""
    if path is None:
        return Config()
    return config_from_dict(read_toml(path, "config file"))


def parse_toml(text: str, source: str = "config") -> Config:
    return config_from_dict(parse_toml_text(text, source))


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)  # Python's repr of a finite float is valid TOML and round-trips
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a valid TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {value!r}")


def to_toml(cfg: Config) -> str:
    """The whole tree as TOML, one table per section, each key with its doc as a comment."""
    lines: list[str] = []
    for section in dataclasses.fields(cfg):
        lines.append(f"[{section.name}]")
        part = getattr(cfg, section.name)
        for f in dataclasses.fields(part):
            line = f"{f.name} = {_toml_value(getattr(part, f.name))}"
            doc = f.metadata.get("doc", "")
            lines.append(f"{line}  # {doc}" if doc else line)
        lines.append("")
    return "\n".join(lines)


def with_value(cfg: Config, dotted: str, value) -> Config:
    """A validated copy of ``cfg`` with one leaf (``"section.key"``) replaced."""
    data = config_to_dict(cfg)
    node = data
    parts = dotted.split(".")
    for part in parts[:-1]:
        if not isinstance(node.get(part), dict):
            raise InputError(f"config: unknown section '{part}' in '{dotted}'")
        node = node[part]
    if parts[-1] not in node:
        raise InputError(f"config: unknown key '{dotted}'")
    node[parts[-1]] = list(value) if isinstance(value, tuple) else value
    return config_from_dict(data)


def get_value(cfg: Config, dotted: str):
    node = cfg
    for part in dotted.split("."):
        node = getattr(node, part)
    return node


def field_bounds(dotted: str) -> tuple[float | None, float | None, str]:
    """The declared (lo, hi, doc) of a leaf, for building sliders."""
    cls = Config
    parts = dotted.split(".")
    for part in parts[:-1]:
        cls = get_type_hints(cls)[part]
    f = {f.name: f for f in dataclasses.fields(cls)}[parts[-1]]
    return f.metadata.get("lo"), f.metadata.get("hi"), f.metadata.get("doc", "")
