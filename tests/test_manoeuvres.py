"""What knowledge adds to the search: the geometry of clearing a passage (against shapely), grid
paths that keep the robot clear, where the robot stands to push, a push manoeuvre run through the
real physics and rule base, the knowledge-aware lead, and planning with all of it: a door
blocked by a box is cleared by a manoeuvre and the plan certifies, while the planner without
knowledge grows exactly the tree it grew before these were added."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings, strategies as st

from kb.local import LocalKnowledgeBase
from kb.scene import scene_from_dict
from planner_backend.search.decomposition import TriangularDecomposition
from planner_backend.guidance.knowledge import knowledge_guidance
from kb.engine import Compound, Var, get_engine
from kb.planar import clearing_distance, inside_convex, overlap_intervals, push_axis, rectangle
from planner_backend.guidance.controller import PUSH_SPEED, STAND_OFF, Manoeuvre, Push
from planner_backend.guidance.manoeuvres import STAND_CLEARANCE
from planner_backend.guidance.navigation import GridNavigator
from planner_backend.plan import run_plan
from planner_backend.search.product_graph import ProductGraph
from planner_backend.search.automaton import build_automaton
from planner_backend.robots.push_system import PushSystem
from kb import ltl
from test_push_system import push_scene

ROBOT = {"model": "sphere", "radius": 0.2, "mass": 1.0, "max_force": 10.0, "max_speed": 1.0}
#: The rule base's contact slop, which the planner's sweeps take from it.
SLOP = LocalKnowledgeBase().constants()["contact_slop"]


def mregion_polygon(pose, half, radius, direction):
    """The rule base's mRegion of a box of half sizes `half` at `pose` along `direction`."""
    x, y, yaw = map(float, pose)
    corners, _ = get_engine().once("mregions", "mregion_polygon", Compound("pose", x, y, yaw),
                                   Compound("size", 2.0 * half[0], 2.0 * half[1]), float(radius), direction,
                                   Var(), Var())
    return corners


def door_scene(box_mass: float = 1.0, *, second_door: bool = False, name: str = "door"):
    """A 6 m x 4 m floor cut by a wall at x = 3 with a 0.8 m door at y = 2, closed by a
    0.4 m x 0.6 m box sitting in it (0.1 m to either jamb: its y-side mRegions lie in the wall);
    p1 beyond the wall. `second_door` opens another 0.8 m door, at y = 3.6, farther from p1."""
    wall = [{"name": "wall-low", "movable": False, "box": {"center": [3, 0.8], "size": [0.2, 1.6]}}]
    if second_door:
        wall.append({"name": "wall-mid", "movable": False, "box": {"center": [3, 2.8], "size": [0.2, 0.8]}})
    else:
        wall.append({"name": "wall-high", "movable": False, "box": {"center": [3, 3.2], "size": [0.2, 1.6]}})
    return scene_from_dict({
        "name": name, "workspace": [0, 0, 6, 4],
        "robot": {**ROBOT, "start": [1.0, 2.0, 0.0]},
        "bodies": wall + [{"name": "box-1", "movable": True, "mass": box_mass, "friction": 0.5,
                           "box": {"center": [3.0, 2.0], "size": [0.4, 0.6]}}],
        "regions": [{"name": "p1", "polygon": [[4.6, 1.7], [5.2, 1.7], [5.2, 2.3], [4.6, 2.3]]}],
        "formula": "F p1",
    })


# --- geometry ------------------------------------------------------------------------------------

rectangles = st.tuples(st.floats(-2, 2), st.floats(-2, 2), st.floats(0.1, 1.5), st.floats(0.1, 1.5),
                       st.floats(-math.pi, math.pi))
triangles = st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3)), min_size=3, max_size=3).filter(
    lambda t: abs(shapely.Polygon(t).area) > 0.05)


def ccw(points):
    polygon = shapely.Polygon(points)
    return np.array(polygon.exterior.coords[:-1] if polygon.exterior.is_ccw
                    else polygon.exterior.coords[::-1][:-1])


@settings(max_examples=150, deadline=None)
@given(rectangles, st.lists(triangles, min_size=1, max_size=4), st.floats(-math.pi, math.pi))
def test_clearing_distance_leaves_the_triangles_and_no_less_does(rect, tris, heading):
    x, y, sx, sy, yaw = rect
    corners = rectangle((x, y, yaw), (sx / 2, sy / 2))
    unit = np.array([math.cos(heading), math.sin(heading)])
    tris = np.array([ccw(t) for t in tris])
    s = clearing_distance(corners, unit, tris, SLOP)
    shrunk = lambda shift: shapely.Polygon(corners + shift * unit).buffer(-SLOP)  # noqa: E731
    assert all(shrunk(s + 1e-6).intersection(shapely.Polygon(t)).area < 1e-9 for t in tris)
    if s > 0.02:  # a little less, and the rectangle still lies in some triangle
        assert any(shapely.Polygon(corners + (s - 0.02) * unit).intersection(shapely.Polygon(t)).area > 0
                   for t in tris)


