"""Drives through clutter: soft paths that cross movable bodies at the price of moving them and
close where the knowledge says they cannot move or may not be touched, and a drive run through
the real physics and rule base that wedges between two boxes whose gap is narrower than the robot,
every step checked as the planner checks it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kb.local import LocalKnowledgeBase
from kb.scene import scene_from_dict
from planner_backend.search.decomposition import TriangularDecomposition
from planner_backend.guidance.drive import Drive, movables_near
from planner_backend.guidance.knowledge import knowledge_guidance
from planner_backend.guidance.navigation import MARGINS, RESOLUTION, GridNavigator, Movable
from kb.planar import distance_to, rectangle
from planner_backend.robots.push_system import PushSystem

ROBOT = {"model": "sphere", "radius": 0.2, "mass": 1.0, "max_force": 10.0, "max_speed": 1.0}
DIRECTIONS = ("+x", "-x", "+y", "-y")


def movable(centre, half, *, contact=True, travel=1.0, effort=0.3) -> Movable:
    return Movable(rectangle((*centre, 0.0), half), dict.fromkeys(DIRECTIONS, contact),
                   dict.fromkeys(DIRECTIONS, travel), dict.fromkeys(DIRECTIONS, effort))


def pair(gap: float, **kw) -> list[Movable]:
    """Two 0.8 m boxes side by side around x = 2, `gap` apart, from y = 0.6 to 1.4."""
    half = (0.4, 0.4)
    return [movable((2 - gap / 2 - 0.4, 1.0), half, **kw), movable((2 + gap / 2 + 0.4, 1.0), half, **kw)]


def walls_beside(gap: float) -> list[np.ndarray]:
    """Walls from the boxes to the workspace's sides, so that the only way up is between them."""
    inner = 2 - gap / 2 - 0.8  # the left box's left side; the right box's right side mirrors it
    return [rectangle((inner / 2, 1.0, 0.0), (inner / 2 + 1e-3, 0.4)),
            rectangle((4 - inner / 2, 1.0, 0.0), (inner / 2 + 1e-3, 0.4))]


def test_a_soft_path_wedges_between_light_boxes_where_no_free_path_goes():
    gap = 0.3  # narrower than the robot (0.4 m)
    navigator = GridNavigator((0, 0, 4, 2), walls_beside(gap), 0.2)
    start, goal = (2.0, 0.2), (2.0, 1.8)
    boxes = pair(gap)
    assert navigator.path(start, goal, [m.rect for m in boxes]) is None
    path, price = navigator.soft_path(start, goal, boxes)
    assert price > 0
    assert all(abs(x - 2.0) < 0.1 for x, y in path if 0.6 < y < 1.4)  # through the gap


def test_a_soft_path_does_not_push_what_cannot_go_or_may_not_be_touched():
    gap = 0.3
    navigator = GridNavigator((0, 0, 4, 2), walls_beside(gap), 0.2)
    start, goal = (2.0, 0.2), (2.0, 1.8)
    assert navigator.soft_path(start, goal, pair(gap, travel=0.0)) is None  # a chain too heavy
    assert navigator.soft_path(start, goal, pair(gap, contact=False)) is None  # faces it may not touch
    assert navigator.soft_path(start, goal, pair(gap, travel=0.03)) is None  # not far enough to let it by


def test_a_soft_path_goes_round_when_that_costs_less():
    navigator = GridNavigator((0, 0, 4, 3), [], 0.2)
    start, goal = (2.0, 0.2), (2.0, 2.6)
    box = [movable((2.0, 1.4), (0.3, 0.3), effort=0.5)]
    path, price = navigator.soft_path(start, goal, box)
    assert price < 0.01  # round the box, not through it (at most grazing its margin)
    assert min(abs(x - 2.0) for x, y in path if 1.1 < y < 1.7) > 0.3 + 0.2 - 0.03



def clearance_along(path, rect) -> float:
    """The least distance from the polyline `path` to the rectangle `rect`, sampled every cm."""
    points = [np.asarray(a) + t * (np.asarray(b) - np.asarray(a))
              for a, b in zip(path, path[1:]) for t in np.linspace(0, 1, 1 + int(100 * math.dist(a, b)))]
    return min(distance_to(rect, p) for p in points)


