"""Two measurements on the side wall's contacts, for REPRODUCTION.md section 4 (issue 10).

    python docs/investigations/wall_contacts.py compaction RUN [-o runs/wall-contacts] [--factors 1.0 1.1 0.9]
    python docs/investigations/wall_contacts.py stop RUN [-o runs/wall-contacts] [--ramps 1 10]

RUN is a finished granwall motion run folder (e.g. runs/paper-small/paper-small_v+0.01_dz0.3_...). Both
build their decks from that run's own ``motion.in``, so the contact model, walls, base and integration
are granwall's, byte for byte; they run with the wheel's ``lmp`` on one core and read the dumps with
granwall's own readers and observables (lengths d, forces mg, times tau).

``compaction``: the original packing (the run's packing restart), gravity ramped from g to
``factor`` x g over ``--ramp-time`` tau and held for ``--hold-time`` tau, then the wall contacts'
zeta = Ft / (mu_w Fn) in height bands and the wall's share of the weight. A factor of 1.0 is the
control. Question: does a slow extra load (a pile compressed quasi-statically, as the lower part
of a pile is while grains keep landing on top) bring the wall contacts to Coulomb?

``stop``: the run's movement, then the wall brought to rest over ``ramp`` tau (constant
deceleration; the travel grows by v T / 2) instead of at once, then granwall's relaxation. The
wall contacts' zeta at the end of the movement and after relaxation, against the run's own
instant stop. Question: do the contacts leave the Coulomb limit because the wall stops abruptly?
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from granwall.analysis import observables as obs
from granwall.analysis.dumps import read_atoms
from granwall.analysis.readers import load_run
from granwall.execute import engine

ATOMS = ("id type x y z radius vx vy vz f_side_wall[1] f_side_wall[2] f_side_wall[3] f_side_wall[4] "
         "f_side_wall[5] f_side_wall[6] f_side_wall[7]")
BANDS = [(0.0, 0.25), (0.25, 0.5), (0.5, 0.75), (0.75, 1.01)]


def preamble(deck: str, folder: Path) -> str:
    """The motion deck up to its move_wall stage, without checkpoints, reading its restart by absolute path."""
    head = deck[:deck.index('print           "GRANWALL-STAGE begin move_wall')]
    head = re.sub(r"^restart\s+\d+ .*$", "", head, flags=re.M)
    return re.sub(r"^read_restart\s+(\S+)", lambda m: f"read_restart    {(folder / m[1]).resolve()}", head, flags=re.M)


def dump_block(name: str) -> str:
    return (f"dump            x all custom 1 {name} {ATOMS}\n"
            "dump_modify     x sort id format float %.15g\nrun             0 post no\nundump          x\n")


def run_lmp(folder: Path, deck: str) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "in.deck").write_text(deck)
    done = subprocess.run([engine.lmp_executable(), "-in", "in.deck", "-log", "log.lammps", "-screen", "none"],
                          cwd=folder, env=engine.subprocess_env(), capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{folder}: LAMMPS exited {done.returncode}: {done.stderr[-500:]}")


def pile_top(atoms: pd.DataFrame, setup: obs.Setup) -> float:
    """granwall's pile height (observables.pile_height) from the grains' 1 d slab counts."""
    z = atoms.loc[atoms["type"] == 1, "z"].to_numpy()
    edges = np.arange(0.0, z.max() + 2.0, setup.slab)
    count, _ = np.histogram(z, edges)
    return obs.pile_height(pd.DataFrame({"z": (edges[:-1] + edges[1:]) / 2, "count": count}), setup)


def wall_rows(atoms: pd.DataFrame, setup: obs.Setup, case: str, weight: float) -> list[dict]:
    """Per height band of the pile: wall contacts, zeta mean / median, fractions above 0.9, 0.95, 0.99,
    the modal bin of 0.04, and the band's net wall force Fz / (mu_w sum Fn) (+1: all friction up)."""
    z0, w = pile_top(atoms, setup), obs.wall_forces(atoms)
    touching = atoms.set_index("id").loc[w["id"]]
    fz = touching["wall_fz"].to_numpy()
    f = (w["z"].to_numpy() - setup.base_top) / (z0 - setup.base_top)
    rows = []
    for band in BANDS + [(0.25, 0.75)]:
        keep = (f >= band[0]) & (f < band[1]) & (w["fn"].to_numpy() > 0)
        zeta = w["ft"].to_numpy()[keep] / (setup.mu_wall * w["fn"].to_numpy()[keep])
        hist, edges = np.histogram(zeta, obs.ZETA_EDGES)
        rows.append(dict(case=case, band=f"{band[0]:.2f}-{min(band[1], 1.0):.2f}", n=int(keep.sum()),
                         mean=zeta.mean() if len(zeta) else np.nan, median=np.median(zeta) if len(zeta) else np.nan,
                         above_090=np.mean(zeta > 0.9), above_095=np.mean(zeta > 0.95), above_099=np.mean(zeta > 0.99),
                         peak=(edges[hist.argmax()] + edges[hist.argmax() + 1]) / 2 if len(zeta) else np.nan,
                         net_friction=fz[keep].sum() / (setup.mu_wall * w["fn"].to_numpy()[keep].sum()),
                         wall_share=touching["wall_fz"].sum() / weight, pile_top=z0))
    return rows


