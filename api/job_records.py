"""The plan jobs of a service on disk: one SQLite database, `jobs.sqlite3` in the data directory,
a row per job (its record as JSON; the scene it plans while it is not finished), so that a
restart finds every job as it last was, even after SIGKILL.

Every change is one transaction, in WAL mode with `synchronous=FULL`: a crash leaves each job's
row as it was before or after a change, never a part of one, and a change the service has
answered for (a 202 for a submitted job) is on disk. What happens to the jobs that were not
finished is api/jobs.py's (`PlanJobs`).
"""

from __future__ import annotations

import json
import sqlite3
import threading
from pathlib import Path

SCHEMA = """
CREATE TABLE IF NOT EXISTS jobs (
    id TEXT PRIMARY KEY,
    created REAL NOT NULL,
    status TEXT NOT NULL,
    finished REAL,
    record TEXT NOT NULL,
    scene TEXT
)
"""


class JobRecords:
    """The table of jobs in the database at `path` (made when missing). Rows are written whole:
    `add` a new job with its scene, `update` its record as it changes (the scene is dropped once
    the job has finished: nothing plans it again), `forget` finished ones."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self._db = sqlite3.connect(self.path, check_same_thread=False)
        self._lock = threading.Lock()  # one connection, shared by the service's threads
        with self._lock:
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=FULL")
            self._db.execute(SCHEMA)
            self._db.commit()

    def add(self, record: dict, scene: dict) -> None:
        with self._lock, self._db:
            self._db.execute("INSERT INTO jobs (id, created, status, finished, record, scene) "
                             "VALUES (?, ?, ?, ?, ?, ?)",
                             (record["id"], record["created"], record["status"], record["finished"],
                              json.dumps(record), json.dumps(scene)))

    def update(self, record: dict) -> None:
        with self._lock, self._db:
            self._db.execute("UPDATE jobs SET status = ?, finished = ?, record = ?, "
                             "scene = CASE WHEN ? IS NULL THEN scene END WHERE id = ?",
                             (record["status"], record["finished"], json.dumps(record),
                              record["finished"], record["id"]))

    def forget(self, job_ids) -> None:
        with self._lock, self._db:
            self._db.executemany("DELETE FROM jobs WHERE id = ?", [(i,) for i in job_ids])

    def all(self) -> list[tuple[dict, dict | None]]:
        """Every job's record and scene (None once finished), oldest first."""
        with self._lock:
            rows = self._db.execute("SELECT record, scene FROM jobs ORDER BY created, rowid").fetchall()
        return [(json.loads(record), None if scene is None else json.loads(scene)) for record, scene in rows]
