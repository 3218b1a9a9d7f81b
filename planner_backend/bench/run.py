"""One benchmark run in an operating-system process of its own, watched.

`execute_run(spec)` runs `python -m planner_backend.bench.run` with the RunSpec on its stdin, so
that a run that crashes, hangs or leaks cannot harm the others: a run that does not answer
within 1.25 x its time limit plus a grace period is killed with its process group and, like a
crash, recorded as unsolved (OMPL's Benchmark does the same with its planning threads). The
record of a run is what the campaign summarizes and the OMPL log holds.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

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

#: run_plan's exit code -> the ompl::base::PlannerStatus (ompl_benchmark_log.PLANNER_STATUS) a record names.
STATUS_OF_EXIT_CODE = {0: "Exact solution", 1: "Timeout", 2: "Infeasible problem"}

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
    kb_url: str | None = None  # the knowledge service to ask (None: the run's own rule base)

    @property
    def scene_name(self) -> str:
        return self.scene["name"]

    @property
    def deadline(self) -> float:
        """Seconds after which the run's process is considered hung and killed."""
        return 1.25 * self.time_limit + self.grace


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
            [sys.executable, "-m", "planner_backend.bench.run", str(result_path)],
            stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
            start_new_session=True)  # its own process group: a hung run is killed with its children
        _RUNNING.add(proc)
        try:
            _, stderr = proc.communicate(json.dumps(asdict(spec)), timeout=spec.deadline)
        except subprocess.TimeoutExpired:
            _kill_group(proc)
            proc.communicate()
            return failed_record(spec, time.monotonic() - started,
                                 f"no answer within {spec.deadline:.0f} s; killed")
        finally:
            _RUNNING.discard(proc)
        wall = time.monotonic() - started
        if proc.returncode != 0 or not result_path.exists():
            return failed_record(spec, wall, f"exit status {proc.returncode}: "
                                             f"{stderr[-STDERR_TAIL:].strip()}")
        outcome = json.loads(result_path.read_text(encoding="utf-8"))
    return _plan_record(spec, outcome, wall)


def kill_running() -> None:
    """Kill every run process this process is waiting for (a campaign interrupted)."""
    for proc in list(_RUNNING):
        _kill_group(proc)


def _kill_group(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def _base_record(spec: RunSpec) -> dict:
    return {"scene": spec.scene_name, "config": spec.config, "run": spec.run, "seed": spec.seed}


def failed_record(spec: RunSpec, wall: float, error: str) -> dict:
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

    kb = None
    if spec.kb_url is not None:
        from kb.remote import RemoteKnowledgeBase

        kb = RemoteKnowledgeBase(spec.kb_url)
    samples: list[tuple[float, int | None]] = []
    plan = run_plan(scene_from_dict(spec.scene, spec.scene_name), seed=spec.seed,
                    time_limit=spec.time_limit, kb=kb,
                    progress=lambda p: samples.append((p.get("elapsed"), p.get("tree_size"))),
                    **CONFIGS[spec.config])
    memory_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: kilobytes
    partial = Path(result_path + ".partial")
    partial.write_text(json.dumps({"plan": plan, "progress": samples, "memory": memory_mb},
                                  default=str), encoding="utf-8")
    partial.rename(result_path)  # a run killed while writing leaves no half result
    return 0


if __name__ == "__main__":
    sys.exit(child_main(sys.argv[1]))
