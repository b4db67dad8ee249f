"""Live progress of running decks, and the status table of an output folder."""

from __future__ import annotations

import time
from datetime import datetime, timezone
from pathlib import Path

from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from granwall.execute.monitor import LogState, parse_log, progress
from granwall.execute.runner import read_json


class RunProgress:
    """One bar per running run: stage, fraction, step, simulated time, ETA of the stage."""

    def __init__(self, console):
        self.bars = Progress(TextColumn("{task.fields[run]:<34}"), TextColumn("{task.fields[stage]:<10}"),
                             BarColumn(), TextColumn("{task.percentage:>5.1f}%"),
                             TextColumn("{task.fields[info]}"), TimeElapsedColumn(), console=console)
        self.tasks: dict[str, tuple[int, float, str]] = {}

    def __enter__(self):
        self.bars.__enter__()
        return self

    def __exit__(self, *exc):
        return self.bars.__exit__(*exc)

    def update(self, run: str, state: LogState) -> None:
        stage, fraction = progress(state)
        if run not in self.tasks:
            self.tasks[run] = (self.bars.add_task("", total=100, run=run[:34], stage="", info=""), time.monotonic(), "")
        task, started, last_stage = self.tasks[run]
        if stage != last_stage:
            started = time.monotonic()
            self.tasks[run] = (task, started, stage)
        eta = (time.monotonic() - started) * (1 - fraction) / fraction if fraction > 0.01 else float("nan")
        info = f"step {state.step:>9d}  t = {state.thermo.get('Time', 0):8.2f} tau  " \
               f"KE/N = {state.thermo.get('v_ke_pp', float('nan')):.2e}  ETA {_fmt(eta)}"
        self.bars.update(task, completed=100 * fraction, stage=stage, info=info)


def job_state(job: dict) -> str:
    """The batch system's word on a queued job ('pending', 'running', 'failed', ...)."""
    from granwall.execute.scheduler import job_state as query

    try:
        return query(job["job_id"], job["scheduler"])
    except (RuntimeError, ValueError, OSError):
        return "unknown"


def _fmt(seconds: float) -> str:
    if seconds != seconds:
        return "--"
    return f"{seconds / 60:.0f} min" if seconds > 90 else f"{seconds:.0f} s"


def status_table(outdir: Path) -> Table:
    """One row per run folder under ``outdir``."""
    table = Table(title=f"granwall runs in {outdir}")
    for col in ("run", "kind", "state", "stage", "progress", "elapsed", "note"):
        table.add_column(col)
    for manifest_path in sorted(outdir.glob("*/manifest.json")):
        table.add_row(*_row(manifest_path.parent, read_json(manifest_path) or {}))
    return table


def alive(pid: int | None) -> bool:
    """Whether process ``pid`` still runs (a zombie does not)."""
    try:
        return bool(pid) and Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] not in "ZX"
    except (FileNotFoundError, IndexError):
        return False


def _row(folder: Path, m: dict) -> list[str]:
    status = m.get("status", "?")
    if status == "running" and not m.get("batch_job") and not alive(m.get("pid")):
        status = "interrupted"  # its process is gone: granwall run --resume continues it
    state = parse_log(folder / "log.lammps") if status == "running" else None
    stage, frac = progress(state) if state else ("", 1.0 if status == "done" else 0.0)
    note = ""
    if m.get("error"):
        note = f"{m['error']['stage']}: {m['error']['reason']}"[:80]
    elif m.get("not_quiescent"):
        note = "not quiescent at cap: " + ", ".join(m["not_quiescent"])
    job = read_json(folder / "job.json")
    if job:
        state = job_state(job) if status in ("pending", "missing") else ""
        note = f"{job['scheduler']} job {job['job_id']} {state} {note}".strip()
    elapsed = f"{m['wall_seconds']:.0f} s" if m.get("wall_seconds") else ""
    if status == "running" and m.get("started"):
        elapsed = f"{(datetime.now(timezone.utc) - datetime.fromisoformat(m['started'])).total_seconds():.0f} s"
    return [folder.name, m.get("kind", ""), status, stage, f"{100 * frac:.0f}%", elapsed, note]
