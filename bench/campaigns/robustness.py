"""Campaign 7, robustness: plans under model error, executed open-loop and closed-loop.

    nice -n 10 .venv/bin/python bench/campaigns/robustness.py [--worlds 20] [--variants 4]
        [--errors 0.05,0.1,0.2] [--pose-error 0.02] [--time-limit 60]

Scenarios A (seed 1) and B (seed 3) and the families of planner_backend.bench.scenegen named (by
default the six of pushing problems; `--families grid-tight,grid-open,clutter,aisle` the
clutter ones), variants 1..V, seed 1 each, are planned once in the nominal world; each plan is then replayed blindly and
executed closed-loop (planner_backend/execution/executor.py) in true worlds sampled with each relative
error (masses, frictions and the robot's force) and the pose error: `--worlds` worlds per scene
and error, shared among a family's variants. Per cell: success open-loop and closed-loop, re-plans,
re-anchorings, the nominal planning time, the execution time (the plan's planning time plus the
world's execution, re-planning included) and its ratio to the planning time, medians over the
worlds, all measured in this run; and the reasons of every failure.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from datetime import datetime
from pathlib import Path

import numpy as np

from common import markdown_table, publish, report_header
from kb.local import LocalKnowledgeBase
from kb.paths import SCENES
from kb.scene import scene_from_dict
from kb.scene_files import load_scene
from planner_backend.bench.campaign import code_version, machine_description
from planner_backend.execution.worlds import Plan, execute_in_worlds
from planner_backend.execution.model_error import ErrorModel
from planner_backend.plan import solve_plan
from planner_backend.bench.scenegen import CLUTTER_FAMILIES, FAMILIES, family_scene

#: The paper's scenarios and the seeds of the plans the issue tried open-loop.
SCENARIOS = (("scenario-a", 1), ("scenario-b", 3))


def parse_args():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=20, help="worlds per scene and error (%(default)s)")
    parser.add_argument("--variants", type=int, default=4, help="variants per family (%(default)s)")
    parser.add_argument("--families", default=",".join(FAMILIES),
                        help=f"families of planner_backend.bench.scenegen (%(default)s; also {', '.join(CLUTTER_FAMILIES)})")
    parser.add_argument("--no-paper-scenes", action="store_true", help="leave out scenarios A and B")
    parser.add_argument("--errors", default="0.05,0.1,0.2", help="relative errors (%(default)s)")
    parser.add_argument("--pose-error", type=float, default=0.02, help="metres (%(default)s)")
    parser.add_argument("--time-limit", type=float, default=60.0, help="per plan and re-plan, s (%(default)s)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the worlds (%(default)s)")
    parser.add_argument("--out", default="out/campaigns/robustness", help="output directory (%(default)s)")
    parser.add_argument("--report-only", action="store_true",
                        help="print the report of the last campaign in --out again, without running")
    return parser.parse_args()


def scenes(variants: int, families, paper: bool = True) -> list[tuple[str, list[tuple[object, int]]]]:
    """(cell name, [(scene, planning seed), ...]) for the scenarios and the families."""
    cells = [(name, [(load_scene(SCENES / f"{name}.yaml"), seed)]) for name, seed in SCENARIOS] if paper else []
    for family in families:
        cells.append((family, [(scene_from_dict(family_scene(family, v)), 1) for v in range(1, variants + 1)]))
    return cells


def run(args) -> dict:
    kb = LocalKnowledgeBase()
    errors = [float(e) for e in args.errors.split(",")]
    summary = {"machine": machine_description(), "code": code_version(),
               "date": datetime.now().astimezone().isoformat(timespec="minutes"),
               "worlds": args.worlds, "variants": args.variants, "errors": errors,
               "pose_error": args.pose_error, "time_limit": args.time_limit, "seed": args.seed, "cells": []}
    for name, group in scenes(args.variants, args.families.split(","), not args.no_paper_scenes):
        plans = []
        for scene, seed in group:
            solution = solve_plan(scene, seed=seed, time_limit=args.time_limit, kb=kb)
            plan = solution.plan
            print(f"{scene.name}: planned in {plan['planning_time']:.2f} s, solved {plan['solved']}",
                  file=sys.stderr)
            if plan["solved"]:
                result = solution.result
                plans.append((scene, Plan(plan["formula"], result.controls, result.steps, solution.states),
                              plan["planning_time"]))
            else:
                summary.setdefault("unplanned", []).append({"scene": scene.name, "reason": plan["reason"]})
        for error in errors:
            model = ErrorModel(mass=error, friction=error, pose=args.pose_error, actuation=error)
            records = []
            for i, (scene, plan, planning_time) in enumerate(plans):
                share = args.worlds // len(plans) + (i < args.worlds % len(plans))
                begin = time.perf_counter()
                done = execute_in_worlds(scene, plan, model, worlds=share, seed=args.seed, kb=kb,
                                         time_limit=args.time_limit, planning_time=planning_time)
                for record in done["records"]:
                    records.append({"scene": scene.name, "planning_time": planning_time,
                                    **{k: record[k] for k in ("world", "succeeded", "open_loop_succeeded",
                                                              "reason", "detail", "replans", "reanchors",
                                                              "steps", "time", "events")}})
                print(f"  {scene.name} ±{error:g}: {done['succeeded']}/{share} closed loop, "
                      f"{done['open_loop_succeeded']}/{share} open loop, "
                      f"{time.perf_counter() - begin:.1f} s", file=sys.stderr)
            summary["cells"].append({"cell": name, "error": error, "records": records})
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(summary, indent=1), encoding="utf-8")
    return summary


def report(summary: dict) -> str:
    rows, failures = [], []
    for cell in summary["cells"]:
        records = cell["records"]
        n = len(records)
        if not n:
            rows.append([cell["cell"], f"{cell['error']:.0%}"] + [None] * 9)
            continue
        closed = sum(r["succeeded"] for r in records)
        blind = sum(r["open_loop_succeeded"] for r in records)
        planning = float(np.median([p for _, p in {(r["scene"], r["planning_time"]) for r in records}]))
        total = [r["planning_time"] + r["time"] for r in records]
        ratio = [t / r["planning_time"] for t, r in zip(total, records)]
        replans = [r["replans"] for r in records]
        rows.append([cell["cell"], f"{cell['error']:.0%}", n, f"{closed / n:.0%}", f"{blind / n:.0%}",
                     float(np.median(replans)), max(replans), float(np.median([r["reanchors"] for r in records])),
                     planning, float(np.median(total)), float(np.median(ratio))])
        failures += [f"- {cell['cell']} ±{cell['error']:.0%}, {r['scene']} world {r['world']}: "
                     f"{r['reason']} ({r['detail']})" for r in records if not r["succeeded"]]
    unplanned = "".join(f"- {u['scene']}: no nominal plan ({u['reason']})\n" for u in summary.get("unplanned", []))
    return (report_header("Robustness: plans under model error, open-loop and closed-loop", summary)
            + f"- {summary['worlds']} worlds per cell (a family's shared among its variants 1..."
              f"{summary['variants']}), relative error of masses, frictions and the robot's force as in "
              f"the table, {summary['pose_error'] * 100:g} cm of pose error, worlds seed "
              f"{summary['seed']}, {summary['time_limit']:g} s per plan and re-plan\n"
            + "- execution time: the plan's planning time plus the world's execution (simulated "
              "control, checks, re-planning); ratio: that over the planning time, per world; "
              "medians over the cell's worlds\n\n"
            + markdown_table(["scene", "error", "worlds", "closed loop", "open loop", "re-plans (median)",
                              "re-plans (max)", "re-anchorings (median)", "planning time (s)",
                              "execution time (s)", "ratio"], rows)
            + ("\nFailures:\n\n" + "\n".join(failures) + "\n" if failures else "\nNo failures.\n")
            + (f"\nNot planned:\n\n{unplanned}" if unplanned else ""))


def main():
    args = parse_args()
    if args.report_only:
        summary = json.loads((Path(args.out) / "summary.json").read_text(encoding="utf-8"))
    else:
        summary = run(args)
    publish(report(summary), args.out)


if __name__ == "__main__":
    main()
