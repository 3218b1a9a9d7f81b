"""Reading a scene from a file or a text of any of the three formats of docs/CONTRACT.md, section 1:
YAML, JSON, or the OWL (RDF/XML) of `ontoplan formulate`, told apart by their content. It sits
above kb.scene (the model, which validates a document) and kb.owl_reader (which reads OWL into
such a document), so that the model knows nothing of files or of OWL."""

from __future__ import annotations

import json
from pathlib import Path

import yaml

from kb.errors import LimitExceeded, SceneError
from kb.files import FileTooLarge, read_regular_file
from kb.limits import MAX_SCENE_FILE_BYTES, read_json, read_yaml
from kb.owl_reader import scene_from_owl
from kb.scene import Scene, scene_from_dict


def load_scene(path: str | Path) -> Scene:
    """Read a scene from YAML, JSON or OWL (RDF/XML written by `ontoplan formulate`): a regular
    file of at most MAX_SCENE_FILE_BYTES (kb.files: a FIFO or a device is refused, not waited on)."""
    path = Path(path)
    try:
        text = read_regular_file(path, MAX_SCENE_FILE_BYTES).decode("utf-8")
    except FileTooLarge as exc:
        raise LimitExceeded(str(exc), str(path), limit=exc.limit) from None
    except FileNotFoundError:
        raise SceneError("no such file", str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"cannot read: {exc}", str(path)) from None
    return parse_scene_text(text, str(path))


def parse_scene_text(text: str, source: str = "scene") -> Scene:
    """Parse scene text of any of the three formats, told apart by their content (after a byte
    order mark, which some editors write and which would hide an OWL file's `<?xml`)."""
    text = text.removeprefix("\ufeff")
    head = text.lstrip()[:512]
    if head.startswith("<") and ("rdf:RDF" in head or "<?xml" in head or "Ontology" in head):
        return scene_from_owl(text, source)
    try:
        doc = read_json(text) if head.startswith("{") else read_yaml(text)
    except (json.JSONDecodeError, yaml.YAMLError) as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else (
            f"line {exc.lineno}" if isinstance(exc, json.JSONDecodeError) else None)
        raise SceneError(f"not valid YAML/JSON: {getattr(exc, 'problem', None) or exc}", where) from None
    return scene_from_dict(doc, source)
