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
from apispec import BasePlugin
from apispec.ext.marshmallow import MarshmallowPlugin
from marshmallow import fields, validate

from kb.limits import (MAX_BODIES, MAX_FORMULA_LENGTH, MAX_MAGNITUDE, MAX_NAME_LENGTH,
                       MAX_POLYGON_POINTS, MAX_REGIONS, MAX_ROBUSTNESS_WORLDS, MAX_SEED)
from kb.scene import CONTROL_CHARACTERS, CONTROL_RE, GRAVITY, LTL_KEYWORDS
from kb.state import StateError, finite_number, read_state

#: The largest time limit a plan job may ask for, in seconds.
MAX_PLAN_TIME = 600.0
#: The most true worlds a plan job may execute in (it replays its plan in MAX_ROBUSTNESS_WORLDS).
MAX_EXECUTION_WORLDS = 100
#: Answer and time limits of `/v1/query`.
MAX_QUERY_ANSWERS = 1000
MAX_QUERY_SECONDS = 10.0
MAX_VALIDITY_CHECKS = 1000
SCENE_ID = r"^[a-z0-9-]+$"
#: A contact's name: any text but control characters (kb.scene.CONTROL_RE).
CONTACT_NAME = f"^[^{CONTROL_CHARACTERS}]*$"
#: A region's name: an LTL proposition, not one of the keywords.
REGION_NAME = r"^(?!(%s)$)[a-z_][a-z0-9_]*$" % "|".join(sorted(LTL_KEYWORDS))


class StrictFloat(fields.Float):
    """A JSON number and nothing else: Float also took numbers written as strings ("0.1")."""

    def _validated(self, value):
        if type(value) not in (int, float):
            raise self.make_error("invalid", input=value)
        return super()._validated(value)


def number(**kw):
    """A number field of a request: a finite JSON number (not a string, not true or false)."""
    return StrictFloat(allow_nan=False, **kw)


def integer(**kw):
    """An integer field of a request: a JSON integer (not 1.5, not "3", not true or false)."""
    return fields.Integer(strict=True, **kw)


class WholeMatch(validate.Regexp):
    """validate.Regexp of the whole value: it calls `re.match`, whose `$` also matches before a
    final newline, so `"box-1\n"` passed for a name. The pattern in the OpenAPI document keeps
    its `^...$`, which means the whole value there (ECMA-262)."""

    def __call__(self, value):
        if self.regex.fullmatch(value) is None:
            raise ma.ValidationError(self._format_error(value))
        return value


def scene_number(*, low=-MAX_MAGNITUDE, low_inclusive=True, **kw):
    """A number of a scene document: finite, at most MAX_MAGNITUDE in size, at least `low`."""
    return number(validate=validate.Range(min=low, max=MAX_MAGNITUDE, min_inclusive=low_inclusive), **kw)


def positive(**kw):
    return scene_number(low=0, low_inclusive=False, **kw)


def scene_name(pattern: str = SCENE_ID, **kw):
    """A name (of a scene, a body, a region): the whole value matches `pattern`, within the
    length of a name."""
    return fields.String(validate=[WholeMatch(pattern), validate.Length(min=1, max=MAX_NAME_LENGTH)], **kw)


def formula_text(**kw):
    return fields.String(validate=validate.Length(min=1, max=MAX_FORMULA_LENGTH), **kw)


class StrictBoolean(fields.Boolean):
    """JSON's true or false and nothing else: Boolean(truthy={True}, falsy={False}) also took 1
    and 0, which equal True and False in a set."""

    def _deserialize(self, value, attr, data, **kwargs):
        if type(value) is not bool:
            raise self.make_error("invalid", input=value)
        return value


class Vector(fields.List):
    """A list of `n` finite numbers (a pose, a point, a size), at most `bound` in size when one is
    given, documented as the list of numbers it is and read in one pass: a Float field per item
    made up most of the time of reading a planner's request, which holds a few poses per contact
    check."""

    def __init__(self, n: int, bound: float | None = None, **kw):
        item = number() if bound is None else scene_number(low=-bound)
        super().__init__(item, validate=validate.Length(equal=n), **kw)
        self.bound = bound

    def _deserialize(self, value, attr, data, **kwargs):
        if not isinstance(value, list):
            raise self.make_error("invalid")
        numbers, errors = finite_numbers(value, self.bound)
        if errors:
            raise ma.ValidationError(errors, valid_data=numbers)
        return numbers


