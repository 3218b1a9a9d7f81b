"""Planning benchmark of the paper's two scenarios, with and without instantiated knowledge.

Every run is one planning process (planner_backend.bench_run.execute_run: `run_plan` in a fresh
Python process, one seed per run), so runs do not share caches or a warm rule base. Prints, per
scene and configuration, the success rate within the time limit, the median and mean planning
time of all runs (an unsolved run counts with the time limit), the median tree size, knowledge
queries and pushes, then the knowledge speed-up and the targets.

    .venv/bin/python bench/bench_plan.py                       # A and B, 10 seeds, 60 s, 1 at a time
    .venv/bin/python bench/bench_plan.py --runs 20 --workers 2 --json
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from kb.scene_files import load_scene  # noqa: E402
from planner_backend.bench.machine import machine_description  # noqa: E402
from planner_backend.bench.pool import run_specs  # noqa: E402
from planner_backend.bench.run import RunSpec  # noqa: E402

SCENES = ("scenes/scenario-a.yaml", "scenes/scenario-b.yaml")
CONFIGS = ("knowledge", "no-knowledge")
#: scene name -> (success rate of knowledge within the limit, median seconds of knowledge)
TARGETS = {"scenario-a": (0.95, 10.0), "scenario-b": (None, 1.0)}
SPEED_UP_TARGET = 5.0


def summarize(records: list[dict], time_limit: float) -> list[dict]:
    rows = []
    for key in sorted({(r["scene"], r["config"]) for r in records}):
        runs = [r for r in records if (r["scene"], r["config"]) == key]
        solved = [r for r in runs if r["solved"]]
        times = [r["time"] if r["solved"] else time_limit for r in runs]

        def median_of(field):
            values = [r[field] for r in solved if r.get(field) is not None]
            return statistics.median(values) if values else None

        rows.append({"scene": key[0], "config": key[1], "runs": len(runs), "solved": len(solved),
                     "certified": sum(bool(r["certified"]) for r in solved),
                     "success_rate": len(solved) / len(runs),
                     "time_median": statistics.median(times), "time_mean": statistics.fmean(times),
                     "tree_size_median": median_of("tree_size"), "kb_queries_median": median_of("kb_queries"),
                     "pushes_median": median_of("pushes"),
                     "errors": [r["error"] for r in runs if r.get("error")]})
    return rows


def verdicts(rows: list[dict]) -> list[str]:
    """The targets, each as a line saying what was measured and whether it was met."""
    by = {(r["scene"], r["config"]): r for r in rows}
    lines = []
    for scene, (rate, median) in TARGETS.items():
        k = by.get((scene, "knowledge"))
        if k is None:
            continue
        if rate is not None:
            lines.append(f"{scene} knowledge success {k['success_rate']:.0%} (target ≥ {rate:.0%}): "
                         f"{'met' if k['success_rate'] >= rate else 'missed'}")
        lines.append(f"{scene} knowledge median {k['time_median']:.2f} s (target ≤ {median} s): "
                     f"{'met' if k['time_median'] <= median else 'missed'}")
        n = by.get((scene, "no-knowledge"))
        if n is not None:
            speed_up = n["time_median"] / k["time_median"]
            lines.append(f"{scene} speed-up of knowledge {speed_up:.2f}x in median (target ≥ "
                         f"{SPEED_UP_TARGET:g}x): {'met' if speed_up >= SPEED_UP_TARGET else 'missed'}")
    return lines


def table(rows: list[dict]) -> str:
    def cell(v, fmt="{:.2f}"):
        return "-" if v is None else fmt.format(v)

    out = ["| scene | config | solved | certified | success | median s | mean s | tree | kb queries | pushes |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['scene']} | {r['config']} | {r['solved']}/{r['runs']} | {r['certified']} | "
                   f"{r['success_rate']:.0%} | {cell(r['time_median'])} | {cell(r['time_mean'])} | "
                   f"{cell(r['tree_size_median'], '{:g}')} | {cell(r['kb_queries_median'], '{:g}')} | "
                   f"{cell(r['pushes_median'], '{:g}')} |")
    return "\n".join(out)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="*", default=list(SCENES), help="scene files (A and B)")
    parser.add_argument("--runs", type=int, default=10, help="seeds per scene and configuration (10)")
    parser.add_argument("--time-limit", type=float, default=60.0, help="seconds per run (60)")
    parser.add_argument("--seed", type=int, default=1, help="seed of run 0; run i uses seed + i (1)")
    parser.add_argument("--workers", type=int, default=1,
                        help="runs at a time (1: timings are not disturbed by each other)")
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    args = parser.parse_args(argv)

    scenes = [load_scene(ROOT / s if not Path(s).is_absolute() else s).to_dict() for s in args.scenes]
    specs = [RunSpec(scene=doc, config=config, run=i, seed=args.seed + i, time_limit=args.time_limit)
             for doc in scenes for config in CONFIGS for i in range(args.runs)]
    records = run_specs(specs, workers=args.workers,
                        on_record=lambda r: print(f"{r['scene']} {r['config']} seed {r['seed']}: "
                                                  f"{'solved' if r['solved'] else 'unsolved'} "
                                                  f"{r['time'] or 0:.2f} s", file=sys.stderr))
    rows = summarize(records, args.time_limit)
    result = {"machine": machine_description(), "runs": args.runs, "time_limit": args.time_limit,
              "results": rows, "targets": verdicts(rows)}
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(table(rows))
        print()
        print("\n".join(result["targets"]))
        print(f"\nmachine: {result['machine']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
