"""The batch schedulers granwall submits to, one module each, found through :data:`REGISTRY`.

Adding one (say HTCondor) is one module here with a :class:`~granwall.execute.schedulers.base.Scheduler`
subclass and its ``SCHEDULER`` instance, one line in :data:`REGISTRY`, and its test on rendered job
scripts (``tests/test_scheduler.py``). The ``--scheduler`` choices of ``granwall submit``, the job
scripts (``granwall.execute.scheduler``), the state queries (``granwall.execute.jobstate``), the
default MPI launcher (``granwall.execute.batch``) and the batch job a run records in its manifest
(``granwall.execute.runner``) all read the registry.
"""

from __future__ import annotations

import os

from granwall.execute.schedulers import flux, local, lsf, pbs, slurm
from granwall.execute.schedulers.base import Scheduler

#: name -> scheduler, in the order ``--scheduler`` lists them.
REGISTRY: dict[str, Scheduler] = {s.name: s for s in (slurm.SCHEDULER, pbs.SCHEDULER, lsf.SCHEDULER,
                                                       flux.SCHEDULER, local.SCHEDULER)}
#: The names users may give.
SCHEDULERS = tuple(REGISTRY)


def get(name: str) -> Scheduler:
    """The scheduler called ``name``; ValueError naming the choices for any other."""
    if name not in REGISTRY:
        raise ValueError(f"unknown scheduler {name!r}: choose one of {', '.join(SCHEDULERS)}")
    return REGISTRY[name]


#: Schedulers that run inside another's allocation (a Flux instance started in a Slurm, PBS or LSF
#: job inherits that job's variables): asked first, so the innermost job is the one recorded.
NESTED = ("flux",)


def running_job() -> dict | None:
    """The batch job this process runs in ({'scheduler', 'job_id'}), from the schedulers'
    environment variables, the innermost where they nest; None outside one."""
    for scheduler in sorted(REGISTRY.values(), key=lambda s: s.name not in NESTED):
        job_id = scheduler.running_job_id(os.environ)
        if job_id:
            return {"scheduler": scheduler.name, "job_id": job_id}
    return None


def launch_args(launcher: str, ranks: int, wheel_mpich: bool, threads: int = 1) -> list[str] | None:
    """What follows ``launcher`` to start ``ranks`` ranks of ``threads`` OpenMP threads each when it
    is a scheduler's own launcher (``srun``, ``flux``); None for any other (mpirun, mpiexec: the
    engine knows their flags)."""
    name = os.path.basename(launcher)
    for scheduler in REGISTRY.values():
        args = scheduler.launch_args(ranks, wheel_mpich, threads) if scheduler.launcher == name else None
        if args is not None:
            return args
    return None
