"""POST /v1/query as a KnowRob user writes it, over HTTP to a real `ontoplan serve`: KnowRob's read
terms (api/query_lang.pl), prefixed names in every argument, the DUL/SOMA alignment
(ontologies/ontoplan-dul.owl), the inferred classes of a state, and the refusals kept. The five
queries of api/README.md's "For KnowRob users" are run here as the README shows them."""

from __future__ import annotations

import pytest
import requests

from conftest import ServerProcess
from kb.paths import ROOT

PROBLEM = "application/problem+json"
OP = "http://www.ontoplan.org/ontology/ontoplan.owl#"
DUL = "http://www.ontologydesignpatterns.org/ont/dul/DUL.owl#"
SOMA = "http://www.ease-crc.org/ont/SOMA.owl#"
MOVED = "state(robot(5.0, 5.0, 0.0), [pose('box-2', 5.0, 3.0, 0.0)])"

#: api/README.md's five queries and the answers they get on scenario A: as the README shows them.
README_QUERIES = [
    "rdf(S, rdf:type, op:'FixedBody')",
    "instance_of(B, dul:'PhysicalObject')",
    f"instance_of(B, op:'FreelyMovableBody') during {MOVED}",
    "holds(S, dul:isSettingFor, R), instance_of(R, op:'PropositionalRegion')",
    "subclass_of(C, op:'MovableBody'), rdf_global_id(op:Name, C)",
]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """A service of this module's own: its store holds the graphs of this module's scenes only,
    which the answers below count."""
    with ServerProcess(tmp_path_factory.mktemp("serve-knowrob")) as proc:
        yield proc


@pytest.fixture(scope="module")
def stored(server, scene_doc):
    r = requests.put(f"{server.url}/v1/scenes/scenario-a", json=scene_doc, headers=server.headers, timeout=30)
    assert r.status_code == 201, r.text
    return "scenario-a"


def ask(server, goal, scene=None, status=200, **more):
    body = {"goal": goal, "limit": 1000, **({"scene_id": scene} if scene else {}), **more}
    r = requests.post(f"{server.url}/v1/query", json=body, timeout=30)
    assert r.status_code == status, r.text
    if status != 200:
        assert r.headers["Content-Type"].startswith(PROBLEM)
        return r.json()
    answer = r.json()
    assert answer["more"] is False
    return answer["answers"]


def name(iri):
    """An individual's name: the fragment of its IRI."""
    return iri.rsplit("#", 1)[1]


def names(iris):
    return sorted(name(iri) for iri in iris)


def test_the_readme_queries_answer_as_it_shows(server, stored, scene_doc):
    readme = (ROOT / "api" / "README.md").read_text(encoding="utf-8")
    assert [q for q in README_QUERIES if q not in readme] == []
    fixed, physical, freed, regions, classes = (ask(server, q, stored) for q in README_QUERIES)
    bodies = {b["name"]: b for b in scene_doc["bodies"]}
    assert names(a["S"] for a in fixed) == sorted(n for n, b in bodies.items() if not b["movable"])
    assert names(a["B"] for a in physical) == sorted([*bodies, "robot"])
    assert names(a["B"] for a in freed) == ["box-2"]
    assert names(a["R"] for a in regions) == sorted(r["name"] for r in scene_doc["regions"])
    assert {a["S"] for a in regions} == {regions[0]["S"]} and regions[0]["S"].endswith("#scene")
    assert sorted((a["Name"], a["C"]) for a in classes) == [
        ("ConstraintOrientedMovableBody", OP + "ConstraintOrientedMovableBody"),
        ("FreelyMovableBody", OP + "FreelyMovableBody")]


def test_instance_of_answers_every_body_a_physical_object(server, stored, scene_doc):
    """Asked body by body, by the IRI of each of the rules' bodies; in a state too."""
    answers = ask(server, "body(Scene, Name, _), atom_concat('#', Name, Fragment), "
                          "once(( instance_of(B, dul:'PhysicalObject'), sub_atom(B, _, _, 0, Fragment) ))", stored)
    assert sorted(a["Name"] for a in answers) == sorted(b["name"] for b in scene_doc["bodies"])
    moved = ask(server, f"(instance_of(B, op:'MovableBody'), instance_of(B, dul:'PhysicalObject')) during {MOVED}",
                stored)
    assert names(a["B"] for a in moved) == ["box-1", "box-2", "box-3"]


def test_triple_with_rdfs_entailment_and_knowrob_modifiers(server, stored):
    up = ask(server, "triple(op:'FreelyMovableBody', transitive(rdfs:subClassOf), C)")
    assert [a["C"] for a in up] == [OP + "MovableBody", OP + "RigidBody", DUL + "PhysicalObject",
                                    DUL + "Object", DUL + "Entity"]
    direct = ask(server, "triple(op:'FreelyMovableBody', rdfs:subClassOf, C)")
    assert [a["C"] for a in direct] == [OP + "MovableBody"]
    # a property matches its sub-properties: the scene is the setting of every body
    setting = ask(server, "triple(S, dul:isSettingFor, B), instance_of(B, op:'RigidBody')", stored)
    assert len(setting) == 16
    parents = ask(server, "triple(S, include_parents(P), O), sub_atom(S, _, _, 0, '#box-1'), "
                          "rdf_global_id(op:'AxisY', O)", stored)
    assert sorted(a["P"] for a in parents) == sorted([OP + "allowsPushAxis", DUL + "hasRegion", DUL + "associatedWith"])


