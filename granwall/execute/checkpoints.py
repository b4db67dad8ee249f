"""Recording each checkpoint once LAMMPS has written it, and choosing the one to resume from.

Decks write ``checkpoint.a.restart`` and ``checkpoint.b.restart`` alternately (``restart N a b``).
While LAMMPS runs, granwall looks at them at every poll: a file this try wrote that has not
changed for ``SETTLED`` seconds has its step read from its header, and its size, SHA-256, step and the run's identity key go into
the manifest (``checkpoints``). A resume uses only a file that still matches its record, newest
step first: a damaged file, another run's file or one never recorded (the run died while
writing it, or within ``SETTLED`` s after) is skipped with a note, then the older one, then the
run starts over.
"""

from __future__ import annotations

import struct
import time
from pathlib import Path

from granwall.runfolder import RunFolder
from granwall.runfolder.files import CHECKPOINTS
from granwall.runfolder.integrity import checkpoint_problem, record

#: Seconds a checkpoint file must stay unchanged before it is recorded (a file recorded while
#: still being written is caught at resume: LAMMPS must read it, else the older one is used).
SETTLED = 0.2


class CheckpointWatcher:
    """Records the checkpoints LAMMPS writes in ``folder`` after ``since_ns`` (wall clock, ns)."""

    def __init__(self, folder: RunFolder, identity_key: str, since_ns: int):
        self.folder, self.key, self.since = folder, identity_key, since_ns
        self.seen: dict[str, tuple[int, int]] = {}

    def poll(self) -> None:
        """Record every checkpoint that is new, settled and readable."""
        for name in CHECKPOINTS:
            path = self.folder.file(name)
            try:
                st = path.stat()
            except FileNotFoundError:
                continue
            sig = (st.st_size, st.st_mtime_ns)
            if st.st_mtime_ns < self.since or self.seen.get(name) == sig:
                continue
            if time.time_ns() - st.st_mtime_ns < SETTLED * 1e9:
                continue
            self.seen[name] = sig
            self._record(name, sig)

    def _record(self, name: str, sig: tuple[int, int]) -> None:
        from granwall.execute.resume import restart_step  # noqa: PLC0415 - resume imports this module

        path = self.folder.file(name)
        before = record(path)
        step = header_step(path)
        if step is None:  # not a header this parser knows (another engine's format): ask LAMMPS
            step, _ = restart_step(path)
        st = path.stat()
        if step is None or (st.st_size, st.st_mtime_ns) != sig or record(path) != before:
            return  # unreadable, or LAMMPS rewrote it meanwhile: looked at again at the next poll
        m = self.folder.manifest()
        entry = before | {"step": step, "identity": self.key, "mtime_ns": sig[1]}
        self.folder.update(checkpoints={**m.model_dump(mode="json")["checkpoints"], name: entry})


#: Header flags of a LAMMPS restart file (write_restart.h): strings, and the time step.
_STRINGS, _NTIMESTEP, _BIGINT = (0, 4), 5, 3


def header_step(path: Path) -> int | None:
    """The time step in the header of LAMMPS restart file ``path`` (magic string, endianness,
    format revision, then flag-value pairs up to NTIMESTEP), read in Python in microseconds;
    None when the header is not one this reader knows (the caller then asks LAMMPS)."""
    try:
        data = path.read_bytes()[:4096]
        if not data.startswith(b"LammpS RestartT\0") or struct.unpack_from("<i", data, 16)[0] != 1:
            return None
        pos, bigint = 24, 8
        while pos < len(data) - 8:
            flag, value = struct.unpack_from("<ii", data, pos)
            pos += 8
            if flag == _NTIMESTEP:
                return struct.unpack_from("<q" if bigint == 8 else "<i", data, pos - 4)[0]
            if flag in _STRINGS:
                pos += value
            elif flag == _BIGINT:
                bigint = value
    except (OSError, struct.error):
        return None
    return None


def verified(folder: RunFolder, manifest) -> tuple[list, list[str]]:
    """([(path, step)] of the checkpoints that match their record, newest step first; notes on
    every other one, why it is skipped)."""
    good, notes = [], []
    for name in CHECKPOINTS:
        path = folder.file(name)
        if not path.exists():
            continue
        rec = manifest.checkpoints.get(name)
        why = checkpoint_problem(path, rec, manifest.identity.key, header_step(path))
        if why:
            notes.append(f"checkpoint {name} skipped: {why}")
        else:
            good.append((path, rec.step))
    return sorted(good, key=lambda g: g[1], reverse=True), notes
