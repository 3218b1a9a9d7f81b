"""OntologyFormulation (paper Sec. 3.1): a scene as OWL individuals of the project's ontology.

A formulated scene is its own ontology `http://www.ontoplan.org/scenes/<name>.owl` that imports
`http://www.ontoplan.org/ontology/ontoplan.owl` (the abstract knowledge K, `ontologies/ontoplan.owl`).
Its individuals are `<scene-iri>#scene`, `#workspace`, `#robot`, `#task` and one per body and per
propositional region, named `<scene-iri>#<name>` (ARCHITECTURE.md, "Ontology vocabulary").

    scene_to_graph(scene)  -> rdflib.Graph      the scene's triples
    scene_to_owl(scene)    -> str               the same as RDF/XML, laid out the way Protégé does
    scene_to_ntriples(scene) -> str             the same as N-Triples, for the rule base to load
    write_owl(scene, path) -> dict              the file, plus ontoplan.owl and catalog-v001.xml beside it
    scene_from_owl(text)   -> Scene             read a formulated (possibly Protégé-edited) scene back

Reading needs only the scene file's own triples, never the imported ontology: the few facts of K
it relies on (which classes are bodies, robots, regions) are known here. Everything read is turned
into the contract's scene document and validated by `kb.scene.scene_from_dict`, so a scene read
from OWL obeys exactly the rules of a YAML one. Round trip: `scene_from_owl(scene_to_owl(s)) == s`.

Beyond the fixed vocabulary, formulation writes `op:listIndex` (the position of a body or region
in the scene's list, so that order survives the round trip; individuals without it, e.g. added in
Protégé, come after the others, by name). Names are IRI fragments; where one would collide (a
body named like `scene`, `workspace`, `robot` or `task`; a region named like a body) the body's
individual is `#<name>.body`, the region's `#<name>.region` (scene names never contain a dot).

Reading parses RDF/XML with rdflib (about 20 ms a scene, once rdflib is imported); writing lays
out the RDF/XML text directly from the same triples as `scene_to_graph`, since it runs at every
load of a scene into the rule base (0.6 ms for scenario A; building the rdflib graph and
serializing it takes about 7 ms).
"""

from __future__ import annotations

import logging
import re
import shutil
from pathlib import Path
from typing import NamedTuple
from xml.sax.saxutils import escape, quoteattr

from kb.errors import BadInput, OntologyError, SceneError
from kb.paths import ONTOLOGIES
from kb.scene import Scene, scene_from_dict

OP = "http://www.ontoplan.org/ontology/ontoplan.owl#"
ONTOLOGY_IRI = "http://www.ontoplan.org/ontology/ontoplan.owl"
SCENES_BASE = "http://www.ontoplan.org/scenes/"
RDF = "http://www.w3.org/1999/02/22-rdf-syntax-ns#"
RDFS = "http://www.w3.org/2000/01/rdf-schema#"
OWL = "http://www.w3.org/2002/07/owl#"
XSD = "http://www.w3.org/2001/XMLSchema#"
RDF_TYPE = RDF + "type"

ONTOLOGY_FILE = ONTOLOGIES / "ontoplan.owl"
CATALOG_FILE = "catalog-v001.xml"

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


# --- writing ----------------------------------------------------------------------------------

# A triple is (subject IRI, predicate IRI, object); an object is ("iri", IRI) or
# ("lit", lexical form, datatype IRI). Both the graph and the RDF/XML text are built from one list.


def _num(v: float) -> tuple:
    return ("lit", repr(float(v)), XSD + "double")


def _int(v: int) -> tuple:
    return ("lit", str(int(v)), XSD + "integer")


def _str(v: str) -> tuple:
    return ("lit", v, XSD + "string")


def polygon_wkt(points) -> str:
    """`POLYGON ((x y, ...))` with the ring closed, coordinates written exactly (repr)."""
    pts = [tuple(p) for p in points]
    if pts and pts[0] != pts[-1]:
        pts.append(pts[0])
    return "POLYGON ((" + ", ".join(f"{float(x)!r} {float(y)!r}" for x, y in pts) + "))"


def _individuals(scene: Scene):
    """[(IRI, [class IRIs], [(property IRI, object)])] of the scene, in document order."""
    base = scene_iri(scene.name) + "#"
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


