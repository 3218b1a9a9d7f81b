"""The one planar geometry of the Python side: rectangles of bodies (corners, frames, bounding
boxes, distances of points from them), push directions in a body's frame, sweeps of a rectangle
against convex polygons, polylines, walls around a workspace, and the region letter of a point.

The rule base has its own, for its rules (prolog_rules/rectangles.pl); tests/test_planar.py holds
this one to it on random rectangles. Its constants (the contact slop, the depth of an mRegion) are
the rule base's, asked through the knowledge base (`KnowledgeBase.constants`) and passed in as
arguments, never written here.

Rectangles are (4, 2) arrays of corners, counter-clockwise from the body frame's (-x, -y) corner,
the order of rectangles:frame_rectangle/6; a body's pose is (x, y, yaw), its size given as half
sizes (hx, hy).
"""

from __future__ import annotations

import math

import numpy as np
import shapely

#: The push directions of a body's frame, in the order of mregions:push_direction/1: `+x` moves
#: the body along its +x axis (the robot beside its -x face).
PUSH_DIRECTIONS = ("+x", "-x", "+y", "-y")
_UNITS = {"+x": (1.0, 0.0), "-x": (-1.0, 0.0), "+y": (0.0, 1.0), "-y": (0.0, -1.0)}
#: Below this a rectangle's cos or sin is 0: a box turned by a right angle has exactly the
#: corners of its turned extent (as shapely's rotate gives them).
_ROUNDED = 2.5e-16
#: The corners of a rectangle of half sizes (1, 1), in the order of its corners.
_SIGNS = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])


# --- push directions ------------------------------------------------------------------------


def axis_of(direction: str) -> int:
    """0 for a push along the body's x axis (`+x`, `-x`), 1 along its y axis."""
    return 0 if direction[1] == "x" else 1


def pushed_from(side: int, axis: int) -> str:
    """The push direction of a robot beside the body's `side` (-1 or 1) of its `axis` (0 or 1):
    beside the -x face it pushes `+x`."""
    return ("-" if side > 0 else "+") + "xy"[axis]


def push_axis(yaw: float, direction: str) -> np.ndarray:
    """The world unit vector of a push `direction` of a body at `yaw` (rectangles:frame_axis/3)."""
    dx, dy = _UNITS[direction]
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * dx - s * dy, s * dx + c * dy])


# --- rectangles -----------------------------------------------------------------------------


def rectangles(poses, halves) -> np.ndarray:
    """(p, 4, 2): the corners of p boxes of poses (p, 3) and half sizes (p, 2)."""
    poses, halves = np.asarray(poses, dtype=float), np.asarray(halves, dtype=float)
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    c = np.where(np.abs(c) < _ROUNDED, 0.0, c)[:, None]
    s = np.where(np.abs(s) < _ROUNDED, 0.0, s)[:, None]
    local = _SIGNS[None, :, :] * halves[:, None, :]
    x = local[..., 0] * c - local[..., 1] * s + poses[:, 0, None]
    y = local[..., 0] * s + local[..., 1] * c + poses[:, 1, None]
    return np.stack([x, y], axis=-1)


def rectangle(pose, half) -> np.ndarray:
    """The (4, 2) corners of one box of half sizes `half` at `pose`."""
    return rectangles(np.reshape(pose, (1, 3)), np.reshape(half, (1, 2)))[0]


def bounding_extents(yaws, halves) -> np.ndarray:
    """(p, 2): the half sizes of the axis-aligned bounding boxes of boxes turned by `yaws`."""
    c, s = np.abs(np.cos(yaws)), np.abs(np.sin(yaws))
    hx, hy = halves[:, 0], halves[:, 1]
    return np.column_stack([c * hx + s * hy, s * hx + c * hy])


def box_gaps(low, high, others_low, others_high) -> np.ndarray:
    """(n, m): the gap between each of n axis-aligned boxes (`low`, `high` corners, (n, 2)) and
    each of m others, the larger of the gaps along x and y (0 where they overlap)."""
    return np.maximum(np.maximum(low[:, None, :] - others_high[None, :, :],
                                 others_low[None, :, :] - high[:, None, :]).max(axis=-1), 0.0)


def mean_radius(size, samples: int = 64) -> float:
    """Mean distance of a rectangle's points from its centre (the lever arm of floor friction)."""
    sx, sy = size
    u = (np.arange(samples) + 0.5) / samples - 0.5
    xs, ys = np.meshgrid(u * sx, u * sy)
    return float(np.hypot(xs, ys).mean())


