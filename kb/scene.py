"""The scene: initial state E_init plus propositional regions (docs/CONTRACT.md, section 1).

`scene_from_dict` validates a YAML/JSON document and names the first field at fault (reading a
scene file of any of the three formats is kb.scene_files, above this module and kb.formulation).
Scenes are immutable; a state of the world during planning is kept elsewhere (poses by body name).
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import shapely
from shapely import STRtree
from shapely.geometry import Polygon, box as shapely_box

from kb import planar
from kb.errors import LimitExceeded, SceneError
from kb.limits import (MAX_BODIES, MAX_FORMULA_LENGTH, MAX_MAGNITUDE, MAX_NAME_LENGTH,
                       MAX_POLYGON_POINTS, MAX_REGIONS, check_length, shown)

#: A name (of a scene, a body) is the whole of a text matching NAME_RE (`fullmatch`: `$` of
#: `re.match` also lets a final newline through).
NAME_RE = re.compile(r"[a-z0-9-]+")
#: Region names are LTL propositions: lower-case identifiers that are not operator words.
PROPOSITION_RE = re.compile(r"[a-z_][a-z0-9_]*")
#: What no name of any kind holds, not even a contact's (any other text names a body or none):
#: control characters (C0, DEL, C1).
CONTROL_CHARACTERS = r"\x00-\x1f\x7f-\x9f"
CONTROL_RE = re.compile(f"[{CONTROL_CHARACTERS}]")
LTL_KEYWORDS = frozenset({"true", "false", "not", "and", "or", "xor", "implies", "iff"})
ROBOT_MODELS = ("sphere", "car")
#: Distances (m) and areas (m²) below these count as zero where positions are checked.
TOLERANCE = 1e-9
AREA_TOLERANCE = 1e-12
#: How far (m) a body may reach past the workspace edge, or the robot's disc into a body or past
#: the edge, where the scene is checked (rounding of corners computed from a yaw).
PLACE_TOLERANCE = 1e-6
#: Standard gravity (m/s²), a scene's gravity when it names none: the one default of the project
#: (formulation writes a scene's gravity into its OWL, and the rule base and physics read it there
#: and from the scene).
GRAVITY = 9.81
PUSH_AXES = ("x", "y")


@dataclass(frozen=True)
class BoxShape:
    center: tuple[float, float]
    size: tuple[float, float]
    height: float
    yaw: float = 0.0

    def footprint(self, pose: tuple[float, float, float] | None = None) -> Polygon:
        """The box's rectangle in the plane, at its scene pose or at `pose` (x, y, yaw)."""
        return Polygon(self.corners(pose))

    def corners(self, pose: tuple[float, float, float] | None = None) -> np.ndarray:
        """The rectangle's (4, 2) corners at its scene pose or at `pose`, counter-clockwise from
        the body frame's (+x, -y) corner: the order of shapely's box, which every footprint
        keeps (the decomposition's holes are cut from them)."""
        return corners_of([self], None if pose is None else [pose])[0]

    @property
    def half(self) -> tuple[float, float]:
        """Half the box's size along its x and y axes."""
        return (self.size[0] / 2, self.size[1] / 2)


def corners_of(boxes, poses=None) -> np.ndarray:
    """(n, 4, 2): BoxShape.corners of `boxes` (BoxShape), at their scene poses or at `poses`."""
    if poses is None:
        poses = [(*b.center, b.yaw) for b in boxes]
    halves = np.array([b.half for b in boxes], dtype=float).reshape(-1, 2)
    return np.roll(planar.rectangles(np.asarray(poses, dtype=float).reshape(-1, 3), halves), -1, axis=1)


@dataclass(frozen=True)
class Body:
    name: str
    movable: bool
    box: BoxShape
    mass: float | None = None
    friction: float | None = None
    push_axes: tuple[str, ...] = PUSH_AXES

    @property
    def pose(self) -> tuple[float, float, float]:
        return (self.box.center[0], self.box.center[1], self.box.yaw)


