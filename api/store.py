"""Scenes kept on disk, one JSON file per scene, so that they survive a restart.

A record is `{"id", "revision", "source": "json"|"owl", "scene": <scene document>, "owl": <the
uploaded RDF/XML or null>}`: the uploaded OWL is kept verbatim so that what Protégé wrote (its
annotations, layout) comes back unchanged from `GET /v1/scenes/{id}/ontology`. One file per record
means one `os.replace` per change: a write is atomic, a crash leaves the old or the new record.
"""

from __future__ import annotations

import json
import logging
import os
import re
import threading
from dataclasses import dataclass
from pathlib import Path

from kb.errors import BadInput
from kb.files import atomic_write, read_regular_file
from kb.limits import MAX_NAME_LENGTH, read_json, shown
from kb.scene import Scene, scene_from_dict

ID_RE = re.compile(r"[a-z0-9-]{1,%d}" % MAX_NAME_LENGTH)
log = logging.getLogger("ontoplan.api")


@dataclass(frozen=True)
class SceneRecord:
    id: str
    revision: int
    source: str
    scene: Scene
    owl: str | None

    def summary(self) -> dict:
        return {"id": self.id, "revision": self.revision, "name": self.scene.name, "source": self.source}


def default_data_dir() -> Path:
    """`$XDG_DATA_HOME/ontoplan`, or `~/.local/share/ontoplan`."""
    base = os.environ.get("XDG_DATA_HOME") or os.path.join(os.path.expanduser("~"), ".local", "share")
    return Path(base) / "ontoplan"


#: The largest record file read: a scene body and its OWL are at most 4 MiB each as uploaded.
MAX_RECORD_BYTES = 64 * 1024 * 1024


def _read_record(path: Path) -> str:
    """The text of a record file; OSError for what is not a regular file of at most
    MAX_RECORD_BYTES (a FIFO, whose open would wait for a writer forever, a device that never
    ends, a directory)."""
    return read_regular_file(path, MAX_RECORD_BYTES).decode("utf-8")


def _record(scene_id: str, doc) -> SceneRecord:
    """The record of a file's document; ValueError when it is not one, or is another id's
    (a record written by hand, or copied under another name, would answer for the wrong id)."""
    if not isinstance(doc, dict):
        raise ValueError("not a JSON object")
    if doc.get("id") != scene_id:
        raise ValueError(f"its id {shown(doc.get('id'))} is not its file's name")
    revision = doc.get("revision")
    if type(revision) is not int or not 1 <= revision <= 2**53:
        raise ValueError(f"its revision {shown(revision)} is not a number of 1 or more")
    if doc.get("source") not in ("json", "owl"):
        raise ValueError(f"its source {shown(doc.get('source'))} is not 'json' or 'owl'")
    owl = doc.get("owl")
    if owl is not None and not isinstance(owl, str):
        raise ValueError("its owl is not a text")
    scene = scene_from_dict(doc["scene"], source=f"scene {scene_id}")
    if scene.name != scene_id:
        raise ValueError(f"its scene is named {scene.name!r}")
    return SceneRecord(scene_id, revision, doc["source"], scene, owl)


class Unwritable(OSError):
    """What stands in a record's place cannot be replaced or removed (a directory, say)."""


class SceneStore:
    """The scene records under `root/scenes/`; safe to use from several threads. Parsed records
    are kept while their file is unchanged (same inode, size and modification time; a write
    replaces the file), so a question about a stored scene does not validate it again."""

    def __init__(self, root: str | Path):
        self.dir = Path(root) / "scenes"
        self.dir.mkdir(parents=True, exist_ok=True)
        self._lock = threading.Lock()
        self._parsed: dict[str, tuple[tuple | None, SceneRecord | None]] = {}

    def _path(self, scene_id: str) -> Path | None:
        return self.dir / f"{scene_id}.json" if ID_RE.fullmatch(scene_id) else None

    def get(self, scene_id: str) -> SceneRecord | None:
        """The record stored under `scene_id`; None when there is none, or when its file cannot
        be read as a record (a file damaged or put there by hand: logged once per version of
        the file, and a PUT of that id replaces it)."""
        path = self._path(scene_id)
        if path is None:
            return None
        version = None
        try:
            st = path.stat()
            version = (st.st_ino, st.st_size, st.st_mtime_ns)
            cached = self._parsed.get(scene_id)
            if cached is not None and cached[0] == version:
                return cached[1]
            text = _read_record(path)
        except FileNotFoundError:
            self._parsed.pop(scene_id, None)
            return None
        except (OSError, UnicodeDecodeError) as exc:
            return self._unreadable(scene_id, version, exc)
        try:
            record = _record(scene_id, read_json(text))
        except (ValueError, KeyError, TypeError, BadInput) as exc:  # JSON errors are ValueErrors
            return self._unreadable(scene_id, version, exc)
        self._parsed[scene_id] = (version, record)
        return record

    def _unreadable(self, scene_id: str, version: tuple | None, exc: Exception) -> None:
        cached = self._parsed.get(scene_id)
        if cached is None or cached[0] != version:
            log.warning("scene file %s is not a scene record, ignored: %s",
                        self._path(scene_id), shown(str(exc)))
        self._parsed[scene_id] = (version, None)
        return None

    def list(self) -> list[SceneRecord]:
        """The records that can be read (see `get`), by id."""
        records = (self.get(p.stem) for p in sorted(self.dir.glob("*.json")))
        return [r for r in records if r is not None]

    def put(self, scene: Scene, *, owl: str | None = None, create_only: bool = False) -> tuple[SceneRecord, bool]:
        """Store `scene` under its name (replacing the record there unless `create_only`).
        Returns the record now stored and whether it changed: storing what is already there
        (same scene, same OWL) keeps the revision."""
        with self._lock:
            old = self.get(scene.name)
            source = "owl" if owl is not None else "json"
            if old is not None and old.scene.to_dict() == scene.to_dict() and old.owl == owl:
                return old, False
            if old is not None and create_only:
                raise FileExistsError(scene.name)
            record = SceneRecord(scene.name, (old.revision + 1) if old else 1, source, scene, owl)
            doc = {"id": record.id, "revision": record.revision, "source": source,
                   "scene": scene.to_dict(), "owl": owl}
            try:
                atomic_write(self._path(scene.name), json.dumps(doc, indent=1).encode("utf-8"), mode=0o600)
            except IsADirectoryError as exc:
                raise Unwritable(exc.errno, f"{self._path(scene.name).name} is a directory") from None
            return record, True

    def delete(self, scene_id: str) -> bool:
        path = self._path(scene_id)
        with self._lock:
            self._parsed.pop(scene_id, None)
            try:
                path.unlink() if path else None
            except FileNotFoundError:
                return False
            except IsADirectoryError as exc:
                raise Unwritable(exc.errno, f"{path.name} is a directory") from None
            return path is not None
