"""The objects an app shares with its blueprints (flaskr's `db.py` pattern): the stored scenes'
knowledge and the plan jobs, made by `init_app` and reached through `get_knowledge` and
`get_jobs` within a request. The factory and the blueprints both import this module, so neither
imports the other."""

from __future__ import annotations

from flask import Flask, current_app

from api.jobs import PlanJobs
from api.knowledge import Knowledge
from api.store import SceneStore


def init_app(app: Flask) -> None:
    """Make the app's Knowledge and PlanJobs over one store in `DATA_DIR`, from its config."""
    store = SceneStore(app.config["DATA_DIR"])
    app.extensions["ontoplan.knowledge"] = Knowledge(store, app.config["REASONING_TIME_LIMIT"])
    jobs = PlanJobs(store, app.config["DATA_DIR"], workers=app.config["PLAN_WORKERS"],
                    queue=app.config["PLAN_QUEUE"], dask_scheduler=app.config["DASK_SCHEDULER"],
                    token=app.config["API_TOKEN"])
    if app.config["PUBLIC_URL"] is not None:
        jobs.serve_at(app.config["PUBLIC_URL"])
    app.extensions["ontoplan.jobs"] = jobs


def get_knowledge() -> Knowledge:
    """The app's `api.knowledge.Knowledge`."""
    return current_app.extensions["ontoplan.knowledge"]


def get_jobs() -> PlanJobs:
    """The app's `api.jobs.PlanJobs`."""
    return current_app.extensions["ontoplan.jobs"]
