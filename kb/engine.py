"""The process's one SWI-Prolog engine, reached through pyswip's foreign interface.

Why not pyswip's `Prolog.query(text)`: it builds goals from text, which would let user input
become Prolog code, and it cannot pass floats. Here every goal is a predicate called with
arguments built as terms (`Compound`, atoms from `str`, numbers, lists), so no user text is ever
parsed as code. Calls are serialized by one lock (pyswip allows one open query at a time) and
every query is closed before the lock is released.

    engine = get_engine()
    [kappa] = engine.once("inference", "inference", scene_id, state, Var())
"""

from __future__ import annotations

import ctypes
import threading
from ctypes import POINTER, c_char_p, c_double, c_int, c_int64, c_size_t, c_void_p, byref
from dataclasses import dataclass
from pathlib import Path

from kb.paths import PROLOG_RULES


@dataclass(frozen=True, slots=True)
class Compound:
    """A Prolog compound term name(args...)."""

    name: str
    args: tuple

    def __init__(self, name: str, *args):
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "args", tuple(args))

    def __repr__(self):
        return f"{self.name}({', '.join(map(repr, self.args))})"


class PString(str):
    """A Python str to be passed as a Prolog string (plain `str` becomes an atom)."""


class Var:
    """An output argument: a fresh Prolog variable whose binding `once`/`all` returns."""


class PrologError(Exception):
    """A Prolog exception raised by a goal; `term` is the exception term as Python values."""

    def __init__(self, term):
        super().__init__(f"Prolog exception: {term!r}")
        self.term = term


# --- the foreign interface -------------------------------------------------------------------

from pyswip import Prolog as _Prolog  # noqa: E402  (initialises SWI-Prolog once per process)
from pyswip import core as _core  # noqa: E402

_lib = _core._lib
term_t = c_size_t
atom_t = c_size_t
functor_t = c_size_t
qid_t = c_size_t


#: The same library through ctypes.PyDLL, whose calls keep the GIL: building and reading terms
#: is a few hundred calls of well under a microsecond per question, and releasing the GIL around
#: each of them let every other Python thread of the process (the HTTP server's) take it in
#: between, a thread switch per call. Only the calls that run Prolog goals release it.
_gil_lib = ctypes.PyDLL(_lib._name)


def _fn(name, restype, *argtypes, runs_prolog=False):
    f = getattr(_lib if runs_prolog else _gil_lib, name)
    f.restype = restype
    f.argtypes = list(argtypes)
    return f


PL_new_term_ref = _fn("PL_new_term_ref", term_t)
PL_new_term_refs = _fn("PL_new_term_refs", term_t, c_int)
PL_new_atom_mbchars = _fn("PL_new_atom_mbchars", atom_t, c_int, c_size_t, c_char_p)
PL_new_functor = _fn("PL_new_functor_sz", functor_t, atom_t, c_size_t)
PL_put_atom = _fn("PL_put_atom", c_int, term_t, atom_t)
PL_put_float = _fn("PL_put_float", c_int, term_t, c_double)
PL_put_int64 = _fn("PL_put_int64", c_int, term_t, c_int64)
PL_put_chars = _fn("PL_put_chars", c_int, term_t, c_int, c_size_t, c_char_p)
PL_put_nil = _fn("PL_put_nil", c_int, term_t)
PL_cons_list = _fn("PL_cons_list", c_int, term_t, term_t, term_t)
PL_cons_functor_v = _fn("PL_cons_functor_v", c_int, term_t, functor_t, term_t)
PL_put_variable = _fn("PL_put_variable", c_int, term_t)
PL_term_type = _fn("PL_term_type", c_int, term_t)
PL_get_atom_nchars = _fn("PL_get_atom_nchars", c_int, term_t, POINTER(c_size_t), POINTER(c_char_p))
PL_get_nchars = _fn("PL_get_nchars", c_int, term_t, POINTER(c_size_t), POINTER(c_char_p), ctypes.c_uint)
PL_get_int64 = _fn("PL_get_int64", c_int, term_t, POINTER(c_int64))
PL_get_float = _fn("PL_get_float", c_int, term_t, POINTER(c_double))
PL_get_name_arity = _fn("PL_get_name_arity_sz", c_int, term_t, POINTER(atom_t), POINTER(c_size_t))
PL_get_arg = _fn("PL_get_arg_sz", c_int, c_size_t, term_t, term_t)
PL_get_list = _fn("PL_get_list", c_int, term_t, term_t, term_t)
PL_atom_mbchars = _fn("PL_atom_mbchars", c_int, atom_t, POINTER(c_size_t), POINTER(c_char_p), ctypes.c_uint)
PL_predicate = _fn("PL_predicate", c_void_p, c_char_p, c_int, c_char_p)
PL_open_query = _fn("PL_open_query", qid_t, c_void_p, c_int, c_void_p, term_t)
PL_next_solution = _fn("PL_next_solution", c_int, qid_t, runs_prolog=True)
PL_cut_query = _fn("PL_cut_query", c_int, qid_t, runs_prolog=True)
PL_exception = _fn("PL_exception", term_t, qid_t)
PL_open_foreign_frame = _fn("PL_open_foreign_frame", c_size_t)
PL_discard_foreign_frame = _fn("PL_discard_foreign_frame", None, c_size_t)
PL_thread_self = _fn("PL_thread_self", c_int)
PL_thread_attach_engine = _fn("PL_thread_attach_engine", c_int, c_void_p, runs_prolog=True)
PL_thread_destroy_engine = _fn("PL_thread_destroy_engine", c_int, runs_prolog=True)


