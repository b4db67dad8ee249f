"""Resuming an interrupted run from its last restart checkpoint.

Decks write ``checkpoint.a.restart`` and ``checkpoint.b.restart`` alternately. After a crash
the newer readable one tells the step; the interrupted logs tell which stage that step was
in, where the stage began, and whether it had ended. The resume deck reads the checkpoint,
runs the rest of that stage up to the same absolute end step, and then the later stages.
A pour (fill) keeps no state in restart files: an interrupted fill starts over, which with
the same seed gives the same packing.
"""

from __future__ import annotations

from pathlib import Path

from granwall.execute import engine
from granwall.execute.monitor import StageRecord, parse_log

CHECKPOINTS = ("checkpoint.a.restart", "checkpoint.b.restart")


def restart_step(path: Path) -> int | None:
    """Time step stored in a restart file, or None when it cannot be read (e.g. half-written)."""
    lmp = engine.new_instance()
    try:
        lmp.command(f"read_restart {path}")
        return int(lmp.extract_global("ntimestep"))
    except Exception:  # noqa: BLE001 - a torn checkpoint is expected after kill -9
        return None
    finally:
        lmp.close()


def latest_checkpoint(folder: Path) -> tuple[Path, int] | None:
    """The newest readable checkpoint in ``folder`` and its step."""
    found = [(p.stat().st_mtime, p) for p in (folder / c for c in CHECKPOINTS) if p.exists()]
    for _, path in sorted(found, reverse=True):
        step = restart_step(path)
        if step is not None:
            return path, step
    return None


def earlier_logs(folder: Path) -> list[Path]:
    """Logs of interrupted tries, oldest first."""
    return sorted(folder.glob("log.*.interrupted"))


def merged_stages(logs: list[Path]) -> list[StageRecord]:
    """Stage records over several logs of one run: first begin, last end, summed loop times."""
    merged: dict[str, StageRecord] = {}
    for log in logs:
        for rec in parse_log(log).stages:
            old = merged.get(rec.label)
            if old is None:
                merged[rec.label] = rec
                continue
            old.end = rec.end or old.end
            old.loop_seconds += rec.loop_seconds
            old.atom_steps += rec.atom_steps
    return list(merged.values())


def resume_point(folder: Path, dt: float) -> dict | None:
    """What a resume deck needs, or None if the run must start over (no checkpoint, or in fill)."""
    found = latest_checkpoint(folder)
    if found is None:
        return None
    checkpoint, step = found
    stages = merged_stages([*earlier_logs(folder), folder / "log.lammps"])
    inside = [s for s in stages if s.begin_step <= step and (not s.end or s.end.get("step", 0) >= step)]
    if not inside or inside[-1].kind == "fill":
        return None
    stage = inside[-1]
    return {"stage": stage.label, "begin_step": stage.begin_step, "begin_time": stage.begin_step * dt,
            "completed": bool(stage.end) and stage.end.get("step") == step,
            "checkpoint": checkpoint.name, "step": step}
