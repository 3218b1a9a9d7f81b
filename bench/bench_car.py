"""The kinematic car on OMPL's LTL demo scene: planning time of our tree planner (and, for
comparison, OMPL's own control planners) over several seeds.

    .venv/bin/python bench/bench_car.py                              # LTL planner, 20 seeds
    .venv/bin/python bench/bench_car.py --planners ltl,rrt,kpiece1 --runs 10 --json

Time is what `solve` reports (the decomposition and the automaton are built once beforehand, as
OMPL's demo builds them before `solve`). Every solution is replayed on a fresh car and its trace
checked against the automaton, so a fast wrong answer cannot count.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from kb.ltl import normalize  # noqa: E402
from kb.planar import RegionLetters  # noqa: E402
from kb.scene_files import load_scene  # noqa: E402
from planner_backend.search.automaton import build_automaton  # noqa: E402
from planner_backend.robots.car import CarSystem  # noqa: E402
from planner_backend.search.decomposition import TriangularDecomposition  # noqa: E402
from planner_backend.search.ltl_planner import LTLPlanner  # noqa: E402
from planner_backend.plan import DIRECTED_PROBABILITY  # noqa: E402

DEFAULT_SCENE = ROOT / "scenes" / "car-ltl-demo.yaml"


def replayed_trace(car, scene, result) -> list[str]:
    """The region letters of every step when the solution's controls are replayed."""
    letter_of = RegionLetters(scene.regions)
    state = car.start()
    letters = [letter_of(*car.position(state))]
    for control, steps in zip(result.controls, result.steps):
        step = car.propagate(state, control, steps)
        if step.stopped is not None:
            return []
        letters += [letter_of(*car.position(s)) for s in step.states]
        state = step.states[-1]
    return [letter for i, letter in enumerate(letters) if i == 0 or letters[i - 1] != letter]


def run(planner: str, scene, decomposition, automaton, seed: int, time_limit: float,
        directed_probability: float) -> dict:
    car = CarSystem(scene)
    if planner == "ltl":
        result = LTLPlanner(car, decomposition, automaton, seed=seed,
                            directed_probability=directed_probability).solve(time_limit)
    else:
        from planner_backend.search.ompl_planners import solve_with_ompl

        result = solve_with_ompl(planner, car, decomposition, automaton, seed=seed, time_limit=time_limit)
    correct = result.solved and automaton.accepts(replayed_trace(car, scene, result))
    return {"planner": planner, "seed": seed, "solved": result.solved, "correct": correct,
            "time": result.planning_time, "iterations": result.stats.iterations,
            "tree_size": result.stats.tree_size, "controls": len(result.controls)}


def summary(runs: list[dict]) -> dict:
    solved = [r for r in runs if r["correct"]]
    median = (lambda key: statistics.median(r[key] for r in solved)) if solved else (lambda key: None)
    return {"planner": runs[0]["planner"], "runs": len(runs), "solved": len(solved),
            "time_median": median("time"), "time_mean": statistics.mean(r["time"] for r in solved) if solved else None,
            "iterations_median": median("iterations"), "tree_size_median": median("tree_size"),
            "controls_median": median("controls")}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", nargs="?", default=str(DEFAULT_SCENE))
    parser.add_argument("--planners", default="ltl", help="comma-separated: ltl, rrt, kpiece1, est")
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--time-limit", type=float, default=30.0)
    parser.add_argument("--directed-probability", type=float, default=DIRECTED_PROBABILITY["car"],
                        help="of the LTL planner's directed control sampling")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)

    scene = load_scene(args.scene)
    t = time.perf_counter()
    decomposition = TriangularDecomposition(scene)
    automaton = build_automaton(normalize(scene.formula, scene.proposition_names), scene.proposition_names)
    setup = time.perf_counter() - t
    report = {"scene": scene.name, "formula": scene.formula, "triangles": len(decomposition),
              "automaton_states": automaton.num_states, "setup_time": setup,
              "directed_probability": args.directed_probability,
              "machine": f"{platform.processor() or platform.machine()}, Python {platform.python_version()}",
              "results": []}
    for planner in args.planners.split(","):
        runs = [run(planner, scene, decomposition, automaton, seed, args.time_limit, args.directed_probability)
                for seed in range(args.runs)]
        report["results"].append(summary(runs))
    if args.json:
        print(json.dumps(report, indent=2))
        return
    print(f"{scene.name}: {report['triangles']} triangles, {report['automaton_states']} automaton states, "
          f"set-up {setup * 1000:.0f} ms")
    print(f"{'planner':10} {'solved':>8} {'median s':>9} {'mean s':>8} {'iterations':>10} {'tree':>7} {'controls':>8}")
    for s in report["results"]:
        def fmt(v, spec):
            return format(v, spec) if v is not None else "-"
        print(f"{s['planner']:10} {s['solved']:>4}/{s['runs']:<3} {fmt(s['time_median'], '9.3f')} "
              f"{fmt(s['time_mean'], '8.3f')} {fmt(s['iterations_median'], '10.0f')} "
              f"{fmt(s['tree_size_median'], '7.0f')} {fmt(s['controls_median'], '8.0f')}")


if __name__ == "__main__":
    main()
