"""The service's marshmallow schemas: they validate the requests (webargs, through flask-smorest)
and, through apispec, are the OpenAPI 3 document at `/openapi.json`, so the checks and the
published description can never disagree.

Request schemas refuse unknown fields (`additionalProperties: false` in the document); answer
schemas allow them (the knowledge base may add fields; clients must ignore what they do not know).
Scene documents are checked twice: here for their shape, then by `kb.scene.scene_from_dict` for
what a schema cannot say (overlapping regions, LTL keywords as names, …). Views take request
schemas as instances made once (`@blp.arguments(Schema())`): given the class, webargs builds the
schema and every nested one anew for each request, a third of the service's time per question.
"""

from __future__ import annotations

import math

import marshmallow as ma
from marshmallow import fields, validate

#: The largest time limit a plan job may ask for, in seconds.
MAX_PLAN_TIME = 600.0
#: The most true worlds a plan job may execute in, and replay its plan in.
MAX_EXECUTION_WORLDS = 100
MAX_ROBUSTNESS_WORLDS = 1000
#: Answer and time limits of `/v1/query`.
MAX_QUERY_ANSWERS = 1000
MAX_QUERY_SECONDS = 10.0
MAX_VALIDITY_CHECKS = 1000
SCENE_ID = r"^[a-z0-9-]+$"


def number(**kw):
    return fields.Float(allow_nan=False, **kw)


class Vector(fields.List):
    """A list of `n` finite numbers (a pose, a point, a size), documented as the list of numbers
    it is and read in one pass: a Float field per item made up most of the time of reading a
    planner's request, which holds a few poses per contact check."""

    def __init__(self, n: int, **kw):
        super().__init__(number(), validate=validate.Length(equal=n), **kw)

    def _deserialize(self, value, attr, data, **kwargs):
        if not isinstance(value, list):
            raise self.make_error("invalid")
        numbers, errors = finite_numbers(value)
        if errors:
            raise ma.ValidationError(errors, valid_data=numbers)
        return numbers


def finite_numbers(items: list) -> tuple[list[float], dict[int, list[str]]]:
    """The finite numbers among `items` as floats, and the messages of the other positions."""
    numbers, errors = [], {}
    for i, item in enumerate(items):
        try:
            number_ = float(item)
        except (TypeError, ValueError, OverflowError):
            number_ = math.nan
        if isinstance(item, (bool, str)) or not math.isfinite(number_):
            errors[i] = ["Not a valid finite number."]
        else:
            numbers.append(number_)
    return numbers, errors


class Answer(ma.Schema):
    """An answer schema: unknown fields are allowed (and documented as allowed)."""

    class Meta:
        unknown = ma.INCLUDE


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
    position = fields.Integer(metadata={"description": "0-based offset in a formula or goal text"})
    errors = fields.List(fields.Nested(FieldError))


# --- health ---------------------------------------------------------------------------------


class HealthSchema(Answer):
    status = fields.String(required=True, metadata={"example": "ok"})
    ontoplan = fields.String(required=True, metadata={"description": "version of the service"})
    swi_prolog = fields.String(required=True, metadata={"description": "version of SWI-Prolog"})
    ontology = fields.String(required=True, metadata={"description": "version of the project ontology"})
    writes_enabled = fields.Boolean(required=True, metadata={
        "description": "whether an API token is configured (requests that change knowledge need it)"})


# --- scenes (contract section 1) -------------------------------------------------------------


class BoxSchema(ma.Schema):
    center = Vector(2, required=True)
    size = fields.List(number(validate=validate.Range(min=0, min_inclusive=False)),
                       validate=validate.Length(equal=2), required=True)
    height = number(validate=validate.Range(min=0, min_inclusive=False))
    yaw = number()


class BodySchema(ma.Schema):
    name = fields.String(required=True, validate=validate.Regexp(SCENE_ID))
    movable = fields.Boolean(required=True, truthy={True}, falsy={False})
    box = fields.Nested(BoxSchema, required=True)
    mass = number(validate=validate.Range(min=0, min_inclusive=False))
    friction = number(validate=validate.Range(min=0))
    push_axes = fields.List(fields.String(validate=validate.OneOf(["x", "y"])),
                            validate=validate.Length(min=1, max=2))


class RobotSchema(ma.Schema):
    model = fields.String(required=True, validate=validate.OneOf(["sphere", "car"]))
    radius = number(required=True, validate=validate.Range(min=0))
    mass = number(validate=validate.Range(min=0, min_inclusive=False))
    start = Vector(3, required=True)
    max_force = number(validate=validate.Range(min=0, min_inclusive=False))
    max_speed = number(required=True, validate=validate.Range(min=0, min_inclusive=False))


