"""Reading a run folder: manifest, parameters, slab profiles, thermo log, contact and atom dumps.

Units are LAMMPS ``lj`` with d = m = g = 1: lengths in d, times in tau, forces in mg. Nothing
here writes: every reader opens its file read-only. Profile files are ``fix ave/time mode
vector`` output (per slab: count, sum of the per-atom pair virial zz in mg d, sum of the side
wall's vertical force in mg). The thermo columns of granwall decks are equal-style variables
(``v_*``), which LAMMPS never normalises by the atom count; ``thermo_modify norm no`` is set
too, so the log holds totals (see "A trap in reading totals" in the LAMMPS notes).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import pandas as pd

from granwall.analysis.dumps import (WALL_COLUMNS, Snapshot, box_lower_corner, read_atoms,  # noqa: F401 - re-exported
                                     read_pairs, read_snapshot)
from granwall.deck import liggghts
from granwall.model.schema import MoveWall, ProfilesObs, Scene
from granwall.runfolder import DamagedFile, Manifest, Outdir, RunFolder
from granwall.runfolder.manifest import StageResult
from granwall.runfolder.files import ANALYSIS, ATOMS, LOG, PROFILE, stage_file  # noqa: F401 - ANALYSIS re-exported



@dataclass
class Run:
    """What the analysis reads of one run folder: its manifest and its scene as RunFolder validated
    them (granwall.runfolder.Manifest, granwall.model.schema.Scene: every default is theirs), params.json
    as written (for the provenance table) and its outputs, each checked against the manifest's record
    before it is read. A damaged folder has no manifest nor scene, and status 'damaged: ...'."""

    path: Path
    manifest: Manifest | None
    scene: Scene | None
    params: dict = field(default_factory=dict)
    folder: RunFolder | None = None
    damage: str | None = None
    _checked: dict = field(default_factory=dict, repr=False)

    @property
    def name(self) -> str:
        return self.manifest.name if self.manifest is not None else self.path.name

    @property
    def kind(self) -> str:
        """The kind the manifest says: "packing" (a pour and settle) or "motion" (a wall movement from one)."""
        return self.manifest.kind if self.manifest is not None else "packing"

    @property
    def is_motion(self) -> bool:
        """A wall-movement run (its packing is ``packing``); else a packing run."""
        return self.kind == "motion"

    @property
    def packing(self) -> str | None:
        """A motion run's packing run (folder name); None for a packing run."""
        return self.manifest.packing if self.manifest is not None else None

    @property
    def status(self) -> str:
        return self.manifest.status if self.manifest is not None else self.damage

    @property
    def stages(self) -> list[StageResult]:
        return list(self.manifest.stages) if self.manifest is not None else []

    @property
    def timestep(self) -> float:
        """Integration step dt (tau)."""
        return self.manifest.timestep

    @property
    def radius(self) -> float:
        """Side wall radius R (d)."""
        return self.scene.container.radius

    @property
    def base_top(self) -> float:
        """Top of the frozen rough base (d)."""
        return self.scene.base.thickness

    @property
    def grain_mass(self) -> float:
        """Mass of one grain (m)."""
        return self.scene.particles.mass

    @property
    def diameter(self) -> float:
        return self.scene.particles.diameter

    @property
    def mu(self) -> float:
        return self.scene.contact.mu

    @property
    def mu_wall(self) -> float:
        """The side wall's friction in this run's states: a motion run's protocol.move_wall.mu_wall
        when given (the motion's own), else contact.mu_wall."""
        return self.scene.motion_mu_wall if self.is_motion else self.scene.contact.mu_wall

    @property
    def slab(self) -> float:
        """Profile slab thickness dz (d)."""
        return (self.scene.observe.profiles or ProfilesObs()).slab

    @property
    def move_spec(self) -> MoveWall | None:
        """The first move_wall stage of the protocol; None for a packing run (its scene holds the whole
        protocol, but its wall never moved)."""
        if not self.is_motion:
            return None
        return next((s for s in self.scene.protocol if isinstance(s, MoveWall)), None)

    @property
    def wall_velocity(self) -> float | None:
        """Wall velocity v_s (d/tau) of the first move_wall stage; None for a packing run."""
        return None if self.move_spec is None else float(self.move_spec.wall_velocity)

    @property
    def move_time(self) -> float | None:
        """Duration t_s (tau) of the first wall movement."""
        return None if self.move_spec is None else float(self.move_spec.duration)

    def wall_displacement(self, t: float) -> float:
        """Side-wall displacement (d) a time t (tau) after the first movement began (its
        deceleration included, move_wall.stop_time); 0 for a packing run."""
        return 0.0 if self.move_spec is None else self.move_spec.displacement(t)

    def stage(self, label: str) -> StageResult | None:
        return self.manifest.stage(label) if self.manifest is not None else None

    def file(self, label: str, kind: str) -> Path:
        """``<label>.<kind>`` in the run folder (kind: runfolder.files.PROFILE, PAIRS, ATOMS, SERIES),
        checked against what the manifest says the run wrote: DamagedFile when it is shorter, longer,
        changed, or missing although written. A file the run never wrote is returned as a path that
        does not exist."""
        name = stage_file(label, kind)
        if name not in self._checked:
            recorded = name in self.manifest.outputs
            if self.folder is not None and (recorded or (self.path / name).exists()):
                self.folder.output(name, self.manifest)
            self._checked[name] = True
        return self.path / name

    def labels(self) -> list[str]:
        """Stage labels (in order) that have a profile or atoms dump at their end."""
        out = []
        for s in self.stages:
            label = s.label
            if label and (self.file(label, PROFILE).exists() or self.file(label, ATOMS).exists()):
                out.append(label)
        return out

    @property
    def profile_slabs(self) -> int | None:
        """Slabs per profile block, as the manifest says the deck writes them."""
        return self.manifest.profile_slabs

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
        manifest, scene = folder.manifest(), folder.params()
    except DamagedFile as exc:
        return Run(folder.path, None, None, damage=str(exc))
    return Run(folder.path, manifest, scene, folder.raw_params(), folder)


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
