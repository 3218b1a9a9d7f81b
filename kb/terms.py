"""Prolog terms as Python values (`Compound`, `PString`, `Var`), apart from the engine that runs
them: the LTL printer and parser build and read terms without loading SWI-Prolog, so a planner
that asks a knowledge service for its answers never starts it (kb/engine.py does, on import)."""

from __future__ import annotations

from dataclasses import dataclass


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
