"""Stalls of an execution: a body the robot has been pushing that does not move while the
reference moved it is probed with the robot's full force; one that still does not move is too
heavy for this robot in this world, and the executor's model learns it
(planner_backend/execution/executor.py)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from kb.scene import Scene
from planner_backend.execution.reference import motions
from planner_backend.robots.physics import BODY_FIELDS, ROBOT_FIELDS

#: A stall: steps in contact with a body that moved less than STALL_MOTION (m) while the
#: reference moved it more than STALL_EXPECTED (m); the probe's steps at full force.
STALL_STEPS = 5
STALL_MOTION = 1e-3
STALL_EXPECTED = 0.01
PROBE_STEPS = 5
#: How far beyond the force bound a body found too heavy is made in the executor's model.
IMMOVABLE_MARGIN = 1.5


def stalled(touched: list[frozenset[int]], expected: list[np.ndarray], states: list) -> list[int]:
    """The bodies that stalled over the last STALL_STEPS steps of an execution (`touched`: per
    state the bodies touched reaching it, `expected`: per step how far the reference moved each
    body, `states` the true states), in the order to probe them."""
    if len(expected) < STALL_STEPS:
        return []
    common = frozenset.intersection(*touched[-STALL_STEPS:])
    moved = motions(states[-STALL_STEPS - 1], states[-1])
    reference = np.sum(expected[-STALL_STEPS:], axis=0)
    return [k for k in common if moved[k] < STALL_MOTION and reference[k] >= STALL_EXPECTED]


def probe(run, k: int) -> bool:
    """Push body k with the robot's full force toward its centre for PROBE_STEPS steps of the
    execution `run` (its `step`, `states` and true system): whether it stayed where it was."""
    before = run.states[-1]
    i = ROBOT_FIELDS + BODY_FIELDS * k
    for _ in range(PROBE_STEPS):
        state = run.states[-1]
        dx, dy = state[i] - state[0], state[i + 1] - state[1]
        norm = math.hypot(dx, dy)
        force = run.true.max_force / norm
        run.step((dx * force, dy * force))
    return motions(before, run.states[-1])[k] < STALL_MOTION


def too_heavy(model: Scene, k: int) -> Scene:
    """`model` holding its movable body k too heavy to push: a friction whose μ·m·g is the force
    bound times IMMOVABLE_MARGIN, so that the rule base classifies it immovable."""
    body = model.movable_bodies[k]
    friction = IMMOVABLE_MARGIN * model.robot.max_force / (body.mass * model.gravity)
    learned = dataclasses.replace(body, friction=max(body.friction, friction))
    return dataclasses.replace(model, bodies=tuple(learned if b.name == body.name else b for b in model.bodies))
