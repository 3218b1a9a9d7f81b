"""OntologyFormulation (paper Sec. 3.1): a scene as OWL individuals of the project's ontology.

A formulated scene is its own ontology `http://www.ontoplan.org/scenes/<name>.owl` that imports
`http://www.ontoplan.org/ontology/ontoplan.owl` (the abstract knowledge K, `ontologies/ontoplan.owl`).
Its individuals are `<scene-iri>#scene`, `#workspace`, `#robot`, `#task` and one per body and per
propositional region, named `<scene-iri>#<name>` (ARCHITECTURE.md, "Ontology vocabulary"). This
module holds the vocabulary and the one list of a scene's triples (`triples(scene)`); the
writers lay it out (kb.rdfxml_writer: RDF/XML for Protégé, kb.ntriples_writer: N-Triples for the
rule base, kb.protege_files: the files of `ontoplan formulate`) and kb.owl_reader reads a
formulated, possibly edited, scene back (`scene_from_owl(scene_to_owl(s)) == s`).

Beyond the fixed vocabulary, formulation writes `op:listIndex` (the position of a body or region
in the scene's list, so that order survives the round trip; individuals without it, e.g. added in
Protégé, come after the others, by name). Names are IRI fragments; where one would collide (a
body named like `scene`, `workspace`, `robot` or `task`; a region named like a body) the body's
individual is `#<name>.body`, the region's `#<name>.region` (scene names never contain a dot).
"""

from __future__ import annotations

import re

from kb.paths import ONTOLOGIES
from kb.scene import Scene
from kb.wkt import polygon_wkt

OP = "http://www.ontoplan.org/ontology/ontoplan.owl#"
ONTOLOGY_IRI = "http://www.ontoplan.org/ontology/ontoplan.owl"
SCENES_BASE = "http://www.ontoplan.org/scenes/"
RDF = "http://www.w3.org/1999/02/22-rdf-syntax-ns#"
RDFS = "http://www.w3.org/2000/01/rdf-schema#"
OWL = "http://www.w3.org/2002/07/owl#"
XSD = "http://www.w3.org/2001/XMLSchema#"
RDF_TYPE = RDF + "type"

ONTOLOGY_FILE = ONTOLOGIES / "ontoplan.owl"

#: rdf:type of a body individual -> movable. The two inferred classes (never written here) are
#: subclasses of op:MovableBody in K; they are accepted so that a store dump reads back.
BODY_CLASSES = {
    OP + "FixedBody": False,
    OP + "MovableBody": True,
    OP + "FreelyMovableBody": True,
    OP + "ConstraintOrientedMovableBody": True,
}
ROBOT_CLASSES = {OP + "SphereRobot": "sphere", OP + "CarRobot": "car"}
ROBOT_CLASS = {v: k for k, v in ROBOT_CLASSES.items()}
AXIS_INDIVIDUALS = {OP + "AxisX": "x", OP + "AxisY": "y"}
AXIS_INDIVIDUAL = {v: k for k, v in AXIS_INDIVIDUALS.items()}


def scene_iri(name: str) -> str:
    """The IRI of the ontology a scene is formulated as."""
    return f"{SCENES_BASE}{name}.owl"


def ontology_version() -> str:
    """owl:versionInfo of `ontologies/ontoplan.owl` (reported by the service's /health)."""
    global _VERSION
    if _VERSION is None:
        try:
            text = ONTOLOGY_FILE.read_text(encoding="utf-8")
        except OSError:
            return "unknown"
        m = re.search(r"<owl:versionInfo[^>]*>([^<]*)</owl:versionInfo>", text)
        _VERSION = m.group(1).strip() if m else "unknown"
    return _VERSION


_VERSION: str | None = None


# A triple is (subject IRI, predicate IRI, object); an object is ("iri", IRI) or
# ("lit", lexical form, datatype IRI). Every writer writes the triples of this one list.


def _num(v: float) -> tuple:
    return ("lit", repr(float(v)), XSD + "double")


def _int(v: int) -> tuple:
    return ("lit", str(int(v)), XSD + "integer")


def _str(v: str) -> tuple:
    return ("lit", v, XSD + "string")