def test_a_soft_path_keeps_the_wider_margin_round_a_corner_and_the_narrow_one_where_only_it_fits():
    radius = 0.2
    block = rectangle((2.0, 0.75, 0.0), (0.5, 0.75))  # from the bottom edge up to y = 1.5
    navigator = GridNavigator((0, 0, 4, 4), [block], radius)
    path, price = navigator.soft_path((1.0, 1.0), (3.0, 1.0))  # over the block's top, round its corners
    assert price == 0 and clearance_along(path, block) >= radius + MARGINS[0] - RESOLUTION
    gap = 2 * (radius + 0.025)  # room for the second margin, not the first
    walls = [rectangle((1.0 - gap / 4, 2.0, 0.0), (1.0 - gap / 4, 0.2)),
             rectangle((3.0 + gap / 4, 2.0, 0.0), (1.0 - gap / 4, 0.2))]
    narrow = GridNavigator((0, 0, 4, 4), walls, radius)
    path, price = narrow.soft_path((2.0, 1.0), (2.0, 3.0))
    assert price == 0 and min(clearance_along(path, w) for w in walls) >= radius + MARGINS[-1] - RESOLUTION


def tight_pair_scene():
    """Two light boxes 0.3 m apart, walls from the sides to 0.25 m from them (too little for the
    robot, room for the boxes to give): the way to p1 is between them."""
    gap, half, room = 0.3, 0.4, 0.25
    left, right = 2 - gap / 2 - half, 2 + gap / 2 + half
    return scene_from_dict({
        "name": "tight-pair", "workspace": [0, 0, 4, 3],
        "robot": {**ROBOT, "start": [2.0, 0.4, 0.0]},
        "bodies": [
            {"name": "wall-left", "movable": False, "box": {"center": [(left - half - room) / 2, 1.2],
                                                          "size": [left - half - room, 0.8]}},
            {"name": "wall-right", "movable": False, "box": {"center": [(right + half + room + 4) / 2, 1.2],
                                                           "size": [4 - right - half - room, 0.8]}},
            {"name": "a", "movable": True, "mass": 0.5, "friction": 0.4,
             "box": {"center": [left, 1.2], "size": [2 * half, 2 * half]}},
            {"name": "b", "movable": True, "mass": 0.5, "friction": 0.4,
             "box": {"center": [right, 1.2], "size": [2 * half, 2 * half]}},
        ],
        "regions": [{"name": "p1", "polygon": [[1.8, 2.3], [2.2, 2.3], [2.2, 2.7], [1.8, 2.7]]}],
        "formula": "F p1",
    })


@pytest.fixture(scope="module")
def guide_of_pair():
    scene = tight_pair_scene()
    kb = LocalKnowledgeBase()
    scene_id = kb.load(scene)
    evaluation = kb.evaluate(scene_id)
    guidance = knowledge_guidance(scene, evaluation["bodies"], kb.constants())
    decomposition = TriangularDecomposition(scene, obstacles=guidance.obstacles)
    system = PushSystem(scene, kb, scene_id)
    yield scene, system, guidance.manoeuvres(system, decomposition)
    system.close()


def test_the_knowledge_of_the_pair_opens_the_gap(guide_of_pair):
    _, system, guide = guide_of_pair
    state = system.start()
    found = movables_near(guide, state, [state[:2], np.array([2.0, 2.5])])
    a, b = found
    # every face may be touched: those beside the walls too, 0.25 m off them, since each box can
    # give the rest of the robot's width toward the other
    assert all(a.contact.values()) and all(b.contact.values())
    # pushed from the gap, each gives 0.25 m toward its wall
    assert round(a.travel["-x"], 6) == round(b.travel["+x"], 6) == 0.25


def test_a_drive_wedges_through_and_every_step_is_valid(guide_of_pair):
    scene, system, guide = guide_of_pair
    state = system.start()
    goal = np.array([2.0, 2.5])
    found = guide.soft_route(state, goal)
    assert found is not None and found[1] > 0  # through the boxes, at a price
    drive = Drive(guide, state, goal, found[0])
    steps = 0
    while (control := drive.next_control(state)) is not None:
        result = system.propagate(state, control, 1)
        assert result.stopped is None, result.stopped  # no step refused: every contact allowed
        state = result.states[-1]
        steps += 1
        assert steps < 400
    assert drive.done_what_meant
    assert math.dist(state[:2], goal) < 0.15
    poses = system.poses(state)
    assert poses[1, 0] - poses[0, 0] > 0.8 + 0.4  # the boxes were pushed apart, to let the robot by
