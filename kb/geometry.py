"""The geometric facts the accessibility rules decide on (prolog_rules/accessibility.pl).

Whether the robot can reach a propositional region is a question about connected free space,
which shapely answers well and Prolog does not; so Python computes, for the scene's initial
state, one fact per region, and the rules decide whether and why the region is inaccessible.
Movable bodies that the robot can push are ignored: they can be pushed out of the way. Bodies it
cannot push (the rules' `immovable`) count as obstacles, separately from the fixed ones, so that
the rules can tell `enclosed` from `blocked-by-immovable`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable

import numpy as np
import shapely
from shapely import STRtree
from shapely.geometry import Point, Polygon, box

from kb.scene import AREA_TOLERANCE, TOLERANCE, Scene, corners_of
from kb.terms import Compound


@dataclass(frozen=True)
class RegionAccess:
    """Reachability of one region from the robot's start (see accessibility.pl):
    `inside` the region has area in the workspace; `point_*` a point reaches it, `disc_*` a disc
    of the robot's radius does; `*_fixed` avoiding the fixed bodies, `*_all` also the immovable."""

    region: str
    inside: bool
    point_fixed: bool
    point_all: bool
    disc_fixed: bool
    disc_all: bool

    def to_term(self) -> Compound:
        return Compound("access", self.region, self.inside, self.point_fixed, self.point_all,
                        self.disc_fixed, self.disc_all)


def region_access(scene: Scene, immovable: Iterable[str] = ()) -> list[RegionAccess]:
    """The facts of every region of `scene`, in the scene's order; `immovable` names the movable
    bodies this robot cannot push."""
    return Reachability(scene).facts(immovable)


class Reachability:
    """What a robot at the scene's start reaches avoiding its fixed bodies: the part of
    region_access that does not depend on which movable bodies are too heavy, and most of its
    work. It may be built in a thread of its own while the rule base loads the scene (shapely
    releases the GIL, as the rule base does), and asked for the facts once the rules have said
    which bodies are immovable."""

    def __init__(self, scene: Scene):
        self.scene = scene
        self.workspace = box(*scene.workspace)
        self.start = Point(scene.robot.start[:2])
        fixed = _footprints([b for b in scene.bodies if not b.movable])
        self.point_fixed = _Space(self.workspace, fixed, self.start)
        self.disc_fixed = _Space(_eroded(scene.workspace, scene.robot.radius),
                                 shapely.buffer(fixed, scene.robot.radius), self.start)

    def facts(self, immovable: Iterable[str] = ()) -> list[RegionAccess]:
        """region_access(scene, immovable)."""
        scene = self.scene
        heavy = _footprints([scene.body(name) for name in immovable])
        spaces = (self.point_fixed, self.point_fixed.without(heavy, self.start),
                  self.disc_fixed, self.disc_fixed.without(shapely.buffer(heavy, scene.robot.radius), self.start))
        shapes = np.array([region.shape for region in scene.regions], dtype=object)
        inside = shapely.area(shapely.intersection(shapes, self.workspace)) > AREA_TOLERANCE
        reached = {}  # a space without immovable bodies is the space with them: asked once
        for space in spaces:
            if id(space) not in reached:
                reached[id(space)] = space.reaches(shapes)
        return [RegionAccess(region.name, bool(inside[i]), *(bool(reached[id(space)][i]) for space in spaces))
                for i, region in enumerate(scene.regions)]


