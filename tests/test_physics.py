"""PhysicsWorld: the propagator is a pure function of (snapshot, control, steps), motion stays
planar and bounded, and the scene's friction decides what the robot can push."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner_backend.robots.physics import BODY_FIELDS, ROBOT_FIELDS, PhysicsWorld
from test_push_system import BOX_CENTER, push_scene


@pytest.fixture
def world():
    w = PhysicsWorld(push_scene())
    yield w
    w.close()


def at(world, robot_xy, velocity=(0.0, 0.0)) -> np.ndarray:
    state = world.initial.copy()
    state[0:4] = (*robot_xy, *velocity)
    return state


def box(state) -> np.ndarray:
    return state[ROBOT_FIELDS:ROBOT_FIELDS + BODY_FIELDS]


def test_snapshot_layout_and_restore_round_trip(world):
    state = at(world, (1.0, 2.0), (0.3, -0.2))
    world.restore(state)
    assert world.snapshot().tolist() == state.tolist()
    assert len(state) == ROBOT_FIELDS + BODY_FIELDS * len(world.movable_names)


def test_propagation_is_pure_in_long_lived_and_fresh_worlds(world):
    start = at(world, (1.45, 1.15), (0.5, 0.0))  # a push slightly off the box's centre line
    first = world.propagate(start, (10.0, 1.0), 25)
    assert len(first) == 25
    rng = np.random.default_rng(0)
    for _ in range(20):  # unrelated history, with contacts, in the same world
        world.propagate(first[int(rng.integers(25))], tuple(rng.uniform(-10, 10, 2)), 15)
    again = world.propagate(start, (10.0, 1.0), 25)
    fresh = PhysicsWorld(push_scene())
    try:
        in_fresh = fresh.propagate(start, (10.0, 1.0), 25)
        # and from a mid-push snapshot, where contacts are active
        assert [s.tolist() for s in fresh.propagate(first[12], (0.0, 10.0), 20, substeps=3)] == \
            [s.tolist() for s in world.propagate(first[12], (0.0, 10.0), 20, substeps=3)]
    finally:
        fresh.close()
    assert [s.tolist() for s in again] == [s.tolist() for s in first]
    assert [s.tolist() for s in in_fresh] == [s.tolist() for s in first]
    assert box(first[-1])[0] > BOX_CENTER[0] + 0.3  # the box really was pushed


def test_steps_chain_like_single_steps(world):
    """n steps in one call are n calls of one step: the world between steps is its snapshot."""
    start = at(world, (1.45, 1.2), (0.5, 0.0))
    chained = world.propagate(start, (10.0, 0.0), 12, substeps=3)
    state, single = start, []
    for _ in range(12):
        state = world.step(state, (10.0, 0.0), 3).snapshot
        single.append(state)
    assert [s.tolist() for s in single] == [s.tolist() for s in chained]
    assert world.step(at(world, (0.21, 1.2)), (-10.0, 0.0), 3).fixed_contact  # into the wall


def test_two_worlds_do_not_interfere(world):
    other = PhysicsWorld(push_scene())
    try:
        before = other.snapshot()
        world.propagate(at(world, (0.6, 2.5)), (10.0, 0.0), 30)
        assert other.snapshot().tolist() == before.tolist()
        assert other.client != world.client
    finally:
        other.close()
    assert other.client is None


def test_a_straight_push_keeps_the_box_straight_and_speeds_bounded(world):
    states = world.propagate(at(world, (1.45, BOX_CENTER[1])), (10.0, 0.0), 90)
    speeds = [math.hypot(s[2], s[3]) for s in states]
    assert max(speeds) <= world.max_speed + 1e-9
    x, y, yaw = box(states[-1])[:3]
    assert x > BOX_CENTER[0] + 0.5
    assert abs(y - BOX_CENTER[1]) < 0.01 and abs(yaw) < 0.02  # no sideways drift, no spin
    # the robot stays planar on its joints and moves at most max_speed per second
    path = np.hypot(*np.diff([s[:2] for s in states], axis=0).T)
    assert path.max() <= world.max_speed * world.time_step + 1e-9


def test_force_is_clamped(world):
    assert world.clamp_force(30.0, 40.0) == pytest.approx((6.0, 8.0))
    assert world.clamp_force(3.0, 4.0) == (3.0, 4.0)


def test_friction_decides_what_can_be_pushed():
    """μ·m·g = 0.5 · 1 · 9.81 ≈ 4.9 N: a 4 N robot cannot slide box-1, a 6 N robot can
    (the robot starts at rest against the box: no impact)."""
    def pushed(max_force):
        scene = push_scene(robot={"model": "sphere", "radius": 0.2, "mass": 1.0,
                                  "start": [1.5, BOX_CENTER[1], 0.0], "max_force": max_force,
                                  "max_speed": 1.0})
        w = PhysicsWorld(scene)
        try:
            return box(w.propagate(w.initial, (max_force, 0.0), 90)[-1])[0] - BOX_CENTER[0]
        finally:
            w.close()

    assert pushed(4.0) == pytest.approx(0.0, abs=1e-6)
    assert pushed(6.0) > 0.05


def test_a_sliding_box_stops_by_friction(world):
    state = world.initial.copy()
    state[0:2] = (0.6, 2.5)
    state[ROBOT_FIELDS + 3] = 1.0  # box-1 sliding at 1 m/s along +x, nothing pushing
    states = world.propagate(state, (0.0, 0.0), 30)
    # deceleration μ·g: it stops after v²/(2μg) ≈ 0.10 m
    assert box(states[-1])[3] == 0.0
    assert box(states[-1])[0] - BOX_CENTER[0] == pytest.approx(1.0 / (2 * 0.5 * 9.81), rel=0.25)


@pytest.mark.parametrize("family, variant", [("flush", 1), ("series", 2)])
def test_a_step_is_the_same_whatever_the_world_did_before(family, variant):
    """A planner's world jumps between the states of its tree, a replay's world walks one path:
    both must give the same floats for the same step. The scenes have boxes lying against walls
    and boxes far from the robot, which restore leaves alone where it can."""
    from kb.scene import scene_from_dict
    from planner_backend.bench.scenegen import family_scene

    scene = scene_from_dict(family_scene(family, variant))
    tree, replay = PhysicsWorld(scene), PhysicsWorld(scene)
    rng = np.random.default_rng(7)
    states = [tree.initial.copy()]
    for _ in range(400):
        state = states[rng.integers(len(states))] if rng.random() < 0.3 else states[-1]
        k = rng.integers(len(scene.movable_bodies))  # mostly toward a box, to push it about
        toward = state[ROBOT_FIELDS + BODY_FIELDS * k: ROBOT_FIELDS + BODY_FIELDS * k + 2] - state[:2]
        force = 10 * toward / (np.linalg.norm(toward) + 1e-9) + rng.normal(0, 3, 2)
        step = tree.step(state, tuple(force), 3)
        replay.step(states[rng.integers(len(states))], (0.0, 0.0), 3)  # somewhere else first
        again = replay.step(state, tuple(force), 3)
        assert (step.fixed_contact, step.touched) == (again.fixed_contact, again.touched)
        if step.snapshot is not None:
            assert step.snapshot.tolist() == again.snapshot.tolist()
            states.append(step.snapshot)
    assert len(states) > 200
    tree.close()
    replay.close()


@pytest.mark.parametrize("variant, size", [(4, 24), (1, 24), (4, 400)])
def test_a_step_in_clutter_is_the_same_in_a_fresh_world(variant, size):
    """Among many touching boxes, a world that lived through thousands of steps (the planner's)
    and a world made for the one step (a certification's) give the same floats: pybullet's
    solver order must not depend on the world's history. Both regimes: every box in the world
    (24) and only the boxes a step may touch (400)."""
    from kb.scene import scene_from_dict
    from planner_backend.bench.clutter_scenes import clutter_scene

    scene = scene_from_dict(clutter_scene("clutter", variant, size))
    tree = PhysicsWorld(scene)
    rng = np.random.default_rng(variant)
    states, compared = [tree.initial.copy()], 0
    for i in range(3000 if size <= 24 else 1000):
        state = states[rng.integers(len(states))] if rng.random() < 0.3 else states[-1]
        boxes = state[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS)[:, :2]
        toward = boxes[np.argmin(((boxes - state[:2]) ** 2).sum(axis=1))] - state[:2]
        force = tuple(10 * toward / (np.linalg.norm(toward) + 1e-9) + rng.normal(0, 3, 2))
        step = tree.step(state, force, 3)
        if step.snapshot is None:
            continue
        if i % 5 == 0:
            fresh = PhysicsWorld(scene)
            assert fresh.step(state, force, 3).snapshot.tolist() == step.snapshot.tolist(), f"step {i}"
            fresh.close()
            compared += 1
        states.append(step.snapshot)
    assert compared > 150
    tree.close()
