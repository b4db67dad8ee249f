"""What one run may ask of LAMMPS and the disk, estimated from its scene before anything runs:
steps per stage, output and check intervals, checkpoints, log lines and slab profiles. Units:
times in tau, steps in LAMMPS steps, sizes in bytes."""

from __future__ import annotations

import math

from granwall.model.schema import Fill, MoveWall, Quiesce, Scene

#: What one run may ask of LAMMPS and the disk, estimated from the scene before anything runs.
MAX_STAGE_STEPS = 1e11  # steps of one stage (its time / dt)
MAX_INTERVAL_STEPS = 2**31 - 1  # LAMMPS reads an output or check interval as a 32-bit int
MAX_CHECKPOINTS = 100_000  # restart files written over the protocol
MAX_THERMO_LINES = 1_000_000  # lines of the log
MAX_SLABS = 100_000  # slabs of one profile
MAX_PROFILE_ROWS = 10_000_000  # slab rows over all the profiles of a run
#: Widest lattice base (radius in grain diameters): its hole check measures a d/50 grid over the
#: disc, 2e7 points and ~10 s of rendering at 40 d, growing as R^2 (a random base has no bound).
MAX_LATTICE_RADIUS = 40.0
#: Measured on LAMMPS 22 Jul 2025: chunk/atom bin/1d with two per-chunk computes and a fix
#: ave/time holds ~100 B per slab (2.0 GB for 2e7 slabs); a profile row is ~40 B of text, a
#: thermo line ~100 B.
BYTES_PER_SLAB, BYTES_PER_PROFILE_ROW, BYTES_PER_THERMO_LINE = 100, 40, 100


def stage_duration(stage) -> float:
    """Longest a stage can run (tau): its cap, or the wall movement's duration."""
    if isinstance(stage, MoveWall):
        return stage.total_time
    return stage.longest_time if isinstance(stage, Fill) else stage.max_time


def budget_problems(scene: Scene) -> list[tuple[str, str]]:
    """(field, message) for each setting whose steps, intervals, output or memory is out of bounds.

    Not part of Scene's validator: a scene probed at an extreme dt (the accuracy study asks
    for contact times at dt = 1e-9 tau) is valid physics, only not a run to start; campaigns
    check every run's scene with it before anything runs.
    """
    return _stage_steps(scene) + _intervals(scene) + _output_volume(scene) + _profile_volume(scene) + _base(scene)


def _base(scene: Scene) -> list[tuple[str, str]]:
    """A lattice base wider than MAX_LATTICE_RADIUS diameters (its render would take minutes)."""
    wide = scene.container.radius / scene.particles.diameter
    if scene.base.layout != "lattice" or wide <= MAX_LATTICE_RADIUS:
        return []
    return [("container.radius", f"{scene.container.radius:g} d = {wide:g} diameters with base.layout = 'lattice': "
             f"its hole check grows as R^2 (~{10 * (wide / MAX_LATTICE_RADIUS) ** 2:.0f} s to render); at most "
             f"{MAX_LATTICE_RADIUS:g} diameters, or use base.layout: random")]


def _stage_steps(scene: Scene) -> list[tuple[str, str]]:
    dt, out = scene.timestep, []
    for i, stage in enumerate(scene.protocol):
        time, steps = stage_duration(stage), stage_duration(stage) / dt
        if steps > MAX_STAGE_STEPS:
            key = "max_time" if not isinstance(stage, MoveWall) else ("time" if stage.time else "distance")
            out.append((f"protocol.{i}.{stage.stage}.{key}",
                        f"{stage.stage} runs up to {time:g} tau = {steps:.3g} steps of timestep = {dt:g} tau; "
                        f"a stage may take at most {MAX_STAGE_STEPS:g} steps: keep it under {MAX_STAGE_STEPS * dt:.3g} tau"))
    return out


