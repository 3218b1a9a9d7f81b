"""What makes large scenes cheap gives the answers the straightforward way gave: region
reachability from nearby obstacles (kb/geometry.py) against shapely on the whole free space, the
footprint index of mregions.pl against the plain list, the N-Triples load against the RDF/XML
one; and the least recently used scenes are unloaded without losing an answer."""

import math

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from shapely.geometry import Point, box
from shapely.ops import unary_union

from kb import local
from kb.engine import Compound, PString, Var, get_engine
from kb.errors import BadInput
from kb.ntriples_writer import scene_to_ntriples
from kb.rdfxml_writer import scene_to_owl
from kb.geometry import region_access
from kb.local import LocalKnowledgeBase, scene_id_of
from kb.paths import SCENES
from kb.scene import scene_from_dict
from kb.scene_files import load_scene


def reachable(space, start, region) -> bool:
    """The plain way: the part of `space` holding `start` has area in `region`."""
    if space.is_empty:
        return False
    part = next((p for p in getattr(space, "geoms", [space]) if p.distance(start) <= 1e-9), None)
    return part is not None and part.intersection(region).area > 1e-12


def plain_access(scene, immovable):
    workspace, r, start = box(*scene.workspace), scene.robot.radius, Point(scene.robot.start[:2])
    fixed = [b.box.footprint() for b in scene.bodies if not b.movable]
    heavy = [scene.body(n).box.footprint() for n in immovable]
    x0, y0, x1, y1 = scene.workspace
    discs = box(x0 + r, y0 + r, x1 - r, y1 - r) if min(x1 - x0, y1 - y0) > 2 * r else box(0, 0, 0, 0)
    spaces = [workspace.difference(unary_union(fixed)), workspace.difference(unary_union(fixed + heavy)),
              discs.difference(unary_union([f.buffer(r) for f in fixed])),
              discs.difference(unary_union([f.buffer(r) for f in fixed + heavy]))]
    return [(reg.name, reg.shape.intersection(workspace).area > 1e-12,
             *(reachable(space, start, reg.shape) for space in spaces)) for reg in scene.regions]


coordinate = st.floats(0, 6, allow_nan=False).map(lambda v: round(v, 2))


@st.composite
def scenes(draw):
    bodies = []
    for i in range(draw(st.integers(0, 14))):
        movable = draw(st.booleans())
        body = {"name": f"b{i}", "movable": movable,
                "box": {"center": [draw(coordinate), draw(coordinate)],
                        "size": [draw(st.sampled_from([0.2, 0.5, 1.0, 3.0])), draw(st.sampled_from([0.2, 1.0, 2.5]))],
                        "yaw": draw(st.sampled_from([0.0, 0.0, 0.7, math.pi / 2]))}}
        if movable:
            body.update(mass=draw(st.sampled_from([1.0, 100.0])), friction=0.5)
        bodies.append(body)
    regions = []
    for i in range(draw(st.integers(1, 5))):
        x, y, w = draw(coordinate) - 0.5, draw(coordinate) - 0.5, draw(st.sampled_from([0.3, 0.8, 1.5]))
        regions.append({"name": f"p{i}", "polygon": [[x, y], [x + w, y], [x + w, y + w], [x, y + w]]})
    doc = {"name": "drawn", "workspace": [0, 0, 6, 6], "bodies": bodies, "regions": regions,
           "robot": {"model": "sphere", "radius": draw(st.sampled_from([0.05, 0.2, 0.45])),
                     "start": [draw(coordinate), draw(coordinate), 0.0], "max_force": 10.0, "max_speed": 1.0}}
    try:
        return scene_from_dict(doc)
    except BadInput:
        return None


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_region_access_equals_shapely_on_the_whole_free_space(scene):
    if scene is None:
        return
    immovable = [b.name for b in scene.bodies if b.movable and b.mass == 100.0]
    found = [(f.region, f.inside, f.point_fixed, f.point_all, f.disc_fixed, f.disc_all)
             for f in region_access(scene, immovable)]
    assert found == plain_access(scene, immovable)


