"""Campaign 3, automaton construction against formula size: bench/bench_automaton.py's
measurement (sequence, coverage and disjunction tasks over n propositions) as a table and a plot.

    .venv/bin/python bench/campaigns/automaton.py [--sizes 2,4,6,8,10,12] [--runs 7]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from common import markdown_table, publish, report_header

BENCH_AUTOMATON = Path(__file__).resolve().parent.parent / "bench_automaton.py"


def plot(results: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for shape in dict.fromkeys(r["shape"] for r in results):
        mine = [r for r in results if r["shape"] == shape]
        ax.plot([r["propositions"] for r in mine], [r["median_ms"] for r in mine], "o-", label=shape)
    ax.set(xlabel="propositions n", ylabel="median construction time (ms)", yscale="log",
           title="automaton construction")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="2,4,6,8,10,12", help="proposition counts (%(default)s)")
    parser.add_argument("--runs", type=int, default=7, help="builds per cell (%(default)s)")
    parser.add_argument("--out", default="out/campaigns/automaton", help="output directory")
    args = parser.parse_args()
    measured = json.loads(subprocess.run(
        [sys.executable, str(BENCH_AUTOMATON), "--json", "--sizes", args.sizes, "--runs", str(args.runs)],
        check=True, capture_output=True, text=True).stdout)
    results = measured["results"]
    Path(args.out).mkdir(parents=True, exist_ok=True)
    plot(results, Path(args.out) / "automaton.png")
    rows = [[r["shape"], r["propositions"], r["states"], r["median_ms"], r["cpu_median_ms"]]
            for r in results]
    publish(report_header("Automaton construction against formula size")
            + f"- {args.runs} builds per cell, each from nothing; sequence `F (p1 & F (p2 & ... F pn))`, "
              f"coverage `F p1 & ... & F pn`, disjunction `F p1 | ... | F pn`\n\n"
            + markdown_table(["shape", "n", "states", "median (ms)", "CPU median (ms)"], rows), args.out)


if __name__ == "__main__":
    main()