def test_holds_compares_values(server, stored):
    masses = ask(server, "holds(B, op:mass, M)", stored)
    assert sorted((name(a["B"]), a["M"]) for a in masses) == [
        ("box-1", 1.0), ("box-2", 1.0), ("box-3", 1.0), ("robot", 1.0)]
    assert ask(server, "holds(B, op:mass, >(1.0))", stored) == []
    radius = ask(server, "holds(B, op:radius, >=(0.1) -> R)", stored)
    assert names(a["B"] for a in radius) == ["robot"] and radius[0]["R"] >= 0.1
    assert names(a["S"] for a in ask(server, "holds(S, op:sceneName, 'scenario-a')", stored)) == ["scene"]


def test_instance_subclass_subproperty_and_is_a(server, stored):
    assert ask(server, "instance_of(B, op:'FreelyMovableBody')", stored) == []  # inferred: needs a state
    robot = ask(server, "instance_of(R, soma:'ArtificialAgent'), instance_of(R, dul:'Agent')", stored)
    assert names(a["R"] for a in robot) == ["robot"]
    assert [a["S"] for a in ask(server, "subclass_of(op:'Robot', S)")] == [SOMA + "ArtificialAgent"]
    assert [a["S"] for a in ask(server, "subproperty_of(op:hasBody, S)")] == [DUL + "isSettingFor"]
    assert ask(server, "subproperty_of(op:mass, dul:hasDataValue), subclass_of(op:'Workspace', dul:'Region')") == [{}]
    types = ask(server, "is_a(op:'PlusX', T)")
    assert sorted(a["T"] for a in types) == sorted([OP + "PushDirection", "http://www.w3.org/2002/07/owl#NamedIndividual"])
    assert ask(server, "is_a(op:'FixedBody', dul:'PhysicalObject'), is_a(op:hasRobot, dul:associatedWith)") == [{}]
    body = ask(server, "is_a(X, T)", status=422)
    assert body["field"] == "goal" and "instantiated" in body["detail"]


def test_during_a_state_infers_its_classes(server, stored):
    start = ask(server, "initial_state(Scene, S0), instance_of(B, op:'ConstraintOrientedMovableBody') during S0", stored)
    assert names(a["B"] for a in start) == ["box-1", "box-2", "box-3"]
    moved = ask(server, f"instance_of(B, op:'ConstraintOrientedMovableBody') during {MOVED}", stored)
    assert names(a["B"] for a in moved) == ["box-1", "box-3"]
    both = ask(server, f"(instance_of(B, op:'FreelyMovableBody'), instance_of(B, op:'MovableBody')) during {MOVED}", stored)
    assert names(a["B"] for a in both) == ["box-2"]
    # the classes of the state hold within `during` only, also on the next query
    assert ask(server, "instance_of(B, op:'FreelyMovableBody')", stored) == []
    bad = ask(server, "instance_of(B, C) during state(robot(1, 2), [])", stored, status=422)
    assert "state(robot(X, Y, Yaw)" in bad["detail"]


def test_prefixes_and_rdf_global_id(server, stored):
    assert ask(server, "rdf_global_id(op:'Robot', I)") == [{"I": OP + "Robot"}]
    assert ask(server, f"rdf_global_id(P:L, '{DUL}PhysicalObject')") == [{"P": "dul", "L": "PhysicalObject"}]
    reach = ask(server, "rdf_reachable(op:'SphereRobot', rdfs:subClassOf, dul:'PhysicalAgent'), "
                        "rdf_has(op:'PlusX', dul:associatedWith, op:'AxisX')")
    assert reach == [{}]
    unknown = ask(server, "instance_of(B, nope:'Thing')", stored, status=422)
    assert "nope" in unknown["detail"] and unknown["field"] == "goal"
    assert "nope" in ask(server, "rdf(S, nope:p, O)", status=422)["detail"]


def test_predicates_lists_the_terms(server):
    listed = {(p["name"], p["arity"]) for p in
              requests.get(f"{server.url}/v1/query/predicates", timeout=10).json()["predicates"]}
    assert {("triple", 3), ("holds", 3), ("instance_of", 2), ("subclass_of", 2), ("subproperty_of", 2),
            ("is_a", 2), ("during", 2), ("rdf_global_id", 2)} <= listed


@pytest.mark.parametrize("goal, culprit", [
    ("tell(f)", "tell/1"), ("kb_project(instance_of(a, b))", "kb_project/1"),
    ("rdf_assert(a, b, c)", "rdf_assert/3"), ("assert(instance_of(a, b))", "assert/1"),
    (f"shell(ls) during {MOVED}", "shell/1"),
    (f"(instance_of(B, C), retract(x)) during {MOVED}", "retract/1"),
    ("member(G, [shell(ls)]), (call(G) during state(robot(0, 0, 0), []))", "G"),
    ("query_lang:during(shell(ls), S)", "query_lang:(shell(ls)duringS)"),
])
def test_writes_and_escapes_are_refused(server, goal, culprit):
    body = ask(server, goal, status=403)
    assert body["predicate"].replace(" ", "") == culprit and body["field"] == "goal"
