"""The guides of the IPC planner: shortest paths on grids weighted by the eq. 10 cost density.

    guide, which = first_guide(fields, density, start, goal, gp, graphs)   # None: unreachable
    guide, route, taut_route = length_bounded_guide(fields, density, start, goal, guide, edge_cost, gp)

The first guide is a *coarse guide*: a shortest path on a coarse 8-connected grid
(``guide_cell_m`` cells) whose edge weights are the cost density, so the first corridor
already avoids risky, narrow and cluttered regions. When the coarse grid finds no path
(only passages narrower than its cells), a connected-component labelling of the free
cells proves the goal unreachable at once, or a *pooled* coarse grid (a block is passable
if any of its cells is) shows roughly where the passages are; the full-resolution grid is
then searched only in a band of ``corridor_half_width_m`` around that pooled path (a band
of a few metres holds a small share of a 600 x 600 grid's cells, and the search's cost
with it), and over the whole grid only if the band misses. The length bound then keeps
the cost from buying a far longer route than needed (``length_bounded_guide``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy import ndimage

from workbench.core.footprint import spot_cells
from workbench.core.geometry import densify, path_length_m
from workbench.core.maps.grid import square_maximum
from workbench.core.planning.fillets import made_drivable, undrivable_poses
from workbench.core.planning.planners.base import PlanProblem
from workbench.core.planning.planners.cell_graph import STEPS, cell_graph, reweighted, shortest_chain
from workbench.core.planning.planners.cost import EdgeCost
from workbench.core.planning.planners.refinement import shortcut
from workbench.core.planning.smoothing import clean_polyline
from workbench.core.planning.smoothing_stage import smoothed
from workbench.core.planning.stages import StageClock

# ``length_bounded_guide``'s answer when it keeps the cost's guide although a route shorter
# by more than the detour budget exists, because the footprint tests rejected that one.
SHORTER_UNDRIVABLE = "cost, shorter undrivable"


class BoundedGuide(NamedTuple):
    """``length_bounded_guide``'s answer: the guide to sample around, which route it is
    ("cost", "length" or ``SHORTER_UNDRIVABLE``), and that route pulled taut (the
    polyline whose length the bound compared: the plan is held to it)."""

    path: np.ndarray
    route: str
    taut: np.ndarray


def _block_min(values: np.ndarray, f: int, ny: int, nx: int) -> np.ndarray:
    """The smallest value of each f x f block (blocks past the edge see +inf): one
    elementwise minimum per offset in the block, ten times faster than a reduction over
    the reshaped blocks' strided axes."""
    padded = np.full((ny * f, nx * f), np.inf)
    padded[: values.shape[0], : values.shape[1]] = values
    out = padded[0::f, 0::f].copy()
    for i in range(f):
        for j in range(f):
            if i or j:
                np.minimum(out, padded[i::f, j::f], out=out)
    return out


def _block_crossings(passable: np.ndarray, f: int, ny: int, nx: int) -> np.ndarray:
    """(8, ny, nx) flags: whether the fine grid crosses from each f x f block to its
    neighbour in each step of ``STEPS``: an edge-neighbour where two passable fine cells
    face each other across the shared side, a corner-neighbour where all four fine cells
    around the shared corner are passable (the fine search's diagonal needs both side
    cells). Every fine chain between blocks crosses this way, and a pair of blocks with
    passable cells but no crossing is not joined through their common side."""
    fine = np.zeros((ny * f, nx * f), dtype=bool)
    fine[: passable.shape[0], : passable.shape[1]] = passable
    last, first = slice(f - 1, -1, f), slice(f, None, f)  # each block's last and the next one's first row (column)
    across = (fine[:, last] & fine[:, first]).reshape(ny, f, nx - 1).any(axis=1)  # (i, j) <-> (i, j + 1)
    down = (fine[last, :] & fine[first, :]).reshape(ny - 1, nx, f).any(axis=2)  # (i, j) <-> (i + 1, j)
    corner = fine[last, last] & fine[first, first] & fine[last, first] & fine[first, last]  # rows i, i+1 x cols j, j+1
    out = np.zeros((len(STEPS), ny, nx), dtype=bool)
    for k, (dy, dx) in enumerate(STEPS):
        # The blocks this step leaves from: those with a neighbour in its direction.
        rows = slice(None) if dy == 0 else slice(None, -1) if dy > 0 else slice(1, None)
        cols = slice(None) if dx == 0 else slice(None, -1) if dx > 0 else slice(1, None)
        out[k][rows, cols] = across if dy == 0 else down if dx == 0 else corner
    return out