class RegionSchema(ma.Schema):
    name = fields.String(required=True, validate=validate.Regexp(r"^[a-z_][a-z0-9_]*$"))
    polygon = fields.List(Vector(2), required=True, validate=validate.Length(min=3))


class SceneSchema(ma.Schema):
    """A scene document (contract section 1)."""

    name = fields.String(required=True, validate=validate.Regexp(SCENE_ID))
    workspace = Vector(4, required=True, metadata={"description": "xmin, ymin, xmax, ymax"})
    robot = fields.Nested(RobotSchema, required=True)
    bodies = fields.List(fields.Nested(BodySchema))
    regions = fields.List(fields.Nested(RegionSchema), required=True)
    formula = fields.String(metadata={"description": "the default task (LTL, contract section 2)"})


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
    robot = Vector(3, required=True, metadata={"description": "x, y, yaw", "example": [5.0, 5.0, 0.0]})
    bodies = fields.Dict(keys=fields.String(), values=Vector(3), metadata={
        "description": "body name -> [x, y, yaw]; bodies left out stay at their scene pose"})


class Quick(fields.Nested):
    """`Nested(schema)`, documented as that schema, whose well-formed values are read by `quick`
    in one pass: a planner sends thousands of states, and marshmallow's load of the nested
    schemas was a third of the service's time per question. `quick(value)` returns what the
    schema's load would, or None for anything it does not recognise as plainly valid; that goes
    to the schema, which gives the messages. So `quick` may only accept less than the schema."""

    def __init__(self, schema, quick, **kw):
        super().__init__(schema, **kw)
        self.quick = quick

    def _deserialize(self, value, attr, data, partial=None, **kwargs):
        found = self.quick(value)
        if found is not None:
            return found
        return super()._deserialize(value, attr, data, partial=partial, **kwargs)


def quick_vector(value, n: int) -> list[float] | None:
    """What Vector(n) loads from `value`, if it is plainly a list of n finite numbers."""
    if type(value) is not list or len(value) != n:
        return None
    numbers, errors = finite_numbers(value)
    return None if errors else numbers


def quick_state(value) -> dict | None:
    """What StateSchema loads from a plainly valid state."""
    if type(value) is not dict or "robot" not in value or not value.keys() <= {"robot", "bodies"}:
        return None
    robot = quick_vector(value["robot"], 3)
    if robot is None:
        return None
    if "bodies" not in value:
        return {"robot": robot}
    bodies = value["bodies"]
    if type(bodies) is not dict:
        return None
    poses = {}
    for name, pose in bodies.items():
        pose = quick_vector(pose, 3)
        if type(name) is not str or pose is None:
            return None
        poses[name] = pose
    return {"robot": robot, "bodies": poses}


def quick_check(value) -> dict | None:
    """What ValidityCheck loads from a plainly valid contact check."""
    if type(value) is not dict or value.keys() != {"state", "contacts"}:
        return None
    state, contacts = quick_state(value["state"]), value["contacts"]
    if state is None or type(contacts) is not list or not all(type(c) is str for c in contacts):
        return None
    return {"state": state, "contacts": list(contacts)}


class EvaluateRequest(ma.Schema):
    scene_id = fields.String(validate=validate.Regexp(SCENE_ID), metadata={"description": "a stored scene",
                                                                           "example": "scenario-a"})
    scene = fields.Nested(SceneSchema, metadata={"description": "or the scene itself (not stored)"})
    formula = fields.String(metadata={"description": "defaults to the scene's formula"})

    @ma.validates_schema
    def one_scene(self, data, **kwargs):
        if ("scene_id" in data) == ("scene" in data):
            raise ma.ValidationError("give exactly one of scene_id and scene", "scene_id")


class SceneRequest(ma.Schema):
    scene_id = fields.String(required=True, validate=validate.Regexp(SCENE_ID), metadata={"example": "scenario-a"})


class InferenceRequest(SceneRequest):
    state = Quick(StateSchema, quick_state, required=True)
    previous = Quick(StateSchema, quick_state, metadata={"description": "the state before; the answer then lists `changes`"})


class ValidityRequest(SceneRequest):
    state = Quick(StateSchema, quick_state, required=True)
    contacts = fields.List(fields.String(), required=True, metadata={"description": "names of the bodies the robot touches"})


class ValidityCheck(ma.Schema):
    state = fields.Nested(StateSchema, required=True)
    contacts = fields.List(fields.String(), required=True, metadata={"description": "names of the bodies the robot touches"})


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
        "description": "the fixed, immovable or jammed body that stops the push; null: the workspace edge"})
    useful = fields.Boolean(metadata={"description": "the robot can stand here (active) and the push "
                                                     "has travel"})


