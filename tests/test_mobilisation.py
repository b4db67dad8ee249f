"""Wall mobilisation, the stress ratio at the wall and Janssen's prediction (granwall.study.mobilisation,
granwall.study.radius): on hand-made contacts with known answers, and on a real LAMMPS pile whose wall
forces in the atoms dump must balance the profile's wall column.

Units: d = m = g = 1; lengths d, forces mg, stresses mg/d^2.
"""

import math

import numpy as np
import pandas as pd
import pytest

from granwall.analysis import observables as obs
from granwall.analysis.observe import mobilisation as mob
from granwall.study import radius as radius_study

from scenes import run_small

R = 4.0
SETUP = obs.Setup(radius=R, slab=1.0, base_top=2.0, mu_wall=0.5, n_mobile=1000)


def wall_atoms(z, fn, fz, f_theta=None):
    """Grains touching the wall at angle i (rad) and height z: radial force -fn, vertical fz, azimuthal f_theta."""
    n = len(z)
    theta = np.arange(n, dtype=float)
    f_theta = np.zeros(n) if f_theta is None else np.asarray(f_theta, float)
    x, y = (R - 0.5) * np.cos(theta), (R - 0.5) * np.sin(theta)
    return pd.DataFrame({"id": np.arange(1, n + 1), "type": 1, "x": x, "y": y, "z": z, "wall_flag": 1.0,
                         "wall_fx": -fn * np.cos(theta) - f_theta * np.sin(theta),
                         "wall_fy": -fn * np.sin(theta) + f_theta * np.cos(theta), "wall_fz": fz,
                         "wall_cx": 0.0, "wall_cy": 0.0, "wall_cz": 0.0})


def test_mobilisation_is_the_force_weighted_vertical_friction():
    z = np.linspace(5.0, 19.0, 40)
    fn = np.where(np.arange(40) % 2, 3.0, 1.0)
    fz = np.where(np.arange(40) % 2, 0.3, 0.5)       # zeta 0.2 on the strong contacts, 1.0 on the weak
    contacts = mob.wall_contacts(wall_atoms(z, fn, fz), SETUP, 22.0, (0.0, 1.0))
    assert len(contacts) == 40
    np.testing.assert_allclose(sorted(set(np.round(contacts["zeta"], 12))), [0.2, 1.0])
    # M = (20 x 0.3 + 20 x 0.5) / (0.5 x (20 x 3 + 20 x 1)) = 16 / 40, not the mean zeta 0.6
    assert mob.mobilisation(contacts, 0.5) == pytest.approx(0.4)


def test_azimuthal_friction_counts_in_zeta_but_not_in_the_mobilisation():
    z = np.linspace(5.0, 19.0, 10)
    contacts = mob.wall_contacts(wall_atoms(z, np.full(10, 2.0), np.full(10, 0.6), np.full(10, 0.8)),
                                 SETUP, 22.0, (0.0, 1.0))
    np.testing.assert_allclose(contacts["zeta"], 1.0)                # |(0.6, 0.8)| = 1 = 0.5 x 2
    assert mob.mobilisation(contacts, 0.5) == pytest.approx(0.6)


def test_stress_ratio_and_janssen_prediction_on_a_known_wall():
    # 2 pi R h sigma_rr = sum fn: 100 contacts of fn = 2 pi R h K sigma / 100 over h = 10 d
    sigma, k_wall, h = 12.0, 0.8, 10.0
    fn = np.full(100, 2 * math.pi * R * h * k_wall * sigma / 100)
    z0 = SETUP.base_top + h / 0.5                                     # the band 0.25-0.75 is 10 d high
    lo, hi = mob.band_heights(SETUP, z0, (0.25, 0.75))
    z = np.linspace(lo + 0.01, hi - 0.01, 100)
    profile = pd.DataFrame({"z": np.arange(0.5, 30.0, 1.0), "sigma_zz": sigma})
    contacts = mob.wall_contacts(wall_atoms(z, fn, 0.35 * 0.5 * fn), SETUP, z0, (0.25, 0.75))
    out = mob.wall_summary(contacts, profile, SETUP, z0, (0.25, 0.75))
    assert out["K_wall"] == pytest.approx(k_wall)
    assert out["mobilisation"] == pytest.approx(0.35)
    assert out["mobilisation_err"] == pytest.approx(0.0, abs=1e-12)
    assert out["wall_zeta_above_0.9"] == 0.0
    # Janssen: sigma_sat = rho g R / (2 K mu_w M); full mobilisation gives R / (2 K mu_w) = l
    assert mob.janssen_prediction(0.8, 0.5, 0.35) == pytest.approx(1 / (2 * 0.8 * 0.5 * 0.35))
    assert mob.janssen_prediction(0.44, 0.5, 1.0) == pytest.approx(2.2727, rel=1e-4)