def many_bodies_scene(n=150):
    """Boxes on a grid, every third movable, some touching, some turned: more than the 64
    footprints from which mregions.pl indexes them."""
    bodies = []
    for i in range(n):
        x, y = 0.6 + (i % 15) * 0.62, 0.6 + (i // 15) * 0.9
        body = {"name": f"b{i}", "movable": i % 3 == 0,
                "box": {"center": [x, y], "size": [0.6, 0.4], "yaw": 0.5 if i % 7 == 0 else 0.0}}
        if i % 3 == 0:
            body.update(mass=1.0, friction=0.5)
        bodies.append(body)
    return scene_from_dict({"name": "many", "workspace": [0, 0, 10, 10], "bodies": bodies,
                            "robot": {"model": "sphere", "radius": 0.1, "start": [9.9, 9.9, 0.0],
                                      "max_force": 10.0, "max_speed": 1.0},
                            "regions": [{"name": "p1", "polygon": [[9, 9], [9.5, 9], [9.5, 9.5]]}]})


def test_the_footprint_index_gives_the_mregions_of_the_plain_list():
    kb = LocalKnowledgeBase()
    scene = many_bodies_scene()
    sid = kb.load(scene)
    state = Compound("state", Compound("robot", 9.9, 9.9, 0.0), [Compound("pose", "b0", 0.9, 0.7, 0.2)])
    engine = get_engine()
    (kappa,) = engine.once("inference", "kappa", sid, state, Var())  # indexed: 150 footprints
    (footprints,) = engine.once("mregions", "footprints", sid, state, Var())
    (indexed,) = engine.once("mregions", "indexed_footprints", footprints, Var())
    assert isinstance(indexed, Compound) and indexed.name == "indexed"
    movable = [b for b in kappa if b.args[2] == "movable"]  # the jammed ones have no mRegions
    kinds = [kind for _, kind in engine.all("classification", "body_kind", sid, Var(), Var())]
    assert len(movable) == kinds.count("movable") > 0 and kinds.count("movable") + kinds.count("jammed") == 50
    occupied = 0
    for body in movable:
        (plain,) = engine.once("mregions", "body_mregions", sid, footprints, body.args[0], Var())
        expected = [(m.args[0], m.args[3], m.args[4]) for m in plain]  # direction, reason, by
        assert [(m.args[0], m.args[1], m.args[2]) for m in body.args[4]] == expected
        occupied += sum(reason == "occupied" for _, reason, _ in expected)
    assert occupied > 20  # the grid's neighbours were found, not just an empty list


def triples(graph: str) -> set:
    return set(get_engine().all("rdf_db", "rdf", Var(), Var(), Var(), graph))


def test_pushes_searched_in_stretches_travel_as_far_as_the_whole_sweep():
    """push_travel looks at the obstacle index stretch by stretch; with the obstacles in a single
    cell its first stretch is the whole sweep to the workspace edge, the plain search."""
    kb = LocalKnowledgeBase()
    sid = kb.load(many_bodies_scene())
    engine = get_engine()
    workspace = Compound("bbox", 0, 0, 10, 10)
    (index,) = engine.once("classification", "travel_obstacles", sid, Var())
    (obstacles,) = engine.once("push_effects", "indexed_obstacles", index, workspace, Var())
    (plain,) = engine.once("push_effects", "obstacle_index", obstacles, Compound("bbox", 0, 0, 1e7, 1e7), Var())
    (footprints,) = engine.once("mregions", "footprints", sid, Compound("state", Compound("robot", 9.9, 9.9, 0.0), []), Var())
    kinds = dict(engine.all("classification", "body_kind", sid, Var(), Var()))
    stopped = set()
    for fp in footprints:
        if kinds[fp.args[0]] != "movable":
            continue
        for d in ("+x", "-x", "+y", "-y"):
            fast = engine.once("push_effects", "push_travel", fp, d, index, workspace, Var(), Var())
            slow = engine.once("push_effects", "push_travel", fp, d, plain, workspace, Var(), Var())
            assert fast == slow, (fp.args[0], d)
            stopped.add(str(fast[1]) == "workspace_edge")
    assert stopped == {True, False}  # both ways a push ends are among them


def test_the_n_triples_load_holds_the_triples_of_the_rdf_xml():
    scene = load_scene(SCENES / "scenario-a.yaml")
    engine = get_engine()
    engine.once("scene_kb", "load_scene", "as-xml", PString(scene_to_owl(scene)))
    engine.once("scene_kb", "load_scene", "as-nt", PString(scene_to_ntriples(scene)), "ntriples")
    try:
        assert triples("as-xml") == triples("as-nt") and len(triples("as-nt")) > 200
    finally:
        for graph in ("as-xml", "as-nt"):
            engine.once("scene_kb", "unload_scene", graph)


def loaded_in_the_rule_base() -> set:
    return {sid for (sid, _) in get_engine().all("scene_kb", "scene_loaded", Var(), Var())}


def own_tables(monkeypatch, kept: int) -> None:
    """A table of loaded scenes of the test's own, `kept` at most: the session's scenes stay."""
    for name, table in (("_SCENES", local.OrderedDict()), ("_UNLOADED", local.OrderedDict()),
                        ("_IN_USE", local.Counter()), ("_SLOTS", {}), ("SCENES_KEPT", kept)):
        monkeypatch.setattr(local, name, table)


def test_least_recently_used_scenes_are_unloaded_and_loaded_again_when_asked(monkeypatch):
    own_tables(monkeypatch, 3)
    kb = LocalKnowledgeBase()
    base = load_scene(SCENES / "scenario-a.yaml").to_dict()
    scenes = [scene_from_dict(dict(base, name=f"lru-{i}")) for i in range(6)]
    try:
        with kb.using(scenes[0]) as held:
            ids = [kb.load(s) for s in scenes[1:]]
            loaded = loaded_in_the_rule_base()
            assert held in loaded  # in use: never unloaded
            assert set(ids) & loaded == set(ids[-2:])  # the least recently used are gone
        answer = kb.evaluate(ids[0])  # unloaded, and asked about again: loaded again
        assert answer["simplified"] == "F (p1 & F (p2 & F p4))" and ids[0] in loaded_in_the_rule_base()
        with pytest.raises(BadInput):
            kb.evaluate("never-loaded-0123456789")
    finally:
        for scene in scenes:
            get_engine().once("scene_kb", "unload_scene", scene_id_of(scene))


def test_scenes_of_new_names_leave_no_new_iris_in_the_triple_store(monkeypatch):
    """The triple store keeps an entry for every IRI it held; the rule base's copies of scenes
    name their individuals by slot, so a service loading ever new scenes does not grow."""
    own_tables(monkeypatch, 2)
    kb = LocalKnowledgeBase()
    base = load_scene(SCENES / "scenario-a.yaml").to_dict()
    engine = get_engine()

    def resources() -> int:
        (count,) = engine.once("rdf_db", "rdf_statistics", Compound("resources", Var()))
        return count

    scenes = [scene_from_dict(dict(base, name=f"slot-{i}")) for i in range(12)]

    def with_graph(scene) -> str:  # each scene's triples in the store, as a query puts them
        with kb.using(scene) as scene_id:
            kb.with_graph(scene_id)
        return scene_id

    try:
        for scene in scenes[:3]:
            kb.evaluate(with_graph(scene))
        before = resources()
        for scene in scenes[3:]:
            assert kb.evaluate(with_graph(scene))["simplified"] == "F (p1 & F (p2 & F p4))"
        # two kept, and the one being loaded before the least recently used goes
        assert resources() == before and len(local._SLOTS) == 2 and set(local._SLOTS.values()) <= {0, 1, 2}
    finally:
        for scene in scenes:
            engine.once("scene_kb", "unload_scene", scene_id_of(scene))


def test_a_free_standing_wall_closed_by_an_immovable_box_encloses_its_pocket():
    """A U of walls standing free (an island of the free space) leaves its pocket reachable;
    a box too heavy to push across its mouth closes it: the island joins the obstacles."""
    wall = lambda name, cx, cy, sx, sy: {"name": name, "movable": False, "box": {"center": [cx, cy], "size": [sx, sy]}}
    scene = scene_from_dict({
        "name": "pocket", "workspace": [0, 0, 10, 10],
        "robot": {"model": "sphere", "radius": 0.2, "start": [1.0, 1.0, 0.0], "max_force": 10.0, "max_speed": 1.0},
        "bodies": [wall("left", 3.1, 4.5, 0.2, 3.0), wall("right", 5.9, 4.5, 0.2, 3.0), wall("bottom", 4.5, 3.1, 3.0, 0.2),
                   {"name": "lid", "movable": True, "mass": 100.0, "friction": 0.5,
                    "box": {"center": [4.5, 6.1], "size": [3.0, 0.2]}}],
        "regions": [{"name": "p1", "polygon": [[4, 4], [5, 4], [5, 5], [4, 5]]},
                    {"name": "p2", "polygon": [[8, 8], [9, 8], [9, 9], [8, 9]]}]})
    found = [(f.region, f.inside, f.point_fixed, f.point_all, f.disc_fixed, f.disc_all)
             for f in region_access(scene, ["lid"])]
    assert found == plain_access(scene, ["lid"])
    assert found[0] == ("p1", True, True, False, True, False) and found[1][2:] == (True,) * 4
