"""The ontology K (ontologies/ontoplan.owl): the fixed vocabulary, documented for Protégé, and it
loads in rdflib, in SWI-Prolog's semweb store and in owlready2, where HermiT finds it (and a
formulated scene) consistent; load-save through owlready2 keeps the graph. Its alignment with DUL
and SOMA (ontologies/ontoplan-dul.owl): subclass and subproperty axioms only, every class and
property of K mapped, resolved by the catalog, and consistent under HermiT beside K and a scene."""

import re
import shutil
from pathlib import Path

import pytest
from rdflib import Graph, Namespace, URIRef
from rdflib.compare import isomorphic

from kb.formulation import ONTOLOGY_IRI, ontology_version
from kb.protege_files import write_owl
from kb.paths import ONTOLOGIES, SCENES
from kb.scene_files import load_scene

OP = Namespace("http://www.ontoplan.org/ontology/ontoplan.owl#")
# plain namespaces: pytest's collection trips over rdflib's closed ones
RDF = Namespace("http://www.w3.org/1999/02/22-rdf-syntax-ns#")
RDFS = Namespace("http://www.w3.org/2000/01/rdf-schema#")
OWL = Namespace("http://www.w3.org/2002/07/owl#")
XSD = Namespace("http://www.w3.org/2001/XMLSchema#")
ONTOLOGY = ONTOLOGIES / "ontoplan.owl"
ALIGNMENT = ONTOLOGIES / "ontoplan-dul.owl"
ALIGNMENT_IRI = "http://www.ontoplan.org/ontology/ontoplan-dul.owl"
DUL = Namespace("http://www.ontologydesignpatterns.org/ont/dul/DUL.owl#")
SOMA = Namespace("http://www.ease-crc.org/ont/SOMA.owl#")

CLASSES = ["Scene", "Workspace", "RigidBody", "FixedBody", "MovableBody", "FreelyMovableBody",
           "ConstraintOrientedMovableBody", "Robot", "SphereRobot", "CarRobot", "PropositionalRegion",
           "ManipulationRegion", "PushDirection", "PushAxis", "LTLOperator", "Task"]
OBJECT_PROPERTIES = ["hasWorkspace", "hasRobot", "hasBody", "hasRegion", "hasTask", "allowsPushAxis",
                     "hasManipulationRegion", "forPushDirection"]
DATA_PROPERTIES = {
    "xMin": "double", "yMin": "double", "xMax": "double", "yMax": "double",
    "centerX": "double", "centerY": "double", "sizeX": "double", "sizeY": "double", "height": "double",
    "yaw": "double", "mass": "double", "frictionCoefficient": "double", "radius": "double",
    "startX": "double", "startY": "double", "startYaw": "double", "maxForce": "double",
    "maxSpeed": "double", "polygonWKT": "string", "formula": "string", "sceneName": "string",
    "gravity": "double",
}
#: The operators of docs/CONTRACT.md section 2: Prolog functor (ARCHITECTURE.md), arity, spellings.
OPERATORS = {
    "Not": ("not", 1, {"!"}, {"¬"}), "And": ("and", 2, {"&", "&&"}, {"∧"}),
    "Or": ("or", 2, {"|", "||"}, {"∨"}), "Implies": ("implies", 2, {"->", "=>"}, {"⇒"}),
    "Iff": ("iff", 2, {"<->", "<=>"}, {"⇔"}), "Next": ("next", 1, {"X"}, {"○", "◯"}),
    "Eventually": ("eventually", 1, {"F", "<>"}, {"♦", "◇"}), "Always": ("always", 1, {"G", "[]"}, {"□"}),
    "Until": ("until", 2, {"U"}, set()), "Release": ("release", 2, {"R"}, set()),
    "True": ("true", 0, {"true", "1"}, {"⊤"}), "False": ("false", 0, {"false", "0"}, {"⊥"}),
}


@pytest.fixture(scope="module")
def k():
    return Graph().parse(ONTOLOGY, format="xml")


