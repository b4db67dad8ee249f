"""The names of a run folder's files, and JSON written atomically and read with a named error."""

from __future__ import annotations

import json
import os
from pathlib import Path

MANIFEST = "manifest.json"
PARAMS = "params.json"
LOG = "log.lammps"
LOCK = ".granwall.lock"
PACKING_DECK = "packing.in"
MOTION_DECK = "motion.in"
RESUME_DECK = "resume.in"
FINAL_RESTART = "final.restart"
CHECKPOINTS = ("checkpoint.a.restart", "checkpoint.b.restart")
JOB = "job.json"
CAMPAIGN = "campaign.json"
#: Files that belong to the folder itself, not to one try of its run.
OWN_FILES = {MANIFEST, PARAMS, LOCK, PACKING_DECK, MOTION_DECK}


class RunFolderError(RuntimeError):
    """A run folder that cannot be used as asked (busy, missing, not a run folder)."""


class DamagedFile(RunFolderError):
    """A file of a run folder that cannot be read or does not hold what the manifest says."""

    def __init__(self, path: Path, reason: str):
        super().__init__(f"damaged: {path}: {reason}")
        self.path, self.reason = Path(path), reason


def write_json(path: Path, data: dict) -> None:
    """Write JSON atomically (a reader never sees half a file)."""
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=False, default=str) + "\n")
    os.replace(tmp, path)


def read_json(path: Path) -> dict | None:
    """The mapping in ``path``; None when there is no such file; DamagedFile when it is not JSON."""
    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DamagedFile(path, f"not readable JSON ({exc})") from None
    if not isinstance(data, dict):
        raise DamagedFile(path, f"holds a {type(data).__name__}, not a mapping")
    return data
