"""Rendering: a validated Scene becomes LAMMPS decks through the Jinja templates.

A scene is split in two decks, as in the paper: the *packing* deck (fill and settle, the one
original packing every wall movement starts from) and the *motion* deck (wall movement and
relaxation, read from the packing's restart file). Every number that reaches a deck is a
validated float or int from the schema; no user string is ever pasted into a command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import jinja2

from granwall import __version__
from granwall.deck import liggghts, styles
from granwall.deck.base import base_geometry
from granwall.model.engines import LAMMPS, LIGGGHTS
from granwall.model.schema import Fill, MoveWall, Quiesce, Scene, split_protocol
from granwall.runfolder.files import FINAL_RESTART, MOTION_DECK, PACKING_DECK, RESUME_DECK, deck_names  # noqa: F401


def template_dir() -> Path:
    """The templates/ folder: inside the installed package, or at the source tree's top."""
    package = Path(__file__).resolve().parents[1]
    for candidate in (package / "templates", package.parent / "templates"):
        if (candidate / "deck.lmp.j2").exists():
            return candidate
    raise FileNotFoundError(f"granwall templates not found in or next to {package}")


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
    wall_z0: float = 0.0  # side-wall displacement (d) when the stage begins
    resume: dict | None = None  # {"begin_step", "begin_time"} when continued from a checkpoint
    skip_run: bool = False  # resumed after the stage's run: only its sample is left
    dt: float = 1e-4  # tau
    profile_average: tuple[int, int] = (0, 0)  # (Nevery, Nrepeat) of the movement's profile averages
    stop_steps: int = 0  # the last steps of a move, over which the wall decelerates to rest
    layers: tuple = ()  # a layered fill's layers: {count, total, seed, chunks, settle_checks}

    @property
    def stop_begin(self) -> float:
        """Time (tau) from the movement's start at which the wall begins to decelerate."""
        return (self.max_steps - self.stop_steps) * self.dt

    @property
    def wall_z1(self) -> float:
        """Side-wall displacement (d) when the stage ends."""
        if self.kind != "move_wall":
            return self.wall_z0
        return self.wall_z0 + self.spec.wall_velocity * (self.max_steps - self.stop_steps / 2) * self.dt


@dataclass(frozen=True)
class Deck:
    kind: str  # "packing" or "motion"
    filename: str
    text: str
    stages: list[StagePlan] = field(default_factory=list)
    restart: str | None = None


