"""PBS Pro (and Torque, best effort): ``#PBS`` directives in ``select`` syntax, ``qsub``, ``qstat``."""

from __future__ import annotations

import re
from pathlib import Path

from granwall.execute.jobspec import Job, parse_memory, walltime_seconds
from granwall.execute.schedulers.base import Scheduler, classify, last_line, optional, output_files, query

_STATES = {"pending": {"Q", "H", "W", "T", "M"}, "running": {"R", "E", "S", "U", "B"}}


def _walltime(walltime: str) -> str:
    """PBS wants ``HH:MM:SS`` with the days folded into the hours."""
    total = walltime_seconds(walltime)
    return f"{total // 3600:02d}:{total // 60 % 60:02d}:{total % 60:02d}"


class PBS(Scheduler):
    name = "pbs"
    job_id_env = "PBS_JOBID"
    launcher = "mpiexec"  # the cluster's, from its MPI module

    def directives(self, job: Job, deps: list[str]) -> list[str]:
        res, (out, err) = job.resources, output_files(job, "pbs")
        pbs_name = job.name.replace("+", "p")  # PBS names: alphanumeric, '_', '.', '-'
        pbs_name = pbs_name if pbs_name[0].isalpha() else "j" + pbs_name  # and an alphabetic start
        chunk = (
            f"select={res.nodes}:ncpus={res.tasks_per_node * res.cpus_per_task}"
            f":mpiprocs={res.tasks_per_node}"
        )
        if res.cpus_per_task > 1:
            chunk += f":ompthreads={res.cpus_per_task}"
        if res.memory:
            amount, unit = parse_memory(res.memory)
            chunk += f":mem={amount}{unit.lower()}b"
        lines = [
            f"-N {pbs_name}",
            f"-o {out}",
            f"-e {err}",
            f"-l {chunk}",
            f"-l walltime={_walltime(res.walltime)}",
        ]
        lines += optional((res.partition, f"-q {res.partition}"), (res.account, f"-A {res.account}"))
        if deps:
            lines.append("-W depend=afterok:" + ":".join(deps))
        return ["#PBS " + line for line in lines]

    def submit_argv(self, script: Path) -> tuple[list[str], str | None]:
        return ["qsub", str(script)], None

    def parse_id(self, stdout: str) -> str:
        return last_line(stdout)

    def state(self, job_id: str, env: dict[str, str]) -> str:
        """qstat -x -f (PBS Pro, includes finished jobs), else qstat -f (Torque)."""
        out = query(["qstat", "-x", "-f", job_id], env) or query(["qstat", "-f", job_id], env)
        match = re.search(r"^\s*job_state\s*=\s*(\S+)", out, re.MULTILINE)
        if not match:
            return "unknown"
        state = match.group(1).upper()
        if state in ("F", "C", "X"):
            code = re.search(r"^\s*Exit_status\s*=\s*(-?\d+)", out, re.MULTILINE)
            if not code:
                return "unknown"
            return "done" if int(code.group(1)) == 0 else "failed"
        return classify(_STATES, state)


SCHEDULER = PBS()
