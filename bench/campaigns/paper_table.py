"""Campaign 1, the paper's table (Sec. 5): scenarios A and B, with and without knowledge.

    .venv/bin/python bench/campaigns/paper_table.py [--runs 10] [--time-limit 300]

Prints a markdown section with our figures beside the paper's (Intel i7-4500U, 10 runs, 300 s)
and the ratio no-knowledge / knowledge of the mean planning time, which is what survives a
change of machine.
"""

from __future__ import annotations

from common import campaign_parser, campaign_summary, markdown_table, publish, report_header
from kb.paths import SCENES
from kb.scene_files import load_scene

#: (scene, configuration) -> (success rate, mean planning time in s), from the paper's Sec. 5.
PAPER = {("scenario-a", "knowledge"): (0.8, 46.4), ("scenario-a", "no-knowledge"): (0.3, 230.0),
         ("scenario-b", "knowledge"): (1.0, 2.1), ("scenario-b", "no-knowledge"): (1.0, 23.8)}
CONFIGS = ["knowledge", "no-knowledge"]


def report(summary: dict) -> str:
    rows, by_key = [], {(r["scene"], r["config"]): r for r in summary["results"]}
    for (scene, config), (paper_rate, paper_mean) in PAPER.items():
        r = by_key[(scene, config)]
        rows.append([scene, config, f"{r['solved']}/{r['runs']}", f"{r['success_rate']:.0%}",
                     f"{paper_rate:.0%}", r["time_mean"], r["time_median"], paper_mean,
                     r["pushes_median"], r["kb_queries_median"], r["tree_size_median"],
                     r["certified"], r["crashed"]])
    ratios = []
    for scene in ("scenario-a", "scenario-b"):
        ours = [by_key[(scene, c)]["time_mean"] for c in CONFIGS]
        ratio = ours[1] / ours[0] if None not in ours and ours[0] > 0 else None
        ratios.append([scene, ratio, PAPER[(scene, "no-knowledge")][1] / PAPER[(scene, "knowledge")][1]])
    return (report_header("The paper's table: scenarios A and B", summary)
            + f"- {summary['runs']} runs per cell, {summary['time_limit']:g} s limit, seeds "
              f"{summary['seed']}..{summary['seed'] + summary['runs'] - 1}, {summary['engine']}\n\n"
            + markdown_table(["scene", "config", "solved", "success", "paper success",
                              "mean time (s)", "median time (s)", "paper mean (s)",
                              "median push steps", "median kb queries", "median tree size",
                              "certified", "crashed"], rows)
            + "\nMean planning time without knowledge over mean time with knowledge "
              "(solved runs only):\n\n"
            + markdown_table(["scene", "ours", "paper"], ratios))


def main():
    parser = campaign_parser(__doc__.splitlines()[0], runs=10, time_limit=300.0,
                             out="out/campaigns/paper-table")
    args = parser.parse_args()
    scenes = [load_scene(SCENES / f"{name}.yaml").to_dict() for name in ("scenario-a", "scenario-b")]
    summary = campaign_summary(args, scenes, CONFIGS)
    publish(report(summary), args.out)


if __name__ == "__main__":
    main()
