"""OntologyFormulation: scene <-> OWL (RDF/XML), exact round trip, Protégé-style files and edits,
every malformed file named, and `ontoplan formulate`."""

import dataclasses
import json

import pytest
from rdflib import Graph, Literal, Namespace, URIRef
from rdflib.compare import isomorphic

from kb.errors import BadInput, OntologyError, SceneError
from kb.formulation import ONTOLOGY_IRI, OWL, scene_iri, triples
from kb.owl_reader import scene_from_owl
from kb.paths import ROOT, SCENES
from kb.protege_files import write_owl
from kb.rdfxml_writer import scene_to_owl
from kb.scene import scene_from_dict
from kb.scene_files import load_scene
from kb.wkt import parse_polygon_wkt, polygon_wkt
from ontoplan.cli import main

OP = Namespace("http://www.ontoplan.org/ontology/ontoplan.owl#")
XSD = Namespace("http://www.w3.org/2001/XMLSchema#")
RDF_TYPE = URIRef("http://www.w3.org/1999/02/22-rdf-syntax-ns#type")
SCENE_FILES = sorted(SCENES.glob("*.yaml"))


@pytest.fixture(params=[p.name for p in SCENE_FILES])
def scene(request):
    return load_scene(SCENES / request.param)


def scene_to_graph(scene) -> Graph:
    """The scene's triples (kb.formulation.triples) as an rdflib Graph: what the writers' texts
    are compared with."""
    g = Graph()
    for prefix, namespace in (("op", OP), ("owl", Namespace(OWL)), ("xsd", XSD)):
        g.bind(prefix, namespace)
    for s, p, o in triples(scene):
        obj = URIRef(o[1]) if o[0] == "iri" else (Literal(o[1], datatype=URIRef(o[2])) if o[2]
                                                  else Literal(o[1]))
        g.add((URIRef(s), URIRef(p), obj))
    return g


def a_scene():
    return load_scene(SCENES / "scenario-a.yaml")


def ind(scene, name):
    return URIRef(f"{scene_iri(scene.name)}#{name}")


def edited(scene, edit) -> str:
    """The scene's OWL after `edit(graph)`, re-serialized by rdflib (as another tool would)."""
    g = Graph().parse(data=scene_to_owl(scene), format="xml")
    edit(g)
    return g.serialize(format="xml")


def tiny(**changes):
    doc = {
        "name": "tiny", "workspace": [0, 0, 4, 4],
        "robot": {"model": "sphere", "radius": 0.2, "mass": 1.0, "start": [0.5, 0.5, 0.0],
                  "max_force": 10.0, "max_speed": 1.0},
        "bodies": [{"name": "wall-1", "movable": False, "box": {"center": [2, 1], "size": [0.2, 2]}},
                   {"name": "box-1", "movable": True, "box": {"center": [3, 3], "size": [0.4, 0.4]},
                    "mass": 1.0, "friction": 0.5}],
        "regions": [{"name": "p1", "polygon": [[3.5, 3.5], [3.9, 3.5], [3.9, 3.9], [3.5, 3.9]]}],
    }
    doc.update(changes)
    return scene_from_dict(doc)


# --- round trip ---------------------------------------------------------------------------------


def test_round_trip_is_exact(scene):
    text = scene_to_owl(scene)
    back = scene_from_owl(text, "x.owl")
    assert back == scene
    assert back.to_dict() == scene.to_dict()
    assert [b.name for b in back.bodies] == [b.name for b in scene.bodies]  # order kept


def test_graph_and_text_are_the_same_triples(scene):
    g = scene_to_graph(scene)
    assert isomorphic(Graph().parse(data=scene_to_owl(scene), format="xml"), g)
    assert (URIRef(scene_iri(scene.name)), URIRef("http://www.w3.org/2002/07/owl#imports"),
            URIRef(ONTOLOGY_IRI)) in g
    assert (ind(scene, "scene"), OP.hasRobot, ind(scene, "robot")) in g
    for body in scene.bodies:
        assert (ind(scene, body.name), RDF_TYPE, OP.MovableBody if body.movable else OP.FixedBody) in g
        if body.movable:
            assert (ind(scene, body.name), OP.mass, Literal(repr(body.mass), datatype=XSD.double)) in g
        else:
            assert (ind(scene, body.name), OP.mass, None) not in g
    assert (ind(scene, scene.regions[0].name), RDF_TYPE, OP.PropositionalRegion) in g
    # never asserted: the rule base infers these
    assert not set(g.subjects(RDF_TYPE, OP.FreelyMovableBody)) | set(g.subjects(RDF_TYPE, OP.ConstraintOrientedMovableBody))


