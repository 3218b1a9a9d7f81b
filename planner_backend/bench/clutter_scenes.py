"""Generated clutter: dozens to hundreds of boxes standing close together, the setting of
navigation among movable obstacles (NAMO). Families of `clutter_scene(family, variant, size)`,
each a function of its variant (a seed) and its size (about how many bodies; by default one of
CLUTTER_SIZES, drawn from the variant):

- `grid-tight`: light boxes on a regular grid whose gaps are narrower than the robot; the task's
  regions lie in gaps between boxes, up to three boxes deep: the robot gets there only by pushing
  boxes apart (wedging through a gap, or pushing a box into the gap beyond it);
- `grid-open`: light boxes, turned a little, on a jittered grid with gaps the robot fits through;
  one region lies under a box, the others in gaps;
- `clutter`: boxes of random sizes and yaws strewn at random, about one in seven too heavy to
  push; one region lies under a box the robot can push, the others in free spots, each reachable
  around the heavy boxes;
- `aisle`: a store's shelves (fixed) in rows, broken by cross gaps, with boxes in series along the
  aisles between them, some touching (a chain more than the robot can push together), room
  beside each to push it aside; the regions lie in the aisles, under boxes or between them.

Tasks have one to three regions, in order, all of them or any one (`drawn_task`).
"""

from __future__ import annotations

import math
import random

import shapely
import shapely.affinity
from shapely.geometry import Point, box as shapely_box

from kb.errors import BadInput
from planner_backend.bench.scene_layout import ROBOT, Layout, drawn_task, mm

#: The sizes (bodies, about) a variant draws its size from when none is given.
CLUTTER_SIZES = (36, 64, 100)
#: The most bodies a generated clutter scene may have.
MAX_CLUTTER_SIZE = 1000
DIAMETER = 2 * ROBOT["radius"]


def _draws(family: str, variant: int, size: int | None) -> tuple[random.Random, int]:
    """The scene's random draws and its size: the variant alone decides the size it has by
    default, and the other draws do not depend on whether the size was given."""
    if size is None:
        size = random.Random(f"{family}-size-{variant}").choice(CLUTTER_SIZES)
    return random.Random(f"{family}-{variant}"), size


def _grid_shape(size: int) -> tuple[int, int]:
    """Rows and columns of a grid of about `size` cells, as square as can be."""
    rows = max(1, round(math.sqrt(size)))
    return rows, max(1, round(size / rows))


def _scene_name(family: str, variant: int, size: int, default: int) -> str:
    return f"{family}-{variant}" if size == default else f"{family}-{variant}-n{size}"


def _start_beside(rng, field, margin: float) -> tuple[float, float]:
    """A start in the free margin around `field` (x0, y0, x1, y1), half the margin out from one
    of its sides."""
    x0, y0, x1, y1 = field
    side = rng.randrange(4)
    along = rng.uniform(0.25, 0.75)
    if side == 0:
        return round(x0 + along * (x1 - x0), 3), round(y0 - margin / 2, 3)
    if side == 1:
        return round(x0 + along * (x1 - x0), 3), round(y1 + margin / 2, 3)
    if side == 2:
        return round(x0 - margin / 2, 3), round(y0 + along * (y1 - y0), 3)
    return round(x1 + margin / 2, 3), round(y0 + along * (y1 - y0), 3)


def grid_tight_scene(variant: int, size: int | None = None) -> dict:
    rng, size = _draws("grid-tight", variant, size)
    default = _draws("grid-tight", variant, None)[1]
    rows, cols = _grid_shape(size)
    sx, sy = mm(rng, 0.6, 0.9), mm(rng, 0.6, 0.9)
    gap = round(DIAMETER * rng.uniform(0.6, 0.9), 3)
    margin = mm(rng, 1.2, 2.0)
    layout = Layout(rng)
    for j in range(rows):
        for i in range(cols):
            centre = (margin + i * (sx + gap) + sx / 2, margin + j * (sy + gap) + sy / 2)
            layout.box(f"b-{j}-{i}", centre, (sx, sy), weight="light")
    width, height = 2 * margin + cols * sx + (cols - 1) * gap, 2 * margin + rows * sy + (rows - 1) * gap
    # the crossings of the gaps between four boxes, up to three boxes deep, deepest first drawn
    crossings = [(i, j) for i in range(1, cols) for j in range(1, rows)]
    depth = {c: min(c[0], cols - c[0], c[1], rows - c[1]) for c in crossings}
    deepest = min(3, max(depth.values(), default=0))
    chosen = _distinct(rng, [c for c in crossings if depth[c] == deepest],
                       [c for c in crossings if 1 <= depth[c] <= 3], rng.randint(1, 3))
    names = []
    for k, (i, j) in enumerate(chosen, start=1):
        layout.region(f"p{k}", margin + i * (sx + gap) - gap / 2, margin + j * (sy + gap) - gap / 2,
                      round(0.9 * gap, 3))
        names.append(f"p{k}")
    start = _start_beside(rng, (margin, margin, width - margin, height - margin), margin)
    return layout.scene(_scene_name("grid-tight", variant, size, default), (0, 0, width, height), start,
                        drawn_task(rng, names))


