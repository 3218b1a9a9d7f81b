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
- where no useful push can be had but one would serve were its mRegion not occupied by another
  movable body (κ says which), that body is pushed out of the mRegion first: boxes jammed in a
  row are cleared from the one whose face is free;
- a blocking body the robot can go round near by is passed (`_around`) rather than pushed, and
  where nothing blocks, a *move* follows the passage clear of every body (`_move`).

Each kind of manoeuvre is tried a few times per body pose and passage (`tried`), so a push that
cannot work is not drawn again and again. The planner (ltl_planner.py) follows a manoeuvre that
did what it meant with the next one from where it ended, so a cleared door is gone through.

A manoeuvre is then executed closed-loop, one control of one step at a time: follow a grid path
(planner_backend/guidance/navigation.py) to the standing point in the mRegion, then push along the
direction, correcting sideways to stay on the face's centre line, with the floor friction the
ontology knows (μ·m·g) fed forward, until the body has moved the sampled distance. Every control
goes through the system's PROPAGATOR and VALIDITYCHECKER and enters the tree as ordinary nodes,
so solutions replay and certify as any other.
"""

from __future__ import annotations

import math

import numpy as np

from kb.planar import axis_of, clearing_distance, distance_to, overlapping, path_length, push_axis, rectangle, rectangles
from planner_backend.guidance.controller import STAND_OFF, Body, Manoeuvre, Push
from planner_backend.guidance.drive import Drive, movables_near
from planner_backend.guidance.navigation import WINDOW, GridNavigator

#: How often an expansion tries a manoeuvre (a push, a way round or a move) instead of a plain
#: control.
PROBABILITY = 0.5
#: A body farther than this from the robot (m, between the robot's centre and the body's
#: footprint) is left to plain controls to approach.
REACH = 2.0
#: Where the robot stands to push, it keeps at least this far (m, beyond touching) from
#: everything but the body it pushes.
STAND_CLEARANCE = 0.03
#: Distance (m) past the least clearing translation that a push aims for, at least.
OVERSHOOT = 0.05
#: Manoeuvres tried for one body, one pose of it and one passage, at most.
ATTEMPTS = 3
#: How far (m) beyond the robot a manoeuvre goes on along the passage it cleared.
ONWARD = 3.0
#: A way round the bodies blocking the passage is taken when at most this many times as long as
#: the straight way past them; else they are pushed.
DETOUR = 2.0
#: cos 45°: a push carries a body along the lead when it points this close to the lead's way.
CARRY_ALIGNMENT = math.cos(math.pi / 4)


class PushManoeuvres:
    """Proposes manoeuvres for a `PushSystem` in knowledge mode (see the module docstring).
    `pushable` names the movable bodies this robot can move (not immovable, not jammed);
    `fixed_rectangles` are the obstacles no push moves: fixed, immovable and jammed bodies;
    `slop` the rule base's contact slop (a body overlapping a triangle by no more does not block
    it)."""

    def __init__(self, system, triangles: np.ndarray, pushable, fixed_rectangles, slop: float,
                 probability: float = PROBABILITY):
        self.system = system
        self.triangles = np.asarray(triangles, dtype=float)
        self.slop = slop
        self.probability = probability
        scene = system.scene
        self.radius = scene.robot.radius
        self.bodies = [Body(k, b.name, b.box.half, scene.friction_force(b), b.mass)
                       for k, b in enumerate(scene.movable_bodies)]
        self.pushable = [b for b in self.bodies if b.name in set(pushable)]
        self.pushable_index = {b.index for b in self.pushable}
        self._pushable_by_name = {b.name: b for b in self.pushable}
        self._pushable_rows = np.array([b.index for b in self.pushable], dtype=int)
        self._pushable_reach = np.array([math.hypot(*b.half) for b in self.pushable])
        self.body_reach = np.array([math.hypot(*b.half) for b in self.bodies])
        self.halves = np.array([b.half for b in self.bodies], dtype=float).reshape(-1, 2)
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
        poses = self.system.poses(state)
        robot = np.asarray(state[:2], dtype=float)
        blocked, nearest = self.first_blocked(poses, passage)
        if nearest is not None and distance_to(nearest[1], robot) <= REACH:
            return (self._around(state, robot, poses, passage, blocked)
                    or self._drive(state, robot, passage)
                    or self._push(rng, state, robot, poses, *nearest, passage[blocked:]))
        return self._move(state, robot, passage, blocked) or self._drive(state, robot, passage)

    def first_blocked(self, poses, passage) -> tuple[int, tuple | None]:
        """The index of the first triangle of `passage` that a pushable body overlaps (the
        passage's length when none does) and (that body, its rectangle), or None; of bodies
        overlapping that triangle, the first in the scene's order."""
        triangles = self.triangles[passage]
        low, high = triangles.min(axis=1), triangles.max(axis=1)  # (m, 2) each
        xy, reach = poses[self._pushable_rows, :2], self._pushable_reach[:, None]
        near = ((xy[:, None, 0] + reach >= low[None, :, 0]) & (xy[:, None, 0] - reach <= high[None, :, 0])
                & (xy[:, None, 1] + reach >= low[None, :, 1]) & (xy[:, None, 1] - reach <= high[None, :, 1]))
        rows, tris = np.nonzero(near)
        if not len(rows):
            return len(passage), None
        bodies = self._pushable_rows[rows]
        hit = overlapping(rectangles(poses[bodies], self.halves[bodies]), triangles[tris], self.slop)
        if not hit.any():
            return len(passage), None
        rows, tris = rows[hit], tris[hit]
        first = int(tris.min())
        body = self.pushable[int(rows[tris == first].min())]
        return first, (body, rectangle(poses[body.index], body.half))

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
        """A push of `body`, which blocks `passage` near the robot, that clears the passage; else
        a push of a movable body out of the mRegion of such a push (`_clearing`); else a push
        that carries the body along the passage; then on through it. Only pushes whose standing
        point the robot can reach count. None when there is none."""
        key = self.system.body_key(state)
        tried = self.tried.setdefault((body.index, self.system.pose_in(key, body.index), tuple(passage)), [])
        if len(tried) >= ATTEMPTS or any(m is not None and m.done_what_meant for m in tried):
            return None
        kappa = self.system.kappa(key, [body.name])["bodies"][body.name]
        triangles = self.triangles[passage]
        lead = self._lead_direction(poses[body.index], triangles)
        own = self._candidates(rng, state, robot, poses, body, rect, kappa, triangles, lead)
        manoeuvre = (self._first_reachable(state, robot, [c for c in own if not c[0]], passage)
                     or self._clearing(rng, state, robot, key, poses, body, rect, kappa, triangles, lead, passage)
                     or self._first_reachable(state, robot, [c for c in own if c[0]], passage))
        tried.append(manoeuvre)  # None too: no useful push reachable counts as a try
        return manoeuvre

    def _candidates(self, rng, state, robot, poses, body: Body, rect, kappa, regions, lead) -> list[tuple]:
        """The useful pushes of `body` (κ `kappa`) that get it off `regions` (polygons) or, with
        a `lead`, carry it along (`_serves`), each as (carries?, cost, body, direction, standing
        point, offset, distance), cheapest first: the distance to the standing point plus the
        push's."""
        pose = poses[body.index]
        candidates = []
        for mregion in kappa["mregions"]:
            if not mregion["useful"]:
                continue
            direction, travel = mregion["direction"], mregion["travel"]
            place = self._standing_point(state, pose, body, direction, mregion["polygon"])
            if place is None:
                continue
            served = self._serves(rect, pose, mregion, regions, lead)
            if served is None:
                continue
            stand, offset = place
            approach = float(np.hypot(*(stand - robot)))
            carries, clear = served
            if carries:
                distance = rng.uniform(min(2 * body.half[axis_of(direction)], travel), travel)
                candidates.append((True, approach + distance, body, direction, stand, offset, distance))
            else:
                distance = rng.uniform(clear + OVERSHOOT, min(travel, clear + OVERSHOOT + self.radius))
                candidates.append((False, approach + clear, body, direction, stand, offset, distance))
        return sorted(candidates, key=lambda c: c[1])

    def _first_reachable(self, state, robot, candidates, passage):
        """The manoeuvre of the first of `candidates` (`_candidates`) whose standing point the
        robot can reach clear of the other bodies, or None."""
        others = self.rectangles_near(state, [robot, *(c[4] for c in candidates)])
        for _, _, body, direction, stand, offset, distance in candidates:
            path = self.navigator.path(robot, stand, others)
            if path is not None:
                return Manoeuvre(self, path, Push(body, direction, distance, offset), passage)
        return None

    def _clearing(self, rng, state, robot, key, poses, body: Body, rect, kappa, regions, lead, passage):
        """A push that clears the mRegion of a push of `body` that would serve (`_serves`) but
        for the movable body standing in it (κ: occupied, by that body): the first push of a
        jam of boxes in a row, which frees the face the next one is pushed from. None when no
        such mRegion has an occupant the robot can push out of it. `key`: the state's body key."""
        pose = poses[body.index]
        for mregion in kappa["mregions"]:
            occupant = self._pushable_by_name.get(mregion.get("by")) if mregion.get("reason") == "occupied" else None
            if occupant is None or self._serves(rect, pose, mregion, regions, lead) is None:
                continue
            occupant_kappa = self.system.kappa(key, [occupant.name])["bodies"][occupant.name]
            region = np.asarray(mregion["polygon"], dtype=float)[None]
            candidates = self._candidates(rng, state, robot, poses, occupant,
                                          rectangle(poses[occupant.index], occupant.half), occupant_kappa, region, None)
            manoeuvre = self._first_reachable(state, robot, candidates, passage)
            if manoeuvre is not None:
                return manoeuvre
        return None

    def _serves(self, rect, pose, mregion, regions, lead):
        """How a push along κ's `mregion` of the body of rectangle `rect` and `pose` gets it off
        `regions` (convex polygons): (False, s) when it clears them within its travel, s the
        least clearing translation; else (True, None) when the push carries it along `lead`
        (a unit vector; None: never); else None."""
        unit = push_axis(pose[2], mregion["direction"])
        clear = clearing_distance(rect, unit, regions, self.slop)
        if clear + OVERSHOOT <= mregion["travel"]:
            return False, clear
        if lead is not None and unit @ lead >= CARRY_ALIGNMENT:
            return True, None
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
        path = self.navigator.path(robot, goal, self.rectangles_near(state, [robot, goal]))
        if path is not None and path_length(path) > detour * math.dist(robot, goal):
            path = None
        manoeuvre = None if path is None else Manoeuvre(self, path)
        tried.append(manoeuvre)
        return manoeuvre

    def rectangles_near(self, state, points, exclude=None, margin: float = 0.0) -> list[np.ndarray]:
        """The rectangles of the movable bodies in `state` (but `exclude`) that may lie within
        the navigator's window around `points`, grown by `margin`."""
        poses = self.system.poses(state)
        reach = WINDOW + self.radius + margin
        low, high = np.min(points, axis=0) - reach, np.max(points, axis=0) + reach
        xy = poses[:, :2]
        near = np.nonzero(((xy + self.body_reach[:, None] >= low) & (xy - self.body_reach[:, None] <= high)).all(axis=1))[0]
        near = near[near != exclude] if exclude is not None else near
        return list(rectangles(poses[near], self.halves[near]))

    def soft_route(self, state, goal):
        """A soft path (navigation.soft_path) from the robot in `state` to `goal` through the
        pushable bodies there, and its price; None when there is none."""
        robot = np.asarray(state[:2], dtype=float)
        return self.navigator.soft_path(robot, goal, movables_near(self, state, [robot, goal]))

    def _drive(self, state, robot, passage):
        """A drive (planner_backend/guidance/drive.py) along `passage` to the farthest of its triangles
        within ONWARD of the robot, pushing aside what is in the way; tried once per passage and
        goal once done, ATTEMPTS times at most. None when there is no way."""
        centroids = self.triangles[passage].mean(axis=1)
        near = np.nonzero(np.hypot(*(centroids - robot).T) <= ONWARD)[0]
        if len(near) == 0 or near[-1] == 0:
            return None
        goal = centroids[near[-1]]
        tried = self.tried.setdefault(("drive", tuple(passage), round(goal[0], 2), round(goal[1], 2)), [])
        if len(tried) >= ATTEMPTS or any(m is not None and m.done_what_meant for m in tried):
            return None
        found = self.soft_route(state, goal)
        drive = None if found is None else Drive(self, state, goal, found[0])
        tried.append(drive)
        return drive

    def _standing_point(self, state, pose, body: Body, direction: str, mregion):
        """Where the robot stands to push, inside the mRegion `mregion` (κ's polygon of it): on
        the line through the face's centre along the push, STAND_OFF beyond touching the face or
        less where the mRegion is shallower, and the offset of that point from the face's centre
        line: on it, or as near to it as the robot keeps clear of the fixed bodies and the other
        movable ones (a box lying against a wall is pushed along it off-centre); None when no
        point of the face will do."""
        along = axis_of(direction)
        extent, half_face = body.half[along], body.half[1 - along]
        unit = push_axis(pose[2], direction)
        depth = float(np.ptp(np.asarray(mregion, dtype=float) @ unit))
        beyond = min(STAND_OFF, depth - self.radius)
        if beyond < 0:
            return None
        normal = np.array([-unit[1], unit[0]])
        behind = np.asarray(pose[:2]) - unit * (extent + self.radius + beyond)
        near = self.rectangles_near(state, [behind], exclude=body.index)
        near += self.navigator.fixed_near(behind, self.radius + half_face + STAND_CLEARANCE)
        for offset in _offsets(half_face):
            point = behind + normal * offset
            if all(distance_to(r, point) >= self.radius + STAND_CLEARANCE for r in near):
                return point, offset
        return None

    @staticmethod
    def _lead_direction(pose, triangles) -> np.ndarray:
        """Unit vector from the body toward the passage's last triangle."""
        towards = triangles[-1].mean(axis=0) - np.asarray(pose[:2])
        norm = float(np.hypot(*towards))
        return towards / norm if norm > 0 else np.zeros(2)


def _offsets(half_face: float, step: float = 0.02):
    """0, then ±step, ±2·step, ... within the face's half width."""
    yield 0.0
    k = 1
    while k * step <= half_face:
        yield k * step
        yield -k * step
        k += 1
