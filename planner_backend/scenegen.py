"""Generated benchmark scenes: N rooms whose doors are blocked by boxes, in the style of scenario A.

Rooms of 3.2 m x 3.2 m line both sides of a 3.6 m hall (scenario A's room size and hall width).
Every room has one 0.8 m door in its 0.2 m hall-side wall and a 0.6 m x 0.4 m box sitting in the
door with 0.1 m to spare on either side, as rooms 2 and 4 of scenario A: the robot (0.4 m across)
cannot pass, and the door jambs fill the box's x-side manipulation regions, so it starts
constraint-oriented and can only be pushed along y (into the room). Every room holds one
propositional region; the task visits them in order, bottom row left to right, then the top row
right to left: `F (p1 & F (p2 & ... F pN))`. The scene grows linearly with N while every room
costs the planner one push, which is what the scale campaign measures.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import yaml

from kb.errors import BadInput

ROOM = 3.2  # room width and depth, metres
HALL = 3.6  # width of the hall between the two rows of rooms
WALL = 0.2  # wall thickness
DOOR = 0.8  # door width
BOX_SIZE = (0.6, 0.4)  # along the wall, across it
REGION = 0.7  # side of the square propositional region in each room
REGION_MARGIN = 0.3  # from the room's back wall
ROBOT = {"model": "sphere", "radius": 0.2, "mass": 1.0, "max_force": 10.0, "max_speed": 1.0}
BOX_PHYSICS = {"mass": 1.0, "friction": 0.5}  # about 4.9 N to slide, below the robot's 10 N

GENERATE_RE = re.compile(r"^rooms=(\d+(?:,\d+)*)$")


def _fixed(name: str, x0: float, y0: float, x1: float, y1: float) -> dict:
    """A fixed wall covering the rectangle [x0, x1] x [y0, y1]."""
    return {"name": name, "movable": False,
            "box": {"center": [round((x0 + x1) / 2, 6), round((y0 + y1) / 2, 6)],
                    "size": [round(x1 - x0, 6), round(y1 - y0, 6)], "height": 0.5}}


def _square(cx: float, y0: float) -> list[list[float]]:
    """A REGION x REGION square, counter-clockwise, centred on x = cx, from y0 upwards."""
    h = REGION / 2
    return [[round(cx - h, 6), y0], [round(cx + h, 6), y0],
            [round(cx + h, 6), round(y0 + REGION, 6)], [round(cx - h, 6), round(y0 + REGION, 6)]]


def sequence_formula(propositions: list[str]) -> str:
    """`F (p1 & F (p2 & ... F pN))`: visit the regions in the given order."""
    formula = f"F {propositions[-1]}"
    for p in reversed(propositions[:-1]):
        formula = f"F ({p} & {formula})"
    return formula


def rooms_scene(n_rooms: int) -> dict:
    """The scene document (contract section 1) with `n_rooms` blocked rooms; valid under
    `kb.scene.scene_from_dict`."""
    if isinstance(n_rooms, bool) or not isinstance(n_rooms, int) or n_rooms < 1:
        raise BadInput(f"expected a positive number of rooms, got {n_rooms!r}", "rooms")
    columns = math.ceil(n_rooms / 2)
    width = ROOM * columns
    height = 2 * ROOM + HALL
    # (column, bottom row?) of room k = 1..n: bottom row left to right, then top row right to left
    top_count = n_rooms - columns
    places = [(c, True) for c in range(columns)] + [(c, False) for c in reversed(range(top_count))]
    bodies, regions = [], []
    for k, (column, bottom) in enumerate(places, start=1):
        x0, x1 = column * ROOM, (column + 1) * ROOM
        cx = (x0 + x1) / 2
        # the hall-side wall, between the room and the hall, with the door in its middle
        wy0 = ROOM - WALL if bottom else ROOM + HALL
        wy1 = wy0 + WALL
        bodies.append(_fixed(f"r{k}-door-left", x0, wy0, cx - DOOR / 2, wy1))
        bodies.append(_fixed(f"r{k}-door-right", cx + DOOR / 2, wy0, x1, wy1))
        if x1 < width:  # the side wall to the next room (the workspace boundary is a wall)
            sy0, sy1 = (0.0, ROOM - WALL) if bottom else (ROOM + HALL + WALL, height)
            bodies.append(_fixed(f"r{k}-side", x1 - WALL / 2, sy0, x1 + WALL / 2, sy1))
        bodies.append({"name": f"box-{k}", "movable": True,
                       "box": {"center": [round(cx, 6), round((wy0 + wy1) / 2, 6)],
                               "size": list(BOX_SIZE), "height": 0.3, "yaw": 0.0},
                       **BOX_PHYSICS})
        ry0 = REGION_MARGIN if bottom else round(height - REGION_MARGIN - REGION, 6)
        regions.append({"name": f"p{k}", "polygon": _square(cx, ry0)})
    propositions = [r["name"] for r in regions]
    return {
        "name": f"rooms-{n_rooms}",
        "workspace": [0.0, 0.0, round(width, 6), round(height, 6)],
        "robot": {**ROBOT, "start": [ROOM / 2, ROOM + HALL / 2, 0.0]},
        "bodies": bodies,
        "regions": regions,
        "formula": sequence_formula(propositions),
    }


def parse_generate(spec: str) -> list[int]:
    """The room counts of `--generate rooms=4,8,16`."""
    match = GENERATE_RE.match(spec.strip())
    if not match:
        raise BadInput(f"expected rooms=N[,N...], got {spec!r}", "--generate")
    counts = [int(n) for n in match.group(1).split(",")]
    if any(n < 1 for n in counts):
        raise BadInput("a scene needs at least one room", "--generate")
    return counts


def write_scene(doc: dict, path: str | Path) -> Path:
    """Write a generated scene as YAML with a comment saying where it came from."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    n = len(doc["regions"])
    header = (f"# Generated by planner_backend.scenegen.rooms_scene({n}): {n} rooms off a hall, each\n"
              f"# door blocked by a box that must be pushed into the room; task: visit p1..p{n} in order.\n")
    path.write_text(header + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None), encoding="utf-8")
    return path