class _AttachedEngine:
    """Held in a thread-local slot of every thread that attached a Prolog engine: when the
    thread ends its slot is cleared and the engine released, so that SWI-Prolog's clean-up at
    exit finds no threads left to stop."""

    def __del__(self):
        PL_thread_destroy_engine()


_thread = threading.local()

_PL_VARIABLE, _PL_ATOM, _PL_INTEGER, _PL_RATIONAL, _PL_FLOAT, _PL_STRING, _PL_TERM, _PL_NIL = range(1, 9)
_PL_LIST_PAIR = 10
_PL_STRING_TYPE = 6  # PL_put_chars flag: make a string
_REP_UTF8 = 0x00100000  # all text crosses the bridge as UTF-8
_CVT_STRING = 0x2
_Q_FLAGS = _core.PL_Q_NODEBUG | _core.PL_Q_CATCH_EXCEPTION

_atoms: dict[str, int] = {}
_functors: dict[tuple[str, int], int] = {}
_atom_names: dict[int, str] = {}


def _atom(name: str) -> int:
    a = _atoms.get(name)
    if a is None:
        raw = name.encode("utf-8")
        a = _atoms[name] = PL_new_atom_mbchars(_REP_UTF8, len(raw), raw)
    return a


def _functor(name: str, arity: int) -> int:
    key = (name, arity)
    f = _functors.get(key)
    if f is None:
        f = _functors[key] = PL_new_functor(_atom(name), arity)
    return f


def _put(t: int, value, outputs: list) -> None:
    """Write a Python value into term ref `t`; `Var()` placeholders are recorded in `outputs`.
    Floats and atoms, most of what a state holds, are tested first."""
    if isinstance(value, float):
        PL_put_float(t, value)
    elif isinstance(value, str):
        if isinstance(value, PString):
            raw = value.encode("utf-8")
            PL_put_chars(t, _PL_STRING_TYPE | _REP_UTF8, len(raw), raw)
        else:
            PL_put_atom(t, _atom(value))
    elif isinstance(value, Compound):
        n = len(value.args)
        if n:
            args = PL_new_term_refs(n)
            for i, a in enumerate(value.args):
                _put(args + i, a, outputs)
            PL_cons_functor_v(t, _functor(value.name, n), args)
        else:
            PL_put_atom(t, _atom(value.name))
    elif isinstance(value, (list, tuple)):
        PL_put_nil(t)
        head = PL_new_term_ref()
        for item in reversed(value):
            _put(head, item, outputs)
            PL_cons_list(t, head, t)
    elif isinstance(value, bool):
        PL_put_atom(t, _atom("true" if value else "false"))
    elif isinstance(value, int):
        PL_put_int64(t, value)
    elif isinstance(value, Var):
        PL_put_variable(t)
        outputs.append(t)
    elif hasattr(value, "item"):  # numpy scalars
        _put(t, value.item(), outputs)
    else:
        raise TypeError(f"cannot pass {type(value).__name__} to Prolog")


# Out-parameters of the reading calls, allocated once: reads happen under the engine's lock.
_atom_out, _size_out, _int_out, _float_out, _chars_out = atom_t(), c_size_t(), c_int64(), c_double(), c_char_p()
_atom_ref, _size_ref, _int_ref, _float_ref, _chars_ref = (
    byref(_atom_out), byref(_size_out), byref(_int_out), byref(_float_out), byref(_chars_out))


