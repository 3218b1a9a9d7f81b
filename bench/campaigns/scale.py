"""Campaign 4, scale: generated scenes with 4, 8 and 16 blocked rooms, time and success against size.

    .venv/bin/python bench/campaigns/scale.py [--rooms 4,8,16] [--runs 5] [--time-limit 300]

Every room adds a box to push and a step to the task (planner_backend.scenegen), so the planner
needs N pushes in order; the table and scale.png show how success and time grow with N.
"""

from __future__ import annotations

from pathlib import Path

from common import campaign_parser, campaign_summary, markdown_table, publish, report_header
from planner_backend.scenegen import parse_generate, rooms_scene, write_scene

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
    parser.add_argument("--rooms", default="4,8,16", help="room counts (%(default)s)")
    args = parser.parse_args()
    rooms = [n for _, n, _ in parse_generate(f"rooms={args.rooms}")]
    scenes = [rooms_scene(n) for n in rooms]
    if not args.report_only:
        for doc in scenes:
            write_scene(doc, Path(args.out) / "scenes" / f"{doc['name']}.yaml")
    summary = campaign_summary(args, scenes, CONFIGS)
    plot(summary, rooms, Path(args.out) / "scale.png")
    publish(report(summary, rooms), args.out)


if __name__ == "__main__":
    main()
