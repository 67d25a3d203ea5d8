"""The job table: one small SQLite file in the service directory, so jobs survive a restart.

Only the server's loop thread touches it. Restart policy (:meth:`JobStore.recover`): jobs
still ``queued`` run again after a restart; jobs found ``running`` from a previous life are
marked ``failed`` with "service restarted while the job was running" (their worker was
stopped with the old service: re-running them silently could repeat a crash of the service).
"""

from __future__ import annotations

import builtins
import datetime as _dt
import json
import sqlite3
import uuid
from pathlib import Path
from typing import Any

from cosim.service.protocol import JobInfo

_SCHEMA = """
CREATE TABLE IF NOT EXISTS jobs (
    id TEXT PRIMARY KEY,
    seq INTEGER NOT NULL,
    name TEXT NOT NULL,
    state TEXT NOT NULL,
    scenario_yaml TEXT NOT NULL,
    scenario_dir TEXT NOT NULL,
    run_dir TEXT NOT NULL,
    submitted_utc TEXT NOT NULL,
    started_utc TEXT,
    finished_utc TEXT,
    message TEXT NOT NULL DEFAULT '',
    pid INTEGER,
    t_s REAL NOT NULL DEFAULT 0,
    stop_time_s REAL NOT NULL DEFAULT 0,
    metrics_json TEXT,
    plot INTEGER NOT NULL DEFAULT 1
);
"""

_INFO_FIELDS = ("id", "name", "state", "submitted_utc", "started_utc", "finished_utc", "message", "run_dir", "pid",
                "t_s", "stop_time_s")


def utc_now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="milliseconds")


class JobStore:
    """CRUD on the ``jobs`` table of ``<service dir>/jobs.sqlite``."""

    def __init__(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        # autocommit: every update is durable; one thread at a time, not necessarily the creating one
        self.db = sqlite3.connect(str(path), isolation_level=None, check_same_thread=False)
        self.db.row_factory = sqlite3.Row
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.executescript(_SCHEMA)

    def close(self) -> None:
        self.db.close()

    def add(self, name: str, scenario_yaml: str, scenario_dir: str, runs_root: Path, stop_time_s: float,
            plot: bool = True) -> JobInfo:
        """Insert a queued job; its run directory is ``runs_root/<id>``."""
        job_id = uuid.uuid4().hex[:12]
        seq = int(self.db.execute("SELECT COALESCE(MAX(seq), 0) + 1 FROM jobs").fetchone()[0])
        self.db.execute(
            "INSERT INTO jobs (id, seq, name, state, scenario_yaml, scenario_dir, run_dir, submitted_utc, stop_time_s,"
            " plot) VALUES (?, ?, ?, 'queued', ?, ?, ?, ?, ?, ?)",
            (job_id, seq, name, scenario_yaml, scenario_dir, str(runs_root / job_id), utc_now(), stop_time_s,
             int(plot)))
        info = self.get(job_id)
        assert info is not None
        return info

    def row(self, job_id: str) -> sqlite3.Row | None:
        return self.db.execute("SELECT * FROM jobs WHERE id = ?", (job_id,)).fetchone()

    def get(self, job_id: str) -> JobInfo | None:
        r = self.row(job_id)
        return None if r is None else JobInfo(**{k: r[k] for k in _INFO_FIELDS})

    def list(self, state: str | None = None, limit: int = 100) -> list[JobInfo]:
        q = "SELECT * FROM jobs" + (" WHERE state = ?" if state else "") + " ORDER BY seq DESC LIMIT ?"
        rows = self.db.execute(q, ((state,) if state else ()) + (limit,)).fetchall()
        return [JobInfo(**{k: r[k] for k in _INFO_FIELDS}) for r in rows]

    def queued(self) -> builtins.list[sqlite3.Row]:
        return self.db.execute("SELECT * FROM jobs WHERE state = 'queued' ORDER BY seq").fetchall()

    def update(self, job_id: str, **fields: Any) -> None:
        if "metrics" in fields:
            fields["metrics_json"] = json.dumps(fields.pop("metrics"), default=str)
        cols = ", ".join(f"{k} = ?" for k in fields)
        self.db.execute(f"UPDATE jobs SET {cols} WHERE id = ?", (*fields.values(), job_id))

    def metrics(self, job_id: str) -> dict[str, Any] | None:
        r = self.row(job_id)
        return json.loads(r["metrics_json"]) if r is not None and r["metrics_json"] else None

    def recover(self) -> builtins.list[str]:
        """Apply the restart policy; returns the ids of the jobs marked failed."""
        ids = [r["id"] for r in self.db.execute("SELECT id FROM jobs WHERE state = 'running'").fetchall()]
        for job_id in ids:
            self.update(job_id, state="failed", finished_utc=utc_now(), pid=None,
                        message="service restarted while the job was running")
        return ids
