"""Clearance (EDT) and the fused risk field of eq. 8, vectorized, with local updates.

    Phi_t(p) = lambda1*O(p) + lambda2*D_t(p) + lambda3*S(p)

- O: static occupancy risk, 1 on (inflated) obstacles, decaying as exp(-c/decay)
  with the clearance c of the inflated free space.
- D_t: dynamic risk from movers, each predicted at constant velocity over the horizon;
  a Gaussian blob per prediction step whose spread grows with look-ahead time.
- S: passage difficulty, rising in a band next to boundaries and in passages narrower
  than ``narrow_passage_width_m`` (local width estimated as twice the clearance at the
  medial ridge, propagated to the passage by a max filter).

``StaticFields`` holds everything that depends on the static map only; painting cells
recomputes it inside a window around the edit (``updated``). ``dynamic_risk`` is
recomputed for movers each planning tick and touches only the cells near them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from workbench.config import Config, RiskConfig
from workbench.core.maps.grid import OccupancyGrid, square_maximum
from workbench.core.maps.owned_cache import owned_cache


@dataclass(frozen=True, eq=False)
class Mover:
    """A moving obstacle as the planner sees it: disc of ``radius_m`` at constant velocity."""

    position_xy: tuple[float, float]
    velocity_xy: tuple[float, float]
    radius_m: float = 0.3


@dataclass(frozen=True, eq=False)
class StaticFields:
    grid: OccupancyGrid
    inflated: np.ndarray  # bool, obstacles grown by the inflation radius
    clearance_m: np.ndarray  # distance from each cell centre to the nearest occupied cell
    occupancy_risk: np.ndarray  # O in [0, 1]
    passage_risk: np.ndarray  # S in [0, 1]
    inflation_radius_m: float
    # (2, H, W) row and column of each cell's nearest occupied cell where the fields were
    # computed for the whole map (``static_fields``, from the clearance's own EDT); None
    # where they were not (local updates, crops) or no cell is occupied.
    nearest_occupied_cell: np.ndarray | None = field(default=None, repr=False)

    @property
    def free_clearance_m(self) -> np.ndarray:
        """Clearance of the inflated free space (0 on inflated obstacles)."""
        return np.maximum(self.clearance_m - self.inflation_radius_m, 0.0)

    def clearance_at(self, xy) -> np.ndarray:
        """Clearance in metres at world points (0 off the map)."""
        return self.grid.lookup(self.clearance_m, xy, outside=0.0)

    def static_risk(self, risk: RiskConfig) -> np.ndarray:
        """lambda1*O + lambda3*S: the part of Phi that movers do not change."""
        return risk.lambda1 * self.occupancy_risk + risk.lambda3 * self.passage_risk

    def updated(self, grid: OccupancyGrid, rows: np.ndarray, cols: np.ndarray, config: Config) -> StaticFields:
        """Fields for ``grid``, which differs from ``self.grid`` only at (rows, cols).

        Recomputes a window around the changed cells; the window is wide enough that no
        cell outside it can see a different nearest obstacle (see ``_influence_m``).
        """
        if len(rows) == 0:
            return self
        reach = _influence_m(self, config) / grid.resolution_m
        pad = int(np.ceil(reach)) + 2
        r0, r1 = max(int(rows.min()) - pad, 0), min(int(rows.max()) + pad + 1, grid.height)
        c0, c1 = max(int(cols.min()) - pad, 0), min(int(cols.max()) + pad + 1, grid.width)
        # Compute on a larger context so the EDT inside the window sees every obstacle
        # that can be nearest to a window cell; keep only the window.
        ctx = pad
        R0, R1 = max(r0 - ctx, 0), min(r1 + ctx, grid.height)
        C0, C1 = max(c0 - ctx, 0), min(c1 + ctx, grid.width)
        at_border = (R0 == 0, grid.height == R1, C0 == 0, grid.width == C1)
        sub = _compute(_squared_cells(grid.occupied[R0:R1, C0:C1], at_border), grid.resolution_m, config)
        win = (slice(r0 - R0, r1 - R0), slice(c0 - C0, c1 - C0))
        arrays = {}
        for name, value in sub.items():
            full = getattr(self, name).copy()
            full[r0:r1, c0:c1] = value[win]
            arrays[name] = full
        return StaticFields(grid=grid, inflation_radius_m=self.inflation_radius_m, **arrays)


def _influence_m(fields: StaticFields, config: Config) -> float:
    """How far a change of one cell can change a field value.

    Exact for inflation and for clearances below the cap: O and S saturate at
    ``_clearance_cap_m`` so changes beyond that distance are invisible to them.
    """
    return _clearance_cap_m(config) * 2.0


def _clearance_cap_m(config: Config) -> float:
    """Beyond this clearance every field is saturated (O ~ 0, S = 0)."""
    r = config.risk
    return config.map.inflation_radius_m + max(r.narrow_passage_width_m, r.boundary_band_m, 5 * r.occupancy_decay_m)


def _squared_cells(occupied: np.ndarray, at_border: tuple[bool, bool, bool, bool]) -> np.ndarray:
    """Squared distance in cells from each cell to the nearest occupied cell, the map's
    edge counting as a wall (the largest int32 where neither is in the array).

    ``at_border`` says which sides (bottom row, top row, left col, right col) of this
    array are the map's edge; the others border more map (a window of a local update).
    """
    bottom, top, left, right = at_border
    walled = np.pad(occupied, 1, constant_values=False)
    walled[0, :] |= bottom
    walled[-1, :] |= top
    walled[:, 0] |= left
    walled[:, -1] |= right
    if not walled.any():
        return np.full(occupied.shape, np.iinfo(np.int32).max, dtype=np.int32)
    return _squared_to_nearest(nearest_cells(walled), walled.shape)[1:-1, 1:-1]


def nearest_cells(occupied: np.ndarray) -> np.ndarray | None:
    """(2, H, W) row and column of each cell's nearest occupied cell (None: no obstacle)."""
    if not occupied.any():
        return None
    return ndimage.distance_transform_edt(~occupied, return_distances=False, return_indices=True)


