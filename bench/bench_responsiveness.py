"""The service under expensive requests (issue 12's target: `/health` and small requests answer
within 100 ms while 8 heavy ones run).

    .venv/bin/python bench/bench_responsiveness.py               # starts its own `ontoplan serve`
    .venv/bin/python bench/bench_responsiveness.py --seconds 60 --json

Eight clients without the token send, each in a loop, an evaluate of an inline scene of 1000
regions (bench_scaling.regions_scene, about 70 KB): what stalled the service for minutes before
(issue 12). A client refused (503 `busy`) asks again after the answer's Retry-After, as the
contract asks; with `--impatient`, at once (each refusal still costs the service the reading of
70 KB, and the clients run on the same cores). Meanwhile a probe asks, in turn, `GET /health` and a small question (`/v1/validity`
on the stored scenario A), one every 50 ms. Reported: the probe's latencies (median, 99th
percentile, maximum), measured first with the service idle and then under the heavy clients in
the same sitting, and what the heavy clients got (answers, 503 busy, 503 time limit).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

import requests

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))

from bench_http import TOKEN, start_server  # noqa: E402
from bench_scaling import regions_scene  # noqa: E402

sys.path.insert(0, str(ROOT))
from kb.limits import read_yaml  # noqa: E402

STATE = {"scene_id": "scenario-a", "state": {"robot": [1.5, 2.6, 0.0], "bodies": {"box-1": [1.5, 2.0, 0.0]}},
         "contacts": ["box-1"]}


def probe(url: str, seconds: float) -> dict:
    """Latencies (ms) of /health and of a small validity question, alternating every 50 ms."""
    session = requests.Session()
    found = {"health": [], "small": []}
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        for kind, call in (("health", lambda: session.get(f"{url}/health", timeout=60)),
                           ("small", lambda: session.post(f"{url}/v1/validity", json=STATE, timeout=60))):
            t0 = time.perf_counter()
            answer = call()
            found[kind].append(1000 * (time.perf_counter() - t0))
            if answer.status_code != 200:
                raise RuntimeError(f"the probe got {answer.status_code}: {answer.text[:200]}")
            time.sleep(0.05)
    return {kind: {"median_ms": round(statistics.median(ms), 1),
                   "p99_ms": round(statistics.quantiles(ms, n=100)[-1], 1),
                   "max_ms": round(max(ms), 1), "count": len(ms)} for kind, ms in found.items()}


def heavy_clients(url: str, clients: int, stop: threading.Event, impatient: bool) -> dict:
    body = json.dumps({"scene": regions_scene()})
    outcomes: dict[str, int] = {}
    lock = threading.Lock()

    def client():
        session = requests.Session()
        while not stop.is_set():
            answer = session.post(f"{url}/v1/evaluate", data=body, timeout=120,
                                  headers={"Content-Type": "application/json"})
            kind = "answered" if answer.status_code == 200 else answer.json().get("type", "").rpartition(":")[2]
            with lock:
                outcomes[kind] = outcomes.get(kind, 0) + 1
            if answer.status_code == 503 and not impatient:
                stop.wait(float(answer.headers.get("Retry-After", 1)))

    threads = [threading.Thread(target=client, daemon=True) for _ in range(clients)]
    for t in threads:
        t.start()
    return {"threads": threads, "outcomes": outcomes}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--clients", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument("--heavy-requests", type=int, default=None, help="the service's --heavy-requests")
    parser.add_argument("--impatient", action="store_true",
                        help="the heavy clients ask again at once when refused, not after Retry-After")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    options = () if args.heavy_requests is None else ("--heavy-requests", str(args.heavy_requests))
    with tempfile.TemporaryDirectory() as data_dir:
        proc, url = start_server(data_dir, 8, options)
        try:
            scene = read_yaml((ROOT / "scenes" / "scenario-a.yaml").read_text())
            requests.put(f"{url}/v1/scenes/scenario-a", json=scene, timeout=60,
                         headers={"Authorization": f"Bearer {TOKEN}"}).raise_for_status()
            idle = probe(url, args.seconds / 3)
            stop = threading.Event()
            heavy = heavy_clients(url, args.clients, stop, args.impatient)
            time.sleep(2)  # the heavy clients are under way
            loaded = probe(url, args.seconds)
            stop.set()
            for t in heavy["threads"]:
                t.join(timeout=120)
        finally:
            proc.terminate()
            proc.wait(timeout=30)
    result = {"idle": idle, "under_heavy": loaded, "heavy_clients": args.clients, "impatient": args.impatient,
              "heavy_outcomes": heavy["outcomes"], "load_average": os.getloadavg()[0]}
    if args.json:
        print(json.dumps(result))
    else:
        print(f"load average {result['load_average']:.1f}; {args.clients} heavy clients: {heavy['outcomes']}")
        for label in ("idle", "under_heavy"):
            for kind, r in result[label].items():
                print(f"{label:12} {kind:7} median {r['median_ms']} ms, p99 {r['p99_ms']} ms, "
                      f"max {r['max_ms']} ms ({r['count']} calls)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
