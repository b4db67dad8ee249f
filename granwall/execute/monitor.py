"""Following a running deck through its LAMMPS log: stage markers, thermo rows, errors, speed.

Decks print ``GRANWALL-STAGE begin|end <label> step S key value ...`` around every stage and
``GRANWALL-DONE`` at the end; LAMMPS prints ``Loop time of T on P procs for N steps with A
atoms`` after every run and ``ERROR: ...`` when it stops. Parsing the log works the same for
an in-process run, ``lmp -in`` and ``mpirun``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

_MARK = re.compile(r"^GRANWALL-STAGE (begin|end) (\S+) (.*)$")
_DONE = re.compile(r"^GRANWALL-DONE step (\d+)")
_LOOP = re.compile(r"^Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms")
_ERROR = re.compile(r"^(ERROR(?: on proc \d+)?: .*)$")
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
        if "threshold" in self.end and ke is not None:
            out["quiescent"] = ke <= self.end["threshold"]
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
    elif _THERMO_HEAD.match(line):
        state.columns = line.split()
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


def progress(state: LogState) -> tuple[str, float]:
    """(stage label, fraction of that stage done); fill progresses by grains inserted."""
    stage = state.current
    if stage is None:
        return ("setup", 0.0)
    if stage.done:
        return (stage.label, 1.0)
    if stage.label == "fill":
        return ("fill", min(1.0, state.thermo.get("v_n_mobile", 0.0) / max(stage.target, 1)))
    done = max(0, state.step - stage.begin_step)
    return (stage.label, min(1.0, done / max(stage.max_steps, 1)))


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
