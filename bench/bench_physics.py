"""Physics steps per second in clutter, and whether a long-lived world steps as a fresh one does.

    .venv/bin/python bench/bench_physics.py                        # this checkout
    .venv/bin/python bench/bench_physics.py --code OTHER_CHECKOUT  # and another, run by turns
    .venv/bin/python bench/bench_physics.py --generate clutter=4@24 --generate grid-tight=2@400 --steps 3000 --runs 1

A planner's world jumps between the states of its tree. Per case (a clutter family's variant at a
size, planner_backend/bench/clutter_scenes.py, named as `ontoplan bench --generate` names them)
one world takes `--steps` steps of 3 physics steps
each, from its last state or (three times in ten) from an earlier one, pushing toward the nearest
box with a random wobble; every fifth step is also taken in a world made for it alone, and the two
snapshots compared float for float. Reported per case and checkout: the median over `--runs`
fresh processes of the long-lived world's steps per second (the fresh worlds not counted), and
the mismatches over all runs. With `--code`, the checkouts take turns, run by run, so that both
see the same machine.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from turns import cases_and_checkouts, checkout_parser  # noqa: E402

#: The cases measured without --generate.
DEFAULT_CASES = ["clutter=4@24,1@24,4@400", "grid-tight=2@400"]

CHILD = r"""
import json, sys, time
import numpy as np
from kb.scene import scene_from_dict
try:
    from planner_backend.bench.clutter_scenes import clutter_scene
    from planner_backend.robots.physics import BODY_FIELDS, ROBOT_FIELDS, PhysicsWorld
except ImportError:  # a checkout from before the planner's package had rooms
    from planner_backend.clutter_scenes import clutter_scene
    from planner_backend.physics import BODY_FIELDS, ROBOT_FIELDS, PhysicsWorld

family, variant, size, steps = json.loads(sys.argv[1])
scene = scene_from_dict(clutter_scene(family, variant, size))
world = PhysicsWorld(scene)
rng = np.random.default_rng(variant)
states, mismatches, compared, spent = [world.initial.copy()], 0, 0, 0.0
for i in range(steps):
    state = states[rng.integers(len(states))] if rng.random() < 0.3 else states[-1]
    boxes = state[ROBOT_FIELDS:].reshape(-1, BODY_FIELDS)[:, :2]
    toward = boxes[np.argmin(((boxes - state[:2]) ** 2).sum(axis=1))] - state[:2]
    force = tuple(10 * toward / (np.linalg.norm(toward) + 1e-9) + rng.normal(0, 3, 2))
    began = time.perf_counter()
    step = world.step(state, force, 3)
    spent += time.perf_counter() - began
    if step.snapshot is None:
        continue
    if i % 5 == 0:
        fresh = PhysicsWorld(scene)
        mismatches += fresh.step(state, force, 3).snapshot.tolist() != step.snapshot.tolist()
        fresh.close()
        compared += 1
    states.append(step.snapshot)
print(json.dumps({"steps_per_second": steps / spent, "mismatches": mismatches, "compared": compared}))
"""


def run_once(code: Path, case: tuple[str, int, int], steps: int) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, json.dumps([*case, steps])], cwd=code,
                         env={**os.environ, "PYTHONPATH": str(code)},
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    parser = checkout_parser(__doc__, DEFAULT_CASES)
    parser.add_argument("--steps", type=int, default=2000, help="steps per run (2000)")
    args = parser.parse_args(argv)
    cases, codes = cases_and_checkouts(parser, args, DEFAULT_CASES, ROOT)
    print("| case | checkout | steps/s (median) | runs | mismatches |")
    print("|---|---|---|---|---|")
    for case in cases:
        results = {code: [] for code in codes}
        for _ in range(args.runs):
            for code in codes:
                results[code].append(run_once(code, case, args.steps))
        for code, runs in results.items():
            rate = statistics.median(r["steps_per_second"] for r in runs)
            bad, compared = sum(r["mismatches"] for r in runs), sum(r["compared"] for r in runs)
            print(f"| {case[0]}={case[1]}@{case[2]} | {code.name} | {rate:.0f} | {len(runs)} | {bad}/{compared} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
