"""IBM Spectrum LSF: ``#BSUB`` directives, ``bsub`` reading the script on stdin, ``bjobs``."""

from __future__ import annotations

import re
from pathlib import Path

from granwall.execute.jobspec import Job, parse_memory, walltime_minutes
from granwall.execute.schedulers.base import Scheduler, classify, optional, output_files, query

_STATES = {
    "pending": {"PEND", "PSUSP", "WAIT"},
    "running": {"RUN", "USUSP", "SSUSP", "PROV"},
    "done": {"DONE"},
    "failed": {"EXIT"},
}


class LSF(Scheduler):
    name = "lsf"
    job_id_env = "LSB_JOBID"
    launcher = "mpiexec"  # the cluster's, from its MPI module

    def directives(self, job: Job, deps: list[str]) -> list[str]:
        """``#BSUB`` lines (memory with units needs LSF >= 9.1)."""
        res, (out, err) = job.resources, output_files(job, "%J")
        minutes = walltime_minutes(res.walltime)
        lines = [
            f"-J {job.name}",
            f"-o {out}",
            f"-e {err}",
            f"-n {res.tasks}",
            f"-W {minutes // 60}:{minutes % 60:02d}",  # H:MM, seconds rounded up to the next minute
        ]
        lines += optional((res.nodes > 1, f'-R "span[ptile={res.tasks_per_node}]"'),
                          (res.cpus_per_task > 1, f'-R "affinity[core({res.cpus_per_task})]"'),
                          (res.partition, f"-q {res.partition}"), (res.account, f"-P {res.account}"))
        if res.memory:
            amount, unit = parse_memory(res.memory)
            lines += [f"-M {amount}{unit}B", f'-R "rusage[mem={amount}{unit}B]"']
        if deps:
            lines.append('-w "' + " && ".join(f"done({d})" for d in deps) + '"')
        return ["#BSUB " + line for line in lines]

    def submit_argv(self, script: Path) -> tuple[list[str], str | None]:
        # bsub reads #BSUB directives only from a script given on stdin
        return ["bsub"], script.read_text(encoding="utf-8")

    def parse_id(self, stdout: str) -> str:
        match = re.search(r"Job <([^>]+)>", stdout.strip())
        return match.group(1) if match else ""

    def state(self, job_id: str, env: dict[str, str]) -> str:
        """bjobs -o stat, else the STAT column of plain bjobs."""
        out = query(["bjobs", "-noheader", "-o", "stat", job_id], env)
        if not out:
            rows = query(["bjobs", "-w", job_id], env).splitlines()
            out = rows[1].split()[2] if len(rows) > 1 and len(rows[1].split()) > 2 else ""
        return classify(_STATES, out) if out else "unknown"


SCHEDULER = LSF()
