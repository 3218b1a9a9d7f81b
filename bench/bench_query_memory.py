"""Memory of the service over Prolog queries that make millions of atoms (issue 19's probe: the
resident set grew 40-70 MB per such query and never came back).

    .venv/bin/python bench/bench_query_memory.py                     # a service of its own
    .venv/bin/python bench/bench_query_memory.py --url http://127.0.0.1:8000 --pid 1234

Sends `--queries` times the probe's goal, `findall(A, (between(1, 30000000, I),
atom_concat(qa, I, A)), _)`, with `--time-limit` seconds, one after the other, and reads the
server's resident set (`/proc/PID/status`, VmRSS) after each; prints each answer's kind, its
time and the resident set. With `--url` and `--pid` it measures a service already running (one
of another commit, say), else it starts one (eight threads, as `ontoplan serve` does).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import requests

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

from bench_http import start_server  # noqa: E402
from bench_memory import rss_kb  # noqa: E402

GOAL = "findall(A, (between(1, 30000000, I), atom_concat(qa, I, A)), _)"


def measure(url: str, pid: int, queries: int, time_limit: float) -> dict:
    rows = []
    start = rss_kb(pid) / 1024
    for _ in range(queries):
        t0 = time.monotonic()
        answer = requests.post(f"{url}/v1/query", json={"goal": GOAL, "time_limit": time_limit}, timeout=600)
        seconds = time.monotonic() - t0
        kind = answer.json().get("type", "answers").rsplit(":", 1)[-1]
        rows.append({"status": answer.status_code, "kind": kind, "seconds": round(seconds, 2),
                     "rss_mb": round(rss_kb(pid) / 1024, 1)})
    return {"time_limit": time_limit, "rss_start_mb": round(start, 1), "queries": rows}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--queries", type=int, default=12)
    parser.add_argument("--time-limit", type=float, default=10.0)
    parser.add_argument("--url", help="a service already running (with --pid)")
    parser.add_argument("--pid", type=int, help="its process id")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    if args.url:
        result = measure(args.url, args.pid, args.queries, args.time_limit)
    else:
        with tempfile.TemporaryDirectory() as data:
            proc, url = start_server(data, 8)
            try:
                time.sleep(5)  # the rule base loads beside the first requests
                result = measure(url, proc.pid, args.queries, args.time_limit)
            finally:
                proc.terminate()
                proc.wait(timeout=30)
    if args.json:
        print(json.dumps(result))
        return
    print(f"resident set at the start: {result['rss_start_mb']} MB")
    for i, row in enumerate(result["queries"]):
        print(f"{i:3d}  {row['status']} {row['kind']:22s} {row['seconds']:6.2f} s  {row['rss_mb']:7.1f} MB")


if __name__ == "__main__":
    main()
