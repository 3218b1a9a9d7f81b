"""What every generator of scenes shares: the robot and wall of generated scenes, millimetre draws,
the task formulas, and `Layout`, the bodies and regions of a scene placed in a frame that may be
turned.
"""

from __future__ import annotations

import math
import random

WALL = 0.2  # wall thickness
ROBOT = {"model": "sphere", "radius": 0.2, "mass": 1.0, "max_force": 10.0, "max_speed": 1.0}


def mm(rng: random.Random, low: float, high: float) -> float:
    """A uniform draw rounded to the millimetre: sums and halves of such numbers are exact at the
    six decimals scene files keep, so walls meant to meet do, to the last digit (a gap of a
    micrometre between a wall and the workspace's edge makes a sliver of the triangulation)."""
    return round(rng.uniform(low, high), 3)


def sequence_formula(propositions: list[str]) -> str:
    """`F (p1 & F (p2 & ... F pN))`: visit the regions in the given order."""
    formula = f"F {propositions[-1]}"
    for p in reversed(propositions[:-1]):
        formula = f"F ({p} & {formula})"
    return formula


def drawn_task(rng: random.Random, propositions: list[str]) -> str:
    """A task over `propositions` of a shape drawn by `rng`: visit them in order, visit all of
    them in any order, or (two or more) visit any one of them."""
    shape = rng.choice(("sequence", "all", "any")) if len(propositions) > 1 else "sequence"
    if shape == "sequence":
        return sequence_formula(propositions)
    joiner = " & " if shape == "all" else " | "
    return joiner.join(f"F {p}" for p in propositions)


#: Floor physics of the movable boxes generated scenes hold, as (mass, friction) ranges:
#: μ·m·g at most 8.8 N against the robot's 10 N; light ones, of which a few in a row are more
#: than the robot can push together; heavy ones, at least 15 N: too heavy to push at all.
PHYSICS = {"standard": ((0.5, 1.5), (0.3, 0.6)), "light": ((0.3, 1.0), (0.3, 0.5)),
           "heavy": ((3.0, 6.0), (0.5, 0.8))}


class Layout:
    """Bodies and regions of a generated scene, placed in a frame that may be turned by `yaw`
    about `pivot` (the `turned` family): walls are rectangles given by their corners in the
    frame, boxes by centre, size and yaw in the frame."""

    def __init__(self, rng: random.Random, pivot=(0.0, 0.0), yaw: float = 0.0):
        self.rng = rng
        self.pivot, self.yaw = pivot, yaw
        self.bodies: list[dict] = []
        self.regions: list[dict] = []

    def point(self, x: float, y: float) -> list[float]:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        px, py = self.pivot
        return [round(px + c * (x - px) - s * (y - py), 6), round(py + s * (x - px) + c * (y - py), 6)]

    def wall(self, name: str, x0: float, y0: float, x1: float, y1: float) -> None:
        if x1 - x0 > 1e-9 and y1 - y0 > 1e-9:
            self._body(name, ((x0 + x1) / 2, (y0 + y1) / 2), (x1 - x0, y1 - y0), 0.0, None)

    def box(self, name: str, centre, size, yaw: float = 0.0, *, weight: str = "standard") -> None:
        """A movable box whose mass and friction are drawn from the `weight` tier of PHYSICS."""
        (m0, m1), (f0, f1) = PHYSICS[weight]
        self._body(name, centre, size, yaw, {"mass": mm(self.rng, m0, m1), "friction": mm(self.rng, f0, f1)})

    def _body(self, name, centre, size, yaw, physics) -> None:
        body = {"name": name, "movable": physics is not None,
                "box": {"center": self.point(*centre), "size": [round(v, 6) for v in size],
                        "height": 0.3 if physics else 0.5, "yaw": round(self.yaw + yaw, 6)}}
        if physics:
            body.update(physics)
        self.bodies.append(body)

    def region(self, name: str, cx: float, cy: float, side: float = 0.6) -> None:
        h = side / 2
        corners = [(cx - h, cy - h), (cx + h, cy - h), (cx + h, cy + h), (cx - h, cy + h)]
        self.regions.append({"name": name, "polygon": [self.point(x, y) for x, y in corners]})

    def scene(self, name: str, workspace, start, formula: str) -> dict:
        return {"name": name, "workspace": [round(v, 6) for v in workspace],
                "robot": {**ROBOT, "start": [*self.point(*start), 0.0]},
                "bodies": self.bodies, "regions": self.regions, "formula": formula}