def wall_boxes(workspace, thickness: float) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """(centre, half sizes) of the four boxes `thickness` thick just outside the workspace
    rectangle, the lower and upper ones reaching past its corners."""
    x0, y0, x1, y1 = workspace
    t = thickness
    return [(((x0 + x1) / 2, y0 - t / 2), ((x1 - x0) / 2 + t, t / 2)),
            (((x0 + x1) / 2, y1 + t / 2), ((x1 - x0) / 2 + t, t / 2)),
            ((x0 - t / 2, (y0 + y1) / 2), (t / 2, (y1 - y0) / 2)),
            ((x1 + t / 2, (y0 + y1) / 2), (t / 2, (y1 - y0) / 2))]


# --- points and rectangles ------------------------------------------------------------------


def frame_of(rect: np.ndarray):
    """The frame of a rectangle given by its corners: (centre, unit x axis, unit y axis, half
    sizes), the axes along its first and its last edge from its first corner."""
    centre = rect.mean(axis=0)
    u, v = rect[1] - rect[0], rect[3] - rect[0]
    hx, hy = float(np.hypot(*u)) / 2, float(np.hypot(*v)) / 2
    return centre, u / (2 * hx), v / (2 * hy), (hx, hy)


def in_frame(dx, dy, u, v):
    """The coordinates, along the unit axes `u` and `v` of a frame, of the offsets (dx, dy)
    from its origin (numbers or arrays)."""
    return dx * u[0] + dy * u[1], dx * v[0] + dy * v[1]


def beyond_sides(lx, ly, half):
    """How far points at frame coordinates (lx, ly) lie beyond the sides of a rectangle of half
    sizes `half` centred there, along each axis (negative: between those sides)."""
    return np.abs(lx) - half[0], np.abs(ly) - half[1]


def signed_distance(ex, ey):
    """The distance of points from a rectangle, from how far beyond its sides they lie
    (`beyond_sides`): positive outside, minus the depth inside."""
    outside = np.hypot(np.maximum(ex, 0.0), np.maximum(ey, 0.0))
    return np.where((ex > 0) | (ey > 0), outside, np.maximum(ex, ey))


def distance_to(rect: np.ndarray, point) -> float:
    """Distance from `point` to the rectangle of corners `rect` (0 inside)."""
    centre, u, v, half = frame_of(rect)
    ex, ey = beyond_sides(*in_frame(point[0] - centre[0], point[1] - centre[1], u, v), half)
    return float(np.hypot(max(ex, 0.0), max(ey, 0.0)))


def distances_and_normals(point, centres, yaws, halves) -> tuple[np.ndarray, np.ndarray]:
    """For rectangles of centres (n, 2), yaws (n,) and half sizes (n, 2): the distance from
    `point` to each (0 inside) and the unit vector from each one's nearest point toward `point`
    (out through the nearest side when inside)."""
    c, s = np.cos(yaws), np.sin(yaws)
    d = np.asarray(point, dtype=float) - centres
    u = c * d[:, 0] + s * d[:, 1]
    v = -s * d[:, 0] + c * d[:, 1]
    du = u - np.clip(u, -halves[:, 0], halves[:, 0])
    dv = v - np.clip(v, -halves[:, 1], halves[:, 1])
    distance = np.hypot(du, dv)
    inside = distance == 0.0
    if inside.any():  # out through the nearest side
        through_u = halves[:, 0] - np.abs(u) < halves[:, 1] - np.abs(v)
        du = np.where(inside & through_u, np.copysign(1.0, u), du)
        dv = np.where(inside & ~through_u, np.copysign(1.0, v), dv)
    norm = np.hypot(du, dv)
    away = np.column_stack([c * du - s * dv, s * du + c * dv]) / norm[:, None]
    return distance, away


def inside_convex(polygon, x, y, tolerance: float = 0.0):
    """Whether the points (x, y) (numbers or arrays) lie in the convex, counter-clockwise
    `polygon`, its boundary included (and points within `tolerance` of it, in units of its edges'
    lengths)."""
    inside = True
    n = len(polygon)
    for i in range(n):
        (ax, ay), (bx, by) = polygon[i], polygon[(i + 1) % n]
        inside = inside & ((bx - ax) * (y - ay) - (by - ay) * (x - ax) >= -tolerance)
    return inside


# --- sweeps of a rectangle against convex polygons ------------------------------------------


def _edge_normals(shapes: np.ndarray) -> np.ndarray:
    """(..., k, 2): the unit normals of the edges of convex polygons (..., k, 2)."""
    edges = np.roll(shapes, -1, axis=-2) - shapes
    normals = np.stack([-edges[..., 1], edges[..., 0]], axis=-1)
    return normals / np.linalg.norm(normals, axis=-1, keepdims=True)


