"""Rendering: a validated Scene becomes LAMMPS decks through the Jinja templates.

A scene is split in two decks, as in the paper: the *packing* deck (fill and settle, the one
original packing every wall movement starts from) and the *motion* deck (wall movement and
relaxation, read from the packing's restart file). Every number that reaches a deck is a
validated float or int from the schema; no user string is ever pasted into a command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import jinja2

from . import __version__
from .schema import Fill, MoveWall, Quiesce, Scene

PACKING_DECK = "packing.in"
MOTION_DECK = "motion.in"
FINAL_RESTART = "final.restart"


def template_dir() -> Path:
    """The templates/ folder: inside the installed package, or at the source tree's top."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "templates", here.parent / "templates"):
        if (candidate / "deck.lmp.j2").exists():
            return candidate
    raise FileNotFoundError(f"granwall templates not found next to {here}")


def environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(template_dir())),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )


@dataclass(frozen=True)
class StagePlan:
    """One protocol stage as the deck runs it (steps derived from times and dt)."""

    kind: str
    label: str
    spec: object
    max_steps: int
    check_steps: int = 0
    chunk_steps: int = 0
    max_chunks: int = 0
    profile_steps: int = 0
    sample: dict | None = None


@dataclass(frozen=True)
class Deck:
    kind: str  # "packing" or "motion"
    filename: str
    text: str
    stages: list[StagePlan] = field(default_factory=list)
    restart: str | None = None


def steps(time: float, dt: float) -> int:
    """Number of steps (at least 1) covering ``time`` (tau) at step ``dt`` (tau)."""
    return max(1, int(round(time / dt)))


def split_protocol(scene: Scene) -> tuple[list, list]:
    """Stages of the packing deck (up to the settle before the first move) and of the motion deck."""
    kinds = [s.stage for s in scene.protocol]
    if "move_wall" not in kinds:
        return list(scene.protocol), []
    first_move = kinds.index("move_wall")
    return list(scene.protocol[:first_move]), list(scene.protocol[first_move:])


def stage_labels(scene: Scene) -> list[str]:
    """Unique labels: the stage kind, numbered from the second occurrence on (relax, relax_2)."""
    seen: dict[str, int] = {}
    labels = []
    for s in scene.protocol:
        seen[s.stage] = seen.get(s.stage, 0) + 1
        labels.append(s.stage if seen[s.stage] == 1 else f"{s.stage}_{seen[s.stage]}")
    return labels


def plan_stage(scene: Scene, spec, label: str) -> StagePlan:
    dt, obs = scene.timestep, scene.observe
    contacts = bool(obs.contacts and spec.stage in obs.contacts.at)
    sample = None
    if spec.stage != "fill" and (obs.profiles or obs.snapshots or contacts):
        sample = {"contacts": contacts, "atoms": obs.snapshots or contacts}
    if isinstance(spec, Fill):
        chunk = steps(5.0, dt)
        return StagePlan("fill", label, spec, steps(spec.max_time, dt), chunk_steps=chunk,
                         max_chunks=math.ceil(steps(spec.max_time, dt) / chunk), sample=sample)
    if isinstance(spec, Quiesce):
        return StagePlan(spec.stage, label, spec, steps(spec.max_time, dt),
                         check_steps=steps(spec.check_every, dt), sample=sample)
    if isinstance(spec, MoveWall):
        every = steps(obs.profiles.every, dt) if obs.profiles else 0
        return StagePlan("move_wall", label, spec, steps(spec.duration, dt), profile_steps=every, sample=sample)
    raise TypeError(f"unknown stage {spec!r}")


def geometry(scene: Scene) -> dict:
    """Box, base, pour and wall extents (d), all derived from validated numbers."""
    d, radius = scene.particles.diameter, scene.container.radius
    fill = scene.fill
    travel = sum(abs(s.travel) for s in scene.protocol if isinstance(s, MoveWall))
    box_hi = fill.height + d
    slab = scene.observe.profiles.slab if scene.observe.profiles else 1.0
    base_volume = math.pi * radius**2 * scene.base.thickness
    grain = math.pi / 6 * d**3
    return {
        "box_lo_x": -(radius + d), "box_hi_x": radius + d,
        "box_lo_z": -d, "box_hi_z": box_hi,
        "skin": 0.2 * d,
        "base_radius": radius - d / 2, "base_lo": d / 2, "base_hi": scene.base.thickness - d / 2,
        "base_count": max(1, int(scene.base.packing_fraction * base_volume / grain)),
        "pour_radius": radius - d, "pour_lo": fill.height - fill.thickness, "pour_hi": fill.height - d / 2,
        "wall_lo": -(travel + 10 * d), "wall_hi": box_hi + travel + 10 * d,
        "profile_top": slab * math.ceil(box_hi / slab),
    }


def wall_context(scene: Scene) -> dict:
    from . import styles

    obs = scene.observe
    contacts = " contacts" if (obs.profiles or obs.contacts) else ""
    return {"backend": scene.container.backend, "model": styles.wall_model(scene.contact),
            "description": styles.wall_description(scene.contact), "contacts": contacts}


def render_deck(scene: Scene, kind: str, run: dict, restart: str | None = None) -> Deck:
    """Render the ``packing`` or ``motion`` deck of ``scene`` for the run ``run`` (name, hash)."""
    from . import styles

    packing, motion = split_protocol(scene)
    labels = dict(zip(map(id, scene.protocol), stage_labels(scene)))
    specs = packing if kind == "packing" else motion
    plans = [plan_stage(scene, s, labels[id(s)]) for s in specs]
    wall = wall_context(scene)
    filename = PACKING_DECK if kind == "packing" else MOTION_DECK
    title = "packing: pour and settle" if kind == "packing" else "motion: move the side wall and relax"
    deck = {"kind": kind, "filename": filename, "title": title, "restart": restart, "stages": plans,
            "final_restart": FINAL_RESTART,
            "thermo_steps": steps(scene.observe.thermo_every, scene.timestep),
            "checkpoint_steps": steps(scene.observe.checkpoint_every, scene.timestep)}
    values = "c_slab_count c_slab_szz" + (" c_slab_wall_fz" if wall["contacts"] else "")
    wall_columns = "".join(f" f_side_wall[{i}]" for i in range(1, 8)) if wall["contacts"] else ""
    contact = {"pair_style": styles.pair_style(scene.contact), "description": styles.pair_description(scene.contact)}
    text = environment().get_template("deck.lmp.j2").render(
        version=__version__, deck=deck, run=run, scene=scene, obs=scene.observe, geo=geometry(scene),
        wall=wall, contact=contact, times=scene.contact_times(), profile_values=values,
        wall_columns=wall_columns,
    )
    return Deck(kind, filename, text, plans, restart)
