"""The campaign schema: a YAML description of the experiment, validated before anything runs.

Defaults are Landry & Grest (PRE 69, 031303): N = 50,000 spheres of d = m = 1 in a cylinder of
R = 10 d over a rough frozen base ~2 d thick; Hookean contacts kn = 2e5 mg/d, kt = 2/7 kn,
gamma_n = 50 /tau, gamma_t = 0, mu = mu_wall = 0.5; dt = 1e-4 tau. Every length is in d, every
time in tau = sqrt(d/g), every velocity in d/tau, every energy in mgd.
"""

from __future__ import annotations

import math
import re
from typing import Annotated, Literal, Optional, Union

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, model_validator

from granwall.model import physics
from granwall.model.engines import ENGINES

#: The densest random packing a pour can reach; used to check that N spheres fit.
RANDOM_CLOSE_PACKING = 0.64
GRAIN_DENSITY = 6.0 / math.pi  # m/d^3: a sphere of d = 1 has m = 1


#: Bounds of a physically sensible scene (README "Limits"): lengths in d, times in tau.
MAX_RADIUS = 1e3  # d
MAX_HEIGHT = 1e5  # d: pour heights and wall travel
MAX_TIME = 1e8  # tau: any stage or interval
MAX_STIFFNESS = 1e10  # mg/d
MAX_DAMPING = 1e6  # 1/tau
MAX_STAGES = 100
MAX_LAYERS = 50  # layers of a layered pour
#: Marks a field added after runs were made whose default renders the deck it rendered before the
#: field existed: at its default it is left out of a run's identity (campaign.identity_params).
INERT = {"inert": True}

_EXPONENT_NUMBER = re.compile(r"[-+]?(?:\d[\d_]*(?:\.\d*)?|\.\d+)[eE][-+]?\d+")


def _exponent_text(value):
    """YAML 1.1 (PyYAML's safe_load) leaves 1e-4 and 2.0e5 strings: read those as numbers."""
    if isinstance(value, str) and _EXPONENT_NUMBER.fullmatch(value.strip()):
        return float(value.replace("_", ""))
    return value


#: A finite float: an int is taken, a bool or a string is not (but for 1e-4 written by YAML 1.1).
Real = Annotated[float, BeforeValidator(_exponent_text)]


