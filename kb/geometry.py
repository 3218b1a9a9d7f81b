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

from shapely.geometry import Point, Polygon, box
from shapely.ops import unary_union

from kb.engine import Compound
from kb.scene import Scene

#: Distances (m) and areas (m²) below these count as zero.
TOLERANCE = 1e-9
AREA_TOLERANCE = 1e-12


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
    workspace = box(*scene.workspace)
    radius = scene.robot.radius
    start = Point(scene.robot.start[:2])
    fixed = [b.box.footprint() for b in scene.bodies if not b.movable]
    heavy = [scene.body(name).box.footprint() for name in immovable]

    point_fixed = _component(workspace.difference(unary_union(fixed)), start)
    point_all = _component(_minus(point_fixed, heavy), start)
    disc_space = _eroded(scene.workspace, radius)
    disc_fixed = _component(_minus(disc_space, [f.buffer(radius) for f in fixed]), start)
    disc_all = _component(_minus(disc_fixed, [h.buffer(radius) for h in heavy]), start)

    facts = []
    for region in scene.regions:
        shape = region.shape
        facts.append(RegionAccess(
            region.name,
            inside=shape.intersection(workspace).area > AREA_TOLERANCE,
            point_fixed=_reaches(point_fixed, shape),
            point_all=_reaches(point_all, shape),
            disc_fixed=_reaches(disc_fixed, shape),
            disc_all=_reaches(disc_all, shape),
        ))
    return facts


def _eroded(workspace, radius: float) -> Polygon:
    """Where the centre of a disc of `radius` may be inside the workspace rectangle."""
    x0, y0, x1, y1 = workspace
    if x1 - x0 <= 2 * radius or y1 - y0 <= 2 * radius:
        return Polygon()
    return box(x0 + radius, y0 + radius, x1 - radius, y1 - radius)


def _minus(space, obstacles):
    if space is None or space.is_empty:
        return Polygon()
    return space.difference(unary_union(obstacles)) if obstacles else space


def _component(space, start: Point):
    """The connected part of `space` that holds `start` (on its border counts), or None."""
    if space is None or space.is_empty:
        return None
    parts = getattr(space, "geoms", [space])
    for part in parts:
        if isinstance(part, Polygon) and part.distance(start) <= TOLERANCE:
            return part
    return None


def _reaches(component, region: Polygon) -> bool:
    return component is not None and component.intersection(region).area > AREA_TOLERANCE
