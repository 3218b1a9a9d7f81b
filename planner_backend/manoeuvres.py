"""Push manoeuvres: knowledge-guided control sampling for the pushing robot (knowledge mode only).

This goes beyond the paper and Bhatia et al. (2010), whose SampleControlAndSteps draws controls
at random (directed at most toward the lead): there κ only prunes contacts. Here it also decides
*where to stand, which way to push and how far*, after the push-planning literature (Stilman &
Kuffner 2008: decide what to do with a blocking object; Moghaddam & Masehian 2016: the least
translation that clears a tentative path):

- a body *blocks* the lead when its footprint, in the state of the node being expanded, overlaps
  the lead's triangles ahead of that node up to where the automaton next changes state (the
  passage);
- a push *clears* the passage when, after a translation s along the push's direction, the body
  overlaps none of those triangles (the least such s, from the separating axes of the moving
  rectangle against each triangle, must be within the push's travel); where no push clears it (a
  box in a corridor), a push along the lead's direction *carries* the body toward where it can be;
- only useful pushes are considered: the robot can stand in the mRegion and the push has travel
  (prolog_rules/push_effects.pl, through κ);
- a blocking body the robot can go round near by is passed (`_around`) rather than pushed, and
  where nothing blocks, a *move* follows the passage clear of every body (`_move`).

Each kind of manoeuvre is tried a few times per body pose and passage (`tried`), so a push that
cannot work is not drawn again and again. The planner (ltl_planner.py) follows a manoeuvre that
did what it meant with the next one from where it ended, so a cleared door is gone through.

A manoeuvre is then executed closed-loop, one control of one step at a time: follow a grid path
(planner_backend/navigation.py) to the standing point in the mRegion, then push along the
direction, correcting sideways to stay on the face's centre line, with the floor friction the
ontology knows (μ·m·g) fed forward, until the body has moved the sampled distance. Every control
goes through the system's PROPAGATOR and VALIDITYCHECKER and enters the tree as ordinary nodes,
so solutions replay and certify as any other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner_backend.navigation import GridNavigator

#: How often an expansion tries a manoeuvre (a push, a way round or a move) instead of a plain
#: control.
PROBABILITY = 0.5
#: A body farther than this from the robot (m, between the robot's centre and the body's
#: footprint) is left to plain controls to approach.
REACH = 2.0
#: The robot stands this far (m) beyond touching the face it pushes, and at least this far
#: (beyond touching) from everything else.
STAND_OFF = 0.04
STAND_CLEARANCE = 0.03
#: Distance (m) past the least clearing translation that a push aims for, at least.
CLEARANCE = 0.05
#: Depth (m) of overlap with a lead triangle below which a body does not block it.
SLOP = 0.005
#: Tolerances (m) for reaching a waypoint, and the standing point.
WAYPOINT_TOLERANCE = 0.04
STAND_TOLERANCE = 0.03
#: Cruising and pushing speeds as fractions of the robot's speed bound.
CRUISE = 0.8
PUSH_SPEED = 0.6
#: Gap (m) between the robot and the face below which the robot pushes the body.
CONTACT = 0.005
#: Gain (1/s) of the sideways correction while pushing.
LATERAL_GAIN = 2.0
#: Steps without the body moving (by a millimetre) that end a push.
STALL_STEPS = 3
#: Manoeuvres tried for one body, one pose of it and one passage, at most.
ATTEMPTS = 3
#: How far (m) beyond the robot a manoeuvre goes on along the passage it cleared.
ONWARD = 3.0
#: A way round the bodies blocking the passage is taken when at most this many times as long as
#: the straight way past them; else they are pushed.
DETOUR = 2.0
#: cos 45°: a push carries a body along the lead when it points this close to the lead's way.
CARRY_ALIGNMENT = math.cos(math.pi / 4)

_DIRECTIONS = {"+x": (1.0, 0.0), "-x": (-1.0, 0.0), "+y": (0.0, 1.0), "-y": (0.0, -1.0)}


@dataclass(frozen=True)
class Body:
    """What a manoeuvre needs of a movable body: its index among the movable bodies (the order of
    the state's poses), half sizes, and floor friction force μ·m·g and mass (from K)."""

    index: int
    name: str
    half: tuple[float, float]
    friction_force: float
    mass: float


def rectangle(pose, half) -> np.ndarray:
    """The (4, 2) corners, counter-clockwise, of a box of half sizes `half` at `pose` (x, y, yaw)."""
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    hx, hy = half
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    return local @ np.array([[c, s], [-s, c]]) + (x, y)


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


class PushManoeuvres:
    """Proposes manoeuvres for a `PushSystem` in knowledge mode (see the module docstring).
    `pushable` names the movable bodies this robot can move (not immovable, not jammed);
    `fixed_rectangles` are the obstacles no push moves: fixed, immovable and jammed bodies."""

    def __init__(self, system, triangles: np.ndarray, pushable, fixed_rectangles,
                 probability: float = PROBABILITY):
        self.system = system
        self.triangles = np.asarray(triangles, dtype=float)
        self.probability = probability
        scene = system.scene
        self.radius = scene.robot.radius
        self.bodies = [Body(k, b.name, (b.box.size[0] / 2, b.box.size[1] / 2),
                            scene.friction_force(b), b.mass)
                       for k, b in enumerate(scene.movable_bodies)]
        self.pushable = [b for b in self.bodies if b.name in set(pushable)]
        self.navigator = GridNavigator(scene.workspace, fixed_rectangles, self.radius)
        #: the manoeuvres tried, by what they were for: a push by (body, its pose, passage), a
        #: move by (passage, goal). One that did what it meant to is not tried again for the
        #: same; none more than ATTEMPTS times.
        self.tried: dict[tuple, list[Manoeuvre | None]] = {}

    def propose(self, rng: np.random.Generator, state, passage: list[int], draw: bool = True):
        """A manoeuvre for the node of `state` and the lead's `passage` ahead of it (triangles
        from the node's own), or None: the draw (made unless `draw` is false) says a plain
        control this time, or no manoeuvre is to be had (see `_push`, `_around` and `_move`)."""
        if draw and rng.random() >= self.probability:
            return None
        poses = self.system.body_poses(state)
        robot = np.asarray(state[:2], dtype=float)
        blocked, nearest = self.first_blocked(poses, passage)
        if nearest is not None and _distance_to(nearest[1], robot) <= REACH:
            return (self._around(state, robot, poses, passage, blocked)
                    or self._push(rng, state, robot, poses, *nearest, passage[blocked:]))
        return self._move(state, robot, passage, blocked)

    def first_blocked(self, poses, passage) -> tuple[int, tuple | None]:
        """The index of the first triangle of `passage` that a pushable body overlaps (the
        passage's length when none does) and (that body, its rectangle), or None."""
        triangles = self.triangles[passage]
        low_corner, high_corner = triangles.min(axis=(0, 1)), triangles.max(axis=(0, 1))
        blocked, nearest = len(passage), None
        for body in self.pushable:
            x, y, _ = poses[body.index]
            reach = math.hypot(*body.half)
            if (x + reach < low_corner[0] or x - reach > high_corner[0]
                    or y + reach < low_corner[1] or y - reach > high_corner[1]):
                continue  # nowhere near the passage
            rect = rectangle(poses[body.index], body.half)
            low, high = overlap_intervals(rect, np.zeros(2), triangles).T
            hit = np.nonzero(low < high)[0]
            if len(hit) and hit[0] < blocked:
                blocked, nearest = int(hit[0]), (body, rect)
        return blocked, nearest

    def goal_along(self, robot, passage, blocked: int):
        """Where a move along `passage` goes: the centroid of the farthest of its triangles within
        ONWARD of the robot and before the first one a body overlaps (`blocked`); None when no
        such triangle lies beyond the robot's own."""
        if blocked <= 1:
            return None
        centroids = self.triangles[passage[:blocked]].mean(axis=1)
        near = np.nonzero(np.hypot(*(centroids - robot).T) <= ONWARD)[0]
        return centroids[near[-1] if len(near) else 0]

    def _push(self, rng, state, robot, poses, body: Body, rect, passage):
        """A push of `body`, which blocks `passage` near the robot, that clears the passage, or
        else carries the body along it; then on through the passage. None when no useful push
        does either, or none has a standing point the robot can reach."""
        key = self.system.body_key(state)
        tried = self.tried.setdefault((body.index, self.system.pose_in(key, body.index), tuple(passage)), [])
        if len(tried) >= ATTEMPTS or any(m is not None and m.done_what_meant for m in tried):
            return None
        pose = poses[body.index]
        kappa = self.system.kappa(key, [body.name])["bodies"][body.name]
        triangles = self.triangles[passage]
        lead = self._lead_direction(pose, triangles)
        candidates = []  # (carries?, cost, direction, standing point, offset, distance)
        for mregion in kappa["mregions"]:
            if not mregion["useful"]:
                continue
            direction, travel = mregion["direction"], mregion["travel"]
            unit = push_axis(pose[2], direction)
            place = self._standing_point(state, pose, body, direction)
            if place is None:
                continue
            stand, offset = place
            approach = float(np.hypot(*(stand - robot)))
            clear = clearing_distance(rect, unit, triangles)
            if clear + CLEARANCE <= travel:
                distance = rng.uniform(clear + CLEARANCE, min(travel, clear + CLEARANCE + self.radius))
                candidates.append((False, approach + clear, direction, stand, offset, distance))
            elif unit @ lead >= CARRY_ALIGNMENT:
                extent = 2 * body.half[0 if direction[1] == "x" else 1]
                distance = rng.uniform(min(extent, travel), travel)
                candidates.append((True, approach + distance, direction, stand, offset, distance))
        candidates.sort(key=lambda c: (c[0], c[1]))
        others = self.rectangles(state)
        for _, _, direction, stand, offset, distance in candidates:
            path = self.navigator.path(robot, stand, others)
            if path is not None:
                manoeuvre = Manoeuvre(self, path, Push(body, direction, distance, offset), passage)
                tried.append(manoeuvre)
                return manoeuvre
        tried.append(None)  # no useful push reachable: counted as a try
        return None

    def _move(self, state, robot, passage, blocked: int):
        """A move along the passage, clear of every body (κ allows no contact outside an
        mRegion), to `goal_along` it. None when there is no such goal or no way there."""
        return self._move_to(state, robot, passage, self.goal_along(robot, passage, blocked))

    def _around(self, state, robot, poses, passage, blocked: int):
        """A move past the bodies that block the passage, when the robot can go round them near
        by: to the first triangle beyond them that no body overlaps, within ONWARD. None when
        there is none, or the way round is not near (the window of the grid) or more than DETOUR
        times as long as the straight way."""
        rest = passage[blocked:]
        free_after, _ = self.first_blocked(poses, rest[::-1])
        beyond = len(rest) - free_after  # rest[beyond:] is free of bodies
        if beyond >= len(rest):
            return None
        goal = self.triangles[rest[beyond]].mean(axis=0)
        if math.dist(goal, robot) > ONWARD:
            return None
        return self._move_to(state, robot, passage, goal, DETOUR)

    def _move_to(self, state, robot, passage, goal, detour: float = math.inf):
        """A move to `goal` clear of every body, at most `detour` times as long as the straight
        way; tried once per passage and goal once done, ATTEMPTS times at most."""
        if goal is None:
            return None
        tried = self.tried.setdefault((tuple(passage), round(goal[0], 2), round(goal[1], 2)), [])
        if len(tried) >= ATTEMPTS or any(m is not None and m.done_what_meant for m in tried):
            return None
        path = self.navigator.path(robot, goal, self.rectangles(state))
        if path is not None and _length(path) > detour * math.dist(robot, goal):
            path = None
        manoeuvre = None if path is None else Manoeuvre(self, path)
        tried.append(manoeuvre)
        return manoeuvre

    def rectangles(self, state) -> list[np.ndarray]:
        """The rectangles of every movable body in `state`."""
        return [rectangle(p, b.half) for b, p in zip(self.bodies, self.system.body_poses(state))]

    def _standing_point(self, state, pose, body: Body, direction: str):
        """Where the robot stands to push, STAND_OFF beyond touching the face behind the push, and
        the offset of that point from the face's centre line: on the centre line, or as near to it
        as the robot keeps clear of the fixed bodies and the other movable ones (a box lying
        against a wall is pushed along it off-centre); None when no point of the face will do."""
        along = 0 if direction[1] == "x" else 1
        extent, half_face = body.half[along], body.half[1 - along]
        unit = push_axis(pose[2], direction)
        normal = np.array([-unit[1], unit[0]])
        behind = np.asarray(pose[:2]) - unit * (extent + self.radius + STAND_OFF)
        near = [r for b, r in zip(self.bodies, self.rectangles(state)) if b is not body]
        near += self.navigator.fixed_near(behind, self.radius + half_face + STAND_CLEARANCE)
        for offset in _offsets(half_face):
            point = behind + normal * offset
            if all(_distance_to(r, point) >= self.radius + STAND_CLEARANCE for r in near):
                return point, offset
        return None

    @staticmethod
    def _lead_direction(pose, triangles) -> np.ndarray:
        """Unit vector from the body toward the passage's last triangle."""
        towards = triangles[-1].mean(axis=0) - np.asarray(pose[:2])
        norm = float(np.hypot(*towards))
        return towards / norm if norm > 0 else np.zeros(2)


@dataclass(frozen=True)
class Push:
    """The push of a manoeuvre: which body, along which of its directions, how far, and how far
    off the centre line of the face the robot pushes."""

    body: Body
    direction: str
    distance: float
    offset: float = 0.0


def _offsets(half_face: float, step: float = 0.02):
    """0, then ±step, ±2·step, ... within the face's half width."""
    yield 0.0
    k = 1
    while k * step <= half_face:
        yield k * step
        yield -k * step
        k += 1


def _length(path) -> float:
    return sum(math.dist(a, b) for a, b in zip(path, path[1:]))


def _straightness(robot, waypoints) -> float:
    """(1 + cos θ) / 2 of the turn θ the path makes at its next waypoint: 1 straight on, 0 back."""
    a, b = waypoints[0] - robot, waypoints[1] - waypoints[0]
    norms = float(np.hypot(*a)) * float(np.hypot(*b))
    return 1.0 if norms < 1e-12 else (1.0 + float(a @ b) / norms) / 2


def _distance_to(rect: np.ndarray, point: np.ndarray) -> float:
    """Distance from `point` to the rectangle `rect` (0 inside)."""
    centre = rect.mean(axis=0)
    u, v = rect[1] - rect[0], rect[3] - rect[0]
    lu, lv = float(np.hypot(*u)), float(np.hypot(*v))
    d = point - centre
    du = abs(float(d @ u)) / lu - lu / 2
    dv = abs(float(d @ v)) / lv - lv / 2
    return float(np.hypot(max(du, 0.0), max(dv, 0.0)))


class Manoeuvre:
    """A manoeuvre as a closed-loop controller: `next_control(state)` is the force for the next
    step from the state reached, or None when the manoeuvre is over. Phases: approach (follow
    `path`; for a move, that is all), push (until the body has moved the push's distance along
    its first direction, or stops moving), onward (on through the cleared `passage`, as a move
    planned from where the push left the bodies), then one braking step.
    `done_what_meant` says whether it went as far as meant: the push's distance, or the move's
    path to its end."""

    def __init__(self, guide: PushManoeuvres, path, push: Push | None = None, passage=()):
        self.guide = guide
        self.system = system = guide.system
        self.push = push
        self.passage = passage
        self.phase = "approach"
        self.origin = None  # where the body was, and which way it was pushed, when the push began
        self.progress = []  # the body's progress along the push, per push step
        self.done_what_meant = False
        self.steps_left = self._steps_for(path)
        if push is not None:
            self.steps_left += int(2 * push.distance / (PUSH_SPEED * system.max_speed * system.dt))
        self.waypoints = [np.asarray(p, dtype=float) for p in path[1:]]

    def _steps_for(self, path) -> int:
        """A bound on the steps to follow `path`: twice its length at cruising speed, and some."""
        return int(2 * _length(path) / (CRUISE * self.system.max_speed * self.system.dt)) + 20

    def next_control(self, state):
        self.steps_left -= 1
        if self.steps_left < 0 or self.phase == "done":
            return None
        robot, velocity = np.asarray(state[0:2], dtype=float), np.asarray(state[2:4], dtype=float)
        if self.phase == "approach":
            control = self._along_path(robot, velocity)
            if control is not None:
                return control
            self.phase = "push" if self.push is not None else "done"
            self.done_what_meant = self.push is None
        if self.phase == "push":
            control = self._push(state, robot, velocity)
            if control is not None:
                return control
            path = self._onward(state, robot) if self.done_what_meant else None
            if path is not None:
                self.phase = "onward"
                self.waypoints = [np.asarray(p, dtype=float) for p in path[1:]]
                self.steps_left = self._steps_for(path)
        if self.phase == "onward":
            control = self._along_path(robot, velocity)
            if control is not None:
                return control
        self.phase = "done"
        if float(np.hypot(*velocity)) < 1e-3:
            return None
        return self._force(self.system.robot_mass, np.zeros(2), velocity)
    def _onward(self, state, robot):
        """The path of a move on through the passage from where the push left the bodies, first
        backing off the face the robot pushed (touching it, it may only move within the mRegion)."""
        guide = self.guide
        blocked, _ = guide.first_blocked(self.system.body_poses(state), self.passage)
        goal = guide.goal_along(robot, self.passage, blocked)
        if goal is None:
            return None
        _, first_unit = self.origin
        back = robot - first_unit * STAND_OFF
        path = guide.navigator.path(back, goal, guide.rectangles(state))
        return None if path is None else [robot] + path

    def _force(self, mass, desired, velocity, feed=0.0, unit=None):
        """The force that brings the velocity to `desired` in one step, plus `feed` newtons along
        `unit`, within the robot's bound."""
        force = mass * (desired - velocity) / self.system.dt
        if unit is not None:
            force = force + feed * unit
        norm = float(np.hypot(*force))
        bound = self.system.max_force
        if norm > bound:
            force = force * (bound / norm)
        return (float(force[0]), float(force[1]))

    def _along_path(self, robot, velocity):
        """The force toward the next waypoint (braking to stop at the last), or None there."""
        system = self.system
        while self.waypoints:
            last = len(self.waypoints) == 1
            gap = float(np.hypot(*(self.waypoints[0] - robot)))
            slow = float(np.hypot(*velocity)) <= 0.1 * system.max_speed
            if gap > (STAND_TOLERANCE if last else WAYPOINT_TOLERANCE) or (last and not slow):
                break
            self.waypoints.pop(0)
        if not self.waypoints:
            return None
        heading = self.waypoints[0] - robot
        gap = float(np.hypot(*heading))
        remaining = gap + _length(self.waypoints)
        brake = 0.5 * system.max_force / system.robot_mass
        cruise = CRUISE * system.max_speed
        corner = cruise * _straightness(robot, self.waypoints) if len(self.waypoints) > 1 else 0.0
        # braking in time to stop at the end and to turn at the next corner, and never further in
        # one step than half the way left
        speed = min(cruise, math.sqrt(2 * brake * remaining), math.sqrt(corner ** 2 + 2 * brake * gap),
                    0.5 * remaining / system.dt)
        desired = heading / gap * speed if gap > 1e-9 else np.zeros(2)
        return self._force(system.robot_mass, desired, velocity)

    def _push(self, state, robot, velocity):
        system, push = self.system, self.push
        x, y, yaw = system.body_poses(state)[push.body.index]
        centre = np.array([x, y])
        unit = push_axis(yaw, push.direction)
        if self.origin is None:
            self.origin = (centre, unit)
        origin, first_unit = self.origin
        progress = float((centre - origin) @ first_unit)
        self.progress.append(progress)
        if progress >= push.distance:
            self.done_what_meant = True
            return None
        if len(self.progress) > 2 * STALL_STEPS and progress - self.progress[-1 - STALL_STEPS] < 1e-3:
            return None  # the body does not move: something holds it
        normal = np.array([-unit[1], unit[0]])
        lateral = float((robot - centre) @ normal) - push.offset
        desired = unit * PUSH_SPEED * system.max_speed - normal * LATERAL_GAIN * lateral
        extent = push.body.half[0 if push.direction[1] == "x" else 1]
        gap = float((centre - robot) @ unit) - extent - system.scene.robot.radius
        if gap > CONTACT:  # not touching yet: the robot alone, no friction to overcome
            return self._force(system.robot_mass, desired, velocity)
        return self._force(system.robot_mass + push.body.mass, desired, velocity,
                           push.body.friction_force, unit)
