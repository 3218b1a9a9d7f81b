"""The service's marshmallow schemas: they validate the requests (webargs, through flask-smorest)
and, through apispec, are the OpenAPI 3 document at `/openapi.json`, so the checks and the
published description can never disagree.

Request schemas refuse unknown fields (`additionalProperties: false` in the document); answer
schemas allow them (the knowledge base may add fields; clients must ignore what they do not know).
Scene documents are checked twice: here for their shape, then by `kb.scene.scene_from_dict` for
what a schema cannot say (overlapping regions, LTL keywords as names, …). Views take request
schemas as instances made once (`@blp.arguments(Schema())`): given the class, webargs builds the
schema and every nested one anew for each request, a large share of a question's time.
"""


from __future__ import annotations

import marshmallow as ma
from marshmallow import fields, validate

from api.fields import (CONTACT_NAME, REGION_NAME, Answer, Quick, StrictBoolean, Variants, Vector,
                        WholeMatch, formula_text, positive, scene_name, scene_number)
from kb.limits import (MAX_BODIES, MAX_FORMULA_LENGTH, MAX_MAGNITUDE, MAX_NAME_LENGTH, MAX_POLYGON_POINTS,
                       MAX_REGIONS, MAX_VALIDITY_CHECKS)
from kb.scene import CONTROL_RE, GRAVITY
from kb.state import StateError, read_state


# --- problems -------------------------------------------------------------------------------


class FieldError(Answer):
    field = fields.String(required=True, metadata={"description": "the field at fault, e.g. `bodies[0].mass`"})
    message = fields.String(required=True)


class ProblemSchema(Answer):
    """application/problem+json (RFC 9457)."""

    type = fields.String(required=True, metadata={"description": "URI naming the kind of problem"})
    title = fields.String(required=True)
    status = fields.Integer(required=True)
    detail = fields.String(required=True)
    field = fields.String(metadata={"description": "the field (or file position) at fault"})
    position = fields.Integer(metadata={"description": "0-based offset in a formula, goal or body text"})
    limit = fields.Float(metadata={"description": "the limit of the contract the request broke"})
    errors = fields.List(fields.Nested(FieldError))


# --- health ---------------------------------------------------------------------------------


class HealthSchema(Answer):
    status = fields.String(required=True, metadata={"example": "ok"})
    ontoplan = fields.String(required=True, metadata={"description": "version of the service"})
    swi_prolog = fields.String(required=True, metadata={"description": "version of SWI-Prolog"})
    ontology = fields.String(required=True, metadata={"description": "version of the project ontology"})
    writes_enabled = fields.Boolean(required=True, metadata={
        "description": "whether an API token is configured (requests that change knowledge need it)"})


# --- scenes (docs/CONTRACT.md, section 1) ---------------------------------------------------------


class BoxSchema(ma.Schema):
    center = Vector(2, MAX_MAGNITUDE, required=True)
    size = fields.List(positive(), validate=validate.Length(equal=2), required=True)
    height = positive()
    yaw = scene_number()


class FixedBodySchema(ma.Schema):
    """A fixed body (B_fixed): no mass, friction or push axes."""

    name = scene_name(required=True)
    movable = StrictBoolean(required=True, metadata={"enum": [False]})
    box = fields.Nested(BoxSchema, required=True)


class MovableBodySchema(FixedBodySchema):
    """A movable body; whether it is freely or constraint-oriented movable is inferred."""

    movable = StrictBoolean(required=True, metadata={"enum": [True]})
    mass = positive(required=True)
    friction = scene_number(low=0, required=True)
    push_axes = fields.List(fields.String(validate=validate.OneOf(["x", "y"])),
                            validate=validate.Length(min=1, max=2),
                            metadata={"uniqueItems": True, "description": "body frame; default both"})

    @ma.validates("push_axes")
    def distinct_axes(self, axes, **kwargs):
        if len(set(axes)) != len(axes):
            raise ma.ValidationError("Axes must be distinct.")


class CarRobotSchema(ma.Schema):
    """A kinematic car (docs/CONTRACT.md, section 5): a point robot when its radius is 0; its mass and
    force are ignored."""

    model = fields.String(required=True, validate=validate.OneOf(["car"]))
    radius = scene_number(low=0, required=True)
    mass = positive()
    start = Vector(3, MAX_MAGNITUDE, required=True)
    max_force = positive()
    max_speed = positive(required=True)


class SphereRobotSchema(CarRobotSchema):
    """The dynamic sphere that pushes bodies (pybullet)."""

    model = fields.String(required=True, validate=validate.OneOf(["sphere"]))
    radius = positive(required=True)
    max_force = positive(required=True)


class RegionSchema(ma.Schema):
    name = scene_name(REGION_NAME, required=True)
    polygon = fields.List(Vector(2, MAX_MAGNITUDE), required=True,
                          validate=validate.Length(min=3, max=MAX_POLYGON_POINTS))


