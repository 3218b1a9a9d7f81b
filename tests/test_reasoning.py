"""The reasoning through LocalKnowledgeBase: Evaluate, INFERENCE and validity on the paper's
scenarios and on small scenes built for one reason each; bad input and input that looks like code;
the rules' separating-axis test against shapely."""

import math

import pytest
from hypothesis import given, settings, strategies as st
from shapely.geometry import Polygon

from kb.engine import Var, get_engine
from kb.errors import BadInput, FormulaError
from kb.local import LocalKnowledgeBase, scene_id_of
from kb.paths import SCENES
from kb.scene import BoxShape, scene_from_dict
from kb.scene_files import load_scene


@pytest.fixture(scope="module")
def kb():
    return LocalKnowledgeBase()


@pytest.fixture(scope="module")
def scenario_a(kb):
    return kb.load(load_scene(SCENES / "scenario-a.yaml"))


@pytest.fixture(scope="module")
def scenario_b(kb):
    return kb.load(load_scene(SCENES / "scenario-b.yaml"))


def box(name, center, size, movable=True, mass=1.0, **extra):
    body = {"name": name, "movable": movable, "box": {"center": list(center), "size": list(size)}}
    if movable:
        body.update(mass=mass, friction=0.5, **extra)
    return body


def room_scene(name, bodies, regions=None):
    """A 6 m x 4 m workspace split by a wall at x = 3 (y from 0 to 4), with the robot (0.4 m
    across) on the left and the region p1 on the right; `bodies` add doors and boxes."""
    return scene_from_dict({
        "name": name,
        "workspace": [0, 0, 6, 4],
        "robot": {"model": "sphere", "radius": 0.2, "start": [1, 2, 0], "max_force": 10, "max_speed": 1},
        "bodies": bodies,
        "regions": regions or [{"name": "p1", "polygon": [[4.5, 1.5], [5.5, 1.5], [5.5, 2.5], [4.5, 2.5]]}],
    })


def door(width):
    """The wall at x = 3 with a door of `width` centred at y = 2."""
    half = width / 2
    low, high = 2 - half, 2 + half
    return [box("wall-low", (3, low / 2), (0.2, low), movable=False),
            box("wall-high", (3, (high + 4) / 2), (0.2, 4 - high), movable=False)]


def nonvalid(kb, scene):
    result = kb.evaluate(kb.load(scene), "F p1")
    return {n["proposition"]: n["reason"] for n in result["nonvalid"]}, result


# --- Evaluate ---------------------------------------------------------------------------------


def test_scenario_a_simplifies_as_the_paper(kb, scenario_a):
    result = kb.evaluate(scenario_a)
    assert result["formula"] == "F (p1 & F (p2 & F (p3 | p4)))"
    assert result["feasible"] is True
    assert result["simplified"] == "F (p1 & F (p2 & F p4))"
    assert [(n["proposition"], n["reason"]) for n in result["nonvalid"]] == [("p3", "enclosed")]
    assert "p3" in result["nonvalid"][0]["detail"]


def test_scenario_a_bodies_as_the_paper(kb, scenario_a):
    bodies = kb.evaluate(scenario_a)["bodies"]
    for name in ("box-1", "box-2", "box-3"):  # in their doors, the jambs fill the x-side mRegions
        assert bodies[name]["class"] == "ConstraintOrientedMovableBody", name
        assert bodies[name]["push_directions"] == ["+y", "-y"], name
        lost = {m["direction"]: m for m in bodies[name]["mregions"] if not m["active"]}
        assert set(lost) == {"+x", "-x"} and all(m["reason"] == "occupied" for m in lost.values())
    assert bodies["box-1"]["mregions"][0]["by"] == "r1-channel-left"
    assert bodies["r3-side"] == {"class": "FixedBody", "push_directions": [], "mregions": []}
    assert len(bodies) == 16


