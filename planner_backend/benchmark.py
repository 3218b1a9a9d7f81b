"""The benchmark suite behind `ontoplan bench`: scenes x configurations x runs of `run_plan`.

Every run is its own operating-system process (`python -m planner_backend.benchmark`), with its
own seed, so that a run that crashes, hangs or leaks cannot harm the others: a run that does not
answer within 1.25 x its time limit plus a grace period is killed and, like a crash, recorded as
unsolved (OMPL's Benchmark does the same with its planning threads). Runs are spread over the
machine's cores by a pool that waits on those processes, or over a Dask cluster
(`scheduler="local"` starts a `LocalCluster`; an address connects to a running scheduler).

The results are written as OMPL's benchmark log format (one log per scene, the configurations as
"planners"; the grammar is in OMPL's doc/markdown/benchmark.md) and turned into Planner Arena's
SQLite database by OMPL's own `ompl_benchmark_statistics`, next to a JSON summary (contract
section 3, `bench`) and a plot.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import uuid
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from datetime import datetime
from pathlib import Path
from typing import Callable, Iterable, TextIO

import yaml

from kb.errors import BadInput, OntoplanError, ServiceUnavailable
from kb.limits import check_seed

#: Configuration name -> the keyword arguments of `run_plan` it stands for. "knowledge" is the
#: paper's planner (Algorithm 3), "no-knowledge" its "simple physics-based LTL planner"; the OMPL
#: control planners run with knowledge-aware validity.
CONFIGS = {
    "knowledge": {"planner": "ltl", "knowledge": True},
    "no-knowledge": {"planner": "ltl", "knowledge": False},
    "rrt": {"planner": "rrt", "knowledge": True},
    "kpiece1": {"planner": "kpiece1", "knowledge": True},
    "est": {"planner": "est", "knowledge": True},
}
DEFAULT_CONFIGS = ("knowledge", "no-knowledge")

#: ompl::base::PlannerStatus, in its enum order, as OMPL's logs declare the `status` enum.
PLANNER_STATUS = ("Unknown status", "Invalid start", "Invalid goal", "Unrecognized goal type",
                  "Timeout", "Approximate solution", "Exact solution", "Crash", "Abort",
                  "Infeasible problem")
STATUS_OF_EXIT_CODE = {0: "Exact solution", 1: "Timeout", 2: "Infeasible problem"}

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

DEFAULT_GRACE = 60.0  # seconds a run may take beyond 1.25 x its time limit (start-up, certification)
STDERR_TAIL = 2000  # characters of a failed run's stderr kept in its record


@dataclass(frozen=True)
class RunSpec:
    """One run: everything a worker needs, in plain data (the scene as its document), so that a
    Dask worker on another machine needs no shared files."""

    scene: dict
    config: str
    run: int
    seed: int
    time_limit: float
    memory_limit_mb: float | None = None
    grace: float = DEFAULT_GRACE

    @property
    def scene_name(self) -> str:
        return self.scene["name"]

    @property
    def deadline(self) -> float:
        """Seconds after which the run's process is considered hung and killed."""
        return 1.25 * self.time_limit + self.grace


# --- one run, in a fresh process ----------------------------------------------------------------

#: The run processes this process is waiting for: killed when the campaign is interrupted, since
#: in their own sessions they would not see the terminal's Ctrl-C.
_RUNNING: set[subprocess.Popen] = set()