#: What the service refuses of a scene beyond what its schema says (the operations that take
#: scenes say it in their descriptions; OpenAPI cannot).
SCENE_RULES = ("Beyond its schema, a scene is refused (422, naming the field) when its workspace's "
               "xmin is not below its xmax or ymin below ymax, two bodies or two regions share a "
               "name, a region's polygon is not simple or has no area, regions overlap, a body lies "
               "outside the workspace, the robot starts outside the workspace or inside a body, or "
               "a car scene has movable bodies.")
#: ... of a state, and of a formula.
STATE_RULES = "The names in a state's `bodies` must be bodies of the scene (else 422 naming the field)."
FORMULA_RULES = ("A formula must be co-safe (docs/CONTRACT.md, section 2), name only the scene's regions and "
                 "keep to the limits of the contract, its automaton too (else 422 with the position).")


class SceneSchema(ma.Schema):
    """A scene document (docs/CONTRACT.md, section 1); see SCENE_RULES."""

    name = scene_name(required=True)
    workspace = Vector(4, MAX_MAGNITUDE, required=True, metadata={"description": "xmin, ymin, xmax, ymax"})
    robot = Variants("model", {"sphere": SphereRobotSchema, "car": CarRobotSchema}, required=True)
    bodies = fields.List(Variants("movable", {False: FixedBodySchema, True: MovableBodySchema}),
                         validate=validate.Length(max=MAX_BODIES))
    regions = fields.List(fields.Nested(RegionSchema), required=True, validate=validate.Length(max=MAX_REGIONS))
    formula = fields.String(validate=validate.Length(max=MAX_FORMULA_LENGTH),
                            metadata={"description": "the default task (LTL, docs/CONTRACT.md section 2)"})
    gravity = positive(metadata={"description": "m/s², for the floor friction μ·m·g of the movable "
                                                f"bodies; absent: {GRAVITY:g}"})


class SceneCreated(Answer):
    id = fields.String(required=True, metadata={"description": "the scene's id: its name"})
    revision = fields.Integer(required=True, metadata={"description": "increases with every replacement"})


class SceneSummary(SceneCreated):
    name = fields.String(required=True)
    source = fields.String(required=True, metadata={"description": "`json` or `owl`: how it was uploaded"})


class SceneList(Answer):
    scenes = fields.List(fields.Nested(SceneSummary), required=True)


# --- reasoning (ARCHITECTURE.md, "Knowledge answers") ---------------------------------------


class StateSchema(ma.Schema):
    """A state of the world in the scene of the request; see STATE_RULES."""

    robot = Vector(3, MAX_MAGNITUDE, required=True, metadata={"description": "x, y, yaw", "example": [5.0, 5.0, 0.0]})
    bodies = fields.Dict(keys=fields.String(), values=Vector(3, MAX_MAGNITUDE), validate=validate.Length(max=MAX_BODIES),
                         metadata={"description": "body name -> [x, y, yaw]; bodies left out stay at "
                                                  "their scene pose"})


def loaded_state(value) -> dict:
    """The state `value` as kb.state.read_state reads it (the one checker of a state, which the
    knowledge base calls too), its refusal as the messages of the field it names."""
    try:
        robot, bodies = read_state(value, "")
    except StateError as exc:
        messages = [exc.reason]
        for part in reversed(exc.path):
            messages = {part: messages}
        raise ma.ValidationError(messages) from None
    return {"robot": list(robot), "bodies": {name: list(pose) for name, pose in bodies.items()}}


class StateField(fields.Nested):
    """A state: documented as StateSchema, read by `loaded_state`."""

    def __init__(self, **kw):
        super().__init__(StateSchema, **kw)

    def _deserialize(self, value, attr, data, partial=None, **kwargs):
        return loaded_state(value)


def quick_check(value) -> dict | None:
    """What ValidityCheck loads from a plainly valid contact check."""
    if type(value) is not dict or value.keys() != {"state", "contacts"}:
        return None
    contacts = value["contacts"]
    if (type(contacts) is not list or len(contacts) > MAX_BODIES
            or not all(type(c) is str and len(c) <= MAX_NAME_LENGTH and not CONTROL_RE.search(c) for c in contacts)):
        return None
    try:
        state = loaded_state(value["state"])
    except ma.ValidationError:
        return None
    return {"state": state, "contacts": list(contacts)}


def evaluated_scene_id(**kw):
    return scene_name(metadata={"description": "a stored scene", "example": "scenario-a"}, **kw)


def evaluated_scene(**kw):
    return fields.Nested(SceneSchema, metadata={"description": "the scene itself (not stored)"}, **kw)


def evaluated_formula():
    return formula_text(metadata={"description": "defaults to the scene's formula"})


class EvaluateStoredScene(ma.Schema):
    """Evaluate a stored scene."""

    scene_id = evaluated_scene_id(required=True)
    formula = evaluated_formula()


