"""Generated benchmark scenes: N rooms in the style of scenario A, and families of pushing problems.

`rooms_scene(n)`: rooms of 3.2 m x 3.2 m line both sides of a 3.6 m hall (scenario A's room size
and hall width). Every room has one 0.8 m door in its 0.2 m hall-side wall and a 0.6 m x 0.4 m
box sitting in the door with 0.1 m to spare on either side, as rooms 2 and 4 of scenario A: the
robot (0.4 m across) cannot pass, and the door jambs fill the box's x-side manipulation regions,
so it starts constraint-oriented and can only be pushed along y (into the room). Every room holds
one propositional region; the task visits them in order, bottom row left to right, then the top
row right to left: `F (p1 & F (p2 & ... F pN))`. The scene grows linearly with N while every room
costs the planner one push, which is what the scale campaign measures.

`family_scene(family, variant)`: one of the FAMILIES of pushing problems, its sizes, positions,
masses, frictions, angles and number of rooms drawn from `variant` (a seed): the same variant
gives the same scene. In every family some region of the task can only be reached after a push
(or, in `two-ways`, through the longer of two ways), and every region the task needs can be
reached once the movable bodies are out of the way:

- `flush`: doors in a long wall, each closed by a box wider than the door lying flush against
  the wall on the robot's side: it cannot go through, only sideways along the wall;
- `corridor`: a corridor, a little wider than the box that fills it, is the only way to the
  goal room: the box must be carried along the corridor until it can be pushed aside;
- `two-ways`: a room with two doors, the near one closed by a box too heavy to push, the far one
  open;
- `series`: two or three rooms in a row, each door closed by a box sitting in it;
- `turned`: a room whose walls are turned by 15-75 degrees, its door closed by a box turned
  with them (give or take a few degrees), the robot outside;
- `nonvalid`: three rooms, one closed off by fixed walls or by a door too narrow for the robot,
  the others closed by boxes; the task visits one of two rooms, the nonvalid one among them,
  then the third, so it simplifies and is still solvable.
"""

from __future__ import annotations

import math
import random
import re
from pathlib import Path

import yaml

from kb.errors import BadInput, LimitExceeded
from kb.limits import MAX_REGIONS
from planner_backend.bench.clutter_scenes import CLUTTER_FAMILIES, MAX_CLUTTER_SIZE, clutter_scene
from planner_backend.bench.scene_layout import ROBOT, WALL, Layout, mm, sequence_formula

ROOM = 3.2  # room width and depth, metres
HALL = 3.6  # width of the hall between the two rows of rooms
DOOR = 0.8  # door width
BOX_SIZE = (0.6, 0.4)  # along the wall, across it
REGION = 0.7  # side of the square propositional region in each room
REGION_MARGIN = 0.3  # from the room's back wall
BOX_PHYSICS = {"mass": 1.0, "friction": 0.5}  # about 4.9 N to slide, below the robot's 10 N

GENERATE_RE = re.compile(r"([a-z-]+)=(\d+(?:@\d+)?(?:,\d+(?:@\d+)?)*)")
#: A generated scene's name: its generator, number and, for a clutter scene of a size of its own,
#: `-n<size>`.
SCENE_NAME_RE = re.compile(r"([a-z-]+?)-(\d+)(?:-n(\d+))?")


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


def rooms_scene(n_rooms: int) -> dict:
    """The scene document (docs/CONTRACT.md, section 1) with `n_rooms` blocked rooms; valid
    under `kb.scene.scene_from_dict`."""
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


# --- families ------------------------------------------------------------------------------------


def _door_wall(layout: Layout, prefix: str, y: float, x0: float, x1: float, doors) -> None:
    """A horizontal wall of thickness WALL centred on y from x0 to x1, with doors given as
    (centre, width)."""
    edges = [x0] + [v for c, w in sorted(doors) for v in (c - w / 2, c + w / 2)] + [x1]
    for k in range(0, len(edges), 2):
        layout.wall(f"{prefix}-{k // 2 + 1}", edges[k], y - WALL / 2, edges[k + 1], y + WALL / 2)