@pytest.mark.parametrize("fmt", ["xml", "pretty-xml"])
def test_reads_other_rdfxml_layouts(scene, fmt):
    text = scene_to_graph(scene).serialize(format=fmt)
    assert scene_from_owl(text) == scene


def test_reads_protege_style_entities_and_relative_iris():
    scene = a_scene()
    iri = scene_iri(scene.name)
    text = scene_to_owl(scene)
    text = text.replace('rdf:datatype="http://www.w3.org/2001/XMLSchema#', 'rdf:datatype="&xsd;')
    text = text.replace(f'rdf:about="{iri}#', 'rdf:about="#').replace(f'rdf:resource="{iri}#', 'rdf:resource="#')
    text = text.replace('rdf:resource="http://www.ontoplan.org/ontology/ontoplan.owl#', 'rdf:resource="&op;')
    text = text.replace('<?xml version="1.0" encoding="UTF-8"?>\n', '<?xml version="1.0"?>\n<!DOCTYPE rdf:RDF [\n'
                        '    <!ENTITY op "http://www.ontoplan.org/ontology/ontoplan.owl#" >\n'
                        '    <!ENTITY xsd "http://www.w3.org/2001/XMLSchema#" >\n]>\n')
    assert "&xsd;double" in text and 'rdf:about="#box-1"' in text
    assert isomorphic(Graph().parse(data=text, format="xml"), scene_to_graph(scene))
    assert scene_from_owl(text) == scene


def test_odd_scenes_round_trip():
    car = tiny(robot={"model": "car", "radius": 0.0, "start": [0.5, 0.5, 1.25], "max_speed": 2.0},
               bodies=[{"name": "wall-1", "movable": False, "box": {"center": [2, 1], "size": [0.2, 2]}}])
    names = tiny(  # a body and a region named alike; bodies named like the fixed individuals
        bodies=[{"name": "p1", "movable": True, "box": {"center": [1, 3], "size": [0.4, 0.4], "yaw": 0.3},
                 "mass": 0.1 + 0.2, "friction": 1e-7, "push_axes": ["x"]},
                {"name": "robot", "movable": False, "box": {"center": [2, 1], "size": [0.2, 2], "height": 2.5}},
                {"name": "task", "movable": False, "box": {"center": [3, 1], "size": [0.2, 2]}}],
        regions=[{"name": "robot", "polygon": [[0.1, 3.5], [0.5, 3.5], [0.5, 3.9], [0.1, 3.9]]},
                 {"name": "p1", "polygon": [[3.5, 3.5], [3.9, 3.5], [3.9, 3.9], [3.5, 3.9]]}],
        formula='F (robot & F p1) | G ! "x<y>&"')
    for s in (car, names, tiny(), tiny(regions=[{"name": "cw", "polygon": [[1, 1], [1, 2], [2, 2], [2, 1]]}])):
        text = scene_to_owl(s)
        assert scene_from_owl(text) == s, s.name
        assert isomorphic(Graph().parse(data=text, format="xml"), scene_to_graph(s))
    assert scene_from_owl(scene_to_owl(car)).robot.model == "car"
    individuals = {str(i) for i in scene_to_graph(names).subjects(RDF_TYPE, URIRef(
        "http://www.w3.org/2002/07/owl#NamedIndividual"))}
    assert len(individuals) == 1 + 1 + 1 + 3 + 2 + 1  # scene, workspace, robot, bodies, regions, task


def test_polygon_wkt():
    assert polygon_wkt([(0, 0), (1.5, 0), (1, 1)]) == "POLYGON ((0.0 0.0, 1.5 0.0, 1.0 1.0, 0.0 0.0))"
    assert parse_polygon_wkt("polygon((0 0,1.5 0, 1 1, 0 0))") == [[0, 0], [1.5, 0], [1, 1]]
    assert parse_polygon_wkt("POLYGON ((0 0, 1 0, 1 1))") == [[0, 0], [1, 0], [1, 1]]  # open ring too
    for bad in ("POINT (1 1)", "POLYGON ((0 0, 1 0, 1 1), (0 0, 1 1, 0 1))", "POLYGON ((0 0, 1 x, 1 1))",
                "POLYGON ((0 0 0, 1 0 0, 1 1 0))"):
        with pytest.raises(ValueError):
            parse_polygon_wkt(bad)


# --- Protégé edits ------------------------------------------------------------------------------


