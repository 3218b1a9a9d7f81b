"""What an execution tracks and what it reports: the reference (one control per step and the
states predicted), the record of an execution, the end of one, and a step of the true world."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from planner_backend.robots.physics import BODY_FIELDS, ROBOT_FIELDS
from planner_backend.robots.push_system import PushSystem

#: Steps at the end of a reference that hold the robot where the plan ends.
TAIL_STEPS = 10


@dataclass
class Reference:
    """What the executor tracks: one control per step and the predicted states, `states[0]`
    where the first control starts (so `len(states) == len(controls) + 1`)."""

    controls: list[tuple[float, float]]
    states: list[np.ndarray]
    planned: int = -1  # the steps before the tail (-1: all of them)

    def __post_init__(self):
        if self.planned < 0:
            self.planned = len(self.controls)

    @classmethod
    def from_segments(cls, controls: Sequence, steps: Sequence[int], states: Sequence) -> "Reference":
        """A plan's controls, `controls[i]` held for `steps[i]` steps, and its replayed states,
        with a tail."""
        per_step = [(float(c[0]), float(c[1])) for c, n in zip(controls, steps) for _ in range(int(n))]
        return cls(per_step, [np.asarray(s, dtype=float) for s in states[:len(per_step) + 1]]).with_tail()

    def with_tail(self, end=None) -> "Reference":
        """This reference followed by TAIL_STEPS steps that hold the robot at rest where it ends
        (or where the state `end` has it)."""
        rest = np.array(self.states[-1] if end is None else end, dtype=float)
        rest[2:4] = 0.0
        return Reference(self.controls + [(0.0, 0.0)] * TAIL_STEPS, self.states + [rest] * TAIL_STEPS,
                         len(self.controls))

    def __len__(self) -> int:
        return len(self.controls)


@dataclass
class Execution:
    """One execution: whether the true trace satisfied φ, why it ended (`reason`: "accepted" or
    a failure of planner_backend/execution/executor.py, with `detail`), the re-plans and
    re-anchorings made, the steps taken, its wall-clock time (re-planning included), the true
    trace, and the true states and the controls applied (E_init of the true world first)."""

    succeeded: bool
    reason: str
    detail: str | None
    replans: int
    reanchors: int
    steps: int
    time: float
    trace: list[str]
    events: list[dict] = field(default_factory=list)
    states: list[np.ndarray] = field(default_factory=list, repr=False)
    controls: list[tuple[float, float]] = field(default_factory=list, repr=False)

    def to_dict(self) -> dict:
        return {"succeeded": self.succeeded, "reason": self.reason, "detail": self.detail,
                "replans": self.replans, "reanchors": self.reanchors, "steps": self.steps,
                "time": round(self.time, 4), "trace": self.trace, "events": self.events}


class Ended(Exception):
    """Execution is over (raised from deep inside a step, caught by `Executor.run`)."""

    def __init__(self, reason: str, detail: str | None = None):
        super().__init__(reason)
        self.reason, self.detail = reason, detail


def advance(system: PushSystem, state, control):
    """One step of `system`'s physics from `state`: (the new state, the movable bodies touched),
    or (None, "collision" | "outside-workspace")."""
    outcome = system.world.step(state, control, system.substeps)
    if outcome.fixed_contact:
        return None, "collision"
    new = outcome.snapshot
    x0, y0, x1, y1 = system.workspace
    if not (x0 <= new[0] <= x1 and y0 <= new[1] <= y1):
        return None, "outside-workspace"
    return new, outcome.touched


def motions(before, after) -> np.ndarray:
    """How far each body moved between two states (m)."""
    a = before[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS)
    b = after[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS)
    return np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1])
