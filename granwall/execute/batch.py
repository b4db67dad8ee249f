"""A campaign on a cluster: one batch job per run folder, motion jobs after their packing job.

Each job calls ``python -m granwall exec FOLDER`` with the Python that submitted it (its
absolute path: the login node's venv, so the compute nodes must see the same file system), so
the same granwall and LAMMPS run on the compute node; ``--lmp`` swaps in a cluster's own LAMMPS
build. With several ranks the launcher follows the scheduler (srun under Slurm, mpiexec under
PBS and LSF) unless ``--launcher`` names another; each job asks for the memory granwall
estimates unless ``memory`` is given. A profile's ``setup`` lines
(``module load ...``, ``source .../activate``) run as shell before the command. Without a
walltime each job asks for granwall's estimate of its own run (granwall.model.plan) with a
margin. Job ids land in the manifests, where ``granwall status`` finds them.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

from granwall.execute import scheduler as sched
from granwall.execute import schedulers
from granwall.model import plan
from granwall.model.campaign import Campaign
from granwall.model.schema import split_protocol
from granwall.execute.pipeline import prepare_all
from granwall.runfolder import Outdir, RunFolder
from granwall.runfolder.files import JOB, write_json


def exec_command(folder: Path, tasks: int, cpus: int, launcher: str | None, lmp: str | None) -> list[str]:
    argv = [sys.executable, "-m", "granwall", "exec", str(folder.absolute()), "--resume", "--mpi", str(tasks),
            "--omp", str(cpus)]
    if launcher:
        argv += ["--launcher", launcher]
    if lmp:
        argv += ["--lmp", lmp]
    return argv


#: The MPI launcher a job uses for more than one rank when none is given, each scheduler's
#: ``launcher``: its own (srun places the ranks Slurm allocated, flux run those of the Flux
#: job), else the cluster's mpiexec (from its MPI module); 'local' keeps the wheel's mpirun (None).
DEFAULT_LAUNCHERS = {name: s.launcher for name, s in schedulers.REGISTRY.items()}


def default_launcher(scheduler: str, tasks: int, given: str | None) -> str | None:
    """``given``, else the scheduler's launcher (DEFAULT_LAUNCHERS) when the job has several ranks."""
    if given or tasks <= 1:
        return given
    return DEFAULT_LAUNCHERS.get(scheduler)


def job_walltime(run, kind: str, resources: sched.Resources, given: str | None) -> sched.Resources:
    """``resources`` with the walltime ``given``, else the estimate of the run's ``kind`` part,
    and, unless ``resources`` names one, the memory granwall estimates (plan.memory_request)."""
    if resources.memory is None:
        memory = plan.memory_request(run.scene, resources.tasks, resources.nodes)
        resources = dataclasses.replace(resources, memory=memory)
    if given:
        return dataclasses.replace(resources, walltime=given)
    packing, motion = split_protocol(run.scene)
    seconds = plan.walltime_seconds(run.scene, packing if kind == "packing" else motion,
                                    resources.tasks * resources.cpus_per_task)
    return dataclasses.replace(resources, walltime=sched.walltime_text(seconds))


def plan_jobs(campaign: Campaign, outdir: Path, resources: sched.Resources, launcher: str | None,
              lmp: str | None, walltime: str | None = None, setup: tuple[str, ...] = ()) -> list[sched.Job]:
    """Jobs for every unfinished run folder, packings first, each motion ``after`` its packing;
    ``walltime`` None: each job's own estimate."""
    jobs: dict[str, sched.Job] = {}
    for run in campaign.runs:
        folders = [("packing", outdir / run.packing_folder)]
        if run.has_motion:
            folders.append(("motion", outdir / run.folder))
        packing_job = None
        for kind, folder in folders:
            name = sched.unique_name(f"{campaign.name}.{folder.name}")
            if name in jobs and jobs[name].workdir != folder:  # never merge two runs into one job
                raise ValueError(f"job name {name} would stand for both {jobs[name].workdir.name} and "
                                 f"{folder.name}: rename the campaign")
            if RunFolder(folder).state() == "done":
                continue
            after = (packing_job,) if kind == "motion" and packing_job else ()
            command = exec_command(folder, resources.tasks, resources.cpus_per_task, launcher, lmp)
            jobs.setdefault(name, sched.Job(name, folder, command, after=after, setup=setup,
                                            resources=job_walltime(run, kind, resources, walltime)))
            if kind == "packing":
                packing_job = name
    return list(jobs.values())


def submit_campaign(campaign: Campaign, outdir: Path, scheduler: str, dry_run: bool, console=None,
                    nodes=1, tasks=1, cpus_per_task=1, walltime=None, partition=None, account=None,
                    launcher=None, lmp_exe=None, setup=(), memory=None) -> list[sched.Submitted]:
    """Prepare the run folders and submit them; ``dry_run`` prints the scripts and writes nothing.

    ``walltime`` None: each job asks for its own estimate (plan.walltime_seconds); ``memory``
    None: the estimate (plan.memory_request); ``launcher`` None: the scheduler's for several
    ranks (DEFAULT_LAUNCHERS). Nothing left to do (every run done): says so and submits nothing.
    """
    setup = sched.validate_setup(setup or [])
    if walltime is not None:
        sched.Resources(walltime=walltime)  # a bad walltime is refused before anything is written
    resources = sched.Resources(nodes=nodes, tasks=tasks, cpus_per_task=cpus_per_task,
                                partition=partition, account=account, memory=memory)
    launcher = default_launcher(scheduler, tasks, launcher)
    if dry_run:
        jobs = plan_jobs(campaign, outdir, resources, launcher, lmp_exe, walltime, setup)
        if not jobs:
            _nothing_left(console, outdir)
        submitted = sched.submit(jobs, scheduler, dry_run=True)
        for s in submitted:
            print(f"# ---- {s.script_path}\n{s.script_text}")
        return submitted
    with Outdir(outdir).lock():
        prepare_all(campaign, outdir)
        jobs = plan_jobs(campaign, outdir, resources, launcher, lmp_exe, walltime, setup)
        if not jobs:
            _nothing_left(console, outdir)
        submitted = sched.submit(jobs, scheduler)
        for job, s in zip(jobs, submitted):
            # job.json, not the manifest: the job itself may be writing its manifest already
            write_json(job.workdir / JOB, {"job_id": s.job_id, "scheduler": scheduler,
                                                  "script": s.script_path.name, "after": list(job.after)})
            if console:
                console.print(f"submitted {s.name}: job {s.job_id}", highlight=False)
    if schedulers.get(scheduler).runs_at_once:
        _check_local(jobs, submitted)
    return submitted


def _check_local(jobs: list[sched.Job], submitted: list[sched.Submitted]) -> None:
    """RuntimeError naming every run the local runner did not finish (and why)."""
    unfinished = []
    for job, s in zip(jobs, submitted):
        state = RunFolder(job.workdir).state()
        if state != "done":
            waited = " after a job it depends on failed" if job.after and state == "pending" else ""
            unfinished.append(f"{job.workdir.name} ({state}{waited})")
    if unfinished:
        raise RuntimeError(f"{len(unfinished)} of {len(jobs)} run(s) not finished by the local runner: "
                           + "; ".join(unfinished) + f" (outputs in {jobs[0].workdir.parent})")


def _nothing_left(console, outdir: Path) -> None:
    """Say that every run under ``outdir`` is done (nothing is submitted)."""
    message = f"nothing to submit: every run in {outdir} is done"
    if console:
        console.print(message, highlight=False)
    else:
        print(message)
