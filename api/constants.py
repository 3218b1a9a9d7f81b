"""GET /v1/constants: the rule base's constants that a planner's own geometry takes from it
(answers:constant/2), so that a planner on another machine uses the rules' numbers, not copies.

Its schema lives here rather than in api/schemas.py because no other resource uses it.
"""

from __future__ import annotations

from marshmallow import fields

from api.bodies import Blueprint
from api.extensions import get_knowledge
from api.fields import Answer

blp = Blueprint("constants", __name__, url_prefix="/v1", description="the rule base's constants")


class ConstantsAnswer(Answer):
    contact_slop = fields.Float(required=True, metadata={
        "description": "the depth of overlap (m) that still counts as touching (rectangles:contact_slop/1)"})
    contact_wedge = fields.Float(required=True, metadata={
        "description": "the least room (m) beside a face from which the robot gets at it (contact:contact_wedge/1)"})
    mregion_depth_radii = fields.Float(required=True, metadata={
        "description": "how deep an mRegion is, in robot radii (mregions:mregion_depth_radii/1)"})


@blp.route("/constants")
@blp.response(200, ConstantsAnswer)
def constants():
    """The rule base's constants that planners compute with (docs/CONTRACT.md, section 4)."""
    return get_knowledge().kb.constants()