def flush_scene(variant: int) -> dict:
    rng = random.Random(f"flush-{variant}")
    layout = Layout(rng)
    rooms = rng.choice((1, 2))
    room_width = mm(rng, 3.0, 4.0)
    width, hall = rooms * room_width + 2.0, mm(rng, 2.5, 3.5)
    wall_y = hall + WALL / 2
    height = wall_y + WALL / 2 + mm(rng, 2.5, 3.5)
    doors, propositions = [], []
    for k in range(rooms):
        left = 1.0 + k * room_width
        door = mm(rng, 0.6, 0.9)
        centre = left + room_width / 2 + mm(rng, -0.5, 0.5)
        doors.append((centre, door))
        length, depth = door + mm(rng, 0.3, 0.8), mm(rng, 0.3, 0.5)
        slack = (length - door) / 2 - 0.05
        layout.box(f"box-{k + 1}", (centre + mm(rng, -slack, slack), wall_y - WALL / 2 - depth / 2),
                   (length, depth))
        if k:  # the wall between two rooms
            layout.wall(f"side-{k}", left - WALL / 2, wall_y, left + WALL / 2, height)
        layout.region(f"p{k + 1}", left + room_width / 2 + mm(rng, -1.0, 1.0),
                      mm(rng, wall_y + 1.2, height - 0.6))
        propositions.append(f"p{k + 1}")
    _door_wall(layout, "wall", wall_y, 0.0, width, doors)
    start = (mm(rng, 0.8, width - 0.8), mm(rng, 0.6, hall - 1.2))
    return layout.scene(f"flush-{variant}", (0, 0, width, height), start, sequence_formula(propositions))


def corridor_scene(variant: int) -> dict:
    rng = random.Random(f"corridor-{variant}")
    layout = Layout(rng)
    box_across, box_along = mm(rng, 0.4, 0.7), mm(rng, 0.4, 0.8)
    corridor = box_across + mm(rng, 0.12, 0.3)  # the robot (0.4 m) fits, but not beside the box
    length = mm(rng, 2.0, 3.5)
    start_room, goal_room = mm(rng, 2.5, 3.5), mm(rng, 3.0, 4.0)
    width, height = start_room + length + goal_room, mm(rng, 5.0, 7.0)
    y = mm(rng, 2.0, height - 2.0)
    x0, x1 = start_room, start_room + length
    layout.wall("corridor-low", x0, y - corridor / 2 - WALL, x1, y - corridor / 2)
    layout.wall("corridor-high", x0, y + corridor / 2, x1, y + corridor / 2 + WALL)
    layout.wall("end-low", x0, 0.0, x0 + WALL, y - corridor / 2)
    layout.wall("end-high", x0, y + corridor / 2, x0 + WALL, height)
    layout.wall("exit-low", x1 - WALL, 0.0, x1, y - corridor / 2)
    layout.wall("exit-high", x1 - WALL, y + corridor / 2, x1, height)
    along = mm(rng, x0 + box_along / 2 + 0.3, x1 - box_along / 2 - 0.3)
    layout.box("box-1", (along, y), (box_along, box_across))
    side = rng.choice((-1, 1))
    gy = y + side * mm(rng, 1.0, 1.8)
    gy = min(max(gy, 0.6), height - 0.6)
    layout.region("p1", x1 + mm(rng, 1.0, goal_room - 0.8), gy)
    start = (mm(rng, 0.6, start_room - 0.8), mm(rng, 0.6, height - 0.6))
    return layout.scene(f"corridor-{variant}", (0, 0, width, height), start, "F p1")


def two_ways_scene(variant: int) -> dict:
    rng = random.Random(f"two-ways-{variant}")
    layout = Layout(rng)
    width, hall = mm(rng, 8.0, 10.0), mm(rng, 2.5, 3.5)
    wall_y = hall + WALL / 2
    height = wall_y + WALL / 2 + mm(rng, 2.5, 3.5)
    near_left = rng.choice((True, False))
    near = mm(rng, 1.2, 2.5) if near_left else width - mm(rng, 1.2, 2.5)
    far = width - mm(rng, 1.0, 1.8) if near_left else mm(rng, 1.0, 1.8)
    door_near, door_far = mm(rng, 0.7, 0.9), mm(rng, 0.7, 0.9)
    _door_wall(layout, "wall", wall_y, 0.0, width, [(near, door_near), (far, door_far)])
    layout.box("heavy-1", (near, wall_y), (door_near - 0.2, WALL + mm(rng, 0.1, 0.3)), weight="heavy")
    layout.region("p1", near + mm(rng, -0.8, 0.8), mm(rng, wall_y + 1.2, height - 0.6))
    start = (near + mm(rng, -0.8, 0.8), mm(rng, 0.6, hall - 1.0))
    return layout.scene(f"two-ways-{variant}", (0, 0, width, height), start, "F p1")