class Strict(BaseModel):
    """Unknown keys are errors; values are immutable once validated. Types are strict (true is
    not 1, "5" is not 5) and every float is finite."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


class Particles(Strict):
    count: int = Field(50_000, ge=1, le=10_000_000, description="number of mobile spheres N")
    diameter: Real = Field(1.0, ge=0.01, le=100, description="sphere diameter (d)")
    density: Real = Field(GRAIN_DENSITY, ge=1e-3, le=1e3, description="material density (m/d^3); 6/pi gives m = 1")

    @property
    def mass(self) -> float:
        return physics.particle_mass(self.diameter, self.density)


class Container(Strict):
    radius: Real = Field(10.0, gt=0, le=MAX_RADIUS, description="side wall radius R (d)")
    wall_backend: Literal["auto", "zcylinder", "region"] = Field(
        "auto",
        description="side-wall implementation: 'region' (fix wall/gran/region on a moving cylinder, "
        "keeps wall contact history across the wall stop), 'zcylinder' (fix wall/gran zcylinder "
        "shear z v_s; resets the wall history when the wall stops), 'auto' = region",
    )

    @property
    def backend(self) -> str:
        return "region" if self.wall_backend == "auto" else self.wall_backend


#: Largest base.packing_fraction a random base reaches completely: create_atoms random (overlap
#: d, maxtry 20,000) in the 1 d high zone of base centres placed all of 60 requested grains
#: (phi = 0.247) at R = 4.5 d but only 66-68 of 70-100; today's maxtry 200 placed 21 of 32 in
#: the demo (phi = 0.195). Measured with LAMMPS 22 Jul 2025, docs/downward.md.
RANDOM_BASE_MAX_FRACTION = 0.22
RANDOM_BASE_FRACTION = 0.20


class Base(Strict):
    """The frozen rough base the pile rests on (granwall.deck.base): ``lattice`` is a dense
    jittered two-layer lattice with a rim ring that no grain falls through (packing fraction
    ~0.4, set by the layout); ``random`` places ``packing_fraction`` of the base volume at random
    (holes: mobile grains can reach the flat floor beneath)."""

    layout: Literal["lattice", "random"] = Field(
        "lattice", description="'lattice': jittered square lattice in layers 1 d apart plus a rim ring, closed "
        "to falling grains (docs/downward.md); 'random': create_atoms random, holes reach the floor")
    thickness: Real = Field(2.0, gt=0, le=20, description="height of the frozen rough base (d)")
    packing_fraction: Optional[Real] = Field(
        None, gt=0.05, le=0.40, description="volume fraction of a random base (layout 'random' only; "
        f"null = {RANDOM_BASE_FRACTION}, at most {RANDOM_BASE_MAX_FRACTION}: a random insertion places no more)"
    )
    wall_gap: Real = Field(
        0.0, ge=0, le=MAX_RADIUS, description="clearance (d) between the base grains and the side wall; > 0 keeps a "
        "downward-moving wall from wedging grains against frozen base grains (the floor is flat there)"
    )

    @model_validator(mode="after")
    def _fraction_fits_layout(self):
        f = self.packing_fraction
        if self.layout == "lattice" and f is not None:
            raise ValueError(f"base.packing_fraction = {f}: the 'lattice' base sets its own (~0.4); give it only "
                             "with base.layout 'random', or leave it out")
        if self.layout == "random" and f is not None and f > RANDOM_BASE_MAX_FRACTION:
            raise ValueError(f"base.packing_fraction = {f}: a random base places at most {RANDOM_BASE_MAX_FRACTION} "
                             f"(create_atoms random leaves the rest out); use <= {RANDOM_BASE_MAX_FRACTION} "
                             "or base.layout 'lattice' for a dense base")
        return self

    @property
    def fraction(self) -> Optional[float]:
        """Requested packing fraction of a random base (None for the lattice)."""
        if self.layout == "lattice":
            return None
        return RANDOM_BASE_FRACTION if self.packing_fraction is None else self.packing_fraction


class Contact(Strict):
    model: Literal["hooke", "hertz"] = "hooke"
    kn: Real = Field(2e5, gt=0, le=MAX_STIFFNESS, description="normal stiffness (mg/d)")
    kt: Optional[Real] = Field(None, ge=0, le=MAX_STIFFNESS, description="tangential stiffness (mg/d); null = 2/7 kn")
    gamma_n: Real = Field(50.0, ge=0, le=MAX_DAMPING, description="normal damping (1/tau)")
    gamma_t: Real = Field(0.0, ge=0, le=MAX_DAMPING, description="tangential damping (1/tau)")
    mu: Real = Field(0.5, ge=0, le=10, description="particle-particle friction coefficient")
    mu_wall: Real = Field(0.5, ge=0, le=10, description="particle-wall friction coefficient")

    @property
    def kt_value(self) -> float:
        return 2.0 / 7.0 * self.kn if self.kt is None else self.kt

    @property
    def has_friction(self) -> bool:
        return self.mu > 0

    @property
    def wall_has_friction(self) -> bool:
        return self.mu_wall > 0


class Fill(Strict):
    """Pour the N spheres from a height, inserted over time as in the paper."""

    stage: Literal["fill"] = "fill"
    height: Real = Field(180.0, gt=0, le=MAX_HEIGHT, description="top of the insertion region above the floor (d)")
    thickness: Real = Field(10.0, gt=0, le=MAX_HEIGHT, description="height of the insertion region (d)")
    volume_fraction: Real = Field(0.3, gt=0, le=0.5, description="fix pour volume fraction per insertion")
    drop_height: Optional[Real] = Field(
        None, gt=0, le=MAX_HEIGHT, description="grains enter the pour region with the speed of a free fall from this "
        "height (d): a pour from drop_height without simulating the flight above 'height'; null = at rest")
    max_time: Real = Field(5_000.0, gt=0, le=MAX_TIME, description="cap on the pour (tau); with layers, "
                           "max_time / layers on each layer's pour")
    layers: int = Field(1, ge=1, le=MAX_LAYERS, json_schema_extra=INERT,
                        description="pour the grains in this many equal layers, each left to settle before the "
                        "next lands (1: one continuous rain, as the paper)")
    layer_ke: Real = Field(1e-6, gt=0, le=1e3, json_schema_extra=INERT,
                           description="a layer has settled once E_k per grain <= layer_ke (mgd)")
    layer_max_time: Real = Field(100.0, gt=0, le=MAX_TIME, json_schema_extra=INERT,
                                 description="cap on each layer's settling (tau)")

    @model_validator(mode="after")
    def _drop_above_insertion(self):
        if self.drop_height is not None and self.drop_height < self.height:
            raise ValueError(f"fill.drop_height = {self.drop_height} d is below fill.height = {self.height} d: "
                             "grains can only enter the pour region falling from above it")
        return self

    @property
    def longest_time(self) -> float:
        """Longest the fill can run (tau): its pours, and every layer but the last settling at its cap."""
        return self.max_time + (self.layers - 1) * self.layer_max_time

    @property
    def entry_speed(self) -> float:
        """Downward speed (d/tau) of grains entering the pour region (g = 1)."""
        return math.sqrt(2.0 * (self.drop_height - self.height)) if self.drop_height else 0.0

    @property
    def impact_height(self) -> float:
        """Height (d) the grains effectively fall from."""
        return self.drop_height or self.height


class Quiesce(Strict):
    """Run until the kinetic energy per mobile particle falls below ke_threshold.

    A *rattler* is a free grain (touching at most one other grain) whose horizontal plus
    rotational kinetic energy exceeds the whole packing's budget N x ke_threshold, so that the
    criterion cannot be met while it moves: e.g. a sphere rolling round the side wall on top of
    the pile, which nothing in the contact model damps (docs/rattlers.md). Once the rest of the
    packing meets the criterion and at most ``max_rattlers`` grains are rattlers:

    * ``exclude`` (default): the stage ends there. The physics is untouched; the stage is
      reported quiescent with its rattler count, verdict 'rattlers' (measured: the packing's
      stress is that of the packing at rest, to 0.1 %);
    * ``quench``: the rattlers' horizontal velocity and spin are set to zero (gravity brings
      them down onto the pile) and the stage goes on until the whole packing meets the
      criterion (measured: the landing changes slab sigma_zz by up to 5 % of N m g / pi R^2 in a
      200-grain pile);
    * ``report``: nothing happens; the stage runs until the criterion or its cap.

    Every policy names the rattlers in the stage's end marker and the manifest (rattlers,
    ke_pp_rest, the hottest grain's ke_max, id, r, z and contacts, quenched, verdict).
    """

    ke_threshold: Real = Field(1e-8, gt=0, le=1e3, description="quiescence criterion E_k per particle (mgd)")
    max_time: Real = Field(200.0, gt=0, le=MAX_TIME, description="cap on the stage (tau)")
    check_every: Real = Field(0.5, gt=0, le=MAX_TIME, description="interval between quiescence checks (tau)")
    rattlers: Literal["exclude", "quench", "report"] = Field(
        "exclude",
        description="free grains that alone hold E_k per grain above ke_threshold: 'exclude' ends the stage "
        "once the rest is quiescent (reported quiescent with N rattlers, verdict 'rattlers'), 'quench' stops their "
        "horizontal motion and spin and goes on until the whole packing is quiescent, 'report' only names them "
        "(docs/rattlers.md)",
    )
    max_rattlers: int = Field(
        10, ge=1, le=10_000,
        description="at most this many rattlers are excluded or quenched (more: the packing still moves)",
    )
    max_quenches: int = Field(10, ge=1, le=1000, description="quench at most this many times per stage")


class Settle(Quiesce):
    stage: Literal["settle"] = "settle"


class Relax(Quiesce):
    stage: Literal["relax"] = "relax"


class MoveWall(Strict):
    """Slide the side wall along z at wall_velocity for a time or a distance, then stop it."""

    stage: Literal["move_wall"] = "move_wall"
    wall_velocity: Real = Field(..., description="v_s (d/tau): > 0 moves up (+z), < 0 down")
    time: Optional[Real] = Field(None, gt=0, le=MAX_TIME, description="duration t_s of the movement (tau)")
    distance: Optional[Real] = Field(None, gt=0, le=MAX_HEIGHT, description="wall travel Delta z (d)")
    stop_time: Real = Field(0.0, ge=0, le=MAX_TIME, json_schema_extra=INERT,
                            description="T (tau): after time or distance the wall decelerates uniformly to rest over "
                            "T, travelling a further v_s T / 2; 0 stops it within one step, as the paper's wall")
    mu_wall: Optional[Real] = Field(None, ge=0, le=10, json_schema_extra=INERT,
                                    description="side-wall friction of the motion run (this move and what follows "
                                    "it; the floor keeps contact.mu_wall); null = contact.mu_wall. Sweep this, not "
                                    "contact.mu_wall, to move every value from one packing")

    @model_validator(mode="after")
    def _one_of_time_distance(self):
        if self.wall_velocity == 0 or abs(self.wall_velocity) > 1.0:
            raise ValueError(
                f"wall_velocity = {self.wall_velocity} d/tau: must be nonzero with |v_s| <= 1 "
                "(the paper spans 1e-5 ... 1e-1)"
            )
        if (self.time is None) == (self.distance is None):
            raise ValueError("give exactly one of 'time' (tau) or 'distance' (d) for move_wall")
        if self.duration > MAX_TIME:
            raise ValueError(f"move_wall.distance = {self.distance:g} d at wall_velocity = {self.wall_velocity:g} "
                             f"d/tau takes {self.duration:.3g} tau: at most {MAX_TIME:g} tau")
        return self

    @property
    def duration(self) -> float:
        """Duration of the movement (tau)."""
        return self.time if self.time is not None else self.distance / abs(self.wall_velocity)

    @property
    def total_time(self) -> float:
        """Duration of the movement and of the wall's deceleration (tau)."""
        return self.duration + self.stop_time

    @property
    def travel(self) -> float:
        """Signed wall displacement at the end of the movement, deceleration included (d)."""
        return self.displacement(self.total_time)

    def displacement(self, t: float) -> float:
        """Signed wall displacement (d) a time t (tau) after the movement began: v_s t up to the
        duration t_s, then v_s (t - (t - t_s)^2 / (2 T)) while it decelerates over T, then constant."""
        t = min(max(t, 0.0), self.total_time)
        late = max(t - self.duration, 0.0)
        return self.wall_velocity * (t - (late * late / (2.0 * self.stop_time) if late else 0.0))


