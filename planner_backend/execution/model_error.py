"""A model of the error between the scene (what the robot knows) and the world it acts in.

The knowledge in a scene is an estimate: no robot knows a box's mass or friction to the percent,
where it stands to the millimetre, or what force its motors really give. `ErrorModel` says how
wrong the estimate may be, and `sample_world` draws one "true world" from it, seeded:

- every movable body's mass and floor friction are each scaled by (1 + e), e ~ U(-REL, REL),
  drawn per body and per property;
- every movable body's initial position and the robot's start are shifted by a vector drawn
  uniformly from the disc of radius `pose` (yaw is left as the scene has it); a shift that would
  make a body overlap a fixed body, another body or the workspace's edge more than the scene
  already does is shortened (bisection) until it does not, so a box lying flush against a wall
  may slide along it but never into it, and the robot starts clear of every body;
- the robot's force is scaled by (1 + e), e ~ U(-actuation, actuation): every control force,
  after clamping to the robot's bound, is what the motors really give times that factor.

World k of seed s is drawn from its own generator (numpy's, seeded with [s, k]), so it is the
same whatever the number of worlds drawn with it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Point, box as shapely_box

from kb.errors import BadInput
from kb.scene import Scene

#: Overlap area (m²) beyond the scene's own that a shifted body may have with another: none.
OVERLAP_TOLERANCE = 1e-9
#: Bisection steps when a shift is shortened (2⁻¹² of the pose error: well under a micrometre).
SHORTEN_STEPS = 12
#: The largest relative error: a factor 1 - REL must stay positive.
MAX_RELATIVE = 0.9


def check_scene(scene: Scene, where: str = "scene") -> None:
    """True worlds are simulated for the pushing robot: BadInput for a car scene."""
    if scene.robot.model != "sphere":
        raise BadInput("execution under model error needs the pushing (sphere) robot; this scene's "
                       f"robot is a {scene.robot.model}", where)


@dataclass(frozen=True)
class ErrorModel:
    """Relative errors of masses, frictions and the robot's force, absolute error (m) of the
    initial positions of the movable bodies and the robot."""

    mass: float = 0.0
    friction: float = 0.0
    pose: float = 0.0
    actuation: float = 0.0

    @classmethod
    def checked(cls, *, mass: float = 0.0, friction: float = 0.0, pose: float = 0.0,
                actuation: float = 0.0, names: dict[str, str] | None = None) -> "ErrorModel":
        """The model, or BadInput naming the bad field (`names` maps a field to the option or
        request key it came from)."""
        names = names or {}
        for field, value, bound in (("mass", mass, MAX_RELATIVE), ("friction", friction, MAX_RELATIVE),
                                    ("actuation", actuation, MAX_RELATIVE), ("pose", pose, math.inf)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise BadInput(f"expected a finite number, got {value!r}", names.get(field, field))
            if not 0 <= value <= bound:
                limit = f"between 0 and {bound}" if math.isfinite(bound) else ">= 0"
                raise BadInput(f"must be {limit}, got {value}", names.get(field, field))
        return cls(float(mass), float(friction), float(pose), float(actuation))

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class TrueWorld:
    """One sampled world: `scene` holds its true masses, frictions and initial poses,
    `force_scale` its actuator's factor; `deviation` what was drawn, for the record."""

    seed: int
    index: int
    scene: Scene
    force_scale: float
    deviation: dict

    def physics(self):
        """A knowledge-free system of the true world (the planner's pushing robot, PROPAGATOR
        only): what the executor acts in and observes."""
        from planner_backend.robots.push_system import PushSystem

        return PushSystem(self.scene, None, None, knowledge=False, force_scale=self.force_scale)


def sample_worlds(scene: Scene, model: ErrorModel, count: int, seed: int = 0) -> list[TrueWorld]:
    """`count` true worlds of `scene` under `model` (world k as `sample_world(..., seed, k)`)."""
    return [sample_world(scene, model, seed, k) for k in range(count)]