def _distinct(rng, first_from: list, rest_from: list, count: int) -> list:
    """`count` different items (fewer when there are not so many): the first drawn from
    `first_from`, the others from `rest_from`."""
    if not first_from:
        return []
    chosen = [rng.choice(first_from)]
    others = [c for c in rest_from if c not in chosen]
    rng.shuffle(others)
    return chosen + others[:count - 1]


def grid_open_scene(variant: int, size: int | None = None) -> dict:
    rng, size = _draws("grid-open", variant, size)
    default = _draws("grid-open", variant, None)[1]
    rows, cols = _grid_shape(size)
    gap = mm(rng, 0.5, 0.8)
    pitch = 0.6 + gap
    jitter = 0.15 * gap
    margin = mm(rng, 1.2, 2.0)
    layout = Layout(rng)
    boxes = []
    for j in range(rows):
        for i in range(cols):
            size_xy = (mm(rng, 0.4, 0.6), mm(rng, 0.4, 0.6))
            centre = (round(margin + 0.3 + i * pitch + rng.uniform(-jitter, jitter), 3),
                      round(margin + 0.3 + j * pitch + rng.uniform(-jitter, jitter), 3))
            layout.box(f"b-{j}-{i}", centre, size_xy, mm(rng, -0.35, 0.35), weight="light")
            boxes.append((i, j, centre, size_xy))
    width, height = 2 * margin + cols * pitch - gap, 2 * margin + rows * pitch - gap
    interior = [b for b in boxes if 0 < b[0] < cols - 1 and 0 < b[1] < rows - 1] or boxes
    under = rng.choice(interior)
    layout.region("p1", *under[2], round(0.6 * min(under[3]), 3))
    corners = [(i, j) for i in range(1, cols) for j in range(1, rows)]
    rng.shuffle(corners)
    names = ["p1"]
    for k, (i, j) in enumerate(corners[:rng.randint(0, 2)], start=2):
        layout.region(f"p{k}", margin + i * pitch - gap / 2, margin + j * pitch - gap / 2, round(0.5 * gap, 3))
        names.append(f"p{k}")
    rng.shuffle(names)
    start = _start_beside(rng, (margin, margin, width - margin, height - margin), margin)
    return layout.scene(_scene_name("grid-open", variant, size, default), (0, 0, width, height), start,
                        drawn_task(rng, names))


class _Strewn:
    """Rectangles placed one by one without overlap, found near a point through a grid of cells."""

    def __init__(self, cell: float):
        self.cell = cell
        self.cells: dict[tuple[int, int], list] = {}

    def _keys(self, bounds):
        x0, y0, x1, y1 = bounds
        c = self.cell
        return [(i, j) for i in range(math.floor(x0 / c), math.floor(x1 / c) + 1)
                for j in range(math.floor(y0 / c), math.floor(y1 / c) + 1)]

    def near(self, shape, distance: float) -> list:
        found = {id(s): s for k in self._keys(shape.buffer(distance).bounds) for s in self.cells.get(k, ())}
        return [s for s in found.values() if s.distance(shape) < distance]

    def add(self, shape) -> None:
        for k in self._keys(shape.bounds):
            self.cells.setdefault(k, []).append(shape)