Stage = Annotated[Union[Fill, Settle, MoveWall, Relax], Field(discriminator="stage")]


class ProfilesObs(Strict):
    """Slab profiles: count, sigma_zz and side-wall friction per horizontal slab."""

    slab: Real = Field(1.0, gt=0, le=MAX_HEIGHT, description="slab thickness dz (d)")
    every: Real = Field(10.0, gt=0, le=MAX_TIME, description="interval between profiles during wall movement (tau)")
    samples: int = Field(20, ge=1, le=1000, description="evaluations averaged into each profile while the wall "
                                                       "moves, spread evenly over the last interval (1: a snapshot)")


class ContactsObs(Strict):
    """Per-contact forces (pair and wall) at the end of the listed stages, for zeta."""

    at: list[Literal["settle", "move_wall", "relax"]] = ["settle", "move_wall", "relax"]


class Observe(Strict):
    thermo_every: Real = Field(1.0, gt=0, le=MAX_TIME, description="interval of thermo/progress lines (tau)")
    profiles: Optional[ProfilesObs] = ProfilesObs()
    contacts: Optional[ContactsObs] = ContactsObs()
    snapshots: bool = Field(True, description="dump positions at every stage end (dz, images)")
    checkpoint_every: Real = Field(50.0, gt=0, le=MAX_TIME, description="restart checkpoint interval (tau)")