@dataclass(frozen=True)
class Robot:
    model: str
    radius: float
    mass: float
    start: tuple[float, float, float]
    max_force: float
    max_speed: float


@dataclass(frozen=True)
class Region:
    name: str
    polygon: tuple[tuple[float, float], ...]

    @property
    def shape(self) -> Polygon:
        return Polygon(self.polygon)


@dataclass(frozen=True)
class Scene:
    name: str
    workspace: tuple[float, float, float, float]
    robot: Robot
    bodies: tuple[Body, ...]
    regions: tuple[Region, ...]
    formula: str | None = None
    source: str | None = field(default=None, compare=False)
    gravity: float = GRAVITY

    def friction_force(self, body: Body) -> float:
        """The floor friction force μ·m·g (N) that a push of the movable `body` must overcome."""
        return body.friction * body.mass * self.gravity

    def body(self, name: str) -> Body:
        for b in self.bodies:
            if b.name == name:
                return b
        raise KeyError(name)

    def region(self, name: str) -> Region:
        for r in self.regions:
            if r.name == name:
                return r
        raise KeyError(name)

    @property
    def proposition_names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.regions)

    @property
    def movable_bodies(self) -> tuple[Body, ...]:
        return tuple(b for b in self.bodies if b.movable)

    @cached_property
    def digest(self) -> str:
        """SHA-256 (hex) of the scene's contract document: equal for equal scenes. Kept once
        computed (a scene is immutable): the service asks for it with every question."""
        doc = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(doc.encode()).hexdigest()

    def to_dict(self) -> dict:
        """The scene as a contract document (what `scene_from_dict` reads back)."""
        d = {
            "name": self.name,
            "workspace": list(self.workspace),
            "robot": {
                "model": self.robot.model,
                "radius": self.robot.radius,
                "mass": self.robot.mass,
                "start": list(self.robot.start),
                "max_force": self.robot.max_force,
                "max_speed": self.robot.max_speed,
            },
            "bodies": [],
            "regions": [{"name": r.name, "polygon": [list(p) for p in r.polygon]} for r in self.regions],
        }
        for b in self.bodies:
            bd = {
                "name": b.name,
                "movable": b.movable,
                "box": {"center": list(b.box.center), "size": list(b.box.size),
                        "height": b.box.height, "yaw": b.box.yaw},
            }
            if b.movable:
                bd.update(mass=b.mass, friction=b.friction, push_axes=list(b.push_axes))
            d["bodies"].append(bd)
        if self.formula is not None:
            d["formula"] = self.formula
        if self.gravity != GRAVITY:  # absent means standard gravity: the scenes of before keep their ids
            d["gravity"] = self.gravity
        return d


# --- validation -----------------------------------------------------------------------------


def _require(doc: dict, key: str, where: str):
    if not isinstance(doc, dict):
        raise SceneError("expected a mapping", where or "scene")
    if key not in doc:
        raise SceneError("missing field", f"{where}.{key}" if where else key)
    return doc[key]


