"""The in-process knowledge base (`kb.local.LocalKnowledgeBase`) behind the service.

The knowledge base names a loaded scene by its name plus a hash of its content, and loading a
scene it holds already is free; so every question loads the scene it is about (stored or sent
inline) and asks with the id that load returns, holding the scene loaded while it asks (the
knowledge base unloads the least recently used scenes). Nothing here caches what the knowledge
base holds, so an edited scene can never be answered with its old knowledge.

Every question runs under a time limit (`time_limit` seconds for all its goals, loading
included: kb.engine.deadline); one that takes longer is stopped and answered 503. Loading a
scene that is not loaded yet and running a Prolog query count as expensive (api.admission).
"""

from __future__ import annotations

import threading
from contextlib import contextmanager
from pathlib import Path

from api.admission import heavy
from api.problems import Problem
from api.store import SceneRecord, SceneStore
from kb.engine import Compound, PString, Var, deadline, get_engine
from kb.scene import Scene

QUERY_RULES = Path(__file__).resolve().parent / "query.pl"


class Knowledge:
    """Reasoning and Prolog queries over the stored scenes, answered in this process; each
    question within `time_limit` seconds."""

    def __init__(self, store: SceneStore, time_limit: float = 10.0):
        self.store = store
        self.time_limit = time_limit
        self._kb = None
        self._query_loaded = False
        self._query_lock = threading.Lock()
        self._kb_lock = threading.Lock()

    @property
    def kb(self):
        if self._kb is None:
            with self._kb_lock:  # made once, whichever of the warm-up and a request comes first
                if self._kb is None:
                    from kb.local import LocalKnowledgeBase  # imported late: it starts SWI-Prolog

                    self._kb = LocalKnowledgeBase()
        return self._kb

    def stored(self, scene_id: str) -> SceneRecord:
        """The record stored under `scene_id` (its scene and revision, read together); 404 when
        there is none."""
        record = self.store.get(scene_id)
        if record is None:
            raise Problem(404, "unknown-scene", f"no scene with id {scene_id!r} is stored "
                          f"(GET /v1/scenes lists them)", field="scene_id")
        return record

    def stored_scene(self, scene_id: str) -> Scene:
        return self.stored(scene_id).scene

    @contextmanager
    def _using(self, scene: Scene, seconds: float):
        """The scene's knowledge-base id, the scene held loaded and this thread's goals under a
        deadline of `seconds` for the block; a scene to load is an expensive request."""
        with deadline(seconds):
            if not self.kb.holds(scene):
                heavy()
            with self.kb.using(scene) as scene_id:
                yield scene_id

    def load(self, scene: Scene) -> None:
        """Load `scene` into the knowledge base: what the rules refuse raises BadInput."""
        with self._using(scene, self.time_limit):
            pass

    def ask(self, question: str, scene: Scene, *args, **kwargs):
        """The knowledge base's answer to `question` (evaluate, inference, validity, validity_batch) on `scene`."""
        with self._using(scene, self.time_limit) as scene_id:
            return getattr(self.kb, question)(scene_id, *args, **kwargs)

    def query(self, goal: str, *, limit: int, time_limit: float, scene: Scene | None = None):
        """Run a read-only Prolog goal (api/query.pl); with `scene`, its variable `Scene` is
        bound to the scene's knowledge-base id. Returns the result term of run_query/5."""
        heavy()
        if scene is None:
            return self._run_query(goal, [], limit, time_limit)
        with self._using(scene, self.time_limit + time_limit) as scene_id:
            self.kb.with_graph(scene_id)  # the goal may read the scene's triples
            return self._run_query(goal, [("Scene", scene_id)], limit, time_limit)

    def _run_query(self, goal: str, presets: list, limit: int, time_limit: float):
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

    def warm_up(self) -> None:
        """Load the rule base and the query rules now (a second or two), so that the first
        request does not spend them beyond its time limit."""
        self._run_query("true", [], 1, 1.0)

    def offered_predicates(self) -> list[dict]:
        self.warm_up()  # make sure query.pl is loaded
        found = get_engine().all("api_query", "offered_predicate", Var(), Var(), Var())
        return [{"name": name, "arity": arity, "description": str(text)} for name, arity, text in found]
