"""The foreign interface to the process's SWI-Prolog (kb/engine.py runs goals through it): the C
functions of pyswip's library through ctypes, and each thread's bridge, which writes Python values
as terms and reads terms back as Python values.

Why not pyswip's `Prolog.query(text)`: it builds goals from text, which would let user input
become Prolog code, and it cannot pass floats. Terms are built here from values (`Compound`,
atoms from `str`, numbers, lists), so no user text is ever parsed as code.
"""

from __future__ import annotations

import ctypes
import threading
from ctypes import POINTER, c_char_p, c_double, c_int, c_int64, c_size_t, c_void_p, byref

from pyswip import Prolog  # noqa: F401  (initialises SWI-Prolog once per process)
from pyswip import core as _core

from kb.terms import Compound, PString, Var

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
PL_mark_string_buffers = _fn("PL_mark_string_buffers", None, POINTER(c_size_t))
PL_release_string_buffers_from_mark = _fn("PL_release_string_buffers_from_mark", None, c_size_t)
PL_register_atom = _fn("PL_register_atom", None, atom_t)
PL_unregister_atom = _fn("PL_unregister_atom", None, atom_t)
PL_put_term = _fn("PL_put_term", c_int, term_t, term_t)


class _AttachedEngine:
    """Held in a thread-local slot of every thread that attached a Prolog engine: when the
    thread ends its slot is cleared and the engine released, so that SWI-Prolog's clean-up at
    exit finds no threads left to stop."""

    def __del__(self):
        PL_thread_destroy_engine()


#: Per thread: its bridge, its Prolog engine, its deadline (kb/engine.py).
thread_state = threading.local()

_PL_VARIABLE, _PL_ATOM, _PL_INTEGER, _PL_RATIONAL, _PL_FLOAT, _PL_STRING, _PL_TERM, _PL_NIL = range(1, 9)
_PL_LIST_PAIR = 10
_PL_STRING_TYPE = 6  # PL_put_chars flag: make a string
_REP_UTF8 = 0x00100000  # all text crosses the bridge as UTF-8
_CVT_STRING = 0x2
_CVT_WRITEQ = 0x200
QUERY_FLAGS = _core.PL_Q_NODEBUG | _core.PL_Q_CATCH_EXCEPTION

#: Atoms a thread keeps, by name for the terms it builds and by handle for the answers it reads:
#: at most this many. The names come from clients too (body names of contact checks, scene ids),
#: so keeping all of them would grow without end; a scene's names and the rules' words, what
#: questions and answers repeat, fit many times over.
ATOMS_KEPT = 1024

_functors: dict[tuple[str, int], int] = {}  # functors are never freed by SWI-Prolog