def test_paper_examples_of_simplification(kb, scenario_a):
    assert kb.evaluate(scenario_a, "F p1 | (F p2 & F p3)")["simplified"] == "F p1"
    infeasible = kb.evaluate(scenario_a, "F p3 & F p1")
    assert infeasible["feasible"] is False and infeasible["simplified"] is None
    assert kb.evaluate(scenario_a, "F p1 & G !p3")["simplified"] == "F p1"


def test_formula_is_normalised(kb, scenario_a):
    result = kb.evaluate(scenario_a, "!(p3 | !F p1)")
    assert result["formula"] == "!p3 & F p1"
    assert result["simplified"] == "F p1"


def test_scenario_b_is_all_free(kb, scenario_b):
    result = kb.evaluate(scenario_b)
    assert result["nonvalid"] == [] and result["simplified"] == result["formula"]
    assert {b["class"] for b in result["bodies"].values()} == {"FreelyMovableBody"}


def test_too_narrow(kb):
    reasons, result = nonvalid(kb, room_scene("narrow", door(0.3)))
    assert reasons == {"p1": "too-narrow"}
    assert result["feasible"] is False


def test_wide_door_is_accessible(kb):
    assert nonvalid(kb, room_scene("wide", door(0.8)))[0] == {}


def test_light_box_in_the_door_does_not_block(kb):
    scene = room_scene("light", door(0.8) + [box("crate", (3, 2), (0.4, 0.8))])
    assert nonvalid(kb, scene)[0] == {}


def test_heavy_box_in_the_door_blocks(kb):
    scene = room_scene("heavy", door(0.8) + [box("crate", (3, 2), (0.4, 0.8), mass=100.0)])
    reasons, result = nonvalid(kb, scene)
    assert reasons == {"p1": "blocked-by-immovable"}
    assert "crate" in result["nonvalid"][0]["detail"]
    assert result["bodies"]["crate"] == {"class": "FixedBody", "push_directions": [], "mregions": [],
                                         "immovable": True}


def test_heavy_box_narrowing_the_door_blocks(kb):
    # a 1.0 m door, 0.65 m of it filled by a heavy box: a point passes the 0.35 m left, the
    # robot (0.4 m) does not, though it would pass the door without the box
    scene = room_scene("half", door(1.0) + [box("crate", (3, 2.175), (0.2, 0.65), mass=100.0)])
    assert nonvalid(kb, scene)[0] == {"p1": "blocked-by-immovable"}


def test_enclosed_and_outside_workspace(kb):
    regions = [{"name": "p1", "polygon": [[4.5, 1.5], [5.5, 1.5], [5.5, 2.5], [4.5, 2.5]]},
               {"name": "p2", "polygon": [[7, 1], [8, 1], [8, 2], [7, 2]]}]
    scene = room_scene("closed", [box("wall", (3, 2), (0.2, 4), movable=False)], regions)
    result = kb.evaluate(kb.load(scene), "F p1 | F p2")
    assert [(n["proposition"], n["reason"]) for n in result["nonvalid"]] == [
        ("p1", "enclosed"), ("p2", "outside-workspace")]
    assert result["feasible"] is False


# --- push effects ------------------------------------------------------------------------------


def mregion_of(knowledge, body, direction):
    return next(m for m in knowledge["bodies"][body]["mregions"] if m["direction"] == direction)


def test_scenario_a_push_effects(kb, scenario_a):
    # box-2 sits in its 0.8 m door with 0.1 m to either jamb; pushed along +y it crosses the hall
    # and pushes box-3, in room 4's door, along with it (4.9 N each, within the robot's 10 N)
    # until box-3 reaches the top edge: 0.4 m before box-2 alone would, 10 - 3.3 m
    bodies = kb.evaluate(scenario_a)
    minus_x = mregion_of(bodies, "box-2", "-x")
    assert minus_x["travel"] == pytest.approx(0.1) and minus_x["stopped_by"] == "r2-top-left"
    assert minus_x["useful"] is False  # its mRegion lies in the other jamb
    plus_y = mregion_of(bodies, "box-2", "+y")
    assert plus_y["travel"] == pytest.approx(6.3) and plus_y["stopped_by"] is None
    assert plus_y["useful"] is True and plus_y["chain"] == ["box-3"]
    assert plus_y["force"] == pytest.approx(2 * 0.5 * 1.0 * 9.81)
    minus_y = mregion_of(bodies, "box-2", "-y")  # into room 2, to its floor at y = 0
    assert minus_y["travel"] == pytest.approx(2.9) and minus_y["useful"] is True