def test_protege_edit_of_mass_is_read_back(tmp_path):
    scene = a_scene()
    path = tmp_path / "a.owl"
    write_owl(scene, path)
    g = Graph().parse(path, format="xml")
    box = ind(scene, "box-1")
    g.set((box, OP.mass, Literal("2.5", datatype=XSD.double)))
    path.write_text(g.serialize(format="xml"), encoding="utf-8")
    back = load_scene(path)
    old = scene.body("box-1")
    assert back.body("box-1") == dataclasses.replace(old, mass=2.5)
    assert back == dataclasses.replace(scene, bodies=tuple(
        dataclasses.replace(b, mass=2.5) if b.name == "box-1" else b for b in scene.bodies))


def test_protege_edit_of_gravity_reaches_the_rules_and_physics(tmp_path):
    """An edit of op:gravity is the scene's gravity: the rule base's friction force μ·m·g and
    the physics' both follow it. At 9.81 m/s² box-1 (μ 0.5, 1 kg) needs 4.9 N, more than the
    robot's 4 N (immovable, and the robot cannot slide it); at 3 m/s² it needs 1.5 N."""
    from kb.engine import Var, get_engine
    from kb.local import LocalKnowledgeBase
    from planner_backend.robots.physics import ROBOT_FIELDS, PhysicsWorld

    scene = tiny(robot={"model": "sphere", "radius": 0.2, "mass": 1.0, "start": [2.6, 3.0, 0.0],
                        "max_force": 4.0, "max_speed": 1.0})
    path = tmp_path / "tiny.owl"
    write_owl(scene, path)
    g = Graph().parse(path, format="xml")
    g.set((ind(scene, "scene"), OP.gravity, Literal("3.0", datatype=XSD.double)))
    path.write_text(g.serialize(format="xml"), encoding="utf-8")
    back = load_scene(path)
    assert back.gravity == 3.0
    assert back == dataclasses.replace(scene, gravity=3.0) and back != scene
    assert back.to_dict()["gravity"] == 3.0 and "gravity" not in scene.to_dict()
    assert scene_from_owl(scene_to_owl(back)) == back

    kb = LocalKnowledgeBase()
    for s, newtons, immovable in ((scene, 0.5 * 1.0 * 9.81, True), (back, 0.5 * 1.0 * 3.0, False)):
        sid = kb.load(s)
        (force,) = get_engine().once("classification", "friction_force", sid, "box-1", Var())
        assert force == pytest.approx(newtons)
        assert kb.evaluate(sid)["bodies"]["box-1"].get("immovable", False) is immovable
        world = PhysicsWorld(s)
        try:
            last = world.propagate(world.initial, (4.0, 0.0), 90)[-1]
        finally:
            world.close()
        moved = last[ROBOT_FIELDS] - 3.0  # box-1's x
        if immovable:
            assert moved == pytest.approx(0.0, abs=1e-6)
        else:
            assert moved > 0.05


def test_gravity_is_checked_like_every_number():
    """A gravity that is not a positive number is refused, naming the scene's individual."""
    bad = edited(S, put(S, "scene", OP.gravity, Literal("-9.81", datatype=XSD.double)))
    with pytest.raises(SceneError) as err:
        scene_from_owl(bad, "bad.owl")
    assert str(err.value).startswith("bad.owl: individual scene (gravity)") and "> 0" in str(err.value)
    with pytest.raises(SceneError, match="gravity"):
        tiny(gravity=0)
    with pytest.raises(SceneError, match="gravity"):
        tiny(gravity="strong")
    assert tiny(gravity=9.81) == tiny() and tiny(gravity=9.81).digest == tiny().digest


def test_individuals_added_in_protege_without_links_or_index():
    scene = tiny()

    def add_region(g):
        r = ind(scene, "p9")
        g.add((r, RDF_TYPE, OP.PropositionalRegion))
        g.add((r, OP.polygonWKT, Literal("POLYGON ((0.1 0.1, 0.5 0.1, 0.5 0.5, 0.1 0.5, 0.1 0.1))")))
        for s, p, o in list(g.triples((None, OP.listIndex, None))):
            g.remove((s, p, o))  # and no list order at all: bodies and regions come by name

    back = scene_from_owl(edited(scene, add_region))
    assert [r.name for r in back.regions] == ["p1", "p9"]
    assert [b.name for b in back.bodies] == ["box-1", "wall-1"]


def test_the_import_need_not_resolve(tmp_path):
    path = tmp_path / "alone.owl"
    path.write_text(scene_to_owl(a_scene()), encoding="utf-8")  # no ontoplan.owl, no catalog
    assert load_scene(path) == a_scene()


# --- malformed files ----------------------------------------------------------------------------


def remove(scene, name, prop):
    return lambda g: g.remove((ind(scene, name), prop, None))


