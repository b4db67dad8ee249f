"""Batch submission of granwall runs through small, well-tested script templates.

A :class:`Job` is a command (an argv list, never a shell string) to run in a
working directory, with resources and the names of jobs it must wait for.
:func:`render_script` turns it into a bash script for one of
:data:`SCHEDULERS`; :func:`submit` writes the scripts into the jobs' working
directories and hands them to ``sbatch`` / ``qsub`` / ``bsub``, or runs them
one after the other with ``bash`` for ``"local"``; :func:`job_state` asks the
scheduler how a job is doing.

Safety rules the templates keep:

* every value that reaches the shell (workdir, command arguments, environment
  values) is quoted with :func:`shlex.quote`;
* values placed in scheduler directives (job names, partitions, accounts,
  memory, dependency ids) are validated against strict patterns, because
  directive lines are parsed by the scheduler, not by bash;
* scripts are written atomically (temporary file + :func:`os.replace`);
* a job's ``setup`` lines (``module load ...``, ``source venv/bin/activate``: the user's own
  lines for their own job script, from the submit profile) are the one exception: they run
  as shell, verbatim, before the command, and are only checked to be single-line text
  without NUL or control characters (:func:`validate_setup`).
"""

from __future__ import annotations

import hashlib
import itertools
import math
import os
import re
import shlex
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from granwall.execute.jobstate import LOCAL_STATES as _LOCAL_STATES
from granwall.execute.jobstate import SCHEDULERS
from granwall.execute.jobstate import check_job_id as _check_job_id
from granwall.execute.jobstate import check_scheduler as _check_scheduler
from granwall.execute.jobstate import job_state  # noqa: F401 - part of this module's API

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

STATES = ("pending", "running", "done", "failed", "unknown")

_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,127}")
_CONTROL_RE = re.compile(r"[\x00-\x08\x0a-\x1f\x7f]")  # tab allowed; newline, CR, NUL ... not
_ENV_KEY_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_WALLTIME_RE = re.compile(r"(?:(\d+)-)?(\d+):(\d\d):(\d\d)")
_MEMORY_RE = re.compile(r"(\d+)([KMGT]?)B?", re.IGNORECASE)
_DIRECTIVE_VALUE_RE = re.compile(r"[A-Za-z0-9_.:+@=,/-]+")
# Paths that may appear verbatim in a directive line: no blanks, quotes, '#',
# '$', '%' (a Slurm filename pattern) or backslashes.
_DIRECTIVE_PATH_RE = re.compile(r"[A-Za-z0-9_./+,:=@~-]+")

_LOCAL_IDS = itertools.count(1)


# --------------------------------------------------------------------------
# Validation helpers
# --------------------------------------------------------------------------


def sanitize_name(text: str) -> str:
    """Turn free text into a valid job name: ``[A-Za-z0-9_.+-]``, starting alphanumeric
    (``+`` and ``-`` stay, so that a wall velocity's sign survives in ``v+0.1`` / ``v-0.1``).

    Other characters become ``_``; an empty or non-alphanumeric start gets a
    ``j`` prefix; the result is cut to 128 characters.
    """
    name = re.sub(r"[^A-Za-z0-9_.+-]", "_", str(text))
    if not name or not name[0].isalnum():
        name = "j" + name
    return name[:128]


def unique_name(text: str) -> str:
    """A job name for ``text`` that two different texts never share: :func:`sanitize_name`'s
    when it keeps every character, else its first 119 characters, '-' and 8 hex digits of the
    SHA-256 of ``text`` (a 64-character campaign name with a long run folder name still gives
    one name per run)."""
    name = sanitize_name(text)
    if name == str(text):
        return name
    return f"{name[:119]}-{hashlib.sha256(str(text).encode()).hexdigest()[:8]}"


def validate_name(name: str) -> str:
    """Return ``name`` if it is a valid job name, else raise :class:`ValueError`."""
    if not isinstance(name, str) or not _NAME_RE.fullmatch(name):
        raise ValueError(
            f"invalid job name {name!r}: use 1-128 characters from [A-Za-z0-9_.+-], "
            "starting with a letter or digit (see sanitize_name)"
        )
    return name


def validate_setup(lines) -> tuple[str, ...]:
    """``lines`` (a list of shell lines for the job script) as a tuple, else :class:`ValueError`.

    Each must be a non-empty single-line string without NUL or other control characters (a
    tab is fine); what it says is the user's business: it runs as shell in their own job.
    """
    if isinstance(lines, (str, bytes)) or not isinstance(lines, (list, tuple)):
        raise ValueError(f"invalid setup {lines!r}: expected a list of shell lines, e.g. ['module load lammps']")
    for i, line in enumerate(lines):
        if not isinstance(line, str) or not line.strip():
            raise ValueError(f"invalid setup[{i}] {line!r}: expected a non-empty line of shell text")
        if _CONTROL_RE.search(line):
            raise ValueError(f"invalid setup[{i}] {line!r}: one line only, without NUL or control characters")
    return tuple(lines)


