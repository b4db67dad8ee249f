"""Slurm: ``#SBATCH`` directives, ``sbatch --parsable``, ``squeue`` / ``scontrol`` / ``sacct``, ``srun``."""

from __future__ import annotations

import re
from pathlib import Path

from granwall.execute.jobspec import Job, parse_memory
from granwall.execute.schedulers.base import Scheduler, classify, last_line, optional, output_files, query

_STATES = {
    "pending": {"PENDING", "REQUEUED", "REQUEUE_HOLD", "REQUEUE_FED", "RESV_DEL_HOLD", "CONFIGURING"},
    "running": {"RUNNING", "COMPLETING", "SUSPENDED", "STOPPED", "SIGNALING", "STAGE_OUT", "RESIZING"},
    "done": {"COMPLETED"},
    "failed": {
        "FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "BOOT_FAIL", "DEADLINE",
        "OUT_OF_MEMORY", "PREEMPTED", "SPECIAL_EXIT", "REVOKED",
    },
}


class Slurm(Scheduler):
    name = "slurm"
    job_id_env = "SLURM_JOB_ID"
    launcher = "srun"  # srun places the ranks Slurm allocated

    def directives(self, job: Job, deps: list[str]) -> list[str]:
        res, (out, err) = job.resources, output_files(job, "%j")
        lines = [
            f"--job-name={job.name}",
            f"--output={out}",
            f"--error={err}",
            f"--nodes={res.nodes}",
            f"--ntasks={res.tasks}",
            f"--cpus-per-task={res.cpus_per_task}",
            f"--time={res.walltime}",
        ]
        lines += optional((res.partition, f"--partition={res.partition}"), (res.account, f"--account={res.account}"))
        if res.memory:
            amount, unit = parse_memory(res.memory)
            lines.append(f"--mem={amount}{unit}")
        if deps:
            lines.append("--dependency=afterok:" + ":".join(deps))
        return ["#SBATCH " + line for line in lines]

    def submit_argv(self, script: Path) -> tuple[list[str], str | None]:
        return ["sbatch", "--parsable", str(script)], None

    def parse_id(self, stdout: str) -> str:
        return last_line(stdout).split(";")[0].strip()  # --parsable: 'ID' or 'ID;cluster'

    def state(self, job_id: str, env: dict[str, str]) -> str:
        """squeue for live jobs, then scontrol (recently finished), then sacct (accounting)."""
        out = query(["squeue", "-h", "-j", job_id, "-o", "%T"], env)
        if out:
            return classify(_STATES, out.splitlines()[0])
        match = re.search(r"\bJobState=(\S+)", query(["scontrol", "show", "job", job_id], env))
        if match:
            return classify(_STATES, match.group(1))
        out = query(["sacct", "-n", "-X", "-P", "-j", job_id, "-o", "State"], env)
        return classify(_STATES, out.splitlines()[0]) if out else "unknown"

    def launch_args(self, ranks: int, wheel_mpich: bool, threads: int = 1) -> list[str]:
        # the wheel's MPICH finds its ranks through PMI-2, whatever Slurm's MpiDefault; srun does
        # not inherit sbatch's --cpus-per-task (Slurm >= 22.05), so the threads are asked again
        return [*(["--mpi=pmi2"] if wheel_mpich else []), "-n", str(ranks),
                *([f"--cpus-per-task={threads}"] if threads > 1 else [])]


SCHEDULER = Slurm()
