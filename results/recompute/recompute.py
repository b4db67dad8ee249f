#!/usr/bin/env python3
"""An independent recomputation of granwall's observables from a run folder's raw LAMMPS dumps.

Given an output folder of ``granwall run`` (its run folders), this script reads, per stage end that
has them, the atoms dump (``<stage>.atoms.dump``: positions, radii, the side wall's per-atom contact
array f_side_wall[1..7] = flag, force on the grain, contact point) and the pair dump
(``<stage>.pairs.dump``: ids, normal force fn, tangential force vector and magnitude on the first
grain), and recomputes, with its own code (numpy and pandas; nothing of granwall.analysis or
granwall.report; only the file names come from granwall.runfolder.files):

* the slab profile of sigma_zz (mg/d^2), in granwall's definition: the per-slab sum of the per-atom
  pair virial over pi R^2 dz, each contact's r_z F_z split half and half between its two grains
  (LAMMPS' ``compute stress/atom NULL pair``, negative in compression, is minus that virial; granwall
  reads its sum over ``chunk/atom bin/1d`` slabs), with F = fn n + Ft the force on the first grain,
  n the unit vector from the second grain's centre to the first's;
* two references granwall does not compute: the exact planar stress, each contact's F_z spread over
  the part of its branch (centre to centre) lying in the slab, and the exact weight balance, the
  weight of the grains above each plane minus the side wall's upward force on them, averaged over
  the planes of the slab (at rest the two are equal plane by plane: Newton's law for the grains
  above the plane);
* granwall's force-balance closure (the virial profile against the half-slab weight balance,
  per slab and over 2 d windows, over the slabs from 1 d above the base to 1 d below the top);
* the pile height z0 (where the slab count falls to half its median above the base), sigma_base
  (mean sigma_zz over the 5 d from 1 d above the base);
* the side wall's share of the weight: the wall's vertical force summed over the grains, over
  N m g with N the mobile grains in the dump;
* zeta = Ft / (mu Fn): of the wall contacts (normal from the wall's contact point to the grain's
  centre) in the middle of the pile (height fractions 0.25-0.75 of z0 above the base) and at its
  top (0.85-1.01), and of the bulk pair contacts (both grains mobile and at r < R - 2 d, the pair's
  mean height in the middle): n, mean, median, the fraction above 0.9 and above 0.99 (Coulomb),
  and the histogram in 25 bins of 0.04;

then compares each with granwall's analysis tables of the same runs and writes one CSV: quantity,
state (run:stage), granwall, recompute, difference (granwall - recompute). Rows of the two exact
references have no granwall value. Run it as

    python results/recompute/recompute.py RUNS_DIR --analysis ANALYSIS_DIR -o results/recompute/recompute.csv

Units: lengths in d, forces in mg, stresses in mg/d^2 (LAMMPS lj units, g = 1).
"""

from __future__ import annotations

import argparse
import io
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from granwall.runfolder.files import ATOMS, MANIFEST, PAIRS, PARAMS, stage_file

#: Height fractions of the pile (above the base) of the zeta regions; bulk contacts need both grains
#: this far (d) inside the wall; zeta above COULOMB counts as sliding, above NEAR as near Coulomb.
MIDDLE, TOP, WALL_MARGIN = (0.25, 0.75), (0.85, 1.01), 2.0
COULOMB, NEAR = 0.99, 0.9
ZETA_BINS = np.linspace(0.0, 1.0, 26)
#: The closure's margins (d) above the base top and below z0, and its window (d).
MARGIN, WINDOW = 1.0, 2.0


@dataclass(frozen=True)
class Geometry:
    """What the recomputation needs of a run's params.json: R, slab dz, base top (d), grain mass (m),
    friction coefficients mu (pairs) and mu_wall (the wall in this run), number of slabs, g = 1."""

    radius: float
    slab: float
    base_top: float
    mass: float
    mu: float
    mu_wall: float
    n_slabs: int
    g: float = 1.0

    @property
    def area(self) -> float:
        return math.pi * self.radius**2


def geometry(folder: Path) -> Geometry:
    """The Geometry of a run folder, from params.json (and the manifest's slab count)."""
    p = json.loads((folder / PARAMS).read_text())
    part, contact = p["particles"], p["contact"]
    mass = part["density"] * math.pi / 6.0 * part["diameter"] ** 3
    mu_wall = next((s["mu_wall"] for s in p["protocol"] if s["stage"] == "move_wall"
                    and s.get("mu_wall") is not None), contact["mu_wall"])
    slabs = json.loads((folder / MANIFEST).read_text())["profile_slabs"]
    return Geometry(p["container"]["radius"], p["observe"]["profiles"]["slab"], p["base"]["thickness"],
                    mass, contact["mu"], mu_wall, int(slabs))


