"""Generated N-room scenes: valid scenes whose rooms only a push can open."""

import pytest
from shapely.geometry import Point, box as shapely_box
from shapely.ops import unary_union

from kb.errors import BadInput
from kb.scene import parse_scene_text, scene_from_dict
from planner_backend.scenegen import parse_generate, rooms_scene, sequence_formula, write_scene


def reachable_free_space(scene, *, with_movable: bool):
    """The connected part of the robot centre's collision-free space that holds its start."""
    r = scene.robot.radius
    xmin, ymin, xmax, ymax = scene.workspace
    inside = shapely_box(xmin + r, ymin + r, xmax - r, ymax - r)
    obstacles = unary_union([b.box.footprint().buffer(r) for b in scene.bodies
                             if with_movable or not b.movable])
    free = inside.difference(obstacles)
    start = Point(scene.robot.start[:2])
    parts = getattr(free, "geoms", [free])
    [component] = [p for p in parts if p.buffer(1e-9).contains(start)]
    return component


@pytest.mark.parametrize("n", [4, 8, 16])
def test_every_room_is_blocked_by_its_box(n):
    scene = scene_from_dict(rooms_scene(n))
    assert len(scene.regions) == n
    assert len(scene.movable_bodies) == n
    closed = reachable_free_space(scene, with_movable=True)
    for region in scene.regions:
        assert not closed.intersects(region.shape), f"{region.name} is reachable without a push"
    opened = reachable_free_space(scene, with_movable=False)
    for region in scene.regions:  # the boxes, and nothing else, close the rooms
        assert opened.intersection(region.shape).area > 0.1, f"{region.name} is walled in"


def test_odd_room_counts_leave_the_rest_of_the_top_row_open():
    scene = scene_from_dict(rooms_scene(3))
    assert scene.workspace == (0.0, 0.0, 6.4, 10.0)
    opened = reachable_free_space(scene, with_movable=False)
    assert opened.contains(Point(4.8, 8.5))  # no room there: part of the hall
    assert all(opened.intersects(r.shape) for r in scene.regions)


def test_the_task_visits_the_rooms_in_order():
    doc = rooms_scene(4)
    assert doc["formula"] == "F (p1 & F (p2 & F (p3 & F p4)))"
    assert sequence_formula(["p1"]) == "F p1"
    # bottom row left to right, then the top row right to left
    xs = [scene_from_dict(doc).region(p).shape.centroid for p in ("p1", "p2", "p3", "p4")]
    assert xs[0].x < xs[1].x and xs[2].x > xs[3].x
    assert xs[0].y < 5 < xs[2].y


def test_written_scene_reads_back(tmp_path):
    doc = rooms_scene(8)
    path = write_scene(doc, tmp_path / "rooms-8.yaml")
    assert parse_scene_text(path.read_text()) == scene_from_dict(doc)


@pytest.mark.parametrize("spec, counts", [("rooms=8", [8]), ("rooms=4,8,16", [4, 8, 16])])
def test_generate_spec(spec, counts):
    assert parse_generate(spec) == counts


@pytest.mark.parametrize("spec", ["rooms=", "halls=4", "rooms=0", "rooms=4;8"])
def test_bad_generate_spec_names_the_option(spec):
    with pytest.raises(BadInput, match="--generate"):
        parse_generate(spec)


def test_bad_room_count():
    with pytest.raises(BadInput, match="rooms"):
        rooms_scene(0)