def walltime_text(seconds: float) -> str:
    """``seconds`` rounded up to whole minutes as ``HH:MM:SS`` or ``D-HH:MM:SS``."""
    minutes = max(1, math.ceil(seconds / 60))
    days, hours, mins = minutes // 1440, minutes // 60 % 24, minutes % 60
    return f"{days}-{hours:02d}:{mins:02d}:00" if days else f"{hours:02d}:{mins:02d}:00"


def _walltime_seconds(walltime: str) -> int:
    """Parse ``HH:MM:SS`` or ``D-HH:MM:SS`` into seconds; raise ValueError if malformed."""
    match = _WALLTIME_RE.fullmatch(walltime) if isinstance(walltime, str) else None
    if not match:
        raise ValueError(f"invalid walltime {walltime!r}: expected HH:MM:SS or D-HH:MM:SS")
    days, hours, minutes, seconds = (int(g) if g else 0 for g in match.groups())
    if minutes > 59 or seconds > 59 or (match.group(1) and hours > 23):
        raise ValueError(f"invalid walltime {walltime!r}: a field is out of range")
    total = ((days * 24 + hours) * 60 + minutes) * 60 + seconds
    if total == 0:
        raise ValueError(f"invalid walltime {walltime!r}: must be longer than zero")
    return total


def _parse_memory(memory: str) -> tuple[int, str]:
    """Parse ``4G`` / ``4096M`` / ``512`` (MiB) into (amount, unit letter)."""
    match = _MEMORY_RE.fullmatch(memory.strip()) if isinstance(memory, str) else None
    if not match or int(match.group(1)) == 0:
        raise ValueError(f"invalid memory {memory!r}: expected e.g. 512M, 4G (a bare number is MiB)")
    return int(match.group(1)), (match.group(2) or "M").upper()


def _check_directive_value(what: str, value: str | None) -> None:
    """Reject values that could break out of a directive line."""
    if value is not None and not (isinstance(value, str) and _DIRECTIVE_VALUE_RE.fullmatch(value)):
        raise ValueError(f"invalid {what} {value!r}: allowed characters are [A-Za-z0-9_.:+@=,/-]")


# --------------------------------------------------------------------------
# Data model
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class Resources:
    """What one job asks the batch system for.

    ``walltime`` is ``HH:MM:SS`` or ``D-HH:MM:SS``; ``memory`` is per node,
    Slurm style (``512M``, ``4G``; a bare number is MiB).
    """

    nodes: int = 1
    tasks: int = 1
    cpus_per_task: int = 1
    walltime: str = "01:00:00"
    partition: str | None = None
    account: str | None = None
    memory: str | None = None

    def __post_init__(self) -> None:
        for what in ("nodes", "tasks", "cpus_per_task"):
            value = getattr(self, what)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"invalid {what} {value!r}: must be an integer >= 1")
        if self.tasks < self.nodes:
            raise ValueError(f"tasks ({self.tasks}) must be at least nodes ({self.nodes})")
        _walltime_seconds(self.walltime)
        _check_directive_value("partition", self.partition)
        _check_directive_value("account", self.account)
        if self.memory is not None:
            _parse_memory(self.memory)

    @property
    def tasks_per_node(self) -> int:
        """Tasks on each node (rounded up when tasks do not divide evenly)."""
        return math.ceil(self.tasks / self.nodes)


@dataclass(frozen=True)
class Job:
    """One batch job: run ``command`` (argv) in ``workdir`` after the jobs named in ``after``.

    ``setup`` lines run as shell, verbatim, just before the command (see :func:`validate_setup`).
    """

    name: str
    workdir: Path
    command: list[str]
    after: tuple[str, ...] = ()
    resources: Resources = Resources()
    env: dict[str, str] = field(default_factory=dict)
    setup: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        validate_name(self.name)
        object.__setattr__(self, "setup", validate_setup(self.setup))
        object.__setattr__(self, "workdir", Path(self.workdir))
        if isinstance(self.command, (str, bytes)) or not self.command:
            raise ValueError(f"job {self.name}: command must be a non-empty argv list, not {self.command!r}")
        if not all(isinstance(arg, str) for arg in self.command):
            raise ValueError(f"job {self.name}: every command argument must be a str")
        object.__setattr__(self, "after", tuple(validate_name(a) for a in self.after))
        if self.name in self.after:
            raise ValueError(f"job {self.name} cannot depend on itself")
        if not isinstance(self.resources, Resources):
            raise ValueError(f"job {self.name}: resources must be a Resources instance")
        object.__setattr__(self, "env", dict(self.env))
        for key, value in self.env.items():
            if not isinstance(key, str) or not _ENV_KEY_RE.fullmatch(key):
                raise ValueError(f"job {self.name}: invalid environment variable name {key!r}")
            if not isinstance(value, str):
                raise ValueError(f"job {self.name}: environment value for {key} must be a str")


