"""Plan jobs: `planner_backend.jobs.plan_job` in a process of its own per job, or as a task of a Dask
cluster, behind a bounded queue; every job stored on disk.

The local pool (the default): each job runs in a fresh process (multiprocessing, spawn: no state
shared with the server, its own SWI-Prolog and pybullet), so a job that crashes or hangs can
never take the service down, and a job whose service died ends too. The job reports progress and
its result over a queue; a monitor thread per running job applies them, asks the job to stop when
it is cancelled (`should_stop`), and terminates it when it does not stop within a grace period or
outlives its time limit by more than `OVERRUN` seconds. At most `workers` jobs run at once.
With `dask_scheduler` (`ontoplan serve --dask-scheduler`) the jobs run on that cluster instead
(api/dask_jobs.py), asking this service for knowledge at `service_url`. Either way at most
`queue` jobs wait; beyond that a submission is refused (429).

Every job is written to the data directory as it changes (api/job_records.py). When the service
starts it reads them back: finished jobs as they were, waiting ones wait again in their order,
and a job that was running when the service stopped is `failed` (`service-restarted`): its
planning is lost with the process that did it (submit it again). The last KEEP_FINISHED
finished jobs are kept, the oldest forgotten first (their files stay under DATA_DIR/plans/).
"""

from __future__ import annotations

import multiprocessing
import os
import queue as queue_module
import threading
import time
import uuid
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

from api.job_records import JobRecords
from api.problems import Problem, from_ontoplan_error

#: Seconds a job may run beyond its planning time limit (start-up, certification, pictures).
OVERRUN = 120.0
#: Seconds a cancelled job gets to stop by itself before it is terminated.
CANCEL_GRACE = 3.0
#: Finished jobs remembered (the oldest are forgotten first; their files stay).
KEEP_FINISHED = 200
#: Seconds a job may take per world executed beyond its re-plans' time limits.
OVERRUN_PER_WORLD = 30.0
#: Seconds between a job process's looks at whether the service that started it is still there.
ORPHAN_CHECK = 1.0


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
    worker: str | None = None  # "local", or the address of the Dask worker running it
    attempts: int = 0  # times it was started (a Dask worker that died hands it back)
    knowledge_queries: int | None = None  # questions it asked of the knowledge base, when done

    def to_dict(self) -> dict:
        return {"id": self.id, "status": self.status, "request": self.request,
                "scene_revision": self.scene_revision,
                "progress": self.progress, "plan": self.plan, "error": self.error,
                "created": self.created, "started": self.started, "finished": self.finished,
                "worker": self.worker, "attempts": self.attempts,
                "knowledge_queries": self.knowledge_queries}

    @classmethod
    def from_record(cls, record: dict, scene: dict | None, plans_dir: Path) -> "Job":
        """The job of a stored record (api/job_records.py)."""
        fields = {k: v for k, v in record.items() if k in cls.__dataclass_fields__}
        return cls(scene=scene, out_dir=plans_dir / record["id"], **fields)


def run_job(scene_doc: dict, options: dict, out_dir: str, events, cancel, service: int) -> None:
    """The body of a job's process: plan with the process's own knowledge base, sending
    ("progress", p), then ("done", {"plan", "knowledge_queries"}) or ("failed", problem).
    `service` is the process id of the service that started it."""
    from kb.errors import OntoplanError

    _end_with_the_service(service)
    try:
        from kb.local import LocalKnowledgeBase
        from planner_backend.jobs.plan_job import plan_job

        kb = LocalKnowledgeBase()
        plan = plan_job(scene_doc, options, out_dir, kb=kb, progress=lambda p: events.put(("progress", p)),
                        should_stop=cancel.is_set)
        events.put(("done", {"plan": plan, "knowledge_queries": kb.query_count}))
    except OntoplanError as exc:
        events.put(("failed", from_ontoplan_error(exc).body()))
    except Exception as exc:  # noqa: BLE001 - reported to the client as the job's failure
        events.put(("failed", Problem(500, "plan-crashed", f"{type(exc).__name__}: {exc}").body()))


def _end_with_the_service(service: int) -> None:
    """End this job process when the service that started it is gone (killed, say, maybe while
    this process was still starting): nobody would read its result, and a restarted service has
    failed its job already."""

    def watch():
        while os.getppid() == service:
            time.sleep(ORPHAN_CHECK)
        os._exit(1)

    threading.Thread(target=watch, name="orphan-watch", daemon=True).start()


