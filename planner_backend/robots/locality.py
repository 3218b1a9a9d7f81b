"""Locality of the physics: the boxes a step simulates, those that anything moving could touch
within it (planner_backend/robots/physics.py leaves the others out of the pybullet world).

The robot's reach is taken from the centre of the CELL it stands in (so that steps from nearby
states simulate the same boxes), a moving box's from where it is. A box taken could push the
boxes within its travel in the step (what the robot's speed bound lets it go, beyond its own
speed), and those the boxes within what is left of it, and so on, as far as the robot's force
could push a chain of them (`chain_depth`): the gaps along a chain add up.
"""

from __future__ import annotations

import math

import numpy as np

from kb.planar import bounding_extents, box_gaps

REST_SPEED = 1e-9  # m/s (and rad/s): a box slower than this is at rest
WAKE_MARGIN = 0.1  # m: more than anything moves in one physics step
#: How many answers a world remembers.
LOCAL_MEMO = 4096
#: Side (m) of the cells of the floor whose centre stands for the robot when the boxes of a step
#: are chosen.
CELL = 1.0
#: The longest chain of touching boxes a step follows from a box it simulates.
MAX_CHAIN = 8
#: Gap (m) beyond how far a box can go in a step within which it still counts as touching the
#: next one (contact processing reaches a little beyond touching).
CHAIN_SLACK = 0.02


class LocalBoxes:
    """The boxes a step simulates, for boxes of `sizes` (k, 2) starting as `initial` (k, 6: x, y,
    yaw, vx, vy, ωz, the snapshot's layout), a robot of `radius`, `max_speed` and `max_force`,
    and the boxes' floor friction forces `frictions`. `reach[k]`: how close (centre to centre)
    something must come to touch box k, beyond its own reach; `robot_reach` the robot's."""

    def __init__(self, sizes: np.ndarray, initial: np.ndarray, radius: float, max_speed: float,
                 max_force: float, frictions):
        sizes = np.asarray(sizes, dtype=float).reshape(-1, 2)
        self.initial = initial
        self.max_speed = max_speed
        self.reach = np.array([math.hypot(*size) / 2 + WAKE_MARGIN / 2 for size in sizes.tolist()])
        self.reach_max = float(self.reach.max(initial=0.0))
        self.halves = sizes / 2
        self.robot_reach = radius + WAKE_MARGIN / 2
        self.chain_depth = chain_depth(max_force, frictions)
        #: how far a chain of touching boxes from a box taken could reach, at most
        self.longest_chain = self.chain_depth * (2 * self.reach_max + CHAIN_SLACK + 2 * max_speed)
        self._memo: dict[tuple, list[int]] = {}

    def __call__(self, robot_xy: np.ndarray, boxes: np.ndarray, horizon: float) -> list[int]:
        """The boxes (k, 6) a step of `horizon` seconds from the robot at `robot_xy` simulates,
        ascending (see the module docstring)."""
        if not len(boxes):
            return []
        cell = np.floor(robot_xy / CELL)
        # what decides the answer: the cell, the horizon and the boxes not as the scene put them
        changed = np.nonzero((boxes != self.initial).any(axis=1))[0]
        key = (cell.tobytes(), horizon, changed.tobytes(), boxes[changed].tobytes())
        found = self._memo.get(key)
        if found is None:
            found = self._memo[key] = self._reached(boxes, (cell + 0.5) * CELL, horizon)
            if len(self._memo) > LOCAL_MEMO:
                self._memo.pop(next(iter(self._memo)))
        return found

    def _reached(self, boxes: np.ndarray, centre: np.ndarray, horizon: float) -> list[int]:
        """The boxes reached from the robot's cell centre and from the moving boxes."""
        travel = 2 * self.max_speed * horizon + WAKE_MARGIN
        moving = np.nonzero(np.abs(boxes[:, 3:6]).sum(axis=1) > REST_SPEED)[0]
        # the candidates: within what a chain from the robot's cell or a moving box could reach
        reach = self.robot_reach + travel + CELL * math.sqrt(0.5) + self.longest_chain
        around = np.abs(boxes[:, :2] - centre).max(axis=1) < reach + self.reach_max
        if len(moving):
            lo = boxes[moving, :2].min(axis=0) - self.longest_chain - self.reach_max
            hi = boxes[moving, :2].max(axis=0) + self.longest_chain + self.reach_max
            around |= ((boxes[:, :2] >= lo) & (boxes[:, :2] <= hi)).all(axis=1)
        candidates = np.nonzero(around)[0]
        if not len(candidates):
            return []
        near = boxes[candidates]
        xy, radius = near[:, :2], self.reach[candidates]
        speed = np.hypot(near[:, 3], near[:, 4])
        taken = (speed + np.abs(near[:, 5]) > REST_SPEED) | (
            ((xy - centre) ** 2).sum(axis=1) < (radius + self.robot_reach + travel + CELL * math.sqrt(0.5)) ** 2)
        budget = np.where(taken, self.max_speed * horizon + speed * horizon + CHAIN_SLACK, -np.inf)
        frontier = np.nonzero(taken)[0]
        if len(frontier) < len(candidates):
            # the boxes' bounding boxes, whose gaps are at most the boxes' own
            extent = bounding_extents(near[:, 2], self.halves[candidates])
            low, high = xy - extent, xy + extent
            for _ in range(self.chain_depth):
                if not len(frontier):
                    break
                gaps = box_gaps(low, high, low[frontier], high[frontier])
                left = np.where(taken[:, None], -np.inf, budget[None, frontier] - gaps)
                best = left.max(axis=1)
                reached = best > 0
                budget[reached] = best[reached]
                frontier = np.nonzero(reached)[0]
                taken[frontier] = True
        return candidates[taken].tolist()


def chain_depth(max_force: float, frictions) -> int:
    """How many boxes in a row the robot's force could push at most, the lightest first (at
    least one, at most MAX_CHAIN): how far a step's boxes reach through boxes touching."""
    total, depth = 0.0, 0
    for force in sorted(frictions):
        total += force
        if total > max_force or depth >= MAX_CHAIN:
            break
        depth += 1
    return max(1, depth)