def _ontology_header(scene: Scene):
    iri = scene_iri(scene.name)
    return iri, [(OWL + "imports", ("iri", ONTOLOGY_IRI)),
                 (RDFS + "label", _str(f"scene {scene.name}")),
                 (RDFS + "comment", _str(f"The scene {scene.name} formulated as individuals of the "
                                            "ontoplan ontology (ontoplan formulate)."))]


def _triples(scene: Scene):
    """Every triple of the formulated scene (the ontology header, its individuals), in the
    order scene_to_owl writes them."""
    iri, header = _ontology_header(scene)
    yield iri, RDF_TYPE, ("iri", OWL + "Ontology")
    for p, o in header:
        yield iri, p, o
    for s, classes, props in _individuals(scene):
        yield s, RDF_TYPE, ("iri", OWL + "NamedIndividual")
        for c in classes:
            yield s, RDF_TYPE, ("iri", c)
        for p, o in props:
            yield s, p, o


def scene_to_graph(scene: Scene):
    """The scene's triples as an rdflib Graph."""
    from rdflib import Graph, Literal, Namespace, URIRef

    g = Graph()
    g.bind("op", Namespace(OP))
    g.bind("owl", Namespace(OWL))
    g.bind("xsd", Namespace(XSD))

    def obj(o):
        if o[0] == "iri":
            return URIRef(o[1])
        return Literal(o[1], datatype=URIRef(o[2])) if o[2] else Literal(o[1])

    for s, p, o in _triples(scene):
        g.add((URIRef(s), URIRef(p), obj(o)))
    return g


_NT_ESCAPES = str.maketrans({"\\": "\\\\", '"': '\\"', "\n": "\\n", "\r": "\\r"})


def scene_to_ntriples(scene: Scene) -> str:
    """The same triples as N-Triples: what the rule base loads (kb.local). SWI-Prolog reads
    N-Triples with a parser in C, in about two thirds of the time of the same triples as
    RDF/XML, whose parser is written in Prolog (3.7 s for the 10^5 triples of a scene of 10^4
    bodies here)."""
    lines = [f"<{s}> <{p}> <{o[1]}> ." if o[0] == "iri" else
             f'<{s}> <{p}> "{o[1].translate(_NT_ESCAPES)}"^^<{o[2]}> .'
             for s, p, o in _triples(scene)]
    return "\n".join(lines) + "\n"


def _qname(iri: str) -> str:
    for prefix, ns in (("op", OP), ("rdfs", RDFS), ("owl", OWL), ("rdf", RDF)):
        if iri.startswith(ns):
            return f"{prefix}:{iri[len(ns):]}"
    raise ValueError(iri)


def _element(p: str, o: tuple) -> str:
    q = _qname(p)
    if o[0] == "iri":
        return f"        <{q} rdf:resource={quoteattr(o[1])}/>"
    dt = f" rdf:datatype={quoteattr(o[2])}" if o[2] else ""
    return f"        <{q}{dt}>{escape(o[1])}</{q}>"


def scene_to_owl(scene: Scene) -> str:
    """The scene ontology as RDF/XML (Protégé's layout: one owl:NamedIndividual element each)."""
    iri, header = _ontology_header(scene)
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f"<rdf:RDF xmlns={quoteattr(iri + '#')}",
        f"     xml:base={quoteattr(iri)}",
        f'     xmlns:op="{OP}"',
        f'     xmlns:owl="{OWL}"',
        f'     xmlns:rdf="{RDF}"',
        '     xmlns:xml="http://www.w3.org/XML/1998/namespace"',
        f'     xmlns:xsd="{XSD}"',
        f'     xmlns:rdfs="{RDFS}">',
        f"    <owl:Ontology rdf:about={quoteattr(iri)}>",
        *(_element(p, o) for p, o in header),
        "    </owl:Ontology>",
        "",
        "    <!-- Individuals: the scene, its workspace, robot, bodies, propositional regions and task -->",
        "",
    ]
    for s, classes, props in _individuals(scene):
        lines.append(f"    <owl:NamedIndividual rdf:about={quoteattr(s)}>")
        lines += [f"        <rdf:type rdf:resource={quoteattr(c)}/>" for c in classes]
        lines += [_element(p, o) for p, o in props]
        lines += ["    </owl:NamedIndividual>", ""]
    lines.append("</rdf:RDF>")
    return "\n".join(lines) + "\n"


