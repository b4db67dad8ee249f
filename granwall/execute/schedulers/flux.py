"""Flux (flux-framework.org): ``# flux:`` directives (RFC 36), ``flux batch``, ``flux jobs``, ``flux run``.

Tested on rendered job scripts and with stand-in ``flux`` commands only: no real Flux runs on
granwall's test machines. Flux job ids are F58 text; granwall asks for the ASCII form ('f'
rather than 'ƒ', ``FLUX_F58_FORCE_ASCII``) and turns a 'ƒ' it still gets into 'f' (Flux reads
both). Flux core schedules no memory: a memory request is written as a comment, not asked for.
"""

from __future__ import annotations

from pathlib import Path

from granwall.execute.jobspec import Job, walltime_minutes
from granwall.execute.schedulers.base import Scheduler, classify, last_line, optional, output_files, query

#: ``flux jobs -o {status}`` words (its result once the job is inactive) mapped onto granwall's.
_STATES = {
    "pending": {"PENDING", "DEPEND", "PRIORITY", "SCHED"},
    "running": {"RUNNING", "RUN", "CLEANUP"},
    "done": {"COMPLETED"},
    "failed": {"FAILED", "CANCELED", "TIMEOUT"},
}
_ASCII = {"FLUX_F58_FORCE_ASCII": "1"}


def _ascii_id(text: str) -> str:
    """A Flux job id with the F58 'ƒ' written as 'f'."""
    return text.replace("\u0192", "f")


class Flux(Scheduler):
    name = "flux"
    job_id_env = "FLUX_JOB_ID"
    launcher = "flux"  # 'flux run -n N' inside the batch job's own Flux instance

    def directives(self, job: Job, deps: list[str]) -> list[str]:
        res, (out, err) = job.resources, output_files(job, "{{id}}")
        minutes = walltime_minutes(res.walltime)
        lines = [
            f"--job-name={job.name}",
            f"--output={out}",
            f"--error={err}",
            f"-N {res.nodes}",
            f"-n {res.tasks}",
            f"-c {res.cpus_per_task}",
            f"-t {minutes}m",
        ]
        lines += optional((res.partition, f"-q {res.partition}"), (res.account, f"--setattr=system.bank={res.account}"))
        lines += [f"--dependency=afterok:{d}" for d in deps]
        # the memory note after the directives: RFC 36 wants them in one block
        return ["# flux: " + line for line in lines] + optional(
            (res.memory, f"# memory {res.memory}: not requested (Flux core does not schedule memory)"))

    def submit_argv(self, script: Path) -> tuple[list[str], str | None]:
        return ["flux", "batch", str(script)], None

    def parse_id(self, stdout: str) -> str:
        return _ascii_id(last_line(stdout))

    def submit(self, job: Job, script: Path, env: dict[str, str], deps: list[str]) -> str:
        return super().submit(job, script, env | _ASCII, deps)

    def state(self, job_id: str, env: dict[str, str]) -> str:
        """``flux jobs -n -o {status} ID``: PENDING, RUNNING, then COMPLETED / FAILED / CANCELED / TIMEOUT."""
        out = query(["flux", "jobs", "-n", "-o", "{status}", job_id], env | _ASCII)
        return classify(_STATES, out.splitlines()[0]) if out else "unknown"

    def launch_args(self, ranks: int, wheel_mpich: bool, threads: int = 1) -> list[str]:
        # each task its own cores: flux binds a task to one core unless told more (-c)
        return ["run", "-n", str(ranks), *(["-c", str(threads)] if threads > 1 else [])]

    def running_job_id(self, environ) -> str | None:
        value = environ.get(self.job_id_env)
        return _ascii_id(value) if value else None


SCHEDULER = Flux()
