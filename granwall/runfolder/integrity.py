"""What a run depends on, checked against what its manifest recorded: params.json and the deck
(recorded when the folder is written), checkpoints (recorded once LAMMPS has written each), and
the process that runs it (its PID and start time).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from granwall.runfolder import files


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def record(path: Path) -> dict:
    """{bytes, sha256} of ``path``."""
    return {"bytes": path.stat().st_size, "sha256": sha256(path)}


def mismatch(path: Path, rec) -> str:
    """Why ``path`` is not what ``rec`` (bytes, sha256) recorded; '' when it is."""
    if not path.exists():
        return "missing"
    size = path.stat().st_size
    if size != rec.bytes:
        return f"{size} bytes, {rec.bytes} when recorded"
    if sha256(path) != rec.sha256:
        return "contents changed since it was recorded (SHA-256 differs)"
    return ""


def flat(data, prefix: str = "") -> dict:
    """{'contact.mu_wall': 0.5, 'protocol.2.wall_velocity': 0.1, ...} of nested JSON data."""
    if isinstance(data, dict):
        items = data.items()
    elif isinstance(data, list):
        items = enumerate(data)
    else:
        return {prefix: data}
    out = {}
    for key, value in items:
        out |= flat(value, f"{prefix}.{key}" if prefix else str(key))
    return out


def param_changes(recorded: dict, path: Path, limit: int = 3) -> str:
    """'mu_wall 0.5 -> 0.25, ...': the fields of params.json that differ from ``recorded``
    (named by their last key when that is unambiguous, else by their full path)."""
    try:
        now = flat(json.loads(path.read_text()))
    except (OSError, ValueError):
        return "no longer readable JSON"
    was = flat(recorded)
    changed = [k for k in sorted(set(was) | set(now)) if was.get(k, "(none)") != now.get(k, "(none)")]
    if not changed:
        return "formatting changed"
    leaves = [k.rsplit(".", 1)[-1] for k in changed]
    names = [leaf if leaves.count(leaf) == 1 else key for key, leaf in zip(changed, leaves)]
    text = ", ".join(f"{n} {was.get(k, '(none)')} -> {now.get(k, '(none)')}" for n, k in zip(names, changed))
    return text if len(changed) <= limit else ", ".join(text.split(", ")[:limit]) + f" (+{len(changed) - limit} more)"


def input_problem(folder_path: Path, manifest) -> tuple[Path, str] | None:
    """(file, why) for the first input of the run (params.json, the deck) that differs from what
    the manifest recorded when the folder was written; None when all match (or none was recorded)."""
    for name, rec in manifest.inputs.items():
        path = folder_path / name
        why = mismatch(path, rec)
        if not why:
            continue
        if name == files.PARAMS and why != "missing" and manifest.recorded_params is not None:
            why = f"changed since the run: {param_changes(manifest.recorded_params, path)}"
        else:
            why = "missing" if why == "missing" else f"changed since the run ({why})"
        return path, why
    return None


def start_time(pid: int | None) -> int | None:
    """The start time of process ``pid`` (clock ticks after boot, /proc/<pid>/stat field 22);
    None when there is no such process."""
    try:
        return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[19]) if pid else None
    except (OSError, IndexError, ValueError):
        return None


def alive(pid: int | None, started: int | None = None) -> bool:
    """Whether process ``pid`` still runs (a zombie does not) and, when ``started`` is given, is
    the process that started then (not an unrelated one that got the PID later)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split() if pid else []
    except OSError:
        return False
    if not fields or fields[0] in "ZX":
        return False
    return started is None or int(fields[19]) == started


def checkpoint_problem(path: Path, rec, identity_key: str, step: int | None = None) -> str:
    """Why checkpoint ``path`` (holding time step ``step`` if known) cannot be resumed from given
    its record ``rec`` (None: never recorded); '' when it is the file this run wrote."""
    if rec is None:
        return "not recorded when it was written (another run's file, or the run stopped while writing it)"
    if rec.identity != identity_key:
        return f"written by another run (identity {rec.identity}, this run is {identity_key})"
    why = mismatch(path, rec)
    if why and step is not None and step != rec.step:
        return (f"holds step {step}, but step {rec.step} was recorded: another run's file, or rewritten after "
                "granwall recorded it (the run stopped before it recorded the new one)")
    return f"{why} (recorded at step {rec.step})" if why else ""
