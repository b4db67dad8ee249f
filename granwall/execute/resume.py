"""Resuming an interrupted run from its last restart checkpoint.

Decks write ``checkpoint.a.restart`` and ``checkpoint.b.restart`` alternately; granwall records
each one's digest, step and run identity once written (granwall.execute.checkpoints). After a
crash the newest one that still matches its record tells the step; the interrupted logs tell which stage that step was
in, where the stage began, and whether it had ended. The resume deck reads the checkpoint,
runs the rest of that stage up to the same absolute end step, and then the later stages.
A checkpoint is read in a child process under a timeout first: a torn or corrupted file
(which can hang or crash LAMMPS) is skipped for the older one, and with none readable the
run starts over; the manifest's ``resume_notes`` say which happened. A pour (fill) keeps no
state in restart files: an interrupted fill starts over, which with the same seed gives the
same packing.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

from granwall.execute import engine
from granwall.execute.checkpoints import verified
from granwall.execute.monitor import LogState, StageRecord, parse_log
from granwall.runfolder import RunFolder

#: Seconds a checkpoint may take to be read before it counts as unreadable.
CHECK_TIMEOUT = 60.0


def restart_step(path: Path, timeout: float = CHECK_TIMEOUT) -> tuple[int | None, str]:
    """(time step stored in a restart file, '') or (None, why it cannot be read), read by a
    child process so that a corrupted file can neither hang nor crash granwall."""
    try:
        proc = subprocess.run([sys.executable, "-m", "granwall.execute.resume", path.name], capture_output=True,
                              text=True, timeout=timeout, env=engine.subprocess_env(), cwd=path.parent)
    except subprocess.TimeoutExpired:
        return None, f"reading it took over {timeout:.0f} s"
    words = proc.stdout.split()
    if proc.returncode == 0 and len(words) == 2 and words[0] == "step" and words[1].isdigit():
        return int(words[1]), ""
    lines = (proc.stdout + proc.stderr).splitlines()
    errors = [ln.strip() for ln in lines if "ERROR" in ln]
    why = f"LAMMPS died with signal {-proc.returncode}" if proc.returncode < 0 else \
        (errors or [ln for ln in lines if ln.strip()] or [f"exit code {proc.returncode}"])[-1 if not errors else 0]
    return None, why[:200]


@dataclass
class Checkpoint:
    path: Path | None
    step: int | None
    notes: list[str] = field(default_factory=list)


def latest_checkpoint(folder: RunFolder) -> Checkpoint:
    """The newest checkpoint that matches its record (checkpoints.verified) and LAMMPS can read,
    and its step; notes name every one that was skipped, and why."""
    good, notes = verified(folder, folder.manifest())
    for path, recorded in good:
        step, why = restart_step(path)
        if step == recorded:
            return Checkpoint(path, step, notes)
        notes.append(f"checkpoint {path.name} skipped: " + (why or f"holds step {step}, recorded {recorded}"))
    return Checkpoint(None, None, notes)


def merged_log(logs: list[Path]) -> LogState:
    """One state over several logs of one run (interrupted tries first): stages with their first
    begin, last end and summed loop times; the base line; every distinct warning, in order."""
    merged, out = {}, LogState()
    for log in logs:
        state = parse_log(log)
        out.base = state.base or out.base
        out.warnings += [w for w in state.warnings if w not in out.warnings]
        for rec in state.stages:
            old = merged.get(rec.label)
            if old is None:
                merged[rec.label] = rec
                continue
            old.end = rec.end or old.end
            old.loop_seconds += rec.loop_seconds
            old.atom_steps += rec.atom_steps
    out.stages = list(merged.values())
    return out


def merged_stages(logs: list[Path]) -> list[StageRecord]:
    return merged_log(logs).stages


def resume_point(folder: RunFolder, dt: float) -> tuple[dict | None, list[str]]:
    """(what a resume deck needs, notes), or (None, notes) when the run must start over: no
    readable checkpoint, or the checkpoint lies in a fill."""
    found = latest_checkpoint(folder)
    if found.path is None:
        return None, found.notes + (["no readable checkpoint: the run starts over"] if found.notes else [])
    step = found.step
    stages = merged_stages(folder.logs())
    inside = [s for s in stages if s.begin_step <= step and (not s.end or s.end.get("step", 0) >= step)]
    if not inside or inside[-1].kind == "fill":
        return None, found.notes + [f"checkpoint at step {step} lies in the fill: the run starts over"]
    stage = inside[-1]
    return ({"stage": stage.label, "begin_step": stage.begin_step, "begin_time": stage.begin_step * dt,
             "completed": bool(stage.end) and stage.end.get("step") == step,
             "checkpoint": found.path.name, "step": step}, found.notes)


def trim_series(path: Path, step: int) -> Path | None:
    """Cut a ``fix ave/time`` file back to its complete blocks at steps <= ``step`` (what the
    uninterrupted run had written there); the untrimmed file is kept beside it."""
    if not path.exists():
        return None
    lines = path.read_text().splitlines(keepends=True)
    keep, i = [ln for ln in lines if ln.startswith("#")][:3], 0
    body = [ln for ln in lines if not ln.startswith("#")]
    while i < len(body):
        head = body[i].split()
        if len(head) != 2 or int(head[0]) > step or i + 1 + int(head[1]) > len(body):
            break
        block = body[i:i + 1 + int(head[1])]
        if not all(ln.endswith("\n") for ln in block):
            break
        keep += block
        i += 1 + int(head[1])
    kept = path.with_name(f"{path.name}.before-resume-{step}")
    path.rename(kept)
    path.write_text("".join(keep))
    return kept


def _check(name: str) -> int:
    """Child-process entry: print the step of the restart file ``name`` in the current folder
    (one of the fixed checkpoint names: no other string reaches a LAMMPS command)."""
    from granwall.runfolder.files import CHECKPOINTS

    if name not in CHECKPOINTS:
        print(f"not a checkpoint name: {name!r}", file=sys.stderr)
        return 2
    lmp = engine.new_instance()
    try:
        lmp.command(f"read_restart {name}")
        print(f"step {int(lmp.extract_global('ntimestep'))}")
        return 0
    except Exception as exc:  # noqa: BLE001 - LAMMPS' own error line is the reason
        print(str(exc).splitlines()[0] if str(exc) else type(exc).__name__, file=sys.stderr)
        return 1
    finally:
        lmp.close()


if __name__ == "__main__":
    sys.exit(_check(sys.argv[1]))
