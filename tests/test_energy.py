"""Energy bookkeeping through real LAMMPS: without damping or friction a collision sequence
conserves kinetic + gravitational + elastic energy to a stated tolerance; with damping the
energy only decreases. Small direct LAMMPS runs with the contact styles granwall renders."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from granwall.execute import engine

from granwall.model import physics

from granwall.deck import styles
from granwall.model.schema import GRAIN_DENSITY, Contact


def report(name: str, **numbers) -> None:
    print(f"\n[{name}] " + ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                                       for k, v in numbers.items()))


def drop_spheres(log: Path, contact: Contact, count: int = 12, steps: int = 40_000, every: int = 20,
                 radius: float = 1.5, dt: float = 1e-4) -> dict[str, np.ndarray]:
    """``count`` spheres dropped in a cylinder of ``radius`` onto the floor under gravity, with
    granwall's pair style and wall model; energies (mgd) sampled every ``every`` steps.

    E = kinetic (translational + rotational) + m g z + elastic. LAMMPS' granular styles report no
    energy, so the elastic part is computed here from the overlaps: kn delta^2 / 2 for a Hookean
    spring (pair/local dist for pairs, positions for the floor z = 0 and the side wall).
    """
    assert contact.model == "hooke" and not contact.has_friction
    lm = engine.import_lammps()
    lmp = engine.new_instance(log=log)
    model = styles.wall_model(contact)
    try:
        lmp.commands_string(f"""
            units lj
            atom_style sphere
            boundary f f f
            newton off
            comm_modify vel yes
            region box block -2 2 -2 2 -1 12 units box
            create_box 1 box
            pair_style {styles.pair_style(contact)}
            pair_coeff * *
            neighbor 0.2 bin
            neigh_modify delay 0 every 1 check yes
            region column cylinder z 0 0 {radius - 0.55} 1.0 10.0 units box
            create_atoms 1 random {count} 4711 column overlap 1.05 maxtry 500
            set type 1 diameter 1.0 density {GRAIN_DENSITY!r}
            velocity all create 2.0 8123 loop geom
            fix integrate all nve/sphere
            fix gravity all gravity 1.0 vector 0 0 -1
            fix floor all wall/gran {model} zplane 0.0 NULL
            region side_wall cylinder z 0 0 {radius} -1 13 side in units box
            fix side_wall all wall/gran/region {model} region side_wall
            compute dist all pair/local dist
            timestep {dt}
            thermo 0
            run 0
        """)
        assert lmp.get_natoms() == count
        mass = physics.particle_mass(1.0, GRAIN_DENSITY)
        inertia = 0.1 * mass  # 2/5 m (d/2)^2
        rows = []
        for _ in range(steps // every + 1):
            x = np.array(lmp.numpy.extract_atom("x")[:count], dtype=float)
            v = np.array(lmp.numpy.extract_atom("v")[:count], dtype=float)
            w = np.array(lmp.numpy.extract_atom("omega")[:count], dtype=float)
            local = lmp.numpy.extract_compute("dist", lm.LMP_STYLE_LOCAL, lm.LMP_TYPE_VECTOR)
            dist = np.atleast_1d(np.array(local, dtype=float)) if local is not None else np.zeros(0)
            pair_delta = np.clip(1.0 - dist, 0, None)
            floor_delta = np.clip(0.5 - x[:, 2], 0, None)
            wall_delta = np.clip(np.hypot(x[:, 0], x[:, 1]) + 0.5 - radius, 0, None)
            elastic = 0.5 * contact.kn * ((pair_delta**2).sum() + (floor_delta**2).sum() + (wall_delta**2).sum())
            kinetic = 0.5 * mass * (v**2).sum() + 0.5 * inertia * (w**2).sum()
            rows.append((kinetic, mass * x[:, 2].sum(), elastic, len(dist)))
            lmp.command(f"run {every} pre no post no")
        assert lmp.get_natoms() == count
        a = np.array(rows)
        return {"kinetic": a[:, 0], "potential": a[:, 1], "elastic": a[:, 2], "contacts": a[:, 3],
                "total": a[:, :3].sum(axis=1)}
    finally:
        lmp.close()


def test_without_damping_or_friction_a_collision_sequence_conserves_energy(tmp_path):
    """gamma_n = 0, mu = mu_wall = 0: 12 spheres bouncing on the floor, the side wall and each
    other for 4 tau (hundreds of contact samples) keep E = E_k + m g z + kn delta^2/2 to 1e-3 of
    their largest kinetic energy. Velocity-Verlet's energy error in a contact is ~(omega dt)^2/8
    = 2.5e-4 of the contact's energy at dt = 1e-4 and it shrinks with dt: at dt/2 it is smaller."""
    contact = Contact(gamma_n=0.0, mu=0.0, mu_wall=0.0)
    drifts = []
    for dt in (1e-4, 5e-5):
        e = drop_spheres(tmp_path / "elastic.log", contact, dt=dt, steps=int(round(4.0 / dt)),
                         every=int(round(2e-3 / dt)))
        assert (e["elastic"] > 0).sum() > 100  # samples inside a contact: collisions happened
        drifts.append(np.abs(e["total"] - e["total"][0]).max() / e["kinetic"].max())
    assert drifts[0] < 1e-3, drifts
    assert drifts[1] < 0.7 * drifts[0], drifts
    report("energy, elastic", drift_dt=drifts[0], drift_half_dt=drifts[1])


def test_with_damping_energy_only_decreases(tmp_path):
    """The paper's gamma_n = 50 /tau (frictionless, to keep the elastic energy Hookean): E never
    rises between samples 2e-3 tau apart, and the spheres come to rest."""
    e = drop_spheres(tmp_path / "damped.log", Contact(mu=0.0, mu_wall=0.0))
    scale = e["kinetic"].max()
    rises = np.diff(e["total"])
    assert rises.max() < 1e-9 * scale, rises.max() / scale
    assert e["total"][-1] < e["total"][0] - scale  # it lost more than the largest kinetic energy
    report("energy, damped", largest_rise=rises.max() / scale, lost=(e["total"][0] - e["total"][-1]) / scale)


