"""LAMMPS dumps, each read once: the last snapshot of a ``dump custom`` (atoms) or ``dump local``
(pair contacts) file as a pandas frame.

Lengths in d, velocities in d/tau, forces in mg. The table part of a snapshot is parsed by
pandas' C reader (``benchmarks/readers.py`` measures it against pyarrow, MDAnalysis and a
pure-Python split: it is the fastest of those that keep every float64 digit). A frame is cached
by the file's path, size and modification time, so the zeta, overlap and dz analyses of one
``granwall analyze`` share one parse of each dump (a motion run's first snapshot is its packing's
last one: read once for every motion of the packing). Nothing here writes.
"""

from __future__ import annotations

import hashlib
import io
import warnings
from dataclasses import dataclass
from collections import OrderedDict
from pathlib import Path

import numpy as np
import pandas as pd

from granwall.deck import liggghts
from granwall.runfolder import DamagedFile

#: Column names given to the side wall fix's per-atom array f_side_wall[1..7].
WALL_COLUMNS = ["wall_flag", "wall_fx", "wall_fy", "wall_fz", "wall_cx", "wall_cy", "wall_cz"]
#: Parsed dumps kept in memory (a 50,000-grain atoms frame is ~7 MB).
CACHED_FRAMES = 32


def last_snapshot(data: bytes) -> tuple[dict[str, list[str]], list[str], bytes]:
    """The last snapshot of a dump's bytes: ({ITEM name: header lines}, column names, table bytes)."""
    start = data.rfind(b"ITEM: TIMESTEP")
    if start < 0:
        raise ValueError("no ITEM: TIMESTEP")
    header, pos = {}, start
    while True:
        end = data.find(b"\n", pos)
        if end < 0:
            raise ValueError("no ATOMS or ENTRIES section")
        line = data[pos:end].decode()
        pos = end + 1
        if line.startswith("ITEM:"):
            item = line[6:].strip()
            if item.startswith(("ATOMS", "ENTRIES")):
                return header, item.split()[1:], data[pos:]
            header[item] = []
        elif header:
            header[list(header)[-1]].append(line)


def parse_snapshot(data: bytes) -> pd.DataFrame:
    """The last snapshot's table (float64); ValueError when rows are missing or incomplete."""
    header, columns, table = last_snapshot(data)
    expected = int(next(v for k, v in header.items() if k.startswith("NUMBER OF"))[0])
    if expected == 0:
        return pd.DataFrame(np.zeros((0, len(columns))), columns=columns)
    with warnings.catch_warnings():
        warnings.simplefilter("error", pd.errors.ParserWarning)  # a row with extra fields
        frame = pd.read_csv(io.BytesIO(table), sep=r"\s+", header=None, names=columns, index_col=False,
                            dtype=np.float64, engine="c")
    if len(frame) != expected or frame.isna().to_numpy().any():
        raise ValueError(f"{len(frame.dropna())} complete rows of {expected}")
    finite = np.isfinite(frame.to_numpy())
    if not finite.all():
        row, col = np.argwhere(~finite)[0]
        raise ValueError(f"{(~finite).any(axis=1).sum()} row(s) hold inf (first: row {row + 1}, column "
                         f"{columns[col]} = {frame.iat[row, col]})")
    return frame


_FRAMES: OrderedDict[tuple[str, str], pd.DataFrame] = OrderedDict()


def dump_frame(path: Path) -> pd.DataFrame:
    """The last snapshot of a dump (a copy); DamagedFile when it is cut short or not a dump. The
    parse is cached by the file's content (its BLAKE2 digest: reading and hashing the bytes costs
    a few ms per 5 MB, the parse ten times more), so a rewritten file is always parsed again."""
    data = Path(path).read_bytes()
    key = (str(path), hashlib.blake2b(data, digest_size=16).hexdigest())
    if key not in _FRAMES:
        try:
            _FRAMES[key] = parse_snapshot(data)
        except (ValueError, IndexError, StopIteration, pd.errors.ParserError, pd.errors.ParserWarning) as exc:
            raise DamagedFile(Path(path), f"not a complete LAMMPS dump ({exc})") from None
        while len(_FRAMES) > CACHED_FRAMES:
            _FRAMES.popitem(last=False)
    _FRAMES.move_to_end(key)
    return _FRAMES[key].copy()


def box_lower_corner(path: Path) -> np.ndarray:
    """(xlo, ylo, zlo) of the last snapshot's orthogonal box bounds (d)."""
    header, _, _ = last_snapshot(Path(path).read_bytes())
    bounds = next(v for k, v in header.items() if k.startswith("BOX BOUNDS"))
    return np.array([float(line.split()[0]) for line in bounds[:3]])


def read_pairs(path: Path) -> pd.DataFrame:
    """Pair contacts of a ``dump local`` file: id1 id2 (ints), fn (mg), ftx fty ftz, ft (mg)."""
    pairs = dump_frame(path)
    if "c_pair_contacts[1]" in pairs:  # a LIGGGHTS deck's pair dump: its own columns
        return liggghts.pairs_frame(pairs)
    return pairs.astype({"id1": np.int64, "id2": np.int64})


def read_atoms(path: Path) -> pd.DataFrame:
    """Atoms of a ``dump custom`` file in box coordinates (d), f_side_wall[i] renamed WALL_COLUMNS."""
    atoms = dump_frame(path)
    atoms = atoms.rename(columns={f"f_side_wall[{i + 1}]": n for i, n in enumerate(WALL_COLUMNS)})
    return atoms.astype({"id": np.int64, "type": np.int64}).sort_values("id").reset_index(drop=True)


@dataclass(frozen=True)
class Snapshot:
    """Atom positions in LAMMPS box coordinates (d), sorted by id."""

    ids: np.ndarray
    types: np.ndarray
    positions: np.ndarray
    radius: np.ndarray


def read_snapshot(path: Path) -> Snapshot:
    """Positions and radii of an atoms dump, from the same cached parse as ``read_atoms``."""
    atoms = read_atoms(path)
    return Snapshot(atoms["id"].to_numpy(), atoms["type"].to_numpy(), atoms[["x", "y", "z"]].to_numpy(),
                    atoms["radius"].to_numpy())


def read_snapshot_mdanalysis(path: Path) -> Snapshot:
    """The same with MDAnalysis' LAMMPS dump reader (``additional_columns`` radius): an
    independent reader, used by the tests and ``benchmarks/readers.py`` to check the one above.

    MDAnalysis moves the box's lower corner to the origin; the corner is added back so the
    cylinder axis is at x = y = 0 again. Positions are float32 in MDAnalysis, returned as float64.
    """
    import MDAnalysis as mda

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        u = mda.Universe(str(path), format="LAMMPSDUMP", additional_columns=["radius"],
                         lammps_coordinate_convention="unscaled", atom_style="id type x y z")
        ts = u.trajectory[-1]
        positions = ts.positions.astype(float) + box_lower_corner(path)
        radius = np.asarray(ts.data["radius"], dtype=float)
        ids = u.atoms.ids.astype(np.int64)
        types = u.atoms.types.astype(np.int64)
    order = np.argsort(ids)
    return Snapshot(ids[order], types[order], positions[order], radius[order])
