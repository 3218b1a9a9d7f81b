"""`LocalKnowledgeBase`: the KnowledgeBase of planner_backend/system.py in this process.

Every answer is one query to the rule base (prolog_rules/), made through the process's SWI-Prolog
with the values passed as terms; the typed results are turned into the JSON of
ARCHITECTURE.md ("Knowledge answers"). Loading hands the rules the facts of the scene's
individuals as one term (scene_kb:assert_scene/2: what the rules would read from its OWL), and the
geometric facts of its regions (kb.geometry); the scene's triples, its formulation as OWL
(kb.formulation, as N-Triples), go into its own graph of the semweb store only when a goal is to
read them (`with_graph`: /v1/query). Scene ids are the scene's name plus a short hash of its
content, so loading the same scene again is free and an edited scene gets a new id.

In the triple store a scene's individuals are named in an ontology of a *slot*
(`http://www.ontoplan.org/scenes/loaded/<slot>.owl#<name>`), numbered from 0 and taken again by a
later scene once its scene is unloaded: SWI-Prolog's triple store keeps an entry for every IRI it
ever held, so IRIs made of ever new scene names would grow a long-running service without bound.
The names the rules read are the IRIs' fragments, the same either way.

    kb = LocalKnowledgeBase()
    sid = kb.load(load_scene("scenes/scenario-a.yaml"))
    kb.evaluate(sid)["simplified"]            # 'F (p1 & F (p2 & F p4))'
    kb.inference(sid, {"robot": [5, 5, 0], "bodies": {"box-1": [1.5, 2.5, 0]}})
"""

from __future__ import annotations

import functools
import json
import threading
from collections import Counter, OrderedDict
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Sequence

from kb import ltl
from kb.engine import Compound, PrologError, PString, Var, deadline_suspended, get_engine
from kb.errors import BadInput, OntologyError
from kb.formulation import SCENES_BASE
from kb.geometry import Reachability
from kb.limits import MAX_NAME_LENGTH, shown
from kb.ntriples_writer import scene_to_ntriples
from kb.scene import CONTROL_RE, Scene
from kb.state import read_state


@dataclass(frozen=True)
class _Loaded:
    """A scene in the rule base: the scene, the knowledge of its fixed, immovable and jammed
    bodies, which is the same in every state (class and kind, by name), and whether each body
    is movable, by name (what reading a state needs)."""

    scene: Scene
    static: dict[str, tuple[str, str]]
    movable: dict[str, bool]

    @functools.cached_property
    def pushable(self) -> frozenset[str]:
        """The bodies whose knowledge depends on the state (not fixed, immovable nor jammed)."""
        return frozenset(name for name, movable in self.movable.items() if movable and name not in self.static)


#: Kinds of movable bodies that this robot cannot move (classification:body_kind/3): κ marks
#: them with a flag of the kind's name, and they close regions off like fixed bodies.
UNMOVABLE_KINDS = ("immovable", "jammed")

#: Scenes loaded into this process's rule base, by id, least recently used first; shared by
#: every instance, as the engine is. At most SCENES_KEPT scenes of SCENE_PARTS_KEPT bodies and
#: regions in all stay loaded: a service asked about ever new scenes (every distinct inline scene
#: of /v1/evaluate is one) would otherwise keep them all. The least recently used are unloaded
#: first, never one in use (`using`); the last one loaded stays whatever its size.
SCENES_KEPT = 32
SCENE_PARTS_KEPT = 40_000
_SCENES: OrderedDict[str, _Loaded] = OrderedDict()
_IN_USE: Counter[str] = Counter()  # scene id -> how many `using` blocks hold it
#: The scenes of the last ones unloaded (four times as many, Python objects only), so that a
#: question about one of them loads it again: an id handed out stays good.
_UNLOADED: OrderedDict[str, Scene] = OrderedDict()
_TABLE_LOCK = threading.Lock()  # guards _SCENES, _IN_USE and _UNLOADED
_LOAD_LOCK = threading.Lock()  # one load or unload at a time: a scene's facts are not interleaved
_SLOTS: dict[str, int] = {}  # scene id -> its slot (see the module docstring); _LOAD_LOCK held
_GRAPHS: set[str] = set()  # scene ids whose triples are in the store; _LOAD_LOCK held


