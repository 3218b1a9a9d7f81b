"""What the campaigns share: their command-line options and the report they print (date, machine,
the command that re-runs it), so that every table of BENCHMARKS.md says where it came from."""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from datetime import datetime
from pathlib import Path

from kb.paths import ROOT
from planner_backend.bench.campaign import code_version, machine_description, run_campaign


def campaign_parser(description: str, *, runs: int, time_limit: float, out: str) -> argparse.ArgumentParser:
    """Options of a planning campaign, with its own defaults."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--runs", type=int, default=runs, help="runs per scene and configuration (%(default)s)")
    parser.add_argument("--time-limit", type=float, default=time_limit, help="seconds per run (%(default)s)")
    parser.add_argument("--workers", type=int, default=None, help="runs at a time (default: cores)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS|local", help="run on Dask")
    parser.add_argument("--out", default=out, help="output directory (%(default)s)")
    parser.add_argument("--report-only", action="store_true",
                        help="print the report of the last campaign in --out again, without running")
    return parser


def campaign_summary(args, scenes: list[dict], configs: list[str]) -> dict:
    """Run the campaign for the parsed options, or, with --report-only, read its last summary."""
    if args.report_only:
        return json.loads((Path(args.out) / "summary.json").read_text(encoding="utf-8"))
    return run_campaign(scenes, configs=configs, runs=args.runs, time_limit=args.time_limit,
                        workers=args.workers, scheduler=args.scheduler, out_dir=args.out)


def report_header(title: str, summary: dict | None = None) -> str:
    """Title, date, machine and the code's commit (as a campaign's summary recorded them at its
    start, or now) and the exact command of this campaign, as markdown."""
    summary = summary or {"machine": machine_description(), "code": code_version(),
                          "date": datetime.now().astimezone().isoformat(timespec="minutes")}
    script = Path(sys.argv[0]).resolve()
    if script.is_relative_to(ROOT):
        script = script.relative_to(ROOT)
    options = [a for a in sys.argv[1:] if a != "--report-only"]
    command = " ".join(shlex.quote(a) for a in [".venv/bin/python", script.as_posix(), *options])
    return (f"### {title}\n\n"
            f"- date: {summary['date']}\n"
            f"- machine: {summary['machine']}\n"
            f"- code: {summary['code'] or 'unknown'}\n"
            f"- command: `{command}`\n")


def markdown_table(headers: list[str], rows: list[list]) -> str:
    def cell(v):
        if v is None:
            return "–"
        if isinstance(v, float):
            return f"{v:.3g}" if abs(v) < 1000 else f"{v:.0f}"
        return str(v)

    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def publish(report: str, out: str | Path, name: str = "report.md") -> None:
    """Print the report and keep it beside the campaign's data."""
    path = Path(out) / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(report, encoding="utf-8")
    print(report)
    print(f"(written to {path})", file=sys.stderr)
