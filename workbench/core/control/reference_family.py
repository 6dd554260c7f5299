"""A seeded family of tracking references: what the built-ins cover, drawn afresh per seed.

    member = family_member(7, cfg)          # the same seed gives the same reference
    member.trajectory                       # a Trajectory, as builtin_reference returns
    member.jumps                            # the discontinuities: (sample index, kind, size)
    reference_by_name("family:7", cfg)      # the same trajectory (reference_names; workbench track --reference family:7)

A member is 3-5 pieces along arc length, each drawn from: a straight, an arc (|kappa| up
to ``MAX_KAPPA_1PM``, what the speed profile still serves at a crawl), a lane change (two
opposite arcs: the heading returns, the line moves 0.5-2.5 m sideways) and an S-curve of
1-2 sine periods of 2-6 m. Each piece has its own cruise speed (a speed step at its
start, 0.3 m/s .. ``0.85 v_max``) and may end in a stop (the speed profile brakes to
rest there and starts again). On top, at any point (a straight or inside a curve):
1-2 sideways jumps of 0.1-0.5 m to either side (every later sample moves along the local
normal, as a replan with a discontinuity does: a parallel curve, whose curvature is
kappa / (1 - o kappa)) and up to one heading jump of 0.15-0.5 rad (the path turns by that
angle in one sample; the feedforward curvature does not see the kink, as with a replan).
The speed profile is the built-ins' (``references.speed_profile``), on the curvature of
the final path, so every member respects v_max, w_max and the lateral-acceleration limit.
Time runs on through a jump (from the unshifted arc length), as in ``jump``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from workbench.core.control import references as refs
from workbench.core.trajectory import Trajectory
from workbench.errors import InputError

FAMILY_PREFIX = "family:"
MAX_KAPPA_1PM = 1.0  # sharpest arc; with |offset| <= MAX_OFFSET_M the parallel curve stays below 2 1/m
MAX_OFFSET_M = 0.5  # the accumulated sideways jumps stay within +-this of the drawn line
JUMP_RANGE_M = (0.1, 0.5)
HEADING_JUMP_RANGE_RAD = (0.15, 0.5)
MIN_SPEED_MPS = 0.3
_LEAD_IN_M = 2.0  # a straight start, so that every run begins settled
_EVENT_MARGIN_M = 2.5  # no jump closer than this to the start, the end or another jump


@dataclass(frozen=True, eq=False)
class Jump:
    """A discontinuity of a member: between samples ``index`` and ``index + 1``."""

    index: int
    kind: str  # "sideways" | "heading"
    size: float  # m along the left normal (sideways) or rad (heading, counter-clockwise positive)


@dataclass(frozen=True, eq=False)
class FamilyMember:
    seed: int
    trajectory: Trajectory
    jumps: tuple[Jump, ...]
    pieces: tuple[str, ...]  # what was drawn, for plots and reports

    @property
    def name(self) -> str:
        return f"{FAMILY_PREFIX}{self.seed}"


def parse_family_name(name: str) -> int | None:
    """The seed of ``family:SEED``; None for any other name; InputError for a bad seed."""
    if not name.lower().startswith(FAMILY_PREFIX):
        return None
    text = name[len(FAMILY_PREFIX):]
    if not text.isdigit():
        raise InputError(f"reference '{name}': the family seed must be a non-negative integer (family:SEED)")
    return int(text)


def _piece(rng: np.random.Generator, v_hi: float) -> tuple[str, np.ndarray, float, bool]:
    """(label, curvature samples, cruise speed, ends in a stop) of one randomly drawn piece."""
    ds = refs._DS_M
    kind = rng.choice(("straight", "arc", "lane-change", "s-curve"))
    if kind == "straight":
        kappa = np.zeros(int(rng.uniform(2.0, 5.0) / ds))
        label = f"straight {len(kappa) * ds:.1f} m"
    elif kind == "arc":
        k = rng.uniform(0.25, MAX_KAPPA_1PM) * rng.choice((-1.0, 1.0))
        turn = rng.uniform(0.4, 0.5 * math.pi)
        kappa = np.full(int(turn / abs(k) / ds), k)
        label = f"arc {math.degrees(turn):.0f} deg r {1 / abs(k):.1f} m"
    elif kind == "lane-change":
        # two opposite arcs of the same length l and curvature k: lateral shift k l^2
        shift = rng.uniform(0.5, 2.5)
        length = rng.uniform(1.5, 3.0)
        k = min(shift / (length / 2) ** 2, MAX_KAPPA_1PM) * rng.choice((-1.0, 1.0))
        half = int(length / 2 / ds)
        kappa = np.concatenate([np.full(half, k), np.full(half, -k)])
        label = f"lane change {abs(k) * (half * ds) ** 2:.1f} m"
    else:
        period = rng.uniform(2.0, 6.0)
        periods = int(rng.integers(1, 3))
        amp = rng.uniform(0.2, MAX_KAPPA_1PM)
        s = np.arange(int(periods * period / ds)) * ds
        kappa = amp * np.sin(2.0 * math.pi * s / period) * rng.choice((-1.0, 1.0))
        label = f"s-curve {periods} x {period:.1f} m"
    v = rng.uniform(MIN_SPEED_MPS, v_hi)
    stop = bool(rng.random() < 0.2)
    return f"{label} @ {v:.2f} m/s" + (", stop" if stop else ""), kappa, v, stop


def _event_indices(rng: np.random.Generator, n: int, count: int) -> list[int]:
    """``count`` sample indices at least _EVENT_MARGIN_M from the ends and from each other."""
    margin = int(_EVENT_MARGIN_M / refs._DS_M)
    chosen: list[int] = []
    for _ in range(50 * count):  # rejection sampling of a handful of points, not a hot path
        if len(chosen) == count:
            break
        i = int(rng.integers(margin, n - margin))
        if all(abs(i - j) >= margin for j in chosen):
            chosen.append(i)
    return sorted(chosen)


def family_member(seed: int, config=None) -> FamilyMember:
    """The member ``seed`` of the family (see the module doc); speeds within ``config.robot``."""
    from workbench.config import Config

    if seed < 0:
        raise InputError(f"family seed must be >= 0, got {seed}")
    cfg = config or Config()
    rng = np.random.default_rng([seed, 0x5EF])  # its own stream: a member does not depend on anything else
    ds = refs._DS_M
    v_hi = 0.85 * cfg.robot.v_max_mps
    w_max = 0.85 * cfg.robot.w_max_radps
    a_lat = cfg.smoothing.a_lat_max_mps2
    accel = min(refs._ACCEL_MPS2, cfg.robot.a_max_mps2)

    lead = int(_LEAD_IN_M / ds)
    kappa_parts, cruise_parts, stops, labels = [np.zeros(lead)], [np.full(lead, min(0.8, v_hi))], [], []
    for _ in range(int(rng.integers(3, 6))):
        label, kappa, v, stop = _piece(rng, v_hi)
        kappa_parts.append(kappa)
        cruise_parts.append(np.full(len(kappa), v))
        labels.append(label)
        if stop:
            stops.append(sum(len(k) for k in kappa_parts) - 1)
    kappa_parts.append(np.zeros(lead))  # a straight run-out
    cruise_parts.append(np.full(lead, min(0.8, v_hi)))
    kappa = np.concatenate(kappa_parts)
    cruise = np.concatenate(cruise_parts)
    n = len(kappa)

    # the discontinuities: 1-2 sideways jumps, up to one heading jump
    n_side = int(rng.integers(1, 3))
    n_head = int(rng.random() < 0.5)
    at = _event_indices(rng, n, n_side + n_head)
    kinds = ["sideways"] * n_side + ["heading"] * n_head
    rng.shuffle(kinds)
    jumps: list[Jump] = []
    offset = np.zeros(n)  # accumulated sideways shift along the left normal
    heading_step = np.zeros(n)  # accumulated heading jumps
    total = 0.0
    for i, kind in zip(at, kinds):
        if kind == "sideways":
            o = rng.uniform(*JUMP_RANGE_M) * rng.choice((-1.0, 1.0))
            if abs(total + o) > MAX_OFFSET_M:
                o = -o
            total += o
            offset[i + 1:] += o
        else:
            o = rng.uniform(*HEADING_JUMP_RANGE_RAD) * rng.choice((-1.0, 1.0))
            heading_step[i + 1:] += o
        jumps.append(Jump(i, kind, float(o)))

    x, y, psi = refs._integrate_path(kappa)
    if n_head:
        # a heading jump turns the rest of the path about the kink's sample
        psi = psi + heading_step
        mid = 0.5 * (psi[1:] + psi[:-1])
        mid = np.where(np.diff(heading_step) != 0, psi[1:], mid)  # the kink's own segment leaves at the new heading
        x = np.concatenate([[0.0], np.cumsum(np.cos(mid) * ds)])
        y = np.concatenate([[0.0], np.cumsum(np.sin(mid) * ds)])
    # the parallel curve after each sideways jump, and the curvature it has
    x = x - offset * np.sin(psi)
    y = y + offset * np.cos(psi)
    kappa_path = kappa / (1.0 - offset * kappa)

    cap = cruise.copy()
    cap[stops] = 0.0
    v = refs.speed_profile(kappa_path, ds, cap, a_lat, w_max, accel)
    v_mid = np.maximum(0.5 * (v[1:] + v[:-1]), 1e-3)
    t = np.concatenate([[0.0], np.cumsum(ds / v_mid)])  # the drawn arc length: time runs on through a jump
    trajectory = Trajectory(t, x, y, psi, v, kappa_path)
    return FamilyMember(int(seed), trajectory, tuple(jumps), tuple(labels))


def parse_reference_list(text: str, option: str = "--references") -> tuple[str, ...]:
    """``"jump,curve,family:100-102,family:7"`` -> ("jump", "curve", "family:100", "family:101", "family:102", "family:7").

    Built-in names and ``family:SEED`` / ``family:A-B`` (inclusive) only: these are drawn
    from their names on any machine, so a task that names one runs the same everywhere.
    """
    names: list[str] = []
    for item in (part.strip() for part in text.split(",")):
        if not item:
            continue
        if item.lower().startswith(FAMILY_PREFIX):
            names += [f"{FAMILY_PREFIX}{s}" for s in parse_seed_range(item[len(FAMILY_PREFIX):], f"{option} {item}")]
        elif item in refs.BUILTIN_REFERENCES:
            names.append(item)
        else:
            raise InputError(f"{option}: unknown reference '{item}' (choose from {', '.join(refs.BUILTIN_REFERENCES)}, "
                             "family:SEED or family:A-B)")
    if not names:
        raise InputError(f"{option}: no reference given")
    if len(set(names)) != len(names):
        raise InputError(f"{option}: a reference is named twice in '{text}'")
    return tuple(names)


def parse_seed_range(text: str, what: str) -> range:
    """``"7"`` -> range(7, 8), ``"20-39"`` -> range(20, 40); InputError naming ``what`` otherwise."""
    lo, sep, hi = text.partition("-")
    if not lo.isdigit() or (sep and not hi.isdigit()):
        raise InputError(f"{what}: seeds must be N or A-B with non-negative integers A <= B")
    a, b = int(lo), int(hi) if sep else int(lo)
    if b < a:
        raise InputError(f"{what}: seeds must be N or A-B with non-negative integers A <= B")
    return range(a, b + 1)