def series_scene(variant: int) -> dict:
    rng = random.Random(f"series-{variant}")
    layout = Layout(rng)
    boxes = rng.choice((2, 3))
    rooms = [mm(rng, 2.5, 3.5) for _ in range(boxes + 1)]
    height = mm(rng, 3.5, 5.0)
    x, propositions = 0.0, []
    for k, room in enumerate(rooms):
        if k:  # the wall in front of room k, its door closed by box-k sitting in it
            door = mm(rng, 0.7, 0.9)
            centre = mm(rng, door / 2 + 0.6, height - door / 2 - 0.6)
            layout.wall(f"wall-{k}-low", x - WALL / 2, 0.0, x + WALL / 2, centre - door / 2)
            layout.wall(f"wall-{k}-high", x - WALL / 2, centre + door / 2, x + WALL / 2, height)
            layout.box(f"box-{k}", (x, centre), (WALL + mm(rng, 0.1, 0.3), door - 0.2))
            layout.region(f"p{k}", x + room * mm(rng, 0.55, 0.8), mm(rng, 0.6, height - 0.6))
            propositions.append(f"p{k}")
        x += room
    start = (mm(rng, 0.6, rooms[0] - 0.8), mm(rng, 0.6, height - 0.6))
    return layout.scene(f"series-{variant}", (0, 0, x, height), start, sequence_formula(propositions))


def turned_scene(variant: int) -> dict:
    rng = random.Random(f"turned-{variant}")
    side = mm(rng, 2.6, 3.4)
    size = side + 2 * WALL + 4.0
    centre = (size / 2, size / 2)
    layout = Layout(rng, pivot=centre, yaw=math.radians(mm(rng, 15.0, 75.0)))
    x0, y0, x1, y1 = centre[0] - side / 2, centre[1] - side / 2, centre[0] + side / 2, centre[1] + side / 2
    door = mm(rng, 0.7, 0.9)
    door_x = mm(rng, x0 + door / 2 + 0.4, x1 - door / 2 - 0.4)
    _door_wall(layout, "front", y0 - WALL / 2, x0 - WALL, x1 + WALL, [(door_x, door)])
    layout.wall("back", x0 - WALL, y1, x1 + WALL, y1 + WALL)
    layout.wall("left", x0 - WALL, y0 - WALL, x0, y1 + WALL)  # overlapping the front and back
    layout.wall("right", x1, y0 - WALL, x1 + WALL, y1 + WALL)
    layout.box("box-1", (door_x, y0 - WALL / 2), (door - 0.2, WALL + mm(rng, 0.1, 0.3)),
               math.radians(mm(rng, -5.0, 5.0)))
    layout.region("p1", door_x + mm(rng, -0.6, 0.6), mm(rng, y0 + 1.4, y1 - 0.6))
    start = (centre[0] + mm(rng, -1.2, 1.2), y0 - WALL - mm(rng, 0.6, 1.2))
    return layout.scene(f"turned-{variant}", (0, 0, size, size), start, "F p1")


def nonvalid_scene(variant: int) -> dict:
    rng = random.Random(f"nonvalid-{variant}")
    layout = Layout(rng)
    room_width = mm(rng, 2.8, 3.4)
    width, hall = 3 * room_width, mm(rng, 2.5, 3.5)
    wall_y = hall + WALL / 2
    height = wall_y + WALL / 2 + mm(rng, 2.5, 3.5)
    closed = rng.randrange(3)  # the nonvalid room
    narrow = rng.choice((True, False))  # closed by a too narrow door, or enclosed
    doors = []
    for k in range(3):
        left = k * room_width
        centre = left + room_width / 2 + mm(rng, -0.5, 0.5)
        if k == closed:
            if narrow:
                doors.append((centre, mm(rng, 0.2, 0.35)))
        else:
            door = mm(rng, 0.7, 0.9)
            doors.append((centre, door))
            layout.box(f"box-{k + 1}", (centre, wall_y), (door - 0.2, WALL + mm(rng, 0.1, 0.3)))
        if k:
            layout.wall(f"side-{k}", left - WALL / 2, wall_y, left + WALL / 2, height)
        layout.region(f"p{k + 1}", left + room_width / 2 + mm(rng, -0.8, 0.8),
                      mm(rng, wall_y + 1.2, height - 0.6))
    _door_wall(layout, "wall", wall_y, 0.0, width, doors)
    others = [f"p{k + 1}" for k in range(3) if k != closed]
    either = sorted([f"p{closed + 1}", others[0]])
    formula = f"F (({either[0]} | {either[1]}) & F {others[1]})"
    start = (mm(rng, 0.8, width - 0.8), mm(rng, 0.6, hall - 1.0))
    return layout.scene(f"nonvalid-{variant}", (0, 0, width, height), start, formula)


