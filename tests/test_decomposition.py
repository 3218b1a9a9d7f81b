"""The triangular decomposition: it covers exactly the free workspace, keeps every region whole,
and its point locator agrees with shapely."""

import json
import subprocess
import sys

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon, box

from kb.scene import scene_from_dict
from planner_backend.search.decomposition import TriangularDecomposition


def tricky_scene():
    """Fixed bodies that overlap each other, stick out of the workspace and are rotated; a
    region half under a fixed body; a movable box (ignored by the decomposition)."""
    return scene_from_dict({
        "name": "tricky",
        "workspace": [0, 0, 6, 4],
        "robot": {"model": "sphere", "radius": 0.2, "start": [0.5, 0.5, 0], "max_force": 10, "max_speed": 1},
        "bodies": [
            {"name": "wall-a", "movable": False, "box": {"center": [3, 1.5], "size": [0.2, 3]}},
            {"name": "wall-b", "movable": False, "box": {"center": [3.5, 2.9], "size": [1.2, 0.2]}},
            {"name": "outside", "movable": False, "box": {"center": [6, 2], "size": [1, 0.5]}},
            {"name": "tilted", "movable": False, "box": {"center": [1.5, 3], "size": [1, 0.3], "yaw": 0.7}},
            {"name": "box-1", "movable": True, "box": {"center": [4.5, 1], "size": [0.5, 0.5]},
             "mass": 1, "friction": 0.5},
        ],
        "regions": [
            {"name": "p1", "polygon": [[0.2, 0.2], [1.0, 0.2], [1.0, 1.0], [0.2, 1.0]]},
            {"name": "p2", "polygon": [[2.5, 3.2], [3.5, 3.2], [3.5, 3.9], [2.5, 3.9]]},
            {"name": "half", "polygon": [[2.5, 0.5], [3.5, 0.5], [3.5, 1.5], [2.5, 1.5]]},
            {"name": "tri", "polygon": [[4, 3.5], [5.5, 3.2], [5, 3.9]]},
        ],
    })


@pytest.fixture(scope="module")
def scene():
    return tricky_scene()


@pytest.fixture(scope="module")
def decomposition(scene):
    return TriangularDecomposition(scene, max_area=0.05)


def fixed_union(scene):
    return shapely.unary_union([b.box.footprint() for b in scene.bodies if not b.movable])


def free_space(scene):
    return box(*scene.workspace).difference(fixed_union(scene))


def test_areas_add_up_to_the_free_workspace(scene, decomposition):
    assert decomposition.areas.min() > 0
    assert decomposition.areas.max() <= 0.05 + 1e-12
    free = free_space(scene)
    # vertices are rounded to the decomposition's grid, 1e-6 m in a 6 m workspace
    assert decomposition.areas.sum() == pytest.approx(free.area, abs=free.boundary.length * 1e-6)


def test_every_region_is_kept_whole_by_its_triangles(scene, decomposition):
    free = free_space(scene)
    for region in scene.regions:
        labelled = [i for i, label in enumerate(decomposition.labels) if label == region.name]
        assert labelled, region.name
        expected = region.shape.intersection(free).area
        assert decomposition.areas[labelled].sum() == pytest.approx(expected, rel=1e-9)


def test_every_triangle_lies_in_one_region_or_none(scene, decomposition):
    for i, corners in enumerate(decomposition.vertices):
        tri = Polygon(corners)
        for region in scene.regions:
            overlap = tri.intersection(region.shape).area
            if decomposition.labels[i] == region.name:
                assert overlap == pytest.approx(tri.area, rel=1e-6)
            else:
                assert overlap < 1e-9 * tri.area + 1e-12


def test_no_triangle_is_inside_a_fixed_body_and_movable_bodies_are_ignored(scene, decomposition):
    fixed = fixed_union(scene)
    assert not shapely.contains_xy(fixed, decomposition.centroids[:, 0], decomposition.centroids[:, 1]).any()
    assert decomposition.locate(4.5, 1.0) >= 0  # under the movable box


