"""Reading a run folder: manifest, parameters, slab profiles, thermo log, contact and atom dumps.

Units are LAMMPS ``lj`` with d = m = g = 1: lengths in d, times in tau, forces in mg. Nothing
here writes: every reader opens its file read-only. Profile files are ``fix ave/time mode
vector`` output (per slab: count, sum of the per-atom pair virial zz in mg d, sum of the side
wall's vertical force in mg). The thermo columns of granwall decks are equal-style variables
(``v_*``), which LAMMPS never normalises by the atom count; ``thermo_modify norm no`` is set
too, so the log holds totals (see "A trap in reading totals" in the LAMMPS notes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import pandas as pd

from granwall.analysis.dumps import (WALL_COLUMNS, Snapshot, box_lower_corner, read_atoms,  # noqa: F401 - re-exported
                                     read_pairs, read_snapshot)
from granwall.deck import liggghts
from granwall.model.schema import MoveWall
from granwall.runfolder import DamagedFile, Outdir, RunFolder
from granwall.runfolder.files import LOG
from granwall.runfolder.outdir import ANALYSIS  # noqa: F401 - the analysis folder, re-exported



@dataclass
class Run:
    """What the analysis reads of one run folder: its manifest (validated by RunFolder, here as
    a plain dict), its parameters (the resolved Scene as a dict) and its outputs, each checked
    against the manifest's record before it is read. A damaged folder has status 'damaged: ...'."""

    path: Path
    manifest: dict
    params: dict
    folder: RunFolder | None = None
    _checked: dict = field(default_factory=dict, repr=False)

    @property
    def name(self) -> str:
        return self.manifest.get("name") or self.path.name

    @property
    def kind(self) -> str:
        return self.manifest.get("kind", "packing")

    @property
    def status(self) -> str:
        return self.manifest.get("status", "unknown")

    @property
    def stages(self) -> list[dict]:
        return list(self.manifest.get("stages") or [])

    @property
    def timestep(self) -> float:
        """Integration step dt (tau)."""
        return float(self.manifest.get("timestep") or self.params.get("timestep", 1e-4))

    @property
    def radius(self) -> float:
        """Side wall radius R (d)."""
        return float(self.params["container"]["radius"])

    @property
    def base_top(self) -> float:
        """Top of the frozen rough base (d)."""
        return float(self.params.get("base", {}).get("thickness", 2.0))

    @property
    def grain_mass(self) -> float:
        """Mass of one grain (m): density (m/d^3) x pi/6 d^3."""
        p = self.params.get("particles", {})
        diameter = float(p.get("diameter", 1.0))
        return float(p.get("density", 6.0 / math.pi)) * math.pi / 6.0 * diameter**3

    @property
    def diameter(self) -> float:
        return float(self.params.get("particles", {}).get("diameter", 1.0))

    @property
    def mu(self) -> float:
        return float(self.params.get("contact", {}).get("mu", 0.5))

    @property
    def mu_wall(self) -> float:
        """The side wall's friction in this run's states: a motion run's protocol.move_wall.mu_wall
        when given (the motion's own), else contact.mu_wall."""
        motion = (self.move or {}).get("mu_wall") if self.kind == "motion" else None
        return float(motion if motion is not None else self.params.get("contact", {}).get("mu_wall", 0.5))

    @property
    def slab(self) -> float:
        """Profile slab thickness dz (d)."""
        return float(((self.params.get("observe") or {}).get("profiles") or {}).get("slab", 1.0))

    @property
    def move(self) -> dict | None:
        """The first move_wall stage of the protocol (wall_velocity in d/tau, time in tau); None for a
        packing run (its params hold the whole scene, but its wall never moved)."""
        if self.kind != "motion":
            return None
        return next((s for s in self.params.get("protocol", []) if s.get("stage") == "move_wall"), None)

    @property
    def wall_velocity(self) -> float | None:
        """Wall velocity v_s (d/tau) of the first move_wall stage; None for a packing run."""
        return None if self.move is None else float(self.move["wall_velocity"])

    @property
    def move_time(self) -> float | None:
        """Duration t_s (tau) of the first wall movement."""
        m = self.move
        if m is None:
            return None
        return float(m["time"]) if m.get("time") else float(m["distance"]) / abs(float(m["wall_velocity"]))

    @cached_property
    def move_spec(self) -> MoveWall | None:
        """The first move_wall stage, validated; None for a packing run."""
        m = self.move
        return None if m is None else MoveWall.model_validate({k: v for k, v in m.items() if v is not None})

    def wall_displacement(self, t: float) -> float:
        """Side-wall displacement (d) a time t (tau) after the first movement began (its
        deceleration included, move_wall.stop_time); 0 for a packing run."""
        return 0.0 if self.move_spec is None else self.move_spec.displacement(t)

    def stage(self, label: str) -> dict | None:
        return next((s for s in self.stages if s.get("label") == label), None)

    def file(self, label: str, kind: str) -> Path:
        """``<label>.<kind>`` in the run folder (kind: profile.dat, pairs.dump, atoms.dump, series.dat),
        checked against what the manifest says the run wrote: DamagedFile when it is shorter, longer,
        changed, or missing although written. A file the run never wrote is returned as a path that
        does not exist."""
        name = f"{label}.{kind}"
        if name not in self._checked:
            recorded = name in (self.manifest.get("outputs") or {})
            if self.folder is not None and (recorded or (self.path / name).exists()):
                self.folder.output(name, self._typed)
            self._checked[name] = True
        return self.path / name

    @cached_property
    def _typed(self):
        return self.folder.manifest()

    def labels(self) -> list[str]:
        """Stage labels (in order) that have a profile or atoms dump at their end."""
        out = []
        for s in self.stages:
            label = s.get("label")
            if label and (self.file(label, "profile.dat").exists() or self.file(label, "atoms.dump").exists()):
                out.append(label)
        return out

    @property
    def profile_slabs(self) -> int | None:
        """Slabs per profile block, as the manifest says the deck writes them."""
        return self.manifest.get("profile_slabs")

    @cached_property
    def log(self) -> pd.DataFrame:
        """Thermo rows of every log of the run (interrupted tries first): for a step printed by
        two tries the later one is kept, as within one log. A resumed try prints the checkpoint's
        step after the same fresh force evaluation that the uninterrupted run made there at the
        start of its next segment, so the rows equal the uninterrupted run's."""
        logs = self.folder.logs() if self.folder is not None else [self.path / LOG]
        frames = [read_log(p) for p in logs if p.exists()]
        frames = [f for f in frames if len(f)]
        if not frames:
            return pd.DataFrame()
        log = pd.concat(frames, ignore_index=True).drop_duplicates("Step", keep="last")
        return log.sort_values("Step").reset_index(drop=True)