def _number(value, where: str, *, positive=False, nonnegative=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(f"expected a number, got {shown(value)}", where)
    if isinstance(value, float) and not math.isfinite(value):
        raise SceneError(f"expected a finite number, got {value!r}", where)
    if abs(value) > MAX_MAGNITUDE:  # before float(): an integer may be too large for one
        raise LimitExceeded(f"{shown(value)} is beyond ±{MAX_MAGNITUDE:g}, the largest magnitude "
                            "a scene's numbers may have", where, limit=MAX_MAGNITUDE)
    v = float(value)
    if positive and v <= 0:
        raise SceneError(f"must be > 0, got {v}", where)
    if nonnegative and v < 0:
        raise SceneError(f"must be >= 0, got {v}", where)
    return v


def _vector(value, n: int, where: str, **kw) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise SceneError(f"expected a list of {n} numbers, got {shown(value)}", where)
    return tuple(_number(v, f"{where}[{i}]", **kw) for i, v in enumerate(value))


def _name(value, where: str, pattern=NAME_RE, what="[a-z0-9-]+") -> str:
    if not isinstance(value, str) or not pattern.fullmatch(value):
        raise SceneError(f"expected a name matching {what}, got {shown(value)}", where)
    if len(value) > MAX_NAME_LENGTH:
        raise LimitExceeded(f"a name of {len(value)} characters, more than the {MAX_NAME_LENGTH} "
                            "allowed", where, limit=MAX_NAME_LENGTH)
    return value


def _unknown_keys(doc: dict, allowed: set[str], where: str):
    extra = sorted(set(doc) - allowed)
    if extra:
        raise SceneError(f"unknown field (allowed: {', '.join(sorted(allowed))})",
                         f"{where}.{extra[0]}" if where else extra[0])


def _robot(doc, where="robot") -> Robot:
    if not isinstance(doc, dict):
        raise SceneError("expected a mapping", where)
    _unknown_keys(doc, {"model", "radius", "mass", "start", "max_force", "max_speed"}, where)
    model = _require(doc, "model", where)
    if model not in ROBOT_MODELS:
        raise SceneError(f"unknown robot model {shown(model)} (known: {', '.join(ROBOT_MODELS)})",
                         f"{where}.model")
    car = model == "car"
    radius = _number(_require(doc, "radius", where), f"{where}.radius", nonnegative=car, positive=not car)
    mass = _number(doc.get("mass", 1.0), f"{where}.mass", positive=True)
    start = _vector(_require(doc, "start", where), 3, f"{where}.start")
    max_force = _number(doc.get("max_force", 10.0) if car else _require(doc, "max_force", where),
                        f"{where}.max_force", positive=True)
    max_speed = _number(_require(doc, "max_speed", where), f"{where}.max_speed", positive=True)
    return Robot(model, radius, mass, start, max_force, max_speed)


def _body(doc, where: str) -> Body:
    if not isinstance(doc, dict):
        raise SceneError("expected a mapping", where)
    _unknown_keys(doc, {"name", "movable", "box", "mass", "friction", "push_axes"}, where)
    name = _name(_require(doc, "name", where), f"{where}.name")
    movable = _require(doc, "movable", where)
    if not isinstance(movable, bool):
        raise SceneError(f"expected true or false, got {shown(movable)}", f"{where}.movable")
    bdoc = _require(doc, "box", where)
    bw = f"{where}.box"
    if not isinstance(bdoc, dict):
        raise SceneError("expected a mapping", bw)
    _unknown_keys(bdoc, {"center", "size", "height", "yaw"}, bw)
    shape = BoxShape(
        center=_vector(_require(bdoc, "center", bw), 2, f"{bw}.center"),
        size=_vector(_require(bdoc, "size", bw), 2, f"{bw}.size", positive=True),
        height=_number(bdoc.get("height", 0.5), f"{bw}.height", positive=True),
        yaw=_number(bdoc.get("yaw", 0.0), f"{bw}.yaw"),
    )
    if not movable:
        for key in ("mass", "friction", "push_axes"):
            if key in doc:
                raise SceneError("only movable bodies have this field", f"{where}.{key}")
        return Body(name, False, shape)
    mass = _number(_require(doc, "mass", where), f"{where}.mass", positive=True)
    friction = _number(_require(doc, "friction", where), f"{where}.friction", nonnegative=True)
    axes = doc.get("push_axes", list(PUSH_AXES))
    if (not isinstance(axes, list) or not axes or any(a not in PUSH_AXES for a in axes)
            or len(set(axes)) != len(axes)):
        raise SceneError(f"expected a non-empty list of distinct axes from {list(PUSH_AXES)}, "
                         f"got {shown(axes)}", f"{where}.push_axes")
    return Body(name, True, shape, mass, friction, tuple(a for a in PUSH_AXES if a in axes))


def _region(doc, where: str) -> Region:
    if not isinstance(doc, dict):
        raise SceneError("expected a mapping", where)
    _unknown_keys(doc, {"name", "polygon"}, where)
    name = _name(_require(doc, "name", where), f"{where}.name", PROPOSITION_RE, "[a-z_][a-z0-9_]*")
    if name in LTL_KEYWORDS:
        raise SceneError(f"{name!r} is an LTL keyword and cannot name a region", f"{where}.name")
    pts = _require(doc, "polygon", where)
    if not isinstance(pts, list) or len(pts) < 3:
        raise SceneError("expected a list of at least 3 points", f"{where}.polygon")
    check_length(pts, MAX_POLYGON_POINTS, f"{where}.polygon", "points")
    poly = tuple(_vector(p, 2, f"{where}.polygon[{i}]") for i, p in enumerate(pts))
    shape = Polygon(poly)
    if not shape.is_valid or shape.area <= 0:
        raise SceneError("the polygon is not simple or has no area", f"{where}.polygon")
    if not shape.exterior.is_ccw:  # accepted and stored counter-clockwise, as the contract writes them
        poly = tuple(reversed(poly))
    return Region(name, poly)


def scene_from_dict(doc, source: str | None = None) -> Scene:
    """Validate a contract scene document; raise SceneError naming the first bad field (or
    LimitExceeded, for a scene beyond the limits of kb.limits: counted before it is read)."""
    if not isinstance(doc, dict):
        raise SceneError("a scene must be a mapping", "scene")
    _unknown_keys(doc, {"name", "workspace", "robot", "bodies", "regions", "formula", "gravity"}, "")
    name = _name(_require(doc, "name", ""), "name")
    ws = _vector(_require(doc, "workspace", ""), 4, "workspace")
    if ws[2] <= ws[0] or ws[3] <= ws[1]:
        raise SceneError("expected xmin < xmax and ymin < ymax", "workspace")
    robot = _robot(_require(doc, "robot", ""))
    bodies_doc = doc.get("bodies", [])
    if not isinstance(bodies_doc, list):
        raise SceneError("expected a list", "bodies")
    check_length(bodies_doc, MAX_BODIES, "bodies", "bodies")
    regions_doc = _require(doc, "regions", "")
    if not isinstance(regions_doc, list):
        raise SceneError("expected a list", "regions")
    check_length(regions_doc, MAX_REGIONS, "regions", "regions")
    formula = doc.get("formula")
    if formula is not None and not isinstance(formula, str):
        raise SceneError("expected a string", "formula")
    if formula is not None and len(formula) > MAX_FORMULA_LENGTH:
        raise LimitExceeded(f"a formula of {len(formula)} characters, more than the "
                            f"{MAX_FORMULA_LENGTH} allowed", "formula", limit=MAX_FORMULA_LENGTH)
    gravity = _number(doc["gravity"], "gravity", positive=True) if "gravity" in doc else GRAVITY
    bodies = tuple(_body(b, f"bodies[{i}]") for i, b in enumerate(bodies_doc))
    regions = tuple(_region(r, f"regions[{i}]") for i, r in enumerate(regions_doc))
    _unique([b.name for b in bodies], "bodies")
    _unique([r.name for r in regions], "regions")
    _disjoint(regions)
    _placed(ws, robot, bodies)
    if robot.model == "car":
        for i, b in enumerate(bodies):
            if b.movable:
                raise SceneError("a car scene has fixed bodies only", f"bodies[{i}].movable")
    return Scene(name, ws, robot, bodies, regions, formula, source, gravity)


def _disjoint(regions: tuple[Region, ...]) -> None:
    """Refuse regions that overlap (by more than a sliver), naming the later one of the first
    such pair in list order. The candidate pairs come from a spatial index (shapely's STRtree),
    so that a thousand regions cost about a thousand tests instead of half a million."""
    if len(regions) < 2:
        return
    shapes = [r.shape for r in regions]
    later, earlier = STRtree(shapes).query(shapes, predicate="intersects")
    pairs = sorted((int(i), int(j)) for i, j in zip(later, earlier) if j < i)
    for i, j in pairs:
        if shapes[i].intersection(shapes[j]).area > 1e-9:
            raise SceneError(f"region {regions[i].name!r} overlaps region {regions[j].name!r}",
                             f"regions[{i}].polygon")


def _placed(workspace, robot: Robot, bodies: tuple[Body, ...]) -> None:
    """Refuse a body that lies outside the workspace (a fixed body across its border is cut by
    it; a movable one would stand in the boundary wall), and a robot that starts outside it or
    inside a body: a scene that cannot be, rather than a task that cannot be done. A sphere robot
    is its disc: it may touch a wall but not stand in one (nor in the boundary); a car is its
    reference point (section 5)."""
    x0, y0, x1, y1 = workspace
    corners = corners_of([b.box for b in bodies])
    low, high = corners.min(axis=1), corners.max(axis=1)
    inside = (low[:, 0] >= x0 - PLACE_TOLERANCE) & (high[:, 0] <= x1 + PLACE_TOLERANCE) & \
        (low[:, 1] >= y0 - PLACE_TOLERANCE) & (high[:, 1] <= y1 + PLACE_TOLERANCE)
    for i in np.nonzero(~inside)[0].tolist():
        b = bodies[i]
        if shapely.Polygon(corners[i]).intersection(shapely_box(*workspace)).area <= AREA_TOLERANCE:
            raise SceneError(f"body {b.name!r} lies outside the workspace "
                             f"[{x0:g}, {y0:g}, {x1:g}, {y1:g}]", f"bodies[{i}].box")
        if b.movable:
            raise SceneError(f"movable body {b.name!r} crosses the edge of the workspace "
                             f"[{x0:g}, {y0:g}, {x1:g}, {y1:g}], the boundary wall", f"bodies[{i}].box")
    sx, sy = robot.start[:2]
    if not (x0 <= sx <= x1 and y0 <= sy <= y1):
        raise SceneError(f"the robot starts at ({sx:g}, {sy:g}), outside the workspace "
                         f"[{x0:g}, {y0:g}, {x1:g}, {y1:g}]", "robot.start")
    r = robot.radius if robot.model == "sphere" else 0.0
    if min(sx - x0, x1 - sx, sy - y0, y1 - sy) < r - PLACE_TOLERANCE:
        raise SceneError(f"the robot, of radius {r:g}, starts at ({sx:g}, {sy:g}), across the edge "
                         f"of the workspace [{x0:g}, {y0:g}, {x1:g}, {y1:g}]", "robot.start")
    if not bodies:
        return
    centres = np.array([b.box.center for b in bodies], dtype=float)
    yaws = np.array([b.box.yaw for b in bodies], dtype=float)
    halves = np.array([b.box.half for b in bodies], dtype=float)
    distances, _ = planar.distances_and_normals((sx, sy), centres, yaws, halves)
    lx, ly = planar.in_frame(sx - centres[:, 0], sy - centres[:, 1], (np.cos(yaws), np.sin(yaws)),
                             (-np.sin(yaws), np.cos(yaws)))
    within = (np.abs(lx) < halves[:, 0] - TOLERANCE) & (np.abs(ly) < halves[:, 1] - TOLERANCE)
    overlapping = distances < r - PLACE_TOLERANCE if r > 0 else np.zeros(len(bodies), dtype=bool)
    for i in np.nonzero(within | overlapping)[0][:1].tolist():
        b = bodies[i]
        if within[i]:
            raise SceneError(f"the robot starts at ({sx:g}, {sy:g}), inside body {b.name!r}",
                             "robot.start")
        raise SceneError(f"the robot, of radius {r:g}, starts at ({sx:g}, {sy:g}), overlapping "
                         f"body {b.name!r}", "robot.start")


def _unique(names, where):
    seen = set()
    for i, n in enumerate(names):
        if n in seen:
            raise SceneError(f"duplicate name {n!r}", f"{where}[{i}].name")
        seen.add(n)
