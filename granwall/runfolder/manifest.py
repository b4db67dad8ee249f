"""The typed manifest of a run folder: status, identity, versions, timings and stage results.

Units: times in tau, steps in LAMMPS steps, wall displacements (travel) in d, wall-clock
seconds in s, throughput in M atom-steps/s.
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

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
    quiescent: bool | None = None
    travel: float = 0.0  # side-wall displacement since the packing (d) at the stage's end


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

    def stage(self, label: str) -> StageResult | None:
        return next((s for s in self.stages if s.label == label), None)
