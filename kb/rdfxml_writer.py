"""A formulated scene as RDF/XML, laid out the way Protégé does (one owl:NamedIndividual element
per individual): the triples of kb.formulation written as text directly, without building an
rdflib graph and serializing it, since the service writes a scene's OWL whenever it is asked."""

from __future__ import annotations

from xml.sax.saxutils import escape, quoteattr

from kb.formulation import OP, OWL, RDF, RDFS, XSD, individuals, ontology_header
from kb.scene import Scene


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
    iri, header = ontology_header(scene)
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
    for s, classes, props in individuals(scene):
        lines.append(f"    <owl:NamedIndividual rdf:about={quoteattr(s)}>")
        lines += [f"        <rdf:type rdf:resource={quoteattr(c)}/>" for c in classes]
        lines += [_element(p, o) for p, o in props]
        lines += ["    </owl:NamedIndividual>", ""]
    lines.append("</rdf:RDF>")
    return "\n".join(lines) + "\n"
