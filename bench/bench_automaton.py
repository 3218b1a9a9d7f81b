"""Construction time of the progression automaton against formula size (medians over N builds).

    .venv/bin/python bench/bench_automaton.py [--runs 7] [--sizes 2,4,6,8,10,12] [--json]

Three task shapes of the paper over n propositions p1..pn, every region a letter:
sequence `F (p1 & F (p2 & ... F pn))` (n+1 states), coverage `F p1 & ... & F pn` (2^n states)
and disjunction `F p1 | ... | F pn` (2 states). Each build starts from nothing (no cache is
shared between builds); the time covers progression, minimisation and numbering.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_kb import machine  # noqa: E402
from planner_backend.search.automaton import build_automaton  # noqa: E402


def chain(op: str, operands: list[tuple]) -> tuple:
    result = operands[0]
    for operand in operands[1:]:
        result = (op, result, operand)
    return result


def sequence(props: list[str]) -> tuple:
    formula = ("eventually", ("prop", props[-1]))
    for p in reversed(props[:-1]):
        formula = ("eventually", ("and", ("prop", p), formula))
    return formula


SHAPES = {
    "sequence": sequence,
    "coverage": lambda props: chain("and", [("eventually", ("prop", p)) for p in props]),
    "disjunction": lambda props: chain("or", [("eventually", ("prop", p)) for p in props]),
}


def measure(formula: tuple, letters: list[str], runs: int) -> dict:
    """Median wall-clock and CPU time of `runs` builds, in milliseconds, and the state count."""
    wall, cpu = [], []
    for _ in range(runs):
        start, start_cpu = time.perf_counter(), time.process_time()
        automaton = build_automaton(formula, letters)
        cpu.append((time.process_time() - start_cpu) * 1000.0)
        wall.append((time.perf_counter() - start) * 1000.0)
    return {"states": automaton.num_states, "median_ms": statistics.median(wall),
            "cpu_median_ms": statistics.median(cpu), "runs": runs}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--sizes", default="2,4,6,8,10,12")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    results = []
    for shape, make in SHAPES.items():
        for n in (int(size) for size in args.sizes.split(",")):
            props = [f"p{i}" for i in range(1, n + 1)]
            results.append({"shape": shape, "propositions": n,
                            **measure(make(props), props, args.runs)})
    if args.json:
        print(json.dumps({"machine": machine(), "results": results}))
        return 0
    print(f"# {machine()}")
    print("| shape | n | states | median | CPU median |")
    print("|---|---|---|---|---|")
    for r in results:
        print(f"| {r['shape']} | {r['propositions']} | {r['states']} | {r['median_ms']:.2f} ms "
              f"| {r['cpu_median_ms']:.2f} ms |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