def read_dump(path: Path) -> pd.DataFrame:
    """The last snapshot of a LAMMPS text dump (``dump custom`` or ``dump local``) as float64 columns."""
    data = Path(path).read_bytes()
    lines = data[data.rfind(b"ITEM: TIMESTEP"):].split(b"\n")
    head = next(k for k, line in enumerate(lines) if line.startswith((b"ITEM: ATOMS", b"ITEM: ENTRIES")))
    names = lines[head].decode().split()[2:]
    body = b"\n".join(lines[head + 1:])
    frame = pd.read_csv(io.BytesIO(body), sep=r"\s+", header=None, names=names, index_col=False, dtype=float)
    expected = int(lines[3])
    if len(frame) != expected:
        raise ValueError(f"{path}: {len(frame)} rows, the header says {expected}")
    return frame


#: The side wall fix's per-atom array f_side_wall[1..7]: contact flag, force on the grain, contact point.
WALL = ["wall_flag", "wall_fx", "wall_fy", "wall_fz", "wall_cx", "wall_cy", "wall_cz"]


def read_atoms(path: Path) -> pd.DataFrame:
    """An atoms dump's last snapshot, the wall columns named WALL, ids and types as integers."""
    atoms = read_dump(path).rename(columns={f"f_side_wall[{i + 1}]": n for i, n in enumerate(WALL)})
    return atoms.astype({"id": np.int64, "type": np.int64})


def read_pairs(path: Path) -> pd.DataFrame:
    """A pair dump's last snapshot: id1 id2 fn ftx fty ftz ft (fn > 0 repulsive; Ft on grain id1)."""
    return read_dump(path).astype({"id1": np.int64, "id2": np.int64})


# ---- sigma_zz(z) ---------------------------------------------------------------------------------

def slab_of(z: np.ndarray, geo: Geometry) -> np.ndarray:
    """The slab index of each height (0 .. n_slabs-1; -1 outside [0, n_slabs dz))."""
    k = np.floor(np.asarray(z, float) / geo.slab).astype(int)
    return np.where((k >= 0) & (k < geo.n_slabs), k, -1)


def _add(values: np.ndarray, slabs: np.ndarray, n: int) -> np.ndarray:
    out = np.zeros(n)
    keep = slabs >= 0
    np.add.at(out, slabs[keep], values[keep])
    return out