def scene_id_of(scene: Scene) -> str:
    """`<name>-<10 hex digits of the SHA-256 of the scene's contract document>`."""
    return f"{scene.name}-{scene.digest[:10]}"


class LocalKnowledgeBase:
    """The knowledge base in this process. `query_count` counts the rule-base queries its
    methods made (not counting the two of kb.ltl's parsing of a formula)."""

    def __init__(self):
        self._engine = get_engine()
        self.query_count = 0

    # --- the KnowledgeBase protocol -----------------------------------------------------------

    def load(self, scene: Scene) -> str:
        """OntologyFormulation of `scene` into the rule base; returns its scene id. A scene not
        asked about while SCENES_KEPT others were loaded may have been unloaded since: load it
        again (free when it is still loaded), or hold it with `using`."""
        if not isinstance(scene, Scene):
            raise BadInput(f"expected a scene, got {type(scene).__name__}", "scene")
        scene_id = scene_id_of(scene)
        with _TABLE_LOCK:
            if scene_id in _SCENES:
                _SCENES.move_to_end(scene_id)
                return scene_id
        with _LOAD_LOCK:
            with _TABLE_LOCK:
                if scene_id in _SCENES:  # loaded by another thread meanwhile
                    return scene_id
            loaded = self._load(scene, scene_id)
            with _TABLE_LOCK:
                _SCENES[scene_id] = loaded
                _UNLOADED.pop(scene_id, None)
                unloaded = _least_recently_used()
            with deadline_suspended():  # the unloads are for the good of later requests
                for old in unloaded:
                    self._unload(old)
        return scene_id

    def _unload(self, scene_id: str) -> None:
        self._engine.once("scene_kb", "unload_scene", scene_id)
        self._engine.once("accessibility", "set_region_access", scene_id, [])
        _SLOTS.pop(scene_id, None)
        _GRAPHS.discard(scene_id)

    def with_graph(self, scene_id: str) -> None:
        """Put the triples of the scene loaded under `scene_id` into its graph of the semweb
        store, for goals that read the store; the caller holds the scene (`using`)."""
        scene = self._loaded(scene_id).scene
        with _LOAD_LOCK:
            if scene_id in _GRAPHS:
                return
            slot = _SLOTS.get(scene_id)
            if slot is None:  # unloaded meanwhile: not held, as this method asks
                raise BadInput(f"no scene loaded with id {shown(scene_id)}", "scene_id")
            text = scene_to_ntriples(scene, f"{SCENES_BASE}loaded/{slot}.owl")
            self._ask("scene_kb", "load_scene_graph", scene_id, PString(text), "ntriples")
            _GRAPHS.add(scene_id)

    def holds(self, scene: Scene) -> bool:
        """Whether `scene` is loaded (asking about it now costs no load)."""
        return scene_id_of(scene) in _SCENES

    @contextmanager
    def using(self, scene: Scene):
        """`load(scene)`, held loaded for the block: its id (what a service's request uses, so
        that other requests' scenes cannot unload it under it)."""
        while True:
            scene_id = self.load(scene)
            with _TABLE_LOCK:
                if scene_id in _SCENES:
                    _IN_USE[scene_id] += 1
                    break
        try:
            yield scene_id
        finally:
            with _TABLE_LOCK:
                _IN_USE[scene_id] -= 1
                if not _IN_USE[scene_id]:
                    del _IN_USE[scene_id]

    def _load(self, scene: Scene, scene_id: str) -> _Loaded:
        try:
            # the geometry of the fixed bodies is computed in a thread while the rule base finds
            # the kinds of the bodies: both release the GIL, and for 10^4 bodies each takes a
            # good part of a second
            with ThreadPoolExecutor(1, thread_name_prefix="reachability") as pool:
                reachability = pool.submit(Reachability, scene)
                _SLOTS[scene_id] = min(set(range(len(_SLOTS) + 1)) - set(_SLOTS.values()))
                self._ask("scene_kb", "assert_scene", scene_id, _facts_term(scene))
                (text,) = self._ask("answers", "static_answer", scene_id, Var())
                static = {row[0]: (row[1], row[2]) for row in _json(text, "static_answer")}
                unmovable = [name for name, (_, kind) in static.items() if kind in UNMOVABLE_KINDS]
                facts = [fact.to_term() for fact in reachability.result().facts(unmovable)]
            self._ask("accessibility", "set_region_access", scene_id, facts)
        except BaseException:  # a load stopped half-way (its time limit) leaves nothing behind
            with deadline_suspended():
                self._unload(scene_id)
            raise
        return _Loaded(scene, static, {b.name: b.movable for b in scene.bodies})

    def evaluate(self, scene_id: str, formula: str | None = None) -> dict:
        """Algorithm 2 on `formula` (default: the scene's own), as `ontoplan evaluate --json`
        prints it. An unknown proposition or a formula that is not co-safe raises FormulaError."""
        scene = self.scene(scene_id)
        text = formula if formula is not None else scene.formula
        nnf = None if text is None else ltl.normalize(text, scene.proposition_names)
        term = "none" if nnf is None else ltl.to_term(nnf)
        psi, text = self._ask("answers", "evaluate_answer", scene_id, term, Var(), Var())
        nonvalid, bodies = _json(text, "evaluate_answer")
        fields = row_fields()
        feasible = psi not in ("null", "false")
        return {
            "formula": None if nnf is None else ltl.to_text(nnf),
            "feasible": feasible,
            "simplified": ltl.to_text(ltl.from_term(psi)) if feasible and psi != "none" else None,
            "nonvalid": [dict(zip(fields["nonvalid"], row)) for row in nonvalid],
            "bodies": _bodies_json(bodies),
        }

    def inference(self, scene_id: str, state: dict, previous: dict | None = None,
                  focus: Sequence[str] | None = None) -> dict:
        """INFERENCE: the instantiated knowledge κ for `state`, with its `changes` since the
        state `previous` when one is given; of the bodies named in `focus` only, when given (in
        the scene's order). The query answers for the bodies the robot can push; the fixed and
        immovable ones, the same in every state, come from the load."""
        loaded = self._loaded(scene_id)
        named = None if focus is None else _focus(loaded, focus)
        before = "none" if previous is None else _state_term(loaded, previous, "previous")
        asked = "all" if named is None else [n for n in named if n in loaded.pushable]
        (text,) = self._ask("answers", "inference_answer", scene_id, _state_term(loaded, state),
                            before, asked, Var())
        movable, changes = _json(text, "inference_answer")
        pushed = _bodies_json(movable)
        bodies = {}
        for name in loaded.movable if named is None else named:  # the scene's order
            entry = pushed.get(name)
            if entry is None:
                cls, kind = loaded.static[name]
                entry = _body_entry(cls, kind, [], [])
            bodies[name] = entry
        result = {"bodies": bodies}
        if changes is not None:
            result["changes"] = [dict(zip(row_fields()["change"], row)) for row in changes]
        return result

    def validity(self, scene_id: str, state: dict, contacts: Sequence[str]) -> dict:
        """The knowledge part of VALIDITYCHECKER for the robot touching the bodies `contacts`."""
        return self.validity_batch(scene_id, [(state, contacts)])[0]

    def validity_batch(self, scene_id: str, checks: Sequence[tuple[dict, Sequence[str]]]) -> list[dict]:
        """`validity` for each `(state, contacts)` of `checks`, in one rule-base query."""
        loaded = self._loaded(scene_id)
        terms = []
        for i, (state, contacts) in enumerate(checks):
            where = "contacts" if len(checks) == 1 else f"checks[{i}].contacts"
            if isinstance(contacts, str) or not isinstance(contacts, (list, tuple)):
                raise BadInput("expected a list of body names", where)
            for j, name in enumerate(contacts):
                if not isinstance(name, str) or len(name) > MAX_NAME_LENGTH or CONTROL_RE.search(name):
                    raise BadInput(f"expected a body name (at most {MAX_NAME_LENGTH} characters, no "
                                   f"control character), got {shown(name)}", f"{where}[{j}]")
            terms.append(Compound("check", _state_term(loaded, state), list(contacts)))
        (verdicts,) = self._ask("inference", "validities", scene_id, terms, Var())
        return [_validity_json(v) for v in verdicts]

    def normal_form(self, formula: str, propositions: Sequence[str] | None = None) -> tuple:
        """kb.ltl's normal form of `formula` (prolog_rules/ltl.pl), remembered by kb.ltl."""
        return ltl.normalize(formula, propositions)

    def constants(self) -> dict:
        """The rule base's constants that the planner's geometry takes from it (answers:constant/2)."""
        return {name: float(value) for name, value in rule_constants()}

    # --- beyond the protocol ------------------------------------------------------------------

    def scene(self, scene_id: str) -> Scene:
        """The scene loaded under `scene_id`; BadInput for an id never loaded."""
        return self._loaded(scene_id).scene

    def _loaded(self, scene_id: str) -> _Loaded:
        """The scene loaded under `scene_id`, loaded again if it was unloaded (it is in
        _UNLOADED): to a caller holding an id, unloading costs time, never an answer."""
        loaded = _SCENES.get(scene_id) if isinstance(scene_id, str) else None
        if loaded is None:
            scene = _UNLOADED.get(scene_id) if isinstance(scene_id, str) else None
            if scene is None:
                raise BadInput(f"no scene loaded with id {shown(scene_id)}", "scene_id")
            self.load(scene)
            loaded = _SCENES.get(scene_id) or self._loaded(scene_id)
        with _TABLE_LOCK:
            if scene_id in _SCENES:
                _SCENES.move_to_end(scene_id)
        return loaded

    # --- the engine ---------------------------------------------------------------------------

    def _ask(self, module: str, predicate: str, *args):
        """One query; its bindings. A scene the rules refuse raises OntologyError."""
        self.query_count += 1
        try:
            found = self._engine.once(module, predicate, *args)
        except PrologError as exc:
            raise _translated(exc) from None
        if found is None:
            raise RuntimeError(f"the rule {module}:{predicate} failed")
        return found


