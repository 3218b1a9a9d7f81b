"""A scene's benchmark runs in OMPL's benchmark log format: what Benchmark::saveResultsToStream
writes and OMPL's `ompl_benchmark_statistics` reads (the grammar is in OMPL's
doc/markdown/benchmark.md), the configurations as its "planners"."""

from __future__ import annotations

import socket
from datetime import datetime
from typing import Iterable

import yaml

from planner_backend.bench.run import CONFIGS

#: ompl::base::PlannerStatus, in its enum order, as OMPL's logs declare the `status` enum.
PLANNER_STATUS = ("Unknown status", "Invalid start", "Invalid goal", "Unrecognized goal type",
                  "Timeout", "Approximate solution", "Exact solution", "Crash", "Abort",
                  "Infeasible problem")

#: Run properties of the log: (OMPL property name and type, key of a run record). Where OMPL
#: has a name for the quantity (time, memory, solution length, graph states) it is used, so
#: that Planner Arena's default plots show it.
RUN_PROPERTIES = (
    ("time REAL", "time"),
    ("solved BOOLEAN", "solved"),
    ("status ENUM", "status"),
    ("memory REAL", "memory"),
    ("solution length REAL", "path_length"),
    ("graph states INTEGER", "tree_size"),
    ("iterations INTEGER", "iterations"),
    ("kb queries INTEGER", "kb_queries"),
    ("pushes INTEGER", "pushes"),
    ("certified BOOLEAN", "certified"),
    ("seed INTEGER", "seed"),
    ("wall time REAL", "wall_time"),
)
#: Progress properties: (time, tree size) samples from `run_plan`'s progress callback.
PROGRESS_PROPERTIES = ("time REAL", "graph states INTEGER")


def _log_value(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(int(value))
    return repr(value) if isinstance(value, float) else str(value)


def format_log(scene: dict, records: list[dict], *, configs: Iterable[str], time_limit: float,
               runs: int, seed: int, started_at: datetime, total_time: float, machine: str,
               memory_limit_mb: float | None = None) -> str:
    """One scene's experiment in OMPL's benchmark log format (what Benchmark::saveResultsToStream
    writes and ompl_benchmark_statistics reads); configurations are its planners."""
    from kb.version import __version__

    bodies = scene.get("bodies", [])
    experiment_properties = [f"bodies INTEGER = {len(bodies)}",
                             f"movable_bodies INTEGER = {sum(1 for b in bodies if b['movable'])}",
                             f"regions INTEGER = {len(scene['regions'])}"]
    setup = yaml.safe_dump(scene, sort_keys=False, default_flow_style=None).rstrip("\n")
    lines = [f"ontoplan version {__version__}",
             f"Experiment {scene['name']}",
             f"{len(experiment_properties)} experiment properties", *experiment_properties,
             f"Running on {socket.gethostname() or 'UNKNOWN'}",
             f"Starting at {started_at.isoformat(timespec='seconds')}",
             "<<<|", setup, "|>>>",
             "<<<|", machine, "|>>>",
             f"{seed} is the random seed",
             f"{float(time_limit)!r} seconds per run",
             f"{float(memory_limit_mb or 0.0)!r} MB per run",
             f"{runs} runs per planner",
             f"{total_time!r} seconds spent to collect the data",
             "1 enum type",
             "|".join(("status",) + PLANNER_STATUS)]
    configs = list(configs)
    lines.append(f"{len(configs)} planners")
    for config in configs:
        mine = sorted((r for r in records if r["config"] == config), key=lambda r: r["run"])
        settings = CONFIGS[config]
        lines += [config, f"{len(settings)} common properties",
                  *(f"{k} = {_log_value(v)}" for k, v in sorted(settings.items())),
                  f"{len(RUN_PROPERTIES)} properties for each run",
                  *(name for name, _ in RUN_PROPERTIES),
                  f"{len(mine)} runs",
                  *("".join(f"{_log_value(_run_value(r, key))}; " for _, key in RUN_PROPERTIES)
                    for r in mine),
                  f"{len(PROGRESS_PROPERTIES)} progress properties for each run",
                  *PROGRESS_PROPERTIES,
                  f"{len(mine)} runs",
                  *("".join(f"{_log_value(t)},{_log_value(n)},;" for t, n in _distinct(r["progress"]))
                    for r in mine),
                  "."]
    return "\n".join(lines) + "\n"


def _run_value(record: dict, key: str):
    """A record's value as the log stores it: the status as its index in the status enum."""
    return PLANNER_STATUS.index(record[key]) if key == "status" else record[key]


def _distinct(samples):
    """Progress samples with distinct times (the database keys them by run and time)."""
    seen = set()
    for t, n in samples:
        if t is not None and t not in seen:
            seen.add(t)
            yield float(t), n

