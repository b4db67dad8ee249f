"""Janssen / Vanel-Clement profile fits (granwall.analysis.fits) on synthetic sigma_zz(z) profiles."""

import json
import math

import numpy as np
import pytest

from granwall.analysis.fits import (
    ProfileFit,
    bulk_weight_density,
    fit_both,
    fit_janssen,
    fit_vanel_clement,
    janssen,
    kappa,
    saturation_stress_estimate,
    vanel_clement,
)

RHO_G = 0.597 * 6.0 / math.pi  # mg/d^3, packing fraction 0.597 of d = m = 1 grains
RADIUS, MU_WALL = 5.0, 0.5
L_TRUE, A_TRUE = 5.8, 16.3
NOISE = 0.2  # mg/d^2


def janssen_profile(z0=33.0, noise=NOISE, seed=1):
    z = np.arange(0.0, z0 + 1.0, 1.0)
    sigma = janssen(z0 - z, L_TRUE, RHO_G)
    return z, sigma + np.random.default_rng(seed).normal(0.0, noise, z.size)


def vanel_clement_profile(z0=40.0, noise=NOISE, seed=2):
    z = np.arange(0.0, z0 + 1.0, 1.0)
    sigma = vanel_clement(z0 - z, A_TRUE, L_TRUE, RHO_G)
    return z, sigma + np.random.default_rng(seed).normal(0.0, noise, z.size)


def test_model_forms():
    depth = np.array([0.0, 1e-3, 200.0])
    s = janssen(depth, L_TRUE, RHO_G)
    assert s[0] == 0.0
    assert s[1] == pytest.approx(RHO_G * 1e-3, rel=1e-3)  # hydrostatic near the top
    assert s[2] == pytest.approx(RHO_G * L_TRUE)  # saturation rho g l
    # Vanel-Clement: hydrostatic above a, continuous at a, saturates at rho g (a + l)
    vc = vanel_clement(np.array([10.0, A_TRUE, 300.0]), A_TRUE, L_TRUE, RHO_G)
    assert vc[0] == pytest.approx(RHO_G * 10.0)
    assert vc[1] == pytest.approx(RHO_G * A_TRUE)
    assert vc[2] == pytest.approx(RHO_G * (A_TRUE + L_TRUE))
    d = np.linspace(0.0, 30.0, 31)
    np.testing.assert_allclose(vanel_clement(d, 0.0, L_TRUE, RHO_G), janssen(d, L_TRUE, RHO_G))


def test_bulk_weight_density_and_kappa():
    assert bulk_weight_density(0.597) == pytest.approx(0.597 * 6.0 / math.pi)
    assert bulk_weight_density(0.6, grain_density=2.0, g=0.5) == pytest.approx(0.6)
    assert kappa(5.0, 0.5, 5.8) == pytest.approx(5.0 / 5.8)


def test_fit_janssen_recovers_length():
    z, sigma = janssen_profile()
    fit = fit_janssen(z, sigma, 33.0, RHO_G, RADIUS, MU_WALL)
    assert isinstance(fit, ProfileFit) and fit.model == "janssen"
    l, l_err = fit.params["janssen_length"], fit.stderr["janssen_length"]
    assert 0 < l_err < 0.5
    assert abs(l - L_TRUE) < 3 * l_err
    assert abs(l - L_TRUE) < 0.05 * L_TRUE
    assert fit.kappa == pytest.approx(RADIUS / (2 * MU_WALL * l))
    assert fit.kappa_stderr == pytest.approx(fit.kappa * l_err / l)
    assert fit.saturation_stress == pytest.approx(RHO_G * l)
    assert fit.saturation_stress_stderr == pytest.approx(RHO_G * l_err)
    assert 0.5 * NOISE < fit.rms < 1.5 * NOISE
    assert fit.n_points == z.size and fit.residuals.shape == z.shape
    assert fit.z_range == (0.0, 33.0)


