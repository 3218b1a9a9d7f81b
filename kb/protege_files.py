"""The files of `ontoplan formulate`: the scene's OWL, a copy of the project ontology beside it
and an OASIS XML catalog (`catalog-v001.xml`) that resolves the import to that copy, so that
Protégé opens the scene from its folder."""

from __future__ import annotations

import os
from pathlib import Path
from xml.sax.saxutils import quoteattr

from kb.errors import BadInput
from kb.files import atomic_write, read_regular_file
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


#: The largest catalog or ontology copy read back from the folder written to (ontoplan.owl is
#: some 60 KB).
MAX_READ_BACK = 16 * 1024 * 1024


def _read_back(path: Path, force: bool, where: Path) -> bytes | None:
    """The bytes of a file that `write_owl` finds where it writes, None when there is none.
    What cannot be read as a file (a FIFO, a dangling link) is BadInput naming `where`, or with
    `force` as good as an empty file: it is replaced."""
    if not os.path.lexists(path):
        return None
    try:
        return read_regular_file(path, MAX_READ_BACK)
    except OSError as exc:
        if force:
            return b""
        raise BadInput(f"{path.name} is in the way and cannot be read ({exc.strerror or exc}); "
                       "--force replaces it", str(where)) from None


def _catalog_entries(data: bytes | None) -> dict[str, tuple[str, str]]:
    """The <uri> entries of an existing catalog, {IRI: (id, uri)}; {} if there is none or it is broken."""
    import xml.etree.ElementTree as ET

    if data is None:
        return {}
    try:
        root = ET.fromstring(data)
    except ET.ParseError:
        return {}
    return {el.get("name"): (el.get("id", ""), el.get("uri"))
            for el in root.iter(f"{{{_CATALOG_NS}}}uri") if el.get("name") and el.get("uri")}


def write_owl(scene: Scene, path: str | Path, *, force: bool = False) -> dict:
    """Write the scene ontology to `path`, and beside it a copy of ontoplan.owl and a
    catalog-v001.xml resolving the import to it (so Protégé opens the file from that folder).
    Each file is replaced atomically, never written through a symbolic link (kb.files). An
    ontoplan.owl already there that is not the project's ontology (edited in Protégé, say, or a
    link to another file) is refused (BadInput) unless `force`, which replaces it.
    Returns {"owl": path, "imports": {IRI: path}, "catalog": path, "individuals": n}."""
    path = Path(path)
    folder = path.parent
    ontology_copy = folder / ONTOLOGY_FILE.name
    if path.name in (ONTOLOGY_FILE.name, CATALOG_FILE):
        raise BadInput(f"the scene file cannot be named {path.name}: that file is written beside it",
                       str(path))
    catalog = folder / CATALOG_FILE
    for target in (path, ontology_copy, catalog):  # checked before any is written: all or none
        if target.is_dir():
            raise BadInput(f"cannot write {target.name}: {str(target)!r} is not a file", str(path))
    ontology = ONTOLOGY_FILE.read_bytes()
    there = _read_back(ontology_copy, force, path)
    if there is not None and there != ontology and not force:
        raise BadInput(f"{ontology_copy.name} in {str(folder)!r} is not the project's ontology (edited?); "
                       "--force replaces it", str(path))
    old_catalog = _read_back(catalog, force, path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write(path, scene_to_owl(scene).encode("utf-8"))
        if there != ontology:
            atomic_write(ontology_copy, ontology)
        atomic_write(catalog, catalog_xml({ONTOLOGY_IRI: ontology_copy.name},
                                          _catalog_entries(old_catalog)).encode("utf-8"))
    except OSError as exc:
        raise BadInput(f"cannot write: {exc.strerror or exc}", str(path)) from None
    return {"owl": str(path), "imports": {ONTOLOGY_IRI: str(ontology_copy)},
            "catalog": str(catalog), "individuals": len(individuals(scene))}
