"""Planar geometry of the planner's guidance: rectangles of bodies, push directions, sweeps of a
rectangle against triangles, distances, path lengths."""

from __future__ import annotations

import math

import numpy as np

#: Depth (m) of overlap with a lead triangle below which a body does not block it.
SLOP = 0.005

_DIRECTIONS = {"+x": (1.0, 0.0), "-x": (-1.0, 0.0), "+y": (0.0, 1.0), "-y": (0.0, -1.0)}


def rectangle(pose, half) -> np.ndarray:
    """The (4, 2) corners, counter-clockwise, of a box of half sizes `half` at `pose` (x, y, yaw)."""
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    hx, hy = half
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    return local @ np.array([[c, s], [-s, c]]) + (x, y)


def rectangles(poses: np.ndarray, halves: np.ndarray) -> np.ndarray:
    """(p, 4, 2): `rectangle` of p boxes at once, of poses (p, 3) and half sizes (p, 2)."""
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    signs = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    local = signs[None, :, :] * halves[:, None, :]
    x = local[..., 0] * c[:, None] - local[..., 1] * s[:, None] + poses[:, 0, None]
    y = local[..., 0] * s[:, None] + local[..., 1] * c[:, None] + poses[:, 1, None]
    return np.stack([x, y], axis=-1)


def overlapping(polygons: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(p,): whether each convex polygon (p, k, 2), counter-clockwise, overlaps its triangle
    (p, 3, 2) by more than SLOP along every separating axis (as `overlap_intervals` of no
    motion)."""
    axes = []
    for shape in (polygons, triangles):
        edges = np.roll(shape, -1, axis=1) - shape
        normals = np.stack([-edges[..., 1], edges[..., 0]], axis=-1)
        axes.append(normals / np.linalg.norm(normals, axis=-1, keepdims=True))
    axes = np.concatenate(axes, axis=1)
    a = np.einsum("pkd,pvd->pkv", axes, polygons)
    b = np.einsum("pkd,pvd->pkv", axes, triangles)
    return ((a.min(-1) < b.max(-1) - SLOP) & (b.min(-1) < a.max(-1) - SLOP)).all(axis=1)


def push_axis(yaw: float, direction: str) -> np.ndarray:
    """The world unit vector of a push `direction` of a body at `yaw`."""
    dx, dy = _DIRECTIONS[direction]
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * dx - s * dy, s * dx + c * dy])


def _axes(polygon: np.ndarray) -> np.ndarray:
    edges = np.roll(polygon, -1, axis=0) - polygon
    normals = np.column_stack([-edges[:, 1], edges[:, 0]])
    return normals / np.linalg.norm(normals, axis=1, keepdims=True)


def overlap_intervals(rect: np.ndarray, unit: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(m, 2): for each triangle, the translations s along `unit` for which `rect` + s·unit
    overlaps it by more than SLOP (an empty interval, low >= high, when never): separating axes
    of the moving rectangle against each triangle."""
    m = len(triangles)
    low, high = np.full(m, -np.inf), np.full(m, np.inf)
    rect_axes = _axes(rect)
    tri_edges = np.roll(triangles, -1, axis=1) - triangles
    tri_axes = np.stack([-tri_edges[..., 1], tri_edges[..., 0]], axis=-1)
    tri_axes /= np.linalg.norm(tri_axes, axis=-1, keepdims=True)
    axes = np.concatenate([np.broadcast_to(rect_axes, (m, 4, 2)), tri_axes], axis=1)  # (m, 7, 2)
    a = np.einsum("mkd,pd->mkp", axes, rect)
    b = np.einsum("mkd,mpd->mkp", axes, triangles)
    a_min, a_max, b_min, b_max = a.min(-1), a.max(-1), b.min(-1), b.max(-1)
    v = axes @ unit  # (m, 7)
    moving = np.abs(v) > 1e-12
    static_overlap = (a_min < b_max - SLOP) & (b_min < a_max - SLOP)
    never = (~moving & ~static_overlap).any(axis=1)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        enter = np.where(moving, (b_min + SLOP - a_max) / v, -np.inf)
        leave = np.where(moving, (b_max - SLOP - a_min) / v, np.inf)
    lo = np.where(moving, np.minimum(enter, leave), -np.inf).max(axis=1)
    hi = np.where(moving, np.maximum(enter, leave), np.inf).min(axis=1)
    low, high = np.where(never, 0.0, lo), np.where(never, 0.0, hi)
    return np.column_stack([low, high])


def clearing_distance(rect: np.ndarray, unit: np.ndarray, triangles: np.ndarray) -> float:
    """The least s >= 0 for which `rect` + s·unit overlaps none of `triangles`."""
    s = 0.0
    for low, high in sorted(map(tuple, overlap_intervals(rect, unit, triangles))):
        if low < high and low <= s < high:
            s = high
    return s


def path_length(path) -> float:
    """The length of a polyline of points."""
    return sum(math.dist(a, b) for a, b in zip(path, path[1:]))


def straightness(robot, waypoints) -> float:
    """(1 + cos θ) / 2 of the turn θ the path makes at its next waypoint: 1 straight on, 0 back."""
    a, b = waypoints[0] - robot, waypoints[1] - waypoints[0]
    norms = float(np.hypot(*a)) * float(np.hypot(*b))
    return 1.0 if norms < 1e-12 else (1.0 + float(a @ b) / norms) / 2


def distance_to(rect: np.ndarray, point: np.ndarray) -> float:
    """Distance from `point` to the rectangle `rect` (0 inside)."""
    centre = rect.mean(axis=0)
    u, v = rect[1] - rect[0], rect[3] - rect[0]
    lu, lv = float(np.hypot(*u)), float(np.hypot(*v))
    d = point - centre
    du = abs(float(d @ u)) / lu - lu / 2
    dv = abs(float(d @ v)) / lv - lv / 2
    return float(np.hypot(max(du, 0.0), max(dv, 0.0)))