def put(scene, name, prop, value):
    return lambda g: g.set((ind(scene, name), prop, value))


S = tiny()
MALFORMED = {
    "missing property": (remove(S, "box-1", OP.mass), ["box-1", "op:mass"]),
    "missing robot property": (remove(S, "robot", OP.maxSpeed), ["robot", "op:maxSpeed"]),
    "missing scene name": (remove(S, "scene", OP.sceneName), ["scene", "op:sceneName"]),
    "non-numeric": (put(S, "box-1", OP.centerX, Literal("three", datatype=XSD.double)),
                    ["box-1", "op:centerX", "three"]),
    "non-numeric workspace": (put(S, "workspace", OP.xMax, Literal("")), ["workspace", "op:xMax"]),
    "two values": (lambda g: g.add((ind(S, "box-1"), OP.mass, Literal("2.0", datatype=XSD.double))),
                   ["box-1", "op:mass", "2 values"]),
    "resource for a literal": (put(S, "box-1", OP.sizeX, OP.AxisX), ["box-1", "op:sizeX", "literal"]),
    "no body class": (lambda g: g.remove((ind(S, "wall-1"), RDF_TYPE, OP.FixedBody)),
                      ["wall-1", "op:FixedBody", "op:MovableBody"]),
    "fixed and movable": (lambda g: g.add((ind(S, "box-1"), RDF_TYPE, OP.FixedBody)), ["box-1", "both"]),
    "fixed body with a mass": (put(S, "wall-1", OP.mass, Literal(2.0)), ["wall-1", "op:mass"]),
    "bad push axis": (put(S, "box-1", OP.allowsPushAxis, OP.PlusX), ["box-1", "op:allowsPushAxis", "PlusX"]),
    "no robot class": (lambda g: g.remove((ind(S, "robot"), RDF_TYPE, OP.SphereRobot)),
                       ["robot", "op:SphereRobot"]),
    "bad polygon": (put(S, "p1", OP.polygonWKT, Literal("POLYGON ((0 0, 1 zero, 1 1))")),
                    ["p1", "op:polygonWKT", "zero"]),
    "literal for an individual": (put(S, "scene", OP.hasWorkspace, Literal("ws")), ["op:hasWorkspace", "ws"]),
    "no workspace": (lambda g: [g.remove((ind(S, "scene"), OP.hasWorkspace, None)),
                                g.remove((ind(S, "workspace"), None, None))], ["scene", "op:hasWorkspace"]),
    "no scene": (lambda g: g.remove((ind(S, "scene"), RDF_TYPE, OP.Scene)), ["op:Scene"]),
    "two scenes": (lambda g: g.add((ind(S, "robot"), RDF_TYPE, OP.Scene)), ["more than one", "op:Scene"]),
}


@pytest.mark.parametrize("case", list(MALFORMED))
def test_malformed_owl_names_the_problem(case, tmp_path):
    edit, words = MALFORMED[case]
    path = tmp_path / "bad.owl"
    path.write_text(edited(S, edit), encoding="utf-8")
    with pytest.raises(OntologyError) as err:
        load_scene(path)
    message = str(err.value)
    for word in words:
        assert word in message, (case, message)
    assert str(path) in message
    assert err.value.exit_code == 3


def test_not_well_formed_xml_names_the_line():
    lines = scene_to_owl(S).splitlines()
    lines[20] += " <<"  # line 21
    with pytest.raises(OntologyError) as err:
        scene_from_owl("\n".join(lines), "edited.owl")
    assert "line 21," in str(err.value) and "edited.owl" in str(err.value)
    with pytest.raises(OntologyError, match=r"line 4, column 3: mismatched tag"):
        scene_from_owl('<?xml version="1.0"?>\n<rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">\n'
                       "  <oops>\n</rdf:RDF>\n")


def test_other_malformed_documents():
    with pytest.raises(OntologyError, match="OWL/XML"):
        scene_from_owl('<?xml version="1.0"?>\n<Ontology xmlns="http://www.w3.org/2002/07/owl#" '
                       'ontologyIRI="http://x"/>\n')
    with pytest.raises(OntologyError, match="external XML entities"):
        scene_from_owl('<?xml version="1.0"?>\n<!DOCTYPE rdf:RDF [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n'
                       '<rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">&x;</rdf:RDF>\n')
    with pytest.raises(OntologyError, match="op:Scene"):
        scene_from_owl('<?xml version="1.0"?>\n<rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#"/>')
    rdf = '<?xml version="1.0"?>\n<rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#" xmlns:e="http://e/">\n'
    with pytest.raises(OntologyError, match=r"not valid RDF/XML at line 3, column \d+: .*NCName"):
        scene_from_owl(rdf + '<rdf:Description rdf:about="http://x"><e:p rdf:ID="1bad">v</e:p></rdf:Description>\n'
                       "</rdf:RDF>")
    with pytest.raises(OntologyError, match=r"at line 3.*at most one"):
        scene_from_owl(rdf + '<rdf:Description rdf:about="http://x" rdf:nodeID="a"/>\n</rdf:RDF>')