#: The engines a scene may name (model.engines.ENGINES).
EngineName = Literal[tuple(ENGINES)]


class Scene(Strict):
    """One fully specified experiment: a container, its grains, contacts and protocol."""

    particles: Particles = Particles()
    container: Container = Container()
    base: Base = Base()
    contact: Contact = Contact()
    timestep: Real = Field(1e-4, gt=0, le=1.0, description="integration step dt (tau)")
    seed: int = Field(58_712, ge=1, le=2**31 - 1, description="random seed (base and pour)")
    protocol: list[Stage] = Field(
        default_factory=lambda: [Fill(), Settle(), MoveWall(wall_velocity=1e-2, time=1e3), Relax()],
        min_length=1, max_length=MAX_STAGES,
    )
    observe: Observe = Observe()
    engine: EngineName = Field(
        next(iter(ENGINES)), description="the simulation engine the decks are rendered for: "
        + " or ".join(f"'{e.name}' ({e.description})" for e in ENGINES.values()))

    @model_validator(mode="after")
    def _check_scene(self):
        _check_geometry(self)
        _check_protocol(self.protocol)
        _check_timestep(self)
        _check_engine(self)
        _check_wall_stop(self)
        return self

    @property
    def fill(self) -> Fill:
        return next(s for s in self.protocol if isinstance(s, Fill))

    @property
    def motion_mu_wall(self) -> float:
        """The side wall's friction in the motion run: protocol.move_wall.mu_wall, else contact.mu_wall."""
        return next((s.mu_wall for s in self.protocol if isinstance(s, MoveWall) and s.mu_wall is not None),
                    self.contact.mu_wall)

    def contact_times(self) -> list[physics.ContactTimes]:
        """Pair and wall contact time scales at the stiffest expected contact."""
        return contact_times(self)


