"""Asking a batch system what became of a job: Slurm, PBS, LSF, or granwall's local runner."""

from __future__ import annotations

import os
import re
import subprocess

#: Batch systems granwall submits to ("local" runs jobs one after the other with bash).
SCHEDULERS = ("slurm", "pbs", "lsf", "local")
_JOB_ID_RE = re.compile(r"[A-Za-z0-9_.\[\]@:<>-]+")
#: States of the jobs granwall's local runner ran in this process.
LOCAL_STATES: dict[str, str] = {}


def check_job_id(job_id: str) -> str:
    """Validate a scheduler job id (or dry-run placeholder) before it is used."""
    if not isinstance(job_id, str) or not _JOB_ID_RE.fullmatch(job_id) or job_id.startswith("-"):
        raise ValueError(f"invalid job id {job_id!r}")
    return job_id


def check_scheduler(scheduler: str) -> str:
    if scheduler not in SCHEDULERS:
        raise ValueError(f"unknown scheduler {scheduler!r}: choose one of {', '.join(SCHEDULERS)}")
    return scheduler

_SLURM_STATES = {
    "pending": {"PENDING", "REQUEUED", "REQUEUE_HOLD", "REQUEUE_FED", "RESV_DEL_HOLD", "CONFIGURING"},
    "running": {"RUNNING", "COMPLETING", "SUSPENDED", "STOPPED", "SIGNALING", "STAGE_OUT", "RESIZING"},
    "done": {"COMPLETED"},
    "failed": {
        "FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "BOOT_FAIL", "DEADLINE",
        "OUT_OF_MEMORY", "PREEMPTED", "SPECIAL_EXIT", "REVOKED",
    },
}
_PBS_STATES = {"pending": {"Q", "H", "W", "T", "M"}, "running": {"R", "E", "S", "U", "B"}}
_LSF_STATES = {
    "pending": {"PEND", "PSUSP", "WAIT"},
    "running": {"RUN", "USUSP", "SSUSP", "PROV"},
    "done": {"DONE"},
    "failed": {"EXIT"},
}


def _classify(table: dict[str, set[str]], state: str) -> str:
    """Map a scheduler's state word to one of :data:`STATES`."""
    word = state.strip().split(" ")[0].rstrip("+").upper() if state.strip() else ""
    for ours, theirs in table.items():
        if word in theirs:
            return ours
    return "unknown"


def _query(argv: list[str], env: dict[str, str]) -> str:
    """Run a status command; its stdout, or '' if it is missing or fails."""
    try:
        proc = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return ""
    return proc.stdout.strip() if proc.returncode == 0 else ""


def _slurm_job_state(job_id: str, env: dict[str, str]) -> str:
    """squeue for live jobs, then scontrol (recently finished), then sacct (accounting)."""
    out = _query(["squeue", "-h", "-j", job_id, "-o", "%T"], env)
    if out:
        return _classify(_SLURM_STATES, out.splitlines()[0])
    match = re.search(r"\bJobState=(\S+)", _query(["scontrol", "show", "job", job_id], env))
    if match:
        return _classify(_SLURM_STATES, match.group(1))
    out = _query(["sacct", "-n", "-X", "-P", "-j", job_id, "-o", "State"], env)
    return _classify(_SLURM_STATES, out.splitlines()[0]) if out else "unknown"


def _pbs_job_state(job_id: str, env: dict[str, str]) -> str:
    """qstat -x -f (PBS Pro, includes finished jobs), else qstat -f (Torque)."""
    out = _query(["qstat", "-x", "-f", job_id], env) or _query(["qstat", "-f", job_id], env)
    match = re.search(r"^\s*job_state\s*=\s*(\S+)", out, re.MULTILINE)
    if not match:
        return "unknown"
    state = match.group(1).upper()
    if state in ("F", "C", "X"):
        code = re.search(r"^\s*Exit_status\s*=\s*(-?\d+)", out, re.MULTILINE)
        if not code:
            return "unknown"
        return "done" if int(code.group(1)) == 0 else "failed"
    return _classify(_PBS_STATES, state)


def _lsf_job_state(job_id: str, env: dict[str, str]) -> str:
    """bjobs -o stat, else the STAT column of plain bjobs."""
    out = _query(["bjobs", "-noheader", "-o", "stat", job_id], env)
    if not out:
        rows = _query(["bjobs", "-w", job_id], env).splitlines()
        out = rows[1].split()[2] if len(rows) > 1 and len(rows[1].split()) > 2 else ""
    return _classify(_LSF_STATES, out) if out else "unknown"


def job_state(job_id: str, scheduler: str, env: dict[str, str] | None = None) -> str:
    """Return ``"pending"``, ``"running"``, ``"done"``, ``"failed"`` or ``"unknown"`` for a job.

    Slurm is queried thoroughly; PBS and LSF best-effort; ``"local"`` ids are
    known only to the process that ran :func:`submit`.
    """
    check_scheduler(scheduler)
    check_job_id(job_id)
    if scheduler == "local":
        return LOCAL_STATES.get(job_id, "unknown")
    full_env = {**os.environ, **(env or {})}
    query = {"slurm": _slurm_job_state, "pbs": _pbs_job_state, "lsf": _lsf_job_state}[scheduler]
    return query(job_id, full_env)
