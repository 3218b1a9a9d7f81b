"""POST /v1/query: a read-only Prolog goal over the rule base, for people who know Prolog (as
KnowRob users query it). The goal is passed to api/query.pl as a string and only read there as
data; see that module for the gates a goal passes (whitelist, library(sandbox), time limit)."""

from __future__ import annotations

import json

import marshmallow as ma
from marshmallow import fields, validate

from api.bodies import Blueprint
from api.extensions import get_knowledge
from api.fields import Answer, integer, number, scene_name
from api.problems import Problem
from kb.engine import PrologError
from kb.limits import MAX_QUERY_ANSWERS, MAX_QUERY_SECONDS

blp = Blueprint("query", __name__, url_prefix="/v1/query", description="read-only Prolog queries")

class QueryRequest(ma.Schema):
    goal = fields.String(required=True, validate=validate.Length(min=1, max=4000), metadata={
        "description": "a Prolog goal over the offered read predicates, e.g. "
                       "`scene_body(S, B), body_class(S, B, C)`", "example": "member(X, [a, b])"})
    limit = integer(load_default=100, validate=validate.Range(min=1, max=MAX_QUERY_ANSWERS))
    time_limit = number(load_default=2.0, validate=validate.Range(min=0.01, max=MAX_QUERY_SECONDS),
                        metadata={"description": "seconds"})


class QueryAnswer(Answer):
    answers = fields.List(fields.Dict(keys=fields.String()), required=True, metadata={
        "description": "one object per solution: variable name -> value (atoms and strings as "
                       "strings, numbers, lists; other terms as their Prolog text; unbound: null)"})
    more = fields.Boolean(required=True, metadata={"description": "true when `limit` cut the answers short"})


#: What a goal ran out of (run_query/5's resource_limit(What, Most)), said with its bound.
RESOURCES = {"stack": "more than {} bytes of stack",
             "text_length": "a text (atom or string) of more than {} characters",
             "atoms": "more than {} atoms made by its text built-ins",
             "atom_text": "more than {} characters of atoms made by its text built-ins"}


class ScopedQueryRequest(QueryRequest):
    scene_id = scene_name(metadata={
        "description": "a stored scene: loaded first, and the goal's variable `Scene` is bound "
                       "to its knowledge-base id"})


class Predicate(ma.Schema):
    name = ma.fields.String(required=True)
    arity = ma.fields.Integer(required=True)
    description = ma.fields.String(required=True)


class PredicateList(ma.Schema):
    predicates = ma.fields.List(ma.fields.Nested(Predicate), required=True)


@blp.route("", methods=["POST"])
@blp.arguments(ScopedQueryRequest())
@blp.response(200, QueryAnswer)
@blp.alt_response(403, "FORBIDDEN")
def query(body):
    """Run `goal` (at most `limit` answers, within `time_limit` seconds). A goal that calls
    anything but the offered predicates and pure built-ins is refused (403)."""
    k = get_knowledge()
    scene = k.stored_scene(body["scene_id"]) if "scene_id" in body else None
    try:
        result = k.query(body["goal"], limit=body["limit"], time_limit=body["time_limit"], scene=scene)
    except PrologError as exc:  # run_query/5 answers every goal; this is a last resort
        raise Problem(422, "query-error", f"the goal could not be run: {exc.term!r}", field="goal") from None
    kind, args = (result, ()) if isinstance(result, str) else (result.name, result.args)
    if kind == "answers":
        text, more = args
        return {"answers": json.loads(text), "more": more == "true"}
    if kind == "syntax_error":
        message, position = args
        raise Problem(422, "query-syntax", str(message), field="goal", position=position)
    if kind == "refused":
        culprit, why = args
        raise Problem(403, "query-refused", f"{culprit}: {why}", field="goal", predicate=str(culprit))
    if kind == "too_large":
        (most,) = args
        raise Problem(422, "query-answer-too-large", f"the answers would be more than {most} "
                      "characters of JSON; ask for fewer (limit) or smaller values", field="limit")
    if kind == "too_deep":
        (levels,) = args
        raise Problem(422, "query-answer-too-large", f"an answer holds lists nested deeper than "
                      f"{levels} levels", field="goal", limit=levels)
    if kind == "resource_limit":
        what, most = args
        raise Problem(422, "query-resource-limit", f"the goal was stopped: it needed "
                      f"{RESOURCES.get(what, 'more {}').format(most or what)}", field="goal",
                      resource=str(what), limit=most or None)
    if kind == "time_limit":
        raise Problem(422, "query-time-limit", f"the goal ran longer than {body['time_limit']} s "
                      "and was stopped", field="time_limit")
    raise Problem(422, "query-error", f"the goal raised an error: {args[0]}", field="goal")


@blp.route("/predicates", methods=["GET"])
@blp.response(200, PredicateList)
def predicates():
    """The knowledge base's read predicates a goal may call."""
    return {"predicates": get_knowledge().offered_predicates()}