def compaction(run: Path, out: Path, factors: list[float], ramp: float, hold: float) -> pd.DataFrame:
    r = load_run(run)
    setup, dt = obs.Setup.from_run(r), r.timestep
    head = preamble((run / "motion.in").read_text(), run)
    rows = []
    for factor in factors:
        folder = out / f"compaction-g{factor:g}"
        deck = (head + f"\n# ---- gravity x {factor:g} over {ramp:g} tau, held {hold:g} tau ----\n"
                "unfix           gravity\n"
                f"variable        gfac equal \"1.0+({factor:g}-1.0)*ramp(0,1)\"\n"
                "fix             gravity mobile gravity v_gfac vector 0 0 -1\n"
                f"run             {round(ramp / dt)}\nunfix           gravity\n"
                f"fix             gravity mobile gravity {factor:g} vector 0 0 -1\n"
                f"run             {round(hold / dt)}\n" + dump_block("after.atoms.dump"))
        if not (folder / "after.atoms.dump").exists():
            run_lmp(folder, deck)
        atoms = read_atoms(folder / "after.atoms.dump")
        weight = factor * setup.grain_mass * int((atoms["type"] == 1).sum())
        rows += wall_rows(atoms, setup, f"g x {factor:g}", weight)
    packing = run.parent / r.packing
    atoms = read_atoms(packing / sorted(p.name for p in packing.glob("*.atoms.dump"))[-1])
    rows += wall_rows(atoms, setup, "original packing (its dump)", setup.grain_mass * int((atoms["type"] == 1).sum()))
    return pd.DataFrame(rows)


def stop(run: Path, out: Path, ramps: list[float]) -> pd.DataFrame:
    r = load_run(run)
    setup, dt, v = obs.Setup.from_run(r), r.timestep, r.wall_velocity
    deck = (run / "motion.in").read_text()
    deck = re.sub(r"^restart\s+\d+ .*$", "", deck, flags=re.M)
    deck = re.sub(r"^read_restart\s+(\S+)", lambda m: f"read_restart    {(run / m[1]).resolve()}", deck, flags=re.M)
    instant = re.search(r"^variable\s+wall_z0 equal (\S+)\nvariable\s+wall_velocity equal 0\.0\n", deck.split(
        "unfix           profile_series\n", 1)[1], flags=re.M)
    z1 = float(instant[1])
    rows = []
    for ramp in ramps:
        folder = out / f"stop-ramp{ramp:g}"
        block = (f"# ---- the wall decelerates from {v:g} d/tau to rest over {ramp:g} tau ----\n"
                 "variable        stop_t1 equal $(time)\n"
                 f"variable        wall_dz equal \"{z1:.10g}+{v:g}*(time-v_stop_t1)-0.5*{v:g}/{ramp:g}*(time-v_stop_t1)^2\"\n"
                 f"run             {round(ramp / dt)}\n"
                 f"variable        wall_dz equal {z1 + 0.5 * v * ramp:.10g}\n")
        variant = deck.replace(instant[0], block, 1)
        if not (folder / "relax.atoms.dump").exists():
            run_lmp(folder, variant)
        for label in ("move_wall", "relax"):
            atoms = read_atoms(folder / f"{label}.atoms.dump")
            rows += wall_rows(atoms, setup, f"ramp {ramp:g} tau: {label} end", setup.grain_mass * int((atoms["type"] == 1).sum()))
    for label in ("move_wall", "relax") if (run / "relax.atoms.dump").exists() else ():
        atoms = read_atoms(run / f"{label}.atoms.dump")
        rows += wall_rows(atoms, setup, f"instant stop (the run): {label} end",
                          setup.grain_mass * int((atoms["type"] == 1).sum()))
    return pd.DataFrame(rows)


def markdown(table: pd.DataFrame) -> str:
    cells = [[f"{v:.3f}" if isinstance(v, float) else str(v) for v in row] for row in table.itertuples(index=False)]
    return "\n".join(["| " + " | ".join(table.columns) + " |", "|" + "---|" * len(table.columns)]
                     + ["| " + " | ".join(c) + " |" for c in cells])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="what", required=True)
    c = sub.add_parser("compaction")
    c.add_argument("run", type=Path)
    c.add_argument("-o", "--output", type=Path, default=Path("runs/wall-contacts"))
    c.add_argument("--factors", type=float, nargs="+", default=[1.0, 1.1, 0.9])
    c.add_argument("--ramp-time", type=float, default=10.0)
    c.add_argument("--hold-time", type=float, default=5.0)
    s = sub.add_parser("stop")
    s.add_argument("run", type=Path)
    s.add_argument("-o", "--output", type=Path, default=Path("runs/wall-contacts"))
    s.add_argument("--ramps", type=float, nargs="+", default=[1.0, 10.0])
    a = p.parse_args(argv)
    if a.what == "compaction":
        table = compaction(a.run, a.output, a.factors, a.ramp_time, a.hold_time)
    else:
        table = stop(a.run, a.output, a.ramps)
    a.output.mkdir(parents=True, exist_ok=True)
    table.to_csv(a.output / f"{a.what}.csv", index=False)
    text = markdown(table)
    (a.output / f"{a.what}.md").write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
