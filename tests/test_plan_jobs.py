"""Plan jobs beyond one process's memory: stored, so that a service killed with SIGKILL finds
every job again (finished ones with their results, none left `running`); and run on a Dask
cluster of real processes (`dask scheduler`, `dask worker` without the knowledge stack), where a
job runs on a worker, reports progress, can be cancelled, plans as the local pool does, and is
queued again when its worker is killed."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
import requests

from conftest import ServerProcess, free_port, knowledge_stack_modules, refusing_environment
from planner_backend.bench.scenegen import family_scene
from test_api_server import job_when

DASK = Path(sys.executable).parent / "dask"
#: A job that lasts (the simple planner on a box flush against a wall across a door searches
#: for tens of seconds) and one that is done in a moment.
LONG = {"seed": 1, "time_limit": 120, "knowledge": False}
QUICK = {"seed": 2, "time_limit": 30}
#: What a plan made by the local pool and one made on Dask must share (not their timings).
SAME = ("solved", "formula", "simplified", "trace", "certified", "pushes", "path_length", "kb_queries",
        "tree_size", "iterations", "robustness")


def store(proc, doc) -> str:
    requests.put(f"{proc.url}/v1/scenes/{doc['name']}", json=doc, headers=proc.headers,
                 timeout=30).raise_for_status()
    return doc["name"]


def submit(proc, scene_id: str, options: dict) -> str:
    r = requests.post(f"{proc.url}/v1/plans", json={"scene_id": scene_id, **options}, headers=proc.headers,
                      timeout=10)
    assert r.status_code == 202, r.text
    return r.json()["id"]


def job_url(proc, job_id: str) -> str:
    return f"{proc.url}/v1/plans/{job_id}"


def ended(job) -> bool:
    return job["status"] not in ("queued", "running")


def test_jobs_survive_a_sigkill_of_the_service(tmp_path, scene_doc):
    flush = family_scene("flush", 1)
    with ServerProcess(tmp_path, options=("--plan-workers", "1", "--plan-queue", "4")) as first:
        quick = submit(first, store(first, scene_doc), QUICK)
        done = job_when(job_url(first, quick), ended, "the quick job's end")
        assert done["status"] == "done" and done["worker"] == "local" and done["knowledge_queries"] > 0
        running = submit(first, store(first, flush), LONG)
        queued = submit(first, flush["name"], LONG)
        job_when(job_url(first, running), lambda job: job["status"] == "running", "the long job's start")
        assert requests.get(job_url(first, queued), timeout=10).json()["status"] == "queued"
        plan_processes = psutil.Process(first.process.pid).children(recursive=True)
        assert plan_processes
        first.process.send_signal(signal.SIGKILL)
        first.process.wait()
    # the job's process notices its service is gone and ends (nobody would read its result)
    gone, alive = psutil.wait_procs(plan_processes, timeout=10)
    assert alive == [], [(p.pid, p.cmdline()) for p in alive]

    with ServerProcess(tmp_path, options=("--plan-workers", "1", "--plan-queue", "4")) as second:
        jobs = {job["id"]: job for job in requests.get(f"{second.url}/v1/plans", timeout=10).json()["plans"]}
        assert set(jobs) == {quick, running, queued}
        assert jobs[quick]["status"] == "done" and jobs[quick]["plan"] == done["plan"]
        picture = requests.get(f"{second.url}{done['plan']['picture']}", timeout=10)
        assert picture.status_code == 200 and picture.headers["Content-Type"] == "image/png"
        assert jobs[running]["status"] == "failed"
        assert jobs[running]["error"]["type"] == "urn:ontoplan:problem:service-restarted"
        assert jobs[queued]["status"] in ("queued", "running")  # waiting again, in its turn
        assert "running" not in [jobs[quick]["status"], jobs[running]["status"]]
        requests.delete(job_url(second, queued), headers=second.headers, timeout=10).raise_for_status()
        assert job_when(job_url(second, queued), ended, "the cancel")["status"] == "cancelled"


def test_finished_jobs_are_kept_by_count_across_restarts(tmp_path, monkeypatch, scene_doc):
    """The bound of KEEP_FINISHED holds on disk too: the forgotten jobs are gone after a restart."""
    import api.jobs
    from kb.scene import scene_from_dict

    monkeypatch.setattr(api.jobs, "KEEP_FINISHED", 2)
    jobs = api.jobs.PlanJobs(None, tmp_path, workers=0, queue=100)
    ids = []
    for _ in range(4):
        job = jobs.submit(scene_from_dict(scene_doc), {"scene_id": "scenario-a"})
        jobs.cancel(job.id)
        ids.append(job.id)
    again = api.jobs.PlanJobs(None, tmp_path, workers=0, queue=100)
    assert [job.id for job in again.all()] == ids[2:]
    waiting = again.submit(scene_from_dict(scene_doc), {"scene_id": "scenario-a"}).id  # room made for it
    once_more = api.jobs.PlanJobs(None, tmp_path, workers=0, queue=100)
    assert [(job.id, job.status) for job in once_more.all()] == [(ids[3], "cancelled"), (waiting, "queued")]
    assert once_more.get(waiting).scene == scene_from_dict(scene_doc).to_dict()  # its scene, to plan
    assert once_more.get(ids[3]).scene is None


# --- Dask ----------------------------------------------------------------------------------------


class DaskCluster:
    """`dask scheduler` and one `dask worker` (its nanny restarts a killed worker process), both
    in processes that cannot import the knowledge stack."""

    def __init__(self, folder: Path):
        self.env, self.log = refusing_environment(folder)
        self.address = f"tcp://127.0.0.1:{free_port()}"
        port = self.address.rsplit(":", 1)[1]
        self.logs = [open(folder / name, "wb") for name in ("scheduler.log", "worker.log")]
        self.scheduler = subprocess.Popen([str(DASK), "scheduler", "--port", port, "--no-dashboard"],
                                          env=self.env, stdout=self.logs[0], stderr=subprocess.STDOUT)
        self.worker = subprocess.Popen([str(DASK), "worker", self.address, "--nthreads", "1",
                                        "--no-dashboard", "--death-timeout", "60"],
                                       env=self.env, stdout=self.logs[1], stderr=subprocess.STDOUT)
        from distributed import Client

        self.client = Client(self.address, timeout="60s")
        self.client.wait_for_workers(1, timeout=60)

    def knowledge_stack_loaded(self) -> dict:
        """Per worker: the modules of the knowledge stack (and kb.engine) it has loaded, and
        whether SWI-Prolog's library is mapped (it refuses to import them: none, and no)."""
        watched = knowledge_stack_modules()

        def loaded():
            with open("/proc/self/maps") as maps:
                swipl = "libswipl" in maps.read()
            return sorted(m for m in sys.modules if m.split(".")[0] in watched or m == "kb.engine"), swipl

        return self.client.run(loaded)

    def worker_pid(self, address: str) -> int:
        return self.client.run(os.getpid, workers=[address])[address]

    def close(self) -> None:
        self.client.close()
        for process in (self.worker, self.scheduler):
            process.terminate()
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        for log in self.logs:
            log.close()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    cluster = DaskCluster(tmp_path_factory.mktemp("dask"))
    yield cluster
    cluster.close()


