"""Reading a formulated scene back from RDF/XML, possibly edited in Protégé (`scene_from_owl`).

Reading needs only the scene file's own triples, never the imported ontology: the few facts of K
it relies on (which classes are bodies, robots, regions) are known in kb.formulation. The file is
parsed by rdflib (after ElementTree, whose errors name the line and column of XML that is not
well formed) into triples indexed by subject and by predicate and object, and everything read is
turned into the contract's scene document and validated by `kb.scene.scene_from_dict`, so a
scene read from OWL obeys exactly the rules of a YAML one."""

from __future__ import annotations

import logging
import re
from typing import NamedTuple

from kb.errors import LimitExceeded, OntologyError, SceneError
from kb.formulation import AXIS_INDIVIDUALS, BODY_CLASSES, OP, RDF_TYPE, ROBOT_CLASSES
from kb.limits import MAX_DOCUMENT_DEPTH
from kb.scene import Scene, scene_from_dict
from kb.wkt import parse_polygon_wkt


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


def _rdflib_triples(text: str, source: str) -> list:
    try:
        from rdflib import BNode, Graph, Literal
    except ImportError:  # a planner-only install (pyproject.toml's extra `planner`)
        raise OntologyError("reading an OWL file needs rdflib, which this install lacks (pip install "
                            "'ontoplan[knowledge]'); give the scene as YAML or JSON", source) from None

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
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        line, col = exc.position
        msg = re.sub(r":? line \d+, column \d+$", "", str(exc))
        raise OntologyError(f"not well-formed XML at line {line}, column {col + 1}: {msg}", source) from None
    _check_depth(root, source)
    return _rdflib_triples(text, source)


def _check_depth(root, source: str) -> None:
    """Refuse elements nested deeper than MAX_DOCUMENT_DEPTH (rdflib's RDF/XML parser takes
    seconds for a few thousand levels; a formulated scene has four). The walk is iterative."""
    stack = [(root, 1)]
    while stack:
        element, depth = stack.pop()
        if depth > MAX_DOCUMENT_DEPTH:
            raise LimitExceeded(f"XML elements nested deeper than {MAX_DOCUMENT_DEPTH} levels "
                                f"(<{element.tag.rsplit('}', 1)[-1]}>)", source, limit=MAX_DOCUMENT_DEPTH)
        stack.extend((child, depth + 1) for child in element)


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
