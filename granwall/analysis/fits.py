"""Fits of vertical-stress profiles to the Janssen and Vanel-Clement forms.

Landry & Grest, PRE 69, 031303 (2004), eqs. (1) and (2). Units are LAMMPS ``lj`` with
d = m = g = 1: heights z, depths z0 - z, the Janssen length l and the hydrostatic length a
in d; stresses sigma_zz in mg/d^2; the bulk weight density rho*g in mg/d^3.

The bulk weight density is held fixed (it follows from the measured packing fraction);
only l (Janssen) or a and l (Vanel-Clement) are fitted. kappa = R / (2 mu_w l) is the
fraction of vertical stress turned into horizontal stress.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import curve_fit

from granwall.model.schema import GRAIN_DENSITY  # noqa: F401 - m/d^3 of a grain of d = 1, m = 1; re-exported

#: Fewest profile points a fit accepts.
MIN_POINTS = 3
#: Starting values of a, as fractions of the deepest fitted depth (Vanel-Clement multi-start).
A0_FRACTIONS = (0.0, 0.1, 0.25, 0.5, 0.75)


def janssen(depth, janssen_length, rho_g):
    """Janssen stress sigma_zz (mg/d^2), eq. (1): rho_g l (1 - exp(-depth / l)).

    ``depth`` = z0 - z (d), ``janssen_length`` l (d), ``rho_g`` (mg/d^3).
    """
    depth = np.asarray(depth, dtype=float)
    return rho_g * janssen_length * -np.expm1(-depth / janssen_length)


def vanel_clement(depth, a, janssen_length, rho_g):
    """Vanel-Clement stress sigma_zz (mg/d^2), eq. (2).

    Hydrostatic rho_g * depth for depth < a (d), then rho_g (a + l (1 - exp(-(depth - a)/l))).
    Stress and its slope are continuous at depth = a.
    """
    depth = np.asarray(depth, dtype=float)
    below = depth - a
    deep = rho_g * (a + janssen_length * -np.expm1(-np.maximum(below, 0.0) / janssen_length))
    return np.where(below < 0.0, rho_g * depth, deep)


def bulk_weight_density(packing_fraction, grain_density=GRAIN_DENSITY, g=1.0):
    """Bulk weight density rho*g (mg/d^3) = packing fraction * grain density (m/d^3) * g."""
    return packing_fraction * grain_density * g


def kappa(radius, mu_wall, janssen_length):
    """Janssen kappa = R / (2 mu_w l), dimensionless; ``radius`` R and l in d."""
    return radius / (2.0 * mu_wall * janssen_length)


@dataclass(frozen=True)
class ProfileFit:
    """Result of fitting one sigma_zz(z) profile.

    ``params``/``stderr`` map "janssen_length" (and "a" for Vanel-Clement) to values and
    1-sigma uncertainties (d) from the covariance of the fit. ``saturation_stress`` (mg/d^2)
    is rho_g l (Janssen) or rho_g (a + l) (Vanel-Clement). ``residuals`` = data - model
    (mg/d^2) at the fitted points, ``rms`` their root mean square, ``z_range`` the (lowest,
    highest) fitted z (d). ``fixed`` holds the inputs held fixed (rho_g, z0, radius, mu_wall).
    """

    model: str
    params: dict
    stderr: dict
    kappa: float
    kappa_stderr: float
    saturation_stress: float
    saturation_stress_stderr: float
    rms: float
    residuals: np.ndarray
    n_points: int
    z_range: tuple
    fixed: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """Flat dict of scalars (no residuals); non-finite numbers become None for JSON."""
        out = {"model": self.model, "n_points": int(self.n_points),
               "z_min": self.z_range[0], "z_max": self.z_range[1]}
        for name, value in self.params.items():
            out[name] = value
            out[f"{name}_stderr"] = self.stderr[name]
        out.update(kappa=self.kappa, kappa_stderr=self.kappa_stderr,
                   saturation_stress=self.saturation_stress,
                   saturation_stress_stderr=self.saturation_stress_stderr, rms=self.rms)
        out.update(self.fixed)
        return {k: (v if isinstance(v, (str, int)) else _json_float(v)) for k, v in out.items()}


def _json_float(value):
    value = float(value)
    return value if math.isfinite(value) else None


def _as_profile(z, sigma_zz):
    z = np.asarray(z, dtype=float).ravel()
    sigma_zz = np.asarray(sigma_zz, dtype=float).ravel()
    if z.shape != sigma_zz.shape:
        raise ValueError(f"z and sigma_zz differ in length: {z.size} != {sigma_zz.size}")
    if not (np.all(np.isfinite(z)) and np.all(np.isfinite(sigma_zz))):
        raise ValueError("z and sigma_zz must not contain NaN or infinite values")
    return z, sigma_zz


def _select(z, sigma_zz, z_min, z_max):
    """Validated points with z_min <= z <= z_max (None: unbounded)."""
    z, sigma_zz = _as_profile(z, sigma_zz)
    keep = np.ones(z.size, dtype=bool)
    if z_min is not None:
        keep &= z >= z_min
    if z_max is not None:
        keep &= z <= z_max
    if keep.sum() < MIN_POINTS:
        raise ValueError(f"too few points to fit: {int(keep.sum())} in z_min={z_min}, "
                         f"z_max={z_max}; need at least {MIN_POINTS}")
    return z[keep], sigma_zz[keep]


def _check_constants(z0, rho_g, radius, mu_wall):
    if not math.isfinite(z0):
        raise ValueError(f"z0 must be finite, got {z0}")
    for name, value in (("rho_g", rho_g), ("radius", radius), ("mu_wall", mu_wall)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be positive and finite, got {value}")


def saturation_stress_estimate(z, sigma_zz, z_base, width=5.0):
    """Model-free saturation stress (mg/d^2): mean sigma_zz over z_base <= z < z_base + width (d)."""
    z, sigma_zz = _as_profile(z, sigma_zz)
    slab = (z >= z_base) & (z < z_base + width)
    if not slab.any():
        raise ValueError(f"no points in z_base={z_base} <= z < {z_base + width}")
    return float(sigma_zz[slab].mean())


def _stderr(pcov):
    with np.errstate(invalid="ignore"):
        return np.sqrt(np.diag(pcov))


def _result(model, names, popt, pcov, sat, sat_err, z, sigma, model_values, fixed):
    l_index = names.index("janssen_length")
    l, l_err = float(popt[l_index]), float(_stderr(pcov)[l_index])
    k = kappa(fixed["radius"], fixed["mu_wall"], l)
    residuals = sigma - model_values
    return ProfileFit(
        model=model,
        params={n: float(v) for n, v in zip(names, popt)},
        stderr={n: float(e) for n, e in zip(names, _stderr(pcov))},
        kappa=float(k), kappa_stderr=float(k * l_err / l),
        saturation_stress=float(sat), saturation_stress_stderr=float(sat_err),
        rms=float(np.sqrt(np.mean(residuals**2))), residuals=residuals,
        n_points=int(z.size), z_range=(float(z.min()), float(z.max())), fixed=dict(fixed))


def _initial_length(z, sigma, rho_g):
    """l0 (d): saturation estimate over the deepest 5 d divided by rho_g, kept positive."""
    sat = saturation_stress_estimate(z, sigma, z_base=float(z.min()))
    return max(sat / rho_g, 0.1, 0.05 * float(np.ptp(z)))


def fit_janssen(z, sigma_zz, z0, rho_g, radius, mu_wall, z_min=None, z_max=None):
    """Fit eq. (1) with rho_g (mg/d^3) fixed and l free (l > 0); returns a ProfileFit.

    ``z`` (d) are heights of the sigma_zz (mg/d^2) points, ``z0`` (d) the top of the pack,
    ``radius`` R (d) and ``mu_wall`` give kappa. Only points with z_min <= z <= z_max are used.
    """
    _check_constants(z0, rho_g, radius, mu_wall)
    z, sigma = _select(z, sigma_zz, z_min, z_max)
    depth = z0 - z
    model = lambda d, l: janssen(d, l, rho_g)  # noqa: E731
    popt, pcov = curve_fit(model, depth, sigma, p0=[_initial_length(z, sigma, rho_g)],
                           bounds=([1e-9], [np.inf]))
    l_err = float(_stderr(pcov)[0])
    fixed = dict(rho_g=rho_g, z0=z0, radius=radius, mu_wall=mu_wall)
    return _result("janssen", ["janssen_length"], popt, pcov, rho_g * popt[0], rho_g * l_err,
                   z, sigma, model(depth, *popt), fixed)


def fit_vanel_clement(z, sigma_zz, z0, rho_g, radius, mu_wall, z_min=None, z_max=None):
    """Fit eq. (2) with rho_g (mg/d^3) fixed, a >= 0 and l > 0 free; returns a ProfileFit.

    Arguments as for :func:`fit_janssen`. The fit is started from several a0 (fractions
    A0_FRACTIONS of the deepest depth, l0 = saturation estimate / rho_g - a0) and from the
    Janssen solution (a0 = 0); the start with the lowest sum of squared residuals wins.
    """
    _check_constants(z0, rho_g, radius, mu_wall)
    z, sigma = _select(z, sigma_zz, z_min, z_max)
    depth = z0 - z
    model = lambda d, a, l: vanel_clement(d, a, l, rho_g)  # noqa: E731
    total = _initial_length(z, sigma, rho_g)
    floor = max(0.1, 0.05 * float(np.ptp(z)))
    starts = [(0.0, fit_janssen(z, sigma, z0, rho_g, radius, mu_wall).params["janssen_length"])]
    depth_max = max(float(depth.max()), 0.0)
    starts += [(f * depth_max, max(total - f * depth_max, floor)) for f in A0_FRACTIONS]
    best = None
    for p0 in starts:
        try:
            popt, pcov = curve_fit(model, depth, sigma, p0=list(p0),
                                   bounds=([0.0, 1e-9], [np.inf, np.inf]))
        except RuntimeError:
            continue
        cost = float(np.sum((sigma - model(depth, *popt)) ** 2))
        if best is None or cost < best[0]:
            best = (cost, popt, pcov)
    if best is None:
        raise RuntimeError("Vanel-Clement fit did not converge from any starting point")
    _, popt, pcov = best
    sat_var = pcov[0, 0] + pcov[1, 1] + 2.0 * pcov[0, 1]
    sat_err = rho_g * math.sqrt(sat_var) if sat_var >= 0 else math.nan
    fixed = dict(rho_g=rho_g, z0=z0, radius=radius, mu_wall=mu_wall)
    return _result("vanel_clement", ["a", "janssen_length"], popt, pcov,
                   rho_g * (popt[0] + popt[1]), sat_err, z, sigma, model(depth, *popt), fixed)


def undetermined_params(fit) -> list[str]:
    """Names of ``fit``'s (a ProfileFit's) fitted parameters whose 1-sigma standard error exceeds
    the value's magnitude or is not finite: the data do not determine them. Empty: determined.
    kappa and the saturation stress follow from l (and a), so an undetermined l leaves them
    undetermined too."""
    return [name for name, value in fit.params.items()
            if not (math.isfinite(value) and math.isfinite(fit.stderr[name]) and fit.stderr[name] <= abs(value))]


def quality(fit) -> str:
    """'ok', 'undetermined: <parameters>' (see undetermined_params) or, for an error string (no fit),
    'no fit: <reason>'."""
    if isinstance(fit, str):
        return f"no fit: {fit}"
    bad = undetermined_params(fit)
    return "undetermined: " + ", ".join(bad) if bad else "ok"


def fit_both(z, sigma_zz, z0, rho_g, radius, mu_wall, z_min=None, z_max=None):
    """Both fits of one profile: {"janssen": ProfileFit, "vanel_clement": ProfileFit}."""
    args = (z, sigma_zz, z0, rho_g, radius, mu_wall, z_min, z_max)
    return {"janssen": fit_janssen(*args), "vanel_clement": fit_vanel_clement(*args)}
