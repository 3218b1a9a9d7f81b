"""The benchmark campaign behind `ontoplan bench`: scenes x configurations x runs of `run_plan`.

Each run is a process of its own (planner_backend.bench.run), spread over the machine's cores or
a Dask cluster (bench_pool), its progress on the terminal (bench_progress). The results are
written as OMPL's benchmark log format (ompl_benchmark_log, one log per scene) and turned into
Planner Arena's SQLite database (planner_arena), next to a JSON summary (docs/CONTRACT.md, section 3,
`bench`), the records of every run and a plot (bench_plot)."""

from __future__ import annotations

import json
import os
import statistics
import sys
import time
from datetime import datetime
from pathlib import Path
from typing import Iterable, TextIO

from kb.errors import BadInput, LimitExceeded
from kb.limits import MAX_RUNS, check_seed
from planner_backend.bench.machine import code_version, machine_description
from planner_backend.bench.plot import plot
from planner_backend.bench.pool import run_specs
from planner_backend.bench.progress import ProgressDisplay
from planner_backend.bench.run import CONFIGS, DEFAULT_GRACE, RunSpec
from planner_backend.bench.ompl_log import format_log
from planner_backend.bench.planner_arena import build_database

DEFAULT_CONFIGS = ("knowledge", "no-knowledge")


