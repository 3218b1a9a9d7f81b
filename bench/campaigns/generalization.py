"""Campaign 8, generalization: the families of generated pushing problems, with and without knowledge.

    .venv/bin/python bench/campaigns/generalization.py [--variants 1-4] [--runs 5] [--time-limit 60]

Every family of planner_backend/bench/scenegen.py (ALL_FAMILIES: the pushing problems and clutter, each
clutter scene of the size its variant draws) contributes one scene per variant (the
variant is the generator's seed: `--variants 101-104` runs four scenes nobody has looked at),
and scenarios A and B run beside them. Every scene is planned `--runs` times per configuration
(run i with seed `--seed` + i in both), one run at a time by default. The report gives per
family the runs solved and certified, the median planning times, the ratio of the medians
(no-knowledge over knowledge) and the geometric mean of its scenes' ratios, then per scene, and
the geometric mean over all generated scenes; a run that found no plan counts as the time limit.
"""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

from common import campaign_parser, campaign_summary, markdown_table, publish, report_header
from kb.paths import SCENES
from kb.scene_files import load_scene
from planner_backend.bench.scenegen import ALL_FAMILIES, family_scene

CONFIGS = ["knowledge", "no-knowledge"]
PAPER_SCENES = ("scenario-a", "scenario-b")


def parse_variants(text: str) -> list[int]:
    """`1-4` or `1,5,9` (or a mix): the variants, in order."""
    variants = []
    for part in text.split(","):
        low, _, high = part.partition("-")
        variants += list(range(int(low), int(high or low) + 1))
    return variants


def _times(records: list[dict], limit: float) -> list[float]:
    """Planning times with every run that found no plan counted as the time limit."""
    return [r["time"] if r["solved"] else limit for r in records]


def _ratio(records: dict, limit: float) -> float:
    knowledge, without = (statistics.median(_times(records[c], limit)) for c in CONFIGS)
    return without / knowledge


def _geometric_mean(values: list[float]) -> float:
    return math.exp(statistics.fmean(math.log(v) for v in values))


def report(summary: dict, records: list[dict], families: dict[str, list[str]]) -> str:
    limit = summary["time_limit"]
    by_scene: dict[str, dict[str, list[dict]]] = {}
    for r in records:
        by_scene.setdefault(r["scene"], {c: [] for c in CONFIGS})[r["config"]].append(r)

    def row(label, scenes):
        runs = {c: [r for s in scenes for r in by_scene[s][c]] for c in CONFIGS}
        cells = [label, len(scenes)]
        for c in CONFIGS:
            solved = [r for r in runs[c] if r["solved"]]
            cells += [f"{len(solved)}/{len(runs[c])}", sum(1 for r in solved if r["certified"]),
                      statistics.median(_times(runs[c], limit))]
        cells += [_ratio(runs, limit), _geometric_mean([_ratio(by_scene[s], limit) for s in scenes])]
        return cells

    family_rows = [row(family, scenes) for family, scenes in families.items()]
    generated = [s for scenes in families.values() for s in scenes]
    family_rows.append(row("all generated", generated))
    paper_rows = [row(s, [s]) for s in PAPER_SCENES if s in by_scene]
    scene_rows = []
    for scene in generated:
        cells = [scene]
        for c in CONFIGS:
            times = _times(by_scene[scene][c], limit)
            cells += [f"{sum(r['solved'] for r in by_scene[scene][c])}/{len(times)}", statistics.median(times)]
        scene_rows.append(cells + [_ratio(by_scene[scene], limit)])
    headers = ["family", "scenes", "solved (knowledge)", "certified", "median (s)", "solved (without)",
               "certified", "median (s)", "ratio of medians", "geometric mean of scene ratios"]
    return (report_header("Generalization: generated families, with and without knowledge", summary)
            + f"- {summary['runs']} runs per scene and configuration, seeds {summary['seed']}.."
              f"{summary['seed'] + summary['runs'] - 1}, {limit:g} s limit (unsolved counted as "
              f"{limit:g} s), {summary['engine']}\n\n"
            + markdown_table(headers, family_rows)
            + ("\nThe paper's scenarios, in the same run:\n\n"
               + markdown_table(["scene"] + headers[1:], paper_rows) if paper_rows else "")
            + "\nPer scene (median over the runs, s):\n\n"
            + markdown_table(["scene", "solved (knowledge)", "median", "solved (without)", "median",
                              "ratio"], scene_rows))


def main():
    parser = campaign_parser(__doc__.splitlines()[0], runs=5, time_limit=60.0,
                             out="out/campaigns/generalization")
    parser.set_defaults(workers=1)
    parser.add_argument("--variants", default="1-4", help="variants of every family (%(default)s)")
    parser.add_argument("--families", default=",".join(ALL_FAMILIES), help="families (%(default)s)")
    parser.add_argument("--no-paper-scenes", action="store_true", help="leave out scenarios A and B")
    args = parser.parse_args()
    variants = parse_variants(args.variants)
    families = {f: [f"{f}-{v}" for v in variants] for f in args.families.split(",")}
    scenes = [family_scene(f, v) for f in families for v in variants]
    if not args.no_paper_scenes:
        scenes += [load_scene(SCENES / f"{name}.yaml").to_dict() for name in PAPER_SCENES]
    summary = campaign_summary(args, scenes, CONFIGS)
    records = json.loads((Path(args.out) / "runs.json").read_text(encoding="utf-8"))
    publish(report(summary, records, families), args.out)


if __name__ == "__main__":
    main()