def test_push_effects_follow_the_state(kb, scenario_a):
    # box-1 pushed out of its channel into room 1, 0.3 m above the room's side wall's top
    state = {"robot": [1.5, 4.3, 0.0], "bodies": {"box-1": [1.5, 2.2, 0.0]}}
    kappa = kb.inference(scenario_a, state)
    plus_x = mregion_of(kappa, "box-1", "+x")  # to r1-side's left face at x = 3.0
    assert plus_x["travel"] == pytest.approx(3.0 - 1.8) and plus_x["stopped_by"] == "r1-side"
    assert plus_x["useful"] is True


def test_box_flush_against_a_wall(kb):
    # a 1.2 m box lying against the wall's left face, across the 0.8 m door: it cannot go
    # through (blocked by the wall), its mRegion behind it lies in the wall, it slides along it
    scene = room_scene("flush", door(0.8) + [box("crate", (2.7, 2.0), (0.4, 1.2))])
    result = kb.evaluate(kb.load(scene), "F p1")
    into, away = mregion_of(result, "crate", "+x"), mregion_of(result, "crate", "-x")
    assert into["active"] and into["travel"] == pytest.approx(0.0) and into["stopped_by"] == "wall-low"
    assert into["useful"] is False
    assert away["active"] is False and away["travel"] == pytest.approx(2.5) and away["useful"] is False
    up, down = mregion_of(result, "crate", "+y"), mregion_of(result, "crate", "-y")
    assert up["useful"] and up["travel"] == pytest.approx(4.0 - 2.6)
    assert down["useful"] and down["travel"] == pytest.approx(2.0 - 0.6)


def test_a_jammed_box_is_fixed_and_blocks_what_it_closes(kb):
    # a plug filling the 0.8 m door, the jambs at its ends; two small fixed pins touch its faces,
    # one at each end: each stops the push toward it and sits in the mRegion of the other push.
    # Without the plug a robot passes the pins (0.7 m of door beside each).
    pins = [box("pin-behind", (3.15, 1.65), (0.1, 0.1), movable=False),
            box("pin-ahead", (2.85, 2.35), (0.1, 0.1), movable=False)]
    plug = box("plug", (3.0, 2.0), (0.2, 0.8))
    reasons, result = nonvalid(kb, room_scene("pinned", door(0.8) + pins + [plug]))
    assert result["bodies"]["plug"] == {"class": "FixedBody", "push_directions": [], "mregions": [],
                                        "jammed": True}
    assert reasons == {"p1": "blocked-by-immovable"}
    assert "plug" in result["nonvalid"][0]["detail"] and "jammed" in result["nonvalid"][0]["detail"]
    assert nonvalid(kb, room_scene("pins", door(0.8) + pins))[0] == {}


def test_a_box_the_pins_do_not_hold_is_movable(kb):
    # the same plug without the pin ahead, the pin behind it 2 cm off its face: the push along
    # +x has 2 cm of travel, and its mRegion is free now
    pins = [box("pin-behind", (3.17, 1.65), (0.1, 0.1), movable=False)]
    result = kb.evaluate(kb.load(room_scene("loose", door(0.8) + pins + [box("plug", (3.0, 2.0), (0.2, 0.8))])),
                         "F p1")
    plus_x = mregion_of(result, "plug", "+x")
    assert plus_x["travel"] == pytest.approx(0.02) and plus_x["useful"] is True
    assert "jammed" not in result["bodies"]["plug"]


