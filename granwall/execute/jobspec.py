"""One batch job as data: its command, working directory, resources and dependencies, validated.

A :class:`Job` is a command (an argv list, never a shell string) to run in a working directory,
with :class:`Resources` and the names of jobs it must wait for. Every value is checked here,
before any scheduler module turns it into directives (``granwall.execute.schedulers``): values
that reach a directive line (names, partitions, accounts, memory) against strict patterns,
because the scheduler parses those lines, not bash.
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

#: What granwall calls the state of a job, whatever the scheduler (its own words are mapped onto these).
STATES = ("pending", "running", "done", "failed", "unknown")

_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,127}")
_CONTROL_RE = re.compile(r"[\x00-\x08\x0a-\x1f\x7f]")  # tab allowed; newline, CR, NUL ... not
_ENV_KEY_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_WALLTIME_RE = re.compile(r"(?:(\d+)-)?(\d+):(\d\d):(\d\d)")
_MEMORY_RE = re.compile(r"(\d+)([KMGT]?)B?", re.IGNORECASE)
_DIRECTIVE_VALUE_RE = re.compile(r"[A-Za-z0-9_.:+@=,/-]+")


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


def walltime_seconds(walltime: str) -> int:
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


def walltime_minutes(walltime: str) -> int:
    """``walltime`` (HH:MM:SS or D-HH:MM:SS) in whole minutes, rounded up (LSF's -W, Flux's -t)."""
    return -(-walltime_seconds(walltime) // 60)


def parse_memory(memory: str) -> tuple[int, str]:
    """Parse ``4G`` / ``4096M`` / ``512`` (MiB) into (amount, unit letter)."""
    match = _MEMORY_RE.fullmatch(memory.strip()) if isinstance(memory, str) else None
    if not match or int(match.group(1)) == 0:
        raise ValueError(f"invalid memory {memory!r}: expected e.g. 512M, 4G (a bare number is MiB)")
    return int(match.group(1)), (match.group(2) or "M").upper()


def _check_directive_value(what: str, value: str | None) -> None:
    """Reject values that could break out of a directive line."""
    if value is not None and not (isinstance(value, str) and _DIRECTIVE_VALUE_RE.fullmatch(value)):
        raise ValueError(f"invalid {what} {value!r}: allowed characters are [A-Za-z0-9_.:+@=,/-]")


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
        walltime_seconds(self.walltime)
        _check_directive_value("partition", self.partition)
        _check_directive_value("account", self.account)
        if self.memory is not None:
            parse_memory(self.memory)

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
