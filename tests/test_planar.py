"""The planner's planar geometry (kb/planar.py) held to the rule base's (prolog_rules/rectangles.pl,
mregions.pl) on random rectangles: corners, push axes, overlap with the contact slop, sweeps and
points inside, each asked of both; and the rule base's constants are what the planner computes
with (KnowledgeBase.constants). Cases within a hair of a threshold (where the two sides' rounding
may differ) are left out."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st

from kb import planar
from kb.engine import Compound, Var, get_engine
from kb.local import LocalKnowledgeBase

#: What the rules' answers and the Python geometry must agree to, and how far from a threshold a
#: case must lie to be compared.
CLOSE = 1e-9
MARGIN = 1e-7

poses = st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-math.pi, math.pi))
halves = st.tuples(st.floats(0.05, 1.5), st.floats(0.05, 1.5))
directions = st.sampled_from(planar.PUSH_DIRECTIONS)
#: A second rectangle's pose as an offset from the first's: near enough to overlap often.
offsets = st.tuples(st.floats(-2.5, 2.5), st.floats(-2.5, 2.5), st.floats(-math.pi, math.pi))
slop = LocalKnowledgeBase().constants()["contact_slop"]


def ask(predicate: str, *args, module: str = "rectangles"):
    """The bindings of a goal of the rule base, or None when it fails."""
    return get_engine().once(module, predicate, *args)


def frame(pose) -> Compound:
    (found,) = ask("pose_frame", Compound("pose", *map(float, pose)), Var())
    return found


def rule_rectangle(pose, half) -> np.ndarray:
    hx, hy = map(float, half)
    (corners,) = ask("frame_rectangle", frame(pose), -hx, hx, -hy, hy, Var())
    return np.array(corners, dtype=float)


def separation(a: np.ndarray, b: np.ndarray) -> float:
    """The least overlap of the two rectangles' projections on the axes normal to their edges,
    less the slop: positive when they overlap by more than the slop along every axis."""
    axes = np.concatenate([planar._edge_normals(a), planar._edge_normals(b)])
    pa, pb = a @ axes.T, b @ axes.T
    return float(np.minimum(pb.max(0) - pa.min(0), pa.max(0) - pb.min(0)).min()) - slop


@settings(max_examples=200, deadline=None)
@given(poses, halves)
def test_corners_are_the_rules(pose, half):
    assert planar.rectangle(pose, half) == pytest.approx(rule_rectangle(pose, half), abs=CLOSE)


@settings(max_examples=100, deadline=None)
@given(poses, directions)
def test_push_axes_are_the_rules(pose, direction):
    (unit,) = ask("frame_axis", frame(pose), direction, Var())
    assert planar.push_axis(pose[2], direction) == pytest.approx(unit, abs=CLOSE)


@settings(max_examples=300, deadline=None)
@given(poses, halves, offsets, halves)
def test_overlap_beyond_the_slop_is_the_rules(pose_a, half_a, offset, half_b):
    pose_b = (pose_a[0] + offset[0], pose_a[1] + offset[1], offset[2])
    a, b = planar.rectangle(pose_a, half_a), planar.rectangle(pose_b, half_b)
    assume(abs(separation(a, b)) > MARGIN)
    rules = ask("rectangles_overlap", rule_rectangle(pose_a, half_a).tolist(),
                rule_rectangle(pose_b, half_b).tolist(), slop) is not None
    assert bool(planar.overlapping(a[None], b[None], slop)[0]) == rules


@settings(max_examples=300, deadline=None)
@given(poses, halves, offsets, halves, st.floats(-math.pi, math.pi))
def test_a_sweep_meets_what_the_rules_say_it_meets(pose_a, half_a, offset, half_b, heading):
    """rectangles:first_contact/5 holds when the moving rectangle comes to overlap the other by
    more than the slop ahead of it: when the interval of overlap_intervals ends ahead."""
    pose_b = (pose_a[0] + offset[0], pose_a[1] + offset[1], offset[2])
    a, b = planar.rectangle(pose_a, half_a), planar.rectangle(pose_b, half_b)
    unit = np.array([math.cos(heading), math.sin(heading)])
    low, high = planar.overlap_intervals(a, unit, b[None], slop)[0]
    assume(abs(high) > MARGIN and abs(high - low) > MARGIN)
    # a case whose only overlap lies within a hair of an axis without motion is left out too
    assume(np.abs(np.concatenate([planar._edge_normals(a), planar._edge_normals(b)]) @ unit).min() > MARGIN)
    rules = ask("first_contact", rule_rectangle(pose_a, half_a).tolist(), unit.tolist(),
                rule_rectangle(pose_b, half_b).tolist(), slop, Var())
    assert (rules is not None) == (low < high and high > 0)
    if low < high and high > 0:  # and inside the interval they do overlap by more than the slop
        s = (max(low, 0.0) + high) / 2
        assert planar.overlapping((a + s * unit)[None], b[None], slop)[0]


@settings(max_examples=300, deadline=None)
@given(poses, halves, st.floats(-6.5, 6.5), st.floats(-6.5, 6.5))
def test_points_inside_are_the_rules(pose, half, x, y):
    rect = planar.rectangle(pose, half)
    centre, u, v, h = planar.frame_of(rect)
    distance = planar.signed_distance(*planar.beyond_sides(*planar.in_frame(x - centre[0], y - centre[1], u, v), h))
    assume(abs(float(distance)) > 1e-5)  # the rule counts points within its eps of the border in
    rules = ask("point_in_rectangle", float(x), float(y), rule_rectangle(pose, half).tolist()) is not None
    assert bool(planar.inside_convex(rect, x, y)) == rules == (distance < 0)


@settings(max_examples=100, deadline=None)
@given(poses, halves, st.floats(0.01, 0.5), directions)
def test_an_mregion_is_as_deep_as_the_constant_says_along_the_push(pose, half, radius, direction):
    """Where the planner stands to push it reads from κ's polygon: the rules' mRegion lies
    behind the face, along the push axis as the planner computes it, as deep as
    `mregion_depth_radii` robot radii."""
    corners, _ = ask("mregion_polygon", Compound("pose", *map(float, pose)),
                     Compound("size", 2.0 * half[0], 2.0 * half[1]), float(radius), direction, Var(), Var(),
                     module="mregions")
    polygon = np.array(corners, dtype=float)
    unit = planar.push_axis(pose[2], direction)
    along = polygon @ unit
    depth = LocalKnowledgeBase().constants()["mregion_depth_radii"] * radius
    assert np.ptp(along) == pytest.approx(depth, abs=CLOSE)
    extent = half[planar.axis_of(direction)]
    assert along.max() == pytest.approx(np.asarray(pose[:2]) @ unit - extent, abs=CLOSE)


def test_pushed_from_names_the_face_behind_the_push():
    assert [planar.pushed_from(side, axis) for axis in (0, 1) for side in (-1, 1)] == list(planar.PUSH_DIRECTIONS)


def test_the_rule_base_constants_are_its_own():
    constants = LocalKnowledgeBase().constants()
    assert constants["contact_slop"] == ask("contact_slop", Var())[0]
    assert constants["contact_wedge"] == ask("contact_wedge", Var(), module="contact")[0]
    assert constants["mregion_depth_radii"] == ask("mregion_depth_radii", Var(), module="mregions")[0]