def contact_times(scene: Scene) -> list[physics.ContactTimes]:
    """Time scales of every kind of contact the scene has, at the fastest expected impact.

    Pair contacts (classic gran/* pair style) meet mobile grains (m_eff = m/2) and frozen
    base grains (m_eff = m), both with R_eff = d/4; wall contacts (granular wall model) have
    m_eff = m and R_eff = d/2 on the flat floor, r R / (R - r) on the inside of the cylinder
    when the side wall is a region (LAMMPS uses its curvature; ``zcylinder`` treats it as
    flat). For Hookean contacts R_eff does not matter: the base, floor and side wall share one
    entry. Friction adds the tangential spring (kt) to the stability limit.

    The fastest impact is a grain falling from the top of the pour region onto the pile (or
    the wall's speed, at least 1 d/tau); it sets the Hertzian stiffness and, for both laws,
    the max_overlap each entry reports.
    """
    c, p = scene.contact, scene.particles
    speeds = [1.0] + [abs(s.wall_velocity) for s in scene.protocol if isinstance(s, MoveWall)]
    speeds += [physics.free_fall_speed(s.impact_height) for s in scene.protocol if isinstance(s, Fill)]
    m, r = p.mass, p.diameter / 2.0
    kt_pair = c.kt_value if c.has_friction else 0.0
    kt_wall = c.kt_value if c.wall_has_friction else 0.0
    v = max(speeds)
    if c.model == "hooke":
        return [physics.hooke_times(c.kn, c.gamma_n, m / 2.0, "particle-particle", kt_pair, c.gamma_t, v),
                physics.hooke_times(c.kn, c.gamma_n, m, "particle-wall", max(kt_pair, kt_wall), c.gamma_t, v)]
    side = physics.concave_radius(r, scene.container.radius) if scene.container.backend == "region" else r
    kinds = [("particle-particle", m / 2.0, r / 2.0, kt_pair), ("particle-base grain", m, r / 2.0, kt_pair),
             ("particle-side wall", m, side, kt_wall), ("particle-floor", m, r, kt_wall)]
    return [physics.hertz_times(c.kn, c.gamma_n, meff, reff, v, kind, kt, c.gamma_t)
            for kind, meff, reff, kt in kinds]