def test_vocabulary_of_the_architecture(k):
    for c in CLASSES:
        assert (OP[c], RDF.type, OWL.Class) in k, c
    for p in OBJECT_PROPERTIES:
        assert (OP[p], RDF.type, OWL.ObjectProperty) in k, p
        assert k.value(OP[p], RDFS.domain) is not None and k.value(OP[p], RDFS.range) is not None, p
    for p, dt in DATA_PROPERTIES.items():
        assert (OP[p], RDF.type, OWL.DatatypeProperty) in k, p
        assert k.value(OP[p], RDFS.range) == XSD[dt], p
        assert k.value(OP[p], RDFS.domain) is not None, p
        assert (OP[p], RDF.type, OWL.FunctionalProperty) in k, p
    for i in ("PlusX", "MinusX", "PlusY", "MinusY"):
        assert (OP[i], RDF.type, OP.PushDirection) in k
    for i in ("AxisX", "AxisY"):
        assert (OP[i], RDF.type, OP.PushAxis) in k
    assert k.value(OP.PlusX, OP.alongAxis) == OP.AxisX and k.value(OP.MinusY, OP.alongAxis) == OP.AxisY


def test_class_hierarchy_and_disjointness(k):
    sub = lambda c: set(k.objects(OP[c], RDFS.subClassOf))  # noqa: E731
    assert sub("FixedBody") == sub("MovableBody") == {OP.RigidBody}
    assert sub("FreelyMovableBody") == sub("ConstraintOrientedMovableBody") == {OP.MovableBody}
    assert sub("SphereRobot") == sub("CarRobot") == {OP.Robot}
    assert (OP.FixedBody, OWL.disjointWith, OP.MovableBody) in k
    assert (OP.ConstraintOrientedMovableBody, OWL.disjointWith, OP.FreelyMovableBody) in k
    for c in ("FreelyMovableBody", "ConstraintOrientedMovableBody"):
        assert "inferred" in str(k.value(OP[c], RDFS.comment)).lower()
    # mass is shared by movable bodies and the robot: its domain is their union
    domain = k.value(OP.mass, RDFS.domain)
    members = set(k.items(k.value(domain, OWL.unionOf)))
    assert members == {OP.MovableBody, OP.Robot}


def test_every_entity_has_a_label_and_a_comment(k):
    kinds = [OWL.Class, OWL.ObjectProperty, OWL.DatatypeProperty, OWL.AnnotationProperty,
             OWL.NamedIndividual]
    entities = {s for kind in kinds for s in k.subjects(RDF.type, kind) if isinstance(s, URIRef)}
    assert len(entities) > 60
    for e in entities:
        assert str(e).startswith(str(OP)), e
        assert k.value(e, RDFS.label) is not None, f"{e} has no rdfs:label"
        assert k.value(e, RDFS.comment) is not None, f"{e} has no rdfs:comment"
    # nothing is used in the op: namespace without being declared
    used = {t for triple in k for t in triple if isinstance(t, URIRef) and str(t).startswith(str(OP))}
    assert used <= entities, used - entities


def test_ltl_operators_as_individuals(k):
    for name, (functor, arity, ascii_, unicode) in OPERATORS.items():
        ind = OP[name]
        assert (ind, RDF.type, OWL.NamedIndividual) in k
        types = {t for c in k.objects(ind, RDF.type) for t in k.transitive_objects(c, RDFS.subClassOf)}
        assert OP.LTLOperator in types, name
        assert str(k.value(ind, OP.prologFunctor)) == functor
        assert int(k.value(ind, OP.arity)) == arity
        assert {str(s) for s in k.objects(ind, OP.asciiSymbol)} == ascii_
        assert {str(s) for s in k.objects(ind, OP.unicodeSymbol)} == unicode
    for prop in ("asciiSymbol", "unicodeSymbol", "arity", "prologFunctor"):
        assert (OP[prop], RDF.type, OWL.AnnotationProperty) in k


def test_version(k):
    version = k.value(URIRef(ONTOLOGY_IRI), OWL.versionInfo)
    assert version is not None and re.fullmatch(r"\d+\.\d+\.\d+", str(version))
    assert ontology_version() == str(version)


def test_catalog_resolves_the_ontology_iri():
    text = (ONTOLOGIES / "catalog-v001.xml").read_text()
    assert f'name="{ONTOLOGY_IRI}" uri="ontoplan.owl"' in text
    assert f'name="{ALIGNMENT_IRI}" uri="ontoplan-dul.owl"' in text