def overlapping(polygons: np.ndarray, others: np.ndarray, slop: float) -> np.ndarray:
    """(p,): whether each convex polygon (p, k, 2), counter-clockwise, overlaps the convex
    polygon beside it in `others` (p, m, 2) by more than `slop` along every separating axis (as
    `overlap_intervals` of no motion; rectangles:rectangles_overlap/3 for two rectangles)."""
    axes = np.concatenate([_edge_normals(polygons), _edge_normals(others)], axis=1)
    a = np.einsum("pkd,pvd->pkv", axes, polygons)
    b = np.einsum("pkd,pvd->pkv", axes, others)
    return ((a.min(-1) < b.max(-1) - slop) & (b.min(-1) < a.max(-1) - slop)).all(axis=1)


def overlap_intervals(rect: np.ndarray, unit: np.ndarray, polygons: np.ndarray, slop: float) -> np.ndarray:
    """(m, 2): for each convex polygon of `polygons` (m, k, 2), the translations s along `unit`
    for which `rect` + s·unit overlaps it by more than `slop` (an empty interval, low >= high,
    when never): separating axes of the moving rectangle against each polygon, as
    rectangles:first_contact/5 finds them."""
    m, k = polygons.shape[:2]
    axes = np.concatenate([np.broadcast_to(_edge_normals(rect), (m, 4, 2)), _edge_normals(polygons)], axis=1)
    a = np.einsum("mkd,pd->mkp", axes, rect)
    b = np.einsum("mkd,mpd->mkp", axes, polygons)
    a_min, a_max, b_min, b_max = a.min(-1), a.max(-1), b.min(-1), b.max(-1)
    v = axes @ unit  # (m, 4 + k)
    moving = np.abs(v) > 1e-12
    static_overlap = (a_min < b_max - slop) & (b_min < a_max - slop)
    never = (~moving & ~static_overlap).any(axis=1)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        enter = np.where(moving, (b_min + slop - a_max) / v, -np.inf)
        leave = np.where(moving, (b_max - slop - a_min) / v, np.inf)
    lo = np.where(moving, np.minimum(enter, leave), -np.inf).max(axis=1)
    hi = np.where(moving, np.maximum(enter, leave), np.inf).min(axis=1)
    return np.column_stack([np.where(never, 0.0, lo), np.where(never, 0.0, hi)])


def clearing_distance(rect: np.ndarray, unit: np.ndarray, polygons: np.ndarray, slop: float) -> float:
    """The least s >= 0 for which `rect` + s·unit overlaps none of `polygons` by more than `slop`."""
    s = 0.0
    for low, high in sorted(map(tuple, overlap_intervals(rect, unit, polygons, slop))):
        if low < high and low <= s < high:
            s = high
    return s


# --- polylines ------------------------------------------------------------------------------


def path_length(path) -> float:
    """The length of a polyline of points."""
    return sum(math.dist(a, b) for a, b in zip(path, path[1:]))


def straightness(robot, waypoints) -> float:
    """(1 + cos θ) / 2 of the turn θ the path makes at its next waypoint: 1 straight on, 0 back."""
    a, b = waypoints[0] - robot, waypoints[1] - waypoints[0]
    norms = float(np.hypot(*a)) * float(np.hypot(*b))
    return 1.0 if norms < 1e-12 else (1.0 + float(a @ b) / norms) / 2


def segment_distances(xy: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n,): the distance of each point of `xy` from the segment a-b."""
    ab = b - a
    t = np.clip(((xy - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    return np.hypot(*(xy - (a + t[:, None] * ab)).T)


# --- regions --------------------------------------------------------------------------------


class RegionLetters:
    """The letter of a point among `regions` (name and shapely polygon each): the name of the
    first region that holds it strictly inside, "" for none. One point at a time (bounding boxes
    first: most points are far from most regions) or many at once."""

    def __init__(self, regions):
        self.regions = [(r.name, r.shape.bounds, r.shape) for r in regions]
        for _, _, shape in self.regions:
            shapely.prepare(shape)

    def __call__(self, x: float, y: float) -> str:
        for name, (x0, y0, x1, y1), shape in self.regions:
            if x0 <= x <= x1 and y0 <= y <= y1 and shapely.contains_xy(shape, x, y):
                return name
        return ""

    def of(self, points) -> list[str]:
        """The letter of every point of `points` (n, 2)."""
        xy = np.asarray(points, dtype=float).reshape(-1, 2)
        letters = np.full(len(xy), "", dtype=object)
        for name, _, shape in reversed(self.regions):  # the first region that holds a point wins
            letters[shapely.contains_xy(shape, xy[:, 0], xy[:, 1])] = name
        return letters.tolist()