def contact_vectors(atoms: pd.DataFrame, pairs: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """(branch r_1 - r_2, force F on grain 1 from grain 2) of every pair contact (d, mg; N x 3)."""
    pos = atoms.set_index("id")[["x", "y", "z"]]
    branch = pos.loc[pairs["id1"]].to_numpy() - pos.loc[pairs["id2"]].to_numpy()
    normal = branch / np.linalg.norm(branch, axis=1)[:, None]
    force = pairs["fn"].to_numpy()[:, None] * normal + pairs[["ftx", "fty", "ftz"]].to_numpy()
    return branch, force


def virial_sigma(atoms: pd.DataFrame, pairs: pd.DataFrame, geo: Geometry) -> np.ndarray:
    """sigma_zz per slab (mg/d^2): half of each contact's r_z F_z on each grain, summed per slab."""
    branch, force = contact_vectors(atoms, pairs)
    half = 0.5 * branch[:, 2] * force[:, 2]
    z = atoms.set_index("id")["z"]
    total = sum(_add(half, slab_of(z.loc[pairs[c]].to_numpy(), geo), geo.n_slabs) for c in ("id1", "id2"))
    return total / (geo.area * geo.slab)


def plane_sigma(atoms: pd.DataFrame, pairs: pd.DataFrame, geo: Geometry) -> np.ndarray:
    """The exact planar stress averaged over each slab (mg/d^2): each contact's vertical force on its
    upper grain, over the part of its branch's z extent inside the slab, over pi R^2 dz."""
    branch, force = contact_vectors(atoms, pairs)
    z1 = atoms.set_index("id")["z"].loc[pairs["id1"]].to_numpy()
    lo, hi = np.minimum(z1, z1 - branch[:, 2]), np.maximum(z1, z1 - branch[:, 2])
    upward = np.sign(branch[:, 2]) * force[:, 2]  # force on the upper grain from the lower one
    edges = np.arange(geo.n_slabs + 1) * geo.slab
    inside = np.clip(np.minimum(hi[:, None], edges[None, 1:]) - np.maximum(lo[:, None], edges[None, :-1]), 0, None)
    return (upward[:, None] * inside).sum(axis=0) / (geo.area * geo.slab)


def balance_sigma(atoms: pd.DataFrame, geo: Geometry, exact: bool = True) -> np.ndarray:
    """The weight above each plane minus the side wall's upward force on those grains, over pi R^2
    (mg/d^2), averaged over the planes of each slab: exactly (a grain at height z inside the slab
    counts for the fraction (z - slab bottom) / dz of the planes) or, ``exact=False``, as granwall's
    force_balance column does it (half of the slab's own grains count as above)."""
    mobile = atoms[atoms["type"] == 1]
    z = mobile["z"].to_numpy()
    load = geo.mass * geo.g - mobile["wall_fz"].to_numpy()
    k = slab_of(z, geo)
    own = (z - k * geo.slab) / geo.slab if exact else np.full(len(z), 0.5)
    per_slab = _add(load, k, geo.n_slabs)
    above = np.cumsum(per_slab[::-1])[::-1] - per_slab  # grains in the slabs above
    return (above + _add(load * own, k, geo.n_slabs)) / geo.area


# ---- heights, wall share, zeta ---------------------------------------------------------------------

def slab_counts(atoms: pd.DataFrame, geo: Geometry) -> np.ndarray:
    """Grains (mobile and base) per slab."""
    return _add(np.ones(len(atoms)), slab_of(atoms["z"].to_numpy(), geo), geo.n_slabs)


def pile_height(counts: np.ndarray, geo: Geometry, diameter: float = 1.0) -> float:
    """z0 (d): the height where the slab count falls to half its median over the occupied slabs above
    the base, interpolated between slab centres, plus d/2."""
    centre = (np.arange(len(counts)) + 0.5) * geo.slab
    occupied = (centre - geo.slab / 2 >= geo.base_top) & (counts > 0)
    half = np.median(counts[occupied]) / 2.0
    k = int(np.flatnonzero(occupied & (counts >= half))[-1])
    if k + 1 == len(counts):
        return float(centre[k] + geo.slab / 2)
    step = min((counts[k] - half) / max(counts[k] - counts[k + 1], 1e-12), 1.0)
    return float(centre[k] + step * geo.slab + diameter / 2.0)


def interior_slabs(geo: Geometry, z0: float) -> np.ndarray:
    """Indices of the slabs lying wholly between base top + MARGIN and z0 - MARGIN."""
    bottom = np.arange(geo.n_slabs) * geo.slab
    return np.flatnonzero((bottom >= geo.base_top + MARGIN) & (bottom + geo.slab <= z0 - MARGIN))


def rms_difference(a: np.ndarray, b: np.ndarray, slabs: np.ndarray, scale: float, window: int = 1) -> float:
    """rms over ``slabs`` of (a - b) / scale, averaged first over consecutive runs of ``window`` slabs."""
    diff = (a - b)[slabs] / scale
    n = len(diff) // window
    means = diff[:n * window].reshape(n, window).mean(axis=1) if n else diff
    return float(np.sqrt(np.mean(means**2)))


def relative_rms(a: np.ndarray, b: np.ndarray, slabs: np.ndarray, window: int = 1) -> float:
    """rms over ``slabs`` of (a - b) / b, each first summed over consecutive runs of ``window`` slabs."""
    n = len(slabs) // window
    a, b = (v[slabs][:n * window].reshape(n, window).sum(axis=1) for v in (a, b))
    return float(np.sqrt(np.mean(((a - b) / b) ** 2)))


def wall_contacts(atoms: pd.DataFrame) -> pd.DataFrame:
    """Grain-wall contacts: z (d), fn, ft, fz (mg); the normal runs from the contact point to the centre."""
    t = atoms[atoms["wall_flag"] > 0]
    centre, point = t[["x", "y", "z"]].to_numpy(), t[["wall_cx", "wall_cy", "wall_cz"]].to_numpy()
    force = t[["wall_fx", "wall_fy", "wall_fz"]].to_numpy()
    normal = (centre - point) / np.linalg.norm(centre - point, axis=1)[:, None]
    fn = (force * normal).sum(axis=1)
    ft = np.linalg.norm(force - fn[:, None] * normal, axis=1)
    return pd.DataFrame({"z": t["z"].to_numpy(), "fn": fn, "ft": ft, "fz": force[:, 2]})


def height_fraction(z, geo: Geometry, z0: float) -> np.ndarray:
    return (np.asarray(z, float) - geo.base_top) / (z0 - geo.base_top)


def wall_zeta(atoms: pd.DataFrame, geo: Geometry, z0: float, band: tuple) -> np.ndarray:
    w = wall_contacts(atoms)
    f = height_fraction(w["z"], geo, z0)
    keep = (f >= band[0]) & (f < band[1]) & (w["fn"] > 0)
    return (w["ft"] / (geo.mu_wall * w["fn"]))[keep].to_numpy()


def bulk_zeta(atoms: pd.DataFrame, pairs: pd.DataFrame, geo: Geometry, z0: float) -> np.ndarray:
    a = atoms.set_index("id")
    one, two = a.loc[pairs["id1"]], a.loc[pairs["id2"]]
    def inner(g: pd.DataFrame) -> np.ndarray:  # a mobile grain WALL_MARGIN or more inside the wall
        return (np.hypot(g["x"], g["y"]).to_numpy() < geo.radius - WALL_MARGIN) & (g["type"].to_numpy() == 1)

    f = height_fraction((one["z"].to_numpy() + two["z"].to_numpy()) / 2, geo, z0)
    fn = pairs["fn"].to_numpy()
    keep = inner(one) & inner(two) & (f >= MIDDLE[0]) & (f < MIDDLE[1]) & (fn > 0)
    return pairs["ft"].to_numpy()[keep] / (geo.mu * fn[keep])


def zeta_stats(zeta: np.ndarray) -> dict:
    """n, mean, median, fraction above NEAR and above COULOMB, and the 25-bin histogram counts."""
    counts, _ = np.histogram(np.clip(zeta, 0.0, 1.0), ZETA_BINS)
    if zeta.size == 0:
        return {"n": 0, "hist": counts}
    return {"n": int(zeta.size), "mean": float(zeta.mean()), "median": float(np.median(zeta)),
            "above_0.9": float(np.mean(zeta > NEAR)), "coulomb_fraction": float(np.mean(zeta > COULOMB)),
            "hist": counts}


# ---- one state, recomputed --------------------------------------------------------------------------

def slab_profile(atoms: pd.DataFrame, pairs: pd.DataFrame, geo: Geometry) -> pd.DataFrame:
    """Per slab (numbered from 1, as LAMMPS' chunks): centre z (d), grain count and the four sigma_zz
    (mg/d^2): the virial's (granwall's definition), the exact planar stress, the exact weight
    balance and granwall's half-slab weight balance."""
    return pd.DataFrame({"slab": np.arange(1, geo.n_slabs + 1), "z": (np.arange(geo.n_slabs) + 0.5) * geo.slab,
                         "count": slab_counts(atoms, geo), "sigma_virial": virial_sigma(atoms, pairs, geo),
                         "sigma_plane": plane_sigma(atoms, pairs, geo), "sigma_balance": balance_sigma(atoms, geo),
                         "sigma_balance_half": balance_sigma(atoms, geo, exact=False)})


def stress_numbers(profile: pd.DataFrame, geo: Geometry, z0: float, weight: float) -> dict:
    """sigma_base (mg/d^2), granwall's closure (per slab and over 2 d windows) and the exact references'
    rms differences, each over the interior slabs and in units of the weight over pi R^2 (the _rel_
    ones: of the exact planar stress itself)."""
    inner, scale = interior_slabs(geo, z0), weight / geo.area
    window = max(1, round(WINDOW / geo.slab))
    virial, plane, exact, half = (profile[c].to_numpy() for c in
                                  ("sigma_virial", "sigma_plane", "sigma_balance", "sigma_balance_half"))
    z = profile["z"].to_numpy()
    base_band = (z >= geo.base_top + 1.0) & (z < geo.base_top + 6.0)
    return {"sigma_base": float(virial[base_band].mean()),
            "closure_rms_slab": rms_difference(virial, half, inner, scale),
            "closure_rms": rms_difference(virial, half, inner, scale, window),
            "plane_vs_balance_rms_slab": rms_difference(plane, exact, inner, scale),
            "virial_vs_plane_rms_slab": rms_difference(virial, plane, inner, scale),
            "virial_vs_plane_rms_2d": rms_difference(virial, plane, inner, scale, window),
            "virial_vs_plane_rel_rms_slab": relative_rms(virial, plane, inner),
            "virial_vs_plane_rel_rms_2d": relative_rms(virial, plane, inner, window)}


def recompute_state(folder: Path, label: str) -> tuple[dict, pd.DataFrame]:
    """Every recomputed number of stage ``label``'s end in run ``folder``: (scalars, slab profile)."""
    geo = geometry(folder)
    atoms = read_atoms(folder / stage_file(label, ATOMS))
    pairs = read_pairs(folder / stage_file(label, PAIRS))
    mobile = atoms["type"] == 1
    weight = int(mobile.sum()) * geo.mass * geo.g
    profile = slab_profile(atoms, pairs, geo)
    z0 = pile_height(profile["count"].to_numpy(), geo)
    profile["interior"] = profile.index.isin(interior_slabs(geo, z0))
    out = {"pile_height": z0, "weight": weight, "wall_share": atoms.loc[mobile, "wall_fz"].sum() / weight}
    out |= stress_numbers(profile, geo, z0, weight)
    regions = {"bulk": bulk_zeta(atoms, pairs, geo, z0), "wall": wall_zeta(atoms, geo, z0, MIDDLE),
               "wall_top": wall_zeta(atoms, geo, z0, TOP)}
    for region, zeta in regions.items():
        out |= {f"zeta_{region}_{k}": v for k, v in zeta_stats(zeta).items()}
    return out, profile


def done_states(root: Path) -> list[tuple[Path, str]]:
    """(run folder, stage label) of every stage end with an atoms and a pair dump in every done run
    under ``root``, in the order of the manifest's stages."""
    out = []
    for folder in sorted(p for p in root.iterdir() if (p / MANIFEST).is_file()):
        manifest = json.loads((folder / MANIFEST).read_text())
        if manifest.get("status") != "done":
            print(f"skipped {folder.name}: {manifest.get('status')}", file=sys.stderr)
            continue
        labels = [s["label"] for s in manifest["stages"]]
        out += [(folder, lb) for lb in labels
                if all((folder / stage_file(lb, kind)).is_file() for kind in (ATOMS, PAIRS))]
    return out


# ---- granwall's numbers of the same state ----------------------------------------------------------

#: granwall's analysis tables the comparison reads.
TABLES = ("heights", "force_balance", "zeta_summary", "zeta_hist", "wall_mobilisation", "profiles")


def read_tables(analysis: Path) -> dict[str, pd.DataFrame]:
    """granwall's analysis tables (TABLES) in an analysis folder, from their CSVs."""
    return {n: pd.read_csv(analysis / f"{n}.csv") for n in TABLES if (analysis / f"{n}.csv").is_file()}


def granwall_state(tables: dict, run: str, label: str) -> tuple[dict, pd.DataFrame]:
    """granwall's numbers of one stage end, under recompute_state's names, and its slab profile."""
    def row(name, **match):
        t = tables.get(name, pd.DataFrame(columns=["run", "label", *match]))
        keep = (t["run"] == run) & (t["label"] == label)
        for k, v in match.items():
            keep &= t[k] == v
        return t[keep]

    out = {}
    heights, balance = row("heights", source="stage"), row("force_balance", source="stage")
    if len(heights):
        out |= {"pile_height": heights["pile_height"].iloc[0], "sigma_base": heights["sigma_base"].iloc[0]}
    if len(balance):
        out |= {k: balance[k].iloc[0] for k in ("weight", "closure_rms_slab", "closure_rms")}
        out["wall_share"] = balance["wall_fraction"].iloc[0]
    for _, s in row("zeta_summary").iterrows():
        out |= {f"zeta_{s['region']}_{k}": s[k] for k in ("n", "mean", "median", "coulomb_fraction")}
        hist = row("zeta_hist", region=s["region"]).sort_values("bin_lo")
        out[f"zeta_{s['region']}_hist"] = hist["count"].to_numpy()
    mob = row("wall_mobilisation")
    if len(mob):
        out["zeta_wall_above_0.9"] = mob["wall_zeta_above_0.9"].iloc[0]
    profile = row("profiles", source="stage")
    return out, profile


# ---- the comparison -----------------------------------------------------------------------------

#: Recompute-only rows: the exact references granwall does not compute.
OWN_ONLY = ("plane_vs_balance_rms_slab", "virial_vs_plane_rms_slab", "virial_vs_plane_rms_2d",
            "virial_vs_plane_rel_rms_slab", "virial_vs_plane_rel_rms_2d")


def compare_state(state: str, mine: dict, mine_profile: pd.DataFrame, theirs: dict,
                  their_profile: pd.DataFrame) -> list[dict]:
    """Rows (quantity, state, granwall, recompute, difference) of one stage end."""
    rows = []

    def add(quantity, granwall, recompute, difference=None):
        rows.append({"quantity": quantity, "state": state, "granwall": granwall, "recompute": recompute,
                     "difference": granwall - recompute if difference is None else difference})

    for key, value in mine.items():
        if key.endswith("_hist"):
            if key in theirs:
                add(f"{key} sum |count difference|", int(theirs[key].sum()), int(value.sum()),
                    int(np.abs(theirs[key] - value).sum()))
        elif key in OWN_ONLY:
            add(key, math.nan, value, math.nan)
        elif key in theirs:
            add(key, theirs[key], value)
    if len(their_profile):
        merged = mine_profile.merge(their_profile[["slab", "sigma_zz", "count"]], on="slab", suffixes=("", "_gw"))
        diff = (merged["sigma_zz"] - merged["sigma_virial"]).to_numpy()
        worst = int(np.argmax(np.abs(diff)))
        add("sigma_zz at the slab of largest |difference|", merged["sigma_zz"].iloc[worst],
            merged["sigma_virial"].iloc[worst])
        inner = merged["interior"].to_numpy()
        add("sigma_interior_mean", float(merged["sigma_zz"][inner].mean()),
            float(merged["sigma_virial"][inner].mean()))
        add("slab count sum |count difference|", int(merged["count_gw"].sum()), int(merged["count"].sum()),
            int(np.abs(merged["count_gw"] - merged["count"]).sum()))
    return rows


def compare(root: Path, tables: dict[str, pd.DataFrame]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(comparison rows, recomputed slab profiles) of every done stage end under ``root``, against
    granwall's ``tables`` (name -> DataFrame, as read_tables gives them)."""
    rows, profiles = [], []
    for folder, label in done_states(root):
        run = json.loads((folder / MANIFEST).read_text())["name"]
        mine, mine_profile = recompute_state(folder, label)
        theirs, their_profile = granwall_state(tables, run, label)
        rows += compare_state(f"{run}:{label}", mine, mine_profile, theirs, their_profile)
        granwall = their_profile.set_index("slab")["sigma_zz"] if len(their_profile) else pd.Series(dtype=float)
        profiles.append(mine_profile.assign(run=run, label=label,
                                            sigma_granwall=mine_profile["slab"].map(granwall)))
    return pd.DataFrame(rows), pd.concat(profiles, ignore_index=True)


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per quantity: states compared, the largest |difference| and the largest relative one."""
    t = table.assign(abs_diff=table["difference"].abs(),
                     rel_diff=(table["difference"] / table["granwall"].abs()).abs())
    return t.groupby("quantity", sort=False).agg(states=("state", "size"), max_abs_difference=("abs_diff", "max"),
                                                 max_rel_difference=("rel_diff", "max"),
                                                 recompute_min=("recompute", "min"), recompute_max=("recompute", "max"))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", type=Path, help="an output folder of granwall run (its run folders)")
    ap.add_argument("--analysis", type=Path, help="granwall's analysis of it (default RUNS/analysis)")
    ap.add_argument("-o", "--output", type=Path, default=Path("recompute.csv"), help="the comparison CSV")
    ap.add_argument("--profiles", type=Path, help="also write the slab profiles (recomputed, and granwall's "
                    "sigma_zz as sigma_granwall) to this CSV")
    args = ap.parse_args(argv)
    table, profiles = compare(args.runs, read_tables(args.analysis or args.runs / "analysis"))
    table.to_csv(args.output, index=False, float_format="%.10g")
    if args.profiles:
        profiles.to_csv(args.profiles, index=False, float_format="%.10g")
    with pd.option_context("display.width", 160, "display.max_columns", 10):
        print(summary(table).to_string(float_format=lambda v: f"{v:.3g}"))
    print(f"wrote {args.output} ({len(table)} rows)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
