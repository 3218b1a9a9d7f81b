"""Campaign 4, scale: time and success against the size of the problem, with and without knowledge.

    .venv/bin/python bench/campaigns/scale.py [--rooms 4,8,16] [--runs 5] [--time-limit 300]
    .venv/bin/python bench/campaigns/scale.py --rooms none --clutter grid-tight,grid-open,clutter,aisle \\
        --sizes 100,400 --variants 1-5 --time-limit 60

Rooms: every room adds a box to push and a step to the task (planner_backend.bench.scenegen), so the
planner needs N pushes in order; the table and scale.png show how success and time grow with N.
Clutter (planner_backend/bench/clutter_scenes.py): each family's variants at each size (about that many
bodies), planned `--runs` times per configuration (run i with seed `--seed` + i); the table gives
per family and size the runs solved and certified, the median planning time (an unsolved run
counts as the time limit) and the ratio of the medians, without knowledge over with.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path

from common import campaign_parser, campaign_summary, markdown_table, publish, report_header
from generalization import parse_variants
from planner_backend.bench.scenegen import CLUTTER_FAMILIES, family_scene, parse_generate, rooms_scene, write_scene

CONFIGS = ["knowledge", "no-knowledge"]


def report(summary: dict, rooms: list[int]) -> str:
    results = {(r["scene"], r["config"]): r for r in summary["results"]}
    rows = []
    for n in rooms:
        for config in CONFIGS:
            r = results[(f"rooms-{n}", config)]
            rows.append([n, config, f"{r['solved']}/{r['runs']}", f"{r['success_rate']:.0%}",
                         r["time_median"], r["time_mean"], r["pushes_median"], r["tree_size_median"],
                         r["crashed"]])
    return (report_header(f"Scale: {', '.join(map(str, rooms))} blocked rooms", summary)
            + f"- {summary['runs']} runs per cell, {summary['time_limit']:g} s limit, {summary['engine']}\n\n"
            + markdown_table(["rooms", "config", "solved", "success", "median time (s)",
                              "mean time (s)", "median push steps", "median tree size", "crashed"], rows))


def clutter_report(summary: dict, records: list[dict], cells: dict[tuple[str, int], list[str]]) -> str:
    limit = summary["time_limit"]
    by_scene: dict[str, dict[str, list[dict]]] = {}
    for r in records:
        by_scene.setdefault(r["scene"], {c: [] for c in CONFIGS})[r["config"]].append(r)
    rows = []
    for (family, size), scenes in cells.items():
        runs = {c: [r for s in scenes for r in by_scene[s][c]] for c in CONFIGS}
        cells_row = [family, size]
        medians = []
        for c in CONFIGS:
            solved = [r for r in runs[c] if r["solved"]]
            times = [r["time"] if r["solved"] else limit for r in runs[c]]
            medians.append(statistics.median(times))
            cells_row += [f"{len(solved)}/{len(runs[c])}", sum(1 for r in solved if r["certified"]),
                          medians[-1], statistics.median(r["tree_size"] or 0 for r in runs[c])]
        rows.append(cells_row + [medians[1] / medians[0]])
    return (report_header("Scale: clutter families by size, with and without knowledge", summary)
            + f"- {summary['runs']} runs per scene and configuration, seeds {summary['seed']}.."
              f"{summary['seed'] + summary['runs'] - 1}, {limit:g} s limit (unsolved counted as "
              f"{limit:g} s), {summary['engine']}\n\n"
            + markdown_table(["family", "bodies", "solved (knowledge)", "certified", "median (s)",
                              "median tree", "solved (without)", "certified", "median (s)", "median tree",
                              "ratio of medians"], rows))


def plot(summary: dict, rooms: list[int], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    results = {(r["scene"], r["config"]): r for r in summary["results"]}
    fig, (rate_ax, time_ax) = plt.subplots(1, 2, figsize=(10, 3.8))
    for config in CONFIGS:
        cells = [results[(f"rooms-{n}", config)] for n in rooms]
        rate_ax.plot(rooms, [c["success_rate"] for c in cells], "o-", label=config)
        solved = [(n, c["time_median"]) for n, c in zip(rooms, cells) if c["time_median"] is not None]
        time_ax.plot([n for n, _ in solved], [t for _, t in solved], "o-", label=config)
    rate_ax.set(xlabel="rooms", ylabel="success rate", ylim=(-0.02, 1.02), xticks=rooms,
                title=f"success within {summary['time_limit']:g} s")
    time_ax.set(xlabel="rooms", ylabel="median planning time of solved runs (s)", xticks=rooms,
                title="planning time")
    for ax in (rate_ax, time_ax):
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main():
    parser = campaign_parser(__doc__.splitlines()[0], runs=5, time_limit=300.0, out="out/campaigns/scale")
    parser.add_argument("--rooms", default="4,8,16", help="room counts, or none (%(default)s)")
    parser.add_argument("--clutter", default="", metavar="FAMILIES",
                        help=f"clutter families ({', '.join(CLUTTER_FAMILIES)}), comma-separated (none)")
    parser.add_argument("--sizes", default="36,100,400", help="bodies of the clutter scenes (%(default)s)")
    parser.add_argument("--variants", default="1-5", help="variants of each clutter family and size (%(default)s)")
    args = parser.parse_args()
    rooms = [] if args.rooms == "none" else [n for _, n, _ in parse_generate(f"rooms={args.rooms}")]
    scenes = [rooms_scene(n) for n in rooms]
    cells: dict[tuple[str, int], list[str]] = {}
    for family in filter(None, args.clutter.split(",")):
        for size in (int(s) for s in args.sizes.split(",")):
            docs = [family_scene(family, v, size) for v in parse_variants(args.variants)]
            cells[(family, size)] = [doc["name"] for doc in docs]
            scenes += docs
    if not args.report_only:
        for doc in scenes:
            write_scene(doc, Path(args.out) / "scenes" / f"{doc['name']}.yaml")
    summary = campaign_summary(args, scenes, CONFIGS)
    reports = []
    if rooms:
        plot(summary, rooms, Path(args.out) / "scale.png")
        reports.append(report(summary, rooms))
    if cells:
        records = json.loads((Path(args.out) / "runs.json").read_text(encoding="utf-8"))
        reports.append(clutter_report(summary, records, cells))
    publish("\n".join(reports), args.out)


if __name__ == "__main__":
    main()