def _median(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def summarize(records: list[dict], scenes: list[str], configs: list[str]) -> list[dict]:
    """The contract's `results`: one entry per scene and configuration. Times, pushes and path
    lengths are over the solved runs (null when none solved)."""
    results = []
    for scene in scenes:
        for config in configs:
            mine = [r for r in records if r["scene"] == scene and r["config"] == config]
            solved = [r for r in mine if r["solved"]]
            times = [r["time"] for r in solved]
            results.append({
                "scene": scene, "config": config, "runs": len(mine), "solved": len(solved),
                "success_rate": len(solved) / len(mine) if mine else 0.0,
                "time_median": _median(times),
                "time_mean": statistics.fmean(times) if times else None,
                "pushes_median": _median(r["pushes"] for r in solved),
                "path_length_median": _median(r["path_length"] for r in solved),
                "tree_size_median": _median(r["tree_size"] for r in mine),
                "kb_queries_median": _median(r["kb_queries"] for r in mine),
                "certified": sum(1 for r in solved if r["certified"]),
                "crashed": sum(1 for r in mine if r["error"]),
            })
    return results


def campaign_specs(scenes: list[dict], configs: list[str], runs: int, time_limit: float, seed: int,
                   memory_limit_mb: float | None = None, grace: float = DEFAULT_GRACE,
                   kb_url: str | None = None) -> list[RunSpec]:
    """Every scene x configuration x run; run i has seed `seed + i` in every configuration (paired
    comparisons), and runs are interleaved so that partial results cover every configuration."""
    return [RunSpec(scene, config, i, seed + i, time_limit, memory_limit_mb, grace, kb_url)
            for i in range(runs) for scene in scenes for config in configs]


#: The largest --memory-limit, in MB (a run's address-space limit in bytes is a C long), and the
#: largest --time-limit and --grace, in seconds (a run's deadline, 1.25 x the one plus the other,
#: is a timeout of the operating system's).
MAX_MEMORY_LIMIT_MB = 1e9
MAX_SECONDS = 1e6


def validate_campaign(scenes: list[dict], configs: list[str], runs: int, time_limit: float,
                      workers: int | None, seed: int = 1, *, grace: float = DEFAULT_GRACE,
                      memory_limit_mb: float | None = None) -> None:
    """Refuse a campaign that cannot run, before any run starts."""
    unknown = [c for c in configs if c not in CONFIGS]
    if unknown or not configs:
        raise BadInput(f"unknown configuration {unknown[0]!r} (known: {', '.join(CONFIGS)})"
                       if unknown else "no configuration given", "--configs")
    if len(set(configs)) != len(configs):
        raise BadInput("a configuration is named twice", "--configs")
    if runs < 1:
        raise BadInput(f"expected at least one run, got {runs}", "--runs")
    if runs > MAX_RUNS:
        raise LimitExceeded(f"{runs} runs, more than the {MAX_RUNS} allowed", "--runs", limit=MAX_RUNS)
    check_seed(seed, "--seed", runs)
    if not 0 < time_limit <= MAX_SECONDS:  # a run's deadline is counted from both
        raise BadInput(f"expected a positive time limit of at most {MAX_SECONDS:g} s, got {time_limit}",
                       "--time-limit")
    if not 0 <= grace <= MAX_SECONDS:
        raise BadInput(f"expected a grace period of 0 to {MAX_SECONDS:g} s, got {grace}", "--grace")
    if memory_limit_mb is not None and not 0 < memory_limit_mb <= MAX_MEMORY_LIMIT_MB:
        raise BadInput(f"expected megabytes in (0, {MAX_MEMORY_LIMIT_MB:g}], got {memory_limit_mb}",
                       "--memory-limit")
    if workers is not None and workers < 1:
        raise BadInput(f"expected at least one worker, got {workers}", "--workers")
    if not scenes:
        raise BadInput("no scene given", "SCENE")
    names = [s["name"] for s in scenes]
    for i, scene in enumerate(scenes):
        if not scene.get("formula"):
            raise BadInput(f"scene {scene['name']!r} has no formula (the task to plan)", f"SCENE[{i}]")
        if scene["name"] in names[:i]:
            raise BadInput(f"scene name {scene['name']!r} given twice", f"SCENE[{i}]")


def run_campaign(scenes: list[dict], *, configs: Iterable[str] = DEFAULT_CONFIGS, runs: int = 10,
                 time_limit: float = 60.0, out_dir: str | Path = "out/bench",
                 workers: int | None = None, scheduler: str | None = None, seed: int = 1,
                 memory_limit_mb: float | None = None, grace: float = DEFAULT_GRACE,
                 kb_url: str | None = None, progress_stream: TextIO | None = sys.stderr) -> dict:
    """Benchmark `scenes` (scene documents) and write the logs, database, plot and summary into
    `out_dir`; returns the contract's JSON summary. With `kb_url` every run asks the knowledge
    service there instead of its own rule base."""
    configs = list(configs)
    validate_campaign(scenes, configs, runs, time_limit, workers, seed)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    machine = machine_description()
    specs = campaign_specs(scenes, configs, runs, time_limit, seed, memory_limit_mb, grace, kb_url)
    started_at, started = datetime.now().astimezone(), time.monotonic()
    records = run_specs(specs, workers=workers, scheduler=scheduler,
                        on_record=ProgressDisplay(len(specs), progress_stream))
    total_time = time.monotonic() - started
    logs = []
    for scene in scenes:
        log = out / f"{scene['name']}.log"
        log.write_text(format_log(scene, [r for r in records if r["scene"] == scene["name"]],
                                  configs=configs, time_limit=time_limit, runs=runs, seed=seed,
                                  started_at=started_at, total_time=total_time, machine=machine,
                                  memory_limit_mb=memory_limit_mb), encoding="utf-8")
        logs.append(log)
    names = [s["name"] for s in scenes]
    db = build_database(logs, out / "benchmark.db")
    picture = plot(records, names, configs, time_limit, out / "benchmark.png")
    engine = (f"process pool ({workers or os.cpu_count()} workers)" if scheduler is None
              else f"dask ({'LocalCluster' if scheduler == 'local' else scheduler})")
    summary = {"machine": machine, "date": started_at.isoformat(timespec="seconds"),
               "code": code_version(),
               "engine": engine, "runs": runs, "time_limit": time_limit, "seed": seed,
               "total_time": total_time, "results": summarize(records, names, configs),
               "log": str(logs[0]), "logs": [str(p) for p in logs], "db": str(db),
               "plot": str(picture), "records": str(out / "runs.json")}
    (out / "runs.json").write_text(json.dumps(records, indent=1), encoding="utf-8")
    (out / "summary.json").write_text(json.dumps(summary, indent=2), encoding="utf-8")
    return summary

