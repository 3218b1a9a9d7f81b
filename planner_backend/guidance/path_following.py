"""The closed-loop controller every manoeuvre drives with: follow waypoints at cruising speed,
slowing for corners and stopping at the last, one force per step within the robot's bound."""

from __future__ import annotations

import math

import numpy as np

from kb.planar import path_length, straightness

#: Tolerances (m) for reaching a waypoint, and the last one.
WAYPOINT_TOLERANCE = 0.04
STAND_TOLERANCE = 0.03
#: Cruising speed as a fraction of the robot's speed bound.
CRUISE = 0.8


class PathFollower:
    """Follows `path` (its first point is where the robot starts) for a `system` with `dt`,
    `max_speed`, `max_force` and `robot_mass`; `steps_left` bounds the steps it may take."""

    def __init__(self, system, path):
        self.system = system
        self.steps_left = self._steps_for(path)
        self.waypoints = [np.asarray(p, dtype=float) for p in path[1:]]

    def _steps_for(self, path) -> int:
        """A bound on the steps to follow `path`: twice its length at cruising speed, and some."""
        return int(2 * path_length(path) / (CRUISE * self.system.max_speed * self.system.dt)) + 20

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
        remaining = gap + path_length(self.waypoints)
        brake = 0.5 * system.max_force / system.robot_mass
        cruise = CRUISE * system.max_speed
        corner = cruise * straightness(robot, self.waypoints) if len(self.waypoints) > 1 else 0.0
        # braking in time to stop at the end and to turn at the next corner, and never further in
        # one step than half the way left
        speed = min(cruise, math.sqrt(2 * brake * remaining), math.sqrt(corner ** 2 + 2 * brake * gap),
                    0.5 * remaining / system.dt)
        desired = heading / gap * speed if gap > 1e-9 else np.zeros(2)
        return self._force(system.robot_mass, desired, velocity)