def _parts(scene: Scene) -> int:
    return len(scene.bodies) + len(scene.regions)


def _least_recently_used() -> list[str]:
    """Take from _SCENES (lock held) the scenes to unload: the least recently used not in use,
    while more than SCENES_KEPT, or more than SCENE_PARTS_KEPT bodies and regions, are loaded.
    Their scenes go to _UNLOADED (which lets go of the oldest beyond its own bound)."""
    parts = sum(_parts(loaded.scene) for loaded in _SCENES.values())
    unloaded = []
    for scene_id in list(_SCENES)[:-1]:
        if len(_SCENES) <= SCENES_KEPT and parts <= SCENE_PARTS_KEPT:
            break
        if scene_id not in _IN_USE:
            scene = _SCENES.pop(scene_id).scene
            parts -= _parts(scene)
            unloaded.append(scene_id)
            _UNLOADED[scene_id] = scene
    kept = sum(_parts(scene) for scene in _UNLOADED.values())
    while _UNLOADED and (len(_UNLOADED) > 4 * SCENES_KEPT or kept > 4 * SCENE_PARTS_KEPT):
        kept -= _parts(_UNLOADED.popitem(last=False)[1])
    return unloaded


def _translated(exc: PrologError) -> Exception:
    term = exc.term
    if isinstance(term, Compound) and term.name == "ontoplan" and term.args:
        inner = term.args[0]
        if isinstance(inner, Compound) and inner.name == "bad_scene":
            return OntologyError(str(inner.args[0]))
    return exc