def execute_run(spec: RunSpec) -> dict:
    """Run `spec` in a fresh Python process and return its run record; never raises for what
    happens inside the run (a crash, a hang, an error are an unsolved record with `error`)."""
    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="ontoplan-run-") as tmp:
        result_path = Path(tmp) / "result.json"
        proc = subprocess.Popen(
            [sys.executable, "-m", "planner_backend.benchmark", str(result_path)],
            stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
            start_new_session=True)  # its own process group: a hung run is killed with its children
        _RUNNING.add(proc)
        try:
            _, stderr = proc.communicate(json.dumps(asdict(spec)), timeout=spec.deadline)
        except subprocess.TimeoutExpired:
            _kill_group(proc)
            proc.communicate()
            return _failed_record(spec, time.monotonic() - started,
                                  f"no answer within {spec.deadline:.0f} s; killed")
        finally:
            _RUNNING.discard(proc)
        wall = time.monotonic() - started
        if proc.returncode != 0 or not result_path.exists():
            return _failed_record(spec, wall, f"exit status {proc.returncode}: "
                                              f"{stderr[-STDERR_TAIL:].strip()}")
        outcome = json.loads(result_path.read_text(encoding="utf-8"))
    return _plan_record(spec, outcome, wall)


def _kill_group(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def _base_record(spec: RunSpec) -> dict:
    return {"scene": spec.scene_name, "config": spec.config, "run": spec.run, "seed": spec.seed}


def _failed_record(spec: RunSpec, wall: float, error: str) -> dict:
    return {**_base_record(spec), "solved": False, "status": "Crash", "time": wall,
            "wall_time": wall, "tree_size": None, "iterations": None, "kb_queries": None,
            "pushes": None, "path_length": None, "certified": False, "memory": None,
            "progress": [], "reason": "crash", "error": error}


def _plan_record(spec: RunSpec, outcome: dict, wall: float) -> dict:
    plan = outcome["plan"]
    solved = bool(plan.get("solved"))
    return {**_base_record(spec), "solved": solved,
            "status": STATUS_OF_EXIT_CODE.get(plan.get("exit_code"), "Unknown status"),
            "time": plan.get("planning_time"), "wall_time": wall,
            "tree_size": plan.get("tree_size"), "iterations": plan.get("iterations"),
            "kb_queries": plan.get("kb_queries"),
            "pushes": plan.get("pushes") if solved else None,
            "path_length": plan.get("path_length") if solved else None,
            "certified": bool(plan.get("certified")), "memory": outcome.get("memory"),
            "progress": outcome.get("progress", []), "reason": plan.get("reason"), "error": None}


def child_main(result_path: str) -> int:
    """The run process: read a RunSpec (JSON) on stdin, plan, write the outcome to result_path."""
    spec = RunSpec(**json.load(sys.stdin))
    if spec.memory_limit_mb is not None:  # OMPL's "MB per run", as a cap on the address space
        limit = int(spec.memory_limit_mb * 1024 * 1024)
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    from kb.scene import scene_from_dict
    from planner_backend.plan import run_plan

    samples: list[tuple[float, int | None]] = []
    plan = run_plan(scene_from_dict(spec.scene, spec.scene_name), seed=spec.seed,
                    time_limit=spec.time_limit,
                    progress=lambda p: samples.append((p.get("elapsed"), p.get("tree_size"))),
                    **CONFIGS[spec.config])
    memory_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: kilobytes
    partial = Path(result_path + ".partial")
    partial.write_text(json.dumps({"plan": plan, "progress": samples, "memory": memory_mb},
                                  default=str), encoding="utf-8")
    partial.rename(result_path)  # a run killed while writing leaves no half result
    return 0


# --- many runs: a local pool or Dask --------------------------------------------------------------


def run_specs(specs: list[RunSpec], *, workers: int | None = None, scheduler: str | None = None,
              on_record: Callable[[dict], None] = lambda record: None) -> list[dict]:
    """Execute every spec, `workers` at a time on this machine, or on Dask when `scheduler` is
    "local" (a LocalCluster of `workers` single-threaded workers) or a scheduler address.
    `on_record` sees every record as it arrives; the records come back in the order of `specs`."""
    workers = workers or os.cpu_count() or 1
    records: list[dict | None] = [None] * len(specs)

    def arrived(index: int, record: dict):
        records[index] = record
        on_record(record)

    if scheduler is None:
        with ThreadPoolExecutor(max_workers=workers) as pool:  # the runs are processes; threads wait
            futures = {pool.submit(execute_run, spec): i for i, spec in enumerate(specs)}
            try:
                for future in as_completed(futures):
                    arrived(futures[future], future.result())
            except BaseException:  # interrupted: no run may outlive the campaign
                for future in futures:
                    future.cancel()
                for proc in list(_RUNNING):
                    _kill_group(proc)
                raise
    else:
        _run_on_dask(specs, workers, scheduler, arrived)
    return records


def _run_on_dask(specs, workers, scheduler, arrived):
    """The runs as Dask tasks. Interrupted, the campaign closes its client (and its LocalCluster);
    runs already started end by their own time limit."""
    from distributed import Client, LocalCluster, as_completed as dask_completed

    if scheduler == "local":
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
    else:
        cluster = None
    try:
        client = Client(cluster) if cluster is not None else Client(scheduler, timeout="10s")
    except (OSError, TimeoutError) as exc:
        if cluster is not None:
            cluster.close()
        raise ServiceUnavailable(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
    try:
        campaign = uuid.uuid4().hex[:12]  # task keys unique on a scheduler shared by campaigns
        futures = client.map(execute_run, specs, pure=False,
                             key=[f"ontoplan-run-{campaign}-{s.scene_name}-{s.config}-{s.run}"
                                  for s in specs])
        index = {f.key: i for i, f in enumerate(futures)}
        for future in dask_completed(futures):
            i = index[future.key]
            try:
                record = future.result()
            except Exception as exc:  # the worker itself died: the run is lost, the campaign is not
                record = _failed_record(specs[i], 0.0, f"Dask worker failed: {exc}")
            arrived(i, record)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


class ProgressDisplay:
    """One line on stderr per finished run: done/total, elapsed, ETA, the last result."""

    def __init__(self, total: int, stream: TextIO | None = sys.stderr):
        self.total, self.stream, self.done = total, stream, 0
        self.started = time.monotonic()

    def __call__(self, record: dict):
        self.done += 1
        if self.stream is None:
            return
        elapsed = time.monotonic() - self.started
        eta = elapsed / self.done * (self.total - self.done)
        if record["error"]:
            last_line = record["error"].strip().splitlines()[-1:] or [""]
            outcome = f"crashed: {last_line[0][:100]}"
        elif record["solved"]:
            outcome = f"solved in {record['time']:.3g} s"
        else:
            outcome = f"{record['status'].lower()} after {record['time']:.3g} s"
        print(f"bench [{self.done}/{self.total}] {_clock(elapsed)} elapsed, ETA {_clock(eta)} | "
              f"{record['scene']} {record['config']} run {record['run']}: {outcome}",
              file=self.stream, flush=True)


def _clock(seconds: float) -> str:
    seconds = int(round(seconds))
    return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"


# --- the OMPL benchmark log, its database, the summary and the plot -----------------------------


def machine_description() -> str:
    """Cores, CPU model and load: what a reader needs to weigh absolute times."""
    model = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    return f"{os.cpu_count()} cores, {model}, load average {load} at start"


def code_version() -> str | None:
    """The project's git commit, marked `+dirty` when the working tree has changes: which code
    produced a set of numbers."""
    from kb.paths import ROOT

    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                               capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None
    return head + ("+dirty" if dirty else "")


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


def benchmark_statistics_command() -> list[str]:
    """OMPL's `ompl_benchmark_statistics` of this interpreter's environment."""
    script = Path(sys.executable).with_name("ompl_benchmark_statistics")
    return [str(script)] if script.exists() else [sys.executable, "-m", "ompl.ompl_benchmark_statistics"]


def build_database(logs: list[Path], db_path: Path) -> Path:
    """Planner Arena's SQLite database from the logs, built by OMPL's own parser."""
    proc = subprocess.run([*benchmark_statistics_command(), "-d", str(db_path), *map(str, logs)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise OntoplanError(f"ompl_benchmark_statistics refused the logs: "
                            f"{(proc.stderr or proc.stdout)[-STDERR_TAIL:]}")
    return db_path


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


def plot(records: list[dict], scenes: list[str], configs: list[str], time_limit: float,
         path: Path) -> Path:
    """Per scene: success rate against time (the fraction of runs solved by then; log time, since
    solutions often come far below the limit), and the distribution of the solved runs'
    planning times, per configuration."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    solved_times = [r["time"] for r in records if r["solved"] and r["time"]]
    earliest = min([time_limit / 1000, *solved_times]) / 2
    fig, axes = plt.subplots(len(scenes), 2, figsize=(11, 3.6 * len(scenes)), squeeze=False)
    for (success_ax, time_ax), scene in zip(axes, scenes):
        box_data, labels = [], []
        for config in configs:
            mine = [r for r in records if r["scene"] == scene and r["config"] == config]
            times = sorted(r["time"] for r in mine if r["solved"])
            if mine:
                steps = [earliest, *times, time_limit]
                rates = [0.0, *((i + 1) / len(mine) for i in range(len(times))), len(times) / len(mine)]
                success_ax.step(steps, rates, where="post", label=config)
            box_data.append(times)
            labels.append(f"{config}\n{len(times)}/{len(mine)} solved")
        success_ax.set(title=f"{scene}: success rate over time", xlabel="planning time (s)",
                       ylabel="fraction of runs solved", xscale="log", xlim=(earliest, time_limit),
                       ylim=(-0.02, 1.02))
        success_ax.legend(loc="lower right")
        time_ax.boxplot(box_data, showmeans=True)
        time_ax.set_xticks(range(1, len(labels) + 1), labels)
        time_ax.set(title=f"{scene}: planning time of solved runs", ylabel="time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


# --- the campaign ---------------------------------------------------------------------------------


def campaign_specs(scenes: list[dict], configs: list[str], runs: int, time_limit: float, seed: int,
                   memory_limit_mb: float | None = None, grace: float = DEFAULT_GRACE) -> list[RunSpec]:
    """Every scene x configuration x run; run i has seed `seed + i` in every configuration (paired
    comparisons), and runs are interleaved so that partial results cover every configuration."""
    return [RunSpec(scene, config, i, seed + i, time_limit, memory_limit_mb, grace)
            for i in range(runs) for scene in scenes for config in configs]


def validate_campaign(scenes: list[dict], configs: list[str], runs: int, time_limit: float,
                      workers: int | None, seed: int = 1) -> None:
    """Refuse a campaign that cannot run, before any run starts."""
    unknown = [c for c in configs if c not in CONFIGS]
    if unknown or not configs:
        raise BadInput(f"unknown configuration {unknown[0]!r} (known: {', '.join(CONFIGS)})"
                       if unknown else "no configuration given", "--configs")
    if len(set(configs)) != len(configs):
        raise BadInput("a configuration is named twice", "--configs")
    if runs < 1:
        raise BadInput(f"expected at least one run, got {runs}", "--runs")
    check_seed(seed, "--seed", runs)
    if not time_limit > 0:
        raise BadInput(f"expected a positive time limit, got {time_limit}", "--time-limit")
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
                 progress_stream: TextIO | None = sys.stderr) -> dict:
    """Benchmark `scenes` (scene documents) and write the logs, database, plot and summary into
    `out_dir`; returns the contract's JSON summary."""
    configs = list(configs)
    validate_campaign(scenes, configs, runs, time_limit, workers, seed)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    machine = machine_description()
    specs = campaign_specs(scenes, configs, runs, time_limit, seed, memory_limit_mb, grace)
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


if __name__ == "__main__":
    sys.exit(child_main(sys.argv[1]))