def _has_fill(scene: Scene) -> bool:
    return any(isinstance(s, Fill) for s in scene.protocol)


def _check_geometry(scene: Scene) -> None:
    d, radius = scene.particles.diameter, scene.container.radius
    if radius < 1.5 * d:
        raise ValueError(f"container.radius = {radius} d: must be at least 1.5 particle diameters ({1.5 * d} d)")
    if scene.base.thickness < d:
        raise ValueError(f"base.thickness = {scene.base.thickness} d: must be at least one particle diameter ({d} d)")
    if scene.base.wall_gap > radius - 1.5 * d:
        raise ValueError(f"base.wall_gap = {scene.base.wall_gap} d leaves no room for the base in "
                         f"container.radius = {radius} d; use at most {radius - 1.5 * d:g} d")
    if not _has_fill(scene):
        return
    fill = scene.fill
    grain_volume = physics.grain_volume(d) * scene.particles.count
    pile = grain_volume / (RANDOM_CLOSE_PACKING * math.pi * (radius - d / 2) ** 2)
    room = fill.height - fill.thickness - scene.base.thickness
    if pile >= room:
        raise ValueError(
            f"particles.count = {scene.particles.count} cannot fit: even at random close packing the "
            f"pile would be {pile:.1f} d tall, but only {room:.1f} d lie between the base top and the "
            f"bottom of the pour region (fill.height - fill.thickness); raise fill.height above "
            f"{pile + fill.thickness + scene.base.thickness:.1f} d or lower the count"
        )
    if fill.thickness < d:
        raise ValueError(f"fill.thickness = {fill.thickness} d: must be at least one diameter")


def _check_protocol(protocol: list) -> None:
    kinds = [s.stage for s in protocol]
    frictions = {s.mu_wall for s in protocol if isinstance(s, MoveWall) and s.mu_wall is not None}
    if len(frictions) > 1:
        raise ValueError(f"protocol: move_wall.mu_wall differs between moves ({sorted(frictions)}); one motion run "
                         "has one side-wall friction: give it on one move")
    if kinds.count("fill") > 1:
        raise ValueError("protocol: at most one 'fill' stage")
    if "fill" in kinds and kinds[0] != "fill":
        raise ValueError(f"protocol: 'fill' must be the first stage (got {kinds})")
    if kinds[0] != "fill":
        raise ValueError(f"protocol: the first stage must be 'fill' (got '{kinds[0]}')")
    if "move_wall" in kinds and "settle" not in kinds[: kinds.index("move_wall")]:
        raise ValueError("protocol: a 'settle' stage must come between 'fill' and the first 'move_wall'")


