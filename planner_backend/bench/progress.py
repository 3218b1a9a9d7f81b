"""The benchmark's progress on the terminal: a line per finished run, with an estimate of the
time left."""

from __future__ import annotations

import sys
import time
from typing import TextIO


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

