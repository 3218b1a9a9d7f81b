"""The in-process knowledge base (`kb.local.LocalKnowledgeBase`) behind the service.

The knowledge base names a loaded scene by its name plus a hash of its content, and loading a
scene it holds already is free; so every question loads the scene it is about (stored or sent
inline) and asks with the id that load returns. Nothing here caches what the knowledge base
holds, so an edited scene can never be answered with its old knowledge.
"""

from __future__ import annotations

import threading
from pathlib import Path

from api.problems import Problem
from api.store import SceneStore
from kb.engine import Compound, PString, Var, get_engine
from kb.scene import Scene

QUERY_RULES = Path(__file__).resolve().parent / "query.pl"


class Knowledge:
    """Reasoning and Prolog queries over the stored scenes, answered in this process."""

    def __init__(self, store: SceneStore):
        self.store = store
        self._kb = None
        self._query_loaded = False
        self._query_lock = threading.Lock()

    @property
    def kb(self):
        if self._kb is None:
            from kb.local import LocalKnowledgeBase  # imported late: it starts SWI-Prolog

            self._kb = LocalKnowledgeBase()
        return self._kb

    def stored_scene(self, scene_id: str) -> Scene:
        record = self.store.get(scene_id)
        if record is None:
            raise Problem(404, "unknown-scene", f"no scene with id {scene_id!r} is stored "
                          f"(GET /v1/scenes lists them)", field="scene_id")
        return record.scene

    def load(self, scene: Scene) -> str:
        """Load `scene` into the knowledge base (what the rules refuse raises BadInput); its
        knowledge-base id."""
        return self.kb.load(scene)

    def ask(self, question: str, scene: Scene, *args, **kwargs):
        """The knowledge base's answer to `question` (evaluate, inference, validity, validity_batch) on `scene`."""
        return getattr(self.kb, question)(self.load(scene), *args, **kwargs)

    def query(self, goal: str, *, limit: int, time_limit: float, scene: Scene | None = None):
        """Run a read-only Prolog goal (api/query.pl); with `scene`, its variable `Scene` is
        bound to the scene's knowledge-base id. Returns the result term of run_query/5."""
        presets = [] if scene is None else [("Scene", self.load(scene))]
        engine = get_engine()
        with self._query_lock:
            if not self._query_loaded:
                self.kb  # the rule base first: query.pl declares its predicates safe
                engine.consult(QUERY_RULES)
                self._query_loaded = True
        (result,) = engine.once("api_query", "run_query", PString(goal),
                                [Compound("-", name, value) for name, value in presets],
                                limit, float(time_limit), Var())
        return result

    def offered_predicates(self) -> list[dict]:
        self.query("true", limit=1, time_limit=1.0)  # make sure query.pl is loaded
        found = get_engine().all("api_query", "offered_predicate", Var(), Var(), Var())
        return [{"name": name, "arity": arity, "description": str(text)} for name, arity, text in found]