def engine_choices(scene: Scene) -> set[str]:
    """What ``scene`` asks that an engine may refuse, each named as ``model.engines.Refusal.choice``."""
    choices = {f"contact.model = {scene.contact.model!r}", f"container.wall_backend = {scene.container.wall_backend!r}",
               f"base.layout = {scene.base.layout!r}"}
    choices |= {f"protocol rattlers = {s.rattlers!r}" for s in scene.protocol if isinstance(s, Quiesce)}
    if _has_fill(scene) and scene.fill.layers > 1:
        choices.add("fill.layers > 1")
    if any(isinstance(s, MoveWall) and s.mu_wall is not None for s in scene.protocol):
        choices.add("protocol move_wall.mu_wall")
    return choices


def _check_engine(scene: Scene) -> None:
    """Refuse, with the reason, what the scene's engine cannot do (its row of model.engines.ENGINES)."""
    spec = ENGINES[scene.engine]
    refused = spec.refusal(engine_choices(scene))
    if refused:
        raise ValueError(f"{refused.choice} with engine = '{spec.name}': {refused.why}")
    if spec.max_profile_slabs and scene.observe.profiles and _has_fill(scene):
        slabs = math.ceil((scene.fill.height + scene.particles.diameter) / scene.observe.profiles.slab)
        if slabs > spec.max_profile_slabs:
            raise ValueError(f"observe.profiles.slab = {scene.observe.profiles.slab:g} d with engine = '{spec.name}': "
                             f"{slabs} slabs; a {spec.label} profile has at most {spec.max_profile_slabs} "
                             "(one variable per slab)")


def _check_wall_stop(scene: Scene) -> None:
    """A gradual stop needs a wall whose position follows a formula: the region backend."""
    for k, s in enumerate(scene.protocol):
        can_stop = ENGINES[scene.engine].wall_stop
        if isinstance(s, MoveWall) and s.stop_time > 0 and (not can_stop or scene.container.backend != "region"):
            where = f"engine = '{scene.engine}'" if not can_stop else "container.wall_backend = 'zcylinder'"
            raise ValueError(f"protocol[{k}].stop_time = {s.stop_time:g} tau with {where}: a zcylinder wall moves at "
                             "one constant shear velocity per fix, so it cannot decelerate; use stop_time = 0, or "
                             "wall_backend 'region' on LAMMPS")


def _check_timestep(scene: Scene) -> None:
    dt = scene.timestep
    times = contact_times(scene)
    limit = min(times, key=lambda t: t.critical_timestep)
    if dt > limit.critical_timestep:
        c = scene.contact
        law = (f"Hertzian kn = {c.kn:g} mg/d^2 hit at {limit.impact_speed:.3g} d/tau (overlap "
               f"{limit.max_overlap:.3g} d)" if c.model == "hertz" else f"Hookean kn = {c.kn:g} mg/d")
        omega = max(limit.omega_0, limit.omega_t)
        raise ValueError(
            f"timestep = {dt:g} tau is above the stable limit {limit.critical_timestep:.3g} tau of the "
            f"{limit.kind} contact ({law}, kt = {c.kt_value:g}; its stiffest oscillator is the "
            f"{limit.limiting_mode} spring, omega = {omega:.4g} /tau, contact time {limit.contact_time:.3g} tau). "
            f"Velocity-Verlet diverges for omega dt > 2 and a packing's stiffest mode is ~1.9 omega, so "
            f"granwall allows {physics.STABILITY_MARGIN:g} of the single-contact limit: use timestep <= "
            f"{limit.critical_timestep:.3g} tau (>= {physics.MIN_STEPS_PER_CONTACT} steps per contact needs "
            f"<= {min(t.contact_time for t in times) / physics.MIN_STEPS_PER_CONTACT:.3g} tau)"
        )


def split_protocol(scene: "Scene") -> tuple[list, list]:
    """Stages of the packing deck (up to the settle before the first move) and of the motion deck."""
    kinds = [s.stage for s in scene.protocol]
    if "move_wall" not in kinds:
        return list(scene.protocol), []
    first_move = kinds.index("move_wall")
    return list(scene.protocol[:first_move]), list(scene.protocol[first_move:])
