"""Plan jobs: `run_plan` in a process of its own per job, behind a bounded queue.

Each job runs in a fresh process (multiprocessing, spawn: no state shared with the server, its own
SWI-Prolog and pybullet), so a job that crashes or hangs can never take the service down. The job
reports progress and its result over a queue; a monitor thread per running job applies them,
asks the job to stop when it is cancelled (`should_stop`), and terminates it when it does not stop
within a grace period or outlives its time limit by more than `OVERRUN` seconds. At most
`workers` jobs run at once and at most `queue` wait; beyond that a submission is refused (429).
Jobs live in memory, the last `KEEP_FINISHED` finished ones kept: a restart forgets them (their
files stay under DATA_DIR/plans/).
"""

from __future__ import annotations

import json
import multiprocessing
import queue as queue_module
import threading
import time
import uuid
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

from api.problems import Problem, from_ontoplan_error

#: Seconds a job may run beyond its planning time limit (start-up, certification, pictures).
OVERRUN = 120.0
#: Seconds a cancelled job gets to stop by itself before it is terminated.
CANCEL_GRACE = 3.0
#: Finished jobs remembered (the oldest are forgotten first; their files stay).
KEEP_FINISHED = 200
#: Request fields that ask for executions under model error (not options of `run_plan`), and
#: the seconds a job may take per world executed beyond its re-plans' time limits.
EXECUTION_FIELDS = ("robustness", "worlds", "model_error", "pose_error", "actuation_error")
OVERRUN_PER_WORLD = 30.0


@dataclass
class Job:
    id: str
    scene: dict
    request: dict
    out_dir: Path
    scene_revision: int | None = None  # the stored scene's revision the job plans in
    status: str = "queued"
    progress: dict | None = None
    plan: dict | None = None
    error: dict | None = None
    created: float = field(default_factory=time.time)
    started: float | None = None
    finished: float | None = None
    cancel_requested: bool = False

    def to_dict(self) -> dict:
        return {"id": self.id, "status": self.status, "request": self.request,
                "scene_revision": self.scene_revision,
                "progress": self.progress, "plan": self.plan, "error": self.error,
                "created": self.created, "started": self.started, "finished": self.finished}


def _plain(value):
    """JSON for numpy scalars and arrays (progress and plans may carry them)."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"not JSON: {type(value).__name__}")


def _json_safe(doc):
    return json.loads(json.dumps(doc, default=_plain))


def run_job(scene_doc: dict, options: dict, out_dir: str, events, cancel) -> None:
    """The body of a job's process: plan, sending ("progress", p), then ("done", plan) or
    ("failed", problem)."""
    from kb.errors import OntoplanError
    from kb.scene import scene_from_dict

    try:
        from planner_backend.plan import run_plan

        asked = {k: options.pop(k) for k in EXECUTION_FIELDS if k in options}
        scene = scene_from_dict(scene_doc, "scene")
        plan = run_plan(scene, out_dir=out_dir, progress=lambda p: events.put(("progress", _json_safe(p))),
                        should_stop=cancel.is_set, **options)
        if plan["solved"] and (asked.get("robustness") or asked.get("worlds")):
            plan.update(_under_model_error(scene, plan, asked, options, events, cancel))
        events.put(("done", _json_safe(plan)))
    except OntoplanError as exc:
        events.put(("failed", from_ontoplan_error(exc).body()))
    except Exception as exc:  # noqa: BLE001 - reported to the client as the job's failure
        events.put(("failed", Problem(500, "plan-crashed", f"{type(exc).__name__}: {exc}").body()))


def _under_model_error(scene, plan: dict, asked: dict, options: dict, events, cancel) -> dict:
    """The plan's `robustness` and `execution` (planner_backend/execution.py), as asked, with the
    progress of every world executed sent as `{"execution": ...}`."""
    from planner_backend.execution import under_model_error
    from planner_backend.model_error import ErrorModel

    relative = asked.get("model_error", 0.1)
    model = ErrorModel.checked(mass=relative, friction=relative, pose=asked.get("pose_error", 0.02),
                               actuation=asked.get("actuation_error", relative))
    return under_model_error(scene, plan["trajectory"], model, robustness_worlds=asked.get("robustness"),
                             worlds=asked.get("worlds"), seed=options.get("seed", 0),
                             time_limit=options.get("time_limit", 60.0), planning_time=plan["planning_time"],
                             progress=lambda p: events.put(("progress", {"execution": p})),
                             should_stop=cancel.is_set)


def job_deadline(request: dict) -> float:
    """Seconds a job may run before it counts as overrun: its planning time limit and OVERRUN,
    and for each world it executes every re-plan's time limit and OVERRUN_PER_WORLD."""
    from planner_backend.execution import MAX_REPLANS

    time_limit = request.get("time_limit", 60.0)
    worlds = request.get("worlds") or 0
    robustness = request.get("robustness") or 0
    return (time_limit + OVERRUN + worlds * (MAX_REPLANS * time_limit + OVERRUN_PER_WORLD)
            + robustness * OVERRUN_PER_WORLD / 10)


