"""Following a running deck through its LAMMPS log: stage markers, thermo rows, errors, speed.

Decks print ``GRANWALL-STAGE begin|end <label> step S key value ...`` around every stage and
``GRANWALL-DONE`` at the end; LAMMPS prints ``Loop time of T on P procs for N steps with A
atoms`` after every run and ``ERROR: ...`` when it stops. Parsing the log works the same for
an in-process run, ``lmp -in`` and ``mpirun``.

A packing deck also prints ``GRANWALL-BASE layout L requested N placed M packing_fraction F
wall_gap G`` once its frozen base is built (``LogState.base``), and every stage-end marker holds
the base and floor loads (mg), the mobile grains on the flat floor and under the base
(``base_load``, ``floor_load``, ``floor_contacts``, ``under_base``) and, when contacts are
observed, the largest overlap (d) of the state it ends in (``overlap_end``; quiescence and
move_wall stages also give the largest seen since the deck began, impacts of the pour
included, as ``overlap_max``). Every LAMMPS
``WARNING`` line is kept, once, in order (``LogState.warnings``). ``run_flags`` turns what the
log measured into reasons to distrust a run.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from granwall.deck import liggghts
from granwall.model.physics import overlap_flag

_MARK = re.compile(r"^GRANWALL-STAGE (begin|end) (\S+) (.*)$")
_DONE = re.compile(r"^GRANWALL-DONE step (\d+)")
_LOOP = re.compile(r"^Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms")
_ERROR = re.compile(r"^(ERROR(?: on proc \d+)?: .*)$")
_BASE = re.compile(r"^GRANWALL-BASE (.*)$")
_WARNING = re.compile(r"^(WARNING(?: on proc \d+)?: .*?)\s*$")
_THERMO_HEAD = re.compile(r"^\s*Step\s+Time\s")


def _pairs(text: str) -> dict:
    words = text.split()
    out = {}
    for key, value in zip(words[::2], words[1::2]):
        try:
            out[key] = int(value)
        except ValueError:
            try:
                out[key] = float(value)
            except ValueError:
                out[key] = value
    return out


@dataclass
class StageRecord:
    label: str
    kind: str
    begin_step: int
    max_steps: int
    target: int = 0  # grains to insert (fill)
    end: dict = field(default_factory=dict)
    loop_seconds: float = 0.0
    atom_steps: float = 0.0
    procs: int = 1

    @property
    def done(self) -> bool:
        return bool(self.end)

    def to_dict(self, dt: float) -> dict:
        ke = self.end.get("ke_pp")
        out = {"label": self.label, "kind": self.kind, "begin_step": self.begin_step, "end_step": self.end.get("step"),
               "time": (self.end.get("step") or 0) * dt, "loop_seconds": round(self.loop_seconds, 3),
               "matom_steps_per_s": round(self.atom_steps / self.loop_seconds / 1e6, 3) if self.loop_seconds else None}
        extras = {k: v for k, v in self.end.items() if k != "step"}
        out.update(extras)
        if "threshold" in self.end and ke is not None:  # only free rattlers moving is quiescent (docs/rattlers.md)
            out["quiescent"] = ke <= self.end["threshold"] or self.end.get("verdict") == "rattlers"
        return out


@dataclass
class LogState:
    """What a (possibly still growing) log says so far."""

    stages: list[StageRecord] = field(default_factory=list)
    step: int = 0
    thermo: dict = field(default_factory=dict)
    columns: list[str] = field(default_factory=list)
    done: bool = False
    error: str | None = None
    base: dict = field(default_factory=dict)  # requested, placed, packing_fraction, layout, wall_gap
    warnings: list[str] = field(default_factory=list)  # every distinct LAMMPS WARNING line, in order

    def floor(self) -> dict:
        """{stage label: {floor_contacts, under_base, floor_load, base_load, overlap_max}} at stage ends."""
        keys = ("floor_contacts", "under_base", "floor_load", "base_load", "overlap_end", "overlap_max")
        return {s.label: {k: s.end[k] for k in keys if k in s.end} for s in self.stages if s.done}

    @property
    def current(self) -> StageRecord | None:
        return self.stages[-1] if self.stages else None


def parse_log(path: Path) -> LogState:
    """Parse the whole of ``path`` (a missing log is an empty state)."""
    state = LogState()
    try:
        text = path.read_text(errors="replace")
    except FileNotFoundError:
        return state
    for line in text.splitlines():
        _feed(state, line)
    return state


def _feed(state: LogState, line: str) -> None:
    if m := _MARK.match(line):
        info = _pairs(m.group(3))
        if m.group(1) == "begin":
            state.stages.append(StageRecord(m.group(2), str(info.get("kind", "")), info.get("step", 0),
                                            info.get("max_steps", 0), info.get("target", 0)))
        elif state.current is not None:
            state.current.end = info
    elif m := _LOOP.match(line):
        if state.current is not None:
            seconds, procs, nsteps, natoms = float(m[1]), int(m[2]), int(m[3]), int(m[4])
            state.current.loop_seconds += seconds
            state.current.atom_steps += nsteps * natoms
            state.current.procs = procs
    elif m := _DONE.match(line):
        state.done, state.step = True, int(m[1])
    elif m := _ERROR.match(line):
        state.error = state.error or m[1]
    elif m := _BASE.match(line):
        state.base = _pairs(m[1])
    elif m := _WARNING.match(line):
        if m[1] not in state.warnings:
            state.warnings.append(m[1])
    elif _THERMO_HEAD.match(line):
        state.columns = liggghts.thermo_names(line.split())  # LIGGGHTS cuts names: read them as LAMMPS'
    elif state.columns and line[:1] == " " and line.split() and line.split()[0].isdigit():
        values = line.split()
        if len(values) == len(state.columns):
            state.thermo = dict(zip(state.columns, map(_number, values)))
            state.step = int(values[0])


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return float("nan")


def progress(state: LogState, expected_steps: dict[str, int] | None = None) -> tuple[str, float]:
    """(stage label, fraction of that stage done) by simulated time: the steps the stage has run
    over the steps it is expected to take, ``expected_steps[label]`` if given (e.g. the plan's
    pour duration, granwall.model.plan.fill_steps), else its ``max_steps`` (a fill's max_time, a
    quiescence stage's cap, a move's duration), not by grains inserted (fix pour adds each
    batch at once, so that count jumps ahead of the time the pour takes)."""
    stage = state.current
    if stage is None:
        return ("setup", 0.0)
    if stage.done:
        return (stage.label, 1.0)
    total = (expected_steps or {}).get(stage.label) or stage.max_steps
    done = max(0, state.step - stage.begin_step)
    return (stage.label, min(1.0, done / max(total, 1)))


class LogFollower:
    """Reads a growing log incrementally: call ``poll()`` as often as you like."""

    def __init__(self, path: Path):
        self.path, self.offset, self.partial, self.state = path, 0, "", LogState()

    def poll(self) -> LogState:
        try:
            with self.path.open("r", errors="replace") as fh:
                fh.seek(self.offset)
                chunk = fh.read()
                self.offset = fh.tell()
        except FileNotFoundError:
            return self.state
        lines = (self.partial + chunk).split("\n")
        self.partial = lines.pop()
        for line in lines:
            _feed(self.state, line)
        return self.state


def run_flags(state: LogState, diameter: float = 1.0, model: str = "hooke") -> list[str]:
    """Reasons, from the log alone, not to take a run's numbers as results (empty: none):
    an incomplete base, mobile grains under the base top at a stage end (in a base meant to be
    closed), and an overlap above the contact ``model``'s range (physics.overlap_limit) in the
    state a stage ends in. One line each, naming the value, the limit and the numbers it affects.
    A motion run's log has no base line: pass its packing's state for that part."""
    flags = []
    base = state.base
    if base and base.get("placed") != base.get("requested"):
        flags.append(f"base incomplete: {base.get('placed')} of {base.get('requested')} grains placed")
    closed = base.get("layout") == "lattice" and not base.get("wall_gap")
    for label, values in state.floor().items():
        under = values.get("under_base", 0) or 0
        if closed and under:
            flags.append(f"{label}: {under:g} mobile grain(s) under the base top, which should be closed; affects the "
                         "base load and sigma_zz near the base")
        if flag := overlap_flag(values.get("overlap_end"), model, diameter):
            flags.append(f"{label}: {flag}")
    return flags
