"""The names of a run folder's files, and JSON written atomically and read with a named error.

Every file name a run folder (or an output folder) holds is defined here once: the code that
writes a file and the code that reads it both take its name from this module, and the deck
templates get the names the LAMMPS / LIGGGHTS decks write through :func:`deck_names`.
"""

from __future__ import annotations

import fcntl
import json
import os
from contextlib import contextmanager
from pathlib import Path

MANIFEST = "manifest.json"
PARAMS = "params.json"
#: The engine's log (``-log``; LIGGGHTS too).
LOG = "log.lammps"
#: What the engine prints on its screen and its standard error, as granwall's runner keeps them.
STDOUT = "stdout.txt"
STDERR = "stderr.txt"
LOCK = ".granwall.lock"
PACKING_DECK = "packing.in"
MOTION_DECK = "motion.in"
RESUME_DECK = "resume.in"
#: The restart file a packing deck ends with; its motion runs start from it.
FINAL_RESTART = "final.restart"
#: The two restart files a deck writes alternately every observe.checkpoint_every (``restart N a b``).
CHECKPOINTS = ("checkpoint.a.restart", "checkpoint.b.restart")
#: The batch job a run folder was submitted as (``granwall submit``).
JOB = "job.json"
#: The prefix of every file a batch job brings: job.json and its script (:func:`job_script`).
JOB_PREFIX = "job."
#: The folder an earlier try's outputs are set aside in is ``previous-<time>``.
PREVIOUS = "previous-"
#: The tags of an earlier try's log, kept as ``log.<time ns>.<tag>`` (:func:`kept_log`).
KEPT_LOG_TAGS = ("interrupted", "failed")
#: An output folder's record of its campaign.
CAMPAIGN = "campaign.json"
#: The folder of an output folder that ``granwall analyze`` writes its tables, figures and report in (never a run).
ANALYSIS = "analysis"
#: Files that belong to the folder itself, not to one try of its run.
OWN_FILES = {MANIFEST, PARAMS, LOCK, PACKING_DECK, MOTION_DECK}

#: What a stage writes, each as ``<stage label>.<kind>`` (:func:`stage_file`): the slab profile
#: sampled at the stage's end, the moving wall's series of time-averaged profiles, and the
#: atoms and contact pairs at the stage's end.
PROFILE = "profile.dat"
SERIES = "series.dat"
ATOMS = "atoms.dump"
PAIRS = "pairs.dump"


def stage_file(label: str, kind: str) -> str:
    """The name of stage ``label``'s output ``kind`` (PROFILE, SERIES, ATOMS, PAIRS): 'settle.atoms.dump'."""
    return f"{label}.{kind}"


def job_script(scheduler: str) -> str:
    """The job script of ``scheduler`` in a run folder: 'job.slurm.sh'."""
    return f"{JOB_PREFIX}{scheduler}.sh"


def kept_log(time_ns: int | str, tag: str) -> str:
    """The name an earlier try's log is kept under: 'log.<time_ns>.<tag>' (tag: KEPT_LOG_TAGS)."""
    return f"log.{time_ns}.{tag}"


def deck_names() -> dict:
    """The names a deck writes, for the templates (``deck.files.<key>``)."""
    return {"final_restart": FINAL_RESTART, "checkpoints": CHECKPOINTS, "profile": PROFILE,
            "series": SERIES, "atoms": ATOMS, "pairs": PAIRS}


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


@contextmanager
def exclusive(folder: Path):
    """Hold ``folder``'s LOCK file exclusively (flock, released when the process ends) for the
    ``with`` block; RunFolderError at once when another granwall process holds it."""
    with open(Path(folder) / LOCK, "w") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RunFolderError(f"{folder} is in use by another granwall process (lock {LOCK})") from None
        yield
