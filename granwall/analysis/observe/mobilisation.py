"""How far the side wall's friction is mobilised, and what Janssen's form makes of it (issue 17);
the observable ``WallMobilisation`` writes it for every stage end of every analysed run.

Per stage-end state, over the pile's middle band (heights 0.25-0.75 of the pile above the base,
``ZetaRegions.middle``, the same fraction at every radius):

- wall zeta = Ft / (mu_w Fn) of the grain-wall contacts: mean, median, fraction above 0.9;
- the force-weighted mobilisation M = sum(Ft,z) / (mu_w sum(Fn)), the vertical friction the wall
  carries over the most it could carry (1 = every contact sliding upward);
- the stress ratio at the wall K = sigma_rr / sigma_zz, sigma_rr = sum(Fn) / (2 pi R h) from the
  wall's normal forces over the band of height h, sigma_zz the slabs' mean over the same band;
- Janssen's saturation stress with mu_w replaced by the mobilised friction M mu_w:
  sigma_pred / (rho g R) = 1 / (2 K mu_w M), beside the measured one.

Units: lengths in d, forces in mg, stresses in mg/d^2; M, K, zeta and the scaled stresses are
dimensionless. Uncertainties are standard errors over five equal sub-bands of the middle band.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from granwall.analysis import fits
from granwall.analysis import observables as obs
from granwall.analysis.observe.base import Observable, State

#: A wall contact counts as near the Coulomb limit above this zeta (the issue's "fraction above 0.9").
NEAR_COULOMB = 0.9
#: Sub-bands of the middle band whose scatter gives the standard errors.
SUB_BANDS = 5


def wall_contacts(atoms: pd.DataFrame, setup: obs.Setup, z0: float, band: tuple) -> pd.DataFrame:
    """Grain-wall contacts (fn > 0) with height fraction in ``band``: z, fn, ft and fz (mg), zeta."""
    w = obs.wall_forces(atoms)
    f = (w["z"].to_numpy() - setup.base_top) / (z0 - setup.base_top)
    out = w[(f >= band[0]) & (f < band[1]) & (w["fn"].to_numpy() > 0)]
    return out.assign(zeta=out["ft"] / (setup.mu_wall * out["fn"]))


def _sub_band_error(contacts: pd.DataFrame, edges: np.ndarray, statistic) -> float:
    """Standard error of ``statistic(part, lo, hi)`` over the sub-bands [lo, hi) of ``edges`` (d)."""
    values = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        part = contacts[(contacts["z"] >= lo) & (contacts["z"] < hi)]
        if len(part) > 1:
            values.append(statistic(part, lo, hi))
    return float(np.std(values, ddof=1) / math.sqrt(len(values))) if len(values) > 1 else math.nan


def mobilisation(contacts: pd.DataFrame, mu_wall: float) -> float:
    """Force-weighted mobilisation sum(fz) / (mu_wall sum(fn)) of a contact table (dimensionless)."""
    total = contacts["fn"].sum()
    return float(contacts["fz"].sum() / (mu_wall * total)) if total > 0 else math.nan


def band_heights(setup: obs.Setup, z0: float, band: tuple) -> tuple[float, float]:
    """The band's (bottom, top) heights (d) from its height fractions."""
    h = z0 - setup.base_top
    return setup.base_top + band[0] * h, setup.base_top + band[1] * h


def wall_stress_ratio(contacts: pd.DataFrame, profile: pd.DataFrame, setup: obs.Setup,
                      z_lo: float, z_hi: float) -> dict:
    """sigma_rr at the wall (mg/d^2), the band's mean sigma_zz (mg/d^2) and K = their ratio."""
    sigma_rr = contacts["fn"].sum() / (2.0 * math.pi * setup.radius * (z_hi - z_lo))
    z = profile["z"].to_numpy()
    inside = (z >= z_lo) & (z < z_hi)
    sigma_zz = float(profile["sigma_zz"].to_numpy()[inside].mean()) if inside.any() else math.nan
    return {"sigma_rr_wall": float(sigma_rr), "sigma_zz_band": sigma_zz, "K_wall": float(sigma_rr / sigma_zz)}


def janssen_prediction(k_wall: float, mu_wall: float, mobilised: float) -> float:
    """Janssen's saturation stress over rho g R with the friction mu_w M: 1 / (2 K mu_w M)."""
    return 1.0 / (2.0 * k_wall * mu_wall * mobilised)


