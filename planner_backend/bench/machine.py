"""What produced a set of benchmark numbers: the machine (cores, CPU, load) and the code (the
git commit)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path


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