def clutter_field_scene(variant: int, size: int | None = None) -> dict:
    rng, size = _draws("clutter", variant, size)
    default = _draws("clutter", variant, None)[1]
    shapes = [(mm(rng, 0.25, 1.0), mm(rng, 0.25, 1.0), rng.random() < 1 / 7) for _ in range(size)]
    density = rng.uniform(0.2, 0.3)
    side = math.sqrt(sum(a * b for a, b, _ in shapes) / density)
    margin = mm(rng, 1.0, 1.5)
    strewn, placed = _Strewn(1.0), []
    for a, b, heavy in shapes:
        while True:  # a box that finds no room in 100 tries widens the field by 2 %
            for _ in range(100):
                x, y = round(margin + rng.uniform(0, side), 3), round(margin + rng.uniform(0, side), 3)
                yaw = mm(rng, 0.0, math.pi)
                footprint = shapely.affinity.rotate(shapely_box(x - a / 2, y - b / 2, x + a / 2, y + b / 2),
                                                    yaw, use_radians=True)
                if (footprint.bounds[2] <= margin + side and footprint.bounds[3] <= margin + side
                        and footprint.bounds[0] >= margin and footprint.bounds[1] >= margin
                        and not strewn.near(footprint, 0.02)):
                    break
            else:
                side *= 1.02
                continue
            break
        strewn.add(footprint)
        placed.append(((x, y), (a, b), yaw, heavy, footprint))
    extent = round(2 * margin + side, 3)
    start = _start_beside(rng, (margin, margin, margin + side, margin + side), margin)
    heavy = [p[4] for p in placed if p[3]]
    free = _reachable(extent, heavy, start)
    layout = Layout(rng)
    for k, (centre, size_xy, yaw, is_heavy, _) in enumerate(placed):
        layout.box(f"c-{k}", centre, size_xy, yaw, weight="heavy" if is_heavy else "standard")
    # one region under a box the robot can push and reach, the others in free spots
    names, regions = [], []
    candidates = [p for p in placed if not p[3] and free.contains(p[4].centroid)]
    rng.shuffle(candidates)
    for centre, size_xy, _, _, footprint in candidates:
        square = _square(centre, 0.5 * min(size_xy))
        if all(other is footprint for other in strewn.near(square, 0.05)):
            regions.append(square)
            break
    for _ in range(rng.randint(0, 2) * 50):
        if len(regions) >= 3:
            break
        spot = (round(margin + rng.uniform(0.3, side - 0.3), 3), round(margin + rng.uniform(0.3, side - 0.3), 3))
        square = _square(spot, 0.4)
        if (not strewn.near(square, 0.1) and free.contains(Point(spot))
                and all(square.distance(r) > 0.3 for r in regions)):
            regions.append(square)
    for k, square in enumerate(regions, start=1):
        cx, cy = square.centroid.x, square.centroid.y
        layout.region(f"p{k}", round(cx, 3), round(cy, 3), round(square.bounds[2] - square.bounds[0], 3))
        names.append(f"p{k}")
    rng.shuffle(names)
    return layout.scene(_scene_name("clutter", variant, size, default), (0, 0, extent, extent), start,
                        drawn_task(rng, names))


def _square(centre, side: float):
    x, y = centre
    h = round(side, 3) / 2
    return shapely_box(x - h, y - h, x + h, y + h)


def _reachable(extent: float, obstacles, start):
    """The part of a square workspace of side `extent` that the robot's centre reaches from
    `start` around `obstacles` (each grown by the robot's radius)."""
    r = ROBOT["radius"]
    space = shapely_box(r, r, extent - r, extent - r).difference(
        shapely.unary_union([o.buffer(r, quad_segs=2) for o in obstacles]))
    point = Point(start)
    parts = getattr(space, "geoms", [space])
    return next((p for p in parts if p.distance(point) < 1e-9), shapely_box(0, 0, 0, 0))