def test_fit_vanel_clement_recovers_both_and_beats_janssen():
    z, sigma = vanel_clement_profile()
    fits = fit_both(z, sigma, 40.0, RHO_G, RADIUS, MU_WALL)
    vc, jn = fits["vanel_clement"], fits["janssen"]
    a, l = vc.params["a"], vc.params["janssen_length"]
    assert abs(a - A_TRUE) < max(3 * vc.stderr["a"], 0.03 * A_TRUE)
    assert abs(a - A_TRUE) < 0.05 * A_TRUE
    assert abs(l - L_TRUE) < 3 * vc.stderr["janssen_length"]
    assert abs(l - L_TRUE) < 0.10 * L_TRUE
    assert vc.saturation_stress == pytest.approx(RHO_G * (a + l))
    assert vc.saturation_stress_stderr > 0
    assert vc.rms < 1.5 * NOISE
    assert vc.rms < 0.25 * jn.rms  # the Janssen form cannot follow the hydrostatic top


def test_vanel_clement_fit_is_robust_to_the_window():
    """Starting guesses come from the data: a truncated window still finds a and l."""
    z, sigma = vanel_clement_profile(seed=3)
    vc = fit_vanel_clement(z, sigma, 40.0, RHO_G, RADIUS, MU_WALL, z_min=3.0, z_max=38.0)
    assert vc.n_points == 36 and vc.z_range == (3.0, 38.0)
    assert vc.params["a"] == pytest.approx(A_TRUE, rel=0.05)
    assert vc.params["janssen_length"] == pytest.approx(L_TRUE, rel=0.15)


def test_pure_janssen_gives_small_a():
    z, sigma = janssen_profile()
    vc = fit_vanel_clement(z, sigma, 33.0, RHO_G, RADIUS, MU_WALL)
    assert vc.params["a"] < 0.5
    assert vc.params["janssen_length"] == pytest.approx(L_TRUE, rel=0.1)
    z, exact = janssen_profile(noise=0.0)
    vc = fit_vanel_clement(z, exact, 33.0, RHO_G, RADIUS, MU_WALL)
    assert vc.params["a"] < 1e-3
    assert vc.params["janssen_length"] == pytest.approx(L_TRUE, rel=1e-4)


def test_z_window_and_to_dict():
    z, sigma = janssen_profile()
    fit = fit_janssen(z, sigma, 33.0, RHO_G, RADIUS, MU_WALL, z_min=5.0, z_max=30.0)
    assert fit.n_points == 26 and fit.z_range == (5.0, 30.0)
    d = fit.to_dict()
    json.dumps(d, allow_nan=False)
    assert all(not isinstance(v, (dict, list, tuple, np.ndarray)) for v in d.values())
    assert d["model"] == "janssen" and d["n_points"] == 26
    assert d["janssen_length"] == fit.params["janssen_length"]
    assert d["janssen_length_stderr"] == fit.stderr["janssen_length"]
    assert d["kappa"] == fit.kappa and d["rho_g"] == RHO_G


def test_saturation_stress_estimate():
    z, sigma = vanel_clement_profile(noise=0.0)
    est = saturation_stress_estimate(z, sigma, z_base=0.0, width=5.0)
    assert est == pytest.approx(np.mean(sigma[z < 5.0]))
    assert est == pytest.approx(RHO_G * (A_TRUE + L_TRUE), rel=0.05)
    with pytest.raises(ValueError, match="no points"):
        saturation_stress_estimate(z, sigma, z_base=100.0)


@pytest.mark.parametrize("fit", [fit_janssen, fit_vanel_clement])
def test_bad_input_raises(fit):
    z, sigma = janssen_profile()
    with pytest.raises(ValueError, match="differ in length"):
        fit(z, sigma[:-1], 33.0, RHO_G, RADIUS, MU_WALL)
    bad = sigma.copy()
    bad[4] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        fit(z, bad, 33.0, RHO_G, RADIUS, MU_WALL)
    with pytest.raises(ValueError, match="too few points"):
        fit(z, sigma, 33.0, RHO_G, RADIUS, MU_WALL, z_min=10.0, z_max=11.5)
    with pytest.raises(ValueError, match="too few points"):
        fit(z[:2], sigma[:2], 33.0, RHO_G, RADIUS, MU_WALL)
    with pytest.raises(ValueError, match="rho_g"):
        fit(z, sigma, 33.0, -1.0, RADIUS, MU_WALL)