def coarse_guide(fields, density: np.ndarray, start_xy, goal_xy, cell_m: float, pooled: bool = False,
                 graphs: dict | None = None) -> np.ndarray | None:
    """Shortest path on a coarse 8-connected grid weighted by the cost density, or None.

    Coarse cells are blocks of whole grid cells (about ``cell_m`` wide). A coarse cell
    takes the density at its centre (inf when that point is blocked), or with
    ``pooled`` the smallest density in its block (optimistic: it finds passages narrower
    than a coarse cell, at the price of some that do not exist; the tree search checks).
    The pooled graph connects every pair of coarse cells that an 8-connected chain of
    finite fine cells connects, so when it has no path, no path exists at all.
    An edge costs its length times the mean density of its two ends; diagonals need both
    side cells passable. The coarse cells of start and goal take the density at start
    and goal, so the search can leave and enter them.

    ``graphs``, a dict that lives as long as ``density`` does not change (``cost_of``
    keeps one per map), keeps the coarse cells and their graph between plans: a replan
    then only re-weights the edges of the start and goal cells, unless those cells'
    passability differs from their centres' (then the graph is built afresh). The path
    is the same either way.
    """
    grid = fields.grid
    res = grid.resolution_m
    f = max(int(round(cell_m / res)), 1)
    cell_m = f * res
    h, w = grid.shape
    ny, nx = -(-h // f), -(-w // f)

    def sample(xy):  # a few points: read in place, not through a padded copy of the map
        return grid.lookup(density, xy, outside=np.inf)

    ox, oy = grid.origin_xy
    kept = None if graphs is None else graphs.get((f, pooled))
    if kept is None:
        cx = ox + (np.arange(nx) + 0.5) * cell_m
        cy = oy + (np.arange(ny) + 0.5) * cell_m
        centres = np.stack(np.meshgrid(cx, cy), axis=-1)  # (ny, nx, 2)
        if pooled:
            base = _block_min(density, f, ny, nx)
            steps = _block_crossings(np.isfinite(density), f, ny, nx)
        else:
            base, steps = sample(centres), None
    else:
        centres, base, steps, base_graph = kept

    def cell_of(xy):
        ix = int(np.clip((xy[0] - ox) // cell_m, 0, nx - 1))
        iy = int(np.clip((xy[1] - oy) // cell_m, 0, ny - 1))
        return iy, ix

    s_cell, g_cell = cell_of(start_xy), cell_of(goal_xy)
    value = base.copy()
    value[s_cell] = sample(np.asarray(start_xy, dtype=float))
    value[g_cell] = sample(np.asarray(goal_xy, dtype=float))
    if not (np.isfinite(value[s_cell]) and np.isfinite(value[g_cell])):
        return None
    if graphs is not None and kept is None:
        base_graph = cell_graph(base, cell_m, steps)
        graphs[(f, pooled)] = centres, base, steps, base_graph
    same_passability = all(np.isfinite(value[c]) == np.isfinite(base[c]) for c in (s_cell, g_cell))
    if graphs is not None and same_passability:
        graph = reweighted(base_graph, value, (s_cell, g_cell), cell_m)
    else:
        graph = cell_graph(value, cell_m, steps)
    between = shortest_chain(graph, s_cell, g_cell)
    if between is None:
        return None
    pts = centres[between[:, 0], between[:, 1]]
    return np.vstack([np.asarray(start_xy, dtype=float), pts, np.asarray(goal_xy, dtype=float)])


def fine_guide(fields, density: np.ndarray, start_xy, goal_xy, band: np.ndarray | None = None) -> np.ndarray | None:
    """Shortest path on the full-resolution 8-connected grid weighted by ``density``,
    through the cells of ``band`` only (a boolean mask; None: the whole map), or None.

    ``coarse_guide``'s graph at one cell per block, on ``density`` masked to the band:
    its nodes are the band's finite cells alone (see ``cell_graph``), so a band of a few
    metres costs a small share of a whole-grid search.
    """
    grid = fields.grid
    res = grid.resolution_m
    ox, oy = grid.origin_xy
    h, w = grid.shape

    def cell_of(xy):
        return (int(np.clip((xy[1] - oy) // res, 0, h - 1)), int(np.clip((xy[0] - ox) // res, 0, w - 1)))

    value = density if band is None else np.where(band, density, np.inf)
    between = shortest_chain(cell_graph(value, res), cell_of(start_xy), cell_of(goal_xy))
    if between is None:
        return None
    rows, cols = between.T
    pts = np.stack([ox + (cols + 0.5) * res, oy + (rows + 0.5) * res], axis=1)
    return np.vstack([np.asarray(start_xy, dtype=float), pts, np.asarray(goal_xy, dtype=float)])


def corridor_guide(fields, density: np.ndarray, start_xy, goal_xy, around_xy: np.ndarray, half_width_m: float) -> np.ndarray | None:
    """Full-resolution guide searched only within ``half_width_m`` of the path ``around_xy``.

    The pooled coarse guide says roughly where the narrow passages are; a fine search
    restricted to a band around it costs a fraction of the whole-map search::

        guide = corridor_guide(fields, density, start, goal, pooled_path, 1.5)
    """
    grid = fields.grid
    res = grid.resolution_m
    band = np.zeros(grid.shape, dtype=bool)
    ij = grid.world_to_cell(densify(around_xy, 0.5 * res))
    ix = np.clip(ij[:, 0], 0, grid.width - 1)
    iy = np.clip(ij[:, 1], 0, grid.height - 1)
    band[iy, ix] = True
    band = square_maximum(band, int(np.ceil(half_width_m / res)))
    return fine_guide(fields, density, start_xy, goal_xy, band)


def first_guide(fields, density, start, goal, gp, graphs: dict | None = None) -> tuple[np.ndarray | None, str]:
    """The guide before the tree has a solution, and which search found it (None: the goal
    is unreachable); ``graphs`` keeps the graphs of ``density`` (see ``coarse_guide``)."""
    guide = coarse_guide(fields, density, start, goal, gp.guide_cell_m, graphs=graphs)
    if guide is not None:
        return guide, "coarse"
    # Only passages narrower than a coarse cell connect start and goal, or none does.
    # Labelling the free cells (4-connected: the fine guide's diagonals need both side
    # cells free, so it connects exactly these components) decides which, in ~4 ms.
    # If connected, the pooled coarse grid (a block is passable if any of its cells
    # is) shows roughly where the passages are, and the full-resolution grid is
    # searched in a band around it, or, when the band misses, over the whole map.
    # The labels depend on the density only: kept with its graphs for the next plan.
    labels = None if graphs is None else graphs.get("labels")
    if labels is None:
        labels, _ = ndimage.label(np.isfinite(density))
        if graphs is not None:
            graphs["labels"] = labels
    (sx, sy), (gx, gy) = fields.grid.world_to_cell(np.array([start, goal]))
    if labels[sy, sx] != labels[gy, gx]:
        return None, "none"
    pooled = coarse_guide(fields, density, start, goal, gp.guide_cell_m, pooled=True, graphs=graphs)
    guide = None if pooled is None else corridor_guide(fields, density, start, goal, pooled, gp.corridor_half_width_m)
    if guide is not None:
        return guide, "corridor"
    return fine_guide(fields, density, start, goal), "fine"


def length_bounded_guide(fields, density, start, goal, guide: np.ndarray, edge_cost: EdgeCost, gp,
                         start_heading: float | None = None, config=None,
                         graphs: dict | None = None) -> BoundedGuide:
    """The first guide, or the cheapest route of the shortest route's corridor when the
    guide is more than ``gp.detour_budget`` times longer; which one ("cost" or "length",
    or ``SHORTER_UNDRIVABLE`` where the guide is kept because the shortest route failed the
    footprint tests: the pipeline then asks the robot's own pose lattice for a shorter one);
    and the chosen route pulled taut.

    The eq. 10 cost trades length for clearance without a bound: a passage barely wider
    than the margin can cost more than a long way round it, so the cheapest route may be
    a far longer homotopy class than needed. Two candidate routes are compared: the
    guide, and the cheapest route (full-resolution, eq. 10 density) within
    ``corridor_half_width_m`` of the shortest free route (see ``_shortest_route``).
    Both are pulled taut by the cost-keeping shortcut pass before their lengths are
    compared (first the shortest route itself, which is no longer than its corridor's
    cheapest: a guide within the budget of it needs no corridor search). Inside the
    budget the cost decides as before, so risk and clearance still choose among routes of
    similar length. With ``config``, the shorter route is taken
    only if the robot's footprint can drive it, as a polyline turning in place at its
    corners or along the curve the smoothing stage makes of it; where it cannot, that
    spot is blocked and the next shortest route is tried, ``length_bound_routes`` routes at most;
    where the blocked spots leave no route at all, every route passes them (the guide's
    too) and the shortest is taken.
    ``graphs`` (see ``coarse_guide``) also keeps the length-only density and its graphs,
    and the answer itself: it depends on nothing else than the arguments, and a replan on
    the same map (the pipeline's search again after a failed curve) asks the same::

        guide, which, taut_route = length_bounded_guide(fields, density, start, goal, guide, edge_cost, gp)
    """
    key = ("length bound", tuple(map(float, start)), tuple(map(float, goal)), start_heading, guide.tobytes(), gp, config)
    if graphs is not None and key in graphs:
        return graphs[key]
    answer = _length_bounded_guide(fields, density, start, goal, guide, edge_cost, gp, start_heading, config, graphs)
    if graphs is not None:
        for polyline in (answer.path, answer.taut):
            polyline.setflags(write=False)  # shared by the plans that ask again
        graphs[key] = answer
    return answer


def _length_bounded_guide(fields, density, start, goal, guide, edge_cost, gp, start_heading, config, graphs):
    """``length_bounded_guide`` computed afresh."""
    taut_guide = taut(guide, edge_cost, gp, start_heading)
    length_cost = path_length_m(taut_guide)
    # No route is shorter than the straight line: a guide within the budget of it is kept
    # whatever the candidate would be, so the candidate's searches are not run at all.
    if length_cost <= gp.detour_budget * math.dist(start, goal):
        return BoundedGuide(guide, "cost", taut_guide)
    # The length-only density depends on the density's free cells alone: kept with its graphs.
    length_graphs = None if graphs is None else graphs.setdefault("length_only", {})
    length_only = None if length_graphs is None else length_graphs.get("density")
    if length_only is None:
        length_only = np.where(np.isfinite(density), 1.0, np.inf)
        if length_graphs is not None:
            length_only.setflags(write=False)  # shared by every plan on these fields
            length_graphs["density"] = length_only
    # A shorter route the footprint cannot drive (a gap the centre fits through but the
    # robot cannot turn in) is blocked at the spot where it cannot, for this search only,
    # and the next shortest route is tried: ``length_bound_routes`` routes at most.
    attempts = gp.length_bound_routes if config is not None else 1
    shortest = None  # the first route found, the shortest, as a BoundedGuide
    kept = "cost"  # what keeping the guide means: SHORTER_UNDRIVABLE once the shortest is rejected
    for attempt in range(attempts):
        route = _shortest_route(fields, length_only, start, goal, gp, length_graphs if attempt == 0 else None)
        if route is None:
            # With the spots blocked no route is left: every route, the guide's too, passes
            # them, so they cannot be the reason to keep a longer one; the smoothing stage
            # meets them on either
            return shortest if shortest is not None else BoundedGuide(guide, kept, taut_guide)
        cost_here = edge_cost if attempt == 0 else EdgeCost(fields.grid, density)
        # The cheapest route of this route's corridor trades length for clearance inside
        # it, so pulled taut it is no shorter than the route itself pulled taut (up to
        # the greedy shortcut's slack): a guide within the budget of the route is kept
        # without the corridor's search.
        if length_cost <= gp.detour_budget * path_length_m(taut(route, cost_here, gp, start_heading)):
            return BoundedGuide(guide, kept, taut_guide)
        # density and the length-only density are passable on the same cells: the band
        # around the route holds a route on density too
        alt = corridor_guide(fields, density, start, goal, route, gp.corridor_half_width_m)
        taut_alt = taut(alt, cost_here, gp, start_heading)
        bounded = BoundedGuide(alt, "length", taut_alt)
        if shortest is None:
            shortest = bounded
        if length_cost <= gp.detour_budget * path_length_m(taut_alt):
            return BoundedGuide(guide, kept, taut_guide)
        if config is None:
            return bounded
        bad = undrivable_poses(made_drivable(taut_alt, fields, config), fields, config.robot)
        if len(bad) == 0:
            return bounded
        # Turning in place at every corner is stricter than the smoothing stage: a curve
        # through the corners may clear where the footprint turning on the spot does not,
        # so a route the polyline test rejects is put through the stage itself (about
        # what a plan costs, paid only on maps whose shorter routes fail the first test).
        _, why, _, where = smoothed(taut_alt, PlanProblem(fields, start, goal), config, StageClock())
        if not why:
            return bounded
        # The shortest route is blocked where its curve fails, the next ones where their
        # polylines do: blocking both spots cut drivable routes off on development maps.
        spot = where if where is not None and attempt == 0 else bad[0]
        kept = SHORTER_UNDRIVABLE
        cells = spot_cells(fields, spot, [start, goal], config)
        if cells is None:
            break
        density, length_only = density.copy(), length_only.copy()
        density[cells] = np.inf
        length_only[cells] = np.inf
    return BoundedGuide(guide, kept, taut_guide)


def taut(route: np.ndarray, edge_cost: EdgeCost, gp, start_heading: float | None) -> np.ndarray:
    """A grid route pulled taut by the cost-keeping shortcut, over its corners: a chain of
    cells has a vertex per cell, and its collinear ones carry no corner, only shorten how
    far each shortcut step reaches within ``shortcut_window`` vertices."""
    return shortcut(clean_polyline(route), edge_cost, gp.gamma, gp.shortcut_window, start_heading)


def _shortest_route(fields, length_only, start, goal, gp, length_graphs) -> np.ndarray | None:
    """The shortest free route at full resolution (on ``length_only``), or None.

    It is searched in a band around the shortest route of a pooled coarse grid, which
    only places the band: first on blocks of ``length_bound_cell_m``, a quarter of the
    guide's search. A pooled route is optimistic (a block is passable if any cell is),
    and on larger blocks it more often threads blocks no chain of fine cells joins, so
    where its band misses, the pooled route on the guide's finer blocks is tried; then
    that band is widened once, and where no fine route runs near it at all (dense maps)
    the whole grid is searched. ``length_graphs`` keeps the pooled graphs of an
    unchanged ``length_only``.
    """
    width = gp.corridor_half_width_m
    for cell_m in dict.fromkeys((gp.length_bound_cell_m, gp.guide_cell_m)):
        pooled = coarse_guide(fields, length_only, start, goal, cell_m, pooled=True, graphs=length_graphs)
        if pooled is None:
            return None  # the pooled grid joins every pair of blocks the fine grid does
        fine = corridor_guide(fields, length_only, start, goal, pooled, width)
        if fine is not None:
            return fine
    fine = corridor_guide(fields, length_only, start, goal, pooled, 3.0 * width)
    if fine is None:
        fine = fine_guide(fields, length_only, start, goal)
    return fine