class _Space:
    """The part of `base` minus `obstacles` connected to the start, asked which regions it
    reaches.

    Why not shapely on the whole: subtracting the union of all the bodies costs time in every
    pair of them (GEOS overlays the parts pairwise even where they are far apart), and
    intersecting that space of as many holes with each region costs time in the holes, per
    region (bench/README.md, large scenes). Here bodies
    are united only with the bodies they touch (groups found with an STRtree), and only the
    groups that can cut the space apart are subtracted: a group without holes that does not
    touch the border of `base` (a box, a wall standing free) leaves the space around it
    connected, so it is an island, left out of the connected part (which then only tells one
    part from another). A region is tested against the obstacles near it only: each piece of the
    region left free by them lies wholly in one connected part of the space, so the region is
    reached when a point inside one of its pieces of positive area lies in the start's part (a
    prepared geometry answers that by an index)."""

    def __init__(self, base, obstacles: np.ndarray, start: Point, *, free=None, islands=None):
        self.base = base
        self.obstacles = obstacles
        self.tree = STRtree(obstacles)
        if free is None:
            groups = _united(obstacles)
            inside = shapely.contains_properly(base, groups) if not base.is_empty else groups != groups
            island = inside & (shapely.get_num_interior_rings(groups) == 0)
            islands, cutting = groups[island], groups[~island]
            free = base.difference(shapely.multipolygons(cutting)) if len(cutting) else base
        self.islands = islands if islands is not None else np.empty(0, dtype=object)
        self.component = _component(free, start)
        if self.component is not None and any(  # the start inside an island, not on its border
                i.contains(start) and i.exterior.distance(start) > TOLERANCE for i in self.islands):
            self.component = None
        if self.component is not None:
            shapely.prepare(self.component)

    def without(self, more: np.ndarray, start: Point) -> "_Space":
        """This space minus the obstacles `more` too (the same space when there are none). The
        islands that `more` touch may close off a part with them: they are subtracted too."""
        if not len(more) or self.component is None:
            return self
        joined = shapely.intersects(self.islands, shapely.union_all(more)) if len(self.islands) else \
            np.zeros(0, dtype=bool)
        cut = shapely.multipolygons(np.concatenate([_united(more), self.islands[joined]]))
        return _Space(self.base, np.concatenate([self.obstacles, more]), start,
                      free=self.component.difference(shapely.union_all(cut)), islands=self.islands[~joined])

    def reaches(self, regions: np.ndarray) -> np.ndarray:
        """Whether each of `regions` (an array of polygons) has area in this space."""
        reached = np.zeros(len(regions), dtype=bool)
        if self.component is None or not len(regions):
            return reached
        pieces = shapely.intersection(regions, self.base)
        found, near = self.tree.query(regions)
        for i in np.unique(found):  # only regions with obstacles near them are cut by them
            pieces[i] = pieces[i].difference(shapely.union_all(self.obstacles[near[found == i]]))
        parts, index = shapely.get_parts(pieces, return_index=True)
        polygons = shapely.get_type_id(parts) == shapely.GeometryType.POLYGON
        large = polygons & (shapely.area(parts) > AREA_TOLERANCE)
        within = np.zeros(len(parts), dtype=bool)
        within[large] = shapely.contains(self.component, shapely.point_on_surface(parts[large]))
        reached[index[within]] = True
        return reached


def _footprints(bodies) -> np.ndarray:
    """The bodies' rectangles (as BoxShape.footprint gives them, built in one call)."""
    if not bodies:
        return np.empty(0, dtype=object)
    return shapely.polygons(corners_of([b.box for b in bodies]))


def _united(geoms: np.ndarray) -> np.ndarray:
    """The union of `geoms` as polygons, each group of geometries that touch united on its own
    (GEOS's union of all of them at once costs time in their number even where they are apart)."""
    touching = STRtree(geoms).query(geoms, predicate="intersects")
    group = list(range(len(geoms)))  # union-find over the touching pairs

    def root(i):
        while group[i] != i:
            group[i] = group[group[i]]
            i = group[i]
        return i

    for i, j in zip(*touching):
        ri, rj = root(int(i)), root(int(j))
        if ri != rj:
            group[ri] = rj
    members: dict[int, list] = {}
    for i in range(len(geoms)):
        members.setdefault(root(i), []).append(geoms[i])
    united = np.array([found[0] if len(found) == 1 else shapely.union_all(found)
                       for found in members.values()], dtype=object)
    parts = shapely.get_parts(united)
    return parts[shapely.get_type_id(parts) == shapely.GeometryType.POLYGON]


def _eroded(workspace, radius: float) -> Polygon:
    """Where the centre of a disc of `radius` may be inside the workspace rectangle."""
    x0, y0, x1, y1 = workspace
    if x1 - x0 <= 2 * radius or y1 - y0 <= 2 * radius:
        return Polygon()
    return box(x0 + radius, y0 + radius, x1 - radius, y1 - radius)


def _component(space, start: Point):
    """The connected part of `space` that holds `start` (on its border counts), or None."""
    if space is None or space.is_empty:
        return None
    parts = getattr(space, "geoms", [space])
    for part in parts:
        if isinstance(part, Polygon) and part.distance(start) <= TOLERANCE:
            return part
    return None
