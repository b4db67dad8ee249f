"""A campaign on a cluster: one batch job per run folder, motion jobs after their packing job.

Each job calls ``python -m granwall exec FOLDER`` with the environment that submitted it, so
the same granwall and LAMMPS run on the compute node; ``--lmp`` and ``--launcher`` swap in a
cluster's own LAMMPS build and its MPI launcher (e.g. srun). Job ids land in the manifests,
where ``granwall status`` finds them.
"""

from __future__ import annotations

import sys
from pathlib import Path

from granwall.execute import scheduler as sched
from granwall.model.campaign import Campaign
from granwall.execute.pipeline import locked, prepare_all, status_of
from granwall.execute.runner import write_json


def exec_command(folder: Path, tasks: int, cpus: int, launcher: str | None, lmp: str | None) -> list[str]:
    argv = [sys.executable, "-m", "granwall", "exec", str(folder.absolute()), "--resume", "--mpi", str(tasks),
            "--omp", str(cpus)]
    if launcher:
        argv += ["--launcher", launcher]
    if lmp:
        argv += ["--lmp", lmp]
    return argv


def plan_jobs(campaign: Campaign, outdir: Path, resources: sched.Resources, launcher: str | None,
              lmp: str | None) -> list[sched.Job]:
    """Jobs for every unfinished run folder, packings first, each motion ``after`` its packing."""
    jobs: dict[str, sched.Job] = {}
    for run in campaign.runs:
        folders = [("packing", outdir / run.packing_folder)]
        if run.has_motion:
            folders.append(("motion", outdir / run.folder))
        packing_job = None
        for kind, folder in folders:
            name = sched.sanitize_name(f"{campaign.name}.{folder.name}")
            if status_of(folder) == "done":
                continue
            after = (packing_job,) if kind == "motion" and packing_job else ()
            command = exec_command(folder, resources.tasks, resources.cpus_per_task, launcher, lmp)
            jobs.setdefault(name, sched.Job(name, folder, command, after=after, resources=resources))
            if kind == "packing":
                packing_job = name
    return list(jobs.values())


def submit_campaign(campaign: Campaign, outdir: Path, scheduler: str, dry_run: bool, console=None,
                    nodes=1, tasks=1, cpus_per_task=1, walltime="24:00:00", partition=None, account=None,
                    launcher=None, lmp_exe=None) -> list[sched.Submitted]:
    """Prepare the run folders and submit them; ``dry_run`` prints the scripts and writes nothing."""
    resources = sched.Resources(nodes=nodes, tasks=tasks, cpus_per_task=cpus_per_task, walltime=walltime,
                                partition=partition, account=account)
    if dry_run:
        submitted = sched.submit(plan_jobs(campaign, outdir, resources, launcher, lmp_exe), scheduler, dry_run=True)
        for s in submitted:
            print(f"# ---- {s.script_path}\n{s.script_text}")
        return submitted
    with locked(outdir):
        prepare_all(campaign, outdir)
        jobs = plan_jobs(campaign, outdir, resources, launcher, lmp_exe)
        submitted = sched.submit(jobs, scheduler)
        for job, s in zip(jobs, submitted):
            # job.json, not the manifest: the job itself may be writing its manifest already
            write_json(job.workdir / "job.json", {"job_id": s.job_id, "scheduler": scheduler,
                                                  "script": s.script_path.name, "after": list(job.after)})
            if console:
                console.print(f"submitted {s.name}: job {s.job_id}", highlight=False)
    return submitted
