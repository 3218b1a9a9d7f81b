"""Drives: moves through clutter that push the movable bodies in the way aside (knowledge mode).

Among many boxes close together there is often no free way at all, and no one box whose push
clears one: the way is between boxes, through gaps narrower than the robot. What the robot can
do there is what physics-based planners without knowledge find by chance (SVG-MPPI's insight,
made deterministic here): go along a route whose boxes are light and have room to give, and push
them aside on the way (wedge between two, shove one ahead a little), never into a chain heavier
than its force. The knowledge says which route that is: κ of the bodies near the robot gives,
per face of each, whether the robot may touch it there, how far a push from there carries it
(chains included) and what it costs (prolog_rules/classification.pl, contact.pl); the route is
a minimum-constraint-removal path over those costs (navigation.soft_path).

A `Drive` is a closed-loop controller like the other manoeuvres (planner_backend/guidance/controller.py):
it follows its route, re-planned every REPLAN steps from the state reached (the bodies it pushed
are no longer where they were), until it reaches its goal, stops getting closer to it, or runs
out of steps. Every control goes through the system's PROPAGATOR and VALIDITYCHECKER.
"""

from __future__ import annotations

import math

import numpy as np

from kb.planar import rectangles, segment_distances
from planner_backend.guidance.navigation import WINDOW, Movable
from planner_backend.guidance.path_following import PathFollower

#: Steps between two plans of the route.
REPLAN = 8
#: A drive that has not come this much closer (m) to its goal in STALL steps ends.
PROGRESS = 0.05
STALL = 16
#: The goal is reached within this distance (m).
ARRIVED = 0.1


class Drive(PathFollower):
    """A drive to `goal` (see the module docstring); `done_what_meant` once there."""

    def __init__(self, guide, state, goal, path):
        super().__init__(guide.system, path)
        self.guide = guide
        self.phase = "drive"
        self.done_what_meant = False
        self.goal = np.asarray(goal, dtype=float)
        self.since_plan = 0
        self.closest = [math.dist(state[:2], goal)]
        self.steps_left = self._steps_for([state[:2], goal]) * 3

    def next_control(self, state):
        self.steps_left -= 1
        if self.steps_left < 0 or self.phase == "done":
            return None
        robot, velocity = np.asarray(state[0:2], dtype=float), np.asarray(state[2:4], dtype=float)
        gap = float(np.hypot(*(self.goal - robot)))
        self.closest.append(min(self.closest[-1], gap))
        if gap <= ARRIVED:
            self.done_what_meant = True
            return self._brake(velocity)
        if len(self.closest) > STALL and self.closest[-1 - STALL] - self.closest[-1] < PROGRESS:
            return self._brake(velocity)
        self.since_plan += 1
        if self.since_plan >= REPLAN or not self.waypoints:
            found = self.guide.soft_route(state, self.goal)
            if found is None:
                return self._brake(velocity)
            self.waypoints = [np.asarray(p, dtype=float) for p in found[0][1:]]
            self.since_plan = 0
        control = self._along_path(robot, velocity)
        return control if control is not None else self._brake(velocity)

    def _brake(self, velocity):
        self.phase = "done"
        if float(np.hypot(*velocity)) < 1e-3:
            return None
        return self._force(self.system.robot_mass, np.zeros(2), velocity)


def movables_near(guide, state, points) -> list[Movable]:
    """The pushable bodies that a soft path between the two `points` may cross (within the
    navigator's window of the segment between them), as soft paths see them (from κ in
    `state`)."""
    system = guide.system
    poses = system.poses(state)
    a, b = (np.asarray(p, dtype=float) for p in points)
    reach = WINDOW + guide.radius + guide.body_reach
    near = [k for k in np.nonzero(segment_distances(poses[:, :2], a, b) <= reach)[0].tolist()
            if k in guide.pushable_index]
    names = [system.body_names[k] for k in near]
    kappa = system.kappa(system.body_key(state), names)["bodies"] if names else {}
    force = system.max_force
    movables = []
    for k, name, rect in zip(near, names, rectangles(poses[near], guide.halves[near])):
        mregions = kappa[name]["mregions"]
        movables.append(Movable(rect,
                                {m["direction"]: m["contact"] for m in mregions},
                                {m["direction"]: m["travel"] for m in mregions},
                                {m["direction"]: m["force"] / force for m in mregions}))
    return movables