def _interval_fields(scene: Scene) -> list[tuple[str, float]]:
    obs = scene.observe
    fields = [("observe.thermo_every", obs.thermo_every), ("observe.checkpoint_every", obs.checkpoint_every)]
    if obs.profiles:
        fields.append(("observe.profiles.every", obs.profiles.every))
    return fields + [(f"protocol.{i}.{s.stage}.check_every", s.check_every)
                     for i, s in enumerate(scene.protocol) if isinstance(s, Quiesce)]


def _intervals(scene: Scene) -> list[tuple[str, str]]:
    dt, out = scene.timestep, []
    for field, every in _interval_fields(scene):
        if every < dt * (1 - 1e-9):
            out.append((field, f"{every:g} tau is shorter than one step (timestep = {dt:g} tau): use >= {dt:g} tau"))
        elif every / dt > MAX_INTERVAL_STEPS:
            out.append((field, f"{every:g} tau is {every / dt:.3g} steps of timestep = {dt:g} tau; LAMMPS takes an "
                               f"interval of at most {MAX_INTERVAL_STEPS} steps: use <= {MAX_INTERVAL_STEPS * dt:.3g} tau"))
    return out


def _output_volume(scene: Scene) -> list[tuple[str, str]]:
    """Thermo lines and restart files over the whole protocol (quiescence stages at their cap)."""
    obs, dt, out = scene.observe, scene.timestep, []
    total = sum(stage_duration(s) for s in scene.protocol)
    for field, every, limit, what in (("thermo_every", obs.thermo_every, MAX_THERMO_LINES, "thermo lines"),
                                      ("checkpoint_every", obs.checkpoint_every, MAX_CHECKPOINTS, "checkpoints")):
        count = total / every
        if count > limit and every >= dt * (1 - 1e-9):  # (shorter than a step: said by _intervals)
            size = f" (~{_bytes(count * BYTES_PER_THERMO_LINE)} of log)" if what == "thermo lines" else ""
            out.append((f"observe.{field}", f"{every:g} tau writes up to {count:.3g} {what}{size} over the "
                         f"protocol's {total:g} tau; at most {limit:,}: use >= {total / limit:.3g} tau"))
    return out


def profile_estimate(scene: Scene) -> tuple[int, float]:
    """(slabs of one profile, slab rows of all profiles of a run): the box is cut from z = 0 to
    fill.height + d; each stage after the fill ends with a profile, and a moving wall writes one
    every profiles.every."""
    prof, dt = scene.observe.profiles, scene.timestep
    slabs = math.ceil((scene.fill.height + scene.particles.diameter) / prof.slab)
    series = sum(stage_duration(s) / max(prof.every, dt) for s in scene.protocol if isinstance(s, MoveWall))
    return slabs, slabs * (sum(s.stage != "fill" for s in scene.protocol) + series)


def _profile_volume(scene: Scene) -> list[tuple[str, str]]:
    prof = scene.observe.profiles
    if not prof:
        return []
    slabs, rows = profile_estimate(scene)
    box = scene.fill.height + scene.particles.diameter
    if slabs > MAX_SLABS:
        return [("observe.profiles.slab",
                 f"{prof.slab:g} d cuts the {box:g} d tall box into {slabs:.3g} slabs (~{_bytes(slabs * BYTES_PER_SLAB)} "
                 f"in LAMMPS, {rows:.3g} profile rows); at most {MAX_SLABS:,} slabs: use slab >= {box / MAX_SLABS:.3g} d")]
    if rows > MAX_PROFILE_ROWS:
        return [("observe.profiles.every",
                 f"{prof.every:g} tau makes {rows / slabs:.3g} profiles of {slabs} slabs = {rows:.3g} rows "
                 f"(~{_bytes(rows * BYTES_PER_PROFILE_ROW)} on disk); at most {MAX_PROFILE_ROWS:,} rows: "
                 f"raise profiles.every or profiles.slab")]
    return []


def _bytes(n: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n / 1e3:.3g} kB"
