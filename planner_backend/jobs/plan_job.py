"""One plan job of the service (`POST /v1/plans`): `run_plan`, then, when the request asks for it,
the plan under model error; the one body of the service's own job processes (api/jobs.py) and
of its Dask tasks (planner_backend/jobs/dask_plan_job.py), which differ only in the knowledge base
they ask (in-process, or the service over HTTP) and in how progress and stopping travel.
"""

from __future__ import annotations

import json
from typing import Callable

from planner_backend.system import KnowledgeBase

#: Request fields that ask for executions under model error (not options of `run_plan`).
EXECUTION_FIELDS = ("robustness", "worlds", "model_error", "pose_error", "actuation_error")


def _plain(value):
    """JSON for numpy scalars and arrays (progress and plans may carry them)."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"not JSON: {type(value).__name__}")


def json_safe(doc):
    """`doc` as plain JSON values (what a queue, a Dask event and the job records carry)."""
    return json.loads(json.dumps(doc, default=_plain))


def plan_job(scene_doc: dict, request: dict, out_dir: str, *, kb: KnowledgeBase,
             progress: Callable[[dict], None], should_stop: Callable[[], bool]) -> dict:
    """The plan JSON of `request` (a plan request's fields but `scene_id`) on the scene document,
    its files written into `out_dir`; `progress` gets plain JSON. Raises kb.errors as run_plan."""
    from kb.scene import scene_from_dict
    from planner_backend.plan import run_plan

    options = {k: v for k, v in request.items() if k not in EXECUTION_FIELDS}
    asked = {k: request[k] for k in EXECUTION_FIELDS if k in request}
    scene = scene_from_dict(scene_doc, "scene")
    plan = run_plan(scene, out_dir=out_dir, kb=kb, progress=lambda p: progress(json_safe(p)),
                    should_stop=should_stop, **options)
    if plan["solved"] and (asked.get("robustness") or asked.get("worlds")):
        plan.update(_under_model_error(scene, plan, asked, options, kb, progress, should_stop))
    return json_safe(plan)


def _under_model_error(scene, plan: dict, asked: dict, options: dict, kb, progress, should_stop) -> dict:
    """The plan's `robustness` and `execution` (planner_backend/execution/executor.py), as asked, with the
    progress of every world executed sent as `{"execution": ...}`."""
    from planner_backend.execution.worlds import under_model_error
    from planner_backend.execution.model_error import ErrorModel

    relative = asked.get("model_error", 0.1)
    model = ErrorModel.checked(mass=relative, friction=relative, pose=asked.get("pose_error", 0.02),
                               actuation=asked.get("actuation_error", relative))
    return under_model_error(scene, plan["trajectory"], model, robustness_worlds=asked.get("robustness"),
                             worlds=asked.get("worlds"), seed=options.get("seed", 0), kb=kb,
                             time_limit=options.get("time_limit", 60.0), planning_time=plan["planning_time"],
                             progress=lambda p: progress({"execution": json_safe(p)}),
                             should_stop=should_stop, knowledge=options.get("knowledge", True))
