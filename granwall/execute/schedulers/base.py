"""What a batch scheduler must provide to granwall, and the helpers every scheduler module shares.

A scheduler module (``slurm.py``, ``pbs.py``, ...) holds one :class:`Scheduler` subclass and an
instance of it; ``granwall.execute.schedulers`` lists the instances in its ``REGISTRY``. The
interface is small:

* :meth:`Scheduler.directives`: the scheduler's lines at the top of a job script (``#SBATCH``...);
* :meth:`Scheduler.submit_argv` and :meth:`Scheduler.parse_id`: how a written script is handed
  over (argv, and what goes to stdin) and how the job id is read from what that command printed;
* :meth:`Scheduler.state`: the scheduler's answer about one job, mapped onto granwall's
  ``STATES`` (pending, running, done, failed, unknown);
* :attr:`Scheduler.job_id_env`: the environment variable holding the job id inside a running
  job (the manifest records it); :attr:`Scheduler.launcher` and :meth:`Scheduler.launch_args`:
  the MPI launcher a job of several ranks uses by default, and, when it is the scheduler's own
  (srun, flux run), how it is told the rank count.

:meth:`Scheduler.submit` (write-then-submit_argv-then-parse_id) serves every batch system;
the local runner overrides it to run the script at once.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

from granwall.execute.jobspec import Job

_JOB_ID_RE = re.compile(r"[A-Za-z0-9_.\[\]@:<>-]+")
# Paths that may appear verbatim in a directive line: no blanks, quotes, '#',
# '$', '%' (a Slurm filename pattern) or backslashes.
_DIRECTIVE_PATH_RE = re.compile(r"[A-Za-z0-9_./+,:=@~-]+")


def check_job_id(job_id: str) -> str:
    """Validate a scheduler job id (or dry-run placeholder) before it is used."""
    if not isinstance(job_id, str) or not _JOB_ID_RE.fullmatch(job_id) or job_id.startswith("-"):
        raise ValueError(f"invalid job id {job_id!r}")
    return job_id


def directive_path(workdir: Path, filename: str) -> str:
    """Absolute path for an output directive, or just ``filename`` if the workdir is unsafe there.

    A relative name is resolved by the scheduler against the submission
    directory, which :func:`granwall.execute.scheduler.submit` sets to the job's workdir.
    """
    return str(workdir / filename) if _DIRECTIVE_PATH_RE.fullmatch(str(workdir)) else filename


def output_files(job: Job, pattern: str) -> tuple[str, str]:
    """Where the scheduler writes the job's stdout and stderr, for its directives:
    ``<name>.<pattern>.out`` and ``.err`` in the workdir (``pattern``: e.g. Slurm's ``%j``)."""
    wd = job.workdir.absolute()
    return directive_path(wd, f"{job.name}.{pattern}.out"), directive_path(wd, f"{job.name}.{pattern}.err")


def optional(*lines: tuple[object, str]) -> list[str]:
    """The directive lines whose value is set: ``optional((res.partition, f"-q {res.partition}"), ...)``."""
    return [line for value, line in lines if value]


def classify(table: dict[str, set[str]], state: str) -> str:
    """Map a scheduler's state word to one of granwall's ``STATES`` ('unknown' if not in ``table``)."""
    word = state.strip().split(" ")[0].rstrip("+").upper() if state.strip() else ""
    for ours, theirs in table.items():
        if word in theirs:
            return ours
    return "unknown"


def query(argv: list[str], env: dict[str, str]) -> str:
    """Run a status command; its stdout, or '' if it is missing or fails."""
    try:
        proc = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return ""
    return proc.stdout.strip() if proc.returncode == 0 else ""


def run_cli(argv: list[str], job: Job, env: dict[str, str], stdin: str | None = None) -> str:
    """Run a scheduler command for ``job``; return stdout or raise RuntimeError quoting stderr."""
    try:
        proc = subprocess.run(
            argv, cwd=job.workdir, env=env, input=stdin, capture_output=True, text=True, timeout=120
        )
    except (OSError, subprocess.SubprocessError) as exc:
        raise RuntimeError(f"{argv[0]} could not submit job {job.name!r}: {exc}") from exc
    if proc.returncode != 0:
        raise RuntimeError(
            f"{argv[0]} failed to submit job {job.name!r} (exit {proc.returncode}): "
            f"{proc.stderr.strip() or proc.stdout.strip() or '(no output)'}"
        )
    return proc.stdout


def last_line(stdout: str) -> str:
    """The last line of a command's output, stripped ('' for none)."""
    text = stdout.strip()
    return text.splitlines()[-1].strip() if text else ""


class Scheduler:
    """One batch system. Subclasses set the attributes and implement the four methods."""

    #: The name users give (``--scheduler``), the manifest and ``job.json`` record.
    name: str = ""
    #: The environment variable that holds the job id inside a running job (None: no batch job).
    job_id_env: str | None = None
    #: The MPI launcher a job of several ranks uses unless ``--launcher`` names another
    #: (None: the engine's own mpirun).
    launcher: str | None = None
    #: Whether :meth:`submit` runs the job to its end before it returns (the local runner): the
    #: campaign's submission then checks that every run finished.
    runs_at_once: bool = False

    def directives(self, job: Job, deps: list[str]) -> list[str]:
        """The scheduler's lines for ``job``, run after the jobs whose ids are ``deps``."""
        raise NotImplementedError

    def submit_argv(self, script: Path) -> tuple[list[str], str | None]:
        """The command that submits ``script`` (run in the job's workdir) and what it reads on stdin."""
        raise NotImplementedError

    def parse_id(self, stdout: str) -> str:
        """The job id in what the submit command printed ('' when there is none)."""
        raise NotImplementedError

    def state(self, job_id: str, env: dict[str, str]) -> str:
        """The job's state as one of granwall's ``STATES``, from the scheduler's own commands."""
        raise NotImplementedError

    def launch_args(self, ranks: int, wheel_mpich: bool, threads: int = 1) -> list[str] | None:
        """Arguments after :attr:`launcher` that start ``ranks`` ranks of ``threads`` cores each
        when the launcher is the scheduler's own (srun, flux; ``wheel_mpich``: the lammps wheel's
        MPICH runs them); None for a cluster's mpiexec, whose flags the engine knows."""
        return None

    def running_job_id(self, environ) -> str | None:
        """The id of the job this process runs in, from its environment (None: not in one)."""
        return (environ.get(self.job_id_env) or None) if self.job_id_env else None

    def submit(self, job: Job, script: Path, env: dict[str, str], deps: list[str]) -> str:
        """Hand the written ``script`` of ``job`` to the scheduler; its job id (RuntimeError if none)."""
        argv, stdin = self.submit_argv(script)
        out = run_cli(argv, job, env, stdin=stdin)
        try:
            return check_job_id(self.parse_id(out))
        except ValueError:
            raise RuntimeError(f"cannot read a job id for {job.name!r} from {self.name} output "
                               f"{out.strip()!r}") from None
