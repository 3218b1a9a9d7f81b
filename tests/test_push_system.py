"""PushSystem: VALIDITYCHECKER and INFERENCE around the physics, with the real rule base.

`push_scene` is the small scene the physics and planning tests share: a 4 m x 3 m room, the
robot on the left, box-1 covering region p1 in the middle, region p2 on the right, and a small
fixed post that occupies the manipulation region beside box-1's +y face (so pushing box-1 along
-y is not allowed by knowledge, although the robot can reach that face).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from kb.local import LocalKnowledgeBase
from kb.scene import scene_from_dict
from planner_backend.robots.physics import ROBOT_FIELDS
from planner_backend.robots.push_system import PushSystem

BOX_CENTER = (2.0, 1.2)


def push_scene(**changes):
    """The shared small push scene; keyword arguments replace top-level fields."""
    doc = {
        "name": "push-test",
        "workspace": [0.0, 0.0, 4.0, 3.0],
        "robot": {"model": "sphere", "radius": 0.2, "mass": 1.0, "start": [0.6, 1.2, 0.0],
                  "max_force": 10.0, "max_speed": 1.0},
        "bodies": [
            {"name": "post", "movable": False,
             "box": {"center": [2.35, 1.65], "size": [0.2, 0.2], "height": 0.5}},
            {"name": "box-1", "movable": True,
             "box": {"center": list(BOX_CENTER), "size": [0.6, 0.6], "height": 0.3},
             "mass": 1.0, "friction": 0.5},
        ],
        "regions": [
            {"name": "p1", "polygon": [[1.9, 1.1], [2.1, 1.1], [2.1, 1.3], [1.9, 1.3]]},
            {"name": "p2", "polygon": [[3.3, 0.4], [3.8, 0.4], [3.8, 0.9], [3.3, 0.9]]},
        ],
        "formula": "F (p1 & F p2)",
    }
    doc.update(changes)
    return scene_from_dict(doc)


@pytest.fixture(scope="module")
def kb_and_scene():
    kb = LocalKnowledgeBase()
    scene = push_scene()
    return kb, kb.load(scene), scene


def system_at(kb_and_scene, robot_xy, knowledge=True) -> tuple[PushSystem, np.ndarray]:
    kb, scene_id, scene = kb_and_scene
    system = PushSystem(scene, kb, scene_id, knowledge=knowledge)
    state = system.start().copy()
    state[0:2] = robot_xy
    return system, state


def box_pose(state):
    return state[4:7]


def test_free_motion_is_valid_and_asks_nothing(kb_and_scene):
    system, state = system_at(kb_and_scene, (0.6, 2.5))
    result = system.propagate(state, (10.0, 0.0), 8)
    assert result.stopped is None and len(result.states) == 8
    assert result.states[-1][0] > 1.0  # it moved
    assert result.kb_queries == 0 and result.pushes == 0 and system.kb_queries == 0


def test_touching_a_fixed_body_is_invalid(kb_and_scene):
    system, state = system_at(kb_and_scene, (0.35, 1.2))  # 0.15 m from the workspace wall
    result = system.propagate(state, (-10.0, 0.0), 10)
    assert result.stopped == "fixed-body"
    assert len(result.states) < 10
    system, state = system_at(kb_and_scene, (2.35, 2.2))  # above the post
    assert system.propagate(state, (0.0, -10.0), 10).stopped == "fixed-body"


def test_push_from_an_active_mregion_is_valid_and_infers(kb_and_scene):
    system, state = system_at(kb_and_scene, (1.45, 1.2))  # in the +x mRegion, left of box-1
    result = system.propagate(state, (10.0, 0.0), 10)
    assert result.stopped is None and len(result.states) == 10
    assert box_pose(result.states[-1])[0] > BOX_CENTER[0] + 0.1  # box-1 was pushed along +x
    assert result.pushes > 0
    assert result.kb_queries > 0  # validity of the contacts
    again = system.propagate(state, (10.0, 0.0), 10)  # the same configurations: all cached
    assert again.kb_queries == 0
    assert [s.tolist() for s in again.states] == [s.tolist() for s in result.states]


def test_walled_in_side_is_invalid_with_knowledge_only(kb_and_scene):
    kb, scene_id, _ = kb_and_scene
    # box-1 moved up against the post: its top face has no room for the robot, and the box none
    # to give in that direction (the paper: an occupied mRegion)
    flush = {"box-1": [BOX_CENTER[0], 1.25, 0.0]}
    kappa = kb.inference(scene_id, {"robot": [1.9, 1.8, 0.0], "bodies": flush})
    beside_top = [m for m in kappa["bodies"]["box-1"]["mregions"] if m["direction"] == "-y"]
    assert beside_top and not beside_top[0]["active"] and beside_top[0]["reason"] == "occupied"
    assert not beside_top[0]["contact"]

    start = (1.9, 1.8)  # above box-1's +y face, clear of the post
    system, state = system_at(kb_and_scene, start)
    state[ROBOT_FIELDS + 1] = 1.25
    simple, state = system_at(kb_and_scene, start, knowledge=False)
    state[ROBOT_FIELDS + 1] = 1.25
    result = simple.propagate(state, (0.0, -10.0), 10)
    assert result.stopped is None
    assert box_pose(result.states[-1])[1] < BOX_CENTER[1] - 0.1  # pushed along -y
    assert result.kb_queries == 0 and simple.kb_queries == 0


def test_inference_only_for_moved_configurations(kb_and_scene):
    kb, scene_id, scene = kb_and_scene

    class CountingKB:
        """The real knowledge base, counting the INFERENCE calls that reach it."""

        def __init__(self):
            self.inferences = 0

        def inference(self, *args, **kwargs):
            self.inferences += 1
            return kb.inference(*args, **kwargs)

        def validity_batch(self, *args, **kwargs):
            return kb.validity_batch(*args, **kwargs)

        def constants(self):
            return kb.constants()

    counting = CountingKB()
    system = PushSystem(scene, counting, scene_id)
    rng = np.random.default_rng(1)
    state = system.start().copy()
    state[0:2] = (0.6, 2.5)
    free = system.propagate(state, (6.0, 0.0), 10)  # nothing moves but the robot, far from the box
    for s in free.states:
        system.sample_control(rng, s, toward=(3.0, 2.5))
    assert counting.inferences == 0  # no body near enough to push: κ is not asked at all
    state[0:2] = (1.45, 1.2)
    pushed = system.propagate(state, (10.0, 0.0), 6)
    assert pushed.pushes > 0
    for s in pushed.states:
        system.sample_control(rng, s, toward=(3.0, 1.2))
    asked = {(system.body_key(s), tuple(system.bodies_near(s, s[:2], 0.4))) for s in pushed.states}
    assert counting.inferences == len({a for a in asked if a[1]}) > 1  # once per configuration
    before = counting.inferences
    system.sample_control(rng, pushed.states[-1], toward=(3.0, 1.2))
    assert counting.inferences == before  # cached


def test_directed_push_follows_the_active_mregion(kb_and_scene):
    system, state = system_at(kb_and_scene, (1.45, 1.25))  # in box-1's +x mRegion, off its centre
    rng = np.random.default_rng(2)
    for _ in range(20):
        fx, fy = system.sample_control(rng, state, toward=(3.5, 2.5))
        assert abs(math.atan2(fy, fx)) < 0.25  # along +x through the box, not at the target
    simple, state = system_at(kb_and_scene, (1.45, 1.25), knowledge=False)
    angles = [math.atan2(fy, fx) for fx, fy in (simple.sample_control(rng, state, toward=(3.5, 2.5))
                                                for _ in range(50))]
    assert np.mean(angles) > 0.35  # without knowledge: aimed at the target (0.55 rad)


def test_sample_control_respects_the_force_bound(kb_and_scene):
    system, state = system_at(kb_and_scene, (1.0, 1.0))
    rng = np.random.default_rng(3)
    for _ in range(200):
        fx, fy = system.sample_control(rng, state)
        assert np.hypot(fx, fy) <= system.max_force + 1e-9
    fx, fy = system.sample_control(rng, state, toward=(3.0, 1.0))
    assert fx > 0  # aimed at the target (within ±0.35 rad, typically)
