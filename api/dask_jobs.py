"""Plan jobs on a Dask cluster (`ontoplan serve --dask-scheduler tcp://HOST:8786`): the service's
side of planner_backend/jobs/dask_plan_job.py.

Every job is handed to the scheduler at once (the cluster's worker threads decide how many run);
its task asks this service for knowledge over HTTP, at the URL and with the token `PlanJobs`
gives. What the cluster says comes back as events: the job's own (started on a worker, progress)
on this service's topic, the cluster's on Dask's topic `all` (a worker removed while it was
processing the job's task), and the task's end through its future. A worker that dies hands its
task back to the scheduler, which runs it again on another worker (Dask's `allowed-failures`
times, 3 by default, then the job fails `worker-lost`): the job is `queued` again meanwhile, never
`running` on a worker that is gone. Cancelling a waiting job cancels its future; a running one is
asked to stop (its stop event: `Future.cancel` does not stop a running task), and one that has not
stopped within the grace period of api/jobs.py, or that overran its time limit, is given up: its future is
cancelled and its worker restarted, as the local pool terminates a job's process.

Handlers on Dask's event loop only put what they heard into a queue; one thread here applies it
to the jobs (which takes their lock) and makes the calls that wait for the cluster, so that the
loop never waits for a lock held by a thread that waits for the loop.
"""

from __future__ import annotations

import queue as queue_module
import threading
import time
import uuid

from api.problems import Problem, from_ontoplan_error
from kb.errors import BadInput, OntoplanError, ServiceUnavailable

#: Seconds between two looks at the running jobs' cancellations and time limits.
WATCH_PERIOD = 0.5