def aisle_scene(variant: int, size: int | None = None) -> dict:
    rng, size = _draws("aisle", variant, size)
    default = _draws("aisle", variant, None)[1]
    across = mm(rng, 0.4, 0.6)  # the boxes' width across the aisle
    aisle = round(across + mm(rng, 0.5, 0.8), 3)  # room beside a box pushed aside for the robot
    shelf_depth, unit, cross = mm(rng, 0.4, 0.8), mm(rng, 1.5, 2.5), mm(rng, 0.7, 1.0)
    aisles = max(1, round(math.sqrt(size) / 3))
    fill = rng.uniform(0.5, 0.8)
    # shelf units per row, so that shelves and boxes come to about `size` bodies
    per_unit = fill * (unit + cross) / 0.7
    units = max(2, round(size / (aisles + 1 + aisles * per_unit)))
    length = units * (unit + cross) - cross
    boxes_per_aisle = max(1, round((size - (aisles + 1) * units) / aisles))
    margin = mm(rng, 1.2, 1.8)
    layout = Layout(rng)
    y = margin
    names, spots = [], []
    for row in range(aisles + 1):
        x = margin
        for k in range(units):
            layout.wall(f"shelf-{row}-{k}", x, y, x + unit, y + shelf_depth)
            x += unit + cross
        y += shelf_depth
        if row == aisles:
            break
        spots += _aisle_boxes(layout, rng, row, (margin, margin + length), y + aisle / 2, across,
                              boxes_per_aisle)
        y += aisle
    width, height = 2 * margin + length, y + margin
    # regions in the aisles, at most 5 m from an aisle's end: under a box or between two
    near_end = [s for s in spots if min(s[0] - margin, margin + length - s[0]) <= 5.0]
    for k, (x, yc, side) in enumerate(_distinct(rng, near_end, near_end, rng.randint(1, 3)), start=1):
        layout.region(f"p{k}", x, yc, side)
        names.append(f"p{k}")
    end = rng.choice((margin / 2, width - margin / 2))
    start = (round(end, 3), round(mm(rng, margin / 2, height - margin / 2), 3))
    return layout.scene(_scene_name("aisle", variant, size, default), (0, 0, width, height), start,
                        drawn_task(rng, names))


def _aisle_boxes(layout, rng, row: int, span, y: float, across: float, count: int) -> list:
    """`count` boxes along the aisle on y within `span`, in runs of one to five in series (touching
    or nearly), the runs apart by 0.3-1 m; returns where regions may go, (x, y, side): under a
    box, or in a gap between two runs."""
    x0, x1 = span
    sizes = [mm(rng, 0.4, 0.7) for _ in range(count)]
    runs, k = [], 0
    while k < count:
        n = min(rng.randint(1, 5), count - k)
        runs.append(sizes[k:k + n])
        k += n
    gaps = [[mm(rng, 0.0, 0.05) for _ in run[1:]] for run in runs]
    between = [mm(rng, 0.3, 1.0) for _ in runs[1:]]
    total = sum(map(sum, runs)) + sum(map(sum, gaps)) + sum(between)
    scale = min(1.0, (x1 - x0 - 0.6) / total)  # squeezed into the aisle when they do not fit
    spare = max(0.0, x1 - x0 - 0.6 - total * scale)
    # the boxes start near one end of the aisle, so that both ends are not always free
    x = x0 + 0.3 + (min(spare, mm(rng, 0.0, 0.7)) if rng.random() < 0.5 else spare - min(spare, mm(rng, 0.0, 0.7)))
    spots, b = [], 0
    for r, run in enumerate(runs):
        for i, along in enumerate(run):
            along *= scale
            layout.box(f"a-{row}-{b}", (round(x + along / 2, 3), round(y, 3)), (round(along, 3), across))
            spots.append((round(x + along / 2, 3), round(y, 3), round(0.9 * min(along, across), 3)))
            x += along + (gaps[r][i] * scale if i < len(gaps[r]) else 0.0)
            b += 1
        if r < len(between):
            spots.append((round(x + between[r] * scale / 2, 3), round(y, 3), round(0.25 * between[r] * scale, 3)))
            x += between[r] * scale
    return [s for s in spots if s[2] >= 0.05]


#: The clutter families, by name.
CLUTTER_FAMILIES = {"grid-tight": grid_tight_scene, "grid-open": grid_open_scene,
                    "clutter": clutter_field_scene, "aisle": aisle_scene}


def clutter_scene(family: str, variant: int, size: int | None = None) -> dict:
    """Variant `variant` of clutter family `family`, with about `size` bodies (by default a size
    the variant draws from CLUTTER_SIZES)."""
    if family not in CLUTTER_FAMILIES:
        raise BadInput(f"unknown family {family!r} (known: {', '.join(CLUTTER_FAMILIES)})", "family")
    if size is not None and not (isinstance(size, int) and not isinstance(size, bool)
                                 and 1 <= size <= MAX_CLUTTER_SIZE):
        raise BadInput(f"expected a number of bodies from 1 to {MAX_CLUTTER_SIZE}, got {size!r}", "size")
    return CLUTTER_FAMILIES[family](variant, size)
