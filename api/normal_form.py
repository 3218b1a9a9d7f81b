"""POST /v1/normal-form: a co-safe formula's negation normal form, as text and as the AST of
kb.ltl, from the rule base (prolog_rules/ltl.pl): what a planner on another machine builds its
automata from and certifies against, so that it needs no Prolog of its own (kb/remote.py).

Its schemas live here rather than in api/schemas.py because no other resource uses them.
"""

from __future__ import annotations

import marshmallow as ma
from marshmallow import fields, validate

from api.bodies import Blueprint
from api.fields import REGION_NAME, Answer, formula_text, scene_name
from api.schemas import FORMULA_RULES
from kb import ltl
from kb.limits import MAX_REGIONS

blp = Blueprint("normal-form", __name__, url_prefix="/v1", description="normal forms of formulas")


class NormalFormRequest(ma.Schema):
    formula = formula_text(required=True, metadata={"example": "F (p1 & F p2) & !p3"})
    propositions = fields.List(scene_name(REGION_NAME), validate=validate.Length(max=MAX_REGIONS), metadata={
        "description": "the propositions the formula may name (a scene's regions); another one is "
                       "a 422 naming its position"})


class NormalFormAnswer(Answer):
    formula = fields.String(required=True, metadata={"description": "the normal form as text"})
    ast = fields.List(fields.Raw(), required=True, metadata={
        "description": "the normal form as nested arrays, operator first: "
                       "[\"eventually\", [\"and\", [\"prop\", \"p1\"], [\"true\"]]] (ARCHITECTURE.md, "
                       "\"LTL formulas\")"})


@blp.route("/normal-form", methods=["POST"])
@blp.arguments(NormalFormRequest())
@blp.response(200, NormalFormAnswer)
@blp.doc(description=FORMULA_RULES)
def normal_form(body):
    """The negation normal form of a co-safe formula (docs/CONTRACT.md, section 2)."""
    nnf = ltl.normalize(body["formula"], body.get("propositions"))
    return {"formula": ltl.to_text(nnf), "ast": nnf}