# --- the alignment with DUL and SOMA -------------------------------------------------------------


@pytest.fixture(scope="module")
def alignment():
    return Graph().parse(ALIGNMENT, format="xml")


def upper(term) -> bool:
    return str(term).startswith((str(DUL), str(SOMA)))


def test_alignment_is_subclass_and_subproperty_axioms_only(alignment, k):
    annotations = {RDFS.label, RDFS.comment, RDFS.isDefinedBy, OWL.versionInfo}
    declarations = {OWL.Class, OWL.ObjectProperty, OWL.DatatypeProperty}
    ontology = URIRef(ALIGNMENT_IRI)
    assert set(alignment.objects(ontology, OWL.imports)) == {URIRef(ONTOLOGY_IRI)}
    for s, p, o in alignment:
        if s == ontology:
            assert p in annotations | {RDF.type, OWL.imports}, p
        elif p == RDF.type:
            assert o in declarations, (s, o)
        elif p in (RDFS.subClassOf, RDFS.subPropertyOf):
            assert isinstance(o, URIRef) and upper(o), (s, o)   # onto DUL/SOMA, never the reverse
        else:
            assert p == RDFS.isDefinedBy and upper(s), (s, p)
    # nothing new in op:, and every declaration is of the kind ontoplan.owl declares it
    for s, kind in alignment.subject_objects(RDF.type):
        if str(s).startswith(str(OP)):
            assert (s, RDF.type, kind) in k, s
        elif kind != OWL.Ontology:
            assert upper(s), s


def test_alignment_maps_every_class_and_property(alignment, k):
    top_classes = {c for c in k.subjects(RDF.type, OWL.Class) if isinstance(c, URIRef)
                   and not any(str(s).startswith(str(OP)) for s in k.objects(c, RDFS.subClassOf))}
    properties = set(k.subjects(RDF.type, OWL.ObjectProperty)) | set(k.subjects(RDF.type, OWL.DatatypeProperty))
    assert len(top_classes) == 9 and len(properties) == 33
    for entity, sub in [*((c, RDFS.subClassOf) for c in top_classes), *((p, RDFS.subPropertyOf) for p in properties)]:
        assert [o for o in alignment.objects(entity, sub) if upper(o)], f"{entity} is not mapped"
    assert (OP.RigidBody, RDFS.subClassOf, DUL.PhysicalObject) in alignment
    # the upper entities' own hierarchy, up to dul:Entity for every class named
    for c in {o for o in alignment.objects(None, RDFS.subClassOf) if upper(o)}:
        assert DUL.Entity in set(alignment.transitive_objects(c, RDFS.subClassOf)), c


# --- SWI-Prolog's semweb store -----------------------------------------------------------------


@pytest.fixture(scope="module")
def semweb():
    from kb.engine import Compound, Engine

    engine = Engine()
    engine.once("user", "use_module", Compound("library", Compound("/", "semweb", "rdf_db")))
    return engine


def test_ontology_and_scene_load_in_swi_prolog(semweb, k, tmp_path):
    from kb.engine import Compound, Var

    written = write_owl(load_scene(SCENES / "scenario-a.yaml"), tmp_path / "a.owl")
    for path, graph, expected in [
        (ONTOLOGY, "test_ontology_k", k),
        (Path(written["owl"]), "test_ontology_scene_a", Graph().parse(written["owl"], format="xml")),
    ]:
        semweb.once("rdf_db", "rdf_unload_graph", graph)
        assert semweb.once("rdf_db", "rdf_load", str(path), [Compound("graph", graph)]) == ()
        (n,) = semweb.once("rdf_db", "rdf_graph_property", graph, Compound("triples", Var()))
        # SWI-Prolog types every collection cell rdf:List, which the RDF/XML does not say
        cells = len(set(expected.subjects(RDF.first, None)))
        assert n == len(expected) + cells
        assert semweb.once("rdf_db", "rdf_statistics", Compound("triples", Var()))[0] >= n
    box = "http://www.ontoplan.org/scenes/scenario-a.owl#box-1"
    (mass,) = semweb.once("rdf_db", "rdf", box, str(OP.mass), Var())
    assert mass == Compound("literal", Compound("type", str(XSD.double), "1.0"))
    assert semweb.once("rdf_db", "rdf", box, str(RDF.type), str(OP.MovableBody)) == ()
    assert semweb.once("rdf_db", "rdf", str(OP.FreelyMovableBody), str(RDFS.subClassOf),
                       str(OP.MovableBody)) == ()
    for graph in ("test_ontology_k", "test_ontology_scene_a"):
        semweb.once("rdf_db", "rdf_unload_graph", graph)


