"""The kinematic car of docs/CONTRACT.md, section 5, a `System` without physics.

The dynamics are those of OMPL's `LTLWithTriangulation` demo: state (x, y, yaw), control (v, ω),
both in [-max_speed, max_speed]; per step of dt = 0.025 s, x += v·dt·cos(yaw),
y += v·dt·sin(yaw), yaw += ω (ω is a turn per step, as in the demo, not a rate), yaw kept in
[-π, π). A state is valid when the reference point is inside the workspace and outside every
fixed body; the car's radius does not enter (docs/CONTRACT.md, section 5).
"""

from __future__ import annotations

import math

import numpy as np

from planner_backend.system import StepResult

DT = 0.025
MIN_STEPS = 1
MAX_STEPS = 10
#: A directed control turns by the heading error spread over the mean step count, so that an
#: average propagation ends facing the target.
TURN_SPREAD_STEPS = (MIN_STEPS + MAX_STEPS) / 2


def wrap_angle(a: float) -> float:
    """`a` in [-π, π)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class CarSystem:
    """The car as a `System`: states are (x, y, yaw) tuples, controls (v, ω) tuples."""

    dt = DT
    min_steps = MIN_STEPS
    max_steps = MAX_STEPS

    def __init__(self, scene):
        if scene.robot.model != "car":
            raise ValueError(f"scene {scene.name!r} has a {scene.robot.model} robot, not a car")
        self.scene = scene
        self.max_speed = m = scene.robot.max_speed
        self.control_bounds = ((-m, -m), (m, m))
        self.workspace = scene.workspace
        # per fixed body: centre, the rotation into its frame, half sizes (plain floats: this runs
        # for every propagation step)
        self._boxes = [(b.box.center[0], b.box.center[1], math.cos(b.box.yaw), math.sin(b.box.yaw),
                        b.box.size[0] / 2.0, b.box.size[1] / 2.0)
                       for b in scene.bodies if not b.movable]

    def start(self):
        return tuple(float(v) for v in self.scene.robot.start)

    def position(self, state):
        return state[0], state[1]

    def violation(self, x: float, y: float) -> str | None:
        """Why the point (x, y) is not a valid car position, or None when it is."""
        xmin, ymin, xmax, ymax = self.workspace
        if not (xmin <= x <= xmax and ymin <= y <= ymax):
            return "outside-workspace"
        for cx, cy, c, s, hx, hy in self._boxes:
            dx, dy = x - cx, y - cy
            if abs(dx * c + dy * s) <= hx and abs(dy * c - dx * s) <= hy:
                return "fixed-body"
        return None

    def sample_control(self, rng: np.random.Generator, state, toward=None):
        """Uniform in the control box; with `toward`, forward and turning toward that point,
        the turn spread over a few steps (ω is applied every step)."""
        m = self.max_speed
        if toward is None:
            v, w = rng.uniform(-m, m, size=2)
            return float(v), float(w)
        x, y, yaw = state
        error = wrap_angle(math.atan2(toward[1] - y, toward[0] - x) - yaw)
        w = min(m, max(-m, error / TURN_SPREAD_STEPS + rng.normal(0.0, 0.1 * m)))
        speed = m * (1.0 - abs(error) / math.pi)  # slow while facing away
        v = min(m, max(0.0, speed * rng.uniform(0.5, 1.0)))
        return float(v), float(w)

    def propagate(self, state, control, steps: int) -> StepResult:
        x, y, yaw = state
        v, w = control
        step = v * self.dt
        states = []
        for _ in range(steps):
            x += step * math.cos(yaw)
            y += step * math.sin(yaw)
            yaw += w
            if not -math.pi <= yaw < math.pi:
                yaw = wrap_angle(yaw)
            why = self.violation(x, y)
            if why is not None:
                return StepResult(states, stopped=why)
            states.append((x, y, yaw))
        return StepResult(states)
