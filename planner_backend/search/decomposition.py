"""ComputeDecomposition (Algorithm 3, line 9): a constrained triangulation of the workspace minus
the fixed bodies, in which every triangle lies inside exactly one propositional region or in none.

Movable bodies are ignored, as the paper says (Sec. 4.3): they can be pushed away, so the space
they cover is part of the decomposition. With knowledge (planner_backend/guidance/knowledge.py) the
space the bodies the rule base calls immovable or jammed keep the robot's centre out of are
`obstacles` too. The triangulation is Shewchuk's Triangle (the `triangle` binding), as in
OMPL's `TriangularDecomposition`; it differs from OMPL's in three ways:

- Holes. OMPL gives every obstacle polygon to Triangle as its own closed hole, with the average
  of its vertices as the hole point; that breaks for obstacles that overlap, touch the workspace
  boundary or are not convex. Here shapely computes the free space once (the workspace minus the
  union of the fixed footprints, clipped to the workspace) and its whole boundary becomes the
  constraint segments, with one interior point (`representative_point`) per connected obstacle.
- Regions. OMPL tags triangles with Triangle's regional attributes. Here the region outlines
  (clipped to the free space) are noded together with the free-space boundary by shapely, so all
  segments meet only at their end points, and each triangle is labelled by the region that
  contains its centroid: with the outlines as constraints a triangle cannot straddle one.
- Quality. OMPL asks for a conforming Delaunay triangulation with an area bound; here a quality
  bound (no angle below 20 degrees) is added, so the lead does not run through slivers.

`locate` answers "which triangle holds this point" from a uniform grid of buckets, each listing
the triangles whose bounding boxes overlap it (as OMPL's LocatorGrid); `locate_many` is the same
vectorised with numpy, for all states of one propagation at once.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
import triangle
from shapely.geometry import box as shapely_box

#: Default bound on a triangle's area, as a fraction of the workspace area.
DEFAULT_AREA_FRACTION = 0.005
MIN_ANGLE_DEGREES = 20
#: Every overlay (the union of the obstacles, the free space, the regions clipped to it, the
#: noding of their outlines) rounds to one power-of-ten grid about this fraction of the
#: workspace size. Rounding errors then give Triangle no needle-thin features: a wall at
#: 3.1 - 0.1 against one at 3.0, or a crossing of a region's outline with two overlapping
#: grown obstacles computed twice, once per overlay, a nanometre apart (around such pairs the
#: quality refinement never ended). Decimal scene coordinates stay where they are.
SNAP_FRACTION = 1e-6


class TriangularDecomposition:
    """Triangles of the free workspace with their region labels, adjacency and a point locator.

    Arrays (n = number of triangles): `vertices` (n, 3, 2), counter-clockwise; `areas` (n,);
    `centroids` (n, 2); `label_index` (n,) with 0 for "no region" and i + 1 for region i of the
    scene; `neighbors[i]`, the triangles sharing an edge with triangle i. `letters[k]` is the
    letter of label index k: `""` then the scene's region names; `labels[i]` is triangle i's.
    """

    def __init__(self, scene, max_area: float | None = None, obstacles=()):
        xmin, ymin, xmax, ymax = scene.workspace
        self.workspace = (xmin, ymin, xmax, ymax)
        workspace = shapely_box(xmin, ymin, xmax, ymax)
        if max_area is None:
            max_area = workspace.area * DEFAULT_AREA_FRACTION
        if not max_area > 0:
            raise ValueError(f"max_area must be > 0, got {max_area}")
        snap = 10.0 ** math.floor(math.log10(SNAP_FRACTION * max(xmax - xmin, ymax - ymin)))

        fixed = shapely.unary_union([b.box.footprint() for b in scene.bodies if not b.movable]
                                    + list(obstacles), grid_size=snap).intersection(workspace, grid_size=snap)
        free = workspace.difference(fixed, grid_size=snap)
        regions = [r.shape.intersection(free, grid_size=snap) for r in scene.regions]
        self.free_space = free
        self.region_shapes = dict(zip(scene.proposition_names, regions))
        self.letters: tuple[str, ...] = ("",) + tuple(scene.proposition_names)

        points, segments = _noded_segments([free.boundary] + [g.boundary for g in regions if not g.is_empty], snap)
        pslg = {"vertices": points, "segments": segments}
        hole_points = [p.representative_point().coords[0] for p in shapely.get_parts(fixed) if p.area > 0]
        if hole_points:
            pslg["holes"] = np.array(hole_points, dtype=float)
        mesh = triangle.triangulate(pslg, f"pq{MIN_ANGLE_DEGREES}a{max_area:.12g}nQ")

        self.vertices = mesh["vertices"][mesh["triangles"]].astype(float)  # (n, 3, 2), ccw
        v = self.vertices
        self.areas = 0.5 * ((v[:, 1, 0] - v[:, 0, 0]) * (v[:, 2, 1] - v[:, 0, 1])
                            - (v[:, 2, 0] - v[:, 0, 0]) * (v[:, 1, 1] - v[:, 0, 1]))
        self.centroids = v.mean(axis=1)
        self.neighbors: list[tuple[int, ...]] = [tuple(int(j) for j in row if j >= 0)
                                                for row in mesh["neighbors"]]
        self.label_index = np.zeros(len(v), dtype=np.int64)
        for k, shape in enumerate(regions, start=1):
            if not shape.is_empty:
                inside = shapely.contains_xy(shape, self.centroids[:, 0], self.centroids[:, 1])
                self.label_index[inside] = k
        self.labels: list[str] = [self.letters[k] for k in self.label_index]
        self._build_locator()

    def __len__(self) -> int:
        return len(self.areas)

    # --- point location -------------------------------------------------------------------

    def _build_locator(self):
        """Edge half-plane coefficients per triangle and the grid of candidate buckets."""
        v = self.vertices
        a, b = v, np.roll(v, -1, axis=1)  # edge i runs from vertex i to vertex i + 1
        # inside (counter-clockwise) when ex * (qy - ay) - ey * (qx - ax) >= -tolerance for all edges
        ex, ey = b[..., 0] - a[..., 0], b[..., 1] - a[..., 1]
        self._edge_a = -ey
        self._edge_b = ex
        self._edge_c = ey * a[..., 0] - ex * a[..., 1]
        xmin, ymin, xmax, ymax = self.workspace
        self._tolerance = 1e-12 * max(xmax - xmin, ymax - ymin) ** 2
        n = len(v)
        cells = max(1, math.ceil(math.sqrt(n)))
        self._cells = cells
        self._cell_w = (xmax - xmin) / cells
        self._cell_h = (ymax - ymin) / cells
        lo = self._cell_of(v[:, :, 0].min(axis=1), v[:, :, 1].min(axis=1))
        hi = self._cell_of(v[:, :, 0].max(axis=1), v[:, :, 1].max(axis=1))
        buckets: list[list[int]] = [[] for _ in range(cells * cells)]
        for t in range(n):
            for cx in range(lo[0][t], hi[0][t] + 1):
                for cy in range(lo[1][t], hi[1][t] + 1):
                    buckets[cx * cells + cy].append(t)
        self._buckets = buckets
        width = max(1, max(len(bk) for bk in buckets))
        table = np.full((len(buckets), width), -1, dtype=np.int64)
        for c, bk in enumerate(buckets):
            table[c, : len(bk)] = bk
        self._bucket_table = table
        # plain-float copies for the scalar path (numpy scalars are slow one at a time)
        self._coeffs = [tuple(zip(self._edge_a[t].tolist(), self._edge_b[t].tolist(), self._edge_c[t].tolist()))
                        for t in range(n)]

    def _cell_of(self, x, y):
        xmin, ymin, _, _ = self.workspace
        cx = np.clip(np.floor((np.asarray(x) - xmin) / self._cell_w), 0, self._cells - 1).astype(np.int64)
        cy = np.clip(np.floor((np.asarray(y) - ymin) / self._cell_h), 0, self._cells - 1).astype(np.int64)
        return cx, cy

    def locate(self, x: float, y: float, hint: int = -1) -> int:
        """Index of a triangle that contains (x, y) (on a shared edge: either), or -1 when the
        point is outside the free workspace. `hint`, a triangle to try first: consecutive
        states of a propagation mostly stay in one triangle."""
        tol = -self._tolerance
        if hint >= 0:
            (a0, b0, c0), (a1, b1, c1), (a2, b2, c2) = self._coeffs[hint]
            if a0 * x + b0 * y + c0 >= tol and a1 * x + b1 * y + c1 >= tol and a2 * x + b2 * y + c2 >= tol:
                return hint
        xmin, ymin, xmax, ymax = self.workspace
        if not (xmin <= x <= xmax and ymin <= y <= ymax):
            return -1
        cells = self._cells
        cx = min(int((x - xmin) / self._cell_w), cells - 1)
        cy = min(int((y - ymin) / self._cell_h), cells - 1)
        for t in self._buckets[cx * cells + cy]:
            (a0, b0, c0), (a1, b1, c1), (a2, b2, c2) = self._coeffs[t]
            if a0 * x + b0 * y + c0 >= tol and a1 * x + b1 * y + c1 >= tol and a2 * x + b2 * y + c2 >= tol:
                return t
        return -1

    def locate_many(self, xy) -> np.ndarray:
        """`locate` for an (m, 2) array of points at once: an (m,) array of indices or -1."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        x, y = xy[:, 0], xy[:, 1]
        xmin, ymin, xmax, ymax = self.workspace
        cx, cy = self._cell_of(x, y)
        cand = self._bucket_table[cx * self._cells + cy]  # (m, k)
        valid = cand >= 0
        safe = np.where(valid, cand, 0)
        side = (self._edge_a[safe] * x[:, None, None] + self._edge_b[safe] * y[:, None, None]
                + self._edge_c[safe])  # (m, k, 3)
        hit = valid & (side >= -self._tolerance).all(axis=2)
        first = hit.argmax(axis=1)
        found = hit[np.arange(len(xy)), first]
        inside = (x >= xmin) & (x <= xmax) & (y >= ymin) & (y <= ymax)
        return np.where(found & inside, cand[np.arange(len(xy)), first], -1)


def _noded_segments(boundaries, snap: float):
    """The boundaries' line work cut at every crossing and rounded to the `snap` grid, as
    Triangle's PSLG: (points, segments)."""
    noded = shapely.unary_union(boundaries, grid_size=snap)
    index: dict[tuple[float, float], int] = {}
    segments = []
    for line in shapely.get_parts(noded):
        coords = [tuple(c) for c in np.asarray(line.coords)[:, :2].tolist()]
        ids = [index.setdefault(c, len(index)) for c in coords]
        segments.extend((i, j) for i, j in zip(ids, ids[1:]) if i != j)
    points = np.array(list(index), dtype=float)
    return points, np.array(sorted(set(tuple(sorted(s)) for s in segments)), dtype=np.int64)
