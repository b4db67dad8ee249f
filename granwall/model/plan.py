"""What a campaign will do, before it does it: runs, contact time scales, warnings, cost.

Cost estimates use the throughput measured on a 2-core development machine (see
benchmarks/README.md): ~4 M atom-steps/s per core for a dense packing with both walls.
"""

from __future__ import annotations

import math

from granwall.model import physics
from granwall.model.campaign import Campaign
from granwall.model.schema import Fill, MoveWall, Quiesce, Scene, split_protocol

#: Measured throughput (atom-steps per second per core), benchmarks/README.md.
ATOM_STEPS_PER_SECOND = 4.0e6


def fill_time(scene: Scene, fill: Fill) -> float:
    """Rough duration (tau) of a pour: insertions spaced by the fall through the region, plus the drop."""
    d = scene.particles.diameter
    r = scene.container.radius - 1.05 * d  # fix pour keeps whole grains inside its region
    per_insertion = fill.volume_fraction * math.pi * r**2 * fill.thickness / (math.pi / 6 * d**3)
    v0 = fill.entry_speed
    interval = math.sqrt(v0**2 + 2 * fill.thickness) - v0  # to fall through the pour region
    return math.ceil(scene.particles.count / max(per_insertion, 1)) * interval + math.sqrt(2 * fill.height)


def stage_time(scene: Scene, stage) -> float:
    """Duration (tau) of a stage; quiescence stages count at their cap (an upper bound)."""
    if isinstance(stage, Fill):
        return min(fill_time(scene, stage), stage.max_time)
    if isinstance(stage, MoveWall):
        return stage.duration
    if isinstance(stage, Quiesce):
        return stage.max_time
    return 0.0


def core_seconds(scene: Scene, stages) -> float:
    atoms = scene.particles.count * 1.1  # + the base
    return sum(stage_time(scene, s) / scene.timestep for s in stages) * atoms / ATOM_STEPS_PER_SECOND


#: Walltime asked of a batch job: the estimate (quiescence stages at their cap) x this, plus a
#: fixed allowance (s) for start-up, restart files and samples; parallel runs count at this
#: efficiency per core (benchmarks/README.md: 2 ranks gave 1.4-1.7x on 2 cores).
WALLTIME_MARGIN = 1.5
WALLTIME_ALLOWANCE = 600.0
PARALLEL_EFFICIENCY = 0.6


def walltime_seconds(scene: Scene, stages, cores: int = 1, throughput: float = ATOM_STEPS_PER_SECOND) -> float:
    """Seconds a batch job running ``stages`` of ``scene`` on ``cores`` (ranks x threads) asks for."""
    speedup = 1.0 if cores <= 1 else cores * PARALLEL_EFFICIENCY
    seconds = core_seconds(scene, stages) * ATOM_STEPS_PER_SECOND / throughput / speedup
    return seconds * WALLTIME_MARGIN + WALLTIME_ALLOWANCE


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
        out.append(f"a {deepest.kind} impact at {deepest.impact_speed:.3g} d/tau overlaps up to "
                   f"{deepest.max_overlap:.3g} d (> {MAX_IMPACT_OVERLAP:g} d): contacts are soft for this pour height")
    return out


def describe(campaign: Campaign) -> str:
    """A readable plan of ``campaign``."""
    lines = [f"campaign {campaign.name}: {len(campaign.runs)} run(s), {len(campaign.packings())} packing(s)"]
    scene = campaign.runs[0].scene
    for t in scene.contact_times():
        lines.append(f"  {t.kind}: contact time {t.contact_time:.3g} tau = {t.steps_per_contact(scene.timestep):.0f} "
                     f"steps, restitution {t.restitution:.3f}, stable dt <= {t.critical_timestep:.3g} tau")
    lines += [f"  warning: {w}" for w in warnings(scene)]
    for key, run in campaign.packings().items():
        stages, _ = split_protocol(run.scene)
        lines.append(f"  packing-{key}: N = {run.scene.particles.count}, R = {run.scene.container.radius} d, "
                     f"at most ~{core_seconds(run.scene, stages) / 3600:.2g} core-hours")
    for run in campaign.runs:
        _, motion = split_protocol(run.scene)
        if motion:
            lines.append(f"  {run.folder}: {' -> '.join(s.stage for s in motion)}, "
                         f"at most ~{core_seconds(run.scene, motion) / 3600:.2g} core-hours")
    return "\n".join(lines)
