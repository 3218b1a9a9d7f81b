"""A plan job as a Dask task (`ontoplan serve --dask-scheduler`), run by a worker started with
Dask's own `dask worker` on any machine with the planner installed (`pip install
'ontoplan[planner,dask]'`): it asks the service that sent it for knowledge over HTTP (the
service's URL and token come with the task), reports progress as Dask events on the service's
topic, stops when the service sets the job's stop event, and returns the plan with its files,
which the service keeps under its data directory (api/dask_jobs.py is the other side).
"""

from __future__ import annotations

import tempfile
import threading
from pathlib import Path

from planner_backend.jobs.plan_job import plan_job

#: The files of a solved plan (planner_backend/plan.py), sent back with it.
PLAN_FILES = ("trajectory.json", "plan.png", "plan.gif")
#: Seconds between two looks at the stop event: how soon a cancelled job notices.
STOP_POLL = 0.25


def stop_event_name(job_id: str) -> str:
    """The Dask event that, set, asks the job to stop (Future.cancel cannot stop a running task)."""
    return f"ontoplan-stop-{job_id}"


class StopFlag:
    """Whether the job's stop event is set, looked at by a thread of its own, so that the
    planner's frequent `should_stop()` costs no round trip to the scheduler."""

    def __init__(self, event):
        self._event = event
        self._stopped = threading.Event()
        self._done = threading.Event()
        self._watch = threading.Thread(target=self._wait, name="ontoplan-stop-watch", daemon=True)
        self._watch.start()

    def _wait(self) -> None:
        while not self._done.is_set():
            try:
                if self._event.wait(timeout=STOP_POLL):
                    self._stopped.set()
                    return
            except (OSError, TimeoutError):  # the scheduler is going away: the task ends anyway
                self._done.wait(STOP_POLL)

    def is_set(self) -> bool:
        return self._stopped.is_set()

    def close(self) -> None:
        self._done.set()
        self._watch.join(timeout=2 * STOP_POLL + 1)


def run_on_worker(job_id: str, scene_doc: dict, request: dict, service: dict, topic: str) -> dict:
    """The task: `{"plan", "files": {name: bytes}, "knowledge_queries"}`. `service` is
    `{"url", "token"}`; events on `topic` are `{"job", "started": worker}` first, then
    `{"job", "progress": {...}}`. Errors of the job (bad input, an unreachable service) are raised
    as the kb.errors they are."""
    from distributed import Event, get_client, get_worker

    from kb.remote import RemoteKnowledgeBase

    worker = get_worker()

    def tell(**message):
        worker.log_event(topic, {"job": job_id, **message})

    tell(started=worker.address)
    # the job plans the scene it was given: one replaced in the service since is refused
    kb = RemoteKnowledgeBase(service["url"], token=service.get("token"), store_scenes=False)
    # the client named: the thread that watches the event runs outside the task's context
    stop = StopFlag(Event(stop_event_name(job_id), client=get_client()))
    try:
        with tempfile.TemporaryDirectory(prefix=f"ontoplan-plan-{job_id}-") as out_dir:
            plan = plan_job(scene_doc, request, out_dir, kb=kb, progress=lambda p: tell(progress=p),
                            should_stop=stop.is_set)
            files = {name: (Path(out_dir) / name).read_bytes() for name in PLAN_FILES
                     if (Path(out_dir) / name).is_file()}
    finally:
        stop.close()
    return {"plan": plan, "files": files, "knowledge_queries": kb.query_count}