# --- owlready2 and HermiT ------------------------------------------------------------------------

needs_java = pytest.mark.skipif(shutil.which("java") is None,
                                reason="HermiT needs Java (make install installs default-jre-headless)")


@pytest.fixture
def owlready(tmp_path):
    """owlready2 with the folder of a formulated scene on its ontology path (no web access)."""
    import owlready2

    written = write_owl(load_scene(SCENES / "scenario-a.yaml"), tmp_path / "scene.owl")
    owlready2.onto_path.insert(0, str(tmp_path))
    try:
        yield owlready2, tmp_path, written
    finally:
        owlready2.onto_path.remove(str(tmp_path))


@needs_java
def test_hermit_finds_ontology_and_scene_consistent(owlready):
    owlready2, folder, _ = owlready
    world = owlready2.World()
    scene = world.get_ontology(f"file://{folder}/scene.owl").load()
    assert [o.base_iri for o in scene.imported_ontologies] == [ONTOLOGY_IRI + "#"]
    with scene:
        owlready2.sync_reasoner_hermit(world, infer_property_values=False, debug=0)
    assert list(world.inconsistent_classes()) == []
    k = world.get_ontology(ONTOLOGY_IRI + "#")
    assert {i.name for i in k.MovableBody.instances()} == {"box-1", "box-2", "box-3"}
    assert len(list(k.FixedBody.instances())) == 13


@needs_java
def test_hermit_rejects_a_body_both_fixed_and_movable(owlready):
    owlready2, folder, written = owlready
    g = Graph().parse(written["owl"], format="xml")
    g.add((URIRef("http://www.ontoplan.org/scenes/scenario-a.owl#box-1"), RDF.type, OP.FixedBody))
    (folder / "scene.owl").write_text(g.serialize(format="xml"), encoding="utf-8")
    world = owlready2.World()
    scene = world.get_ontology(f"file://{folder}/scene.owl").load()
    with pytest.raises(owlready2.OwlReadyInconsistentOntologyError):
        with scene:
            owlready2.sync_reasoner_hermit(world, debug=0)


@needs_java
def test_hermit_finds_the_alignment_consistent_with_ontology_and_scene(owlready):
    owlready2, folder, _ = owlready
    world = owlready2.World()
    scene = world.get_ontology(f"file://{folder}/scene.owl").load()
    aligned = world.get_ontology(f"file://{ALIGNMENT}").load()
    assert [o.base_iri for o in aligned.imported_ontologies] == [ONTOLOGY_IRI + "#"]
    with scene:
        owlready2.sync_reasoner_hermit(world, infer_property_values=False, debug=0)
    assert list(world.inconsistent_classes()) == []
    dul = world.get_namespace(str(DUL))
    bodies = {i.name for i in world.get_ontology(ONTOLOGY_IRI + "#").RigidBody.instances()}
    assert len(bodies) == 16 and bodies | {"robot"} == {i.name for i in dul.PhysicalObject.instances()}


@pytest.mark.parametrize("which", ["ontology", "scene"])
def test_owlready2_load_save_keeps_the_graph(owlready, which):
    owlready2, folder, written = owlready
    path = folder / ("ontoplan.owl" if which == "ontology" else "scene.owl")
    world = owlready2.World()
    onto = world.get_ontology(f"file://{path}").load()
    saved = folder / f"saved-{which}.owl"
    onto.save(str(saved), format="rdfxml")
    before, after = Graph().parse(path, format="xml"), Graph().parse(saved, format="xml")
    assert len(after) == len(before)
    assert isomorphic(before, after)
    if which == "scene":
        assert load_scene(saved) == load_scene(SCENES / "scenario-a.yaml")
