"""The process's one SWI-Prolog system: `get_engine().once(module, pred, *args)` runs a goal,
its arguments terms (`Compound`, `str`→atom, numbers, lists, `Var()` for outputs) written through
the foreign interface of kb/prolog_bridge.py, so that no goal is ever parsed from text. Every
thread that calls it runs its goals on a Prolog engine of its own, side by side with the others
(see `Engine`); every query is closed before its call returns.

    engine = get_engine()
    [kappa] = engine.once("inference", "inference", scene_id, state, Var())
"""

from __future__ import annotations

import threading
import time
from contextlib import contextmanager
from ctypes import byref, c_size_t
from pathlib import Path

from kb.errors import ReasoningTimeout
from kb.paths import PROLOG_RULES
from kb.prolog_bridge import (QUERY_FLAGS, PL_cut_query, PL_discard_foreign_frame, PL_exception,
                              PL_mark_string_buffers, PL_new_term_refs, PL_next_solution, PL_open_foreign_frame,
                              PL_open_query, PL_predicate, PL_release_string_buffers_from_mark, Prolog,
                              bridge as thread_bridge, thread_state as _thread)
from kb.terms import Compound, PString, Var  # noqa: F401  (the terms of every goal, re-exported)


class PrologError(Exception):
    """A Prolog exception raised by a goal; `term` is the exception term as Python values."""

    def __init__(self, term):
        super().__init__(f"Prolog exception: {term!r}")
        self.term = term


# --- the foreign interface -------------------------------------------------------------------

class Engine:
    """The SWI-Prolog system of this process, called from any thread.

    Each thread runs its goals on a Prolog engine of its own (SWI-Prolog is multi-threaded: the
    database, the RDF store and the atoms are shared, the stacks are per engine), and the
    foreign call that runs a goal releases the GIL, so a long goal in one thread (a scene of
    thousands of bodies loading, a client's query) does not hold up a short one in another.
    Within a thread, `deadline(seconds)` puts every goal under `call_with_time_limit/2`."""

    def __init__(self):
        Prolog()  # make sure SWI-Prolog is initialised (pyswip does it once)
        self._preds: dict[tuple[str, str, int], int] = {}
        self._consult_lock = threading.Lock()
        self.calls = 0

    def _pred(self, module: str, name: str, arity: int):
        key = (module, name, arity)
        p = self._preds.get(key)
        if p is None:
            p = self._preds[key] = PL_predicate(name.encode(), arity, module.encode())
        return p

    def _solutions(self, module, name, args, limit):
        seconds = _time_left()
        if seconds is None:
            return self._run(module, name, args, limit)
        goal = Compound(":", module, Compound(name, *args))
        if limit == 1:
            return self._run("time", "call_with_time_limit", (seconds, goal), 1)
        # several solutions: collected by findall/3 within the one time-limited call
        found = Var()
        collect = Compound("findall", _outputs_of(args), Compound("limit", limit, goal), found)
        solutions = self._run("time", "call_with_time_limit", (seconds, collect), 1)[0][-1]
        return [tuple(solution) for solution in solutions]  # `found`, put last, is bound last

    def _run(self, module, name, args, limit):
        bridge = thread_bridge()
        frame = PL_open_foreign_frame()
        # the buffers that text read from Prolog is converted in are released with the frame:
        # SWI-Prolog frees them when a foreign predicate returns, never for an embedding
        # program, which lost about three times the size of every string it read
        mark = c_size_t()
        PL_mark_string_buffers(byref(mark))
        try:
            t0 = PL_new_term_refs(len(args)) if args else 0
            outputs: dict[int, int] = {}
            for i, a in enumerate(args):
                bridge.put(t0 + i, a, outputs)
            qid = PL_open_query(None, QUERY_FLAGS, self._pred(module, name, len(args)), t0)
            results = []
            try:
                while len(results) < limit and PL_next_solution(qid):
                    results.append(tuple(bridge.get(o) for o in outputs.values()))
                if not results or len(results) < limit:
                    exc = PL_exception(qid)
                    if exc:
                        raise _error(bridge.get(exc))
            finally:
                PL_cut_query(qid)
            return results
        finally:
            PL_release_string_buffers_from_mark(mark.value)
            PL_discard_foreign_frame(frame)

    def once(self, module: str, name: str, *args):
        """Call module:name(args...) once; the bindings of its `Var()` arguments, or None if it fails."""
        self.calls += 1
        found = self._solutions(module, name, args, 1)
        return found[0] if found else None

    def all(self, module: str, name: str, *args, limit: int = 10_000):
        """All solutions (at most `limit`), each the tuple of its `Var()` bindings."""
        self.calls += 1
        return self._solutions(module, name, args, limit)

    def consult(self, path: str | Path) -> None:
        with self._consult_lock:
            if self.once("system", "consult", str(path)) is None:
                raise PrologError(f"cannot consult {path}")


def _outputs_of(args) -> list:
    """The `Var()` placeholders in `args`, in the order `put` meets them, each once."""
    found: dict[int, Var] = {}
    stack = list(reversed(args))
    while stack:
        value = stack.pop()
        if isinstance(value, Var):
            found.setdefault(id(value), value)
        elif isinstance(value, Compound):
            stack.extend(reversed(value.args))
        elif isinstance(value, (list, tuple)):
            stack.extend(value)  # put writes a list from its end
    return list(found.values())


def _error(term) -> Exception:
    """The exception of a Prolog exception term: ReasoningTimeout for the time limit of
    `deadline`, else PrologError."""
    if term == "time_limit_exceeded" and _time_left() is not None:
        return ReasoningTimeout(f"the reasoning of this request took longer than its time limit "
                                f"({_thread.limit:g} s) and was stopped")
    return PrologError(term)


def _time_left() -> float | None:
    """Seconds left before this thread's deadline (None without one); ReasoningTimeout once it
    has passed, before any further goal starts."""
    end = getattr(_thread, "deadline", None)
    if end is None:
        return None
    left = end - time.monotonic()
    if left <= 0:
        raise ReasoningTimeout(f"the reasoning of this request took longer than its time limit "
                               f"({_thread.limit:g} s) and was stopped")
    return left


@contextmanager
def deadline_suspended():
    """Within the block, this thread's goals run without its deadline: for cleaning up after
    a goal the deadline stopped."""
    saved = getattr(_thread, "deadline", None)
    _thread.deadline = None
    try:
        yield
    finally:
        _thread.deadline = saved


@contextmanager
def deadline(seconds: float | None):
    """Within the block, every goal this thread runs must end within `seconds` of its start
    (None: no limit); a goal still running then is stopped and ReasoningTimeout raised. Blocks
    do not nest: the outermost one counts."""
    if seconds is None or getattr(_thread, "deadline", None) is not None:
        yield
        return
    _thread.deadline, _thread.limit = time.monotonic() + seconds, seconds
    try:
        yield
    finally:
        _thread.deadline = None


_engine: Engine | None = None
_engine_lock = threading.Lock()


def get_engine() -> Engine:
    """The process's engine, with the project's rule base loaded (`prolog_rules/ontoplan.pl`)."""
    global _engine
    with _engine_lock:
        if _engine is None:
            engine = Engine()
            engine.consult(PROLOG_RULES / "ontoplan.pl")
            _engine = engine
        return _engine
