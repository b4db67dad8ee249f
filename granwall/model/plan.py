"""What a campaign will do, before it does it: runs, contact time scales, warnings, cost.

Cost is simulated work over throughput. The work of a stage is its steps x its mobile grains x
DECK_COST of its kind (1 for the dense stages: settle, move_wall, relax). The throughput is
grain-steps per CPU second on one core of granwall's deck in a dense stage: measured on the
machine that runs ``granwall check`` (granwall.execute.calibrate; the CLI passes it in, this
module never runs LAMMPS), else ATOM_STEPS_PER_SECOND. Quiescence stages end when the packing is
at rest: the estimate takes a typical fraction of their cap (QUIESCE_FRACTION), the upper bound
the cap (batch walltimes use the bound). docs/performance.md has the measurements.
"""

from __future__ import annotations

import heapq
import math

from granwall.model import physics
from granwall.model.campaign import Campaign
from granwall.model.schema import Fill, MoveWall, Quiesce, Scene, split_protocol

#: Dense-stage throughput of granwall's deck (grain-steps per second per core) on the 2-core
#: development machine (benchmarks/README.md: 4.0 M atom-steps/s for a dense settle with other
#: load on the machine): the fallback when nothing was measured (``granwall check --no-calibrate``).
ATOM_STEPS_PER_SECOND = 4.0e6

#: CPU time of one mobile-grain step of a stage over one of a dense stage, per stage kind. The
#: fill counts its grains at half the final number (they arrive at an even rate); its grains are
#: dilute, with few contacts. Measured on the demo (docs/performance.md: the packing's 72 CPU s
#: less its settle at the motions' dense rate).
DECK_COST = {"fill": 0.86, "settle": 1.0, "move_wall": 1.0, "relax": 1.0}

#: Simulated time a quiescence stage takes, as a fraction of its cap; the cap bounds it. Measured
#: on the demo (docs/performance.md): settle 23.5 of 40 tau, relax 10.0 and 10.5 of 30 tau (a
#: 2,000-grain check: settle 20.5 of 40, relax 20.0 of 30: the share varies from run to run).
QUIESCE_FRACTION = {"settle": 0.6, "relax": 0.35}

#: fix pour places fewer grains per insertion than its volume fraction asks for (it gives up on a
#: grain after 100 overlapping tries, and warns "Fewer insertions than requested"), and the fewer the
#: wider the container: the share of ``insertions``' grains per insertion placed in granwall's pours
#: at volume fraction 0.3 from a 20 d region, measured by container radius (d): the radius campaign
#: and paper-r10 (issue 17, 16 and 21 Dec 2026: grains in after each 5 tau chunk over the pour; the
#: demo 91 of 110 at R = 3 d). Between radii interpolated linearly, beyond them the end value. The
#: pour's length is the least certain part of an estimate.
POUR_YIELD = ((3.0, 0.82), (4.0, 0.62), (5.0, 0.61), (7.0, 0.52), (10.0, 0.47))


def pour_yield(radius: float) -> float:
    """Share of the grains per insertion that fix pour really places, in a container of ``radius`` (d)."""
    points = POUR_YIELD
    if radius <= points[0][0]:
        return points[0][1]
    for (r0, y0), (r1, y1) in zip(points, points[1:]):
        if radius <= r1:
            return y0 + (y1 - y0) * (radius - r0) / (r1 - r0)
    return points[-1][1]


def insertions(scene: Scene, fill: Fill) -> tuple[float, float]:
    """(grains per insertion, tau between insertions) of a pour: fix pour's volume fraction of
    its region, and the fall through the region."""
    d = scene.particles.diameter
    r = scene.container.radius - 1.05 * d  # fix pour keeps whole grains inside its region
    per_insertion = fill.volume_fraction * math.pi * r**2 * fill.thickness / physics.grain_volume(d)
    v0 = fill.entry_speed
    return per_insertion, math.sqrt(v0**2 + 2 * fill.thickness) - v0


def fill_time(scene: Scene, fill: Fill) -> float:
    """Rough duration (tau) of a pour and of the last batch's drop: insertions spaced by the fall
    through the region, as many as fix pour needs at its full volume fraction."""
    per_insertion, interval = insertions(scene, fill)
    return math.ceil(scene.particles.count / max(per_insertion, 1)) * interval + math.sqrt(2 * fill.height)


