"""The clutter families: valid scenes of about the size asked for, the same for the same variant,
with what each family promises (gaps narrower than the robot, a region under a box, heavy boxes
that leave every region reachable, boxes in series whose chain the robot cannot push whole), and
the knowledge the rule base gives them."""

from __future__ import annotations

import pytest
import shapely
from shapely.geometry import box as shapely_box

from kb.errors import BadInput
from kb.local import LocalKnowledgeBase
from kb.scene import scene_from_dict
from planner_backend.bench.clutter_scenes import CLUTTER_FAMILIES, CLUTTER_SIZES, clutter_scene
from planner_backend.bench.scenegen import family_scene, parse_generate, write_scene
from kb.scene_files import parse_scene_text
from test_scenegen import reachable_free_space as reachable_around

VARIANTS = range(6)


@pytest.fixture(scope="module")
def kb():
    return LocalKnowledgeBase()


def reachable_free_space(scene):
    return reachable_around(scene, with_movable=True)


def footprints(scene, movable=True):
    return [b.box.footprint() for b in scene.bodies if b.movable == movable]


@pytest.mark.parametrize("family", CLUTTER_FAMILIES)
def test_a_variant_is_the_same_scene_every_time_and_its_size_is_its_own(family):
    assert clutter_scene(family, 4) == clutter_scene(family, 4)
    assert clutter_scene(family, 4) != clutter_scene(family, 5)
    sizes = {len(scene_from_dict(clutter_scene(family, v)).bodies) for v in range(12)}
    assert min(sizes) >= 0.8 * min(CLUTTER_SIZES) and max(sizes) <= 1.2 * max(CLUTTER_SIZES)
    for size in (36, 100, 400):
        scene = scene_from_dict(clutter_scene(family, 2, size))
        assert 0.85 * size <= len(scene.bodies) <= 1.15 * size, (family, size, len(scene.bodies))
        default = scene_from_dict(clutter_scene(family, 2))
        assert scene.name == (f"{family}-2" if scene == default else f"{family}-2-n{size}")


@pytest.mark.parametrize("family", CLUTTER_FAMILIES)
def test_scenes_are_valid_with_one_to_three_regions_and_the_robot_free(family):
    for variant in VARIANTS:
        scene = scene_from_dict(clutter_scene(family, variant))  # refuses overlaps, a robot in a body
        assert 1 <= len(scene.regions) <= 3
        bodies = shapely.unary_union([b.box.footprint() for b in scene.bodies])
        assert not bodies.intersects(shapely.Point(scene.robot.start[:2]).buffer(scene.robot.radius))
        movable = [b.box.footprint() for b in scene.movable_bodies]
        assert all(not a.intersects(b) or a.intersection(b).area < 1e-9
                   for i, a in enumerate(movable) for b in movable[i + 1:i + 30])


def test_tight_grids_have_gaps_narrower_than_the_robot_and_regions_in_them():
    for variant in VARIANTS:
        scene = scene_from_dict(clutter_scene("grid-tight", variant))
        boxes = footprints(scene)
        grid = shapely.unary_union(boxes)
        diameter = 2 * scene.robot.radius
        hull = shapely_box(*grid.bounds)
        # no region can be reached without pushing boxes apart
        assert not any(reachable_free_space(scene).intersects(r.shape) for r in scene.regions), variant
        gaps = {round(b.bounds[0] - a.bounds[2], 6) for a, b in zip(boxes, boxes[1:]) if b.bounds[0] > a.bounds[2]}
        assert gaps and max(gaps) < diameter
        for region in scene.regions:  # in a gap, touching no box, inside the grid
            assert not grid.intersects(region.shape.buffer(-1e-6)) and hull.contains(region.shape)


@pytest.mark.parametrize("family", ["grid-open", "clutter"])
def test_a_region_lies_under_a_box_the_robot_can_push(family, kb):
    for variant in VARIANTS:
        scene = scene_from_dict(clutter_scene(family, variant))
        evaluation = kb.evaluate(kb.load(scene))
        assert evaluation["feasible"] and not evaluation["nonvalid"], (family, variant)
        under = [b for b in scene.movable_bodies if any(b.box.footprint().contains(r.shape) for r in scene.regions)]
        assert under, (family, variant)
        assert all(evaluation["bodies"][b.name]["class"] != "FixedBody" for b in under)


def test_clutter_holds_heavy_boxes_and_every_region_is_reachable_around_them(kb):
    heavy_seen = 0
    for variant in VARIANTS:
        scene = scene_from_dict(clutter_scene("clutter", variant))
        evaluation = kb.evaluate(kb.load(scene))
        heavy = [n for n, b in evaluation["bodies"].items() if b.get("immovable")]
        heavy_seen += len(heavy)
        assert not evaluation["nonvalid"], variant  # the rule base finds every region accessible
    assert heavy_seen >= 5  # about one box in seven


def test_aisle_boxes_stand_in_series_whose_chain_is_more_than_the_robot_pushes(kb):
    chained = stopped = 0
    for variant in VARIANTS:
        scene = scene_from_dict(clutter_scene("aisle", variant))
        assert any(not b.movable for b in scene.bodies)  # the shelves
        bodies = kb.evaluate(kb.load(scene))["bodies"]
        for b in scene.movable_bodies:
            for m in bodies[b.name]["mregions"]:
                chained += bool(m["chain"])
                # a chain stopped where one more box would be too much for the robot
                stopped += m["stopped_by"] in bodies and bodies[m["stopped_by"]]["class"] != "FixedBody"
                assert m["force"] <= scene.robot.max_force + 1e-9
    assert chained > 0 and stopped > 0


def test_knowledge_of_a_tight_grid_allows_contact_where_neighbours_are_movable(kb):
    scene = scene_from_dict(clutter_scene("grid-tight", 2))
    bodies = kb.evaluate(kb.load(scene))["bodies"]
    interior = [b for b in bodies.values() if b["push_directions"] == []]
    assert interior  # the paper's rule: every mRegion occupied by a neighbour
    for body in interior:
        assert all(m["contact"] for m in body["mregions"])  # yet the robot may push them


def test_generated_clutter_through_the_cli_spec_and_written_back(tmp_path):
    [(kind, variant, size)] = parse_generate("aisle=3@80")
    doc = family_scene(kind, variant, size)
    path = write_scene(doc, tmp_path / f"{doc['name']}.yaml")
    assert "family_scene('aisle', 3, 80)" in path.read_text().splitlines()[0]
    assert parse_scene_text(path.read_text()) == scene_from_dict(doc)


@pytest.mark.parametrize("call, field", [(lambda: clutter_scene("heap", 1), "family"),
                                         (lambda: clutter_scene("aisle", 1, 0), "size"),
                                         (lambda: family_scene("flush", 1, 50), "size")])
def test_bad_family_or_size_names_it(call, field):
    with pytest.raises(BadInput, match=f"^{field}: "):
        call()
