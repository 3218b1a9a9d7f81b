"""Paths for the robot's centre: how a push manoeuvre reaches its mRegion, and how a drive
goes through clutter.

A push manoeuvre (planner_backend/guidance/manoeuvres.py) must bring the robot to where it stands to push,
often on the far side of the body from where the robot is. The way there is planned here, on a
grid over a window around the robot and its goal: the rectangles of the fixed and movable bodies
are rasterised, scipy's Euclidean distance transform gives every cell its clearance, cells with
room for the robot are nodes of an 8-connected graph whose edges cost their length, more where
clearance is small (so paths keep off walls where they can), scipy's Dijkstra finds the path and
line-of-sight pruning leaves its corners. The planner's own validity checking still judges every
step; a grid path only says where to steer.

`soft_path` also goes *through* movable bodies, at a price: a minimum-constraint-removal path
(Hauser 2014) on the grid, where a cell from which the robot's disc overlaps a movable body costs
what moving the body out of the way costs there (how far it must go, times its friction against
the robot's force) and is closed where the knowledge says the body cannot go that far that way,
or may not be touched from there (Movable). Gaps narrower than the robot between light boxes
are then a passage at the price of wedging them apart, a heavy chain is not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from kb.planar import beyond_sides, frame_of, in_frame, inside_convex, pushed_from, signed_distance

#: Grid cell side (m).
RESOLUTION = 0.05
#: Clearance beyond the robot's radius that a cell needs to be free (m): paths keep the first
#: where they can, the second where the way is narrower.
MARGINS = (0.06, 0.01)
#: Clearance beyond the radius below which edges cost more, up to PENALTY times their length (m).
COMFORT = 0.15
PENALTY = 2.0
#: How far around the start and the goal the window reaches (m).
WINDOW = 1.0
#: Clearance beyond the radius (m) a soft path keeps from movable bodies before it pays for them.
SOFT_MARGIN = 0.03
#: What a cell costs per unit of pushing (effort times depth in robot diameters), in lengths.
PUSH_PRICE = 4.0


@dataclass(frozen=True)
class Movable:
    """A movable body as a soft path sees it: its rectangle (corners counter-clockwise, the first
    the body frame's (-x, -y) corner), and by push direction of its own frame (`+x`: the push of a
    robot beside its -x face) whether the robot may touch it from there (`contact`), how far the
    push can carry it (`travel`, m) and the friction to overcome then, over the robot's force
    (`effort`): what κ says of its mRegions."""

    rect: np.ndarray
    contact: dict
    travel: dict
    effort: dict

_STEPS = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1))


class GridNavigator:
    """Paths between points of a workspace with fixed rectangles, for a disc of `radius`.

    Rectangles are (4, 2) arrays of corners, counter-clockwise; `path` takes the movable ones of
    the moment besides the fixed ones given here."""

    def __init__(self, workspace, fixed_rectangles, radius: float, resolution: float = RESOLUTION):
        self.workspace = tuple(float(v) for v in workspace)
        self.radius = radius
        self.resolution = resolution
        self.fixed = [np.asarray(r, dtype=float) for r in fixed_rectangles]
        self._fixed_boxes = np.array([[r[:, 0].min(), r[:, 1].min(), r[:, 0].max(), r[:, 1].max()]
                                      for r in self.fixed]).reshape(-1, 4)
        # scipy.ndimage is imported by a navigator, not with this module: it takes longer to
        # import than most plans take, and only push manoeuvres make a navigator (before the
        # planner's clock starts).
        from scipy import ndimage

        self._distance_transform = ndimage.distance_transform_edt

    def _clearance(self, occupied: np.ndarray) -> np.ndarray:
        """Distance (m) from each inner cell of the padded grid `occupied` to the nearest
        occupied cell."""
        return self._distance_transform(~occupied)[1:-1, 1:-1] * self.resolution

    def path(self, start, goal, movable_rectangles=()) -> list[tuple[float, float]] | None:
        """Waypoints from `start` to `goal` (both included), or None when the goal cannot be
        reached within the window around them."""
        res, radius = self.resolution, self.radius
        (sx, sy), (gx, gy) = start, goal
        window, xs, ys, occupied = self._window(start, goal)
        for rect in self._near(window) + [np.asarray(r, dtype=float) for r in movable_rectangles]:
            _rasterise(rect, xs, ys, window, occupied[1:-1, 1:-1])
        clearance = self._clearance(occupied)
        found = _widest_path(clearance, np.zeros(clearance.shape, dtype=bool), radius, start, goal, xs, ys, res)
        if found is None:
            return None
        free, cells = found
        corners = _prune([(float(xs[i]), float(ys[j])) for i, j in cells], free, xs, ys, res)
        return [(sx, sy)] + corners[1:-1] + [(gx, gy)]

    def soft_path(self, start, goal, movables=(), obstacles=()) -> tuple[list, float] | None:
        """Waypoints from `start` to `goal` that may cross the `movables` (Movable) at the price
        of moving them, around the fixed rectangles and `obstacles` (more rectangles), and the
        price paid on the way (0: a free path); None when there is none within the window."""
        res, radius = self.resolution, self.radius
        (sx, sy), (gx, gy) = start, goal
        grid = self._window(start, goal)
        (wx0, wy0, wx1, wy1), xs, ys, occupied = grid
        for rect in self._near((wx0, wy0, wx1, wy1)) + [np.asarray(r, dtype=float) for r in obstacles]:
            _rasterise(rect, xs, ys, (wx0, wy0, wx1, wy1), occupied[1:-1, 1:-1])
        clearance = self._clearance(occupied)
        price = np.zeros(clearance.shape)
        closed = np.zeros(clearance.shape, dtype=bool)
        for movable in movables:
            _price(movable, xs, ys, radius + SOFT_MARGIN, 2 * radius, price, closed)
        found = _widest_path(clearance, closed, radius, start, goal, xs, ys, res, PUSH_PRICE * price)
        if found is None:
            return None
        free, cells = found
        points = [(float(xs[i]), float(ys[j])) for i, j in cells]
        paid = float(sum(price[c] for c in cells)) * res
        corners = _prune(points, free & (price == 0), xs, ys, res, keep=price > 0)
        return [(sx, sy)] + corners[1:-1] + [(gx, gy)], paid

    def _window(self, start, goal):
        """The grid over the window around `start` and `goal`: its bounds, cell centres and an
        occupancy array with a ring of cells around it, wall where the workspace ends."""
        res, radius = self.resolution, self.radius
        (sx, sy), (gx, gy) = start, goal
        x0, y0, x1, y1 = self.workspace
        reach = WINDOW + radius
        wx0, wy0 = max(x0, min(sx, gx) - reach), max(y0, min(sy, gy) - reach)
        wx1, wy1 = min(x1, max(sx, gx) + reach), min(y1, max(sy, gy) + reach)
        nx, ny = max(1, math.ceil((wx1 - wx0) / res)), max(1, math.ceil((wy1 - wy0) / res))
        xs = wx0 + (np.arange(nx) + 0.5) * res
        ys = wy0 + (np.arange(ny) + 0.5) * res
        occupied = np.zeros((nx + 2, ny + 2), dtype=bool)
        occupied[0, :] = wx0 <= x0
        occupied[-1, :] = wx1 >= x1
        occupied[:, 0] |= wy0 <= y0
        occupied[:, -1] |= wy1 >= y1
        return (wx0, wy0, wx1, wy1), xs, ys, occupied

    def fixed_near(self, point, distance: float) -> list[np.ndarray]:
        """The fixed rectangles whose bounding boxes come within `distance` of `point`."""
        x, y = point
        return self._near((x - distance, y - distance, x + distance, y + distance))

    def _near(self, window) -> list[np.ndarray]:
        wx0, wy0, wx1, wy1 = window
        b = self._fixed_boxes
        near = np.nonzero((b[:, 0] < wx1) & (b[:, 2] > wx0) & (b[:, 1] < wy1) & (b[:, 3] > wy0))[0]
        return [self.fixed[i] for i in near]



def _rasterise(rect: np.ndarray, xs, ys, window, occupied) -> None:
    """Mark the cells whose centres lie in the convex, counter-clockwise `rect`."""
    wx0, wy0, wx1, wy1 = window
    bx0, by0 = rect.min(axis=0)
    bx1, by1 = rect.max(axis=0)
    if bx1 < wx0 or bx0 > wx1 or by1 < wy0 or by0 > wy1:
        return
    i0, i1 = np.searchsorted(xs, bx0), np.searchsorted(xs, bx1, side="right")
    j0, j1 = np.searchsorted(ys, by0), np.searchsorted(ys, by1, side="right")
    if i0 >= i1 or j0 >= j1:
        return
    px, py = np.meshgrid(xs[i0:i1], ys[j0:j1], indexing="ij")
    occupied[i0:i1, j0:j1] |= inside_convex(rect, px, py)


def _widest_path(clearance, closed, radius, start, goal, xs, ys, res, extra=None):
    """The grid path (`_grid_path`) from `start` to `goal` with the first of MARGINS that joins
    them, over the cells that clear the robot by it and are not `closed`, and those cells; None
    when no margin does."""
    for margin in MARGINS:
        free = (clearance >= radius + margin) & ~closed
        start_cell = _nearest_free(free, xs, ys, *start, res)
        goal_cell = _nearest_free(free, xs, ys, *goal, res)
        if start_cell is None or goal_cell is None:
            continue
        cells = _grid_path(free, clearance - radius, start_cell, goal_cell, res, extra)
        if cells is not None:
            return free, cells
    return None


def _nearest_free(free, xs, ys, x, y, res, search: float = 0.15):
    """The free cell nearest to (x, y) within `search` metres, or None."""
    i = int(np.clip(np.searchsorted(xs, x) - 1, 0, len(xs) - 1))
    j = int(np.clip(np.searchsorted(ys, y) - 1, 0, len(ys) - 1))
    k = math.ceil(search / res)
    i0, i1, j0, j1 = max(0, i - k), min(len(xs), i + k + 2), max(0, j - k), min(len(ys), j + k + 2)
    sub = free[i0:i1, j0:j1]
    if not sub.any():
        return None
    ii, jj = np.nonzero(sub)
    d = (xs[ii + i0] - x) ** 2 + (ys[jj + j0] - y) ** 2
    best = int(np.argmin(d))
    if d[best] > (search + res) ** 2:
        return None
    return int(ii[best] + i0), int(jj[best] + j0)


def _grid_path(free, spare, start, goal, res, extra=None):
    """Dijkstra over the free cells, 8-connected; edges cost length x (1 + penalty near walls +
    `extra`, a cost per cell)."""
    nx, ny = free.shape
    index = np.full(free.shape, -1, dtype=np.int64)
    index[free] = np.arange(int(free.sum()))
    cost = 1.0 + PENALTY * np.clip((COMFORT - spare) / COMFORT, 0.0, 1.0)
    if extra is not None:
        cost = cost + extra
    rows, cols, weights = [], [], []
    for di, dj in _STEPS:
        a = free[max(0, -di):nx - max(0, di), max(0, -dj):ny - max(0, dj)]
        b = free[max(0, di):nx - max(0, -di), max(0, dj):ny - max(0, -dj)]
        both = a & b
        ia = index[max(0, -di):nx - max(0, di), max(0, -dj):ny - max(0, dj)][both]
        ib = index[max(0, di):nx - max(0, -di), max(0, dj):ny - max(0, -dj)][both]
        ca = cost[max(0, -di):nx - max(0, di), max(0, -dj):ny - max(0, dj)][both]
        cb = cost[max(0, di):nx - max(0, -di), max(0, dj):ny - max(0, -dj)][both]
        rows.append(ia)
        cols.append(ib)
        weights.append(math.hypot(di, dj) * res * 0.5 * (ca + cb))
    n = int(free.sum())
    graph = csr_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))
    source, target = index[start], index[goal]
    distances, predecessors = dijkstra(graph, indices=source, return_predecessors=True)
    if not np.isfinite(distances[target]):
        return None
    cell_of = np.argwhere(free)  # row k: the (i, j) of node k (index numbers cells in this order)
    path, node = [], target
    while node >= 0:
        path.append(tuple(int(v) for v in cell_of[node]))
        node = predecessors[node] if node != source else -1
    return path[::-1]


def _visible(a, b, free, xs, ys, res) -> bool:
    """Every point of segment a-b lies in a free cell (sampled at half a cell)."""
    n = max(1, math.ceil(math.dist(a, b) / (0.5 * res)))
    t = np.linspace(0.0, 1.0, n + 1)
    px, py = a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])
    i = np.clip(((px - xs[0]) / res + 0.5).astype(int), 0, len(xs) - 1)
    j = np.clip(((py - ys[0]) / res + 0.5).astype(int), 0, len(ys) - 1)
    return bool(free[i, j].all())


def _prune(points, free, xs, ys, res, keep=None):
    """The path's corners: from each kept point, the farthest later point in sight. Points on
    cells of `keep` are kept as they are (a soft path's way through bodies is its own): a
    straight stretch ends at the first of them."""
    kept_flags = [False] * len(points) if keep is None else keep[_cells(points, xs, ys, res)].tolist()
    kept, k = [points[0]], 0
    while k < len(points) - 1:
        far = next((j for j in range(k + 1, len(points) - 1) if kept_flags[j]), len(points) - 1)
        while far > k + 1 and not _visible(points[k], points[far], free, xs, ys, res):
            far -= 1
        kept.append(points[far])
        k = far
    return kept


def _cells(points, xs, ys, res) -> tuple[np.ndarray, np.ndarray]:
    """The grid cells (rows, columns) of `points`, each the nearest cell centre's."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    i = np.clip(np.round((p[:, 0] - xs[0]) / res), 0, len(xs) - 1).astype(int)
    j = np.clip(np.round((p[:, 1] - ys[0]) / res), 0, len(ys) - 1).astype(int)
    return i, j


def _price(movable: Movable, xs, ys, reach: float, diameter: float, price, closed) -> None:
    """Add to `price` what moving `movable` out of the robot's way costs from each cell whose disc
    of radius `reach` overlaps it (its effort times how far it must go, in diameters), and close
    the cells from which the robot may not touch it, or it cannot go so far (its travel)."""
    rect = np.asarray(movable.rect, dtype=float)
    centre, u, v, (hx, hy) = frame_of(rect)
    low, high = rect.min(axis=0) - reach, rect.max(axis=0) + reach
    i0, i1 = np.searchsorted(xs, low[0]), np.searchsorted(xs, high[0], side="right")
    j0, j1 = np.searchsorted(ys, low[1]), np.searchsorted(ys, high[1], side="right")
    if i0 >= i1 or j0 >= j1:
        return
    px, py = np.meshgrid(xs[i0:i1] - centre[0], ys[j0:j1] - centre[1], indexing="ij")
    lx, ly = in_frame(px, py, u, v)
    ex, ey = beyond_sides(lx, ly, (hx, hy))
    signed = signed_distance(ex, ey)
    need = reach - signed  # how far the body must go for the disc to pass
    touched = need > 0
    # the faces the robot stands beside (inside the body: the nearest face)
    side_x = np.where(ex > 0, np.sign(lx), np.where((ex <= 0) & (ey <= 0) & (ex >= ey), np.sign(lx), 0))
    side_y = np.where(ey > 0, np.sign(ly), np.where((ex <= 0) & (ey <= 0) & (ey > ex), np.sign(ly), 0))
    allowed = np.ones(need.shape, dtype=bool)
    room = np.zeros(need.shape)
    effort = np.zeros(need.shape)
    for axis, side in ((0, side_x), (1, side_y)):
        for sign in (-1, 1):
            direction = pushed_from(sign, axis)
            here = side == sign
            allowed &= ~here | movable.contact[direction]
            better = here & (movable.travel[direction] > room)
            room = np.where(better, movable.travel[direction], room)
            effort = np.where(better, movable.effort[direction], effort)
    blocked = touched & (~allowed | (room < need))
    cost = np.where(touched & ~blocked, effort * need / diameter, 0.0)
    price[i0:i1, j0:j1] += cost
    closed[i0:i1, j0:j1] |= blocked