# --- INFERENCE ---------------------------------------------------------------------------------

B_START = {"robot": [1.5, 2.0, 0.0], "bodies": {"box-1": [3.0, 4.0, 0.0], "box-2": [5.0, 5.0, 0.0]}}


def test_scenario_b_push_under_box_2_and_away(kb, scenario_b):
    # box-1 pushed 2 m along +x: below box-2, in its mRegion for +y pushes
    under = {"robot": [4.4, 4.0, 0.0], "bodies": {"box-1": [5.0, 4.0, 0.0]}}
    kappa = kb.inference(scenario_b, under, previous=B_START)
    assert kappa["bodies"]["box-2"]["class"] == "ConstraintOrientedMovableBody"
    assert kappa["bodies"]["box-1"]["class"] == "ConstraintOrientedMovableBody"
    plus_y = kappa["bodies"]["box-2"]["mregions"][2]
    assert plus_y["direction"] == "+y" and plus_y["reason"] == "occupied" and plus_y["by"] == "box-1"
    assert kappa["changes"] == [
        {"body": "box-1", "from": "FreelyMovableBody", "to": "ConstraintOrientedMovableBody",
         "activated": [], "deactivated": ["-y"]},
        {"body": "box-2", "from": "FreelyMovableBody", "to": "ConstraintOrientedMovableBody",
         "activated": [], "deactivated": ["+y"]}]
    # pushed on, 2 m further: both free again
    away = {"robot": [6.4, 4.0, 0.0], "bodies": {"box-1": [7.0, 4.0, 0.0]}}
    restored = kb.inference(scenario_b, away, previous=under)
    assert [(c["body"], c["to"], c["activated"]) for c in restored["changes"]] == [
        ("box-1", "FreelyMovableBody", ["-y"]), ("box-2", "FreelyMovableBody", ["+y"])]


def test_inference_without_previous_has_no_changes(kb, scenario_b):
    kappa = kb.inference(scenario_b, B_START)
    assert "changes" not in kappa and set(kappa["bodies"]) == {"box-1", "box-2"}
    assert kb.inference(scenario_b, B_START, previous=B_START)["changes"] == []


def test_box_1_freed_in_the_open_room(kb, scenario_a):
    # pushed along -y out of the channel into room 1
    state = {"robot": [1.5, 4.3, 0.0], "bodies": {"box-1": [1.5, 2.2, 0.0]}}
    kappa = kb.inference(scenario_a, state, previous={"robot": [1.5, 4.3, 0.0]})
    assert kappa["bodies"]["box-1"]["push_directions"] == ["+x", "-x", "+y", "-y"]
    assert kappa["changes"] == [{"body": "box-1", "from": "ConstraintOrientedMovableBody",
                                 "to": "FreelyMovableBody", "activated": ["+x", "-x"],
                                 "deactivated": []}]


# --- validity ---------------------------------------------------------------------------------


def test_push_from_an_active_mregion(kb, scenario_a):
    # below box-1, touching its -y face, in the mRegion for +y pushes
    assert kb.validity(scenario_a, {"robot": [1.5, 2.8, 0.0]}, ["box-1"]) == {"valid": True, "violations": []}


def test_push_from_a_corner_refused(kb, scenario_a):
    answer = kb.validity(scenario_a, {"robot": [1.06, 2.86, 0.0]}, ["box-1"])
    assert answer["valid"] is False
    assert [(v["body"], v["reason"]) for v in answer["violations"]] == [("box-1", "not-in-active-mregion")]