@pytest.fixture(scope="module")
def on_dask(cluster, tmp_path_factory):
    """A service whose plan jobs run on the cluster."""
    with ServerProcess(tmp_path_factory.mktemp("on-dask"), options=("--dask-scheduler", cluster.address)) as proc:
        yield proc


def test_a_job_on_dask_plans_as_the_local_pool(on_dask, server, cluster):
    from test_push_system import push_scene

    doc = push_scene().to_dict()
    options = {**QUICK, "robustness": 2}
    jobs = {}
    for proc in (on_dask, server):
        jobs[proc.url] = job_when(job_url(proc, submit(proc, store(proc, doc), options)), ended, "the job's end")
    remote, local = jobs[on_dask.url], jobs[server.url]
    assert remote["status"] == local["status"] == "done", (remote.get("error"), local.get("error"))
    assert remote["worker"] in cluster.client.scheduler_info()["workers"] and local["worker"] == "local"
    assert remote["attempts"] == 1 and remote["knowledge_queries"] > 0
    assert {k: remote["plan"][k] for k in SAME} == {k: local["plan"][k] for k in SAME}
    files = [requests.get(f"{proc.url}{job['plan']['trajectory']}", timeout=10).json()
             for proc, job in ((on_dask, remote), (server, local))]
    assert files[0] == files[1]
    picture = requests.get(f"{on_dask.url}{remote['plan']['animation']}", timeout=10)
    assert picture.status_code == 200 and picture.headers["Content-Type"] == "image/gif"
    assert cluster.knowledge_stack_loaded() == {remote["worker"]: ([], False)}