def wall_summary(contacts: pd.DataFrame, profile: pd.DataFrame, setup: obs.Setup, z0: float,
                 band: tuple) -> dict:
    """Every wall quantity of the module docstring for one state, with sub-band standard errors."""
    z_lo, z_hi = band_heights(setup, z0, band)
    edges = np.linspace(z_lo, z_hi, SUB_BANDS + 1)
    zeta = contacts["zeta"].to_numpy()
    m = mobilisation(contacts, setup.mu_wall)
    out = {"wall_contacts": len(contacts), "wall_zeta_mean": float(zeta.mean()),
           "wall_zeta_mean_err": float(zeta.std(ddof=1) / math.sqrt(len(zeta))),
           "wall_zeta_median": float(np.median(zeta)), "wall_zeta_above_0.9": float(np.mean(zeta > NEAR_COULOMB)),
           "mobilisation": m,
           "mobilisation_err": _sub_band_error(contacts, edges, lambda c, lo, hi: mobilisation(c, setup.mu_wall))}
    out |= wall_stress_ratio(contacts, profile, setup, z_lo, z_hi)
    out["K_wall_err"] = _sub_band_error(contacts, edges, lambda c, lo, hi: wall_stress_ratio(
        c, profile, setup, lo, hi)["K_wall"])
    return out


def profile_summary(profile: pd.DataFrame, setup: obs.Setup, z0: float, model: str) -> dict:
    """Pile height, packing fraction, wall share and the ``model`` fit (kappa, l, a, sigma_sat / rho g R)."""
    phi = obs.packing_fraction(profile, setup, z0)
    rho_g_r = fits.bulk_weight_density(phi, grain_density=setup.grain_density, g=setup.g) * setup.radius
    out = {"pile_height": z0 - setup.base_top, "packing_fraction": phi,
           "wall_share": obs.loads(profile, setup)["wall_fraction"], "rho_g_R": rho_g_r}
    fit = obs.fit_profile(profile, setup, z0, phi).get(model)
    if isinstance(fit, str) or fit is None:
        return out | {"fit_error": fit}
    out |= {"kappa": fit.kappa, "kappa_err": fit.kappa_stderr,
            "janssen_length": fit.params["janssen_length"], "janssen_length_err": fit.stderr["janssen_length"],
            "sigma_sat": fit.saturation_stress, "sigma_sat_err": fit.saturation_stress_stderr,
            "sigma_sat_scaled": fit.saturation_stress / rho_g_r, "fit_rms": fit.rms}
    if "a" in fit.params:
        out |= {"a": fit.params["a"], "a_err": fit.stderr["a"]}
    return out


class WallMobilisation(Observable):
    """The wall's mobilisation over the pile's middle band at every stage end with an atoms dump."""

    name = "wall_mobilisation"
    reads = frozenset({"atoms", "profile"})
    tables = {"wall_mobilisation": "one row per stage end: the wall contacts of the pile's middle band "
                                   "(0.25-0.75 of its height), their mobilisation and the stress ratio at the wall"}
    columns = {("wall_mobilisation", k): v for k, v in {
        "wall_contacts": ("", "grain-wall contacts in the band (Fn > 0)"),
        "wall_zeta_mean": ("", "mean ζ = Ft / (μ_w Fn) of those contacts"),
        "wall_zeta_mean_err": ("", "its standard error (std / √n)"),
        "wall_zeta_median": ("", "median ζ"),
        "wall_zeta_above_0.9": ("", "share of the contacts with ζ > 0.9"),
        "mobilisation": ("", "M = Σ Ft,z / (μ_w Σ Fn): the vertical friction carried over the most it could be"),
        "mobilisation_err": ("", "standard error of M over five sub-bands"),
        "sigma_rr_wall": ("mg/d²", "σ_rr at the wall: Σ Fn / (2π R h) over the band of height h"),
        "sigma_zz_band": ("mg/d²", "mean σ_zz of the band's slabs"),
        "K_wall": ("", "K = σ_rr / σ_zz at the wall"),
        "K_wall_err": ("", "standard error of K over five sub-bands"),
        "sigma_janssen_mobilised": ("mg/d²", "Janssen's saturation stress with μ_w → M μ_w: ρ g R / (2 K μ_w M)"),
    }.items()}

    def per_state(self, state: State, c) -> None:
        band = obs.ZetaRegions().middle
        contacts = wall_contacts(state.atoms, state.setup, state.z0, band)
        if len(contacts) < 2:
            return
        row = wall_summary(contacts, state.profile, state.setup, state.z0, band)
        phi = obs.packing_fraction(state.profile, state.setup, state.z0)
        rho_g_r = fits.bulk_weight_density(phi, grain_density=state.setup.grain_density) * state.setup.radius
        row["sigma_janssen_mobilised"] = rho_g_r * janssen_prediction(row["K_wall"], state.setup.mu_wall,
                                                                      row["mobilisation"])
        c.add("wall_mobilisation", state.key | row)
