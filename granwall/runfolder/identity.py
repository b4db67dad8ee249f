"""What a run is: its resolved parameters, the commands of its rendered deck and the versions
of granwall and LAMMPS that run it. A finished run whose identity no longer matches what its
campaign renders today is *stale*: it is shown as such and never reused silently.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

from pydantic import BaseModel, ConfigDict

import granwall

from granwall.model.campaign import digest


def deck_commands(text: str) -> str:
    """The commands of a deck, comments, blank lines and spacing aside (what LAMMPS executes)."""
    lines = []
    for line in text.splitlines():
        code = line.split("#", 1)[0] if not line.lstrip().startswith("print") else line
        words = code.split()
        if words:
            lines.append(" ".join(words))
    return "\n".join(lines)


class Identity(BaseModel):
    """The parts of a run's identity, each a short hash or a version, and their joint key."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    key: str
    params: str
    deck: str
    granwall: str
    lammps: str
    packing: str | None = None  # a motion run's packing identity key

    def differences(self, other: "Identity") -> list[str]:
        """Which parts differ from ``other`` (e.g. ['deck', 'lammps'])."""
        return [k for k in ("params", "deck", "granwall", "lammps", "packing") if getattr(self, k) != getattr(other, k)]


def identity(params: dict, deck_text: str, granwall: str, lammps: str, packing: str | None = None) -> Identity:
    """The identity of a run with resolved ``params``, rendered deck ``deck_text`` and versions."""
    return from_parts(digest(params), digest(deck_commands(deck_text)), granwall, lammps, packing)


def from_parts(params: str, deck: str, granwall: str, lammps: str, packing: str | None = None) -> Identity:
    """The identity of digests ``params`` and ``deck`` and the versions (what :func:`identity` hashes)."""
    parts = {"params": params, "deck": deck, "granwall": str(granwall), "lammps": str(lammps), "packing": packing}
    return Identity(key=digest(parts, 16), **parts)


def git_commit(package_dir: Path | None = None) -> str:
    """The commit of the source tree granwall is imported from (``git rev-parse HEAD``), with
    " (working tree modified)" when its package or templates differ from that commit; "unknown"
    when granwall is not a tracked file of a git checkout (an installed wheel) or git is missing."""
    where = Path(package_dir or Path(granwall.__file__).resolve().parent)

    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(where), *args], capture_output=True, text=True,
                              timeout=20, check=True).stdout.strip()

    try:
        git("ls-files", "--error-unmatch", "__init__.py")  # granwall itself is tracked here
        commit = git("rev-parse", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no", "--", ".", "../templates")
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return commit + (" (working tree modified)" if dirty else "")