class BodyKnowledge(Answer):
    class_ = fields.String(data_key="class", required=True)
    push_directions = fields.List(fields.String(), required=True)
    mregions = fields.List(fields.Nested(MRegion))
    immovable = fields.Boolean(metadata={"description": "too heavy for this robot to push (FixedBody)"})
    jammed = fields.Boolean(metadata={"description": "no push can move it from its scene pose (FixedBody)"})


class EvaluateAnswer(Answer):
    formula = fields.String(required=True)
    feasible = fields.Boolean(required=True)
    simplified = fields.String(required=True, allow_none=True)
    nonvalid = fields.List(fields.Nested(Nonvalid), required=True)
    bodies = fields.Dict(keys=fields.String(), values=fields.Nested(BodyKnowledge), required=True)


class Change(Answer):
    body = fields.String(required=True)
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


# --- query ----------------------------------------------------------------------------------


class QueryRequest(ma.Schema):
    goal = fields.String(required=True, validate=validate.Length(min=1, max=4000), metadata={
        "description": "a Prolog goal over the offered read predicates, e.g. "
                       "`scene_body(S, B), body_class(S, B, C)`", "example": "member(X, [a, b])"})
    limit = fields.Integer(load_default=100, validate=validate.Range(min=1, max=MAX_QUERY_ANSWERS))
    time_limit = number(load_default=2.0, validate=validate.Range(min=0.01, max=MAX_QUERY_SECONDS),
                        metadata={"description": "seconds"})


class QueryAnswer(Answer):
    answers = fields.List(fields.Dict(keys=fields.String()), required=True, metadata={
        "description": "one object per solution: variable name -> value (atoms and strings as "
                       "strings, numbers, lists; other terms as their Prolog text; unbound: null)"})
    more = fields.Boolean(required=True, metadata={"description": "true when `limit` cut the answers short"})


# --- plans ----------------------------------------------------------------------------------


class PlanRequest(ma.Schema):
    scene_id = fields.String(required=True, validate=validate.Regexp(SCENE_ID))
    formula = fields.String()
    seed = fields.Integer(load_default=0, validate=validate.Range(min=0, max=2**31 - 1))
    time_limit = number(load_default=60.0, validate=validate.Range(min=0, max=MAX_PLAN_TIME, min_inclusive=False))
    knowledge = fields.Boolean(load_default=True, truthy={True}, falsy={False})
    planner = fields.String(load_default="ltl", validate=validate.OneOf(["ltl", "rrt", "kpiece1", "est"]))
    # execution under model error (planner_backend/model_error.py, execution.py), as `ontoplan
    # plan --robustness` and `ontoplan execute` take it; the plan gets `robustness`, `execution`
    robustness = fields.Integer(validate=validate.Range(min=1, max=MAX_ROBUSTNESS_WORLDS), metadata={
        "description": "replay the plan open-loop in this many sampled true worlds; the plan's "
                       "`robustness` says in how many it is still accepted"})
    worlds = fields.Integer(validate=validate.Range(min=1, max=MAX_EXECUTION_WORLDS), metadata={
        "description": "execute the plan closed-loop in this many sampled true worlds; the plan's "
                       "`execution` is what `ontoplan execute --json` gives, without its `plan`"})
    model_error = number(validate=validate.Range(min=0, max=0.9), metadata={
        "description": "relative error of the movable bodies' masses and frictions and of the robot's "
                       "force (default 0.1)"})
    pose_error = number(validate=validate.Range(min=0, max=1.0), metadata={
        "description": "metres by which initial positions may be off (default 0.02)"})
    actuation_error = number(validate=validate.Range(min=0, max=0.9), metadata={
        "description": "relative error of the robot's force alone (default: model_error)"})


class PlanCreated(Answer):
    id = fields.String(required=True)


class PlanJob(Answer):
    id = fields.String(required=True)
    status = fields.String(required=True, validate=validate.OneOf(
        ["queued", "running", "done", "failed", "cancelled"]))
    request = fields.Dict(required=True)
    progress = fields.Dict(allow_none=True, metadata={
        "description": "live: elapsed, tree_size, lead, distance; while executing in sampled worlds, "
                       "`execution`: the world last done (world, worlds, succeeded, "
                       "open_loop_succeeded, reason, replans, time)"})
    plan = fields.Dict(allow_none=True, metadata={"description": "the plan JSON of `ontoplan plan`, when done"})
    error = fields.Nested(ProblemSchema, allow_none=True)
    created = fields.Float(required=True)
    started = fields.Float(allow_none=True)
    finished = fields.Float(allow_none=True)