def test_push_from_a_walled_in_side_refused(kb, scenario_a):
    # beside box-1's -x face, in the channel: that mRegion is occupied by the channel wall
    answer = kb.validity(scenario_a, {"robot": [1.15, 3.5, 0.0]}, ["box-1"])
    assert answer["violations"][0]["reason"] == "not-in-active-mregion"
    # once box-1 is in the open room the same side may push it
    freed = {"robot": [1.05, 2.2, 0.0], "bodies": {"box-1": [1.5, 2.2, 0.0]}}
    assert kb.validity(scenario_a, freed, ["box-1"])["valid"] is True


def test_fixed_unknown_and_outside(kb, scenario_a):
    answer = kb.validity(scenario_a, {"robot": [-0.1, 5.0, 0.0]}, ["r3-side", "ghost"])
    assert answer["valid"] is False
    assert answer["violations"] == [
        {"body": "ghost", "reason": "unknown-body", "detail": "the scene has no body named ghost"},
        {"body": "r3-side", "reason": "fixed-body", "detail": "r3-side is a fixed body"},
        {"reason": "outside-workspace",
         "detail": "the robot's reference point (-0.1000, 5.0000) is outside the workspace"}]


# --- loading, bad input, data that looks like code ---------------------------------------------


def test_loading_again_is_free(kb):
    scene = load_scene(SCENES / "scenario-a.yaml")
    first = kb.load(scene)
    before = kb.query_count
    assert kb.load(scene) == first == scene_id_of(scene)
    assert kb.query_count == before
    assert first.startswith("scenario-a-")


def test_edited_scene_gets_its_own_id(kb, scenario_b):
    doc = load_scene(SCENES / "scenario-b.yaml").to_dict()
    doc["bodies"][1]["mass"] = 100.0
    heavy = kb.load(scene_from_dict(doc))
    assert heavy != scenario_b
    assert kb.evaluate(heavy)["bodies"]["box-2"].get("immovable") is True
    assert "immovable" not in kb.evaluate(scenario_b)["bodies"]["box-2"]


def test_unknown_scene_id(kb):
    with pytest.raises(BadInput) as err:
        kb.evaluate("no-such-scene")
    assert err.value.where == "scene_id"


def test_unknown_proposition_named_with_position(kb, scenario_a):
    with pytest.raises(FormulaError) as err:
        kb.evaluate(scenario_a, "F p1 & F p9")
    assert err.value.position == 9 and "p9" in str(err.value)


@pytest.mark.parametrize("formula", ["F (p1 &", "G F p1", "p1), halt, (true"])
def test_bad_formulas(kb, scenario_a, formula):
    with pytest.raises(FormulaError):
        kb.evaluate(scenario_a, formula)
    assert kb.evaluate(scenario_a)["feasible"] is True  # the engine is still there


@pytest.mark.parametrize("state, where", [
    ({"bodies": {}}, "state.robot"),
    ({"robot": [1, "x", 0]}, "state.robot[1]"),
    ({"robot": [1, float("nan"), 0]}, "state.robot[1]"),
    ({"robot": [1, 2, 0], "bodies": {"box-9": [1, 2, 0]}}, "state.bodies"),
    ({"robot": [1, 2, 0], "bodies": {"box-1": [1, 2]}}, "state.bodies.box-1"),
    ({"robot": [1, 2, 0], "speed": 3}, "state.speed"),
    ([1, 2, 0], "state"),
])
def test_bad_states(kb, scenario_a, state, where):
    with pytest.raises(BadInput) as err:
        kb.inference(scenario_a, state)
    assert err.value.where == where


def test_bad_contacts(kb, scenario_a):
    with pytest.raises(BadInput) as err:
        kb.validity(scenario_a, {"robot": [5, 5, 0]}, "box-1")
    assert err.value.where == "contacts"
    with pytest.raises(BadInput) as err:
        kb.validity(scenario_a, {"robot": [5, 5, 0]}, ["box-1", 7])
    assert err.value.where == "contacts[1]"