def test_overlap_without_motion_agrees_with_shapely():
    rect = rectangle((0.0, 0.0, 0.3), (0.5, 0.2))
    tris = np.array([[[0.3, 0.0], [1.0, 0.0], [0.3, 0.8]], [[2.0, 2.0], [3.0, 2.0], [2.0, 3.0]]])
    low, high = overlap_intervals(rect, np.zeros(2), tris, SLOP).T
    assert list(low < high) == [True, False]


def test_push_axes_turn_with_the_body():
    assert push_axis(0.0, "+x") == pytest.approx([1, 0])
    assert push_axis(math.pi / 2, "+x") == pytest.approx([0, 1])
    assert push_axis(math.pi / 2, "-y") == pytest.approx([1, 0])


# --- navigation ----------------------------------------------------------------------------------


def test_grid_paths_go_round_a_box_with_room_to_spare():
    wall = np.array([[2.9, 0.0], [3.1, 0.0], [3.1, 3.0], [2.9, 3.0]])
    navigator = GridNavigator((0, 0, 6, 4), [wall], 0.2)
    crate = rectangle((1.5, 2.0, 0.0), (0.3, 0.6))
    path = navigator.path((0.5, 2.0), (2.5, 2.0), [crate])
    assert path[0] == (0.5, 2.0) and path[-1] == (2.5, 2.0) and len(path) > 2
    assert shapely.LineString(path).distance(shapely.Polygon(crate)) >= 0.2
    # round the end of the wall, through the gap above it (within the window around the points)
    path = navigator.path((2.0, 2.4), (4.0, 2.4))
    assert max(y for _, y in path) > 3.1
    assert shapely.LineString(path).distance(shapely.Polygon(wall)) >= 0.2
    # farther from the gap than the window reaches: no path, not a long one
    assert navigator.path((2.0, 1.0), (4.0, 1.0)) is None


def test_no_grid_path_into_a_closed_room():
    walls = [np.array(r, dtype=float) for r in (
        [[4.0, 1.0], [5.0, 1.0], [5.0, 1.1], [4.0, 1.1]], [[4.0, 2.0], [5.0, 2.0], [5.0, 2.1], [4.0, 2.1]],
        [[3.9, 1.0], [4.0, 1.0], [4.0, 2.1], [3.9, 2.1]], [[5.0, 1.0], [5.1, 1.0], [5.1, 2.1], [5.0, 2.1]])]
    navigator = GridNavigator((0, 0, 6, 4), walls, 0.2)
    assert navigator.path((1.0, 1.5), (4.5, 1.55)) is None
    assert navigator.path((1.0, 1.5), (4.5, 3.0)) is not None


# --- manoeuvres ----------------------------------------------------------------------------------


def guided(scene):
    """The push system of `scene` with its knowledge guidance, decomposition and manoeuvres."""
    kb = LocalKnowledgeBase()
    scene_id = kb.load(scene)
    guidance = knowledge_guidance(scene, kb.evaluate(scene_id)["bodies"], kb.constants())
    decomposition = TriangularDecomposition(scene, obstacles=guidance.obstacles)
    system = PushSystem(scene, kb, scene_id)
    return system, guidance, decomposition, guidance.manoeuvres(system, decomposition)


@pytest.fixture(scope="module")
def door():
    scene = door_scene()
    return (scene, *guided(scene))


def test_a_box_against_a_wall_is_pushed_off_centre(door):
    scene, system, _, _, guide = door
    state = system.start()
    body = guide.bodies[0]
    # box-1 in its door, pushed along +x from the hall: the robot stands on the centre line of
    # its -x face (0.6 m long), clear of the jambs
    mregion = mregion_polygon((3.0, 2.0, 0.0), body.half, 0.2, "+x")
    stand, offset = guide._standing_point(state, (3.0, 2.0, 0.0), body, "+x", mregion)
    assert offset == 0.0 and stand == pytest.approx([3.0 - 0.2 - 0.2 - STAND_OFF, 2.0])
    assert inside_convex(mregion, *stand)
    # a box 0.3 m x 0.6 m lying against the wall's left face (x 2.6 .. 2.9), pushed along +y:
    # the face behind it is 0.3 m long, less than the robot is wide, so the robot stands as
    # near its centre line as it keeps clear of the wall
    narrow = type(body)(body.index, body.name, (0.15, 0.3), body.friction_force, body.mass)
    mregion = mregion_polygon((2.75, 1.0, 0.0), narrow.half, 0.2, "+y")
    stand, offset = guide._standing_point(state, (2.75, 1.0, 0.0), narrow, "+y", mregion)
    assert inside_convex(mregion, *stand)
    assert offset > 0  # toward -x in the body frame turned... away from the wall
    assert 2.9 - stand[0] >= 0.2 + STAND_CLEARANCE - 1e-9
    assert stand[1] == pytest.approx(1.0 - 0.3 - 0.2 - STAND_OFF)


