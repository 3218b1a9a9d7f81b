"""Latency of the in-process knowledge base on scenario A (medians over N calls).

    .venv/bin/python bench/bench_kb.py [--calls 1000] [--scene scenes/scenario-a.yaml] [--json]

Every call is a real query to the rule base: LocalKnowledgeBase keeps no answers between calls
(it keeps only what does not depend on the state: the scene and the knowledge of its fixed and
immovable bodies, computed by the rules on load; and, in kb.ltl, the normal form of a formula
text already seen). The rules keep each body's knowledge with the neighbourhood it was found in
(prolog_rules/inference.pl): `inference` takes turns among 7 states, so after the first round it
measures bodies seen before where they were; `inference_new_poses` moves every body to a pose
not seen before at each call, so every body is worked out. Targets: evaluate <= 5 ms,
inference <= 0.5 ms.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from kb.local import LocalKnowledgeBase  # noqa: E402
from kb.scene_files import load_scene  # noqa: E402

TARGETS_MS = {"evaluate": 5.0, "inference": 0.5}


def timed(call, n: int) -> dict:
    """Median, 10th and 90th percentile of the wall-clock time of `n` calls, and the median of
    their CPU time (this thread's, where SWI-Prolog runs too: unaffected by other processes
    taking the cores), in milliseconds."""
    call()  # warm-up: first-call costs (predicate lookup, atom tables) are not what is measured
    wall, cpu = [], []
    for _ in range(n):
        start, start_cpu = time.perf_counter(), time.thread_time()
        call()
        cpu.append((time.thread_time() - start_cpu) * 1000.0)
        wall.append((time.perf_counter() - start) * 1000.0)
    deciles = statistics.quantiles(wall, n=10)
    return {"median_ms": statistics.median(wall), "p10_ms": deciles[0], "p90_ms": deciles[-1],
            "cpu_median_ms": statistics.median(cpu), "calls": n}


def machine() -> str:
    """CPU model, cores and Python version, for the record."""
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as cpuinfo:
            model = next(line.split(":", 1)[1].strip() for line in cpuinfo if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return f"{model}, {os.cpu_count()} cores, Python {platform.python_version()}"


def kb_calls(scene, kb, scene_id) -> dict:
    """The measured calls, by name, each a function of no arguments. The inference states take
    turns among 7 of them, every movable body nudged a little, the robot at the start."""
    movable = [b for b in scene.bodies if b.movable]
    states = [{"robot": list(scene.robot.start),
               "bodies": {b.name: [b.box.center[0] + 0.001 * (i % 7), b.box.center[1], b.box.yaw]
                          for b in movable}} for i in range(7)]
    cycle = iter(range(10**9))

    def inference():
        kb.inference(scene_id, states[next(cycle) % len(states)])

    def inference_new_poses():
        i = next(cycle)
        kb.inference(scene_id, {"robot": list(scene.robot.start),
                                "bodies": {b.name: [b.box.center[0] + 1e-6 * i, b.box.center[1], b.box.yaw]
                                           for b in movable}})

    def inference_with_previous():
        i = next(cycle)
        kb.inference(scene_id, states[i % len(states)], previous=states[(i + 1) % len(states)])

    contact = movable[0].name if movable else None

    def validity():
        kb.validity(scene_id, states[next(cycle) % len(states)], [contact] if contact else [])

    return {"evaluate": lambda: kb.evaluate(scene_id), "inference": inference,
            "inference_new_poses": inference_new_poses, "inference_with_previous": inference_with_previous,
            "validity": validity}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--calls", type=int, default=1000)
    parser.add_argument("--scene", default=str(Path(__file__).resolve().parent.parent / "scenes" / "scenario-a.yaml"))
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)

    scene = load_scene(args.scene)
    kb = LocalKnowledgeBase()
    start = time.perf_counter()
    scene_id = kb.load(scene)
    load_ms = (time.perf_counter() - start) * 1000.0

    calls = kb_calls(scene, kb, scene_id)
    results = {
        "scene": scene.name,
        "machine": machine(),
        "load_ms": load_ms,
        **{name: timed(call, args.calls) for name, call in calls.items()},
    }
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        print(f"{scene.name}: load {load_ms:.1f} ms; medians over {args.calls} calls ({results['machine']})")
        for name in ("evaluate", "inference", "inference_new_poses", "inference_with_previous", "validity"):
            r = results[name]
            target = TARGETS_MS.get(name)
            verdict = "" if target is None else f"  target <= {target} ms: {'met' if r['median_ms'] <= target else 'MISSED'}"
            print(f"  {name:<24} median {r['median_ms']:.3f} ms  (p10 {r['p10_ms']:.3f}, p90 {r['p90_ms']:.3f};"
                  f" CPU median {r['cpu_median_ms']:.3f}){verdict}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
