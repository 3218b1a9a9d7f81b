"""Campaign 2, the knowledge service: evaluate and inference latency (median, p95) in-process and
over HTTP, and the service's throughput with 1, 4 and 8 clients.

    .venv/bin/python bench/campaigns/knowledge_service.py [--calls 500] [--seconds 5] [--clients 1,4,8]

The same calls go through the KnowledgeBase protocol to `LocalKnowledgeBase` (in-process) and to
`RemoteKnowledgeBase` (HTTP to an `ontoplan serve` on loopback), on scenario A, so the difference
is what the service costs; the answers of both are checked to be identical. The server and the
throughput measurement (clients asking `evaluate` in a loop, every answer checked) are
bench/bench_http.py's; its and bench/bench_kb.py's own reports go deeper into each side.
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # bench/, for bench_http

from bench_http import TOKEN, start_server, throughput  # noqa: E402
from common import markdown_table, publish, report_header  # noqa: E402
from kb.local import LocalKnowledgeBase  # noqa: E402
from kb.paths import SCENES  # noqa: E402
from kb.remote import RemoteKnowledgeBase  # noqa: E402
from kb.scene_files import load_scene  # noqa: E402


def latency(call, calls: int) -> dict:
    """Median and 95th percentile of `calls` calls, in milliseconds, after one warm-up call."""
    call()
    samples = []
    for _ in range(calls):
        start = time.perf_counter()
        call()
        samples.append((time.perf_counter() - start) * 1000.0)
    return {"median_ms": statistics.median(samples),
            "p95_ms": statistics.quantiles(samples, n=20)[-1], "calls": calls}


def states(scene, count: int = 7) -> list[dict]:
    """Slightly different states (every movable body nudged), so no two calls in a row ask the same."""
    return [{"robot": list(scene.robot.start),
             "bodies": {b.name: [b.box.center[0] + 0.001 * i, b.box.center[1], b.box.yaw]
                        for b in scene.movable_bodies}} for i in range(count)]


def measure(kb, scene, calls: int) -> dict:
    scene_id = kb.load(scene)
    cycle = itertools.cycle(states(scene))
    return {"evaluate": latency(lambda: kb.evaluate(scene_id), calls),
            "inference": latency(lambda: kb.inference(scene_id, next(cycle)), calls),
            "answer": (kb.evaluate(scene_id), kb.inference(scene_id, states(scene)[0]))}


def report(local: dict, remote: dict, rates: list[dict], calls: int, seconds: float) -> str:
    rows = [[call, local[call]["median_ms"], local[call]["p95_ms"], remote[call]["median_ms"],
             remote[call]["p95_ms"], remote[call]["median_ms"] / local[call]["median_ms"]]
            for call in ("evaluate", "inference")]
    identical = "identical" if local["answer"] == remote["answer"] else "**different**"
    return (report_header("The knowledge service: latency and throughput")
            + f"- scenario A, {calls} calls per cell; in-process and HTTP answers: {identical}\n\n"
            + markdown_table(["call", "in-process median (ms)", "in-process p95 (ms)",
                              "HTTP median (ms)", "HTTP p95 (ms)", "HTTP / in-process"], rows)
            + f"\nThroughput of one `ontoplan serve` (8 threads), clients asking `evaluate` in a "
              f"loop for {seconds:g} s each:\n\n"
            + markdown_table(["clients", "evaluations / s", "server CPU per evaluation (ms)",
                              "answers", "errors"],
                             [[t["clients"], t["evaluations_per_s"], t["server_cpu_ms_per_evaluation"],
                               t["answers"], t["errors"]] for t in rates]))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=500, help="calls per latency cell (%(default)s)")
    parser.add_argument("--seconds", type=float, default=5.0, help="seconds per throughput level (%(default)s)")
    parser.add_argument("--clients", default="1,4,8", help="concurrent clients (%(default)s)")
    parser.add_argument("--out", default="out/campaigns/knowledge-service", help="output directory")
    args = parser.parse_args()
    scene = load_scene(SCENES / "scenario-a.yaml")
    local = measure(LocalKnowledgeBase(), scene, args.calls)
    with tempfile.TemporaryDirectory(prefix="ontoplan-bench-") as data_dir:
        server, url = start_server(data_dir, threads=8)
        try:
            remote = measure(RemoteKnowledgeBase(url, token=TOKEN), scene, args.calls)
            rates = [throughput([url], int(n), args.seconds, [server.pid])
                     for n in args.clients.split(",")]
        finally:
            server.terminate()
            server.wait(timeout=30)
    publish(report(local, remote, rates, args.calls, args.seconds), args.out)


if __name__ == "__main__":
    main()
