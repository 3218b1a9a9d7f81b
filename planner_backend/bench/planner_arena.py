"""Planner Arena's SQLite database of benchmark logs, built by OMPL's own
`ompl_benchmark_statistics` (the script the ompl wheel installs)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from kb.errors import OntoplanError
from planner_backend.bench.run import STDERR_TAIL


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