def load_run(path: Path) -> Run:
    """The Run in folder ``path``; a folder whose manifest or parameters are damaged reads as a
    Run with status 'damaged: <file>: <reason>' and no parameters."""
    folder = RunFolder(path)
    try:
        manifest = folder.manifest().model_dump(mode="json")
        folder.params()
    except DamagedFile as exc:
        return Run(folder.path, {"name": folder.name, "status": str(exc)}, {}, None)
    return Run(folder.path, manifest, folder.raw_params(), folder)


def discover_runs(outdir: Path) -> list[Run]:
    """Every run folder of the outdir's campaign (all run folders when it has no campaign.json)."""
    out = Outdir(outdir)
    members = out.members()
    return [load_run(f.path) for f in out.folders() if members is None or f.name in members]


@dataclass(frozen=True)
class ProfileBlock:
    """One block of a profile file: its step and per-slab columns slab (1-based), count,
    szz (sum of per-atom pair virial zz, mg d, < 0 in compression), wall_fz (mg; NaN if absent)."""

    step: int
    table: pd.DataFrame


def read_profile(path: Path, slabs: int | None = None) -> list[ProfileBlock]:
    """All blocks of a ``fix ave/time mode vector`` profile or series file, by step. ``slabs``:
    rows every block must have; a short, ragged or unparsable file raises DamagedFile."""
    try:
        return _profile_blocks(Path(path), slabs)
    except (ValueError, IndexError) as exc:
        raise DamagedFile(path, f"not a complete profile file ({exc})") from None


def _profile_blocks(path: Path, slabs: int | None) -> list[ProfileBlock]:
    lines = [ln.split() for ln in path.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    blocks, i = [], 0
    while i < len(lines):
        step, nrows = int(lines[i][0]), int(lines[i][1])
        if slabs is not None and nrows != slabs:
            raise ValueError(f"block at step {step} has {nrows} slabs, the deck writes {slabs}")
        body = lines[i + 1:i + 1 + nrows]
        if len(body) < nrows or len({len(r) for r in body}) > 1:
            raise ValueError(f"block at step {step} is cut short ({len(body)} of {nrows} rows)")
        rows = np.array(body, dtype=float)
        i += 1 + nrows
        if rows.size == 0:
            rows = np.zeros((0, 4))
        if rows.shape[1] < 4:
            rows = np.column_stack([rows, np.full(len(rows), np.nan)])
        table = pd.DataFrame({"slab": rows[:, 0].astype(int), "count": rows[:, 1],
                              "szz": rows[:, 2], "wall_fz": rows[:, 3]})
        blocks.append(ProfileBlock(step, table))
    # a resumed run that appended a step again: the first (uninterrupted) block of a step wins
    first: dict[int, ProfileBlock] = {}
    for b in blocks:
        first.setdefault(b.step, b)
    return [first[step] for step in sorted(first)]


def read_log(path: Path) -> pd.DataFrame:
    """Thermo rows of a LAMMPS log (all runs), one row per step (the last printing wins)."""
    frames, header = [], None
    rows: list[list[float]] = []
    for line in Path(path).read_text(errors="replace").splitlines():
        words = line.split()
        if words[:1] == ["Step"]:
            if header is not None:
                frames.append(pd.DataFrame(rows, columns=header))
            header, rows = liggghts.thermo_names(words), []  # LIGGGHTS cuts names: read them as LAMMPS'
            continue
        if header is None:
            continue
        if len(words) == len(header) and _numeric(words):
            rows.append([float(w) for w in words])
        elif line.startswith("Loop time"):  # warnings inside a run are skipped, not an end
            frames.append(pd.DataFrame(rows, columns=header))
            header, rows = None, []
    if header is not None:
        frames.append(pd.DataFrame(rows, columns=header))
    frames = [f for f in frames if len(f)]
    if not frames:
        return pd.DataFrame()
    log = pd.concat(frames, ignore_index=True)
    log["Step"] = log["Step"].astype(np.int64)
    return log.drop_duplicates("Step", keep="last").sort_values("Step").reset_index(drop=True)


def _numeric(words: list[str]) -> bool:
    try:
        [float(w) for w in words]
    except ValueError:
        return False
    return True


def thermo_at(log: pd.DataFrame, step: int) -> dict:
    """The last thermo row at or before ``step`` as a dict (empty if none)."""
    if log.empty:
        return {}
    rows = log[log["Step"] <= step]
    return {} if rows.empty else rows.iloc[-1].to_dict()
