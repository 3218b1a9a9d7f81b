"""POST /v1/evaluate, /v1/inference, /v1/validity: the in-process knowledge base's answers,
field for field as `ontoplan evaluate --json` and `kb.local.LocalKnowledgeBase` give them."""

from __future__ import annotations

from flask import jsonify
from api.bodies import Blueprint

from api.extensions import get_knowledge
from api.schemas import (FORMULA_RULES, SCENE_RULES, STATE_RULES, EvaluateAnswer, EvaluateRequest,
                         InferenceAnswer, InferenceRequest, ValidityAnswer, ValidityBatchAnswer,
                         ValidityBatchRequest, ValidityRequest)
from kb.scene import scene_from_dict

blp = Blueprint("reasoning", __name__, url_prefix="/v1", description="reasoning (Algorithm 2, INFERENCE, VALIDITYCHECKER)")


@blp.route("/evaluate", methods=["POST"])
@blp.doc(description=f"{SCENE_RULES} {FORMULA_RULES}")
@blp.arguments(EvaluateRequest())
@blp.response(200, EvaluateAnswer)
def evaluate(body):
    """Algorithm 2 on a stored scene (`scene_id`) or one sent along (`scene`, not stored). An
    infeasible formula is an answer (`feasible: false`), not an error."""
    k = get_knowledge()
    scene = k.stored_scene(body["scene_id"]) if "scene_id" in body else scene_from_dict(body["scene"], "scene")
    return jsonify(k.ask("evaluate", scene, body.get("formula")))


@blp.route("/inference", methods=["POST"])
@blp.doc(description=STATE_RULES)
@blp.arguments(InferenceRequest())
@blp.response(200, InferenceAnswer)
def inference(body):
    """INFERENCE: the instantiated knowledge κ in `state` (with `changes` since `previous`), of
    the bodies named in `focus` when it is given."""
    k = get_knowledge()
    return jsonify(k.ask("inference", k.stored_scene(body["scene_id"]), body["state"], body.get("previous"),
                         body.get("focus")))


@blp.route("/validity", methods=["POST"])
@blp.doc(description=STATE_RULES)
@blp.arguments(ValidityRequest())
@blp.response(200, ValidityAnswer)
def validity(body):
    """The knowledge part of VALIDITYCHECKER for the robot touching the bodies `contacts`."""
    k = get_knowledge()
    return jsonify(k.ask("validity", k.stored_scene(body["scene_id"]), body["state"], body["contacts"]))


@blp.route("/validity/batch", methods=["POST"])
@blp.doc(description=STATE_RULES)
@blp.arguments(ValidityBatchRequest())
@blp.response(200, ValidityBatchAnswer)
def validity_batch(body):
    """`/v1/validity` for several `checks` at once, answered in order: what a planner asks for
    the steps of one propagation, in one round trip."""
    k = get_knowledge()
    checks = [(c["state"], c["contacts"]) for c in body["checks"]]
    return jsonify({"results": k.ask("validity_batch", k.stored_scene(body["scene_id"]), checks)})