def finite_numbers(items: list, bound: float | None = None) -> tuple[list[float], dict[int, list[str]]]:
    """The finite numbers among `items` (at most `bound` in size) as floats, and the messages of
    the other positions."""
    numbers, errors = [], {}
    for i, item in enumerate(items):
        number_ = finite_number(item)
        if number_ is None:
            errors[i] = ["Not a valid finite number."]
        elif bound is not None and abs(number_) > bound:
            errors[i] = [f"Must be greater than or equal to {-bound} and less than or equal to {bound}."]
        else:
            numbers.append(number_)
    return numbers, errors


class Variants(fields.Field):
    """One of several schemas, chosen by the value of one of its fields (a body's `movable`, a
    robot's `model`), documented as `oneOf` those schemas: what the fields of a fixed body and of
    a movable one, of a sphere and of a car, must be differs, and one schema could only say the
    fields they share."""

    def __init__(self, key: str, schemas: dict, **kw):
        super().__init__(**kw)
        self.key = key
        self.schemas = {choice: schema() for choice, schema in schemas.items()}

    def _deserialize(self, value, attr, data, **kwargs):
        if not isinstance(value, dict):
            raise ma.ValidationError("Not a valid mapping type.")
        choice = value.get(self.key)
        schema = next((s for c, s in self.schemas.items() if type(c) is type(choice) and c == choice), None)
        if schema is None:
            known = ", ".join(str(c).lower() if isinstance(c, bool) else c for c in self.schemas)
            raise ma.ValidationError({self.key: [f"Must be one of: {known}."]})
        return schema.load(value)


def variants_property(converter, field, **kwargs) -> dict:
    """apispec attribute function: a Variants field is `oneOf` its schemas (each a component),
    those with more required fields first. Generated clients (openapi-python-client) try the
    schemas of a `oneOf` in turn and keep the first that reads the value, and a fixed body's
    schema reads a movable body too, dropping its mass and friction: a boolean (`movable`) cannot
    be OpenAPI's discriminator, and such generators do not check a boolean's `enum`."""
    if not isinstance(field, Variants):
        return {}
    schemas = sorted(field.schemas.values(), key=lambda s: -sum(f.required for f in s.fields.values()))
    return {"oneOf": [converter.resolve_nested_schema(schema) for schema in schemas]}


def nullable_nested(converter, field, ret, **kwargs) -> dict:
    """apispec attribute function: a Nested field that may be null is `allOf` its schema and
    `nullable`, OpenAPI 3.0's way to say "this schema or null". apispec writes it as `anyOf` an
    object that may be null and the schema, and generated clients read every object as the
    first, an empty model, never as the schema."""
    any_of = ret.get("anyOf")
    loose = {"type": "object", "nullable": True}
    if not isinstance(field, fields.Nested) or not field.allow_none or not any_of or loose not in any_of:
        return {}
    ret.pop("anyOf")
    return {"allOf": [schema for schema in any_of if schema != loose], "nullable": True}


def object_sizes(converter, field, ret, **kwargs) -> dict:
    """apispec attribute function: a Dict's Length is `minProperties`/`maxProperties` (apispec
    writes the string keywords `minLength`/`maxLength` for it)."""
    if not isinstance(field, fields.Dict):
        return {}
    return {name.replace("Length", "Properties"): ret.pop(name)
            for name in ("minLength", "maxLength") if name in ret}


class SchemaRules(BasePlugin):
    """apispec plugin: a schema that reads either of several shapes (its `SHAPES`, schemas, as
    EvaluateRequest reads "exactly one of scene_id and scene", which its fields cannot say) is
    documented as `oneOf` those shapes, each a component, instead of as its own fields: a client
    generated from the document then has a named, typed request for each shape."""

    def init_spec(self, spec):
        self.spec = spec

    def schema_helper(self, name, definition, **kwargs):
        schema = kwargs.get("schema")
        shapes = getattr(schema if isinstance(schema, type) else type(schema), "SHAPES", ())
        if not shapes:
            return None
        converter = next(plugin.converter for plugin in self.spec.plugins if isinstance(plugin, MarshmallowPlugin))
        definition.clear()
        return {"oneOf": [converter.resolve_nested_schema(shape) for shape in shapes]}


def exclusive_bounds(converter, field, **kwargs) -> dict:
    """apispec attribute function: OpenAPI 3.0's `exclusiveMinimum`/`exclusiveMaximum` for a
    Range that leaves its bound out (apispec writes the bound alone, as if it were allowed)."""
    found = {}
    for validator in field.validators:
        if isinstance(validator, validate.Range):
            if validator.min is not None and not validator.min_inclusive:
                found["exclusiveMinimum"] = True
            if validator.max is not None and not validator.max_inclusive:
                found["exclusiveMaximum"] = True
    return found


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