def job_deadline(request: dict) -> float:
    """Seconds a job may run before it counts as overrun: its planning time limit and OVERRUN,
    and for each world it executes every re-plan's time limit and OVERRUN_PER_WORLD."""
    from planner_backend.execution.replanning import MAX_REPLANS

    time_limit = request.get("time_limit", 60.0)
    worlds = request.get("worlds") or 0
    robustness = request.get("robustness") or 0
    return (time_limit + OVERRUN + worlds * (MAX_REPLANS * time_limit + OVERRUN_PER_WORLD)
            + robustness * OVERRUN_PER_WORLD / 10)


class PlanJobs:
    """The jobs of one service. `service_url` (set by `ontoplan serve` once it listens) and
    `token` are what Dask workers ask knowledge with; until the URL is known, jobs for Dask wait."""

    def __init__(self, store, data_dir, *, workers: int = 1, queue: int = 4,
                 dask_scheduler: str | None = None, token: str | None = None):
        self.store = store
        self.dir = Path(data_dir) / "plans"
        self.workers = workers
        self.queue = queue
        self.token = token
        self.service_url: str | None = None
        self._jobs: dict[str, Job] = {}
        self._waiting: deque[str] = deque()
        self._running = 0
        self._lock = threading.Lock()
        self._context = multiprocessing.get_context("spawn")
        Path(data_dir).mkdir(parents=True, exist_ok=True)
        self.records = JobRecords(Path(data_dir) / "jobs.sqlite3")
        self.dask = None
        if dask_scheduler is not None:
            from api.dask_jobs import DaskJobs

            self.dask = DaskJobs(dask_scheduler, self, cancel_grace=CANCEL_GRACE)
        self._recover()

    def _recover(self) -> None:
        """The jobs of the records: see the module docstring."""
        with self._lock:
            for record, scene in self.records.all():
                job = Job.from_record(record, scene, self.dir)
                self._jobs[job.id] = job
                if job.status == "running":
                    self._finish(job, "failed", error=Problem(
                        500, "service-restarted", "the service stopped while the job was running; "
                        "submit it again").body())
                    if self.dask is not None:
                        self.dask.stop_orphan(job.id)
                elif job.status == "queued":
                    self._waiting.append(job.id)
            self._forget_oldest_finished(KEEP_FINISHED)
            self._dispatch()

    def serve_at(self, url: str) -> None:
        """The service's URL for its Dask workers; jobs waiting for it start."""
        with self._lock:
            self.service_url = url
            self._dispatch()

    def submit(self, scene, request: dict, *, scene_revision: int | None = None) -> Job:
        """Queue a job planning in `scene` (a copy is taken now: the stored scene may be
        replaced while the job waits or runs; `scene_revision` says which one it was)."""
        with self._lock:
            waiting = sum(job.status == "queued" for job in self._jobs.values())
            if waiting >= self.queue:
                running = sum(job.status == "running" for job in self._jobs.values())
                raise Problem(429, "queue-full", f"{running} plan jobs are running and "
                              f"{waiting} waiting, the most this service takes; "
                              "try again later", headers={"Retry-After": "10"})
            self._forget_oldest_finished(KEEP_FINISHED - 1)
            job_id = uuid.uuid4().hex[:12]
            job = Job(job_id, scene.to_dict(), request, self.dir / job_id, scene_revision)
            self.records.add(job.to_dict(), job.scene)
            self._jobs[job_id] = job
            self._waiting.append(job_id)
            self._dispatch()
        return job

    def _forget_oldest_finished(self, keep: int) -> None:
        finished = sorted((j for j in self._jobs.values() if j.finished is not None),
                          key=lambda j: j.finished)
        forgotten = [job.id for job in finished[:max(0, len(finished) - keep)]]
        self.records.forget(forgotten)
        for job_id in forgotten:
            del self._jobs[job_id]

    def get(self, job_id: str) -> Job:
        job = self._jobs.get(job_id)
        if job is None:
            raise Problem(404, "unknown-plan", f"no plan job with id {job_id!r}", field="id")
        return job

    def all(self) -> list[Job]:
        """Every job kept, oldest first."""
        with self._lock:
            return sorted(self._jobs.values(), key=lambda j: j.created)

    def running_jobs(self) -> list[Job]:
        with self._lock:
            return [job for job in self._jobs.values() if job.status == "running"]

    @staticmethod
    def deadline(job: Job) -> float:
        """When a running job counts as overrun (seconds since the epoch)."""
        return job.started + job_deadline(job.request)

    def cancel(self, job_id: str) -> Job:
        with self._lock:
            job = self.get(job_id)
            if job.status == "queued":
                if job_id in self._waiting:
                    self._waiting.remove(job_id)
                elif self.dask is not None:
                    self.dask.cancel(job)
                self._finish(job, "cancelled")
            elif job.status == "running":
                job.cancel_requested = True
                if self.dask is not None:
                    self.dask.stop(job)
        return job

    def _finish(self, job: Job, status: str, **result) -> None:
        job.status = status
        job.finished = time.time()
        job.scene = None  # nothing plans it again
        for key, value in result.items():
            setattr(job, key, value)
        self.records.update(job.to_dict())

    def _complete(self, job: Job, kind: str, payload) -> None:
        """End `job` with its outcome, ("done", {"plan", "knowledge_queries"}), ("failed", problem)
        or ("cancelled", None), unless it has ended already; then start what waits (lock held)."""
        if job.finished is None:
            if job.cancel_requested or kind == "cancelled":
                self._finish(job, "cancelled")
            elif kind == "done":
                self._finish(job, "done", plan=self._published(job, payload["plan"]),
                             knowledge_queries=payload["knowledge_queries"])
            else:
                self._finish(job, "failed", error=payload)
        self._dispatch()

    def _dispatch(self) -> None:
        """Start waiting jobs while fewer than `workers` run, or hand them all to Dask (call with
        the lock held)."""
        if self.dask is not None:
            while self._waiting and self.service_url is not None:
                self.dask.submit(self._jobs[self._waiting.popleft()],
                                 {"url": self.service_url, "token": self.token})
            return
        while self._waiting and self._running < self.workers:
            job = self._jobs[self._waiting.popleft()]
            job.out_dir.mkdir(parents=True, exist_ok=True)
            events, cancel = self._context.Queue(), self._context.Event()
            options = {k: v for k, v in job.request.items() if k != "scene_id"}
            process = self._context.Process(target=run_job, daemon=True, name=f"plan-{job.id}",
                                            args=(job.scene, options, str(job.out_dir), events, cancel,
                                                  os.getpid()))
            process.start()
            job.status, job.started, job.worker = "running", time.time(), "local"
            job.attempts += 1
            self.records.update(job.to_dict())
            self._running += 1
            threading.Thread(target=self._monitor, args=(job, process, events, cancel),
                             name=f"monitor-{job.id}", daemon=True).start()

    def _monitor(self, job: Job, process, events, cancel) -> None:
        deadline = self.deadline(job)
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
        with self._lock:
            self._running -= 1
            self._complete(job, *outcome)
        events.close()

    # --- what the Dask workers tell (api/dask_jobs.py) -------------------------------------------

    def _unfinished(self, job_id: str) -> Job | None:
        job = self._jobs.get(job_id)
        return job if job is not None and job.finished is None else None

    def job_started(self, job_id: str, worker: str) -> None:
        with self._lock:
            job = self._unfinished(job_id)
            if job is not None:
                job.status, job.started, job.worker, job.progress = "running", time.time(), worker, None
                job.attempts += 1
                self.records.update(job.to_dict())

    def job_progress(self, job_id: str, progress: dict) -> None:
        with self._lock:
            job = self._unfinished(job_id)
            if job is not None and job.status == "running":
                job.progress = progress

    def job_requeued(self, job_id: str, worker: str | None) -> None:
        """The worker running the job is gone; the scheduler runs the job again elsewhere."""
        with self._lock:
            job = self._unfinished(job_id)
            if job is not None and job.status == "running" and job.worker == worker:
                job.status, job.started, job.worker, job.progress = "queued", None, None, None
                self.records.update(job.to_dict())

    def job_ended(self, job_id: str, kind: str, payload) -> None:
        with self._lock:
            job = self._jobs.get(job_id)
            if job is not None:
                self._complete(job, kind, payload)

    def close(self) -> None:
        """Let go of the Dask cluster (the service is stopping; the records need no closing:
        each change is on disk when it is made)."""
        if self.dask is not None:
            self.dask.close()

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
