"""Dump readers and the analysis of one stage-end state, against the number of grains.

    python benchmarks/readers.py [-o runs/bench-readers] [--grains 1000 8000 50000] [--repeat 5]
                                 [--atoms DUMP ...]

For each N it writes a synthetic pile in the format of granwall's dumps (an atoms ``dump custom``
with the side wall's 7 per-atom columns, and a pair ``dump local`` with 3 contacts per grain, both
as LAMMPS prints them: 6 significant digits, a trailing space on the pair rows), then times

* each reader on the same files, rows per second (median of ``--repeat``), and checks that it gives
  the numbers of the plain-Python reference parse (largest absolute difference):
  ``python split`` (granwall's reader before issue 11: str.split per row, one numpy array),
  ``pandas C`` (granwall's now: ``granwall.analysis.dumps``), ``pandas pyarrow``, ``numpy loadtxt``
  and MDAnalysis' LAMMPSDUMP reader (atoms only; float32 positions);
* granwall's analysis of one stage-end state (read both dumps, wall and bulk zeta sets and their
  histograms, the largest overlap, dz against a second snapshot and its r-z map), first call and
  again with the parse cached (as ``granwall analyze`` reads a packing's last dump for every motion).

``--atoms`` adds real atoms dumps (e.g. runs/paper-small/<run>/relax.atoms.dump) to the reader table.
The table goes to stdout and ``<output>/readers.md``; nothing here is a unit test.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from granwall.analysis import dumps
from granwall.analysis import observables as obs
from granwall.model.physics import grain_volume

ATOM_COLUMNS = "id type x y z radius vx vy vz " + " ".join(f"f_side_wall[{i}]" for i in range(1, 8))
PAIR_COLUMNS = "id1 id2 fn ftx fty ftz ft"


def synthetic_pile(n: int, seed: int = 1) -> tuple[np.ndarray, np.ndarray, float, float]:
    """n grain rows (16 columns) in a cylinder of R = sqrt(n / 500) * 5 d, 3n pair rows (7 columns),
    R (d) and the pile's top (d). Values are random but shaped like a pile's."""
    rng = np.random.default_rng(seed)
    radius = 5.0 * (n / 7500) ** (1 / 3) * 1.0
    height = n * grain_volume(1.0) / (0.6 * np.pi * radius ** 2)
    r = (radius - 0.5) * np.sqrt(rng.random(n))
    phi = 2 * np.pi * rng.random(n)
    z = 2.5 + height * rng.random(n)
    atoms = np.zeros((n, 16))
    atoms[:, 0], atoms[:, 1] = np.arange(1, n + 1), 1
    atoms[:, 2], atoms[:, 3], atoms[:, 4], atoms[:, 5] = r * np.cos(phi), r * np.sin(phi), z, 0.5
    atoms[:, 6:9] = 1e-5 * rng.standard_normal((n, 3))
    wall = r > radius - 0.5 - 0.3
    atoms[wall, 9] = 1.0
    atoms[wall, 10:13] = rng.standard_normal((wall.sum(), 3))
    atoms[wall, 13:16] = atoms[wall, 2:5]
    m = 3 * n
    i = rng.integers(1, n + 1, m)
    pairs = np.column_stack([i, np.minimum(i + rng.integers(1, 30, m), n), 10 * rng.random(m),
                             rng.standard_normal((m, 3)), rng.random(m)])
    return atoms, pairs, radius, 2.5 + height


def write_dump(path: Path, rows: np.ndarray, columns: str, local: bool, radius: float, top: float) -> None:
    """rows as LAMMPS writes a dump: %g with 6 digits, integers as integers."""
    kind = "ENTRIES" if local else "ATOMS"
    head = (f"ITEM: TIMESTEP\n1000\nITEM: NUMBER OF {kind}\n{len(rows)}\nITEM: BOX BOUNDS ff ff ff\n"
            f"{-radius - 1:.16e} {radius + 1:.16e}\n{-radius - 1:.16e} {radius + 1:.16e}\n"
            f"-1.0000000000000000e+00 {top + 20:.16e}\nITEM: {kind} {columns}\n")
    body = io.StringIO()
    np.savetxt(body, rows, fmt=["%d", "%d"] + ["%.6g"] * (rows.shape[1] - 2),
               delimiter=" ", newline=" \n" if local else "\n")
    path.write_text(head + body.getvalue())


# ---- readers ---------------------------------------------------------------------------------------


def python_split(path: Path) -> np.ndarray:
    _, columns, table = dumps.last_snapshot(path.read_bytes())
    rows = [ln.split() for ln in table.decode().splitlines() if ln.strip()]
    return np.array(rows, dtype=float).reshape(-1, len(columns))


def pandas_c(path: Path) -> np.ndarray:
    return dumps.parse_snapshot(path.read_bytes()).to_numpy()


def pandas_pyarrow(path: Path) -> np.ndarray:
    _, columns, table = dumps.last_snapshot(path.read_bytes())
    names = columns + (["_trailing"] if table[:table.find(b"\n")].endswith(b" ") else [])
    frame = pd.read_csv(io.BytesIO(table), sep=" ", header=None, names=names, engine="pyarrow")
    return frame[columns].to_numpy(dtype=float)


def numpy_loadtxt(path: Path) -> np.ndarray:
    _, columns, table = dumps.last_snapshot(path.read_bytes())
    return np.loadtxt(io.BytesIO(table), ndmin=2)


def mdanalysis(path: Path) -> np.ndarray:
    snap = dumps.read_snapshot_mdanalysis(path)
    return np.column_stack([snap.ids, snap.types, snap.positions, snap.radius])


READERS = {"python split": python_split, "pandas C": pandas_c, "pandas pyarrow": pandas_pyarrow,
           "numpy loadtxt": numpy_loadtxt, "MDAnalysis": mdanalysis}


def timed(fn, repeat: int):
    """(median seconds, last result) of ``repeat`` calls."""
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def reader_rows(path: Path, label: str, repeat: int) -> list[dict]:
    """One row per reader on ``path``: rows/s and the largest difference from the reference."""
    reference = python_split(path)
    with path.open("rb") as fh:
        local = b"ENTRIES" in fh.read(200)  # a pair dump: MDAnalysis reads atoms only
    out = []
    for name, reader in READERS.items():
        if name == "MDAnalysis" and local:
            continue
        seconds, values = timed(lambda: reader(path), repeat)
        if name == "MDAnalysis":  # id type x y z radius only, sorted by id
            order = np.argsort(reference[:, 0])
            ref = reference[order][:, :6]
        else:
            ref = reference
        out.append(dict(file=label, reader=name, rows=len(reference), seconds=seconds,
                        rows_per_s=len(reference) / seconds, max_abs_diff=float(np.max(np.abs(values - ref)))))
    return out


# ---- one stage-end state ---------------------------------------------------------------------------


def analyse_state(atoms_path: Path, pairs_path: Path, before_path: Path, radius: float, top: float) -> None:
    """What granwall analyze does with one stage-end state's dumps (analysis.collect.analyze_contacts
    and analyze_motion, without the figures)."""
    setup = obs.Setup(radius)
    atoms, pairs = dumps.read_atoms(atoms_path), dumps.read_pairs(pairs_path)
    obs.max_overlap(atoms, pairs, setup)
    for zeta in obs.zeta_sets(pairs, atoms, setup, top).values():
        obs.histogram(zeta, obs.ZETA_EDGES)
        obs.zeta_summary(zeta)
    disp = obs.displacements(dumps.read_snapshot(before_path), dumps.read_snapshot(atoms_path))
    cuts = obs.dz_cuts(setup, top)
    obs.dz_statistics(disp, cuts[0])
    obs.dz_map(disp, radius, cuts)


def state_rows(n: int, folder: Path, repeat: int) -> list[dict]:
    atoms, pairs, radius, top = synthetic_pile(n)
    paths = {k: folder / f"{n}.{k}.dump" for k in ("atoms", "pairs", "before")}
    write_dump(paths["atoms"], atoms, ATOM_COLUMNS, False, radius, top)
    write_dump(paths["pairs"], pairs, PAIR_COLUMNS, True, radius, top)
    moved = atoms.copy()
    moved[:, 4] -= 0.01 * np.random.default_rng(2).random(n)
    write_dump(paths["before"], moved, ATOM_COLUMNS, False, radius, top)
    rows = reader_rows(paths["atoms"], f"synthetic atoms, N = {n:,}", repeat)
    rows += reader_rows(paths["pairs"], f"synthetic pairs, {3 * n:,} contacts", repeat)
    state = []
    for cached in (False, True):
        def call():
            if not cached:
                dumps._FRAMES.clear()
            analyse_state(paths["atoms"], paths["pairs"], paths["before"], radius, top)
        if cached:
            call()
        seconds, _ = timed(call, repeat)
        state.append(dict(grains=n, contacts=3 * n, parse="cached" if cached else "first read", seconds=seconds))
    return rows, state


def markdown(readers: list[dict], states: list[dict]) -> str:
    lines = ["| dump | reader | rows | s (median) | rows/s | largest difference from the reference |",
             "|---|---|---|---|---|---|"]
    lines += [f"| {r['file']} | {r['reader']} | {r['rows']:,} | {r['seconds']:.4f} | {r['rows_per_s']:,.0f} | "
              f"{r['max_abs_diff']:.2g} |" for r in readers]
    lines += ["", "| grains | pair contacts | parse | s per stage-end state (median) |", "|---|---|---|---|"]
    lines += [f"| {s['grains']:,} | {s['contacts']:,} | {s['parse']} | {s['seconds']:.3f} |" for s in states]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("-o", "--output", type=Path, default=Path("runs/bench-readers"))
    p.add_argument("--grains", type=int, nargs="+", default=[1000, 8000, 50000])
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--atoms", type=Path, nargs="*", default=[], help="real atoms dumps to add to the reader table")
    a = p.parse_args(argv)
    a.output.mkdir(parents=True, exist_ok=True)
    readers, states = [], []
    print(f"load before: {os.getloadavg()[0]:.2f} (1 min)", file=sys.stderr)
    for n in a.grains:
        r, s = state_rows(n, a.output, a.repeat)
        readers += r
        states += s
    for path in a.atoms:
        readers += reader_rows(path, str(path), a.repeat)
    print(f"load after: {os.getloadavg()[0]:.2f} (1 min)", file=sys.stderr)
    text = markdown(readers, states)
    (a.output / "readers.md").write_text(text)
    (a.output / "readers.json").write_text(json.dumps({"readers": readers, "states": states}, indent=1))
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
