"""granwall's local runner: each job script runs with ``bash`` at once, one after the other, in this
process; a job whose dependency did not finish is not run. Its ids and states live in this process."""

from __future__ import annotations

import itertools
import subprocess
from pathlib import Path

from granwall.execute.jobspec import Job
from granwall.execute.schedulers.base import Scheduler

#: States of the jobs granwall's local runner ran in this process.
LOCAL_STATES: dict[str, str] = {}
_LOCAL_IDS = itertools.count(1)


def _run(job: Job, script: Path, env: dict[str, str]) -> str:
    """Run one script with bash, output to ``<name>.local.out/err``; return 'done' or 'failed'."""
    out, err = job.workdir / f"{job.name}.local.out", job.workdir / f"{job.name}.local.err"
    with open(out, "wb") as fout, open(err, "wb") as ferr:
        proc = subprocess.run(["bash", str(script)], cwd=job.workdir, env=env, stdout=fout, stderr=ferr)
    return "done" if proc.returncode == 0 else "failed"


class Local(Scheduler):
    name = "local"
    job_id_env = None  # not a batch job: the manifest records none
    launcher = None  # the engine's own mpirun
    runs_at_once = True

    def directives(self, job: Job, deps: list[str]) -> list[str]:
        """No directives; the dependencies as a comment."""
        return [f"# granwall local job {job.name}; runs after: {' '.join(deps) or '-'}"]

    def submit(self, job: Job, script: Path, env: dict[str, str], deps: list[str]) -> str:
        """Run the script now (unless a dependency did not finish); its id, ``local-N``."""
        job_id = f"local-{next(_LOCAL_IDS)}"
        if any(LOCAL_STATES.get(d) != "done" for d in deps):
            LOCAL_STATES[job_id] = "failed"  # a dependency failed: never run
        else:
            LOCAL_STATES[job_id] = "running"
            LOCAL_STATES[job_id] = _run(job, script, env)
        return job_id

    def state(self, job_id: str, env: dict[str, str]) -> str:
        """Known only to the process that ran the job."""
        return LOCAL_STATES.get(job_id, "unknown")


SCHEDULER = Local()
