"""Batch submission of granwall runs through small, well-tested job scripts.

A :class:`~granwall.execute.jobspec.Job` (a command as an argv list, never a shell string, with
its workdir, resources and the jobs it waits for) becomes a bash script for one of
:data:`SCHEDULERS` (:func:`render_script`: the scheduler module's directives, then one body for
all); :func:`submit` writes the scripts into the jobs' working directories and hands each to its
scheduler (``granwall.execute.schedulers``: sbatch, qsub, bsub, flux batch, or bash at once for
``"local"``); :func:`job_state` asks the scheduler how a job is doing.

Safety rules the scripts keep:

* every value that reaches the shell (workdir, command arguments, environment
  values) is quoted with :func:`shlex.quote`;
* values placed in scheduler directives (job names, partitions, accounts,
  memory, dependency ids) are validated against strict patterns (``jobspec``), because
  directive lines are parsed by the scheduler, not by bash;
* scripts are written atomically (temporary file + :func:`os.replace`);
* a job's ``setup`` lines (``module load ...``, ``source venv/bin/activate``: the user's own
  lines for their own job script, from the submit profile) are the one exception: they run
  as shell, verbatim, before the command, and are only checked to be single-line text
  without NUL or control characters (:func:`validate_setup`).
"""

from __future__ import annotations

import os
import shlex
import tempfile
from pathlib import Path

from granwall.execute import schedulers
from granwall.execute.jobspec import (  # noqa: F401 - part of this module's API
    STATES, Job, Resources, Submitted, sanitize_name, unique_name, validate_name, validate_setup, walltime_text,
)
from granwall.execute.jobstate import job_state  # noqa: F401 - part of this module's API
from granwall.execute.schedulers import SCHEDULERS
from granwall.execute.schedulers.base import check_job_id
from granwall.runfolder.files import job_script

__all__ = [
    "SCHEDULERS",
    "STATES",
    "Resources",
    "Job",
    "Submitted",
    "sanitize_name",
    "validate_name",
    "validate_setup",
    "script_name",
    "render_script",
    "write_script",
    "submit",
    "job_state",
]


def script_name(scheduler: str) -> str:
    """File name of a job script inside its workdir: ``job.<scheduler>.sh``."""
    return job_script(schedulers.get(scheduler).name)


def _body(job: Job) -> list[str]:
    """Shell part of the script: strict mode, cd, exports, setup lines, the command (all quoted
    but the setup lines, which are the user's own shell)."""
    lines = [
        "# Written by granwall.execute.scheduler; re-render rather than edit.",
        "set -euo pipefail",
        f"cd -- {shlex.quote(str(job.workdir.absolute()))}",
    ]
    lines += [f"export {key}={shlex.quote(value)}" for key, value in job.env.items()]
    if job.setup:
        # module and activate scripts read unset variables: -u is off while they run; a failing line stops the job
        lines += ["# ---- setup (the submit profile's lines, run as they are) ----", "set +u", *job.setup, "set -u",
                  "# ---- the run ----"]
    lines.append(" ".join(shlex.quote(arg) for arg in job.command))
    return lines


def render_script(job: Job, scheduler: str, dependency_ids: list[str]) -> str:
    """Return the batch script for ``job`` on ``scheduler``.

    ``dependency_ids`` are the scheduler ids of the jobs in ``job.after`` (in
    that order), or placeholders on a dry run; they become an ``afterok``
    dependency directive.
    """
    directives = schedulers.get(scheduler).directives
    deps = [check_job_id(d) for d in dependency_ids]
    if job.after and len(deps) != len(job.after):
        raise ValueError(
            f"job {job.name} runs after {len(job.after)} job(s) but got {len(deps)} dependency id(s)"
        )
    lines = ["#!/bin/bash", *directives(job, deps), *_body(job)]
    return "\n".join(lines) + "\n"


def write_script(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (temp file in the same folder + os.replace), mode 0755."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
        os.chmod(tmp, 0o755)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


# --------------------------------------------------------------------------
# Submission
# --------------------------------------------------------------------------


def _check_order(jobs: list[Job]) -> None:
    """Names unique, and every ``after`` names an earlier job."""
    seen: set[str] = set()
    for job in jobs:
        if job.name in seen:
            raise ValueError(f"duplicate job name {job.name!r}")
        missing = [a for a in job.after if a not in seen]
        if missing:
            raise ValueError(
                f"job {job.name} runs after {', '.join(missing)}, which must come earlier in the list"
            )
        seen.add(job.name)


def submit(
    jobs: list[Job], scheduler: str, dry_run: bool = False, env: dict[str, str] | None = None
) -> list[Submitted]:
    """Write each job's script into its workdir and submit it, in list (= dependency) order.

    ``env`` is added to ``os.environ`` for the scheduler commands (e.g.
    ``SLURM_CONF``). On a dry run nothing is written or submitted, ``job_id``
    is None and dependencies show as ``<id:NAME>`` placeholders. ``"local"``
    runs the scripts synchronously with bash; a job whose dependency failed is
    not run and is reported ``"failed"`` by :func:`job_state`. A failed
    submission raises RuntimeError (jobs submitted before it stay queued).
    Jobs sharing a workdir share ``job.<scheduler>.sh``: each is submitted
    before the next overwrites it, and ``script_text`` keeps every version.
    """
    chosen = schedulers.get(scheduler)
    _check_order(jobs)
    full_env = {**os.environ, **(env or {})}
    ids: dict[str, str] = {}
    results: list[Submitted] = []
    for job in jobs:
        if dry_run:
            deps = [f"<id:{a}>" for a in job.after]
        else:
            deps = [ids[a] for a in job.after]
        text = render_script(job, scheduler, deps)
        path = job.workdir.absolute() / script_name(scheduler)
        if dry_run:
            results.append(Submitted(job.name, None, path, text))
            continue
        write_script(path, text)
        try:
            ids[job.name] = chosen.submit(job, path, full_env, deps)
        except RuntimeError as exc:
            if ids:
                raise RuntimeError(f"{exc} [already submitted: {ids}]") from exc
            raise
        results.append(Submitted(job.name, ids[job.name], path, text))
    return results
