"""Generated scenes: the N-room scenes and the families of pushing problems are valid scenes,
reproducible from their variant, and have what their family promises: a region only a push (or
the longer way) opens, the knowledge the rule base gives their bodies, a nonvalid room where there
should be one, and a decomposition of a sane size."""

import pytest
from shapely.geometry import Point, box as shapely_box
from shapely.ops import unary_union

from kb.errors import BadInput
from kb.local import LocalKnowledgeBase
from kb.scene import scene_from_dict
from kb.scene_files import parse_scene_text
from planner_backend.search.decomposition import TriangularDecomposition
from planner_backend.bench.scenegen import (FAMILIES, family_scene, generated_scene, parse_generate,
                                      rooms_scene, sequence_formula, write_scene)

VARIANTS = range(12)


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


@pytest.mark.parametrize("doc", [rooms_scene(8), family_scene("turned", 2)], ids=["rooms", "turned"])
def test_written_scene_reads_back(tmp_path, doc):
    path = write_scene(doc, tmp_path / f"{doc['name']}.yaml")
    assert parse_scene_text(path.read_text()) == scene_from_dict(doc)


@pytest.mark.parametrize("spec, triples, names", [
    ("rooms=8", [("rooms", 8, None)], ["rooms-8"]),
    ("rooms=4,8,16", [("rooms", 4, None), ("rooms", 8, None), ("rooms", 16, None)], ["rooms-4", "rooms-8", "rooms-16"]),
    ("two-ways=0,3", [("two-ways", 0, None), ("two-ways", 3, None)], ["two-ways-0", "two-ways-3"]),
    ("aisle=2@50,1", [("aisle", 2, 50), ("aisle", 1, None)], ["aisle-2-n50", "aisle-1"])])
def test_generate_spec(spec, triples, names):
    assert parse_generate(spec) == triples
    assert [generated_scene(*t)["name"] for t in triples] == names


@pytest.mark.parametrize("spec", ["rooms=", "halls=4", "rooms=0", "rooms=4;8", "corridor=-1", "rooms=4@10",
                                  "flush=1@30", "clutter=1@", "clutter=1@0", "clutter=1@100000"])
def test_bad_generate_spec_names_the_option(spec):
    with pytest.raises(BadInput, match="--generate"):
        parse_generate(spec)


@pytest.fixture(scope="module")
def kb():
    return LocalKnowledgeBase()


def knowledge(kb, doc):
    scene = scene_from_dict(doc)
    return scene, kb.evaluate(kb.load(scene))


def unpushable(evaluation) -> set[str]:
    return {name for name, b in evaluation["bodies"].items() if b.get("immovable") or b.get("jammed")}


@pytest.mark.parametrize("family", FAMILIES)
def test_a_variant_is_the_same_scene_every_time(family):
    assert family_scene(family, 5) == family_scene(family, 5)
    assert family_scene(family, 5) != family_scene(family, 6)


@pytest.mark.parametrize("family", FAMILIES)
def test_families_need_a_push_or_the_long_way(kb, family):
    """In every variant, with the movable bodies where they are, the task's last region cannot be
    reached; without the bodies the robot can move, every valid region can."""
    for variant in VARIANTS:
        scene, evaluation = knowledge(kb, family_scene(family, variant))
        assert evaluation["feasible"], (family, variant)
        nonvalid = {n["proposition"] for n in evaluation["nonvalid"]}
        heavy = unpushable(evaluation)
        closed = reachable_free_space(scene, with_movable=True)
        last = scene.region(scene.proposition_names[-1])
        if family != "two-ways":  # there the far door is open: the way round is what is tested
            assert not closed.intersects(last.shape), (family, variant)
        moved = scene_from_dict({**scene.to_dict(), "bodies": [
            b for b in scene.to_dict()["bodies"] if not b["movable"] or b["name"] in heavy]})
        opened = reachable_free_space(moved, with_movable=True)
        for region in scene.regions:
            if region.name not in nonvalid:
                assert opened.intersection(region.shape).area > 0.05, (family, variant, region.name)


def test_flush_boxes_go_sideways_along_the_wall(kb):
    for variant in VARIANTS:
        _, evaluation = knowledge(kb, family_scene("flush", variant))
        for name, body in evaluation["bodies"].items():
            if name.startswith("box-"):  # lying on the wall's robot side: no push through it
                useful = {m["direction"] for m in body["mregions"] if m["useful"]}
                assert useful == {"+x", "-x"}, (variant, name, useful)


def test_corridor_boxes_go_along_the_corridor_only(kb):
    for variant in VARIANTS:
        _, evaluation = knowledge(kb, family_scene("corridor", variant))
        box = evaluation["bodies"]["box-1"]
        assert box["push_directions"] == ["+x", "-x"], variant  # the corridor walls beside it


def test_two_ways_has_one_door_too_heavy_to_open(kb):
    for variant in VARIANTS:
        _, evaluation = knowledge(kb, family_scene("two-ways", variant))
        assert unpushable(evaluation) == {"heavy-1"} and evaluation["nonvalid"] == []


def test_turned_rooms_are_turned(kb):
    import math

    for variant in VARIANTS:
        doc = family_scene("turned", variant)
        yaws = {round(math.degrees(b["box"]["yaw"])) for b in doc["bodies"] if not b["movable"]}
        assert len(yaws) == 1 and 15 <= yaws.pop() <= 75, variant


def test_nonvalid_rooms_simplify_away(kb):
    reasons = set()
    for variant in VARIANTS:
        _, evaluation = knowledge(kb, family_scene("nonvalid", variant))
        [nonvalid] = evaluation["nonvalid"]
        reasons.add(nonvalid["reason"])
        assert nonvalid["proposition"] not in evaluation["simplified"], variant
        assert evaluation["simplified"] != evaluation["formula"]
    assert reasons == {"enclosed", "too-narrow"}


@pytest.mark.parametrize("family", FAMILIES)
def test_decompositions_have_no_slivers(family):
    """Walls meant to meet do to the last digit: a crack of a micrometre would make Triangle fill
    it with millions of triangles."""
    for variant in VARIANTS:
        assert len(TriangularDecomposition(scene_from_dict(family_scene(family, variant)))) < 2500


def test_bad_room_count():
    with pytest.raises(BadInput, match="rooms"):
        rooms_scene(0)