def grid_nearest_cells(grid: OccupancyGrid) -> np.ndarray | None:
    """``nearest_cells`` of the grid's occupancy, computed once per grid (the grid is
    immutable, and every inflation radius and risk setting reads the same transform)."""
    cache = owned_cache(grid)
    if "nearest_occupied_cell" not in cache:
        nearest = nearest_cells(grid.occupied)
        if nearest is not None:
            nearest.setflags(write=False)  # shared by every fields of the grid
        cache["nearest_occupied_cell"] = nearest
    return cache["nearest_occupied_cell"]


def _squared_to_nearest(nearest: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """int32 squared distance in cells from each cell to its ``nearest`` cell: exact
    integers (int32 holds them on any map that fits in memory), whose root is what the
    EDT gives."""
    rows, cols = np.arange(shape[0], dtype=np.int32), np.arange(shape[1], dtype=np.int32)
    dr = nearest[0] - rows[:, None]
    dc = nearest[1] - cols[None, :]
    dr *= dr
    dc *= dc
    dr += dc
    return dr


def _walled_squared_cells(nearest: np.ndarray | None, shape: tuple[int, int]) -> np.ndarray:
    """What ``_squared_cells`` gives for a whole map, from the nearest occupied cells:
    the nearest of the map-edge wall (a full ring of cells, so straight across, a whole
    number of cells) and the nearest occupied cell."""
    h, w = shape
    rows, cols = np.arange(h, dtype=np.int32), np.arange(w, dtype=np.int32)
    wall = np.minimum(np.minimum(rows + 1, h - rows)[:, None], np.minimum(cols + 1, w - cols)[None, :])
    wall *= wall
    if nearest is None:
        return wall
    return np.minimum(_squared_to_nearest(nearest, shape), wall, out=wall)


def _compute(squared_cells: np.ndarray, resolution_m: float, config: Config) -> dict[str, np.ndarray]:
    """The fields from each cell's squared distance in cells to the nearest obstacle.

    Every field is a function of the clearance, capped where they all saturate, and a
    capped clearance takes only the few values sqrt(n) * res for whole n up to the cap's:
    so each field is worked out once per value, in a table, and the map reads its
    tables (one lookup a field instead of a chain of whole-map float operations)."""
    r = config.risk
    inflation = config.map.inflation_radius_m
    cap = _clearance_cap_m(config)
    top = int(np.ceil((cap / resolution_m) ** 2))  # the first squared distance at the cap
    n = np.minimum(squared_cells, top)
    # Tables over n = 0 .. top, each the formula of the field on that clearance.
    clearance = np.minimum(np.sqrt(np.arange(top + 1, dtype=np.float64)) * resolution_m, cap)
    inflated = clearance <= inflation + 1e-9
    free_c = np.maximum(clearance - inflation, 0.0)
    occupancy = np.where(inflated, 1.0, np.exp(-free_c / r.occupancy_decay_m))
    # Inflated cells are 1 whatever the passage is: the band's table says so, and the
    # passage is the larger of band and narrowness.
    boundary = np.where(inflated, 1.0, np.clip(1.0 - free_c / r.boundary_band_m, 0.0, 1.0))
    if r.narrow_passage_width_m > 0:
        narrow = np.clip(1.0 - 2.0 * clearance / (r.narrow_passage_width_m + 2 * inflation), 0.0, 1.0)
    else:
        narrow = np.zeros_like(clearance)
    # Local passage width: on the medial ridge clearance is a local maximum and the
    # passage width is about twice it; spread that ridge value over the passage (the
    # clearance rises with n, so the ridge's n gives the ridge's clearance).
    window = max(int(round(r.narrow_passage_width_m / resolution_m)) | 1, 3)
    ridge = square_maximum(n, window // 2)
    return {
        "inflated": inflated[n],
        "clearance_m": clearance[n],
        "occupancy_risk": occupancy[n],
        "passage_risk": np.maximum(boundary[n], narrow[ridge]),
    }


def _static_key(config: Config) -> tuple:
    """The config values the static fields read (``_compute`` and ``_clearance_cap_m``):
    a plan with other lambdas, planner or robot settings reuses them, a changed
    inflation or risk shape does not."""
    r = config.risk
    return (config.map.inflation_radius_m, r.occupancy_decay_m, r.boundary_band_m, r.narrow_passage_width_m)


def static_fields(grid: OccupancyGrid, config: Config) -> StaticFields:
    """All static fields of ``grid`` (inflation, clearance, O, S) in one vectorized pass.

    One feature transform gives both the clearance and each cell's nearest occupied
    cell (``nearest_occupied_cell``, which the braking and centring margins read).
    Computed once per grid and static-field settings and kept on the grid (it dies
    with it), so replanning on an unchanged map does not recompute them; the arrays
    are read-only because every plan on the map shares them."""
    per_grid = owned_cache(grid).setdefault("static_fields", {})
    key = _static_key(config)
    fields = per_grid.get(key)
    if fields is None:
        nearest = grid_nearest_cells(grid)
        arrays = _compute(_walled_squared_cells(nearest, grid.shape), grid.resolution_m, config)
        for value in arrays.values():
            value.setflags(write=False)
        fields = per_grid[key] = StaticFields(grid=grid, inflation_radius_m=config.map.inflation_radius_m,
                                              nearest_occupied_cell=nearest, **arrays)
    return fields


def dynamic_risk(grid: OccupancyGrid, movers: list[Mover], risk: RiskConfig) -> np.ndarray:
    """D_t in [0, 1]: max over movers and look-ahead steps of a growing Gaussian blob.

    Each blob is evaluated only in a window of 3 sigma around it, so the cost scales
    with the movers, not with the map.
    """
    out = np.zeros(grid.shape)
    if not movers:
        return out
    steps = np.arange(0.0, risk.prediction_horizon_s + 1e-9, risk.prediction_step_s)
    res = grid.resolution_m
    ox, oy = grid.origin_xy
    for m in movers:
        p = np.asarray(m.position_xy) + np.outer(steps, m.velocity_xy)
        sigma = m.radius_m + risk.mover_sigma_m + risk.mover_sigma_growth_mps * steps
        # Weight later predictions less: they are less certain to happen.
        weight = np.exp(-steps / max(risk.prediction_horizon_s, 1e-6))
        reach = 3.0 * sigma.max()
        lo = np.floor((p.min(axis=0) - reach - (ox, oy)) / res).astype(int)
        hi = np.ceil((p.max(axis=0) + reach - (ox, oy)) / res).astype(int) + 1
        c0, r0 = max(lo[0], 0), max(lo[1], 0)
        c1, r1 = min(hi[0], grid.width), min(hi[1], grid.height)
        if c0 >= c1 or r0 >= r1:
            continue
        xs = ox + (np.arange(c0, c1) + 0.5) * res
        ys = oy + (np.arange(r0, r1) + 0.5) * res
        dx = xs[None, None, :] - p[:, 0, None, None]
        dy = ys[None, :, None] - p[:, 1, None, None]
        blob = weight[:, None, None] * np.exp(-(dx * dx + dy * dy) / (2.0 * sigma[:, None, None] ** 2))
        np.maximum(out[r0:r1, c0:c1], blob.max(axis=0), out=out[r0:r1, c0:c1])
    return out


def risk_field(fields: StaticFields, movers: list[Mover], risk: RiskConfig) -> np.ndarray:
    """Phi of eq. 8 on the whole grid."""
    phi = fields.static_risk(risk)
    if movers and risk.lambda2 > 0:
        phi = phi + risk.lambda2 * dynamic_risk(fields.grid, movers, risk)
    return phi
