"""The files of `ontoplan formulate`: the scene's OWL, a copy of the project ontology beside it
and an OASIS XML catalog (`catalog-v001.xml`) that resolves the import to that copy, so that
Protégé opens the scene from its folder."""

from __future__ import annotations

import shutil
from pathlib import Path
from xml.sax.saxutils import quoteattr

from kb.errors import BadInput
from kb.formulation import ONTOLOGY_FILE, ONTOLOGY_IRI, individuals
from kb.rdfxml_writer import scene_to_owl
from kb.scene import Scene

CATALOG_FILE = "catalog-v001.xml"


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
    catalog = folder / CATALOG_FILE
    for target in (path, ontology_copy, catalog):  # checked before any is written: all or none
        if target.exists() and not target.is_file():
            raise BadInput(f"cannot write {target.name}: {str(target)!r} is not a file", str(path))
    try:
        folder.mkdir(parents=True, exist_ok=True)
        path.write_text(scene_to_owl(scene), encoding="utf-8")
        if ontology_copy.resolve() != ONTOLOGY_FILE.resolve():
            shutil.copyfile(ONTOLOGY_FILE, ontology_copy)
        catalog.write_text(catalog_xml({ONTOLOGY_IRI: ontology_copy.name}, _catalog_entries(catalog)),
                           encoding="utf-8")  # entries of a catalog already there are kept
    except OSError as exc:
        raise BadInput(f"cannot write: {exc.strerror or exc}", str(path)) from None
    return {"owl": str(path), "imports": {ONTOLOGY_IRI: str(ontology_copy)},
            "catalog": str(catalog), "individuals": len(individuals(scene))}