@dataclass(frozen=True)
class Submitted:
    """What :func:`submit` did with one job (``job_id`` is None on a dry run)."""

    name: str
    job_id: str | None
    script_path: Path
    script_text: str


# --------------------------------------------------------------------------
# Rendering
# --------------------------------------------------------------------------


def script_name(scheduler: str) -> str:
    """File name of a job script inside its workdir: ``job.<scheduler>.sh``."""
    return f"job.{_check_scheduler(scheduler)}.sh"


def _directive_path(workdir: Path, filename: str) -> str:
    """Absolute path for an output directive, or just ``filename`` if the workdir is unsafe there.

    A relative name is resolved by the scheduler against the submission
    directory, which :func:`submit` sets to the job's workdir.
    """
    return str(workdir / filename) if _DIRECTIVE_PATH_RE.fullmatch(str(workdir)) else filename


def _slurm_directives(job: Job, deps: list[str]) -> list[str]:
    """``#SBATCH`` lines for ``job``."""
    res, wd = job.resources, job.workdir.absolute()
    lines = [
        f"--job-name={job.name}",
        f"--output={_directive_path(wd, job.name + '.%j.out')}",
        f"--error={_directive_path(wd, job.name + '.%j.err')}",
        f"--nodes={res.nodes}",
        f"--ntasks={res.tasks}",
        f"--cpus-per-task={res.cpus_per_task}",
        f"--time={res.walltime}",
    ]
    if res.partition:
        lines.append(f"--partition={res.partition}")
    if res.account:
        lines.append(f"--account={res.account}")
    if res.memory:
        amount, unit = _parse_memory(res.memory)
        lines.append(f"--mem={amount}{unit}")
    if deps:
        lines.append("--dependency=afterok:" + ":".join(deps))
    return ["#SBATCH " + line for line in lines]


def _pbs_walltime(walltime: str) -> str:
    """PBS wants ``HH:MM:SS`` with the days folded into the hours."""
    total = _walltime_seconds(walltime)
    return f"{total // 3600:02d}:{total // 60 % 60:02d}:{total % 60:02d}"


def _pbs_directives(job: Job, deps: list[str]) -> list[str]:
    """``#PBS`` lines for ``job`` (PBS Pro ``select`` syntax)."""
    res, wd = job.resources, job.workdir.absolute()
    pbs_name = job.name.replace("+", "p")  # PBS names: alphanumeric, '_', '.', '-'
    pbs_name = pbs_name if pbs_name[0].isalpha() else "j" + pbs_name  # and an alphabetic start
    chunk = (
        f"select={res.nodes}:ncpus={res.tasks_per_node * res.cpus_per_task}"
        f":mpiprocs={res.tasks_per_node}"
    )
    if res.cpus_per_task > 1:
        chunk += f":ompthreads={res.cpus_per_task}"
    if res.memory:
        amount, unit = _parse_memory(res.memory)
        chunk += f":mem={amount}{unit.lower()}b"
    lines = [
        f"-N {pbs_name}",
        f"-o {_directive_path(wd, job.name + '.pbs.out')}",
        f"-e {_directive_path(wd, job.name + '.pbs.err')}",
        f"-l {chunk}",
        f"-l walltime={_pbs_walltime(res.walltime)}",
    ]
    if res.partition:
        lines.append(f"-q {res.partition}")
    if res.account:
        lines.append(f"-A {res.account}")
    if deps:
        lines.append("-W depend=afterok:" + ":".join(deps))
    return ["#PBS " + line for line in lines]


def _lsf_walltime(walltime: str) -> str:
    """LSF ``-W`` takes ``H:MM``: round seconds up to the next minute."""
    minutes = math.ceil(_walltime_seconds(walltime) / 60)
    return f"{minutes // 60}:{minutes % 60:02d}"