def fill_steps(scene: Scene, fill: Fill) -> int:
    """Expected steps of the fill stage (it ends once every grain is in): the insertions fix pour
    needs at the share it really places (pour_yield), capped by the fill's max_time."""
    per_insertion, interval = insertions(scene, fill)
    placed = per_insertion * pour_yield(scene.container.radius / scene.particles.diameter)
    batches = math.ceil(scene.particles.count / max(placed, 1))
    return round(min((batches - 1) * interval + interval / 2, fill.max_time) / scene.timestep)


#: A layer of a layered pour settles, typically, in its last batch's fall plus this share of its cap.
LAYER_SETTLE_FRACTION = 0.2


def layer_settle_time(fill: Fill, typical: bool = False) -> float:
    """Settling time (tau) of one layer of a layered pour: its cap, or typically its last batch's
    fall from the top of the pour region plus LAYER_SETTLE_FRACTION of the cap."""
    if not typical:
        return fill.layer_max_time
    return min(fill.layer_max_time, math.sqrt(2 * fill.height) + LAYER_SETTLE_FRACTION * fill.layer_max_time)


def stage_time(scene: Scene, stage, typical: bool = False) -> float:
    """Duration (tau) of a stage: quiescence stages at their cap (an upper bound), or with
    ``typical`` at QUIESCE_FRACTION of it; the fill as fill_steps reckons it."""
    if isinstance(stage, Fill):
        return fill_steps(scene, stage) * scene.timestep + (stage.layers - 1) * layer_settle_time(stage, typical)
    if isinstance(stage, MoveWall):
        return stage.total_time
    if isinstance(stage, Quiesce):
        return stage.max_time * (QUIESCE_FRACTION.get(stage.stage, 1.0) if typical else 1.0)
    return 0.0


def stage_work(scene: Scene, stage, typical: bool = False) -> float:
    """Work of a stage in dense-stage grain-steps: steps x mobile grains (half of them in the
    pour) x DECK_COST of its kind; a layered pour's settling counts the layers already in."""
    if isinstance(stage, Fill):
        n, k = scene.particles.count, stage.layers
        pour = fill_steps(scene, stage) * n / 2 * DECK_COST["fill"]
        settled = sum(n * (i + 1) / k for i in range(k - 1)) * layer_settle_time(stage, typical) / scene.timestep
        return pour + settled * DECK_COST["settle"]
    steps = stage_time(scene, stage, typical) / scene.timestep
    return steps * scene.particles.count * DECK_COST.get(stage.stage, 1.0)


def core_seconds(scene: Scene, stages, throughput: float = ATOM_STEPS_PER_SECOND, typical: bool = False) -> float:
    """CPU seconds on one core of ``stages`` of ``scene`` at ``throughput`` (dense-stage
    grain-steps/s): the upper bound, or with ``typical`` the expected time."""
    return sum(stage_work(scene, s, typical) for s in stages) / throughput


#: Efficiency per rank of a run on several ranks, for the expected wall time, by grains (up to, efficiency):
#: 2 ranks gave 1.75-1.76x at 1,048 grains and 1.9x at 8,000 on a quiet 2-core machine, but 1.02x (the pour)
#: and 1.25x (the settle) at 50,000 (docs/performance.md): memory-bound there, it seems.
RANK_EFFICIENCY = ((20_000, 0.9), (math.inf, 0.55))


def rank_speedup(ranks: int, typical: bool = True, grains: int = 0) -> float:
    """How much faster a run of ``grains`` goes on ``ranks`` MPI ranks than on one: the measured
    RANK_EFFICIENCY for the estimate, the batch job's conservative PARALLEL_EFFICIENCY for the bound
    (the lower of the two)."""
    if ranks <= 1:
        return 1.0
    measured = next(e for n, e in RANK_EFFICIENCY if grains <= n)
    return ranks * (measured if typical else min(measured, PARALLEL_EFFICIENCY))


