"""The typed manifest of a run folder: status, identity, versions, timings and stage results.

Units: times in tau, steps in LAMMPS steps, wall displacements (travel) in d, wall-clock
seconds in s, throughput in M atom-steps/s.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from granwall.runfolder.identity import Identity

Status = Literal["pending", "running", "done", "failed"]


class StageResult(BaseModel):
    """One stage as the log reports it; stage-end keys (ke_pp, threshold, ...) are kept too."""

    model_config = ConfigDict(extra="allow")
    label: str
    kind: str
    begin_step: int
    end_step: int | None = None
    time: float = 0.0  # simulated time at the stage's end (tau)
    loop_seconds: float = 0.0
    matom_steps_per_s: float | None = None
    quiescent: bool | None = None  # E_k per grain <= threshold, or only free rattlers move (verdict 'rattlers')
    travel: float = 0.0  # side-wall displacement since the packing (d) at the stage's end

    @model_validator(mode="before")
    @classmethod
    def _rattlers_are_quiescent(cls, data):
        """One meaning of 'quiescent': a stage whose only motion is free rattlers (verdict
        'rattlers': the rest meets the criterion; each rattler touches at most one grain and
        carries no load) is quiescent. Manifests written before that rule read the same way."""
        if isinstance(data, dict) and data.get("verdict") == "rattlers" and data.get("quiescent") is False:
            data = data | {"quiescent": True}
        return data

    @property
    def n_rattlers(self) -> int:
        """Rattlers left moving at the stage's end (0 when none or not a quiescence stage)."""
        extra = self.model_extra or {}
        value = extra.get("rattlers")
        return int(value) if isinstance(value, (int, float)) and extra.get("verdict") == "rattlers" else 0

    def quiescence(self) -> str:
        """'' for a stage without a criterion, else 'quiescent', 'quiescent (N rattler(s) ...)'
        or 'not quiescent at its cap (E_k ... > ...)', the words status, manifest and report share."""
        return quiescence_words(self.model_dump())


def quiescence_words(stage: dict) -> str:
    """The state a stage ended in (see StageResult.quiescence), from its manifest entry."""
    if stage.get("quiescent") is None:
        return ""
    if stage.get("quiescent") is False:
        ke, limit = stage.get("ke_pp"), stage.get("threshold")
        return (f"not quiescent at its cap (E_k = {_g(ke)} > {_g(limit)} mgd per grain)")
    if stage.get("verdict") == "rattlers" and stage.get("rattlers"):
        n = int(stage["rattlers"])
        return (f"quiescent, {n} rattler{'s' if n != 1 else ''} excluded (free grain{'s' if n != 1 else ''}, "
                f"no load; the rest at E_k = {_g(stage.get('ke_pp_rest'))} mgd per grain)")
    return "quiescent"


def _g(value) -> str:
    return f"{value:.3g}" if isinstance(value, (int, float)) else "?"


class RunFailure(BaseModel):
    model_config = ConfigDict(extra="forbid")
    stage: str
    step: int
    reason: str


class OutputRecord(BaseModel):
    """A file the run wrote: its size and SHA-256, checked when the file is read."""

    model_config = ConfigDict(extra="forbid")
    bytes: int
    sha256: str


class CheckpointRecord(OutputRecord):
    """A checkpoint as granwall saw it once LAMMPS had written it: whose (identity key) and
    at which step, with its size and SHA-256; a resume uses only a file that still matches."""

    step: int
    identity: str
    mtime_ns: int = 0


class Manifest(BaseModel):
    """Everything a run folder says about its run (manifest.json)."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True)
    name: str
    state_point: str  # short hash of the resolved parameters: the folder's name ends in it
    identity: Identity
    kind: Literal["packing", "motion"]
    status: Status = "pending"
    deck: str
    packing: str | None = None  # a motion run's packing folder (sibling)
    overrides: dict = Field(default_factory=dict)
    timestep: float
    particles: int
    planned_stages: list[str] = Field(default_factory=list)
    profile_slabs: int | None = None  # rows of every profile block the deck writes
    stages: list[StageResult] = Field(default_factory=list)
    started: str | None = None
    finished: str | None = None
    command: list[str] = Field(default_factory=list)
    mpi_ranks: int = 1
    omp_threads: int = 1
    versions: dict = Field(default_factory=dict)
    pid: int | None = None
    pid_start: int | None = None  # the process' start time (/proc/<pid>/stat field 22, clock ticks)
    error: RunFailure | None = None
    batch_job: dict | None = None
    wall_seconds: float | None = None
    earlier_wall_seconds: float = 0.0
    resumed_from: dict | None = None
    resume_notes: list[str] = Field(default_factory=list)  # checkpoints skipped, restarts
    not_quiescent: list[str] = Field(default_factory=list)
    accepted_identity: str | None = None  # an identity key the user accepted for these results (--stale keep)
    outputs: dict[str, OutputRecord] = Field(default_factory=dict)
    inputs: dict[str, OutputRecord] = Field(default_factory=dict)  # params.json and the deck as written
    recorded_params: dict | None = None  # params.json as written (names what an edit changed)
    checkpoints: dict[str, CheckpointRecord] = Field(default_factory=dict)
    stopped: str | None = None  # a signal that stopped the run ("SIGINT at step 290000 in move_wall")
    warnings: list[str] = Field(default_factory=list)  # LAMMPS' WARNING lines, in order
    base: dict | None = None  # the frozen base as built: requested, placed, packing_fraction
    flags: list[str] = Field(default_factory=list)  # validity flags: why a result may not be trusted

    @model_validator(mode="before")
    @classmethod
    def _not_quiescent_from_stages(cls, data):
        """not_quiescent lists only stages that are not quiescent (a stage with only rattlers is)."""
        if isinstance(data, dict) and data.get("not_quiescent") and data.get("stages"):
            calm = {s.get("label") for s in data["stages"] if isinstance(s, dict)
                    and s.get("verdict") == "rattlers"}
            data = data | {"not_quiescent": [lb for lb in data["not_quiescent"] if lb not in calm]}
        return data

    def quiescence_note(self) -> str:
        """What status shows: the stages not quiescent at their caps, and those quiescent with
        rattlers (how many), e.g. 'not quiescent at cap: relax; quiescent with 1 rattler: settle'."""
        parts = []
        if self.not_quiescent:
            parts.append("not quiescent at cap: " + ", ".join(self.not_quiescent))
        rattling = [f"{s.label} ({s.n_rattlers})" for s in self.stages if s.quiescent and s.n_rattlers]
        if rattling:
            parts.append("quiescent with rattlers: " + ", ".join(rattling))
        return "; ".join(parts)

    def stage(self, label: str) -> StageResult | None:
        return next((s for s in self.stages if s.label == label), None)
