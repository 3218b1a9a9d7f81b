"""The kinematic car: docs/CONTRACT.md section 5's dynamics, validity and control sampling."""

import math

import numpy as np
import pytest

from kb.scene import scene_from_dict
from planner_backend.robots.car import CarSystem


def car_scene(start=(1.0, 1.0, 0.0), **robot):
    """A 4 x 4 workspace with one tilted fixed wall at (3, 1); the car's speed bound is 0.5."""
    return scene_from_dict({
        "name": "car",
        "workspace": [0, 0, 4, 4],
        "robot": {"model": "car", "radius": 0.0, "start": list(start), "max_speed": 0.5, **robot},
        "bodies": [{"name": "wall", "movable": False,
                    "box": {"center": [3, 1], "size": [0.2, 1.0], "yaw": 0.3}}],
        "regions": [{"name": "p1", "polygon": [[0.1, 3], [1, 3], [1, 3.9], [0.1, 3.9]]}],
    })


def test_steps_follow_the_demo_dynamics():
    car = CarSystem(car_scene(start=(1.0, 1.0, 0.3)))
    result = car.propagate(car.start(), (0.4, 0.2), 3)
    assert result.stopped is None and len(result.states) == 3
    x, y, yaw = 1.0, 1.0, 0.3
    for state in result.states:
        x, y, yaw = x + 0.4 * 0.025 * math.cos(yaw), y + 0.4 * 0.025 * math.sin(yaw), yaw + 0.2
        assert state == pytest.approx((x, y, yaw))
    assert car.position(result.states[-1]) == pytest.approx((x, y))
    assert (car.dt, car.min_steps, car.max_steps) == (0.025, 1, 10)


def test_yaw_stays_in_minus_pi_to_pi():
    car = CarSystem(car_scene(start=(1.0, 1.0, 3.0)))
    result = car.propagate(car.start(), (0.0, 0.5), 10)
    assert all(-math.pi <= yaw < math.pi for _, _, yaw in result.states)
    assert result.states[-1][2] == pytest.approx(3.0 + 5.0 - 2 * math.pi)


def test_propagation_stops_before_a_fixed_body_or_the_boundary():
    car = CarSystem(car_scene(start=(2.9, 0.9, math.pi / 2)))
    into_wall = car.propagate(car.start(), (0.5, 0.0), 10)
    assert into_wall.stopped == "fixed-body"
    assert len(into_wall.states) < 10
    assert all(car.violation(*car.position(s)) is None for s in into_wall.states)
    car = CarSystem(car_scene(start=(0.056, 2.0, math.pi)))
    out = car.propagate(car.start(), (0.5, 0.0), 10)
    assert out.stopped == "outside-workspace" and len(out.states) == 4


def test_validity_uses_the_rotated_footprint():
    car = CarSystem(car_scene())
    c, s = math.cos(0.3), math.sin(0.3)
    along = (3 - 0.45 * s, 1 + 0.45 * c)  # near the end of the tilted wall, inside it
    assert car.violation(*along) == "fixed-body"
    assert car.violation(3.09, 1.45) is None  # inside the unrotated box, outside the wall
    assert car.violation(-0.01, 1) == "outside-workspace"


def test_controls_stay_in_bounds_and_directed_ones_head_for_the_target():
    car = CarSystem(car_scene())
    rng = np.random.default_rng(3)
    start = car.start()
    for _ in range(200):
        v, w = car.sample_control(rng, start)
        assert -0.5 <= v <= 0.5 and -0.5 <= w <= 0.5
    target = (1.0, 3.0)  # straight to the left of the car's heading (+x)
    for _ in range(50):
        v, w = car.sample_control(rng, start, toward=target)
        assert 0 <= v <= 0.5 and 0 < w <= 0.5


def test_only_car_scenes():
    doc = car_scene().to_dict()
    doc["robot"].update(model="sphere", radius=0.2, max_force=10.0)
    with pytest.raises(ValueError, match="not a car"):
        CarSystem(scene_from_dict(doc))