class EvaluateSentScene(ma.Schema):
    """Evaluate a scene sent along (not stored)."""

    scene = evaluated_scene(required=True)
    formula = evaluated_formula()


class EvaluateRequest(ma.Schema):
    """What POST /v1/evaluate reads: one of its two shapes, as which it is documented."""

    SHAPES = (EvaluateStoredScene, EvaluateSentScene)

    scene_id = evaluated_scene_id()
    scene = evaluated_scene()
    formula = evaluated_formula()

    @ma.validates_schema
    def one_scene(self, data, **kwargs):
        if ("scene_id" in data) == ("scene" in data):
            raise ma.ValidationError("give exactly one of scene_id and scene", "scene_id")


class SceneRequest(ma.Schema):
    scene_id = scene_name(required=True, metadata={"example": "scenario-a"})


def contact_names(**kw):
    """Names of the bodies the robot touches: any text but control characters (a name that is
    not the scene's is an `unknown-body` violation), at most the length of a name."""
    return fields.List(fields.String(validate=[WholeMatch(CONTACT_NAME), validate.Length(max=MAX_NAME_LENGTH)]),
                       validate=validate.Length(max=MAX_BODIES), **kw)


class InferenceRequest(SceneRequest):
    state = StateField(required=True)
    previous = StateField(metadata={"description": "the state before; the answer then lists `changes`"})
    focus = contact_names(metadata={"description": "names of bodies of the scene: κ of these only "
                                                   "(in the scene's order); absent: of every body"})


class ValidityRequest(SceneRequest):
    state = StateField(required=True)
    contacts = contact_names(required=True, metadata={"description": "names of the bodies the robot touches"})


class ValidityCheck(ma.Schema):
    state = StateField(required=True)
    contacts = contact_names(required=True, metadata={"description": "names of the bodies the robot touches"})


class ValidityBatchRequest(SceneRequest):
    checks = fields.List(Quick(ValidityCheck, quick_check), required=True,
                         validate=validate.Length(min=1, max=MAX_VALIDITY_CHECKS),
                         metadata={"description": "several contact checks, answered in order in one query"})


class Nonvalid(Answer):
    proposition = fields.String(required=True)
    reason = fields.String(required=True)
    detail = fields.String()


class MRegion(Answer):
    direction = fields.String(required=True)
    polygon = fields.List(fields.List(fields.Float()), required=True)
    active = fields.Boolean(required=True)
    reason = fields.String()
    by = fields.String()
    travel = fields.Float(metadata={"description": "how far the push along `direction` carries the "
                                                   "body before it meets what stops it (m)"})
    stopped_by = fields.String(allow_none=True, metadata={
        "description": "the fixed, immovable or jammed body that stops the push, or the movable body "
                       "whose friction the chain pushed along cannot take on; null: the workspace edge"})
    useful = fields.Boolean(metadata={"description": "the robot can stand here (active) and the push "
                                                     "has travel"})
    chain = fields.List(fields.String(), metadata={
        "description": "the movable bodies the push carries along, in the order it meets them"})
    force = fields.Float(metadata={"description": "the floor friction of the pushed body and its chain "
                                                  "together (N)"})
    contact = fields.Boolean(metadata={"description": "the robot may touch the body from here "
                                                      "(docs/CONTRACT.md, section 3: contact faces)"})


class BodyKnowledge(Answer):
    class_ = fields.String(data_key="class", required=True)
    push_directions = fields.List(fields.String(), required=True)
    mregions = fields.List(fields.Nested(MRegion))
    immovable = fields.Boolean(metadata={"description": "too heavy for this robot to push (FixedBody)"})
    jammed = fields.Boolean(metadata={"description": "no push can move it from its scene pose (FixedBody)"})


class EvaluateAnswer(Answer):
    formula = fields.String(required=True, allow_none=True, metadata={
        "description": "φ normalised; null when neither the request nor the scene gives one"})
    feasible = fields.Boolean(required=True)
    simplified = fields.String(required=True, allow_none=True)
    nonvalid = fields.List(fields.Nested(Nonvalid), required=True)
    bodies = fields.Dict(keys=fields.String(), values=fields.Nested(BodyKnowledge), required=True)


class Change(Answer):
    body = fields.String(required=True)
    from_ = fields.String(data_key="from", required=True)
    to = fields.String(required=True)
    activated = fields.List(fields.String())
    deactivated = fields.List(fields.String())


class InferenceAnswer(Answer):
    bodies = fields.Dict(keys=fields.String(), values=fields.Nested(BodyKnowledge), required=True)
    changes = fields.List(fields.Nested(Change))


class Violation(Answer):
    reason = fields.String(required=True)
    body = fields.String()
    detail = fields.String()


class ValidityAnswer(Answer):
    valid = fields.Boolean(required=True)
    violations = fields.List(fields.Nested(Violation), required=True)


class ValidityBatchAnswer(Answer):
    results = fields.List(fields.Nested(ValidityAnswer), required=True)
