"""What a run is: its resolved parameters, the commands of its rendered deck and the versions
of granwall and LAMMPS that run it. A finished run whose identity no longer matches what its
campaign renders today is *stale*: it is shown as such and never reused silently.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict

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
    parts = {"params": digest(params), "deck": digest(deck_commands(deck_text)), "granwall": str(granwall),
             "lammps": str(lammps), "packing": packing}
    return Identity(key=digest(parts, 16), **parts)
