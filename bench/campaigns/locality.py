"""Campaign 10, locality: the cost of a tree node against the number of bodies in the scene.

    .venv/bin/python bench/campaigns/locality.py [--sizes 10,50,100,400] [--variants 1-3] [--runs 1]
        [--families grid-open,clutter] [--time-limit 60]

The clutter families (planner_backend/bench/clutter_scenes.py) at each size hold about that many bodies
around the same local clutter: the robot meets as many boxes per metre at every size, only the
bodies far from it are more. Every scene is planned `--runs` times per configuration (one run at
a time by default); the table gives per size and configuration the median over the runs of tree
nodes per second of planning (tree size over planning time), its ratio to the smallest size's,
and the runs solved; locality.png draws the curve.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path

from common import campaign_parser, campaign_summary, markdown_table, publish, report_header
from generalization import parse_variants
from planner_backend.bench.scenegen import family_scene

CONFIGS = ["knowledge", "no-knowledge"]


def nodes_per_second(records: list[dict]) -> float | None:
    rates = [r["tree_size"] / r["time"] for r in records if r.get("tree_size") and r.get("time")]
    return statistics.median(rates) if rates else None


def report(summary: dict, records: list[dict], sizes: dict[int, list[str]]) -> str:
    by = {(size, c): [r for r in records if r["scene"] in scenes and r["config"] == c]
          for size, scenes in sizes.items() for c in CONFIGS}
    smallest = min(sizes)
    rows = []
    for size in sizes:
        for c in CONFIGS:
            runs, base = by[(size, c)], nodes_per_second(by[(smallest, c)])
            rate = nodes_per_second(runs)
            rows.append([size, c, f"{sum(r['solved'] for r in runs)}/{len(runs)}", rate,
                         None if rate is None or not base else rate / base,
                         statistics.median(r["time"] for r in runs)])
    return (report_header("Locality: tree nodes per second against the bodies of the scene", summary)
            + f"- families {summary['families']}, {summary['runs']} runs per scene and configuration, "
              f"{summary['time_limit']:g} s limit, {summary['engine']}\n\n"
            + markdown_table(["bodies", "config", "solved", "nodes/s (median)", f"ratio to {smallest}",
                              "median planning time (s)"], rows))


def plot(records: list[dict], sizes: dict[int, list[str]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for c in CONFIGS:
        rates = [nodes_per_second([r for r in records if r["scene"] in scenes and r["config"] == c])
                 for scenes in sizes.values()]
        ax.plot(list(sizes), rates, "o-", label=c)
    ax.set(xscale="log", xlabel="bodies in the scene", ylabel="tree nodes per second (median)",
           xticks=list(sizes), xticklabels=[str(s) for s in sizes], ylim=(0, None))
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main():
    parser = campaign_parser(__doc__.splitlines()[0], runs=1, time_limit=60.0, out="out/campaigns/locality")
    parser.set_defaults(workers=1)
    parser.add_argument("--sizes", default="10,50,100,400", help="bodies per scene (%(default)s)")
    parser.add_argument("--variants", default="1-3", help="variants of each family and size (%(default)s)")
    parser.add_argument("--families", default="grid-open,clutter", help="clutter families (%(default)s)")
    args = parser.parse_args()
    sizes: dict[int, list[str]] = {}
    scenes = []
    for size in (int(s) for s in args.sizes.split(",")):
        docs = [family_scene(f, v, size) for f in args.families.split(",") for v in parse_variants(args.variants)]
        sizes[size] = [d["name"] for d in docs]
        scenes += docs
    summary = campaign_summary(args, scenes, CONFIGS)
    summary.setdefault("families", args.families)
    records = json.loads((Path(args.out) / "runs.json").read_text(encoding="utf-8"))
    plot(records, sizes, Path(args.out) / "locality.png")
    publish(report(summary, records, sizes), args.out)


if __name__ == "__main__":
    main()
