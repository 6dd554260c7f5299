"""The adaptive trajectory tracker of section 3.1 (eq. 1-3, 6, 7) and its fixed-gain twin.

    ctrl = AdaptiveTracker(cfg)                 # or make_controller("adaptive", cfg)
    state = ctrl.initial_state(reference)
    command, state = ctrl.step(state, robot_state, reference)
    state.telemetry()["V"]                      # Lyapunov candidate of eq. 7

Control law (eq. 3), u = u_ff - K_k e + d_hat, written for a unicycle:

    w = v_ref*kappa_ref            (feedforward, read ``lookahead_s`` ahead)
        - k_y * e_y - k_psi * (e_psi + d_y / v_ref)   - d_psi / T
    v = v_ref - k_v * e_v                                            - d_v / b_v

with e = [e_y, e_psi, e_v] (eq. 1). The error model of eq. 2, linearised around the
reference at period T with a first-order speed lag tau (``workbench.core.control.error_model``):

    e_y'   = e_y + T v_r e_psi + T^2/2 v_r u_w
    e_psi' = e_psi - T kappa_r e_v + T u_w            u_w = w - v_r kappa_r
    e_v'   = a e_v + (1 - a) u_v                      u_v = v - v_r,  a = exp(-T/tau)

Disturbance observer: each period it predicts e_k from e_{k-1}, u_{k-1} and the current
estimate w_hat (the w_k of eq. 2); the residual e_k - prediction updates w_hat. The
estimate is compensated in control space: through u_w for the heading channel, through
a heading offset -d_y/v_ref for the lateral channel (a unicycle cannot push sideways),
through u_v for speed.

Reference jumps (a replacement Trajectory, or a residual no physical motion explains:
a lateral one above ``jump_threshold_m``, a sideways step of the path, or a heading one
above ``heading_jump_threshold_rad``, a kink) are *absorbed* ("a part of the sudden
changes can be interpreted as compensable terms", section 3.1): the jump's error
becomes a planned hand-over (``handover.py``) within ``jump_limit_fraction`` of the
robot's yaw-rate and yaw-acceleration limits. Its heading part returns along a
time-optimal turn; its lateral part, plus the sideways drift that turn causes, along a
lane change from the old line onto the new one, laid along the reference's arc length
and sized for the highest speed of the stretch it runs over.
The plan's heading and yaw rate are fed forward, and the feedback acts only on the
deviation from it, so the steering does not spike, the pressure on the feedback is
released in advance, and neither the observer nor the scheduler sees the jump as a
disturbance.

Gain scheduling (eq. 6), with ``fuzzy.scheduling`` (off by default: it did not pay for
itself, see its doc in ``workbench/config.py``; off, the gains stay K_nom):

    K_{k+1} = Proj_Omega'(K_k + Lambda*Delta lambda_k - leak*(K_k - K_nom))

Omega' = Omega cut to K_nom*(1 -+ fuzzy.band), Delta lambda from the Table 2 scheduler
(one factor from e_y scaled by Lambda, or one per channel with fuzzy.per_channel; see
fuzzy.py for the sign convention), Omega the PSO ranges, K_nom the configured
(PSO-tuned) gains. The small leak is a sigma-modification: without it the gains would
ratchet up on sensor noise, and it keeps K_tilde = K - K_nom (eq. 7) bounded.

``AdaptiveTracker(cfg, adaptive=False)`` is the fixed-gain law: same feedforward,
feedback and command shaping; no jump detection, hand-over, scheduler or observer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from workbench.core.control import fuzzy
from workbench.core.control.base import clip, tracking_error
from workbench.core.control.error_model import lyapunov_p, speed_lag_factor
from workbench.core.control.gain_certificate import certified_box
from workbench.core.control.handover import NO_HANDOVER, Handover, plan_handover
from workbench.core.geometry import wrap_angle
from workbench.core.trajectory import Trajectory
from workbench.core.types import Command, RobotState
from workbench.errors import InputError

_NAN = float("nan")
_MIN_V_FOR_LATERAL_MPS = 0.1  # below this speed the lateral channel cannot be steered via heading
_MAX_HEADING_SHIFT_RAD = 0.35  # cap on the heading offset the lateral observer asks for


@dataclass(frozen=True)
class TrackerState:
    """Everything the tracker carries from one period to the next (immutable)."""

    reference: Trajectory | None
    started: bool = False
    index: int | None = None
    gains: tuple[float, float, float] = (0.0, 0.0, 0.0)
    w_hat: tuple[float, float, float] = (0.0, 0.0, 0.0)  # disturbance w_k of eq. 2 per period
    handover: Handover = NO_HANDOVER  # the plan of the last absorbed jump
    e_raw: tuple[float, float, float] = (0.0, 0.0, 0.0)  # last error against the reference
    abs_e_fb: tuple[float, float, float] = (0.0, 0.0, 0.0)  # last |error| the feedback saw
    rate: tuple[float, float, float] = (0.0, 0.0, 0.0)  # filtered d|e|/dt
    u_model: tuple[float, float] = (0.0, 0.0)  # applied [u_w, u_v] of eq. 2
    uw_lagged: float = 0.0  # u_w as the actuator lag lets it act (the observer's model of the yaw rate)
    fb: tuple[float, float] = (0.0, 0.0)  # last (smoothed) feedback + compensation
    command: tuple[float, float] = (0.0, 0.0)  # last (v, w) sent
    v_ref: float = 0.0
    kappa_ref: float = 0.0
    e_fb: tuple[float, float, float] = (_NAN, _NAN, _NAN)
    delta_lambda: tuple[float, float, float] = (0.0, 0.0, 0.0)
    V: float = _NAN
    jumps: int = 0

    def telemetry(self) -> dict[str, float]:
        return {
            "e_y": self.e_raw[0] if self.started else _NAN,
            "e_psi": self.e_raw[1] if self.started else _NAN,
            "e_v": self.e_raw[2] if self.started else _NAN,
            "e_fb_y": self.e_fb[0],
            "e_fb_psi": self.e_fb[1],
            "k_y": self.gains[0],
            "k_psi": self.gains[1],
            "k_v": self.gains[2],
            "dl_y": self.delta_lambda[0],
            "dl_psi": self.delta_lambda[1],
            "dl_v": self.delta_lambda[2],
            "d_hat_y": self.w_hat[0],
            "d_hat_psi": self.w_hat[1],
            "d_hat_v": self.w_hat[2],
            "jump_offset_y": self.handover.plan(0.0, self.v_ref)[0],
            "V": self.V,
            "jumps": float(self.jumps),
        }


def check_in_ranges(section, names, prefix: str) -> None:
    """InputError if a gain lies outside its ``<name>_range`` (the set Omega of eq. 6)."""
    for name in names:
        value = getattr(section, name)
        lo, hi = getattr(section, f"{name}_range")
        if not lo <= value <= hi:
            raise InputError(f"config: {prefix}.{name} = {value} is outside its range {prefix}.{name}_range = [{lo}, {hi}]")


def limit_command(v: float, w: float, prev: tuple[float, float], robot, period_s: float) -> tuple[float, float]:
    """Clip (v, w) to the robot's velocity limits and to what its accelerations allow per period."""
    dv = robot.a_max_mps2 * period_s
    dw = robot.alpha_max_radps2 * period_s
    v = clip(clip(v, prev[0] - dv, prev[0] + dv), 0.0, robot.v_max_mps)
    w = clip(clip(w, prev[1] - dw, prev[1] + dw), -robot.w_max_radps, robot.w_max_radps)
    return v, w