def individuals(scene: Scene, iri: str | None = None):
    """[(IRI, [class IRIs], [(property IRI, object)])] of the scene, in document order; the
    individuals' IRIs are those of the ontology `iri` (default: scene_iri of the scene's name)."""
    base = (iri or scene_iri(scene.name)) + "#"
    reserved = {"scene", "workspace", "robot", "task"}
    body_iri = {}
    for b in scene.bodies:
        body_iri[b.name] = base + (b.name if b.name not in reserved else b.name + ".body")
    taken = reserved | set(body_iri)
    region_iri = {r.name: base + (r.name if r.name not in taken else r.name + ".region")
                  for r in scene.regions}

    out = []
    scene_props = [(OP + "sceneName", _str(scene.name)), (OP + "gravity", _num(scene.gravity)),
                   (OP + "hasWorkspace", ("iri", base + "workspace")),
                   (OP + "hasRobot", ("iri", base + "robot"))]
    scene_props += [(OP + "hasBody", ("iri", body_iri[b.name])) for b in scene.bodies]
    scene_props += [(OP + "hasRegion", ("iri", region_iri[r.name])) for r in scene.regions]
    if scene.formula is not None:
        scene_props.append((OP + "hasTask", ("iri", base + "task")))
    out.append((base + "scene", [OP + "Scene"], scene_props))

    x0, y0, x1, y1 = scene.workspace
    out.append((base + "workspace", [OP + "Workspace"],
                [(OP + "xMin", _num(x0)), (OP + "yMin", _num(y0)),
                 (OP + "xMax", _num(x1)), (OP + "yMax", _num(y1))]))

    r = scene.robot
    out.append((base + "robot", [ROBOT_CLASS[r.model]],
                [(OP + "radius", _num(r.radius)), (OP + "mass", _num(r.mass)),
                 (OP + "startX", _num(r.start[0])), (OP + "startY", _num(r.start[1])),
                 (OP + "startYaw", _num(r.start[2])),
                 (OP + "maxForce", _num(r.max_force)), (OP + "maxSpeed", _num(r.max_speed))]))

    for i, b in enumerate(scene.bodies):
        props = [(OP + "listIndex", _int(i)),
                 (OP + "centerX", _num(b.box.center[0])), (OP + "centerY", _num(b.box.center[1])),
                 (OP + "sizeX", _num(b.box.size[0])), (OP + "sizeY", _num(b.box.size[1])),
                 (OP + "height", _num(b.box.height)), (OP + "yaw", _num(b.box.yaw))]
        if b.movable:
            props += [(OP + "mass", _num(b.mass)), (OP + "frictionCoefficient", _num(b.friction))]
            props += [(OP + "allowsPushAxis", ("iri", AXIS_INDIVIDUAL[a])) for a in b.push_axes]
        out.append((body_iri[b.name], [OP + ("MovableBody" if b.movable else "FixedBody")], props))

    for i, reg in enumerate(scene.regions):
        out.append((region_iri[reg.name], [OP + "PropositionalRegion"],
                    [(OP + "listIndex", _int(i)), (OP + "polygonWKT", _str(polygon_wkt(reg.polygon)))]))

    if scene.formula is not None:
        out.append((base + "task", [OP + "Task"], [(OP + "formula", _str(scene.formula))]))
    return out


def ontology_header(scene: Scene, iri: str | None = None):
    iri = iri or scene_iri(scene.name)
    return iri, [(OWL + "imports", ("iri", ONTOLOGY_IRI)),
                 (RDFS + "label", _str(f"scene {scene.name}")),
                 (RDFS + "comment", _str(f"The scene {scene.name} formulated as individuals of the "
                                            "ontoplan ontology (ontoplan formulate)."))]


def triples(scene: Scene, iri: str | None = None):
    """Every triple of the formulated scene (the ontology header, its individuals), in the
    order scene_to_owl writes them; `iri` as for `individuals`."""
    iri, header = ontology_header(scene, iri)
    yield iri, RDF_TYPE, ("iri", OWL + "Ontology")
    for p, o in header:
        yield iri, p, o
    for s, classes, props in individuals(scene, iri):
        yield s, RDF_TYPE, ("iri", OWL + "NamedIndividual")
        for c in classes:
            yield s, RDF_TYPE, ("iri", c)
        for p, o in props:
            yield s, p, o
