"""A formulated scene as N-Triples, the text the rule base loads into its triple store (kb.local,
when a query reads a scene's triples): the triples of kb.formulation, one a line. SWI-Prolog reads N-Triples with a parser written in C, RDF/XML with
one written in Prolog, which takes longer for the same triples (bench/README.md, large scenes)."""

from __future__ import annotations

from kb.formulation import triples
from kb.scene import Scene

_NT_ESCAPES = str.maketrans({"\\": "\\\\", '"': '\\"', "\n": "\\n", "\r": "\\r"})


def scene_to_ntriples(scene: Scene, iri: str | None = None) -> str:
    """The scene's triples as N-Triples, its individuals those of the ontology `iri` (default:
    the scene's own, formulation.scene_iri)."""
    lines = [f"<{s}> <{p}> <{o[1]}> ." if o[0] == "iri" else
             f'<{s}> <{p}> "{o[1].translate(_NT_ESCAPES)}"^^<{o[2]}> .'
             for s, p, o in triples(scene, iri)]
    return "\n".join(lines) + "\n"