class Quick(fields.Nested):
    """`Nested(schema)`, documented as that schema, whose well-formed values are read by `quick`
    in one pass: a planner sends thousands of states, and marshmallow's load of the nested
    schemas was a large share of the service's time per question. `quick(value)` returns what the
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


# --- query ----------------------------------------------------------------------------------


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


# --- plans ----------------------------------------------------------------------------------


class PlanRequest(ma.Schema):

    scene_id = scene_name(required=True)
    formula = formula_text()
    seed = integer(load_default=0, validate=validate.Range(min=0, max=MAX_SEED))
    time_limit = number(load_default=60.0, validate=validate.Range(min=0, max=MAX_PLAN_TIME, min_inclusive=False))
    knowledge = StrictBoolean(load_default=True)
    planner = fields.String(load_default="ltl", validate=validate.OneOf(["ltl", "rrt", "kpiece1", "est"]))
    # execution under model error (planner_backend/execution/model_error.py, execution.py), as `ontoplan
    # plan --robustness` and `ontoplan execute` take it; the plan gets `robustness`, `execution`
    robustness = integer(validate=validate.Range(min=1, max=MAX_ROBUSTNESS_WORLDS), metadata={
        "description": "replay the plan open-loop in this many sampled true worlds; the plan's "
                       "`robustness` says in how many it is still accepted"})
    worlds = integer(validate=validate.Range(min=1, max=MAX_EXECUTION_WORLDS), metadata={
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


def number_lists(**kw):
    """A list of lists of numbers: poses, controls."""
    return fields.List(fields.List(fields.Float()), **kw)


class Trajectory(Answer):
    """A solved plan's trajectory.json (docs/CONTRACT.md, section 3): a control is applied for its
    number of steps of `dt` seconds; `robot`, each body's list and `pushing` have one entry per
    state of the certifying replay, the initial state first."""

    scene = fields.String(required=True)
    formula = fields.String(required=True, metadata={"description": "φ"})
    simplified = fields.String(required=True, metadata={"description": "ψ"})
    dt = fields.Float(required=True, metadata={"description": "seconds of one step"})
    controls = number_lists(required=True, metadata={"description": "[fx, fy] of a sphere, [v, ω] of a car"})
    steps = fields.List(fields.Integer(), required=True, metadata={"description": "steps of `dt` per control"})
    durations = fields.List(fields.Float(), required=True, metadata={"description": "seconds"})
    robot = number_lists(required=True, metadata={"description": "[x, y, yaw] in each state"})
    bodies = fields.Dict(keys=fields.String(), values=number_lists(), required=True,
                         metadata={"description": "movable body -> [x, y, yaw] in each state"})
    pushing = fields.List(fields.Boolean(), required=True, metadata={
        "description": "whether a movable body moved on the step into each state"})


class PlanJob(Answer):
    id = fields.String(required=True)
    status = fields.String(required=True, validate=validate.OneOf(
        ["queued", "running", "done", "failed", "cancelled"]))
    request = fields.Dict(required=True)
    scene_revision = fields.Integer(allow_none=True, metadata={
        "description": "the revision of the stored scene the job plans in (a copy taken when it "
                       "was started: replacing the scene later does not change the job)"})
    progress = fields.Dict(allow_none=True, metadata={
        "description": "live: elapsed, tree_size, lead, distance; while executing in sampled worlds, "
                       "`execution`: the world last done (world, worlds, succeeded, "
                       "open_loop_succeeded, reason, replans, time)"})
    plan = fields.Dict(allow_none=True, metadata={"description": "the plan JSON of `ontoplan plan`, when done"})
    error = fields.Nested(ProblemSchema, allow_none=True)
    created = fields.Float(required=True)
    started = fields.Float(allow_none=True, metadata={"description": "when it last started"})
    finished = fields.Float(allow_none=True)
    worker = fields.String(allow_none=True, metadata={
        "description": "where it runs or ran: \"local\" (the service's own processes) or the address "
                       "of a Dask worker (`serve --dask-scheduler`); null while it waits"})
    attempts = fields.Integer(metadata={
        "description": "times it was started: more than one when a Dask worker died running it"})
    knowledge_queries = fields.Integer(allow_none=True, metadata={
        "description": "questions it asked of the knowledge base (in-process queries, or the HTTP "
                       "requests of a Dask worker), when done"})


class PlanJobList(Answer):
    plans = fields.List(fields.Nested(PlanJob), required=True, metadata={
        "description": "every job kept (the waiting, the running and the last finished ones), oldest first"})