_CATALOG_NS = "urn:oasis:names:tc:entity:xmlns:xml:catalog"


def catalog_xml(mapping: dict[str, str], keep: dict[str, tuple[str, str]] | None = None) -> str:
    """A Protégé (OASIS XML catalog) file mapping ontology IRIs to file names beside it; `keep`
    holds other entries, {IRI: (id, uri)}, of a catalog that was there before."""
    entries = dict(keep or {})
    entries.update({iri: ("ontoplan formulate", uri) for iri, uri in mapping.items()})
    lines = "\n".join(f"    <uri id={quoteattr(i)} name={quoteattr(iri)} uri={quoteattr(uri)}/>"
                      for iri, (i, uri) in entries.items())
    return ('<?xml version="1.0" encoding="UTF-8" standalone="no"?>\n'
            f'<catalog prefer="public" xmlns="{_CATALOG_NS}">\n{lines}\n</catalog>\n')


def _catalog_entries(path: Path) -> dict[str, tuple[str, str]]:
    """The <uri> entries of an existing catalog, {IRI: (id, uri)}; {} if there is none or it is broken."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError):
        return {}
    return {el.get("name"): (el.get("id", ""), el.get("uri"))
            for el in root.iter(f"{{{_CATALOG_NS}}}uri") if el.get("name") and el.get("uri")}


def write_owl(scene: Scene, path: str | Path) -> dict:
    """Write the scene ontology to `path`, and beside it a copy of ontoplan.owl and a
    catalog-v001.xml resolving the import to it (so Protégé opens the file from that folder).
    Returns {"owl": path, "imports": {IRI: path}, "catalog": path, "individuals": n}."""
    path = Path(path)
    folder = path.parent
    ontology_copy = folder / ONTOLOGY_FILE.name
    if path.name in (ONTOLOGY_FILE.name, CATALOG_FILE):
        raise BadInput(f"the scene file cannot be named {path.name}: that file is written beside it",
                       str(path))
    try:
        folder.mkdir(parents=True, exist_ok=True)
        path.write_text(scene_to_owl(scene), encoding="utf-8")
        if ontology_copy.resolve() != ONTOLOGY_FILE.resolve():
            shutil.copyfile(ONTOLOGY_FILE, ontology_copy)
        catalog = folder / CATALOG_FILE  # entries of a catalog already there are kept
        catalog.write_text(catalog_xml({ONTOLOGY_IRI: ontology_copy.name}, _catalog_entries(catalog)),
                           encoding="utf-8")
    except OSError as exc:
        raise BadInput(f"cannot write: {exc.strerror or exc}", str(path)) from None
    return {"owl": str(path), "imports": {ONTOLOGY_IRI: str(ontology_copy)},
            "catalog": str(catalog), "individuals": len(_individuals(scene))}


# --- reading ----------------------------------------------------------------------------------


def _short(iri) -> str:
    s = str(iri)
    if "#" in s:
        return s.rsplit("#", 1)[1]
    return s.rstrip("/").rsplit("/", 1)[-1]


def _local_name(iri) -> str:
    """A body's or region's name: its IRI's fragment, without a disambiguating suffix."""
    name = _short(iri)
    for suffix in (".body", ".region"):
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return name


def _prop(iri: str) -> str:
    return "op:" + iri[len(OP):] if iri.startswith(OP) else f"<{iri}>"


class _Lit(NamedTuple):
    """An RDF literal: lexical form, datatype IRI (or None), language tag (or None)."""

    lexical: str
    datatype: str | None = None
    lang: str | None = None

    def __str__(self):
        return self.lexical


class _BNode(str):
    """A blank node (IRIs are plain str)."""


class _Graph:
    """The triples of one file, indexed by subject and by (predicate, object)."""

    def __init__(self, triples):
        self.by_subject: dict = {}
        self.by_po: dict = {}
        self.size = 0
        for s, p, o in triples:
            objs = self.by_subject.setdefault(s, {}).setdefault(p, [])
            if o not in objs:
                objs.append(o)
                self.by_po.setdefault((p, o), []).append(s)
                self.size += 1

    def objects(self, s, p) -> list:
        return self.by_subject.get(s, {}).get(p, [])

    def subjects(self, p, o) -> list:
        return self.by_po.get((p, o), [])


