"""Exercise results per trainee, kept in a local SQLite file (stdlib sqlite3) next to the server's output
(docs/trainer.md, "Records"), and the page that lists them (`GET /results`).

One row per finished attempt: when (UTC), the trainee's name (as signed in on the page; empty: none), the
exercise, the score's fields or why it failed, the autopilot's total on the same exercise, the session.
Each call opens its own connection (calls come from the sessions' threads); SQLite serialises the writes.
"""

from __future__ import annotations

import html
import sqlite3
import time
from pathlib import Path

SCHEMA = """CREATE TABLE IF NOT EXISTS results (
    id INTEGER PRIMARY KEY,
    finished_utc TEXT NOT NULL,
    trainee TEXT NOT NULL,
    exercise TEXT NOT NULL,
    total_points REAL,              -- NULL: failed
    settle_time_s REAL,
    overshoot_ft REAL,
    plane_activity_deg_s REAL,
    failed TEXT,                    -- why, or NULL
    autopilot_total_points REAL,    -- NULL: not computed yet when the attempt ended
    session TEXT NOT NULL
)"""
COLUMNS = ("finished_utc", "trainee", "exercise", "total_points", "settle_time_s", "overshoot_ft",
           "plane_activity_deg_s", "failed", "autopilot_total_points", "session")
MAX_LISTED = 1000   # rows the page lists at most (the newest)


class Results:
    def __init__(self, path: Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self._connect() as db:
            db.execute(SCHEMA)

    def _connect(self) -> sqlite3.Connection:
        return sqlite3.connect(self.path, timeout=10)

    def add(self, trainee: str, exercise: str, session: str, score: dict | None, failed: str | None,
            autopilot: dict | None, now: float | None = None) -> None:
        stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(time.time() if now is None else now))
        s = score or {}
        row = (stamp, trainee, exercise, s.get("total"), s.get("settle_time_s"), s.get("overshoot_ft"),
               s.get("plane_activity_deg_s"), failed, (autopilot or {}).get("total"), session)
        with self._connect() as db:
            db.execute(f"INSERT INTO results ({', '.join(COLUMNS)}) VALUES ({', '.join('?' * len(COLUMNS))})", row)

    def rows(self, trainee: str | None = None) -> list[dict]:
        """The newest MAX_LISTED results first (of one trainee when given)."""
        query = f"SELECT {', '.join(COLUMNS)} FROM results"
        args: tuple = ()
        if trainee is not None:
            query, args = query + " WHERE trainee = ?", (trainee,)
        with self._connect() as db:
            found = db.execute(query + " ORDER BY id DESC LIMIT ?", (*args, MAX_LISTED)).fetchall()
        return [dict(zip(COLUMNS, r)) for r in found]


def page(rows: list[dict], trainee: str | None) -> str:
    """The results as an HTML page (every value escaped)."""
    def cell(value, unit="", digits=1):
        if value is None:
            return "–"
        return html.escape(f"{value:.{digits}f}{unit}" if isinstance(value, float) else str(value))

    body = "".join(
        "<tr>" + "".join(f"<td>{c}</td>" for c in (
            cell(r["finished_utc"]), cell(r["trainee"] or "(no name)"), cell(r["exercise"]),
            cell(r["total_points"], " points") if r["failed"] is None else f"failed: {cell(r['failed'])}",
            cell(r["settle_time_s"], " s"), cell(r["overshoot_ft"], " ft", 2),
            cell(r["plane_activity_deg_s"], "°/s", 2), cell(r["autopilot_total_points"], " points"),
            cell(r["session"][:12]))) + "</tr>" for r in rows)
    title = "Exercise results" + (f" of {html.escape(trainee)}" if trainee is not None else "")
    return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{title}</title>"
            "<link rel='icon' href='data:,'><link rel='stylesheet' href='/static/trainer.css'></head>"
            f"<body class='listing'><h1>{title}</h1><p class='hint'>score in penalty points, lower is better; "
            "newest first</p><table id='results'><thead><tr><th>finished (UTC)</th><th>trainee</th>"
            "<th>exercise</th><th>result</th><th>settle</th><th>overshoot</th><th>plane activity</th>"
            f"<th>autopilot</th><th>session</th></tr></thead><tbody>{body}</tbody></table></body></html>")
