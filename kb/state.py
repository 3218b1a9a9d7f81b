"""Reading a state of the world, `{"robot": [x, y, yaw], "bodies": {name: [x, y, yaw], ...}}`
(ARCHITECTURE.md, "Knowledge answers"): the one checker of its shape, which the in-process
knowledge base (kb.local) and the service's request schemas (api/schemas.py) both call, so
that a state is refused the same way, naming the same field, wherever it comes from. Whether
the bodies are the scene's is the knowledge base's to say: it knows the scene."""

from __future__ import annotations

import math
from typing import NamedTuple

from kb.errors import BadInput
from kb.limits import MAX_BODIES, MAX_MAGNITUDE, shown

Pose = tuple[float, float, float]


class State(NamedTuple):
    robot: Pose
    bodies: dict[str, Pose]


class StateError(BadInput):
    """A state that is not one; `path` is where, inside the state (`("robot", 1)`), and
    `where` the same after the caller's name for the state (`state.robot[1]`)."""

    def __init__(self, message: str, prefix: str, path: tuple = ()):
        super().__init__(message, prefix + "".join(f"[{p}]" if isinstance(p, int) else f".{p}"
                                                   for p in path))
        self.path = path


def finite_number(value) -> float | None:
    """`value` as a float when it is a finite number (not a bool, not a numeric string)."""
    if isinstance(value, (bool, str)):
        return None
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):
        return None
    return number if math.isfinite(number) else None


def read_state(value, where: str = "state") -> State:
    """The state `value` read, or StateError naming the first field at fault after `where`."""
    if not isinstance(value, dict):
        raise StateError('expected {"robot": [x, y, yaw], "bodies": {...}}', where)
    if "robot" not in value:
        raise StateError("missing field", where, ("robot",))
    extra = sorted(set(value) - {"robot", "bodies"}, key=str)
    if extra:
        raise StateError("unknown field (allowed: bodies, robot)", where, (extra[0],))
    robot = _pose(value["robot"], where, ("robot",))
    bodies = value.get("bodies", {})
    if not isinstance(bodies, dict):
        raise StateError("expected a mapping from body names to [x, y, yaw]", where, ("bodies",))
    if len(bodies) > MAX_BODIES:
        raise StateError(f"{len(bodies)} bodies, more than the {MAX_BODIES} a scene may have",
                         where, ("bodies",))
    poses = {}
    for name, pose in bodies.items():
        if not isinstance(name, str):
            raise StateError(f"expected a body name, got {shown(name)}", where, ("bodies",))
        poses[name] = _pose(pose, where, ("bodies", name))
    return State(robot, poses)


def _pose(value, where: str, path: tuple) -> Pose:
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise StateError(f"expected [x, y, yaw], got {shown(value)}", where, path)
    pose = []
    for i, item in enumerate(value):
        number = finite_number(item)
        if number is None:
            raise StateError(f"expected a finite number, got {shown(item)}", where, (*path, i))
        if abs(number) > MAX_MAGNITUDE:  # the bound of a scene's numbers (docs/CONTRACT.md, section 6)
            raise StateError(f"{shown(item)} is beyond ±{MAX_MAGNITUDE:g}, the largest magnitude a "
                             "state's numbers may have", where, (*path, i))
        pose.append(number)
    return tuple(pose)