class _Reader:
    """The parsed triples with lookups that raise OntologyError naming individual and property."""

    def __init__(self, graph: _Graph, source: str):
        self.g = graph
        self.source = source

    def fail(self, message: str):
        raise OntologyError(message, self.source)

    def values(self, s, prop: str) -> list:
        return self.g.objects(s, prop)

    def literal(self, s, prop: str, *, required=True):
        vals = self.values(s, prop)
        if not vals:
            if required:
                self.fail(f"individual {_short(s)} has no {_prop(prop)}")
            return None
        if len(vals) > 1:
            shown = ", ".join(sorted(repr(str(v)) for v in vals))
            self.fail(f"individual {_short(s)} has {len(vals)} values of {_prop(prop)} ({shown}); "
                      "it takes one")
        [v] = vals
        if not isinstance(v, _Lit):
            self.fail(f"individual {_short(s)}: {_prop(prop)} must be a literal value, not <{v}>")
        return v

    def number(self, s, prop: str, *, required=True):
        v = self.literal(s, prop, required=required)
        if v is None:
            return None
        text = v.lexical.strip()
        try:
            x = float(text)
        except ValueError:
            self.fail(f"individual {_short(s)}: {_prop(prop)} is not a number: {v.lexical!r}")
        return int(text) if re.fullmatch(r"[+-]?\d+", text) else x

    def string(self, s, prop: str, *, required=True):
        v = self.literal(s, prop, required=required)
        return None if v is None else v.lexical

    def _individuals(self, s, prop, found):
        for o in found:
            if isinstance(o, _Lit):
                self.fail(f"individual {_short(s)}: {_prop(prop)} must name an individual, "
                          f"not the literal {o.lexical!r}")

    def link(self, scene, prop: str, classes, what: str, *, required=True):
        """The one individual `scene prop ?x`, else the one individual typed with `classes`."""
        linked = set(self.values(scene, prop))
        self._individuals(scene, prop, linked)
        if not linked:
            linked = self.typed(classes)
        if not linked:
            if required:
                self.fail(f"individual {_short(scene)} has no {_prop(prop)} "
                          f"(and there is no individual of class {what})")
            return None
        if len(linked) > 1:
            names = ", ".join(sorted(_short(o) for o in linked))
            self.fail(f"individual {_short(scene)}: more than one {what} ({names}) for {_prop(prop)}")
        return next(iter(linked))

    def typed(self, classes) -> set:
        found = set()
        for c in classes:
            found.update(self.g.subjects(RDF_TYPE, c))
        return found

    def types(self, s) -> set[str]:
        return {str(o) for o in self.g.objects(s, RDF_TYPE)}

    def members(self, scene, prop: str, classes) -> list:
        """Individuals linked from the scene by `prop` or typed with `classes`, in list order."""
        found = set(self.values(scene, prop))
        self._individuals(scene, prop, found)
        found |= self.typed(classes)

        def key(ind):
            idx = self.number(ind, OP + "listIndex", required=False)
            if idx is not None and not isinstance(idx, int):
                self.fail(f"individual {_short(ind)}: op:listIndex is not an integer: {idx!r}")
            return (idx is None, idx if idx is not None else 0, _local_name(ind), str(ind))

        return sorted(found, key=key)


_POLYGON_RE = re.compile(r"^\s*POLYGON\s*\(\s*\((.*)\)\s*\)\s*$", re.IGNORECASE | re.DOTALL)


def parse_polygon_wkt(text: str) -> list[list[float]]:
    """The points of a WKT `POLYGON ((x y, ...))` (outer ring, closing point dropped); ValueError."""
    m = _POLYGON_RE.match(text)
    if not m or "(" in m.group(1) or ")" in m.group(1):
        raise ValueError("expected POLYGON ((x y, x y, ...)) with one ring")
    pts = []
    for item in m.group(1).split(","):
        parts = item.split()
        if len(parts) != 2:
            raise ValueError(f"expected a point 'x y', got {item.strip()!r}")
        try:
            pts.append([float(parts[0]), float(parts[1])])
        except ValueError:
            raise ValueError(f"not a number in point {item.strip()!r}") from None
    if len(pts) > 1 and pts[0] == pts[-1]:
        pts.pop()
    return pts