def test_names_that_look_like_code_are_data(kb, scenario_a):
    evil = "p1), halt, (true"
    answer = kb.validity(scenario_a, {"robot": [5, 5, 0]}, [evil, "'; halt. '"])
    assert sorted(v["body"] for v in answer["violations"]) == sorted([evil, "'; halt. '"])
    assert all(v["reason"] == "unknown-body" for v in answer["violations"])
    with pytest.raises(BadInput):
        kb.inference(scenario_a, {"robot": [5, 5, 0], "bodies": {evil: [1, 1, 0]}})
    assert kb.evaluate(scenario_a)["simplified"] == "F (p1 & F (p2 & F p4))"


# --- the separating-axis test against shapely --------------------------------------------------

coordinate = st.floats(-2, 2, allow_nan=False)
rectangle = st.builds(lambda x, y, w, h, yaw: BoxShape((x, y), (w, h), 1.0, yaw),
                      coordinate, coordinate, st.floats(0.05, 2), st.floats(0.05, 2),
                      st.floats(-3.2, 3.2, allow_nan=False)
                      | st.sampled_from([0.0, math.pi / 2, -math.pi, 3 * math.pi / 2]))  # axis-aligned too


def corners(shape: BoxShape) -> list:
    return [list(p) for p in shape.footprint().exterior.coords[:4]]


@settings(max_examples=200, deadline=None)
@given(rectangle, rectangle)
def test_separating_axes_agree_with_shapely(a, b):
    pa, pb = Polygon(corners(a)), Polygon(corners(b))
    overlap = get_engine().once("mregions", "rectangles_overlap", corners(a), corners(b)) is not None
    if pa.intersection(pb).area > 1e-3:
        assert overlap
    elif pa.distance(pb) > 1e-3:
        assert not overlap


def test_validity_batch_answers_each_check_as_validity():
    kb = LocalKnowledgeBase()
    scene = load_scene(SCENES / "scenario-a.yaml")
    sid = kb.load(scene)
    checks = [({"robot": [1.5, 4.2, 0.0]}, ["box-1"]),   # beside box-1's +y face: allowed
              ({"robot": [2.0, 3.5, 0.0]}, ["box-1"]),   # its walled-in side: refused
              ({"robot": [5.0, 5.0, 0.0]}, [])]
    batch = kb.validity_batch(sid, checks)
    assert batch == [kb.validity(sid, state, contacts) for state, contacts in checks]
    assert [answer["valid"] for answer in batch] == [True, False, True]
    with pytest.raises(BadInput) as err:
        kb.validity_batch(sid, [({"robot": [5.0, 5.0, 0.0]}, []), ({"robot": [5.0, 5.0, 0.0]}, "box-1")])
    assert err.value.where == "checks[1].contacts"


def test_answer_rows_read_by_their_fields_are_the_kappa_terms(kb, scenario_a):
    """answers:row_fields/3 is the one definition of the rows: read through it by kb.local, the
    JSON answer says what the rule base's κ term says, field by field, for every body."""
    engine = get_engine()
    (state,) = engine.once("inference", "initial_state", scenario_a, Var())
    (terms,) = engine.once("inference", "kappa", scenario_a, state, Var())
    robot = list(state.args[0].args)
    poses = {p.args[0]: list(p.args[1:]) for p in state.args[1]}
    answer = kb.inference(scenario_a, {"robot": robot, "bodies": poses})["bodies"]
    assert list(answer) == [t.args[0] for t in terms]
    for name, cls, kind, directions, mregions in (t.args for t in terms):
        entry = answer[name]
        assert (entry["class"], entry["push_directions"]) == (cls, directions)
        assert entry.get("immovable", False) == (kind == "immovable")
        assert entry.get("jammed", False) == (kind == "jammed")
        assert len(entry["mregions"]) == len(mregions)
        for json_mregion, (direction, reason, by, corners, push, contact) in zip(entry["mregions"],
                                                                                 (m.args for m in mregions)):
            travel, stopped_by, useful, chain, force = push.args
            assert json_mregion["direction"] == direction
            assert json_mregion.get("reason", "none") == reason
            assert json_mregion.get("by", "none") == by
            assert json_mregion["polygon"] == [list(c) for c in zip(corners[::2], corners[1::2])]
            assert json_mregion["travel"] == travel
            assert json_mregion["stopped_by"] == (None if stopped_by == "workspace_edge"
                                                  else stopped_by.args[0])
            assert json_mregion["useful"] == (useful == "true")
            assert (json_mregion["chain"], json_mregion["force"]) == (list(chain), force)
            assert json_mregion["contact"] == (contact == "true")