def test_adjacency_is_symmetric_and_shares_an_edge(decomposition):
    for i, neighbours in enumerate(decomposition.neighbors):
        for j in neighbours:
            assert i in decomposition.neighbors[j]
            shared = {tuple(p) for p in decomposition.vertices[i]} & {tuple(p) for p in decomposition.vertices[j]}
            assert len(shared) == 2


def test_locate_agrees_with_shapely(scene, decomposition):
    rng = np.random.default_rng(7)
    points = rng.uniform([-0.5, -0.5], [6.5, 4.5], size=(3000, 2))
    free = free_space(scene)
    located = decomposition.locate_many(points)
    regions = {r.name: r.shape for r in scene.regions}
    for (x, y), t in zip(points, located):
        assert decomposition.locate(x, y) == t
        p = Point(x, y)
        if free.boundary.distance(p) < 1e-9:
            continue  # on an edge of the free space either answer is right
        if not free.contains(p):
            assert t == -1
            continue
        assert t >= 0
        assert Polygon(decomposition.vertices[t]).buffer(1e-9).contains(p)
        label = decomposition.labels[t]
        inside = [name for name, shape in regions.items() if shape.contains(p)]
        if not any(shape.boundary.distance(p) < 1e-9 for shape in regions.values()):
            assert [label] == inside if inside else label == ""


def test_a_hint_does_not_change_the_answer(decomposition):
    x, y = decomposition.centroids[3]
    other = (3 + 1) % len(decomposition)
    assert decomposition.locate(x, y, hint=other) == decomposition.locate(x, y) == 3


def test_bad_area_bound_is_refused(scene):
    with pytest.raises(ValueError, match="max_area"):
        TriangularDecomposition(scene, max_area=0)


#: Triangulates, for each clutter scene named on the command line, the free space with the
#: obstacles the knowledge adds (the too-heavy boxes, grown by the robot's radius), and prints
#: each decomposition's triangle count and how far its area is from the free space's.
TRIANGULATE_WITH_KNOWLEDGE = r"""
import json, sys
from kb.local import LocalKnowledgeBase
from kb.scene import scene_from_dict
from planner_backend.bench.scenegen import family_scene
from planner_backend.guidance.knowledge import knowledge_guidance
from planner_backend.search.decomposition import TriangularDecomposition
kb = LocalKnowledgeBase()
for family, variant, size in json.loads(sys.argv[1]):
    scene = scene_from_dict(family_scene(family, variant, size))
    evaluation = kb.evaluate(kb.load(scene), None)
    guidance = knowledge_guidance(scene, evaluation["bodies"], kb.constants())
    decomposition = TriangularDecomposition(scene, obstacles=guidance.obstacles)
    gap = abs(decomposition.areas.sum() - decomposition.free_space.area)
    print(json.dumps([len(guidance.obstacles), len(decomposition), gap]), flush=True)
"""


def test_knowledge_obstacles_in_clutter_are_triangulated_quickly():
    """Heavy boxes grown by the robot's radius overlap in clutter; clipping the regions to that
    free space computed crossings a second time, a nanometre from the first, and Triangle's
    quality refinement never ended around them (these variants hung before the geometry was
    rounded to one grid). A child process, so that a regression fails instead of hanging."""
    cases = [("clutter", 22, 100), ("clutter", 26, 100), ("clutter", 102, 100), ("clutter", 104, 100)]
    done = subprocess.run([sys.executable, "-c", TRIANGULATE_WITH_KNOWLEDGE, json.dumps(cases)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    rows = [json.loads(line) for line in done.stdout.splitlines()]
    assert len(rows) == len(cases)
    for (obstacles, triangles, gap), case in zip(rows, cases):
        assert obstacles >= 10, case  # the knowledge did add the heavy boxes
        assert 200 <= triangles <= 2000, case  # the area bound alone asks for 200
        assert gap < 1e-4, case
