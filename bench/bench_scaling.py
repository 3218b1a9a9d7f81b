"""Evaluation of large scenes (issue 12's targets: 1000 regions in under 1 s, 10^4 bodies in
under 5 s): the time from a scene's JSON text to the answer of `evaluate`, in a process whose
engine is started (what `ontoplan evaluate` and `/v1/evaluate` do after start-up).

    .venv/bin/python bench/bench_scaling.py                       # this checkout, 3 runs each
    .venv/bin/python bench/bench_scaling.py --code OTHER_CHECKOUT  # the same, on another version
    .venv/bin/python bench/bench_scaling.py --json

The scenes (`regions_scene`, `bodies_scene`) are grids in the style of a warehouse:
  - regions: 1000 square regions, 100 fixed walls between them, the robot in a corner;
  - bodies: 10^4 boxes, every tenth movable (1000), 100 regions among them; and the same boxes
    with one movable and with every other one movable (5000: most of the pushes along the
    columns of movable boxes travel to the workspace edge).
Each run is a fresh process (`--code` puts another checkout first on its path, so two versions
can be measured in one sitting); the medians over `--runs` are reported, with the phases
(parsing and validating the text, loading into the rule base, Evaluate) and the process's CPU
time over all of them, which other work on the machine inflates less than the wall-clock time.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

ROBOT = {"model": "sphere", "radius": 0.1, "mass": 1.0, "start": [0.3, 0.3, 0.0], "max_force": 10.0,
         "max_speed": 1.0}


def regions_scene(n: int = 1000, walls: int = 100) -> dict:
    """n regions of 0.3 m on a 1 m grid, `walls` fixed walls of 0.2 x 0.6 m between them."""
    side = math.ceil(math.sqrt(n))
    regions = [{"name": f"p{i}", "polygon": [[1 + (i % side), 1 + (i // side)], [1.3 + (i % side), 1 + (i // side)],
                                             [1.3 + (i % side), 1.3 + (i // side)], [1 + (i % side), 1.3 + (i // side)]]}
               for i in range(n)]
    bodies = [{"name": f"w{i}", "movable": False,
               "box": {"center": [1.65 + (i % side), 1.15 + (i // side) * (side / max(1, walls // side))],
                       "size": [0.2, 0.6]}} for i in range(walls)]
    return {"name": f"regions-{n}", "workspace": [0, 0, side + 2, side + 2], "robot": ROBOT,
            "bodies": bodies, "regions": regions, "formula": "F p0 & F p1"}


def bodies_scene(n: int = 10_000, movable_every: int = 10, regions: int = 100) -> dict:
    """n boxes of 0.2 m on a 1 m grid, every `movable_every`-th movable, `regions` regions."""
    side = math.ceil(math.sqrt(n))
    bodies = []
    for i in range(n):
        body = {"name": f"b{i}", "movable": i % movable_every == 0,
                "box": {"center": [1.6 + (i % side), 1.6 + (i // side)], "size": [0.2, 0.2]}}
        if body["movable"]:
            body.update(mass=1.0, friction=0.5)
        bodies.append(body)
    regions = [{"name": f"p{i}", "polygon": [[1 + (i % side), 1 + (i // side)], [1.3 + (i % side), 1 + (i // side)],
                                             [1.3 + (i % side), 1.3 + (i // side)], [1 + (i % side), 1.3 + (i // side)]]}
               for i in range(regions)]
    return {"name": f"bodies-{n}", "workspace": [0, 0, side + 2, side + 2], "robot": ROBOT,
            "bodies": bodies, "regions": regions, "formula": "F p0 & F p1"}


#: What one run does, in a fresh process: the text to the answer, each phase timed.
RUN = """
import json, sys, time
from kb.engine import get_engine
from kb.local import LocalKnowledgeBase
from kb.scene_files import parse_scene_text
get_engine()
text = open(sys.argv[1]).read()
c0, t0 = time.process_time(), time.perf_counter()
scene = parse_scene_text(text)
t1 = time.perf_counter()
kb = LocalKnowledgeBase()
sid = kb.load(scene)
t2 = time.perf_counter()
answer = kb.evaluate(sid)
t3, c3 = time.perf_counter(), time.process_time()
print(json.dumps({"parse": t1 - t0, "load": t2 - t1, "evaluate": t3 - t2, "total": t3 - t0,
                  "cpu": c3 - c0, "bodies": len(answer["bodies"]), "nonvalid": len(answer["nonvalid"])}))
"""


def run(code: Path, scene_file: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(code))
    done = subprocess.run([sys.executable, "-c", RUN, scene_file], capture_output=True, text=True,
                          env=env, cwd=code, timeout=1800)
    if done.returncode:
        raise RuntimeError(done.stderr[-2000:])
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--code", type=Path, default=ROOT, help="the checkout to measure (default: this one)")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        scenes = (("1000 regions", regions_scene(), 1.0), ("10^4 bodies", bodies_scene(), 5.0),
                  ("10^4 bodies, 1 movable", dict(bodies_scene(movable_every=10_000), name="bodies-1-movable"), 5.0),
                  ("10^4 bodies, 5000 movable", dict(bodies_scene(movable_every=2), name="bodies-half-movable"), 5.0))
        for label, doc, target in scenes:
            path = Path(tmp) / f"{doc['name']}.json"
            path.write_text(json.dumps(doc))
            runs = [run(args.code.resolve(), str(path)) for _ in range(args.runs)]
            results[label] = {phase: round(statistics.median(r[phase] for r in runs), 3)
                              for phase in ("parse", "load", "evaluate", "total", "cpu")}
            results[label].update(target_s=target, runs=args.runs, bodies=runs[0]["bodies"])
    results["load_average"] = os.getloadavg()[0]
    if args.json:
        print(json.dumps(results))
    else:
        print(f"code {args.code}; load average {results.pop('load_average'):.1f}")
        for label, r in results.items():
            print(f"{label}: total {r['total']} s (target {r['target_s']} s; CPU {r['cpu']} s): "
                  f"parse {r['parse']} s, load {r['load']} s, evaluate {r['evaluate']} s; "
                  f"medians of {r['runs']} runs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