def test_a_job_on_dask_reports_progress_and_is_cancelled(on_dask, cluster):
    job_id = submit(on_dask, store(on_dask, family_scene("flush", 1)), LONG)
    job = job_when(job_url(on_dask, job_id), lambda job: job["progress"] is not None or ended(job), "progress")
    assert job["status"] == "running" and job["worker"] in cluster.client.scheduler_info()["workers"]
    assert job["progress"]["tree_size"] >= 1 and job["progress"]["elapsed"] > 0
    worker_pid = cluster.worker_pid(job["worker"])
    requests.delete(job_url(on_dask, job_id), headers=on_dask.headers, timeout=10).raise_for_status()
    job = job_when(job_url(on_dask, job_id), ended, "the cancel", polls=30)
    assert job["status"] == "cancelled"
    # it stopped by itself when asked: its worker was not restarted, and takes the next job
    assert cluster.worker_pid(job["worker"]) == worker_pid
    assert cluster.client.processing()[job["worker"]] == ()


def test_a_worker_killed_mid_job_hands_the_job_back(on_dask, cluster):
    job_id = submit(on_dask, store(on_dask, family_scene("flush", 1)), LONG)
    job = job_when(job_url(on_dask, job_id), lambda job: job["progress"] is not None or ended(job), "progress")
    assert job["status"] == "running"
    dead = job["worker"]
    os.kill(cluster.worker_pid(dead), signal.SIGKILL)
    killed = time.monotonic()
    job = job_when(job_url(on_dask, job_id), lambda job: job["worker"] != dead, "the job leaving its dead worker")
    assert time.monotonic() - killed < 30
    assert job["status"] in ("queued", "running", "failed"), job
    # the nanny starts a new worker, where the job runs again from the start
    job = job_when(job_url(on_dask, job_id), lambda job: job["status"] == "running" or ended(job), "the rerun")
    assert job["status"] == "running" and job["attempts"] == 2 and job["worker"] != dead
    requests.delete(job_url(on_dask, job_id), headers=on_dask.headers, timeout=10).raise_for_status()
    assert job_when(job_url(on_dask, job_id), ended, "the cancel", polls=30)["status"] == "cancelled"


@pytest.mark.parametrize("address, code, says", [
    ("tcp://127.0.0.1:1", 4, "cannot reach the Dask scheduler"),
    ("not-an-address", 3, "--dask-scheduler"),
])
def test_a_scheduler_that_is_not_there_is_said_so(tmp_path, address, code, says):
    from conftest import ONTOPLAN

    done = subprocess.run([str(ONTOPLAN), "serve", "--port", "0", "--data-dir", str(tmp_path),
                           "--dask-scheduler", address], capture_output=True, text=True, timeout=60)
    assert done.returncode == code and says in done.stderr, done.stderr