def test_a_small_robot_stands_inside_the_mregion():
    """An mRegion is as deep as the robot is wide: a robot of radius 3 cm stands 3 cm beyond
    touching the face, not STAND_OFF, which would put it outside."""
    kb = LocalKnowledgeBase()
    scene = scene_from_dict({**door_scene().to_dict(), "name": "small-robot",
                             "robot": {**ROBOT, "radius": 0.03, "start": [1.0, 2.0, 0.0]}})
    scene_id = kb.load(scene)
    guidance = knowledge_guidance(scene, kb.evaluate(scene_id)["bodies"], kb.constants())
    system = PushSystem(scene, kb, scene_id)
    try:
        guide = guidance.manoeuvres(system, TriangularDecomposition(scene, obstacles=guidance.obstacles))
        body = guide.bodies[0]
        kappa = system.kappa(system.body_key(system.start()), [body.name])["bodies"][body.name]
        mregion = next(m["polygon"] for m in kappa["mregions"] if m["direction"] == "+x")
        stand, _ = guide._standing_point(system.start(), (3.0, 2.0, 0.0), body, "+x", mregion)
        assert inside_convex(mregion, *stand)
        assert stand == pytest.approx([3.0 - 0.2 - 0.03 - 0.03, 2.0])
    finally:
        system.close()


def test_a_push_manoeuvre_moves_the_box_as_far_as_meant(door):
    scene, system, guidance, decomposition, guide = door
    state = system.start()
    body = guide.bodies[0]
    mregion = mregion_polygon(system.body_poses(state)[0], body.half, 0.2, "+x")
    stand, offset = guide._standing_point(state, system.body_poses(state)[0], body, "+x", mregion)
    path = guide.navigator.path(state[:2], stand, guide.rectangles_near(state, [state[:2], stand]))
    manoeuvre = Manoeuvre(guide, path, Push(body, "+x", 0.5, offset))
    controls = 0
    while (control := manoeuvre.next_control(state)) is not None:
        result = system.propagate(state, control, 1)
        assert result.stopped is None, f"control {controls}: {result.stopped}"
        state = result.states[-1]
        controls += 1
    assert manoeuvre.done_what_meant
    # at least as far as meant; beyond it, at most one step at pushing speed and the slide to
    # rest on the floor (v² / 2μg)
    speed = PUSH_SPEED * scene.robot.max_speed
    assert 0.5 <= system.body_poses(state)[0][0] - 3.0 <= 0.5 + speed * system.dt + speed ** 2 / (2 * 0.5 * 9.81)
    assert abs(system.body_poses(state)[0][1] - 2.0) < 0.02  # pushed straight, not turned away
    assert controls < 60



def jam_scene():
    """A corridor along x (inside y 1.7 .. 2.3, too narrow to pass a box in it) with a crossing
    at x 2.5 .. 3.6; in it box-a on p1 and box-b west of it, 5 cm apart, in the crossing. The two
    together are too heavy to push west (11.8 N of friction, 10 N of force), and box-a's west
    face, from which it would be pushed east off p1, has box-b in its mRegion."""
    walls = [{"name": f"wall-{side}-{part}", "movable": False,
              "box": {"center": [(x0 + x1) / 2, y], "size": [x1 - x0, 0.3]}}
             for side, y in (("south", 1.55), ("north", 2.45)) for part, (x0, x1) in (("w", (0.5, 2.5)), ("e", (3.6, 5.0)))]
    boxes = [{"name": "box-a", "movable": True, "mass": 1.4, "friction": 0.5, "box": {"center": [3.9, 2.0], "size": [0.6, 0.5]}},
             {"name": "box-b", "movable": True, "mass": 1.0, "friction": 0.5, "box": {"center": [3.25, 2.0], "size": [0.6, 0.5]}}]
    return scene_from_dict({
        "name": "jam", "workspace": [0, 0, 6, 4], "robot": {**ROBOT, "start": [4.6, 2.0, 0.0]},
        "bodies": walls + boxes, "formula": "F p1",
        "regions": [{"name": "p1", "polygon": [[3.7, 1.8], [4.1, 1.8], [4.1, 2.2], [3.7, 2.2]]}]})