def test_invalid_values_are_refused_by_the_shared_validation():
    bad = edited(S, put(S, "box-1", OP.mass, Literal("-1.0", datatype=XSD.double)))
    with pytest.raises(SceneError) as err:
        scene_from_owl(bad, "bad.owl")
    assert "box-1" in str(err.value) and "bodies[1].mass" in str(err.value) and "> 0" in str(err.value)

    def overlapping_region(g):
        g.add((ind(S, "p2"), RDF_TYPE, OP.PropositionalRegion))
        g.add((ind(S, "p2"), OP.polygonWKT, Literal("POLYGON ((3.6 3.6, 3.8 3.6, 3.8 3.8, 3.6 3.8))")))

    overlap = edited(S, overlapping_region)
    with pytest.raises(SceneError, match="overlaps"):
        scene_from_owl(overlap)


# --- write_owl and the command line -------------------------------------------------------------


def test_write_owl_writes_three_files(tmp_path):
    out = write_owl(S, tmp_path / "sub" / "tiny.owl")
    assert out == {"owl": str(tmp_path / "sub" / "tiny.owl"),
                   "imports": {ONTOLOGY_IRI: str(tmp_path / "sub" / "ontoplan.owl")},
                   "catalog": str(tmp_path / "sub" / "catalog-v001.xml"), "individuals": 6}  # no task
    assert (tmp_path / "sub" / "ontoplan.owl").read_bytes() == (ROOT / "ontologies" / "ontoplan.owl").read_bytes()
    assert f'name="{ONTOLOGY_IRI}" uri="ontoplan.owl"' in (tmp_path / "sub" / "catalog-v001.xml").read_text()
    with pytest.raises(BadInput):
        write_owl(S, tmp_path / "ontoplan.owl")


def test_write_owl_keeps_other_catalog_entries(tmp_path):
    (tmp_path / "catalog-v001.xml").write_text(
        '<?xml version="1.0"?>\n<catalog prefer="public" xmlns="urn:oasis:names:tc:entity:xmlns:xml:catalog">\n'
        '  <uri id="Automatically generated entry" name="http://example.org/other.owl" uri="other.owl"/>\n'
        f'  <uri id="old" name="{ONTOLOGY_IRI}" uri="somewhere/else.owl"/>\n</catalog>\n')
    write_owl(S, tmp_path / "tiny.owl")
    text = (tmp_path / "catalog-v001.xml").read_text()
    assert 'name="http://example.org/other.owl" uri="other.owl"' in text
    assert f'name="{ONTOLOGY_IRI}" uri="ontoplan.owl"' in text and "somewhere" not in text


def test_cli_formulate(tmp_path, capsys):
    out = tmp_path / "scene.owl"
    assert main(["formulate", str(SCENES / "scenario-a.yaml"), "-o", str(out), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["owl"] == str(out) and result["individuals"] == 24
    assert result["imports"] == {ONTOLOGY_IRI: str(tmp_path / "ontoplan.owl")}
    for f in ("scene.owl", "ontoplan.owl", "catalog-v001.xml"):
        assert (tmp_path / f).is_file()
    assert load_scene(out) == a_scene()
    # an OWL scene is a scene like any other
    assert main(["formulate", str(out), "-o", str(tmp_path / "again" / "scene.owl")]) == 0
    assert "24 individuals" in capsys.readouterr().out
    assert (tmp_path / "again" / "scene.owl").read_text() == out.read_text()


def test_cli_formulate_refuses_a_broken_scene(tmp_path, capsys):
    broken = tmp_path / "broken.yaml"
    broken.write_text("name: broken\nworkspace: [0, 0, 1]\n")
    assert main(["formulate", str(broken), "-o", str(tmp_path / "x.owl"), "--json"]) == 3
    captured = capsys.readouterr()
    assert json.loads(captured.out)["error"]["where"] == "workspace"
    assert not (tmp_path / "x.owl").exists()
    bad_owl = tmp_path / "bad.owl"
    bad_owl.write_text(scene_to_owl(S).replace("</rdf:RDF>", ""))
    assert main(["formulate", str(bad_owl), "-o", str(tmp_path / "y.owl")]) == 3
    assert "line" in capsys.readouterr().err