def sample_world(scene: Scene, model: ErrorModel, seed: int, index: int) -> TrueWorld:
    """True world number `index` of `seed` (see the module docstring)."""
    rng = np.random.default_rng([seed, index])
    fixed = [b.box.footprint() for b in scene.bodies if not b.movable]
    x0, y0, x1, y1 = scene.workspace
    outside = shapely_box(x0 - 1, y0 - 1, x1 + 1, y1 + 1).difference(shapely_box(x0, y0, x1, y1))
    movable = list(scene.movable_bodies)
    placed = {b.name: b.box.footprint() for b in movable}
    bodies, deviation = {}, {"bodies": {}}
    for body in movable:
        mass_factor = 1.0 + rng.uniform(-model.mass, model.mass)
        friction_factor = 1.0 + rng.uniform(-model.friction, model.friction)
        shift = _disc(rng, model.pose)
        others = fixed + [outside] + [placed[b.name] for b in movable if b is not body]
        shift = _shortened(shift, lambda d: body.box.footprint((body.box.center[0] + d[0],
                                                                body.box.center[1] + d[1],
                                                                body.box.yaw)), others)
        centre = (body.box.center[0] + shift[0], body.box.center[1] + shift[1])
        placed[body.name] = body.box.footprint((*centre, body.box.yaw))
        bodies[body.name] = dataclasses.replace(
            body, mass=body.mass * mass_factor, friction=body.friction * friction_factor,
            box=dataclasses.replace(body.box, center=centre))
        deviation["bodies"][body.name] = {"mass": round(mass_factor, 6), "friction": round(friction_factor, 6),
                                          "shift": [round(shift[0], 6), round(shift[1], 6)]}
    robot = scene.robot
    shift = _disc(rng, model.pose)
    obstacles = [b.box.footprint() for b in scene.bodies if not b.movable] + [outside] + list(placed.values())
    shift = _shortened(shift, lambda d: Point(robot.start[0] + d[0], robot.start[1] + d[1]).buffer(
        robot.radius, quad_segs=8), obstacles)
    force_scale = 1.0 + rng.uniform(-model.actuation, model.actuation)
    deviation.update(robot_shift=[round(shift[0], 6), round(shift[1], 6)], force_scale=round(force_scale, 6))
    true_scene = dataclasses.replace(
        scene, robot=dataclasses.replace(robot, start=(robot.start[0] + shift[0], robot.start[1] + shift[1],
                                                       robot.start[2])),
        bodies=tuple(bodies.get(b.name, b) for b in scene.bodies))
    return TrueWorld(seed, index, true_scene, force_scale, deviation)


def _disc(rng: np.random.Generator, radius: float) -> tuple[float, float]:
    """A point drawn uniformly from the disc of `radius` about the origin."""
    r, angle = radius * math.sqrt(rng.uniform()), rng.uniform(-math.pi, math.pi)
    return r * math.cos(angle), r * math.sin(angle)


def _shortened(shift, shape_at, others) -> tuple[float, float]:
    """`shift`, or the longest fraction of it at which `shape_at(shift)` overlaps none of `others`
    more than it does unshifted."""
    tree = shapely.STRtree(others)
    base = shape_at((0.0, 0.0))

    def overlaps(d) -> bool:
        shape = shape_at(d)
        for i in tree.query(shape, predicate="intersects"):
            grown = shape.intersection(others[i]).area - base.intersection(others[i]).area
            if grown > OVERLAP_TOLERANCE:
                return True
        return False

    if not overlaps(shift):
        return shift
    low, high = 0.0, 1.0
    for _ in range(SHORTEN_STEPS):
        mid = (low + high) / 2
        if overlaps((shift[0] * mid, shift[1] * mid)):
            high = mid
        else:
            low = mid
    return shift[0] * low, shift[1] * low