def average_spacing(interval: int, samples: int) -> tuple[int, int]:
    """(Nevery, Nrepeat) of ``fix ave/time``: ``samples`` evaluations (fewer if the interval is
    short) spread evenly over the last ``interval`` steps, Nevery a divisor of the interval."""
    samples = max(1, min(samples, interval))
    spacing = interval // samples
    while interval % spacing:
        spacing -= 1
    return spacing, min(samples, interval // spacing)


def steps(time: float, dt: float) -> int:
    """Number of steps (at least 1) covering ``time`` (tau) at step ``dt`` (tau)."""
    return max(1, int(round(time / dt)))


def stage_labels(scene: Scene) -> list[str]:
    """Unique labels: the stage kind, numbered from the second occurrence on (relax, relax_2)."""
    seen: dict[str, int] = {}
    labels = []
    for s in scene.protocol:
        seen[s.stage] = seen.get(s.stage, 0) + 1
        labels.append(s.stage if seen[s.stage] == 1 else f"{s.stage}_{seen[s.stage]}")
    return labels


def plan_stages(scene: Scene) -> list[StagePlan]:
    """Every stage of the protocol, each knowing the wall displacement it starts from."""
    plans, z0 = [], 0.0
    for spec, label in zip(scene.protocol, stage_labels(scene)):
        plan = replace(plan_stage(scene, spec, label), wall_z0=z0, dt=scene.timestep)
        plans.append(plan)
        z0 = plan.wall_z1
    return plans


def plan_stage(scene: Scene, spec, label: str) -> StagePlan:
    dt, obs = scene.timestep, scene.observe
    contacts = bool(obs.contacts and spec.stage in obs.contacts.at)
    sample = None
    if spec.stage != "fill" and (obs.profiles or obs.snapshots or contacts):
        sample = {"contacts": contacts, "atoms": obs.snapshots or contacts}
    if isinstance(spec, Fill):
        chunk = steps(5.0, dt)
        return StagePlan("fill", label, spec, steps(spec.longest_time, dt), chunk_steps=chunk,
                         max_chunks=math.ceil(steps(spec.max_time, dt) / chunk), sample=sample,
                         check_steps=steps(LAYER_CHECK, dt), layers=fill_layers(scene, spec, chunk))
    if isinstance(spec, Quiesce):
        return StagePlan(spec.stage, label, spec, steps(spec.max_time, dt),
                         check_steps=steps(spec.check_every, dt), sample=sample)
    if isinstance(spec, MoveWall):
        every = steps(obs.profiles.every, dt) if obs.profiles else 0
        stop = steps(spec.stop_time, dt) if spec.stop_time > 0 else 0
        return StagePlan("move_wall", label, spec, steps(spec.duration, dt) + stop, profile_steps=every,
                         sample=sample, stop_steps=stop,
                         profile_average=average_spacing(every, obs.profiles.samples) if obs.profiles else (0, 0))
    raise TypeError(f"unknown stage {spec!r}")


#: Interval (tau) between the checks of a layer's settling.
LAYER_CHECK = 0.5


def fill_layers(scene: Scene, fill: Fill, chunk: int) -> tuple:
    """The layers of a layered pour (none for one continuous rain): grains in each and in all up
    to it, the fix pour seed (the scene's seed + 1 for the first, as a one-layer pour), the cap
    on its pour in chunks (max_time / layers) and on its settling in checks (layer_max_time)."""
    if fill.layers == 1:
        return ()
    n, k = scene.particles.count, fill.layers
    counts = [n // k + (i < n % k) for i in range(k)]
    pour_chunks = math.ceil(steps(fill.max_time / k, scene.timestep) / chunk)
    checks = math.ceil(fill.layer_max_time / LAYER_CHECK)
    return tuple(dict(count=c, total=sum(counts[: i + 1]), seed=scene.seed + 1 + i, chunks=pour_chunks,
                      settle_checks=checks, last=i == k - 1) for i, c in enumerate(counts))


def geometry(scene: Scene) -> dict:
    """Box, base, pour and wall extents (d), all derived from validated numbers."""
    d, radius = scene.particles.diameter, scene.container.radius
    fill = scene.fill
    travel = sum(abs(s.travel) for s in scene.protocol if isinstance(s, MoveWall))
    box_hi = fill.height + d
    slab = scene.observe.profiles.slab if scene.observe.profiles else 1.0
    return {
        "box_lo_x": -(radius + d), "box_hi_x": radius + d,
        "box_lo_z": -d, "box_hi_z": box_hi,
        "skin": 0.2 * d,
        **base_geometry(scene),
        "pour_radius": radius - 0.55 * d, "pour_lo": fill.height - fill.thickness, "pour_hi": fill.height - d / 2,
        "wall_lo": -(travel + 10 * d), "wall_hi": box_hi + travel + 10 * d,
        "profile_top": slab * math.ceil(box_hi / slab),
    }


def wall_context(scene: Scene, kind: str = "packing") -> dict:
    """The side wall's and the floor's wall models; a motion deck's side wall has the motion's
    friction (protocol.move_wall.mu_wall, when given), the floor keeps contact.mu_wall."""
    obs = scene.observe
    contacts = " contacts" if (obs.profiles or obs.contacts) else ""
    side = scene.contact
    if kind == "motion" and scene.motion_mu_wall != side.mu_wall:
        side = side.model_copy(update={"mu_wall": scene.motion_mu_wall})
    return {"backend": scene.container.backend, "model": styles.wall_model(side),
            "floor_model": styles.wall_model(scene.contact),
            "description": styles.wall_description(side), "contacts": contacts}


def deck_stages(scene: Scene, kind: str, resume: dict | None) -> list[StagePlan]:
    """The stages a deck runs; a resumed deck starts inside its interrupted stage."""
    n_packing = len(split_protocol(scene)[0])
    plans = plan_stages(scene)
    plans = plans[:n_packing] if kind == "packing" else plans[n_packing:]
    if not resume:
        return plans
    labels = [p.label for p in plans]
    if resume["stage"] not in labels:
        raise ValueError(f"cannot resume: stage {resume['stage']!r} is not in the {kind} deck ({labels})")
    plans = plans[labels.index(resume["stage"]):]
    first = replace(plans[0], resume={"begin_step": resume["begin_step"], "begin_time": resume["begin_time"],
                                       "step": resume["step"]},
                    skip_run=bool(resume.get("completed")))
    return [first, *plans[1:]]


def deck_header(scene: Scene, kind: str, plans: list[StagePlan], restart: str | None, resume: dict | None) -> dict:
    """What every deck (either engine) says of itself: file name, title, restart it reads,
    stages, the names of the files it writes (runfolder.files.deck_names) and the thermo and
    checkpoint intervals (steps)."""
    filename = RESUME_DECK if resume else (PACKING_DECK if kind == "packing" else MOTION_DECK)
    title = "packing: pour and settle" if kind == "packing" else "motion: move the side wall and relax"
    if resume:
        title += f" (resumed in {resume['stage']} from {Path(restart).name}, step {resume['step']})"
    return {"kind": kind, "filename": filename, "title": title, "restart": restart, "stages": plans,
            "files": deck_names(),  # what the deck writes: final restart, checkpoints, stage outputs
            "thermo_steps": steps(scene.observe.thermo_every, scene.timestep),
            "checkpoint_steps": steps(scene.observe.checkpoint_every, scene.timestep)}


def lammps_text(scene: Scene, run: dict, deck: dict, geo: dict, env: jinja2.Environment) -> str:
    """The text of the LAMMPS deck of ``scene`` whose header (kind, file name, stage plans,
    restart, intervals, file names) is ``deck`` and whose geometry is ``geo``."""
    first = deck["stages"][0]
    moving = first.kind == "move_wall" and first.resume and not first.skip_run
    wall = wall_context(scene, deck["kind"]) | {"z0": first.wall_z0, "shear": first.spec.wall_velocity if moving else 0.0,
                                                "moving": deck["kind"] == "motion"}
    values = "c_slab_count c_slab_szz" + (" c_slab_wall_fz" if wall["contacts"] else "")
    wall_columns = "".join(f" f_side_wall[{i}]" for i in range(1, 8)) if wall["contacts"] else ""
    contact = {"pair_style": styles.pair_style(scene.contact), "description": styles.pair_description(scene.contact)}
    return env.get_template(LAMMPS.template).render(
        version=__version__, deck=deck, run=run, scene=scene, obs=scene.observe, geo=geo,
        wall=wall, contact=contact, times=scene.contact_times(), profile_values=values,
        wall_columns=wall_columns,
    )


#: engine name (model.engines.ENGINES) -> its deck renderer: (scene, run, header, geometry, Jinja
#: environment) -> deck text. An engine's renderer is one module of this package (deck/liggghts.py).
RENDERERS = {LAMMPS.name: lammps_text, LIGGGHTS.name: liggghts.render}


def render_deck(scene: Scene, kind: str, run: dict, restart: str | None = None,
                resume: dict | None = None) -> Deck:
    """Render the ``packing`` or ``motion`` deck of ``scene`` for the run ``run`` (name, hash),
    with the renderer of the scene's engine (RENDERERS).

    ``resume`` ({"stage", "begin_step", "begin_time", "completed", "checkpoint"}) renders the
    deck that continues an interrupted run from its checkpoint instead.
    """
    plans = deck_stages(scene, kind, resume)
    if resume:
        restart = resume["checkpoint"]
    deck = deck_header(scene, kind, plans, restart, resume)
    text = RENDERERS[scene.engine](scene, run, deck, geometry(scene), environment())
    return Deck(kind, deck["filename"], text, plans, restart)