def campaign_seconds(campaign: Campaign, throughput: float = ATOM_STEPS_PER_SECOND, jobs: int = 1,
                     typical: bool = True, ranks: int = 1) -> float:
    """Wall seconds of ``granwall run -j jobs --ranks ranks``: the packings first, each motion
    run once its packing is done, every run started on the first free slot of ``ranks`` cores."""
    speedup = rank_speedup(ranks, typical, campaign.runs[0].scene.particles.count)
    packing_time = {}
    for key, run in campaign.packings().items():
        stages, _ = split_protocol(run.scene)
        packing_time[run.packing_folder] = core_seconds(run.scene, stages, throughput, typical) / speedup
    free = [0.0] * max(1, jobs)
    done = {}
    for folder, seconds in packing_time.items():
        start = heapq.heappop(free)
        done[folder] = start + seconds
        heapq.heappush(free, done[folder])
    for run in campaign.runs:
        _, motion = split_protocol(run.scene)
        if motion:
            start = max(heapq.heappop(free), done.get(run.packing_folder, 0.0))
            heapq.heappush(free, start + core_seconds(run.scene, motion, throughput, typical) / speedup)
    return max(free)


#: Walltime asked of a batch job: the upper bound (quiescence stages at their cap) x this, plus a
#: fixed allowance (s) for start-up, restart files and samples; parallel runs count at this
#: efficiency per core (benchmarks/README.md: 2 ranks gave 1.4-1.7x on 2 cores).
WALLTIME_MARGIN = 1.5
WALLTIME_ALLOWANCE = 600.0
PARALLEL_EFFICIENCY = 0.6


def walltime_seconds(scene: Scene, stages, cores: int = 1, throughput: float = ATOM_STEPS_PER_SECOND) -> float:
    """Seconds a batch job running ``stages`` of ``scene`` on ``cores`` (ranks x threads) asks for."""
    speedup = rank_speedup(cores, False, scene.particles.count)
    seconds = core_seconds(scene, stages, throughput) / speedup
    return seconds * WALLTIME_MARGIN + WALLTIME_ALLOWANCE


#: Memory of one job: each rank's process (lmp or its Python wrapper, MPI, LAMMPS' fixed
#: tables; ~55 MB measured on a running 2-rank job, 15-17 MB of it LAMMPS' own) plus per grain
#: 0.62 kB (LAMMPS' "Per MPI rank memory": 26.8 MB at 17,400 grains on one rank against 16.7 MB
#: at 1,400), both doubled for ghost atoms, neighbour-list growth and the analysis dumps; the
#: request adds the margin MEMORY_MARGIN and is rounded up to 256 MiB.
MEMORY_PER_RANK = 100e6
MEMORY_PER_GRAIN = 1.3e3
MEMORY_MARGIN = 1.5


def memory_request(scene: Scene, ranks: int = 1, nodes: int = 1) -> str:
    """The per-node memory a batch job for ``scene`` on ``ranks`` MPI ranks over ``nodes`` asks for, e.g. '512M'."""
    grains = scene.particles.count * 1.1  # the frozen base adds a few per cent
    per_node = (math.ceil(ranks / max(nodes, 1)) * MEMORY_PER_RANK + grains / max(nodes, 1) * MEMORY_PER_GRAIN)
    mib = math.ceil(per_node * MEMORY_MARGIN / 2**20 / 256) * 256
    return f"{mib}M"


#: An impact overlapping more than this fraction of d is a sign of contacts too soft for the pour.
MAX_IMPACT_OVERLAP = 0.05


def warnings(scene: Scene) -> list[str]:
    """What may make the run inaccurate without making it unstable (validation refuses that)."""
    out = []
    times = scene.contact_times()
    for t in times:
        n = t.steps_per_contact(scene.timestep)
        if n < physics.MIN_STEPS_PER_CONTACT:
            out.append(f"only {n:.0f} steps per {t.kind} contact (< {physics.MIN_STEPS_PER_CONTACT}): "
                       f"collisions are integrated coarsely; timestep <= "
                       f"{t.contact_time / physics.MIN_STEPS_PER_CONTACT:.3g} tau gives {physics.MIN_STEPS_PER_CONTACT}")
    deepest = max(times, key=lambda t: t.max_overlap)
    d = scene.particles.diameter
    if deepest.max_overlap > MAX_IMPACT_OVERLAP * d:
        c = scene.contact
        kn = physics.stiffness_for_overlap(c.model, c.kn, deepest.max_overlap, MAX_IMPACT_OVERLAP * d)
        unit = "mg/d^2" if c.model == "hertz" else "mg/d"
        out.append(f"a {deepest.kind} impact at {deepest.impact_speed:.3g} d/tau overlaps up to "
                   f"{deepest.max_overlap:.3g} d (> {MAX_IMPACT_OVERLAP:g} d): contacts are soft for this pour "
                   f"height; set contact.kn >= {kn:.3g} {unit} (then check the time step), or lower "
                   "protocol.fill.height, or set protocol.fill.drop_height")
    return out