# --- JSON <-> terms ---------------------------------------------------------------------------


def _facts_term(scene: Scene) -> Compound:
    """The facts of `scene` as scene_kb:assert_scene/2 takes them, the numbers its formulation
    writes (scene_kb:graph_facts/2 reads the same term from the scene's OWL)."""
    r = scene.robot
    bodies = [Compound("body", b.name, *map(float, (*b.box.center, b.box.yaw, *b.box.size)),
                       Compound("movable", float(b.mass), float(b.friction), list(b.push_axes))
                       if b.movable else "fixed")
              for b in scene.bodies]
    return Compound("scene", Compound("workspace", *map(float, scene.workspace)),
                    Compound("robot", float(r.radius), float(r.max_force), *map(float, r.start)),
                    float(scene.gravity), bodies, [region.name for region in scene.regions])


def _state_term(loaded: _Loaded, state, where: str = "state") -> Compound:
    """`state(robot(X, Y, Yaw), [pose(Body, X, Y, Yaw), ...])` of a JSON state (kb.state reads
    it), its bodies the scene's. Poses of fixed bodies are dropped: fixed bodies stand where the
    scene put them."""
    robot, bodies = read_state(state, where)
    movable = loaded.movable
    poses = []
    for name, pose in bodies.items():
        if name not in movable:
            raise BadInput(f"the scene has no body named {shown(name)}", f"{where}.bodies")
        if movable[name]:
            poses.append(Compound("pose", name, *pose))
    return Compound("state", Compound("robot", *robot), poses)


