"""POST /v1/automaton: the automaton the planner uses for a formula, as `ontoplan automaton
--json` gives it, and, for a trace, the state after each of its letters: what a client needs to
show a task's automaton and to follow a plan's trace through it (the web page does both).

Its schemas live here rather than in api/schemas.py because no other resource uses them.
"""

from __future__ import annotations

import marshmallow as ma
from marshmallow import fields, validate

from api.admission import heavy
from api.bodies import Blueprint
from api.problems import Problem
from api.fields import REGION_NAME, Answer, WholeMatch, formula_text, scene_name
from api.schemas import FORMULA_RULES
from kb.limits import MAX_NAME_LENGTH, MAX_REGIONS

blp = Blueprint("automaton", __name__, url_prefix="/v1", description="the task automaton")

#: The longest trace of a request (its letters are at most a scene's regions, as for `ontoplan
#: automaton --props`; the formula keeps to the contract's limits, its automaton too).
MAX_TRACE = 10000
#: Requests for an automaton over more letters than this (its props and the formula's own) are
#: expensive (api/admission.py): building it and its answer grow with states times letters.
LIGHT_LETTERS = 64
#: A letter of a trace: a region name, or "" for in no region.
TRACE_LETTER = r"^$|%s" % REGION_NAME[1:]


class AutomatonRequest(ma.Schema):
    formula = formula_text(required=True, metadata={"example": "F (p1 & F p2)"})
    props = fields.List(scene_name(REGION_NAME), load_default=list, validate=validate.Length(max=MAX_REGIONS),
                        metadata={"description": "letters for regions the formula does not mention "
                                                 "(a scene's region names)"})
    trace = fields.List(fields.String(validate=[WholeMatch(TRACE_LETTER),
                                                validate.Length(max=MAX_NAME_LENGTH)]),
                        validate=validate.Length(max=MAX_TRACE), metadata={
        "description": "region letters, \"\" for in no region; the answer then has `run` and `accepted`"})


AUTOMATON_RULES = (FORMULA_RULES + " Every letter of `trace` must be a letter of the automaton: one of "
                   "the formula's propositions or `props`, or \"\" (else 422 naming the letter).")


class AutomatonAnswer(Answer):
    formula = fields.String(required=True, metadata={"description": "the formula in negation normal form"})
    states = fields.Integer(required=True)
    initial = fields.Integer(required=True, metadata={"description": "the state before the first letter"})
    accepting = fields.List(fields.Integer(), required=True)
    transitions = fields.List(fields.List(fields.Raw()), required=True, metadata={
        "description": "[from, letter, to]; a missing transition means rejection"})
    letters = fields.List(fields.String(), required=True)
    distance = fields.List(fields.Integer(allow_none=True), required=True, metadata={
        "description": "per state, the least letters to acceptance"})
    run = fields.List(fields.Integer(allow_none=True), metadata={
        "description": "the state after each letter of `trace`; null once the trace is rejected"})
    accepted = fields.Boolean(metadata={"description": "whether `trace` ends in an accepting state"})


def _run(automaton, trace: list[str]) -> list[int | None]:
    """The state after each letter; a letter the automaton does not know is a 422 naming it."""
    states, state = [], automaton.initial
    for i, letter in enumerate(trace):
        if letter not in automaton.letters:
            shown = ", ".join(repr(x) for x in automaton.letters)
            raise Problem(422, "bad-letter", f"{letter!r} is not a letter of this automaton "
                          f"({shown})", field=f"trace[{i}]")
        state = None if state is None else automaton.step(state, letter)
        states.append(state)
    return states


@blp.route("/automaton", methods=["POST"])
@blp.arguments(AutomatonRequest())
@blp.response(200, AutomatonAnswer)
@blp.doc(description=AUTOMATON_RULES)
def automaton(body):
    """The deterministic automaton of a co-safe formula over its propositions, `props` and ""
    (docs/CONTRACT.md, section 3, `ontoplan automaton`); with `trace`, its run."""
    from kb import ltl
    from planner_backend.search.automaton import build_automaton

    nnf = ltl.normalize(body["formula"])
    if len(set(body["props"]) | ltl.propositions(nnf)) > LIGHT_LETTERS:
        heavy()
    found = build_automaton(nnf, body["props"])
    answer = {"formula": ltl.to_text(nnf), **found.to_json()}
    if "trace" in body:
        answer["run"] = _run(found, body["trace"])
        answer["accepted"] = bool(answer["run"]) and answer["run"][-1] in found.accepting
    return answer