class DaskJobs:
    """The Dask side of one service's `PlanJobs` (`jobs`): `submit`, `cancel`, `stop`."""

    def __init__(self, address: str, jobs, *, cancel_grace: float):
        try:
            from distributed import Client
        except ImportError:
            raise BadInput("plan jobs on Dask need Dask's distributed (pip install 'ontoplan[dask]')",
                           "--dask-scheduler") from None
        try:
            self.client = Client(address, timeout="10s", set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise ServiceUnavailable(f"cannot reach the Dask scheduler at {address}: {exc}") from None
        except ValueError as exc:  # an address Dask cannot read: no port, an unknown protocol
            raise BadInput(f"expected a Dask scheduler address (tcp://host:port), got {address!r}: {exc}",
                           "--dask-scheduler") from None
        self.address = address
        self.jobs = jobs
        self.cancel_grace = cancel_grace
        self.topic = f"ontoplan-plan-jobs-{uuid.uuid4().hex[:12]}"  # this service's, on a shared scheduler
        self._futures: dict[str, object] = {}  # job id -> its task's future
        self._job_of_key: dict[str, str] = {}
        self._stopping: dict[str, float] = {}  # job id -> when it was asked to stop
        self._heard: queue_module.Queue = queue_module.Queue()
        self._closed = threading.Event()
        self.client.subscribe_topic(self.topic, lambda event: self._heard.put(("job", event[1])))
        self.client.subscribe_topic("all", lambda event: self._heard.put(("cluster", event[1])))
        self._watch = threading.Thread(target=self._watch_jobs, name="ontoplan-dask-jobs", daemon=True)
        self._watch.start()

    # --- asked by PlanJobs (its lock held) -------------------------------------------------------

    def submit(self, job, service: dict) -> None:
        """Hand `job` to the scheduler; `service` is `{"url", "token"}` for its knowledge."""
        from planner_backend.jobs.dask_plan_job import run_on_worker

        key = f"ontoplan-plan-{job.id}-{uuid.uuid4().hex[:6]}"
        options = {k: v for k, v in job.request.items() if k != "scene_id"}
        future = self.client.submit(run_on_worker, job.id, job.scene, options, service, self.topic,
                                    key=key, pure=False, retries=0)
        self._futures[job.id] = future
        self._job_of_key[key] = job.id
        future.add_done_callback(lambda done, job_id=job.id: self._heard.put(("ended", (job_id, done))))

    def cancel(self, job) -> None:
        """A job that has not started: its task is dropped (and stopped, should it start now)."""
        self.stop(job)
        future = self._futures.get(job.id)
        if future is not None:
            future.cancel()

    def stop(self, job) -> None:
        """Ask a running job to stop; it is given up after `cancel_grace` seconds."""
        from distributed import Event

        from planner_backend.jobs.dask_plan_job import stop_event_name

        Event(stop_event_name(job.id), client=self.client).set()
        self._stopping.setdefault(job.id, time.monotonic())

    def stop_orphan(self, job_id: str) -> None:
        """Ask the task of a job of an earlier run of the service (which died) to stop."""
        from distributed import Event

        from planner_backend.jobs.dask_plan_job import stop_event_name

        Event(stop_event_name(job_id), client=self.client).set()

    def close(self) -> None:
        self._closed.set()
        self._watch.join(timeout=5)
        self.client.close()

    # --- the watch -------------------------------------------------------------------------------

    def _watch_jobs(self) -> None:
        while not self._closed.is_set():
            try:
                kind, what = self._heard.get(timeout=WATCH_PERIOD)
            except queue_module.Empty:
                kind = what = None
            try:
                if kind == "job":
                    self._job_event(what)
                elif kind == "cluster":
                    self._cluster_event(what)
                elif kind == "ended":
                    self._ended(*what)
                self._enforce_limits()
            except Exception:  # noqa: BLE001 - the watch must go on for the other jobs
                import logging

                logging.getLogger("ontoplan.api").exception("watching the Dask plan jobs")

    def _job_event(self, message: dict) -> None:
        job_id = message.get("job")  # PlanJobs ignores the jobs that have ended (given up)
        if "started" in message:
            self.jobs.job_started(job_id, message["started"])
        elif "progress" in message:
            self.jobs.job_progress(job_id, message["progress"])

    def _cluster_event(self, message: dict) -> None:
        if message.get("action") != "remove-worker":
            return
        for key in message.get("processing-tasks", ()):
            job_id = self._job_of_key.get(key)
            if job_id is not None:
                self.jobs.job_requeued(job_id, message.get("worker"))

    def _ended(self, job_id: str, future) -> None:
        if self._futures.get(job_id) is not future:
            return  # given up already
        kind, payload = self._outcome(job_id, future)
        self._forget(job_id)
        self.jobs.job_ended(job_id, kind, payload)

    def _outcome(self, job_id: str, future) -> tuple[str, dict | None]:
        from distributed.scheduler import KilledWorker

        if future.cancelled():
            if job_id in self._stopping:
                return "cancelled", None
            return "failed", Problem(500, "task-dropped", "the Dask cluster dropped the job's task (its "
                                     "scheduler restarted, or someone cancelled it there)").body()
        error = future.exception()
        if error is None:
            result = future.result()
            out_dir = self.jobs.dir / job_id
            out_dir.mkdir(parents=True, exist_ok=True)
            for name, data in result["files"].items():
                (out_dir / name).write_bytes(data)
            return "done", {"plan": result["plan"], "knowledge_queries": result["knowledge_queries"]}
        if isinstance(error, KilledWorker):
            return "failed", Problem(500, "worker-lost", f"the Dask workers running the job died, "
                                     f"{error.allowed_failures + 1} times").body()
        if isinstance(error, OntoplanError):
            return "failed", from_ontoplan_error(error).body()
        return "failed", Problem(500, "plan-crashed", f"{type(error).__name__}: {error}").body()

    def _enforce_limits(self) -> None:
        """Give up the jobs asked to stop `cancel_grace` seconds ago and those past their deadline."""
        now = time.monotonic()
        for job in self.jobs.running_jobs():
            if job.id not in self._futures:
                continue
            if job.id in self._stopping:
                if now > self._stopping[job.id] + self.cancel_grace:
                    self._give_up(job, "cancelled", None)
            elif job.started is not None and time.time() > self.jobs.deadline(job):
                self.stop(job)
                self._give_up(job, "failed", Problem(500, "plan-overran", "the job ran far beyond its "
                                                     "time limit and was stopped").body())

    def _give_up(self, job, kind: str, payload) -> None:
        """End `job` now; its task, should its worker still run it, goes with the worker."""
        future = self._futures.get(job.id)
        self._forget(job.id)
        self.jobs.job_ended(job.id, kind, payload)
        if future is None or future.done():
            return
        worker = job.worker
        busy = bool(worker) and future.key in self.client.processing([worker]).get(worker, ())
        future.cancel()
        if busy:
            self.client.restart_workers([worker], raise_for_error=False)

    def _forget(self, job_id: str) -> None:
        future = self._futures.pop(job_id, None)
        if future is not None:
            self._job_of_key.pop(future.key, None)
        if self._stopping.pop(job_id, None) is not None:
            from distributed import Event

            from planner_backend.jobs.dask_plan_job import stop_event_name

            Event(stop_event_name(job_id), client=self.client).clear()