def _focus(loaded: _Loaded, focus) -> list[str]:
    """The bodies named in `focus` (a list of names of the scene's bodies), in the scene's order."""
    if isinstance(focus, str) or not isinstance(focus, (list, tuple)):
        raise BadInput("expected a list of body names", "focus")
    for i, name in enumerate(focus):
        if not isinstance(name, str) or name not in loaded.movable:
            raise BadInput(f"the scene has no body named {shown(name)}", f"focus[{i}]")
    named = set(focus)
    return [name for name in loaded.movable if name in named]


def _json(text: str, predicate: str):
    """The JSON answer of `answers:<predicate>` (prolog_rules/answers.pl gives its shapes)."""
    try:
        return json.loads(text)
    except ValueError as exc:
        raise TypeError(f"answers:{predicate} gave a text that is not JSON ({exc}): {text[:200]!r}") from None


@functools.cache
def rule_constants() -> tuple[tuple[str, float], ...]:
    """The pairs of answers:constant/2, read once: the rules do not change in a process."""
    return tuple(get_engine().all("answers", "constant", Var(), Var()))


@functools.cache
def row_fields() -> dict[str, tuple[str, ...]]:
    """The leading fields of each row of the rule base's answers, by row name: read once from
    answers:row_fields/3, the one definition the rows are written by."""
    return {row: tuple(fields) for row, fields, _ in get_engine().all("answers", "row_fields",
                                                                      Var(), Var(), Var())}


def _bodies_json(bodies: list) -> dict:
    cells = len(row_fields()["body"])
    return {row[0]: _body_entry(row[1], row[2], row[3], [_mregion_json(m) for m in row[cells:]])
            for row in bodies}


def _body_entry(cls: str, kind: str, directions: list, mregions: list) -> dict:
    entry = {"class": cls, "push_directions": directions, "mregions": mregions}
    if kind in UNMOVABLE_KINDS:
        entry[kind] = True
    return entry


def _validity_json(verdict: Compound) -> dict:
    valid, violations = verdict.args
    out = []
    for body, reason, detail in (v.args for v in violations):
        entry = {"reason": reason, "detail": str(detail)}
        if body != "none":
            entry = {"body": body, **entry}
        out.append(entry)
    return {"valid": valid == "true", "violations": out}


def _mregion_json(mregion: list) -> dict:
    fields = row_fields()["mregion"]
    cells = dict(zip(fields, mregion))
    x0, y0, x1, y1, x2, y2, x3, y3 = mregion[len(fields):]
    reason, by = cells["reason"], cells["by"]
    entry = {"direction": cells["direction"], "polygon": [[x0, y0], [x1, y1], [x2, y2], [x3, y3]],
             "active": reason is None}
    if reason is not None:
        entry["reason"] = reason
    if by is not None:
        entry["by"] = by
    entry.update(travel=cells["travel"], stopped_by=cells["stopped_by"], useful=cells["useful"],
                 chain=cells["chain"], force=cells["force"], contact=cells["contact"])
    return entry