class AdaptiveTracker:
    """Eq. 3 with fuzzy gain scheduling (eq. 6), a disturbance observer and V_k (eq. 7)."""

    def __init__(self, config, adaptive: bool = True):
        self.name = "adaptive" if adaptive else "fixed"
        self.adaptive = adaptive
        self.scheduling = adaptive and config.fuzzy.scheduling  # eq. 6 on (fuzzy.scheduling)
        self.cfg = config
        tr, fz, rb = config.tracker, config.fuzzy, config.robot
        self.T = 1.0 / config.sim.control_hz
        self.tau = rb.actuator_tau_s
        self.a_v = speed_lag_factor(self.T, self.tau)
        self.k_nom = (tr.k_y, tr.k_psi, tr.k_v)
        # the projection set of eq. 6: Omega, narrowed to a band around the PSO values
        # ("a small range of constrained continuous correction near the offline optimal values")
        omega_lo = (tr.k_y_range[0], tr.k_psi_range[0], tr.k_v_range[0])
        omega_hi = (tr.k_y_range[1], tr.k_psi_range[1], tr.k_v_range[1])
        self.k_lo = tuple(max(omega_lo[i], self.k_nom[i] * (1.0 - fz.band)) for i in range(3))
        self.k_hi = tuple(min(omega_hi[i], self.k_nom[i] * (1.0 + fz.band)) for i in range(3))
        check_in_ranges(tr, ("k_y", "k_psi", "k_v", "du_weight"), "tracker")
        self.lam = np.array([fz.lambda_y, fz.lambda_psi, fz.lambda_v])
        self.leak = fz.gain_leak
        self.rate_alpha = 1.0 - math.exp(-self.T / fz.rate_filter_s) if fz.rate_filter_s > 0 else 1.0
        self.e_scale, self.ec_scale = fz.e_scale, fz.ec_scale
        self.per_channel = fz.per_channel
        self.centred = fz.relax_in_steady_state
        # du_weight rho: the feedback increment is cut to 1/(1+rho) of what the raw law asks
        self.rho = tr.du_weight
        self.obs_gain = (tr.observer_gain_y, tr.observer_gain, tr.observer_gain)
        f = tr.observer_limit
        self.obs_cap = (f * rb.v_max_mps * self.T, f * rb.w_max_radps * self.T, f * rb.a_max_mps2 * self.T)
        self.jump_threshold_m = tr.jump_threshold_m
        # a kink of the path (the heading turns at one sample) is a jump as a sideways step is
        self.heading_jump_threshold_rad = tr.heading_jump_threshold_rad if tr.heading_jumps else math.inf
        self.handover_w_cap = tr.jump_limit_fraction * rb.w_max_radps
        self.handover_alpha_cap = tr.jump_limit_fraction * rb.alpha_max_radps2
        self.lookahead_s = tr.lookahead_s
        self.P = lyapunov_p(self.k_nom, 0.5 * rb.v_max_mps, self.T, self.tau)
        self.scheduled_v = (0.0, math.inf)  # reference speeds at which the scheduler may move the gains
        if self.scheduling and fz.certified_band:
            box = certified_box(self.k_nom, self.k_lo, self.k_hi, self.P, self.T, self.tau, 0.5 * rb.v_max_mps, rb.v_max_mps)
            self.k_lo, self.k_hi, self.scheduled_v = box.k_lo, box.k_hi, (box.v_lo, box.v_hi)
        self.handover_on = tr.jump_handover
        self.obs_deadzone = self._observer_deadzone(config)
        lam_safe = np.maximum(self.lam, 1e-3)
        # K_tilde of eq. 7 is measured from the gains the update of eq. 6 settles at with no
        # error: K_nom itself, or (relax_in_steady_state) the relaxed fixed point below it
        e0, ec0 = fuzzy.gain_scheduler_inputs(np.zeros(1), np.zeros(1), self.e_scale, self.ec_scale, self.centred)
        dl_rest = float(fuzzy.infer(e0, ec0)[0])
        if not self.scheduling:
            self.k_ideal = self.k_nom  # without eq. 6 the gains stay K_nom
        elif self.leak > 0:
            self.k_ideal = tuple(clip(self.k_nom[i] + self.lam[i] * dl_rest / self.leak, self.k_lo[i], self.k_hi[i]) for i in range(3))
        else:
            self.k_ideal = self.k_nom if dl_rest == 0 else (self.k_lo if dl_rest < 0 else self.k_hi)
        self.gamma_inv = 1.0 / lam_safe  # Gamma = diag(Lambda): the adaptation rates

    def _observer_deadzone(self, config) -> tuple[float, float, float]:
        """Per channel, how far sensor noise alone moves the estimate (times observer_deadzone_sigma).

        The residual of a noisy error against its prediction has std-dev about sqrt(2)
        sigma (this period's noise and last period's); an estimate updated with gain g
        averages it to sqrt(g / (2 - g)) of that. Below this the estimate is noise: using
        it would feed the noise back as steering.
        """
        d, k = config.disturbance, config.tracker.observer_deadzone_sigma
        if not d.enabled or k <= 0.0:
            return (0.0, 0.0, 0.0)
        sigma = (d.pose_noise_xy_m, d.pose_noise_psi_rad, d.velocity_noise_mps)
        return tuple(k * math.sqrt(2.0) * s * math.sqrt(g / (2.0 - g)) if g > 0 else 0.0
                     for s, g in zip(sigma, self.obs_gain))

    def initial_state(self, reference: Trajectory) -> TrackerState:
        return TrackerState(reference=reference, gains=self.k_nom)

    def _lyapunov(self, e, gains) -> float:
        P = self.P
        ey, ep, ev = e
        quad = (
            P[0, 0] * ey * ey + P[1, 1] * ep * ep + P[2, 2] * ev * ev
            + 2.0 * (P[0, 1] * ey * ep + P[0, 2] * ey * ev + P[1, 2] * ep * ev)
        )
        ki = self.k_ideal
        kt = (gains[0] - ki[0], gains[1] - ki[1], gains[2] - ki[2])
        g = self.gamma_inv
        return 0.5 * quad + 0.5 * (g[0] * kt[0] ** 2 + g[1] * kt[1] ** 2 + g[2] * kt[2] ** 2)

    def step(self, state: TrackerState, robot_state: RobotState, reference: Trajectory):
        T = self.T
        replaced = reference is not state.reference
        err = tracking_error(
            reference, robot_state, None if replaced else state.index, lookahead_s=self.lookahead_s
        )
        e = (err.e_y, err.e_psi, err.e_v)
        v_r, k_r = err.v_ref, err.kappa_ref
        w_hat, jumps, ho = state.w_hat, state.jumps, state.handover
        uw_lag = state.uw_lagged

        if self.adaptive and state.started:
            # --- eq. 2 one-period prediction and its residual
            ey0, ep0, ev0 = state.e_raw
            uw0, uv0 = state.u_model
            vr0, kr0 = state.v_ref, state.kappa_ref
            # the yaw rate reaches the commanded one through the same first-order lag as
            # the speed: without it every steering change would look like a disturbance
            uw_lag = self.a_v * state.uw_lagged + (1.0 - self.a_v) * uw0
            uw_eff = 0.5 * (state.uw_lagged + uw_lag)
            pred = (
                ey0 + T * vr0 * ep0 + 0.5 * T * T * vr0 * uw_eff + w_hat[0],
                ep0 - T * kr0 * ev0 + T * uw_eff + w_hat[1],
                self.a_v * ev0 + (1.0 - self.a_v) * uv0 + w_hat[2],
            )
            r = (e[0] - pred[0], wrap_angle(e[1] - pred[1]), e[2] - pred[2])
            if ho.running:
                ho = ho.advanced(T, v_r)
            if replaced or abs(r[0]) > self.jump_threshold_m or abs(r[1]) > self.heading_jump_threshold_rad:
                # a reference jump (a sideways step or a kink): absorb it instead of treating
                # it as a disturbance. The error it leaves is handed over: the heading returns
                # along a planned turn, the lateral part and the drift that turn adds along a
                # planned lane change
                if self.handover_on:
                    ho = plan_handover(e[0], e[1], reference, err.index, v_r, self.handover_w_cap, self.handover_alpha_cap)
                jumps += 1
            else:
                w_hat = tuple(
                    clip(w_hat[i] + self.obs_gain[i] * r[i], -self.obs_cap[i], self.obs_cap[i]) for i in range(3)
                )

        # --- the error the feedback acts on: relative to the hand-over plan (zeros when none runs)
        plan_y, plan_psi, _ = ho.plan(0.0, v_r)
        # its yaw rate is fed forward ``lookahead_s`` early, as the reference's is
        plan_w = ho.plan(self.lookahead_s, v_r)[2]
        e_fb = (e[0] - plan_y, wrap_angle(e[1] - plan_psi), e[2])

        scheduled = self.scheduled_v[0] <= v_r <= self.scheduled_v[1]
        # outside the certified speeds the fixed gains act (gain_certificate.py)
        k_y, k_psi, k_v = state.gains if scheduled else self.k_nom
        # --- eq. 3: feedforward, feedback, disturbance compensation
        w_ff = err.v_ahead * err.kappa_ahead + plan_w
        v_ff = err.v_ahead
        d_y, d_psi, d_v = (math.copysign(max(abs(w) - z, 0.0), w) for w, z in zip(w_hat, self.obs_deadzone))
        head_shift = 0.0
        if v_r > _MIN_V_FOR_LATERAL_MPS:
            head_shift = clip(d_y / (T * v_r), -_MAX_HEADING_SHIFT_RAD, _MAX_HEADING_SHIFT_RAD)
        fb_w = -k_y * e_fb[0] - k_psi * (e_fb[1] + head_shift) - d_psi / T
        fb_v = -k_v * e_fb[2] - (d_v / (1.0 - self.a_v))
        if state.started and self.rho > 0.0:
            # control-increment weight: minimiser of |fb - raw|^2 + rho |fb - fb_prev|^2
            fb_w = (fb_w + self.rho * state.fb[0]) / (1.0 + self.rho)
            fb_v = (fb_v + self.rho * state.fb[1]) / (1.0 + self.rho)
        prev_cmd = state.command if state.started else (robot_state.v_mps, robot_state.w_radps)
        v_cmd, w_cmd = limit_command(v_ff + fb_v, w_ff + fb_w, prev_cmd, self.cfg.robot, T)

        # --- eq. 6: fuzzy correction of the gains for the next period
        gains = state.gains
        dl = (0.0, 0.0, 0.0)
        abs_fb = (abs(e_fb[0]), abs(e_fb[1]), abs(e_fb[2]))
        rate = state.rate
        if self.scheduling:
            if state.started:
                a = self.rate_alpha
                rate = tuple(rate[i] + a * ((abs_fb[i] - state.abs_e_fb[i]) / T - rate[i]) for i in range(3))
            if self.per_channel:
                e_n, ec_n = fuzzy.gain_scheduler_inputs(np.array(abs_fb), np.array(rate), self.e_scale, self.ec_scale, self.centred)
                dl_arr = fuzzy.infer(e_n, ec_n)
                dl = (float(dl_arr[0]), float(dl_arr[1]), float(dl_arr[2]))
            else:
                # one correction factor from the lateral error, distributed by Lambda (eq. 6)
                e_n, ec_n = fuzzy.gain_scheduler_inputs(abs_fb[0], rate[0], self.e_scale, self.ec_scale, self.centred)
                d = float(fuzzy.infer(np.array([e_n]), np.array([ec_n]))[0])
                dl = (d, d, d)
            gains = tuple(
                clip(
                    gains[i] + self.lam[i] * dl[i] - self.leak * (gains[i] - self.k_nom[i]),
                    self.k_lo[i],
                    self.k_hi[i],
                )
                for i in range(3)
            ) if scheduled else self.k_nom

        new_state = TrackerState(
            reference=reference,
            started=True,
            index=err.index,
            gains=gains,
            w_hat=w_hat,
            handover=ho,
            e_raw=e,
            abs_e_fb=abs_fb,
            rate=rate,
            u_model=(w_cmd - v_r * k_r, v_cmd - v_r),
            uw_lagged=uw_lag,
            fb=(w_cmd - w_ff, v_cmd - v_ff),
            command=(v_cmd, w_cmd),
            v_ref=v_r,
            kappa_ref=k_r,
            e_fb=e_fb,
            delta_lambda=dl,
            V=self._lyapunov(e_fb, state.gains),
            jumps=jumps,
        )
        return Command(v_cmd, w_cmd), new_state