@pytest.fixture(scope="module")
def pile(tmp_path_factory):
    root = tmp_path_factory.mktemp("mobilisation") / "small"
    _, outcome = run_small(root, count=300, radius=3.0, settle_time=8.0, relax_time=2.0,
                           move={"wall_velocity": 0.1, "distance": 0.3})
    assert not outcome.failed
    return root


def test_real_pile_wall_forces_balance_the_profile_and_the_upward_wall_mobilises(pile, tmp_path):
    packings, moves = radius_study.collect([pile])
    assert len(packings) == 1 and len(moves) == 1
    before, after = packings.iloc[0], moves.iloc[0]
    # the upward wall drags the wall contacts towards the Coulomb limit
    assert after["mobilisation"] > before["mobilisation"] + 0.1
    assert 0.0 < after["mobilisation"] <= 1.0 + 1e-6
    assert after["wall_zeta_mean"] <= 1.0 + 1e-6 and after["K_wall"] > 0
    radius_study.main([str(pile), "-o", str(tmp_path)])
    assert (tmp_path / "radius_trend.png").stat().st_size > 10_000
    assert pd.read_csv(tmp_path / "claim8.csv")["janssen_pred_scaled"].notna().all()


def test_dump_wall_forces_equal_the_profile_wall_column(pile):
    from granwall.analysis.readers import discover_runs, read_atoms, read_profile

    run = next(r for r in discover_runs(pile) if r.kind == "packing")
    atoms = read_atoms(run.file("settle", "atoms.dump"))
    profile = read_profile(run.file("settle", "profile.dat"), run.profile_slabs)[-1].table
    # two routes through LAMMPS: the fix's per-atom array in the dump, and the chunk sum in the profile
    assert atoms.loc[atoms["type"] == 1, "wall_fz"].sum() == pytest.approx(profile["wall_fz"].sum(), rel=1e-5)


def test_granwall_analyze_writes_the_wall_mobilisation_of_every_stage_end(pile, tmp_path):
    from granwall.report.build import analyze

    out = analyze(pile, tmp_path / "analysis")
    table = pd.read_csv(out / "wall_mobilisation.csv")
    assert {"settle", "move_wall", "relax"} <= set(table["label"])
    _, moves = radius_study.collect([pile])
    row = table[table["label"] == "move_wall"].iloc[0]
    assert row["mobilisation"] == pytest.approx(moves.iloc[0]["mobilisation"])
    assert row["K_wall"] == pytest.approx(moves.iloc[0]["K_wall"])


def test_a_second_pour_under_the_same_name_joins_the_committed_rows_as_a_pour_of_its_own(tmp_path):
    """--previous: the committed radius.csv's pours stay; the same packing poured again (same identity, other
    ranks) is a second pour at that radius, and the trend's scatter comes from both."""
    old = pd.DataFrame({"run": ["packing-a", "packing-b"], "radius": [5.0, 10.0], "verdict": "quiescent",
                        **{name: [0.3, 0.48] for name in radius_study.TREND}})
    old.to_csv(tmp_path / "radius.csv", index=False)
    new = old.iloc[[1]].assign(**{name: 0.52 for name in radius_study.TREND})
    packings, moves = radius_study.with_previous(tmp_path, new, pd.DataFrame(), "runs/paper-r10 (21 Dec 2026)")
    assert list(packings["run"]) == ["packing-a", "packing-b", "packing-b"] and moves.empty
    earlier = f"{tmp_path.name} (earlier)"
    assert list(packings["source"]) == [earlier, earlier, "runs/paper-r10 (21 Dec 2026)"]
    at_10 = radius_study.trend(packings).set_index("radius").loc[10.0]
    assert at_10["pours"] == 2 and at_10["wall_zeta_mean_mean"] == pytest.approx(0.50)
    assert at_10["wall_zeta_mean_std"] == pytest.approx(np.std([0.48, 0.52], ddof=1))
