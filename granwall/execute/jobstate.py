"""Asking a batch system what became of a job: each scheduler module's own query, through the registry."""

from __future__ import annotations

import os

from granwall.execute import schedulers
from granwall.execute.schedulers import SCHEDULERS  # noqa: F401 - part of this module's API
from granwall.execute.schedulers.base import check_job_id
from granwall.execute.schedulers.local import LOCAL_STATES  # noqa: F401 - part of this module's API


def check_scheduler(scheduler: str) -> str:
    """``scheduler`` if granwall knows it, else ValueError naming the choices."""
    return schedulers.get(scheduler).name


def job_state(job_id: str, scheduler: str, env: dict[str, str] | None = None) -> str:
    """Return ``"pending"``, ``"running"``, ``"done"``, ``"failed"`` or ``"unknown"`` for a job.

    Slurm is queried thoroughly; PBS, LSF and Flux best-effort; ``"local"`` ids are
    known only to the process that ran :func:`granwall.execute.scheduler.submit`.
    """
    chosen = schedulers.get(scheduler)
    check_job_id(job_id)
    return chosen.state(job_id, {**os.environ, **(env or {})})
