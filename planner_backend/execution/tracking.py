"""The tracking of an execution: the plan's force plus a feedback on the robot's deviation from
the reference, then a safety filter that keeps it clear of the fixed bodies and the walls
(planner_backend/execution/executor.py says when and why)."""

from __future__ import annotations

import math

import numpy as np

from kb.planar import distances_and_normals
from kb.scene import Scene
from planner_backend.execution.reference import Reference
from planner_backend.robots.physics import BODY_FIELDS, ROBOT_FIELDS, walls

#: Double pole of the robot's tracking-error dynamics per step (0: deadbeat, 1: no feedback).
POLE = 0.3
#: Clearance (m) the tracking keeps from fixed bodies and walls (see `Tracker.kept_clear`).
WALL_CLEARANCE = 0.015
#: In the tail, nearer than this (m) to where the plan ends, the robot feeds no friction forward.
ARRIVED = 1e-3


def fixed_rectangles(scene: Scene) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(centres, yaws, half sizes) of the fixed bodies and of the workspace's walls (as the
    physics builds them): what the robot must never touch."""
    boxes = [(b.box.center, b.box.yaw, b.box.half) for b in scene.bodies if not b.movable]
    boxes += [(centre, 0.0, half) for centre, half in walls(scene.workspace)]
    return (np.array([c for c, _, _ in boxes]), np.array([y for _, y, _ in boxes]),
            np.array([h for _, _, h in boxes]))


def bounded(fx: float, fy: float, nx: float, ny: float, bound: float) -> tuple[float, float]:
    """(fx, fy) within `bound`, its component along the unit (nx, ny) kept first, the rest cut."""
    if math.hypot(fx, fy) <= bound:
        return fx, fy
    along = max(-bound, min(bound, fx * nx + fy * ny))
    tx, ty = fx - along * nx, fy - along * ny
    room = math.sqrt(max(0.0, bound ** 2 - along ** 2))
    scale = min(1.0, room / math.hypot(tx, ty)) if tx or ty else 0.0
    return along * nx + tx * scale, along * ny + ty * scale


class Tracker:
    """The controls that track a reference in `system` (the true world's: its step, the robot's
    mass and force bound) for a robot of `radius` among the `fixed` rectangles (fixed_rectangles)
    and movable bodies of half sizes `halves`; the masses and frictions it feeds forward are a
    model's (`know`)."""

    def __init__(self, system, radius: float, fixed, halves: np.ndarray):
        self.system = system
        self.radius = radius
        self.fixed = fixed
        self.halves = halves
        self.body_mass: list[float] = []
        self.friction_force: list[float] = []

    def know(self, model: Scene):
        """Masses and floor friction forces μ·m·g of the movable bodies in `model`, by index."""
        bodies = model.movable_bodies
        self.body_mass = [b.mass for b in bodies]
        self.friction_force = [model.friction_force(b) for b in bodies]

    def control(self, state, touched, reference: Reference, k: int) -> tuple[float, float]:
        """`reference`'s control k plus the feedback on the deviation of `state` from its state k;
        `touched`: the bodies the robot touched in the step that reached `state`. The mass the
        feedback moves is the robot's, and along the normal of each contact the touched body's
        too (the robot slides along a face, and pushes along its normal). In the tail, the floor
        friction of the bodies it pushes is fed forward along the way left to go."""
        fx, fy = reference.controls[k]
        target = reference.states[k]
        ex, ey = target[0] - state[0], target[1] - state[1]
        evx, evy = target[2] - state[2], target[3] - state[3]
        if ex == ey == evx == evy == 0.0:
            return fx, fy
        dt = self.system.dt
        alpha = (1 - POLE) ** 2
        beta = 1 + alpha / 3 - POLE ** 2
        ax = (alpha * ex + beta * evx * dt) / dt ** 2
        ay = (alpha * ey + beta * evy * dt) / dt ** 2
        mass = self.system.robot_mass
        fx, fy = fx + mass * ax, fy + mass * ay
        if touched:
            _, away = self.bodies_near(state, list(touched))
            for k, (nx, ny) in zip(touched, away):
                along = self.body_mass[k] * (nx * ax + ny * ay)
                fx, fy = fx + along * nx, fy + along * ny
        gap = math.hypot(ex, ey)
        if touched and k >= reference.planned and gap > ARRIVED:
            feed = sum(self.friction_force[k] for k in touched) / gap
            fx, fy = fx + feed * ex, fy + feed * ey
        return self.kept_clear(state, *self.system.world.clamp_force(fx, fy))

    def kept_clear(self, state, fx: float, fy: float) -> tuple[float, float]:
        """The force changed as little as it takes for the robot, as the model predicts its next
        step free of contacts (x' = x + v·dt + (2/3)·(f/m)·dt², three physics sub-steps), to keep
        WALL_CLEARANCE from every fixed body and wall it is near, or not to come closer where it
        is closer already; within the force bound, the component away from the walls first. An
        actuator that is not what the scene says moves the robot millimetres off in a step at
        full force: plans that graze a wall by less collide in a world that is not the scene."""
        dt, mass = self.system.dt, self.system.robot_mass
        x, y, vx, vy = state[0:4]
        reach = self.radius + WALL_CLEARANCE + math.hypot(vx, vy) * dt + self.system.max_force / mass * dt ** 2
        distance, away = distances_and_normals((x, y), *self.fixed)
        for i in np.nonzero(distance < reach)[0][np.argsort(distance[distance < reach])]:
            gap = distance[i] - self.radius
            nx, ny = away[i]
            target = min(WALL_CLEARANCE, gap)
            predicted = gap + (nx * vx + ny * vy) * dt + (2 / 3) * (nx * fx + ny * fy) / mass * dt ** 2
            if predicted < target:
                push = (target - predicted) * mass / ((2 / 3) * dt ** 2)
                fx, fy = bounded(fx + push * nx, fy + push * ny, nx, ny, self.system.max_force)
        return fx, fy

    def bodies_near(self, state, indices) -> tuple[np.ndarray, np.ndarray]:
        """Clearance between the robot's disc and each of the movable bodies `indices` (negative:
        overlap), and the unit vectors from them toward the robot."""
        poses = state[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS)[indices]
        distance, away = distances_and_normals(state[:2], poses[:, :2], poses[:, 2], self.halves[indices])
        return distance - self.radius, away