# A small RDF/XML parser over ElementTree (C-accelerated): the whole RDF/XML grammar but XML
# literals and reification (rdf:parseType="Literal", rdf:ID on a property element), for which
# rdflib's parser is used instead. It turns a scene file into triples in about a millisecond.

def _rdflib_triples(text: str, source: str) -> list:
    from rdflib import BNode, Graph, Literal

    # rdflib logs a literal it cannot convert (`"heavy"^^xsd:double`) as a warning with its
    # traceback; the reader below reports such a value itself, naming individual and property
    logging.getLogger("rdflib.term").setLevel(logging.ERROR)

    g = Graph()
    try:
        g.parse(data=text, format="xml")
    except Exception as exc:  # rdflib's RDF/XML errors carry the position in their message
        msg = str(exc).strip() or type(exc).__name__
        m = re.match(r"^\S*?:(\d+):(\d+): (.*)$", msg, re.DOTALL)
        if m:
            msg = f"at line {m.group(1)}, column {int(m.group(2)) + 1}: {m.group(3)}"
        raise OntologyError(f"not valid RDF/XML {msg}" if m else f"not valid RDF/XML: {msg}", source) from None

    def term(t):
        if isinstance(t, Literal):
            return _Lit(str(t), str(t.datatype) if t.datatype else None, t.language)
        if isinstance(t, BNode):
            return _BNode("_:" + str(t))
        return str(t)

    return [(term(s), str(p), term(o)) for s, p, o in g]


_ENTITY_EXTERNAL = re.compile(r"<!ENTITY\s+%?\s*\S+\s+(SYSTEM|PUBLIC)\b")


def parse_rdfxml(text: str, source: str = "ontology") -> list:
    """The triples of an RDF/XML document: (s, p, o) with IRIs as str, blank nodes as _BNode,
    literals as _Lit. Raises OntologyError (with the line for XML that is not well formed)."""
    import xml.etree.ElementTree as ET

    head = text.lstrip()[:4096]
    if re.search(r"<Ontology\b[^>]*xmlns=\"http://www\.w3\.org/2002/07/owl#\"", head):
        raise OntologyError("this is OWL/XML; save the ontology as RDF/XML (Protégé: File > Save as > "
                            "RDF/XML Syntax)", source)
    if _ENTITY_EXTERNAL.search(text):
        raise OntologyError("external XML entities are not allowed", source)
    try:  # ElementTree first: its errors name the line and column of XML that is not well formed
        ET.fromstring(text)
    except ET.ParseError as exc:
        line, col = exc.position
        msg = re.sub(r":? line \d+, column \d+$", "", str(exc))
        raise OntologyError(f"not well-formed XML at line {line}, column {col + 1}: {msg}", source) from None
    return _rdflib_triples(text, source)