def _get(t: int):
    """Read term ref `t` as Python values: atoms -> str, strings -> PString, lists -> list,
    compounds -> Compound, unbound variables -> None. Floats, atoms and integers, the bulk of
    every answer, are read inline: each ctypes call costs about as much as the rest together."""
    kind = PL_term_type(t)
    if kind == _PL_FLOAT:
        PL_get_float(t, _float_ref)
        return _float_out.value
    if kind == _PL_ATOM:
        PL_get_name_arity(t, _atom_ref, _size_ref)
        return _get_atom_text(_atom_out.value)
    if kind == _PL_INTEGER:
        PL_get_int64(t, _int_ref)
        return _int_out.value
    if kind == _PL_LIST_PAIR:
        items = []
        head, tail = PL_new_term_ref(), PL_new_term_ref()
        cur = t
        while PL_get_list(cur, head, tail):
            if PL_term_type(head) == _PL_FLOAT:
                PL_get_float(head, _float_ref)
                items.append(_float_out.value)
            else:
                items.append(_get(head))
            cur = tail
        return items
    if kind == _PL_NIL:
        return []
    if kind == _PL_TERM:
        PL_get_name_arity(t, _atom_ref, _size_ref)
        name, arity = _get_atom_text(_atom_out.value), _size_out.value
        arg = PL_new_term_ref()
        args = []
        for i in range(1, arity + 1):
            PL_get_arg(i, t, arg)
            args.append(_get(arg))
        return Compound(name, *args)
    if kind == _PL_STRING:
        PL_get_nchars(t, _size_ref, _chars_ref, _CVT_STRING | _REP_UTF8)
        return PString(ctypes.string_at(_chars_out, _size_out.value).decode("utf-8"))
    if kind == _PL_VARIABLE:
        return None
    if kind == _PL_RATIONAL:
        raise TypeError("rational numbers are not passed back to Python")
    raise TypeError(f"unsupported Prolog term type {kind}")


def _get_atom_text(a: int) -> str:
    name = _atom_names.get(a)
    if name is None:
        n, chars = c_size_t(), c_char_p()
        PL_atom_mbchars(a, byref(n), byref(chars), _REP_UTF8)
        name = ctypes.string_at(chars, n.value).decode("utf-8")
        if len(_atom_names) < 100_000:
            _atom_names[a] = name
    return name


class Engine:
    """Serialized access to the SWI-Prolog system of this process."""

    def __init__(self):
        _Prolog()  # make sure SWI-Prolog is initialised (pyswip does it once)
        self._lock = threading.RLock()
        self._preds: dict[tuple[str, str, int], int] = {}
        self.calls = 0

    def _pred(self, module: str, name: str, arity: int):
        key = (module, name, arity)
        p = self._preds.get(key)
        if p is None:
            p = self._preds[key] = PL_predicate(name.encode(), arity, module.encode())
        return p

    def _solutions(self, module, name, args, limit):
        if PL_thread_self() == -1:  # a thread that has not called Prolog before
            PL_thread_attach_engine(None)
            _thread.engine = _AttachedEngine()
        frame = PL_open_foreign_frame()
        try:
            t0 = PL_new_term_refs(len(args)) if args else 0
            outputs: list[int] = []
            for i, a in enumerate(args):
                _put(t0 + i, a, outputs)
            qid = PL_open_query(None, _Q_FLAGS, self._pred(module, name, len(args)), t0)
            results = []
            try:
                while len(results) < limit and PL_next_solution(qid):
                    results.append(tuple(_get(o) for o in outputs))
                if not results or len(results) < limit:
                    exc = PL_exception(qid)
                    if exc:
                        raise PrologError(_get(exc))
            finally:
                PL_cut_query(qid)
            return results
        finally:
            PL_discard_foreign_frame(frame)

    def once(self, module: str, name: str, *args):
        """Call module:name(args...) once; the bindings of its `Var()` arguments, or None if it fails."""
        with self._lock:
            self.calls += 1
            found = self._solutions(module, name, args, 1)
        return found[0] if found else None

    def all(self, module: str, name: str, *args, limit: int = 10_000):
        """All solutions (at most `limit`), each the tuple of its `Var()` bindings."""
        with self._lock:
            self.calls += 1
            return self._solutions(module, name, args, limit)

    def consult(self, path: str | Path) -> None:
        if self.once("system", "consult", str(path)) is None:
            raise PrologError(f"cannot consult {path}")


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
