"""Tiny LAMMPS systems for tests/test_contact_physics.py: one or two spheres, one wall.

Each builder drives a fresh ``granwall.execute.engine.new_instance`` through Python commands, with the
system settings of ``templates/fragments/system.j2`` (lj units, atom_style sphere, newton off,
comm_modify vel yes), the timestep 1e-4 tau of the paper, and the contact styles exactly as
``granwall.deck.styles`` renders them. The side wall is written as ``templates/fragments/side_wall.j2``
and ``stage_move_wall.j2`` write it (fix ID ``side_wall``, the ``wall_*`` variables of the region
backend). Results come back as plain numpy arrays; nothing here asserts.

Rotation is held in the sliding cases by integrating with ``fix nve`` instead of ``fix
nve/sphere``: ``fix nve`` advances x and v only and never touches omega, so omega stays at the
0 it is created with, whatever torque the wall applies; the sphere cannot roll and the whole
wall velocity is slip. The degrees of freedom the test does not want to move are held with
``fix setforce``, defined *after* the wall fix: post_force fixes act in the order they were
defined, so a setforce defined before the wall would zero the force before the wall adds its
own and the sphere would be dragged along with the wall.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from granwall.execute import engine

from granwall.deck import styles
from granwall.model.schema import GRAIN_DENSITY, Contact

TIMESTEP = 1e-4  # tau, the paper's dt
DIAMETER = 1.0  # d; with GRAIN_DENSITY = 6/pi the mass is 1 m
CLASSIC_WALL = "hooke/history 2e5 NULL 50 0 0.5 0"  # the classic wall model (canary only)


def _lammps():
    return engine.import_lammps()


def new_system(log: Path, contact: Contact, half: float, zlo: float, zhi: float):
    """A LAMMPS instance with an empty box [-half, half]^2 x [zlo, zhi] and granwall's pair style."""
    lmp = engine.new_instance(log=log)
    lmp.commands_string(f"""
        units           lj
        atom_style      sphere
        dimension       3
        boundary        f f f
        newton          off
        comm_modify     vel yes
        region          box block {-half} {half} {-half} {half} {zlo} {zhi} units box
        create_box      1 box
        group           mobile empty
        pair_style      {styles.pair_style(contact)}
        pair_coeff      * *
        neighbor        0.2 bin
        neigh_modify    delay 0 every 1 check yes
        timestep        {TIMESTEP}
    """)
    return lmp


def add_sphere(lmp, position, velocity=(0.0, 0.0, 0.0)) -> int:
    """Create one d = 1, m = 1 sphere (density 6/pi) at rest or moving; return its atom ID."""
    lmp.command("create_atoms 1 single {} {} {} units box".format(*position))
    ident = int(lmp.get_natoms())
    lmp.command(f"group new_{ident} id {ident}")
    lmp.command(f"set atom {ident} diameter {DIAMETER} density {GRAIN_DENSITY!r}")
    lmp.command("velocity new_{} set {} {} {} units box".format(ident, *velocity))
    lmp.command(f"group mobile union mobile new_{ident}")
    return ident


def wall_contacts(lmp, fix_id: str = "side_wall") -> np.ndarray:
    """The wall fix's ``contacts`` per-atom array (N x 8: flag, force on particle, point, radius)."""
    lm = _lammps()
    return np.array(lmp.numpy.extract_fix(fix_id, lm.LMP_STYLE_ATOM, lm.LMP_TYPE_ARRAY), dtype=float)


@dataclass
class WallSeries:
    """Wall force on the sphere sampled every ``every`` steps: time, Fn (normal), Ft (tangential)."""

    time: np.ndarray
    fn: np.ndarray
    ft: np.ndarray
    in_contact: np.ndarray
    drift: float  # largest displacement along the held directions (d)
    omega: float  # largest |omega| seen (1/tau)

    @property
    def ratio(self) -> np.ndarray:
        return self.ft / self.fn