def scene_from_owl(text: str, source: str = "scene.owl") -> Scene:
    """Read a formulated scene (RDF/XML, possibly edited in Protégé) back into a Scene.

    Raises OntologyError naming the problem (a parse error with its line; the individual and the
    property that is missing or not a number), or SceneError from the shared validation."""
    rd = _Reader(_Graph(parse_rdfxml(text, source)), source)
    scenes = rd.typed([OP + "Scene"])
    if not scenes:
        rd.fail("no individual of class op:Scene (is this a file written by ontoplan formulate?)")
    if len(scenes) > 1:
        rd.fail(f"more than one individual of class op:Scene: {', '.join(sorted(map(_short, scenes)))}")
    [scene] = scenes
    name = rd.string(scene, OP + "sceneName")
    gravity = rd.number(scene, OP + "gravity", required=False)  # absent: kb.scene.GRAVITY

    ws = rd.link(scene, OP + "hasWorkspace", [OP + "Workspace"], "op:Workspace")
    workspace = [rd.number(ws, OP + p) for p in ("xMin", "yMin", "xMax", "yMax")]

    rob = rd.link(scene, OP + "hasRobot", [OP + "Robot", *ROBOT_CLASSES], "op:Robot")
    models = {ROBOT_CLASSES[t] for t in rd.types(rob) if t in ROBOT_CLASSES}
    if len(models) != 1:
        rd.fail(f"individual {_short(rob)} must be of exactly one class of op:SphereRobot, op:CarRobot"
                + (" (it has both)" if models else ""))
    robot = {"model": models.pop(),
             "radius": rd.number(rob, OP + "radius"), "mass": rd.number(rob, OP + "mass"),
             "start": [rd.number(rob, OP + p) for p in ("startX", "startY", "startYaw")],
             "max_force": rd.number(rob, OP + "maxForce"), "max_speed": rd.number(rob, OP + "maxSpeed")}

    bodies = []
    body_inds = rd.members(scene, OP + "hasBody", [OP + "RigidBody", *BODY_CLASSES])
    for ind in body_inds:
        kinds = {BODY_CLASSES[t] for t in rd.types(ind) if t in BODY_CLASSES}
        if len(kinds) != 1:
            rd.fail(f"individual {_short(ind)} must be of class op:FixedBody or op:MovableBody"
                    + (" (it is both, and they are disjoint)" if kinds else ""))
        movable = kinds.pop()
        box = {"center": [rd.number(ind, OP + "centerX"), rd.number(ind, OP + "centerY")],
               "size": [rd.number(ind, OP + "sizeX"), rd.number(ind, OP + "sizeY")]}
        for key, prop in (("height", "height"), ("yaw", "yaw")):
            v = rd.number(ind, OP + prop, required=False)
            if v is not None:
                box[key] = v
        body = {"name": _local_name(ind), "movable": movable, "box": box}
        props = [OP + "mass", OP + "frictionCoefficient", OP + "allowsPushAxis"]
        if movable:
            body["mass"] = rd.number(ind, OP + "mass")
            body["friction"] = rd.number(ind, OP + "frictionCoefficient")
            axes = []
            for a in rd.values(ind, OP + "allowsPushAxis"):
                if str(a) not in AXIS_INDIVIDUALS:
                    rd.fail(f"individual {_short(ind)}: op:allowsPushAxis must be op:AxisX or op:AxisY, "
                            f"not {_short(a)!r}")
                axes.append(AXIS_INDIVIDUALS[str(a)])
            if axes:
                body["push_axes"] = [a for a in ("x", "y") if a in axes]
        else:
            for p in props:
                if rd.values(ind, p):
                    rd.fail(f"individual {_short(ind)} is an op:FixedBody and cannot have {_prop(p)}")
        bodies.append(body)

    regions = []
    for ind in rd.members(scene, OP + "hasRegion", [OP + "PropositionalRegion"]):
        wkt = rd.string(ind, OP + "polygonWKT")
        try:
            polygon = parse_polygon_wkt(wkt)
        except ValueError as exc:
            rd.fail(f"individual {_short(ind)}: op:polygonWKT {wkt!r}: {exc}")
        regions.append({"name": _local_name(ind), "polygon": polygon})

    doc = {"name": name, "workspace": workspace, "robot": robot, "bodies": bodies, "regions": regions}
    if gravity is not None:
        doc["gravity"] = gravity
    task = rd.link(scene, OP + "hasTask", [OP + "Task"], "op:Task", required=False)
    if task is not None:
        doc["formula"] = rd.string(task, OP + "formula")

    try:
        return scene_from_dict(doc, source)
    except SceneError as exc:
        where = _individual_of(exc.where, scene, body_inds, regions, ws, rob)
        raise SceneError(exc.reason, f"{source}: {where}" if where else source) from None


def _individual_of(where: str | None, scene, body_inds, regions, ws, rob) -> str | None:
    """Name the individual behind a scene_from_dict field path, e.g. bodies[2].mass -> box-1."""
    if not where:
        return where
    m = re.match(r"bodies\[(\d+)\]", where)
    if m and int(m.group(1)) < len(body_inds):
        return f"individual {_short(body_inds[int(m.group(1))])} ({where})"
    m = re.match(r"regions\[(\d+)\]", where)
    if m and int(m.group(1)) < len(regions):
        return f"individual {regions[int(m.group(1))]['name']} ({where})"
    if where.startswith("workspace"):
        return f"individual {_short(ws)} ({where})"
    if where.startswith("robot"):
        return f"individual {_short(rob)} ({where})"
    if where == "gravity":
        return f"individual {_short(scene)} ({where})"
    return where
