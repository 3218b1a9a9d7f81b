"""INFERENCE on a planner's own calls: κ's cost per call, replayed in fresh processes.

    .venv/bin/python bench/bench_kappa_calls.py                                 # this checkout
    .venv/bin/python bench/bench_kappa_calls.py --code OTHER_CHECKOUT           # and another, by turns
    .venv/bin/python bench/bench_kappa_calls.py --generate clutter=103@400 --seconds 15 --runs 5

A plan (knowledge, seed 1) runs for `--seconds` in this checkout on each case (a clutter family's
variant at a size, named as `ontoplan bench --generate` names them) and every INFERENCE query
it sends to the rule base is kept: those that PushSystem's own cache did not answer, in order,
with their states and focus. They are then replayed, in order, in `--runs` fresh processes per
checkout (with `--code`, the checkouts take turns, run by run, so that both see the same
machine). Reported per case and checkout: the medians over the runs of the replay's total time
and of its median and 90th percentile per call, and whether every checkout gave the same
answers (a digest of all of them).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from turns import cases_and_checkouts, checkout_parser  # noqa: E402

#: The cases measured without --generate.
DEFAULT_CASES = ["clutter=103@400", "grid-open=2@400"]

RECORD = r"""
import json, sys
from kb.local import LocalKnowledgeBase
from kb.scene import scene_from_dict
from planner_backend.bench.clutter_scenes import clutter_scene
from planner_backend.plan import run_plan

family, variant, size, seconds, out = json.loads(sys.argv[1])
scene = scene_from_dict(clutter_scene(family, variant, size))
kb = LocalKnowledgeBase()
calls, ask = [], kb.inference

def recorded(scene_id, state, previous=None, focus=None):
    calls.append({"state": state, "previous": previous, "focus": focus})
    return ask(scene_id, state, previous=previous, focus=focus)

kb.inference = recorded
run_plan(scene, seed=1, time_limit=seconds, kb=kb)
with open(out, "w", encoding="utf-8") as f:
    json.dump(calls, f)
"""

REPLAY = r"""
import hashlib, json, statistics, sys, time
from kb.local import LocalKnowledgeBase
from kb.scene import scene_from_dict
from planner_backend.bench.clutter_scenes import clutter_scene

family, variant, size, path = json.loads(sys.argv[1])
scene = scene_from_dict(clutter_scene(family, variant, size))
with open(path, encoding="utf-8") as f:
    calls = json.load(f)
kb = LocalKnowledgeBase()
scene_id = kb.load(scene)
times, answers = [], []
for call in calls:
    began = time.perf_counter()
    answers.append(kb.inference(scene_id, call["state"], previous=call["previous"], focus=call["focus"]))
    times.append(time.perf_counter() - began)
times.sort()
print(json.dumps({"total_s": sum(times), "median_ms": 1e3 * statistics.median(times),
                  "p90_ms": 1e3 * times[int(0.9 * (len(times) - 1))], "calls": len(times),
                  "digest": hashlib.sha1(json.dumps(answers, sort_keys=True).encode()).hexdigest()}))
"""


def child(code: Path, program: str, argument: list) -> dict | None:
    out = subprocess.run([sys.executable, "-c", program, json.dumps(argument)], cwd=code,
                         env={**os.environ, "PYTHONPATH": str(code)}, capture_output=True, text=True, check=True)
    lines = out.stdout.strip().splitlines()
    return json.loads(lines[-1]) if lines else None


def main(argv=None) -> int:
    parser = checkout_parser(__doc__, DEFAULT_CASES)
    parser.add_argument("--seconds", type=float, default=15.0, help="planning time whose calls are kept (15)")
    args = parser.parse_args(argv)
    cases, codes = cases_and_checkouts(parser, args, DEFAULT_CASES, ROOT)
    print("| case | calls | checkout | replay total (s) | per call, median (ms) | p90 (ms) | runs | same answers |")
    print("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as scratch:
        for case in cases:
            calls = Path(scratch) / "calls.json"
            child(ROOT, RECORD, [*case, args.seconds, str(calls)])
            results = {code: [] for code in codes}
            for _ in range(args.runs):
                for code in codes:
                    results[code].append(child(code, REPLAY, [*case, str(calls)]))
            same = len({r["digest"] for runs in results.values() for r in runs}) == 1
            for code, runs in results.items():
                m = {key: statistics.median(r[key] for r in runs) for key in ("total_s", "median_ms", "p90_ms")}
                print(f"| {case[0]}={case[1]}@{case[2]} | {runs[0]['calls']} | {code.name} | {m['total_s']:.2f} |"
                      f" {m['median_ms']:.2f} | {m['p90_ms']:.2f} | {len(runs)} | {'yes' if same else 'NO'} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