#: The families of generated pushing problems (see the module docstring), by name.
FAMILIES = {"flush": flush_scene, "corridor": corridor_scene, "two-ways": two_ways_scene,
            "series": series_scene, "turned": turned_scene, "nonvalid": nonvalid_scene}
#: Every family of generated scenes: the pushing problems and clutter (clutter_scenes.py).
ALL_FAMILIES = {**FAMILIES, **CLUTTER_FAMILIES}


def family_scene(family: str, variant: int, size: int | None = None) -> dict:
    """Variant `variant` (a non-negative integer) of `family`, a scene document; for a clutter
    family, of about `size` bodies (by default a size the variant draws)."""
    if family not in ALL_FAMILIES:
        raise BadInput(f"unknown family {family!r} (known: {', '.join(ALL_FAMILIES)})", "family")
    if isinstance(variant, bool) or not isinstance(variant, int) or variant < 0:
        raise BadInput(f"expected a non-negative variant number, got {variant!r}", "variant")
    if family in CLUTTER_FAMILIES:
        return clutter_scene(family, variant, size)
    if size is not None:
        raise BadInput(f"a size is for the clutter families ({', '.join(CLUTTER_FAMILIES)}) only", "size")
    return FAMILIES[family](variant)


def parse_generate(spec: str) -> list[tuple[str, int, int | None]]:
    """The scenes of `--generate rooms=4,8,16` (room counts), `--generate FAMILY=1,2,3` (variants
    of a family) or, for a clutter family, `--generate clutter=1@400,2` (variant 1 with about 400
    bodies, variant 2 of the size it draws), as (generator, number, size) triples."""
    match = GENERATE_RE.fullmatch(spec.strip())
    known = ("rooms",) + tuple(ALL_FAMILIES)
    if not match or match.group(1) not in known:
        raise BadInput(f"expected GENERATOR=N[,N...] with GENERATOR one of {', '.join(known)}, "
                       f"got {spec!r}", "--generate")
    kind = match.group(1)
    items = [item.partition("@") for item in match.group(2).split(",")]
    numbers = [int(n) for n, _, _ in items]
    sizes = [int(size) if size else None for _, _, size in items]
    if kind not in CLUTTER_FAMILIES and any(size is not None for size in sizes):
        raise BadInput(f"N@SIZE is for the clutter families ({', '.join(CLUTTER_FAMILIES)}) only", "--generate")
    if any(size is not None and not 1 <= size <= MAX_CLUTTER_SIZE for size in sizes):
        raise LimitExceeded(f"a clutter scene of more than {MAX_CLUTTER_SIZE} bodies, or of none",
                            "--generate", limit=MAX_CLUTTER_SIZE)
    if kind == "rooms" and any(n < 1 for n in numbers):
        raise BadInput("a scene needs at least one room", "--generate")
    if kind == "rooms" and max(numbers) > MAX_REGIONS:  # a region for each room; refused before it is built
        raise LimitExceeded(f"{max(numbers)} rooms, each a region: more than the {MAX_REGIONS} regions "
                            "a scene may have", "--generate", limit=MAX_REGIONS)
    return [(kind, n, size) for n, size in zip(numbers, sizes)]


def generated_scene(kind: str, number: int, size: int | None = None) -> dict:
    """The scene of a `parse_generate` triple."""
    return rooms_scene(number) if kind == "rooms" else family_scene(kind, number, size)


def write_scene(doc: dict, path: str | Path) -> Path:
    """Write a generated scene as YAML with a comment saying where it came from."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    kind, number, size = SCENE_NAME_RE.fullmatch(doc["name"]).groups()
    call = (f"rooms_scene({number})" if kind == "rooms" else
            f"family_scene({kind!r}, {number}{'' if size is None else f', {size}'})")
    header = (f"# Generated by planner_backend.bench.scenegen.{call}.\n"
              f"# Task: {doc['formula']}\n")
    path.write_text(header + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None), encoding="utf-8")
    return path
