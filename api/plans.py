"""Plan jobs: POST /v1/plans starts one (202), GET shows its status and live progress, then the
plan JSON; its picture, animation and trajectory are downloads; DELETE cancels; GET /v1/plans
lists them all (they are kept across restarts, api/jobs.py)."""

from __future__ import annotations

import marshmallow as ma
from flask import send_file
from marshmallow import fields, validate

from api.auth import requires_token
from api.bodies import Blueprint
from api.extensions import get_jobs, get_knowledge
from api.fields import Answer, StrictBoolean, formula_text, integer, number, scene_name
from api.problems import Problem
from api.schemas import FORMULA_RULES, ProblemSchema
from kb import ltl
from kb.limits import MAX_EXECUTION_WORLDS, MAX_PLAN_TIME, MAX_ROBUSTNESS_WORLDS, MAX_SEED
from planner_backend.execution.model_error import check_scene

blp = Blueprint("plans", __name__, url_prefix="/v1/plans", description="plan jobs (Algorithm 3)")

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


#: A job's files: name, media type and schema in the OpenAPI document (the pictures are bytes,
#: the trajectory a JSON object that a generated client reads as one).
BINARY = {"type": "string", "format": "binary"}
FILES = {"picture": ("plan.png", "image/png", BINARY), "animation": ("plan.gif", "image/gif", BINARY),
         "trajectory": ("trajectory.json", "application/json", Trajectory)}


@blp.route("", methods=["POST"])
@blp.doc(description=FORMULA_RULES)
@requires_token
@blp.arguments(PlanRequest())
@blp.response(202, PlanCreated)
@blp.alt_response(429, "TOO_MANY_REQUESTS")
def plan_start(body):
    """Start planning on a stored scene; poll GET /v1/plans/{id}. With `robustness` or `worlds`,
    the plan is then replayed and executed in sampled true worlds (pushing robots only)."""
    record = get_knowledge().stored(body["scene_id"])
    scene = record.scene
    formula = body.get("formula", scene.formula)
    if formula is None:
        raise Problem(422, "bad-input", "no formula: the scene has none and none was given", field="formula")
    ltl.normalize(formula, scene.proposition_names)  # refused now rather than as a failed job
    for asked in ("worlds", "robustness"):
        if body.get(asked):
            check_scene(scene, asked)
    job = get_jobs().submit(scene, body, scene_revision=record.revision)
    return {"id": job.id}, 202, {"Location": f"/v1/plans/{job.id}"}


@blp.route("", methods=["GET"])
@blp.response(200, PlanJobList)
def plan_list():
    """Every job kept: the waiting, the running and the last finished ones, with their plans."""
    return {"plans": [job.to_dict() for job in get_jobs().all()]}


@blp.route("/<job_id:job_id>", methods=["GET"])
@blp.response(200, PlanJob)
def plan_status(job_id):
    """Status (queued, running, done, failed, cancelled), live progress, and the plan when done."""
    return get_jobs().get(job_id).to_dict()


@blp.route("/<job_id:job_id>", methods=["DELETE"])
@requires_token
@blp.response(200, PlanJob)
def plan_cancel(job_id):
    """Cancel a job (a finished one stays as it is)."""
    return get_jobs().cancel(job_id).to_dict()


def _download(kind):
    name, mimetype, _ = FILES[kind]

    def download(job_id):
        return send_file(get_jobs().file(job_id, name), mimetype=mimetype, as_attachment=True, download_name=name)

    download.__name__ = f"plan_{kind}"
    download.__doc__ = f"The job's {name}."
    return download


for _kind, (_name, _mimetype, _schema) in FILES.items():
    blp.route(f"/<job_id:job_id>/{_kind}", methods=["GET"])(
        blp.doc(responses={"200": {"description": _name, "content": {_mimetype: {"schema": _schema}}}})(
            _download(_kind)))