class _Bridge:
    """One thread's side of the foreign interface: its out-parameters and its atoms.

    Every thread has its own, because threads run Prolog side by side, each on its own engine:
    out-parameters written by one thread's read must not be those of another's. An atom handle
    is registered with SWI-Prolog (PL_register_atom) while the bridge keeps it, so that atom
    garbage collection cannot free it and hand the same handle to another atom. Only this
    thread uses its handles, so letting one go can never pull it from under a term another
    thread is building (a term of its own holds what it put in it)."""

    def __init__(self):
        self.atom_out, self.size_out, self.int_out = atom_t(), c_size_t(), c_int64()
        self.float_out, self.chars_out = c_double(), c_char_p()
        self.atom_ref, self.size_ref, self.int_ref = byref(self.atom_out), byref(self.size_out), byref(self.int_out)
        self.float_ref, self.chars_ref = byref(self.float_out), byref(self.chars_out)
        self.atoms: dict[str, int] = {}
        self.names: dict[int, str] = {}  # the same atoms by handle

    def atom(self, name: str) -> int:
        a = self.atoms.get(name)
        if a is None:
            raw = name.encode("utf-8")
            a = PL_new_atom_mbchars(_REP_UTF8, len(raw), raw)  # registered
            self._keep(a, name)
        return a

    def atom_text(self, a: int) -> str:
        name = self.names.get(a)
        if name is None:
            n, chars = c_size_t(), c_char_p()
            PL_atom_mbchars(a, byref(n), byref(chars), _REP_UTF8)
            name = ctypes.string_at(chars, n.value).decode("utf-8")
            PL_register_atom(a)
            self._keep(a, name)
        return name

    def _keep(self, a: int, name: str) -> None:
        """Keep atom `a` (registered once for this bridge). Beyond ATOMS_KEPT all are let go
        and keeping starts again: cheaper on every lookup than an order of use, and what a
        thread asks about again is kept again at once."""
        if name in self.atoms:  # kept already: the new registration is one too many
            PL_unregister_atom(a)
            return
        if len(self.atoms) >= ATOMS_KEPT:
            for old in self.atoms.values():
                PL_unregister_atom(old)
            self.atoms.clear()
            self.names.clear()
        self.atoms[name], self.names[a] = a, name

    def functor(self, name: str, arity: int) -> int:
        key = (name, arity)
        f = _functors.get(key)
        if f is None:
            f = _functors[key] = PL_new_functor(self.atom(name), arity)
        return f

    def put(self, t: int, value, outputs: dict) -> None:
        """Write a Python value into term ref `t`; `Var()` placeholders are recorded in `outputs`
        (by identity: the same Var twice is one Prolog variable). Floats and atoms, most of what
        a state holds, are tested first."""
        if isinstance(value, float):
            PL_put_float(t, value)
        elif isinstance(value, str):
            if isinstance(value, PString):
                raw = value.encode("utf-8")
                PL_put_chars(t, _PL_STRING_TYPE | _REP_UTF8, len(raw), raw)
            else:
                PL_put_atom(t, self.atom(value))
        elif isinstance(value, Compound):
            n = len(value.args)
            if n:
                args = PL_new_term_refs(n)
                for i, a in enumerate(value.args):
                    self.put(args + i, a, outputs)
                PL_cons_functor_v(t, self.functor(value.name, n), args)
            else:
                PL_put_atom(t, self.atom(value.name))
        elif isinstance(value, (list, tuple)):
            PL_put_nil(t)
            head = PL_new_term_ref()
            for item in reversed(value):
                # a Var gets a ref of its own: `head` is written over by the next item
                cell = PL_new_term_ref() if isinstance(item, Var) else head
                self.put(cell, item, outputs)
                PL_cons_list(t, cell, t)
        elif isinstance(value, bool):
            PL_put_atom(t, self.atom("true" if value else "false"))
        elif isinstance(value, int):
            PL_put_int64(t, value)
        elif isinstance(value, Var):  # `t` is a ref of its own (see lists above)
            ref = outputs.get(id(value))
            if ref is None:
                PL_put_variable(t)
                outputs[id(value)] = t
            else:
                PL_put_term(t, ref)
        elif hasattr(value, "item"):  # numpy scalars
            self.put(t, value.item(), outputs)
        else:
            raise TypeError(f"cannot pass {type(value).__name__} to Prolog")

    def get(self, t: int):
        """Read term ref `t` as Python values: atoms -> str, strings -> PString, lists -> list,
        compounds -> Compound, unbound variables -> None, anything else (a dict, a blob) ->
        PString of its quoted text. Floats, atoms and integers, the bulk of every answer, are
        read inline: each ctypes call costs about as much as the rest together."""
        kind = PL_term_type(t)
        if kind == _PL_FLOAT:
            PL_get_float(t, self.float_ref)
            return self.float_out.value
        if kind == _PL_ATOM:
            PL_get_name_arity(t, self.atom_ref, self.size_ref)
            return self.atom_text(self.atom_out.value)
        if kind == _PL_INTEGER:
            PL_get_int64(t, self.int_ref)
            return self.int_out.value
        if kind == _PL_LIST_PAIR:
            items = []
            head, tail = PL_new_term_ref(), PL_new_term_ref()
            cur = t
            while PL_get_list(cur, head, tail):
                if PL_term_type(head) == _PL_FLOAT:
                    PL_get_float(head, self.float_ref)
                    items.append(self.float_out.value)
                else:
                    items.append(self.get(head))
                cur = tail
            return items
        if kind == _PL_NIL:
            return []
        if kind == _PL_TERM:
            PL_get_name_arity(t, self.atom_ref, self.size_ref)
            name, arity = self.atom_text(self.atom_out.value), self.size_out.value
            arg = PL_new_term_ref()
            args = []
            for i in range(1, arity + 1):
                PL_get_arg(i, t, arg)
                args.append(self.get(arg))
            return Compound(name, *args)
        if kind == _PL_STRING:
            return self._text(t, _CVT_STRING)
        if kind == _PL_VARIABLE:
            return None
        if kind == _PL_RATIONAL:
            raise TypeError("rational numbers are not passed back to Python")
        return self._text(t, _CVT_WRITEQ)  # a resource error's dict of stack sizes, say

    def _text(self, t: int, convert: int) -> PString:
        PL_get_nchars(t, self.size_ref, self.chars_ref, convert | _REP_UTF8)
        return PString(ctypes.string_at(self.chars_out, self.size_out.value).decode("utf-8"))


def bridge() -> _Bridge:
    """This thread's bridge, attaching a Prolog engine to the thread on its first call."""
    bridge = getattr(thread_state, "bridge", None)
    if bridge is None:
        if PL_thread_self() == -1:  # a thread that has not called Prolog before
            PL_thread_attach_engine(None)
            thread_state.engine = _AttachedEngine()
        bridge = thread_state.bridge = _Bridge()
    return bridge
