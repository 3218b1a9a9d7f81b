"""Plan jobs: POST /v1/plans starts one (202), GET shows its status and live progress, then the
plan JSON; its picture, animation and trajectory are downloads; DELETE cancels; GET /v1/plans
lists them all (they are kept across restarts, api/jobs.py)."""

from __future__ import annotations

from flask import send_file
from api.bodies import Blueprint

from api.extensions import get_jobs, get_knowledge
from api.auth import requires_token
from api.problems import Problem
from api.schemas import FORMULA_RULES, PlanCreated, PlanJob, PlanJobList, PlanRequest, Trajectory
from kb import ltl
from planner_backend.execution.model_error import check_scene

blp = Blueprint("plans", __name__, url_prefix="/v1/plans", description="plan jobs (Algorithm 3)")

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