class PlanJobs:
    """The jobs of one service."""

    def __init__(self, store, data_dir, *, workers: int = 1, queue: int = 4):
        self.store = store
        self.dir = Path(data_dir) / "plans"
        self.workers = workers
        self.queue = queue
        self._jobs: dict[str, Job] = {}
        self._waiting: deque[str] = deque()
        self._running = 0
        self._lock = threading.Lock()
        self._context = multiprocessing.get_context("spawn")

    def submit(self, scene, request: dict, *, scene_revision: int | None = None) -> Job:
        """Queue a job planning in `scene` (a copy is taken now: the stored scene may be
        replaced while the job waits or runs; `scene_revision` says which one it was)."""
        with self._lock:
            if len(self._waiting) >= self.queue:
                raise Problem(429, "queue-full", f"{self._running} plan jobs are running and "
                              f"{len(self._waiting)} waiting, the most this service takes; "
                              "try again later", headers={"Retry-After": "10"})
            self._forget_oldest_finished()
            job_id = uuid.uuid4().hex[:12]
            job = Job(job_id, scene.to_dict(), request, self.dir / job_id, scene_revision)
            self._jobs[job_id] = job
            self._waiting.append(job_id)
            self._dispatch()
        return job

    def _forget_oldest_finished(self) -> None:
        finished = [j for j in self._jobs.values() if j.finished is not None]
        for job in sorted(finished, key=lambda j: j.finished)[:max(0, len(finished) - KEEP_FINISHED + 1)]:
            del self._jobs[job.id]

    def get(self, job_id: str) -> Job:
        job = self._jobs.get(job_id)
        if job is None:
            raise Problem(404, "unknown-plan", f"no plan job with id {job_id!r}", field="id")
        return job

    def cancel(self, job_id: str) -> Job:
        with self._lock:
            job = self.get(job_id)
            if job.status == "queued":
                self._waiting.remove(job_id)
                self._finish(job, "cancelled")
            elif job.status == "running":
                job.cancel_requested = True
        return job

    def _finish(self, job: Job, status: str, **result) -> None:
        job.status = status
        job.finished = time.time()
        for key, value in result.items():
            setattr(job, key, value)

    def _dispatch(self) -> None:
        """Start waiting jobs while fewer than `workers` run (call with the lock held)."""
        while self._waiting and self._running < self.workers:
            job = self._jobs[self._waiting.popleft()]
            job.out_dir.mkdir(parents=True, exist_ok=True)
            events, cancel = self._context.Queue(), self._context.Event()
            options = {k: v for k, v in job.request.items() if k != "scene_id"}
            process = self._context.Process(target=run_job, daemon=True, name=f"plan-{job.id}",
                                            args=(job.scene, options, str(job.out_dir), events, cancel))
            process.start()
            job.status, job.started = "running", time.time()
            self._running += 1
            threading.Thread(target=self._monitor, args=(job, process, events, cancel),
                             name=f"monitor-{job.id}", daemon=True).start()

    def _monitor(self, job: Job, process, events, cancel) -> None:
        deadline = job.started + job_deadline(job.request)
        cancelled_at = None
        outcome = None
        while outcome is None:
            try:
                kind, payload = events.get(timeout=0.25)
            except queue_module.Empty:
                kind = payload = None
            if kind == "progress":
                job.progress = payload
            elif kind in ("done", "failed"):
                outcome = (kind, payload)
            elif not process.is_alive():
                outcome = ("failed", Problem(500, "plan-crashed", f"the plan process ended "
                                             f"without an answer (exit code {process.exitcode})").body())
            now = time.time()
            if job.cancel_requested and cancelled_at is None:
                cancel.set()
                cancelled_at = now
            if cancelled_at is not None and now > cancelled_at + CANCEL_GRACE and outcome is None:
                outcome = ("cancelled", None)
            if now > deadline and outcome is None:
                outcome = ("failed", Problem(500, "plan-overran", "the job ran far beyond its "
                                             "time limit and was stopped").body())
        process.join(timeout=CANCEL_GRACE)
        if process.is_alive():
            process.terminate()
            process.join(timeout=CANCEL_GRACE)
        if process.is_alive():
            process.kill()
        kind, payload = outcome
        with self._lock:
            if job.cancel_requested:
                self._finish(job, "cancelled")
            elif kind == "done":
                self._finish(job, "done", plan=self._published(job, payload))
            else:
                self._finish(job, "failed", error=payload)
            self._running -= 1
            self._dispatch()
        events.close()

    @staticmethod
    def _published(job: Job, plan: dict) -> dict:
        """The plan JSON with its files named by their URLs instead of the server's paths."""
        links = {"trajectory": "trajectory", "picture": "picture", "animation": "animation"}
        plan = dict(plan)
        for key, name in links.items():
            if plan.get(key):
                plan[key] = f"/v1/plans/{job.id}/{name}"
        return plan

    def file(self, job_id: str, name: str) -> Path:
        """One of a job's files; 409 while the job has none (it is waiting or running, or it
        ended without a plan): the job is there, the file is not (yet)."""
        job = self.get(job_id)
        path = job.out_dir / name
        if job.status != "done" or not path.is_file():
            raise Problem(409, "no-plan-file", f"plan job {job_id} has no {name} "
                          f"(status: {job.status})", field="id")
        return path