def _lsf_directives(job: Job, deps: list[str]) -> list[str]:
    """``#BSUB`` lines for ``job`` (memory with units needs LSF >= 9.1)."""
    res, wd = job.resources, job.workdir.absolute()
    lines = [
        f"-J {job.name}",
        f"-o {_directive_path(wd, job.name + '.%J.out')}",
        f"-e {_directive_path(wd, job.name + '.%J.err')}",
        f"-n {res.tasks}",
        f"-W {_lsf_walltime(res.walltime)}",
    ]
    if res.nodes > 1:
        lines.append(f'-R "span[ptile={res.tasks_per_node}]"')
    if res.cpus_per_task > 1:
        lines.append(f'-R "affinity[core({res.cpus_per_task})]"')
    if res.partition:
        lines.append(f"-q {res.partition}")
    if res.account:
        lines.append(f"-P {res.account}")
    if res.memory:
        amount, unit = _parse_memory(res.memory)
        lines += [f"-M {amount}{unit}B", f'-R "rusage[mem={amount}{unit}B]"']
    if deps:
        lines.append('-w "' + " && ".join(f"done({d})" for d in deps) + '"')
    return ["#BSUB " + line for line in lines]


def _local_directives(job: Job, deps: list[str]) -> list[str]:
    """The local runner has no directives; record the dependencies as a comment."""
    return [f"# granwall local job {job.name}; runs after: {' '.join(deps) or '-'}"]


_DIRECTIVES = {
    "slurm": _slurm_directives,
    "pbs": _pbs_directives,
    "lsf": _lsf_directives,
    "local": _local_directives,
}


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
    _check_scheduler(scheduler)
    deps = [_check_job_id(d) for d in dependency_ids]
    if job.after and len(deps) != len(job.after):
        raise ValueError(
            f"job {job.name} runs after {len(job.after)} job(s) but got {len(deps)} dependency id(s)"
        )
    lines = ["#!/bin/bash", *_DIRECTIVES[scheduler](job, deps), *_body(job)]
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


def _run_cli(argv: list[str], job: Job, env: dict[str, str], stdin: str | None = None) -> str:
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


def _parse_id(scheduler: str, stdout: str, job: Job) -> str:
    """Extract the job id from sbatch --parsable / qsub / bsub output."""
    text = stdout.strip()
    if scheduler == "slurm":
        job_id = text.splitlines()[-1].split(";")[0].strip() if text else ""
    elif scheduler == "pbs":
        job_id = text.splitlines()[-1].strip() if text else ""
    else:
        match = re.search(r"Job <([^>]+)>", text)
        job_id = match.group(1) if match else ""
    try:
        return _check_job_id(job_id)
    except ValueError:
        raise RuntimeError(f"cannot read a job id for {job.name!r} from {scheduler} output {text!r}") from None


def _submit_batch(job: Job, scheduler: str, script: Path, env: dict[str, str]) -> str:
    """Hand one written script to sbatch / qsub / bsub; return its id."""
    if scheduler == "slurm":
        out = _run_cli(["sbatch", "--parsable", str(script)], job, env)
    elif scheduler == "pbs":
        out = _run_cli(["qsub", str(script)], job, env)
    else:  # bsub reads #BSUB directives only from a script given on stdin
        out = _run_cli(["bsub"], job, env, stdin=script.read_text(encoding="utf-8"))
    return _parse_id(scheduler, out, job)


def _run_local(job: Job, script: Path, env: dict[str, str]) -> str:
    """Run one script with bash, output to ``<name>.local.out/err``; return 'done' or 'failed'."""
    out, err = job.workdir / f"{job.name}.local.out", job.workdir / f"{job.name}.local.err"
    with open(out, "wb") as fout, open(err, "wb") as ferr:
        proc = subprocess.run(["bash", str(script)], cwd=job.workdir, env=env, stdout=fout, stderr=ferr)
    return "done" if proc.returncode == 0 else "failed"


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
    _check_scheduler(scheduler)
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
            ids[job.name] = _submit_one(job, scheduler, path, full_env, deps)
        except RuntimeError as exc:
            if ids:
                raise RuntimeError(f"{exc} [already submitted: {ids}]") from exc
            raise
        results.append(Submitted(job.name, ids[job.name], path, text))
    return results


def _submit_one(job: Job, scheduler: str, path: Path, env: dict[str, str], deps: list[str]) -> str:
    """Submit one job (or run it, for 'local'); return its id."""
    if scheduler != "local":
        return _submit_batch(job, scheduler, path, env)
    job_id = f"local-{next(_LOCAL_IDS)}"
    if any(_LOCAL_STATES.get(d) != "done" for d in deps):
        _LOCAL_STATES[job_id] = "failed"  # a dependency failed: never run
    else:
        _LOCAL_STATES[job_id] = "running"
        _LOCAL_STATES[job_id] = _run_local(job, path, env)
    return job_id


