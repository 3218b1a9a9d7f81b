"""Plan jobs through one knowledge service, on its local process pool and on a Dask LocalCluster
of 1 and 2 workers: jobs per minute, the service's CPU per job, knowledge round trips per job,
and what one service can feed (how many round trips a second it answers against how many one
worker asks).

    .venv/bin/python bench/bench_jobs.py [--jobs 40] [--setups local:1,dask:1,dask:2] [--time-limit 60] [--json]

For every setup, a fresh `ontoplan serve` on a free loopback port (a data directory of its own):
`local:N` with `--plan-workers N`, `dask:N` with `--dask-scheduler` of a LocalCluster started
here (the scheduler in this process, N worker processes of one thread each, whose plan jobs ask
the service for knowledge over HTTP). The jobs are the generated scenes of the generalization
families (planner_backend/bench/scenegen.py: job i is family i mod 6, variant 1 + i div 6), knowledge
mode, seed 1, all submitted at once, then waited for. Reported per setup: the wall time from the
first submission to the last end and jobs per minute; the service process's CPU per job, its own
and its reaped children's (the local pool's plan processes); the knowledge questions per job
(the jobs' `knowledge_queries`: in-process queries for the local pool, HTTP round trips on
Dask); on Dask, the service's CPU per round trip, hence the round trips a second one core of the
service answers, against the round trips a second one worker asks while it runs a job: their
ratio is about how many workers one service core can keep busy. Every job must end `done`,
solved and certified.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import psutil

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_http import TOKEN, start_server  # noqa: E402
from planner_backend.bench.machine import code_version, machine_description  # noqa: E402
from planner_backend.bench.scenegen import FAMILIES, family_scene  # noqa: E402

HEADERS = {"Authorization": f"Bearer {TOKEN}"}


def job_scenes(count: int) -> list[dict]:
    families = list(FAMILIES)
    return [family_scene(families[i % len(families)], 1 + i // len(families)) for i in range(count)]


def request(method: str, url: str, body=None):
    """One JSON request with the token (urllib: the benchmark needs nothing beyond the project)."""
    import urllib.request

    data = None if body is None else json.dumps(body).encode()
    ask = urllib.request.Request(url, data=data, method=method,
                                 headers={**HEADERS, "Content-Type": "application/json"})
    with urllib.request.urlopen(ask, timeout=60) as answer:
        return json.loads(answer.read())


def cpu_seconds(process: psutil.Process) -> tuple[float, float]:
    """(own, reaped children's) CPU seconds of a process."""
    times = process.cpu_times()
    return times.user + times.system, times.children_user + times.children_system


def run_setup(setup: str, scenes: list[dict], time_limit: float) -> dict:
    kind, _, count = setup.partition(":")
    workers = int(count or 1)
    cluster = None
    if kind == "dask":
        from distributed import LocalCluster

        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        options = ("--dask-scheduler", cluster.scheduler_address)
    elif kind == "local":
        options = ("--plan-workers", str(workers))
    else:
        raise SystemExit(f"unknown setup {setup!r}: local:N or dask:N")
    with tempfile.TemporaryDirectory(prefix="bench-jobs-") as data_dir:
        server, url = start_server(data_dir, 8, (*options, "--plan-queue", str(len(scenes))))
        try:
            for doc in {d["name"]: d for d in scenes}.values():
                request("PUT", f"{url}/v1/scenes/{doc['name']}", doc)
            service = psutil.Process(server.pid)
            cpu_before = cpu_seconds(service)
            started = time.monotonic()
            ids = [request("POST", f"{url}/v1/plans", {"scene_id": d["name"], "seed": 1,
                                                       "time_limit": time_limit})["id"] for d in scenes]
            while True:
                jobs = [request("GET", f"{url}/v1/plans/{i}") for i in ids]
                if all(j["status"] not in ("queued", "running") for j in jobs):
                    break
                time.sleep(0.5)
            wall = time.monotonic() - started
            cpu_after = cpu_seconds(service)
        finally:
            server.terminate()
            server.wait(timeout=60)
            if cluster is not None:
                cluster.close()
    bad = [(j["id"], j["status"], j.get("error")) for j in jobs
           if j["status"] != "done" or not (j["plan"]["solved"] and j["plan"]["certified"])]
    queries = [j["knowledge_queries"] for j in jobs]
    own, children = (after - before for after, before in zip(cpu_after, cpu_before))
    result = {"setup": setup, "jobs": len(jobs), "wall_s": round(wall, 2),
              "jobs_per_minute": round(60 * len(jobs) / wall, 2),
              "service_cpu_per_job_s": round(own / len(jobs), 4),
              "service_children_cpu_per_job_s": round(children / len(jobs), 4),
              "knowledge_queries_per_job": round(statistics.fmean(queries), 1),
              "job_seconds_median": round(statistics.median(j["finished"] - j["started"] for j in jobs), 3),
              "not_done": bad}
    if kind == "dask":
        round_trips = sum(queries)
        per_trip = own / round_trips
        asked = statistics.median(j["knowledge_queries"] / (j["finished"] - j["started"]) for j in jobs)
        result.update(service_cpu_per_round_trip_ms=round(1000 * per_trip, 3),
                      round_trips_per_core_second=round(1 / per_trip, 1),
                      round_trips_per_worker_second=round(asked, 1),
                      workers_per_service_core=round(1 / per_trip / asked, 1))
    return result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--jobs", type=int, default=40)
    parser.add_argument("--setups", default="local:1,local:2,dask:1,dask:2")
    parser.add_argument("--time-limit", type=float, default=60.0)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)

    scenes = job_scenes(args.jobs)
    machine = machine_description()
    rows = [run_setup(setup, scenes, args.time_limit) for setup in args.setups.split(",")]
    by_setup = {r["setup"]: r for r in rows}
    result = {"machine": machine, "load_at_end": os.getloadavg(), "code": code_version(),
              "jobs": args.jobs, "time_limit": args.time_limit, "rows": rows}
    if "dask:1" in by_setup and "dask:2" in by_setup:
        result["speed_up_2_over_1_workers"] = round(by_setup["dask:2"]["jobs_per_minute"]
                                                    / by_setup["dask:1"]["jobs_per_minute"], 2)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(f"machine: {machine}; code {result['code']}; {args.jobs} jobs, {args.time_limit:g} s limit")
        print(f"{'setup':8} {'wall s':>7} {'jobs/min':>8} {'svc CPU/job':>11} {'children':>8} "
              f"{'queries/job':>11} {'ms/trip':>7} {'trips/core-s':>12} {'trips/worker-s':>14} {'workers/core':>12}")
        for r in rows:
            print(f"{r['setup']:8} {r['wall_s']:7.1f} {r['jobs_per_minute']:8.2f} {r['service_cpu_per_job_s']:11.3f} "
                  f"{r['service_children_cpu_per_job_s']:8.2f} {r['knowledge_queries_per_job']:11.1f} "
                  f"{r.get('service_cpu_per_round_trip_ms', '-'):>7} {r.get('round_trips_per_core_second', '-'):>12} "
                  f"{r.get('round_trips_per_worker_second', '-'):>14} {r.get('workers_per_service_core', '-'):>12}")
            if r["not_done"]:
                print(f"  not done, solved and certified: {r['not_done']}")
        if "speed_up_2_over_1_workers" in result:
            print(f"2 Dask workers against 1: {result['speed_up_2_over_1_workers']}x the jobs per minute")
    return 0 if all(not r["not_done"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