def sweep_notes(campaign: Campaign) -> list[str]:
    """One line per sweep axis that pours one packing per value, with the way to pour once
    where there is one (a wall friction: protocol.move_wall.mu_wall)."""
    out = []
    for axis, pours in campaign.packing_axes().items():
        if not pours:
            continue
        text = f"  sweep: {axis} changes the packing, so each value pours its own packing"
        if axis == "contact.mu_wall":
            text += ("; to move every value from one packing, sweep protocol.move_wall.mu_wall (the motion's "
                     "side-wall friction) instead")
        out.append(text)
    return out


def _duration(seconds: float) -> str:
    if seconds >= 5400:
        return f"{seconds / 3600:.2g} core-hours"
    return f"{seconds / 60:.2g} core-min" if seconds >= 90 else f"{seconds:.0f} core-s"


def describe(campaign: Campaign, throughput: float = ATOM_STEPS_PER_SECOND, source: str | None = None,
             jobs: int = 1, ranks: int = 1) -> str:
    """A readable plan of ``campaign``; costs at ``throughput`` (dense-stage grain-steps per CPU
    second), which ``source`` says where it came from, and its wall time with ``jobs`` runs at
    once on ``ranks`` MPI ranks each."""
    lines = [f"campaign {campaign.name}: {len(campaign.runs)} run(s), {len(campaign.packings())} packing(s)"]
    scene = campaign.runs[0].scene
    for t in scene.contact_times():
        lines.append(f"  {t.kind}: contact time {t.contact_time:.3g} tau = {t.steps_per_contact(scene.timestep):.0f} "
                     f"steps, restitution {t.restitution:.3f}, stable dt <= {t.critical_timestep:.3g} tau")
    lines += [f"  warning: {w}" for w in warnings(scene)]
    lines += sweep_notes(campaign)
    for key, run in campaign.packings().items():
        stages, _ = split_protocol(run.scene)
        label = campaign.packing_label(key)
        lines.append(f"  packing-{key}{f' ({label})' if label else ''}: N = {run.scene.particles.count}, "
                     f"R = {run.scene.container.radius} d, "
                     f"~{_duration(core_seconds(run.scene, stages, throughput, typical=True))}, "
                     f"at most ~{_duration(core_seconds(run.scene, stages, throughput))}")
    for run in campaign.runs:
        _, motion = split_protocol(run.scene)
        if motion:
            lines.append(f"  {run.folder}: {' -> '.join(s.stage for s in motion)}, "
                         f"~{_duration(core_seconds(run.scene, motion, throughput, typical=True))}, "
                         f"at most ~{_duration(core_seconds(run.scene, motion, throughput))}")
    wall = campaign_seconds(campaign, throughput, jobs, ranks=ranks)
    bound = campaign_seconds(campaign, throughput, jobs, typical=False, ranks=ranks)
    fractions = " / ".join(f"{100 * v:.0f} %" for v in QUIESCE_FRACTION.values())
    grains = campaign.runs[0].scene.particles.count
    on_ranks = "" if ranks <= 1 else (f" --ranks {ranks} (each run {rank_speedup(ranks, True, grains):.2g}x faster "
                                      f"than on one rank, {rank_speedup(ranks, False, grains):.2g}x for the bound)")
    lines.append(f"  cost: ~{wall / 60:.3g} min of wall time with -j {jobs}{on_ranks}, at most "
                 f"{bound / 60:.3g} min (settle / relax at {fractions} of their cap, at the cap for the bound)")
    lines.append(f"  throughput {throughput / 1e6:.3g} M atom-steps/s per core in a dense stage"
                 + (f" ({source})" if source else ""))
    return "\n".join(lines)
