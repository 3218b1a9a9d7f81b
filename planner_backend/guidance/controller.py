"""A manoeuvre as a closed-loop controller (planner_backend/guidance/manoeuvres.py proposes them):
it follows a grid path to where it starts, pushes a body along one of its directions, correcting
sideways to stay on the face's centre line, with the floor friction the ontology knows (μ·m·g)
fed forward, and goes on through the passage it cleared; one force per step, each of which the
system propagates and checks as any other control."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kb.planar import axis_of, push_axis
from planner_backend.guidance.path_following import PathFollower

#: The robot stands at most this far (m) beyond touching the face it pushes (less where the
#: mRegion is shallower), and backs off as far from it before going on.
STAND_OFF = 0.04
#: The pushing speed as a fraction of the robot's speed bound.
PUSH_SPEED = 0.6
#: Gap (m) between the robot and the face below which the robot pushes the body.
CONTACT = 0.005
#: Gain (1/s) of the sideways correction while pushing.
LATERAL_GAIN = 2.0
#: Steps without the body moving (by a millimetre) that end a push.
STILL_STEPS = 3


@dataclass(frozen=True)
class Body:
    """What a manoeuvre needs of a movable body: its index among the movable bodies (the order of
    the state's poses), half sizes, and floor friction force μ·m·g and mass (from K)."""

    index: int
    name: str
    half: tuple[float, float]
    friction_force: float
    mass: float


@dataclass(frozen=True)
class Push:
    """The push of a manoeuvre: which body, along which of its directions, how far, and how far
    off the centre line of the face the robot pushes."""

    body: Body
    direction: str
    distance: float
    offset: float = 0.0


class Manoeuvre(PathFollower):
    """A manoeuvre as a closed-loop controller: `next_control(state)` is the force for the next
    step from the state reached, or None when the manoeuvre is over. Phases: approach (follow
    `path`; for a move, that is all), push (until the body has moved the push's distance along
    its first direction, or stops moving), onward (on through the cleared `passage`, as a move
    planned from where the push left the bodies), then one braking step.
    `done_what_meant` says whether it went as far as meant: the push's distance, or the move's
    path to its end."""

    def __init__(self, guide, path, push: Push | None = None, passage=()):
        super().__init__(guide.system, path)
        self.guide = guide
        system = self.system
        self.push = push
        self.passage = passage
        self.phase = "approach"
        self.origin = None  # where the body was, and which way it was pushed, when the push began
        self.progress = []  # the body's progress along the push, per push step
        self.done_what_meant = False
        if push is not None:
            self.steps_left += int(2 * push.distance / (PUSH_SPEED * system.max_speed * system.dt))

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
        if not len(self.passage):
            return None
        blocked, _ = guide.first_blocked(self.system.poses(state), self.passage)
        goal = guide.goal_along(robot, self.passage, blocked)
        if goal is None:
            return None
        _, first_unit = self.origin
        back = robot - first_unit * STAND_OFF
        path = guide.navigator.path(back, goal, guide.rectangles_near(state, [back, goal]))
        return None if path is None else [robot] + path

    def _push(self, state, robot, velocity):
        system, push = self.system, self.push
        x, y, yaw = system.poses(state)[push.body.index].tolist()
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
        if len(self.progress) > 2 * STILL_STEPS and progress - self.progress[-1 - STILL_STEPS] < 1e-3:
            return None  # the body does not move: something holds it
        normal = np.array([-unit[1], unit[0]])
        lateral = float((robot - centre) @ normal) - push.offset
        desired = unit * PUSH_SPEED * system.max_speed - normal * LATERAL_GAIN * lateral
        extent = push.body.half[axis_of(push.direction)]
        gap = float((centre - robot) @ unit) - extent - system.scene.robot.radius
        if gap > CONTACT:  # not touching yet: the robot alone, no friction to overcome
            return self._force(system.robot_mass, desired, velocity)
        return self._force(system.robot_mass + push.body.mass, desired, velocity,
                           push.body.friction_force, unit)