# --- the rules' boundaries: a test on each side of each ------------------------------------------


def test_a_body_needing_exactly_the_robots_force_is_movable(kb):
    """classification: a body is immovable when its friction force μ·m·g is *more* than the
    robot's force; at 0.5 · 2 kg · 10 m/s² = 10 N against a 10 N robot it is still movable."""
    def kind(mass):
        scene = scene_from_dict({**room_scene("force", [box("crate", (1, 3), (0.4, 0.4), mass=mass)]).to_dict(),
                                 "gravity": 10.0})
        (newtons,) = get_engine().once("classification", "friction_force", kb.load(scene), "crate", Var())
        return newtons, kb.evaluate(kb.load(scene), "F p1")["bodies"]["crate"].get("immovable", False)

    assert kind(2.0) == (10.0, False)
    assert kind(2.000001) == (pytest.approx(10.00001), True)
    assert kind(1.999999) == (pytest.approx(9.99999), False)


def gap_scene(name, gap):
    """A wall (x 1.9 to 2.1) and a 0.4 m box `gap` metres to its right: the box's +x mRegion,
    beside its -x face and as deep as the robot is wide (0.4 m), reaches 0.4 - gap into the wall."""
    return room_scene(name, [box("wall", (2.0, 2.0), (0.2, 2.0), movable=False),
                             box("crate", (2.1 + gap + 0.2, 2.0), (0.4, 0.4))])


@pytest.mark.parametrize("gap, reason", [(0.396, None), (0.394, "occupied")])
def test_an_mregion_is_occupied_when_the_robot_does_not_fit_by_more_than_the_slop(kb, gap, reason):
    """mregions: the robot (0.4 m across) fits between a box and a wall 0.396 m apart (the 4 mm
    it lacks are within the contact slop of 5 mm), not between ones 0.394 m apart."""
    entry = mregion_of(kb.evaluate(kb.load(gap_scene(f"gap-{int(gap * 1000)}", gap)), "F p1"), "crate", "+x")
    assert entry.get("reason") == reason and entry["active"] is (reason is None)
    assert entry.get("by") == (None if reason is None else "wall")


@pytest.mark.parametrize("protrusion, reason", [(0.004, None), (0.006, "outside-workspace")])
def test_an_mregion_past_the_workspace_edge_by_more_than_the_slop_is_outside(kb, protrusion, reason):
    """mregions: a box whose -x mRegion (beside its +x face, 0.4 m deep) reaches 4 mm past the
    workspace's edge at x = 6 keeps it; 6 mm past, the mRegion is outside the workspace."""
    scene = room_scene(f"edge-{int(protrusion * 1000)}",
                       [box("crate", (6.0 + protrusion - 0.4 - 0.2, 1.0), (0.4, 0.4))])
    entry = mregion_of(kb.evaluate(kb.load(scene), "F p1"), "crate", "-x")
    assert entry.get("reason") == reason and entry["active"] is (reason is None)


@pytest.mark.parametrize("width, reasons", [(0.41, {}), (0.39, {"p1": "too-narrow"})])
def test_a_door_just_wider_than_the_robot_lets_it_through(kb, width, reasons):
    """accessibility (kb.geometry): the robot is 0.4 m across; a door 1 cm wider lets it reach
    p1, one 1 cm narrower does not."""
    assert nonvalid(kb, room_scene(f"door-{int(width * 100)}", door(width)))[0] == reasons
