"""Observables of Landry & Grest (PRE 69, 031303): sigma_zz(z), force balance, pile height,
packing fraction, Janssen / Vanel-Clement fits, zeta = Ft/(mu Fn) and displacements dz.

Units: lengths and heights in d, forces in mg, stresses in mg/d^2, zeta dimensionless.
Inputs are plain tables (pandas) so that every function can be tested on hand-made data.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from granwall.analysis import fits
from granwall.model.physics import grain_volume, overlap_flag
from granwall.model.schema import Scene

#: The scene's defaults (the paper's values): Setup's, for observables computed on hand-made data.
_PAPER = Scene()


@dataclass(frozen=True)
class Setup:
    """What the observables need of a scene: radius R, slab dz, base top (d), grain mass (m),
    diameter (d), friction coefficients, mobile grain count, g (d/tau^2) and the contact model. A run's comes
    from its validated Scene (from_run); the defaults are the Scene's own, g = 1 is lj units' gravity."""

    radius: float
    slab: float = _PAPER.observe.profiles.slab
    base_top: float = _PAPER.base.thickness
    grain_mass: float = _PAPER.particles.mass
    diameter: float = _PAPER.particles.diameter
    mu: float = _PAPER.contact.mu
    mu_wall: float = _PAPER.contact.mu_wall
    n_mobile: int | None = None
    g: float = 1.0
    contact_model: str = "hooke"

    @classmethod
    def from_run(cls, run) -> "Setup":
        """The Setup of a granwall.analysis.readers.Run."""
        return cls(run.radius, run.slab, run.base_top, run.grain_mass, run.diameter, run.mu,
                   run.mu_wall, run.scene.particles.count, contact_model=run.scene.contact.model)

    @property
    def area(self) -> float:
        """Cross-section pi R^2 (d^2)."""
        return math.pi * self.radius**2

    @property
    def grain_density(self) -> float:
        """Material density (m/d^3)."""
        return self.grain_mass / grain_volume(self.diameter)

    @property
    def weight(self) -> float:
        """Weight of the mobile grains N m g (mg); NaN if N is unknown."""
        return math.nan if self.n_mobile is None else self.n_mobile * self.grain_mass * self.g


# ---- Stress profiles and force balance -------------------------------------------------------

def stress_profile(table: pd.DataFrame, setup: Setup) -> pd.DataFrame:
    """Per slab: z (centre, d), count, sigma_zz = -szz / (pi R^2 dz) (mg/d^2), wall_fz (mg),
    packing_fraction (count-based, over pi R^2 dz), force_stress = -szz/dz (mg, the vertical
    force through the horizontal plane averaged over the slab) and force_balance (mg).

    force_balance = m g N_above - W_above: the weight of the grains whose centres lie above the
    plane minus the side wall's upward force on them, averaged over the planes in the slab
    (half the slab's own grains and wall force count as above). Inertia is neglected (~0 at rest).
    """
    dz = setup.slab
    slab = table["slab"].to_numpy()
    count = table["count"].to_numpy(float)
    wall = table["wall_fz"].to_numpy(float)
    szz = table["szz"].to_numpy(float)
    above_n = np.cumsum(count[::-1])[::-1] - count / 2.0
    above_w = np.cumsum(wall[::-1])[::-1] - wall / 2.0
    grain = grain_volume(setup.diameter)
    return pd.DataFrame({
        "slab": slab, "z": (slab - 0.5) * dz, "count": count,
        "sigma_zz": -szz / (setup.area * dz), "wall_fz": wall,
        "packing_fraction": count * grain / (setup.area * dz),
        "force_stress": -szz / dz,
        "force_balance": setup.grain_mass * setup.g * above_n - above_w,
    })


def interior(profile: pd.DataFrame, setup: Setup, z0: float, bottom: float = 1.0, top: float = 1.0):
    """Mask of slabs lying wholly between base top + ``bottom`` and z0 - ``top`` (d)."""
    half = setup.slab / 2.0
    z = profile["z"].to_numpy()
    return (z - half >= setup.base_top + bottom) & (z + half <= z0 - top)


def closure(profile: pd.DataFrame, setup: Setup, z0: float, bottom: float = 1.0, top: float = 1.0,
            window: float = 2.0) -> dict:
    """Force-balance closure over the interior: rms and max of (force_stress - force_balance)
    divided by the weight of the mobile grains (dimensionless), both averaged over windows of
    ``window`` d of consecutive slabs (the per-atom virial puts half of each pair on each grain, so
    single 1 d slabs scatter by a few percent; the error only enters at window edges), and the
    per-slab rms ``closure_rms_slab``; ``closure_windows`` counts the windows used."""
    idx = np.nonzero(interior(profile, setup, z0, bottom, top))[0]
    weight = setup.weight if math.isfinite(setup.weight) else float(profile["force_balance"].max())
    diff = (profile["force_stress"] - profile["force_balance"]).to_numpy() / weight
    n = max(1, int(round(window / setup.slab)))
    chunks = [idx[i:i + n] for i in range(0, len(idx) - n + 1, n)] if len(idx) >= n else [idx]
    err = np.array([diff[c].mean() for c in chunks if len(c)])
    if err.size == 0 or not np.all(np.isfinite(err)):
        return {"closure_rms": math.nan, "closure_max": math.nan, "closure_rms_slab": math.nan,
                "closure_windows": int(err.size)}
    return {"closure_rms": float(np.sqrt(np.mean(err**2))), "closure_max": float(np.abs(err).max()),
            "closure_rms_slab": float(np.sqrt(np.mean(diff[idx] ** 2))), "closure_windows": int(err.size)}


def loads(profile: pd.DataFrame, setup: Setup, thermo: dict | None = None) -> dict:
    """Vertical loads (mg) on the mobile grains' supports, each measured on its own:

    weight N m g; wall_fz, the side wall's upward force (profile wall column, > 0 holds the
    pile up, < 0 drags it down); base_load, the force on the frozen base grains (fix freeze,
    the log's v_base_load); floor_load, the flat floor's upward force on the grains under or
    beside the base (the floor fix's contacts, v_floor_load) and floor_contacts, how many
    touch it. Balance: weight = wall_fz + base_load + floor_load at rest, so ``support_residual``
    = (weight - wall_fz - base_load - floor_load) / weight is ~0 for a packing at rest (NaN
    where the log lacks the base or floor column). ``support_by_difference`` = weight - wall_fz
    is what base and floor carry together."""
    wall = float(profile["wall_fz"].sum())
    thermo = thermo or {}
    base = float(thermo.get("v_base_load", math.nan))
    floor = float(thermo.get("v_floor_load", math.nan))
    out = {"weight": setup.weight, "wall_fz": wall, "wall_fraction": wall / setup.weight,
           "base_load": base, "floor_load": floor,
           "floor_contacts": float(thermo.get("v_floor_contacts", math.nan)),
           "under_base": float(thermo.get("v_under_base", math.nan)),
           "support_by_difference": setup.weight - wall,
           "support_residual": (setup.weight - wall - base - floor) / setup.weight,
           "base_fraction": base / setup.weight, "floor_fraction": floor / setup.weight}
    out["log_base_load"] = base  # the same number, under the name older tables used
    out["log_wall_fz"] = float(thermo.get("v_wall_fz", math.nan))
    out["log_wall_contacts"] = float(thermo.get("v_wall_contacts", math.nan))
    return out


def near_base_stress(profile: pd.DataFrame, setup: Setup, band: float = 3.0) -> dict:
    """sigma_zz (mg/d^2) near the base and elsewhere: ``sigma_bottom``, the mean over the slabs
    lying wholly within ``band`` d above the base top; ``sigma_above``, the largest over the slabs
    above that band (the rest of the pile); ``sigma_hydrostatic``, the weight over the area
    N m g / (pi R^2), the largest a pile can exert on its base with no wall pushing down."""
    half = setup.slab / 2.0
    z, sigma = profile["z"].to_numpy(), profile["sigma_zz"].to_numpy(float)
    bottom = (z - half >= setup.base_top) & (z + half <= setup.base_top + band)
    above = (z - half >= setup.base_top + band) & (profile["count"].to_numpy() > 0)
    return {"sigma_bottom": float(sigma[bottom].mean()) if bottom.any() else math.nan,
            "sigma_above": float(sigma[above].max()) if above.any() else math.nan,
            "sigma_hydrostatic": setup.weight / setup.area}


#: Validity limits: closure rms (fraction of the weight), and the near-base stress or base load
#: above which the base, not the pile's weight, sets the profile (the overlap's: physics.overlap_limit).
CLOSURE_LIMIT = 0.05
BASE_DOMINANCE = 1.5


def validity_flags(balance: dict | None = None, stress: dict | None = None, fitted: dict | None = None,
                   overlap: float | None = None, diameter: float = 1.0, log_flags: list | None = None,
                   model: str = "hooke") -> list[str]:
    """Reasons not to take a profile's numbers as results (empty list: none), one line each:

    * ``overlap`` (d, the largest contact overlap of the state) above the contact ``model``'s
      range (granwall.model.physics.overlap_limit: 1 % of d for Hooke, 7.4 % for Hertz);
    * ``balance["closure_rms"]`` (closure) above CLOSURE_LIMIT: the per-atom stress and the weight
      above each slab disagree, either because the pile is not at rest or because the per-atom
      split's error (a few % of the local stress: results/recompute) exceeds 5 % of the weight,
      as in a jammed pile whose stress is many times the hydrostatic;
    * dominated by the base: ``stress["sigma_bottom"]`` above BASE_DOMINANCE x the hydrostatic
      stress N m g / pi R^2, or ``balance["base_load"] + balance["floor_load"]`` above
      BASE_DOMINANCE x the weight: the wall pushes grains into the base;
    * a fit of ``fitted`` (model -> ProfileFit) whose Janssen length has a standard error above
      its value: undetermined;
    * ``log_flags``: what the run's log says (granwall.execute.monitor.run_flags), passed on."""
    flags = list(log_flags or [])
    if (flag := overlap_flag(overlap, model, diameter)) and not any(flag in f for f in flags):
        flags.append(flag)
    balance, stress = balance or {}, stress or {}
    rms = balance.get("closure_rms", math.nan)
    if rms is not None and math.isfinite(rms) and rms > CLOSURE_LIMIT:
        flags.append(f"force-balance closure rms {rms:.3g} > {CLOSURE_LIMIT:g} of the weight; affects sigma_zz "
                     "and its fits (the per-atom stress and the weight above each slab disagree: a pile not at "
                     "rest, or stresses so far above hydrostatic that the per-atom split's few % exceed it)")
    bottom, hydro = stress.get("sigma_bottom", math.nan), stress.get("sigma_hydrostatic", math.nan)
    if math.isfinite(bottom) and math.isfinite(hydro) and bottom > BASE_DOMINANCE * hydro:
        flags.append(f"dominated by the base: sigma_zz near the base {bottom:.3g} mg/d^2 > {BASE_DOMINANCE:g} x "
                     f"the hydrostatic {hydro:.3g} mg/d^2; affects sigma_zz, the fits and the wall share")
    support = balance.get("base_load", math.nan) + np.nan_to_num(balance.get("floor_load", 0.0))
    weight = balance.get("weight", math.nan)
    if math.isfinite(support) and math.isfinite(weight) and support > BASE_DOMINANCE * weight:
        flags.append(f"dominated by the base: base + floor carry {support:.3g} mg > {BASE_DOMINANCE:g} x "
                     f"the weight {weight:.3g} mg; affects sigma_zz, the fits and the wall share")
    for model, fit in (fitted or {}).items():
        if undetermined(fit):
            flags.append(f"{model} fit undetermined: l = {fit.params['janssen_length']:.3g} "
                         f"+- {fit.stderr['janssen_length']:.3g} d; affects that fit's l and kappa only")
    return flags


def undetermined(fit) -> bool:
    """True for a fit (fits.ProfileFit) whose Janssen length's standard error exceeds its value
    (or is not finite); an error string (no fit) is not a fit and returns False."""
    if isinstance(fit, str) or fit is None:
        return False
    value, err = fit.params["janssen_length"], fit.stderr["janssen_length"]
    return not (math.isfinite(value) and math.isfinite(err) and err <= abs(value))


#: The saturation stress sigma_base is averaged from this far (d) above the base top (the first layer on the
#: rough base carries its bumps' stress), over fits.saturation_stress_estimate's window.
SATURATION_ABOVE_BASE = 1.0


def sigma_base(profile: pd.DataFrame, setup: Setup) -> float:
    """Saturation stress (mg/d^2): mean sigma_zz over the 5 d from SATURATION_ABOVE_BASE above the base top;
    NaN where the profile has no such slabs."""
    try:
        return fits.saturation_stress_estimate(profile["z"], profile["sigma_zz"], setup.base_top + SATURATION_ABOVE_BASE)
    except ValueError:
        return math.nan


# ---- Pile height, packing fraction and fits -----------------------------------------------------

def pile_height(profile: pd.DataFrame, setup: Setup) -> float:
    """Top of the pile z0 (d): where the slab grain count falls to half its bulk (median) value,
    interpolated between slab centres, plus d/2 (grain centres -> top surface). A few stray grains
    above the surface do not move it. NaN for an empty pile."""
    z, count = profile["z"].to_numpy(), profile["count"].to_numpy(float)
    above = (z - setup.slab / 2.0 >= setup.base_top) & (count > 0)
    if not above.any():
        return math.nan
    half = np.median(count[above]) / 2.0
    k = int(np.nonzero(above & (count >= half))[0].max())
    if k + 1 >= len(z):
        return float(z[k] + setup.slab / 2.0)
    drop = (count[k] - half) / max(count[k] - count[k + 1], 1e-12)
    return float(z[k] + min(drop, 1.0) * setup.slab + setup.diameter / 2.0)


def packing_fraction(profile: pd.DataFrame, setup: Setup, z0: float) -> float:
    """Bulk packing fraction phi: mean count-based slab fraction over the interior (1 d margins),
    else over the occupied slabs above the base."""
    mask = interior(profile, setup, z0, 1.0, 2.0)
    if not mask.any():
        mask = (profile["z"].to_numpy() > setup.base_top) & (profile["count"].to_numpy() > 0)
    return float(profile["packing_fraction"][mask].mean()) if mask.any() else math.nan


def fit_profile(profile: pd.DataFrame, setup: Setup, z0: float, phi: float,
                bottom: float = 3.0, top: float = 1.0) -> dict:
    """Janssen and Vanel-Clement fits (granwall.analysis.fits) of sigma_zz on slabs from base top + ``bottom``
    to z0 - ``top`` (d), rho_g = phi x grain density x g (mg/d^3). {model: ProfileFit or error str}."""
    rho_g = fits.bulk_weight_density(phi, grain_density=setup.grain_density, g=setup.g)
    out = {}
    for model, fit in (("janssen", fits.fit_janssen), ("vanel_clement", fits.fit_vanel_clement)):
        try:
            out[model] = fit(profile["z"], profile["sigma_zz"], z0, rho_g, setup.radius,
                             setup.mu_wall, z_min=setup.base_top + bottom, z_max=z0 - top)
        except (ValueError, RuntimeError) as err:
            out[model] = str(err)
    return out


# ---- zeta = Ft / (mu Fn) ------------------------------------------------------------------------

#: zeta above which a contact counts as sliding, at the Coulomb criterion Ft = mu Fn: just under 1, so that
#: the round-off of the dumped forces (and the wall's tangential spring at its cap) still counts as sliding.
COULOMB_ZETA = 0.99


@dataclass(frozen=True)
class ZetaRegions:
    """Where zeta is sampled. Heights are fractions f = (z - base top)/(z0 - base top) of the pile:
    bulk and wall use ``middle``, wall top uses ``top``; bulk contacts need both grains at
    r < R - ``wall_margin`` (d). ``coulomb`` is the zeta above which a contact counts as sliding."""

    wall_margin: float = 2.0
    middle: tuple = (0.25, 0.75)
    top: tuple = (0.85, 1.01)
    coulomb: float = COULOMB_ZETA


def _height_fraction(z, setup: Setup, z0: float):
    return (np.asarray(z, float) - setup.base_top) / (z0 - setup.base_top)


def bulk_zeta(pairs: pd.DataFrame, atoms: pd.DataFrame, setup: Setup, z0: float,
              regions: ZetaRegions = ZetaRegions()) -> np.ndarray:
    """zeta = ft / (mu fn) of pair contacts between mobile grains both at r < R - wall_margin,
    with the pair's mean height in the middle of the pile; contacts with fn <= 0 are dropped."""
    pos = atoms.set_index("id")
    a, b = pos.loc[pairs["id1"]], pos.loc[pairs["id2"]]
    r_a, r_b = np.hypot(a["x"].to_numpy(), a["y"].to_numpy()), np.hypot(b["x"].to_numpy(), b["y"].to_numpy())
    f = _height_fraction((a["z"].to_numpy() + b["z"].to_numpy()) / 2.0, setup, z0)
    keep = ((r_a < setup.radius - regions.wall_margin) & (r_b < setup.radius - regions.wall_margin)
            & (a["type"].to_numpy() == 1) & (b["type"].to_numpy() == 1)
            & (f >= regions.middle[0]) & (f < regions.middle[1]) & (pairs["fn"].to_numpy() > 0))
    return pairs["ft"].to_numpy()[keep] / (setup.mu * pairs["fn"].to_numpy()[keep])


def max_overlap(atoms: pd.DataFrame, pairs: pd.DataFrame | None, setup: Setup) -> float:
    """Largest overlap (d) in a stage-end state: of the pair contacts (d - |r_i - r_j|, from the
    atoms dump's positions of the pairs dump's ids), of the side wall (r + d/2 - R) and of the
    floor (d/2 - z) for mobile grains; 0 when nothing overlaps."""
    mobile = atoms[atoms["type"] == 1]
    r = np.hypot(mobile["x"].to_numpy(), mobile["y"].to_numpy())
    half = setup.diameter / 2.0
    worst = [0.0, float((r + half - setup.radius).max(initial=0.0)),
             float((half - mobile["z"].to_numpy()).max(initial=0.0))]
    if pairs is not None and len(pairs):
        pos = atoms.set_index("id")[["x", "y", "z"]]
        a, b = pos.loc[pairs["id1"]].to_numpy(), pos.loc[pairs["id2"]].to_numpy()
        worst.append(float((setup.diameter - np.linalg.norm(a - b, axis=1)).max()))
    return max(worst)


def wall_forces(atoms: pd.DataFrame) -> pd.DataFrame:
    """Particle-wall contacts: z (d), fn = radial (inward) wall force, ft = the rest and fz, its vertical part (mg)."""
    touching = atoms[atoms["wall_flag"] > 0]
    x, y = touching["x"].to_numpy(), touching["y"].to_numpy()
    r = np.hypot(x, y)
    f = touching[["wall_fx", "wall_fy", "wall_fz"]].to_numpy()
    fn = -(f[:, 0] * x + f[:, 1] * y) / np.where(r > 0, r, 1.0)
    ft = np.sqrt(np.maximum((f**2).sum(axis=1) - fn**2, 0.0))
    return pd.DataFrame({"id": touching["id"].to_numpy(), "z": touching["z"].to_numpy(), "fn": fn, "ft": ft,
                         "fz": f[:, 2]})


def wall_zeta(atoms: pd.DataFrame, setup: Setup, z0: float, band: tuple) -> np.ndarray:
    """zeta = ft / (mu_wall fn) of wall contacts with height fraction in ``band`` (fn > 0)."""
    w = wall_forces(atoms)
    f = _height_fraction(w["z"], setup, z0)
    keep = (f >= band[0]) & (f < band[1]) & (w["fn"].to_numpy() > 0)
    return w["ft"].to_numpy()[keep] / (setup.mu_wall * w["fn"].to_numpy()[keep])


def zeta_sets(pairs, atoms, setup: Setup, z0: float, regions: ZetaRegions = ZetaRegions()) -> dict:
    """{"bulk", "wall", "wall_top"}: zeta arrays as in the paper's Fig. 10."""
    return {"bulk": bulk_zeta(pairs, atoms, setup, z0, regions) if pairs is not None else np.array([]),
            "wall": wall_zeta(atoms, setup, z0, regions.middle),
            "wall_top": wall_zeta(atoms, setup, z0, regions.top)}


def zeta_summary(zeta: np.ndarray, coulomb: float = COULOMB_ZETA) -> dict:
    """n, mean, median of zeta and the fraction at the Coulomb criterion (zeta > ``coulomb``)."""
    zeta = np.asarray(zeta, float)
    if zeta.size == 0:
        return {"n": 0, "mean": math.nan, "median": math.nan, "coulomb_fraction": math.nan}
    return {"n": int(zeta.size), "mean": float(zeta.mean()), "median": float(np.median(zeta)),
            "coulomb_fraction": float(np.mean(zeta > coulomb))}


def histogram(values: np.ndarray, edges: np.ndarray) -> pd.DataFrame:
    """Histogram table: bin_lo, bin_hi, count, density (per unit of the variable; values outside
    the edges are clipped into the end bins)."""
    values = np.clip(np.asarray(values, float), edges[0], edges[-1])
    count, _ = np.histogram(values, edges)
    total = max(count.sum(), 1)
    return pd.DataFrame({"bin_lo": edges[:-1], "bin_hi": edges[1:], "count": count,
                         "density": count / (total * np.diff(edges))})


#: zeta bins: 25 bins of 0.04 on [0, 1] (zeta > 1 only by round-off, clipped into the last bin).
ZETA_EDGES = np.linspace(0.0, 1.0, 26)


def dz_edges(dz: np.ndarray, bins: int = 60, least: float = 0.5) -> np.ndarray:
    """Symmetric histogram edges (d) covering max |dz|, at least +-``least`` d."""
    span = max(float(np.abs(dz).max()) if np.size(dz) else 0.0, least)
    return np.linspace(-span, span, bins + 1)


# ---- Displacements dz ---------------------------------------------------------------------------

def displacements(before, after) -> pd.DataFrame:
    """Mobile grains present in both readers.Snapshot objects: id, initial r0 and z0 (d), dz (d)."""
    keep_b = before.types == 1
    ids, ib, ia = np.intersect1d(before.ids[keep_b], after.ids, return_indices=True)
    p0 = before.positions[keep_b][ib]
    return pd.DataFrame({"id": ids, "r0": np.hypot(p0[:, 0], p0[:, 1]), "z0": p0[:, 2],
                         "dz": after.positions[ia, 2] - p0[:, 2]})


def dz_statistics(disp: pd.DataFrame, z_min: float) -> dict:
    """n, mean, std, min, max and quantiles of dz (d) over grains starting at z >= ``z_min`` (d)."""
    dz = disp.loc[disp["z0"] >= z_min, "dz"].to_numpy()
    if dz.size == 0:
        return {"n": 0}
    q = np.quantile(dz, [0.05, 0.5, 0.95])
    return {"n": int(dz.size), "mean": float(dz.mean()), "std": float(dz.std()), "min": float(dz.min()),
            "max": float(dz.max()), "q05": float(q[0]), "median": float(q[1]), "q95": float(q[2])}


def dz_map(disp: pd.DataFrame, radius: float, z_range: tuple, dr: float = 0.5, dzbin: float = 1.0) -> pd.DataFrame:
    """Mean dz (d) per (initial r, initial z) bin, grains with z0 in ``z_range`` (edges excluded)."""
    sel = disp[(disp["z0"] >= z_range[0]) & (disp["z0"] < z_range[1])]
    r_edges = np.arange(0.0, radius + dr / 2, dr)
    z_edges = np.arange(z_range[0], z_range[1] + dzbin / 2, dzbin)
    if len(z_edges) < 2 or sel.empty:
        return pd.DataFrame(columns=["r_lo", "r_hi", "z_lo", "z_hi", "n", "mean_dz"])
    total, _, _ = np.histogram2d(sel["r0"], sel["z0"], [r_edges, z_edges], weights=sel["dz"])
    n, _, _ = np.histogram2d(sel["r0"], sel["z0"], [r_edges, z_edges])
    ri, zi = np.meshgrid(np.arange(len(r_edges) - 1), np.arange(len(z_edges) - 1), indexing="ij")
    with np.errstate(invalid="ignore"):
        mean = total / n
    return pd.DataFrame({"r_lo": r_edges[ri.ravel()], "r_hi": r_edges[ri.ravel() + 1],
                         "z_lo": z_edges[zi.ravel()], "z_hi": z_edges[zi.ravel() + 1],
                         "n": n.ravel().astype(int), "mean_dz": mean.ravel()})


#: The dz analysis leaves out the grains starting in the bottom DZ_BOTTOM d (pinned by the base) and the top
#: DZ_TOP d (the free surface), as the paper's Figs. 8-9 do (z >= 10 d; the top ~16 d not imaged).
DZ_BOTTOM, DZ_TOP = 10.0, 16.0


def dz_cuts(setup: Setup, z0: float, bottom: float = DZ_BOTTOM, top: float = DZ_TOP) -> tuple:
    """(z_min, z_max) (d) of the dz analysis: the bottom ``bottom`` d and top ``top`` d excluded,
    each shrunk to a quarter of the pile above the base for small piles."""
    height = z0 - setup.base_top
    return (min(bottom, setup.base_top + height / 4.0), z0 - min(top, height / 4.0))