def _sample_wall(lmp, steps: int, every: int, normal: int, tangential: int, normal_sign: float,
                 held: list[int]) -> WallSeries:
    """Run ``steps`` in chunks of ``every``, reading the contacts array of fix side_wall."""
    x0 = np.array(lmp.numpy.extract_atom("x")[0], dtype=float)
    lmp.command("run 0")
    rows, drift, omega = [], 0.0, 0.0
    for k in range(steps // every):
        lmp.command(f"run {every} pre no post no")
        c = wall_contacts(lmp)[0]
        x = np.array(lmp.numpy.extract_atom("x")[0], dtype=float)
        drift = max(drift, float(np.abs(x[held] - x0[held]).max()))
        omega = max(omega, float(np.abs(lmp.numpy.extract_atom("omega")[0]).max()))
        rows.append(((k + 1) * every * TIMESTEP, normal_sign * c[normal], c[tangential], c[0]))
    a = np.array(rows)
    return WallSeries(a[:, 0], a[:, 1], a[:, 2], a[:, 3] > 0, drift, omega)


def slide_on_side_wall(log: Path, contact: Contact, backend: str, velocity: float,
                       wall_model: str | None = None, radius: float = 2.5, push: float = 10.0,
                       steps: int = 5000, every: int = 50) -> WallSeries:
    """One sphere pressed radially onto the cylinder wall (r = R - d/2) while the wall slides along z.

    The sphere sits at (R - 0.5, 0, 0), just touching the wall, pushed outward along +x by
    ``push`` mg (fix addforce); its y and z force are zeroed (fix setforce NULL 0 0) so it can
    only move radially, and its rotation is held by fix nve (see the module docstring).
    Fn = -fx (the wall pushes the sphere inward, along -x), Ft = fz.
    """
    model = wall_model or styles.wall_model(contact)
    lmp = new_system(log, contact, half=radius + 1, zlo=-3, zhi=3)
    try:
        add_sphere(lmp, (radius - DIAMETER / 2, 0.0, 0.0))
        lmp.command("fix integrate mobile nve")
        lmp.command(f"fix push mobile addforce {push} 0 0")
        if backend == "zcylinder":
            lmp.command(f"fix side_wall mobile wall/gran {model} zcylinder {radius} shear z {velocity} contacts")
        elif backend == "region":
            lmp.commands_string(f"""
                variable wall_z0 equal 0.0
                variable wall_t0 equal 0.0
                variable wall_velocity equal {velocity}
                variable wall_dz equal "v_wall_z0 + v_wall_velocity*(time - v_wall_t0)"
                region side_wall cylinder z 0.0 0.0 {radius} -10 10 side in open 1 open 2 units box move NULL NULL v_wall_dz
                fix side_wall mobile wall/gran/region {model} region side_wall contacts
            """)
        else:
            raise ValueError(backend)
        lmp.command("fix hold mobile setforce NULL 0 0")  # after the wall fix: see module docstring
        return _sample_wall(lmp, steps, every, normal=1, tangential=3, normal_sign=-1.0, held=[1, 2])
    finally:
        lmp.close()


def slide_on_plane(log: Path, contact: Contact, velocity: float, extra_load: float = 9.0,
                   steps: int = 5000, every: int = 50) -> WallSeries:
    """One sphere resting on the plane z = 0 under gravity plus ``extra_load`` mg, the plane sliding along x.

    fix wall/gran zplane 0 NULL shear x v moves the plane's surface along x without moving the
    plane; the sphere's x and y force are zeroed (fix setforce 0 0 NULL, after the wall fix) and
    its rotation held by fix nve. Fn = fz (the plane pushes up), Ft = fx.
    """
    lmp = new_system(log, contact, half=3, zlo=-1, zhi=3)
    try:
        add_sphere(lmp, (0.0, 0.0, DIAMETER / 2))
        lmp.command("fix integrate mobile nve")
        lmp.command("fix gravity mobile gravity 1.0 vector 0 0 -1")
        lmp.command(f"fix load mobile addforce 0 0 {-extra_load}")
        lmp.command(f"fix side_wall mobile wall/gran {styles.wall_model(contact)} zplane 0 NULL shear x {velocity} contacts")
        lmp.command("fix hold mobile setforce 0 0 NULL")
        return _sample_wall(lmp, steps, every, normal=3, tangential=1, normal_sign=1.0, held=[0, 1])
    finally:
        lmp.close()


@dataclass
class Collision:
    """One normal impact: approach and separation speeds, contact duration."""

    approach: float  # normal approach speed before contact (d/tau)
    separation: float  # normal separation speed after contact (d/tau)
    steps_in_contact: int  # steps that ended with the spheres overlapping
    duration: float  # contact time from the interpolated overlap zero crossings (tau)

    @property
    def restitution(self) -> float:
        return self.separation / self.approach


def _overlap_crossings(overlap: np.ndarray) -> tuple[int, float]:
    """Steps with overlap > 0, and the time between the interpolated up and down zero crossings."""
    inside = np.flatnonzero(overlap > 0)
    if inside.size == 0:
        raise AssertionError("the spheres never touched")
    first, last = inside[0], inside[-1]
    if not np.all(overlap[first:last + 1] > 0) or first == 0 or last == overlap.size - 1:
        raise AssertionError(f"contact not a single bounce inside the run: overlap {overlap}")
    t_in = first - overlap[first] / (overlap[first] - overlap[first - 1])
    t_out = last + overlap[last] / (overlap[last] - overlap[last + 1])
    return int(inside.size), float((t_out - t_in) * TIMESTEP)


def head_on_pair(log: Path, contact: Contact, speed: float = 1.0, gap: float = 0.0123,
                 steps: int = 300) -> Collision:
    """Two free spheres approaching along x at relative speed ``speed``, no gravity, fix nve/sphere."""
    lmp = new_system(log, contact, half=3, zlo=-3, zhi=3)
    try:
        h = (DIAMETER + gap) / 2
        add_sphere(lmp, (-h, 0.0, 0.0), (speed / 2, 0.0, 0.0))
        add_sphere(lmp, (h, 0.0, 0.0), (-speed / 2, 0.0, 0.0))
        lmp.command("fix integrate mobile nve/sphere")
        lmp.command("run 0")
        overlap = []
        for _ in range(steps):
            lmp.command("run 1 pre no post no")
            x = lmp.numpy.extract_atom("x")
            overlap.append(DIAMETER - float(np.linalg.norm(x[1] - x[0])))
        v = np.array(lmp.numpy.extract_atom("v")[:2], dtype=float)
        n_steps, duration = _overlap_crossings(np.array(overlap))
        return Collision(speed, float(v[1, 0] - v[0, 0]), n_steps, duration)
    finally:
        lmp.close()


def bounce_on_plane(log: Path, contact: Contact, speed: float = 1.0, gap: float = 0.0123,
                    steps: int = 300) -> Collision:
    """One free sphere falling onto the wall/gran plane z = 0 at ``speed``, no gravity, fix nve/sphere."""
    lmp = new_system(log, contact, half=3, zlo=-1, zhi=3)
    try:
        add_sphere(lmp, (0.0, 0.0, DIAMETER / 2 + gap), (0.0, 0.0, -speed))
        lmp.command("fix integrate mobile nve/sphere")
        lmp.command(f"fix side_wall mobile wall/gran {styles.wall_model(contact)} zplane 0 NULL")
        lmp.command("run 0")
        overlap = []
        for _ in range(steps):
            lmp.command("run 1 pre no post no")
            overlap.append(DIAMETER / 2 - float(lmp.numpy.extract_atom("x")[0, 2]))
        vz = float(lmp.numpy.extract_atom("v")[0, 2])
        n_steps, duration = _overlap_crossings(np.array(overlap))
        return Collision(speed, vz, n_steps, duration)
    finally:
        lmp.close()


@dataclass
class Graze:
    """Two spheres sliding past each other: per-sample normal and tangential contact forces."""

    fn: np.ndarray  # normal force magnitude from the force on the anchored sphere (mg)
    ft_force: np.ndarray  # |force on the anchored sphere perpendicular to the line of centres| (mg)
    ft_local: np.ndarray  # tangential force magnitude reported by compute pair/local p4 (mg)


def graze_pair(log: Path, contact: Contact, offset: float = 0.99, speed: float = 1.0,
               travel: float = 0.4, every: int = 20) -> Graze:
    """Sphere 2 driven along +y (fix move linear, omega 0) past sphere 1 held at the origin.

    The centres are ``offset`` apart along x, so the spheres overlap by up to 1 - offset while
    sphere 2 slides tangentially at ``speed``. Sphere 1 is not integrated (it stays at rest with
    omega 0); the pair force on it is read from its per-atom force after each chunk.
    """
    lm = _lammps()
    lmp = new_system(log, contact, half=3, zlo=-3, zhi=3)
    try:
        add_sphere(lmp, (0.0, 0.0, 0.0))
        add_sphere(lmp, (offset, -travel / 2, 0.0))
        lmp.command(f"fix drive new_2 move linear 0 {speed} 0")
        lmp.command("compute pl all pair/local force p4")
        lmp.command("run 0")
        fn, ft_force, ft_local = [], [], []
        for _ in range(int(round(travel / speed / TIMESTEP)) // every):
            lmp.command(f"run {every} pre no post no")
            x = np.array(lmp.numpy.extract_atom("x")[:2], dtype=float)
            f = np.array(lmp.numpy.extract_atom("f")[0], dtype=float)
            d = x[1] - x[0]
            dist = float(np.linalg.norm(d))
            if dist >= DIAMETER:
                continue
            n = d / dist
            fn.append(abs(float(f @ n)))
            ft_force.append(float(np.linalg.norm(f - (f @ n) * n)))
            local = lmp.numpy.extract_compute("pl", lm.LMP_STYLE_LOCAL, lm.LMP_TYPE_ARRAY)
            local = np.atleast_2d(np.array(local, dtype=float)) if local is not None else np.zeros((0, 2))
            ft_local.append(float(np.abs(local[:, 1]).max()) if local.size else math.nan)
        return Graze(np.array(fn), np.array(ft_force), np.array(ft_local))
    finally:
        lmp.close()
