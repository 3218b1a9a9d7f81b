"""The rules get a scene's facts as one term (kb/local.py, scene_kb:assert_scene/2) instead of
reading them from the scene's OWL: the two must give the same facts, for every kind of scene
(the paper's, generated ones, turned and push-axis-limited bodies, names that collide in OWL)."""

import pytest

from kb.engine import Compound, PString, Var, get_engine
from kb.formulation import SCENES_BASE
from kb.local import LocalKnowledgeBase, scene_id_of
from kb.ntriples_writer import scene_to_ntriples
from kb.paths import SCENES
from kb.scene import scene_from_dict
from kb.scene_files import load_scene
from planner_backend.bench.scenegen import family_scene, rooms_scene

#: The fact tables of scene_kb, by name and arity (the scene's id their first argument).
FACTS = [("workspace", 5), ("robot_radius", 2), ("robot_max_force", 2), ("robot_start", 4),
         ("gravity", 2), ("body", 3), ("body_size", 4), ("body_scene_pose", 5), ("body_mass", 3),
         ("body_friction", 3), ("body_push_axis", 3), ("region", 2)]


def colliding_names_scene():
    """Bodies named like the scene's own individuals and like a region, a turned body that may
    be pushed along x only, a start yaw and a gravity of its own."""
    box = lambda name, movable, cx, cy, **kw: {"name": name, "movable": movable,
                                                "box": {"center": [cx, cy], "size": [0.4, 0.4], **kw.pop("box", {})},
                                                **({"mass": 2.0, "friction": 0.3} if movable else {}), **kw}
    return scene_from_dict({
        "name": "collisions", "workspace": [0, 0, 8, 6], "gravity": 3.71,
        "robot": {"model": "sphere", "radius": 0.2, "start": [0.5, 0.5, 0.7], "max_force": 12.5, "max_speed": 1.0},
        "bodies": [box("robot", False, 2, 2), box("scene", True, 4, 2), box("p1", True, 6, 2, push_axes=["x"]),
                   box("turned", True, 4, 4, box={"yaw": 0.6})],
        "regions": [{"name": "p1", "polygon": [[6, 4], [7, 4], [7, 5], [6, 5]]},
                    {"name": "task", "polygon": [[1, 4], [2, 4], [2, 5], [1, 5]]}],
        "formula": "F p1 & F task"})


SCENE_CASES = {
    "scenario-a": lambda: load_scene(SCENES / "scenario-a.yaml"),
    "scenario-b": lambda: load_scene(SCENES / "scenario-b.yaml"),
    "rooms-4": lambda: scene_from_dict(rooms_scene(4)),
    "turned-1": lambda: scene_from_dict(family_scene("turned", 1)),
    "series-2": lambda: scene_from_dict(family_scene("series", 2)),
    "collisions": colliding_names_scene,
}


def graph_triples(scene_id: str) -> int | None:
    """The number of triples in the scene's graph of the semweb store; None without a graph."""
    found = get_engine().once("rdf_db", "rdf_graph_property", scene_id, Compound("triples", Var()))
    return None if found is None else found[0]


def facts(scene_id: str) -> dict:
    engine = get_engine()
    return {name: engine.all("scene_kb", name, scene_id, *[Var() for _ in range(arity - 1)])
            for name, arity in FACTS}


@pytest.mark.parametrize("case", SCENE_CASES)
def test_facts_handed_over_are_those_of_the_scenes_owl(case):
    # a name of its own: loaded for the first time here, not with the graph another test added
    scene = scene_from_dict(dict(SCENE_CASES[case]().to_dict(), name=f"facts-{case}"))
    kb = LocalKnowledgeBase()
    engine = get_engine()
    from_owl = f"from-owl-{case}"
    with kb.using(scene) as scene_id:
        assert graph_triples(scene_id) is None  # the rules took the facts without the triples
        handed = facts(scene_id)
    try:
        text = scene_to_ntriples(scene, f"{SCENES_BASE}loaded/check.owl")
        engine.once("scene_kb", "load_scene", from_owl, PString(text), "ntriples")
        read = facts(from_owl)
    finally:
        engine.once("scene_kb", "unload_scene", from_owl)
    assert handed == read
    assert [name for (name, _) in handed["body"]] == [b.name for b in scene.bodies]
    assert len(handed["region"]) == len(scene.regions) > 0


def test_a_scene_with_its_graph_answers_as_without():
    scene = colliding_names_scene()
    kb = LocalKnowledgeBase()
    with kb.using(scene) as scene_id:
        before = kb.evaluate(scene_id)
        kb.with_graph(scene_id)
        kb.with_graph(scene_id)  # once is enough: the second finds the graph there
        assert graph_triples(scene_id) == len(scene_to_ntriples(scene).splitlines())
        assert kb.evaluate(scene_id) == before
    assert scene_id_of(scene) == scene_id

