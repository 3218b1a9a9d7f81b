"""The knowledge service over HTTP on loopback: latency of `POST /v1/evaluate` and throughput
with 1, 4 and 8 concurrent clients.

    .venv/bin/python bench/bench_http.py                  # starts its own `ontoplan serve`
    .venv/bin/python bench/bench_http.py --servers 2      # clients spread over 2 server processes
    .venv/bin/python bench/bench_http.py --url http://127.0.0.1:8000 --json

Each client is a thread with its own `kb.remote.RemoteKnowledgeBase` (the project's client, one
kept-alive connection) asking `evaluate` on scenario A in a loop; every answer is checked (the
expected simplified formula). The clients share the server's two cores: a heavier client
(requests cost 2 ms of CPU a call here, this one 0.5 ms) leaves the server less. Latency: median
and 90th percentile over `--calls` sequential calls, repeated `--runs` times (the median of the
run medians is reported). Throughput: answers per second over
`--seconds` per concurrency level. `--servers K` starts K independent server processes (each
with its own SWI-Prolog engine) and gives client i the server i mod K: the measurement behind
the choice between threads on one engine and several processes (api/README.md). For servers it
started, it also reports the servers' CPU time per evaluation (from /proc), which a busy machine
does not inflate the way it inflates wall-clock times.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from kb.remote import RemoteKnowledgeBase  # noqa: E402
from kb.scene_files import load_scene  # noqa: E402

SCENE = ROOT / "scenes" / "scenario-a.yaml"
EXPECTED = "F (p1 & F (p2 & F p4))"
TOKEN = "bench-token"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(data_dir: str, threads: int, options: tuple[str, ...] = ()) -> tuple[subprocess.Popen, str]:
    port = free_port()
    env = dict(os.environ, ONTOPLAN_API_TOKEN=TOKEN)
    proc = subprocess.Popen([str(Path(sys.executable).parent / "ontoplan"), "serve", "--port", str(port),
                             "--data-dir", data_dir, "--threads", str(threads), *options],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    for _ in range(300):
        try:
            with urllib.request.urlopen(f"{url}/health", timeout=2) as answer:
                if answer.status == 200:
                    return proc, url
        except OSError:
            time.sleep(0.2)
    proc.kill()
    raise RuntimeError("the server did not start")


def evaluate_once(client: RemoteKnowledgeBase) -> None:
    answer = client.evaluate("scenario-a")
    if answer["simplified"] != EXPECTED:
        raise RuntimeError(f"bad answer: {answer!r:.200}")


def latency(url: str, calls: int, runs: int) -> dict:
    medians, p90s = [], []
    client = RemoteKnowledgeBase(url)
    evaluate_once(client)  # warm: connection, scene loaded
    for _ in range(runs):
        times = []
        for _ in range(calls):
            t0 = time.perf_counter()
            evaluate_once(client)
            times.append(time.perf_counter() - t0)
        medians.append(statistics.median(times))
        p90s.append(statistics.quantiles(times, n=10)[-1])
    return {"median_ms": round(1000 * statistics.median(medians), 3),
            "p90_ms": round(1000 * statistics.median(p90s), 3), "calls": calls, "runs": runs}


def cpu_seconds(pids: list[int]) -> float:
    """User + system CPU time of processes (Linux /proc), to tell cost from waiting on a busy machine."""
    total = 0
    for pid in pids:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        total += int(fields[11]) + int(fields[12])
    return total / os.sysconf("SC_CLK_TCK")


def throughput(urls: list[str], clients: int, seconds: float, pids: list[int]) -> dict:
    counts, errors = [0] * clients, []
    stop = threading.Event()

    def client(i):
        remote = RemoteKnowledgeBase(urls[i % len(urls)])
        while not stop.is_set():
            try:
                evaluate_once(remote)
                counts[i] += 1
            except Exception as exc:  # noqa: BLE001 - counted and reported
                errors.append(repr(exc))

    threads = [threading.Thread(target=client, args=(i,)) for i in range(clients)]
    cpu0 = cpu_seconds(pids) if pids else None
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    time.sleep(seconds)
    stop.set()
    for t in threads:
        t.join()
    elapsed = time.perf_counter() - t0
    server_cpu = None if cpu0 is None else cpu_seconds(pids) - cpu0
    return {"clients": clients, "evaluations_per_s": round(sum(counts) / elapsed, 1),
            "server_cpu_ms_per_evaluation": None if server_cpu is None or not sum(counts)
            else round(1000 * server_cpu / sum(counts), 2),
            "answers": sum(counts), "errors": len(errors), "first_error": errors[0] if errors else None}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--url", help="a running service (holding the token of --token); default: start one")
    parser.add_argument("--token", default=TOKEN)
    parser.add_argument("--servers", type=int, default=1, help="server processes to start (default 1)")
    parser.add_argument("--threads", type=int, default=8, help="waitress threads per server (default 8)")
    parser.add_argument("--calls", type=int, default=200)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--clients", default="1,4,8")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)

    procs, urls = [], []
    with tempfile.TemporaryDirectory() as data_dir:
        try:
            if args.url:
                urls = [args.url.rstrip("/")]
            else:
                for _ in range(args.servers):
                    proc, url = start_server(data_dir, args.threads)
                    procs.append(proc)
                    urls.append(url)
            scene = load_scene(SCENE)
            for url in urls:
                RemoteKnowledgeBase(url, token=args.token).load(scene)
                evaluate_once(RemoteKnowledgeBase(url))
            result = {"servers": len(urls), "threads": args.threads,
                      "latency": latency(urls[0], args.calls, args.runs),
                      "throughput": [throughput(urls, int(c), args.seconds, [p.pid for p in procs])
                                     for c in args.clients.split(",")],
                      "load_average": os.getloadavg()[0]}
        finally:
            for proc in procs:
                proc.terminate()
                proc.wait(timeout=30)
    if args.json:
        print(json.dumps(result))
    else:
        lat = result["latency"]
        print(f"{result['servers']} server(s), {result['threads']} threads each; load average {result['load_average']:.1f}")
        print(f"evaluate latency: median {lat['median_ms']} ms, p90 {lat['p90_ms']} ms "
              f"({lat['runs']} runs x {lat['calls']} calls)")
        for t in result["throughput"]:
            print(f"{t['clients']} clients: {t['evaluations_per_s']} evaluations/s, {t['errors']} errors, "
                  f"server CPU {t['server_cpu_ms_per_evaluation']} ms per evaluation")
    failed = any(t["errors"] for t in result["throughput"])
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