def test_a_box_in_the_mregion_that_would_clear_a_region_is_pushed_out_of_it_first():
    system, _, decomposition, guide = guided(jam_scene())
    try:
        state = system.start()
        a, b = guide.bodies
        kappa = system.kappa(system.body_key(state), ["box-a"])["bodies"]["box-a"]
        west_face = next(m for m in kappa["mregions"] if m["direction"] == "+x")
        assert (west_face["reason"], west_face["by"]) == ("occupied", "box-b")
        assert not any(m["useful"] and m["travel"] > 0.5 for m in kappa["mregions"])  # nothing clears p1
        passage = [decomposition.locate(*state[:2]), decomposition.locate(3.9, 2.0)]
        poses = system.poses(state)
        manoeuvre = guide._push(np.random.default_rng(1), state, state[:2], poses, a,
                                rectangle(poses[a.index], a.half), passage)
        assert manoeuvre.push.body == b and manoeuvre.push.direction in ("+y", "-y")
        while (control := manoeuvre.next_control(state)) is not None:
            result = system.propagate(state, control, 1)
            assert result.stopped is None, result.stopped
            state = result.states[-1]
        kappa = system.kappa(system.body_key(state), ["box-a"])["bodies"]["box-a"]
        west_face = next(m for m in kappa["mregions"] if m["direction"] == "+x")
        assert west_face["active"] and west_face["useful"] and west_face["travel"] > 0.5  # box-a may go now
    finally:
        system.close()

# --- the knowledge-aware lead --------------------------------------------------------------------


def lead_crosses(scene, triangle_cost, y_door):
    decomposition = TriangularDecomposition(scene)
    automaton = build_automaton(ltl.normalize("F p1", scene.proposition_names), scene.proposition_names)
    graph = ProductGraph(decomposition, automaton, triangle_cost(decomposition) if triangle_cost else None)
    start = decomposition.locate(*scene.robot.start[:2])
    lead = graph.lead(graph.state(start, graph.start_state(decomposition.label_index[start])))
    ys = [decomposition.centroids[h // graph.num_states][1] for h in lead
          if abs(decomposition.centroids[h // graph.num_states][0] - 3.0) < 0.4]
    return min(abs(y - y_door) for y in ys) < 0.4


def test_the_lead_prefers_an_open_door_to_a_blocked_one():
    kb = LocalKnowledgeBase()
    scene = door_scene(second_door=True, name="two-doors")
    guidance = knowledge_guidance(scene, kb.evaluate(kb.load(scene))["bodies"], kb.constants())
    assert lead_crosses(scene, None, 2.0)  # without knowledge: through the box, straight at p1
    assert lead_crosses(scene, guidance.triangle_cost, 3.6)  # with it: round by the open door
    assert not lead_crosses(scene, guidance.triangle_cost, 2.0)


def test_a_box_too_heavy_to_push_is_an_obstacle_of_the_lead():
    kb = LocalKnowledgeBase()
    scene = door_scene(box_mass=100.0, second_door=True, name="heavy-door")
    guidance = knowledge_guidance(scene, kb.evaluate(kb.load(scene))["bodies"], kb.constants())
    assert guidance.pushable == () and len(guidance.obstacles) == 1
    decomposition = TriangularDecomposition(scene, obstacles=guidance.obstacles)
    assert decomposition.locate(3.0, 2.0) == -1  # where the box stands is no passage
    assert decomposition.locate(3.0, 3.6) >= 0


# --- planning ------------------------------------------------------------------------------------


def test_a_manoeuvre_clears_the_blocked_door_and_the_plan_certifies():
    result = run_plan(door_scene(), seed=1, time_limit=30.0)
    assert result["solved"] and result["certified"] and result["trace"][-1] == "p1"
    assert result["pushes"] > 0


def test_the_planner_without_knowledge_grows_the_trees_it_grew_before():
    """Trees of the paper's simple planner on the push scene: guidance for knowledge changes
    nothing without it, and the same seeds grow the same trees. Recorded when every dynamic
    body was put into the robot's simulation island (planner_backend/robots/physics.py), which
    changed the solver's order and so the last bits of every step with a box in it."""
    grown = [(run_plan(push_scene(), seed=s, time_limit=60.0, knowledge=False)) for s in (1, 2)]
    assert [(r["tree_size"], r["iterations"], r["pushes"], r["path_length"]) for r in grown] == [
        (199, 61, 28, 3.795), (806, 243, 34, 4.357)]
