"""Observables and readers (granwall.analysis.observables, granwall.analysis.readers) on hand-made data with known answers.

Units: d = m = g = 1; lengths d, forces mg, stresses mg/d^2.
"""

import math

import numpy as np
import pandas as pd
import pytest

from granwall.analysis import fits
from granwall.analysis import observables as obs
from granwall.analysis.dumps import read_snapshot_mdanalysis
from granwall.runfolder import DamagedFile
from granwall.analysis.readers import Snapshot, read_atoms, read_log, read_pairs, read_profile, read_snapshot, thermo_at

R = 3.0
SETUP = obs.Setup(radius=R, slab=1.0, base_top=2.0, grain_mass=1.0, n_mobile=100)


def write_profile(path, blocks, wall=True):
    """A fix ave/time mode vector file: blocks = [(step, count, szz, wall_fz)], arrays per slab."""
    lines = ["# Time-averaged data for fix sample_profile", "# TimeStep Number-of-rows",
             "# Row c_slab_count c_slab_szz" + (" c_slab_wall_fz" if wall else "")]
    for step, count, szz, wfz in blocks:
        lines.append(f"{step} {len(count)}")
        for k in range(len(count)):
            lines.append(f"{k + 1} {count[k]:g} {szz[k]:.10g}" + (f" {wfz[k]:.10g}" if wall else ""))
    path.write_text("\n".join(lines) + "\n")


def balanced_profile(wall_share=0.3):
    """Slabs of 10 grains from z = 2 to 12 d (base below), wall force a share of each slab's weight,
    and szz chosen so that the force through every plane equals weight above - wall force above."""
    count = np.array([12, 12] + [10] * 10 + [0, 0], float)
    wall = np.where(np.arange(14) >= 2, wall_share * count, 0.0)
    above = lambda x: np.cumsum(x[::-1])[::-1] - x / 2  # noqa: E731
    szz = -(above(count) - above(wall)) * SETUP.slab
    return count, szz, wall


def test_sigma_zz_from_profile_file(tmp_path):
    count, szz, wall = balanced_profile()
    write_profile(tmp_path / "p.dat", [(100, count, szz, wall), (200, count, 2 * szz, wall)])
    blocks = read_profile(tmp_path / "p.dat")
    assert [b.step for b in blocks] == [100, 200]
    prof = obs.stress_profile(blocks[1].table, SETUP)
    assert np.allclose(prof["z"], np.arange(14) + 0.5)
    assert np.allclose(prof["sigma_zz"], -2 * szz / (math.pi * R**2 * 1.0))
    assert np.allclose(prof["packing_fraction"], count * (math.pi / 6) / (math.pi * R**2))


def test_profile_without_wall_column(tmp_path):
    count, szz, wall = balanced_profile()
    write_profile(tmp_path / "p.dat", [(5, count, szz, wall)], wall=False)
    table = read_profile(tmp_path / "p.dat")[0].table
    assert table["wall_fz"].isna().all()


def test_force_balance_closes_on_a_balanced_profile():
    count, szz, wall = balanced_profile()
    table = pd.DataFrame({"slab": np.arange(1, 15), "count": count, "szz": szz, "wall_fz": wall})
    prof = obs.stress_profile(table, SETUP)
    z0 = obs.pile_height(prof, SETUP)
    result = obs.closure(prof, SETUP, z0)
    assert result["closure_rms"] == pytest.approx(0.0, abs=1e-12)
    assert result["closure_windows"] >= 3
    loads = obs.loads(prof, SETUP, {"v_base_load": 70.0})
    assert loads["wall_fz"] == pytest.approx(30.0) and loads["base_load"] == pytest.approx(70.0)
    assert loads["log_base_load"] == 70.0


def test_force_balance_error_is_measured():
    count, szz, wall = balanced_profile()
    table = pd.DataFrame({"slab": np.arange(1, 15), "count": count, "szz": szz * 1.05, "wall_fz": wall})
    prof = obs.stress_profile(table, SETUP)
    z0 = obs.pile_height(prof, SETUP)
    mask = obs.interior(prof, SETUP, z0)
    expected = 0.05 * prof["force_balance"][mask] / 100.0
    result = obs.closure(prof, SETUP, z0, window=1.0)
    assert result["closure_rms"] == pytest.approx(float(np.sqrt(np.mean(expected**2))))


def test_pile_height_ignores_stray_grains():
    count = np.array([12, 12] + [10] * 10 + [5, 0, 0, 1, 0], float)
    table = pd.DataFrame({"slab": np.arange(1, 18), "count": count, "szz": 0.0, "wall_fz": 0.0})
    prof = obs.stress_profile(table, SETUP)
    # half the bulk count (5) is reached at the centre of the 13th slab (z = 12.5), + d/2
    assert obs.pile_height(prof, SETUP) == pytest.approx(13.0)
    phi = obs.packing_fraction(prof, SETUP, 13.0)
    assert phi == pytest.approx(10 * (math.pi / 6) / (math.pi * R**2))


def test_fit_profile_recovers_janssen_length():
    z0, length, phi = 30.0, 4.0, 0.6
    rho_g = fits.bulk_weight_density(phi)
    z = np.arange(0.5, 30.0, 1.0)
    prof = pd.DataFrame({"z": z, "sigma_zz": fits.janssen(z0 - z, length, rho_g)})
    result = obs.fit_profile(prof, obs.Setup(radius=5.0), z0, phi)
    assert result["janssen"].params["janssen_length"] == pytest.approx(length, rel=1e-6)
    assert result["janssen"].z_range == (5.5, 28.5)
    assert result["janssen"].kappa == pytest.approx(5.0 / (2 * 0.5 * length))


def wall_atoms(fn, ft, z, flag=1):
    """Grains touching the wall at angles 0, 90, 180, ... deg; wall force -fn r_hat + ft (tangential)."""
    n = len(fn)
    theta = np.arange(n) * math.pi / 2
    rhat = np.column_stack([np.cos(theta), np.sin(theta)])
    that = np.column_stack([-np.sin(theta), np.cos(theta)])
    split = np.array([0.6, 0.8])  # tangential force: 60 % horizontal, 80 % vertical share of |ft|
    f_xy = -np.asarray(fn)[:, None] * rhat + (np.asarray(ft) * split[0])[:, None] * that
    return pd.DataFrame({"id": np.arange(1, n + 1), "type": 1, "x": 2.5 * rhat[:, 0], "y": 2.5 * rhat[:, 1],
                         "z": z, "wall_flag": flag, "wall_fx": f_xy[:, 0], "wall_fy": f_xy[:, 1],
                         "wall_fz": np.asarray(ft) * split[1]})


def test_wall_zeta_known_values():
    fn, ft = np.array([10.0, 4.0, 2.0, 8.0]), np.array([5.0, 1.0, 1.0, 4.0])
    atoms = wall_atoms(fn, ft, z=[7.0, 8.0, 9.0, 20.0])
    forces = obs.wall_forces(atoms)
    assert np.allclose(forces["fn"], fn) and np.allclose(forces["ft"], ft)
    z0 = 22.0  # pile of 20 d above the base: middle = z 7 ... 17, top = z >= 19
    zeta = obs.wall_zeta(atoms, SETUP, z0, obs.ZetaRegions().middle)
    assert np.allclose(np.sort(zeta), np.sort(ft[:3] / (0.5 * fn[:3])))
    top = obs.wall_zeta(atoms, SETUP, z0, obs.ZetaRegions().top)
    assert np.allclose(top, [1.0])
    no_contact = wall_atoms(fn, ft, z=[7.0] * 4, flag=0)
    assert obs.wall_zeta(no_contact, SETUP, z0, (0, 1)).size == 0


def test_bulk_zeta_selects_centre_of_the_pile():
    atoms = pd.DataFrame({"id": [1, 2, 3, 4, 5, 6], "type": [1, 1, 1, 1, 2, 1],
                          "x": [0.0, 0.5, 2.5, 2.0, 0.0, 0.0], "y": 0.0,
                          "z": [10.0, 10.5, 10.0, 10.5, 1.0, 10.8]})
    pairs = pd.DataFrame({"id1": [1, 3, 5, 2], "id2": [2, 4, 1, 6], "fn": [4.0, 4.0, 4.0, 0.0],
                          "ft": [1.0, 2.0, 2.0, 1.0]})
    zeta = obs.bulk_zeta(pairs, atoms, SETUP, z0=22.0, regions=obs.ZetaRegions(wall_margin=1.0))
    assert np.allclose(zeta, [0.5])  # near-wall pair, base pair and fn = 0 pair dropped


def test_zeta_summary_and_histogram():
    zeta = np.array([0.2, 0.4, 0.995, 1.0000001])
    s = obs.zeta_summary(zeta)
    assert s["n"] == 4 and s["coulomb_fraction"] == 0.5 and s["mean"] == pytest.approx(zeta.mean())
    h = obs.histogram(zeta, obs.ZETA_EDGES)
    assert h["count"].sum() == 4 and h["count"].iloc[-1] == 2
    assert float((h["density"] * (h["bin_hi"] - h["bin_lo"])).sum()) == pytest.approx(1.0)
    assert math.isnan(obs.zeta_summary([])["mean"])


def test_displacements_and_map():
    rng = np.random.default_rng(3)
    n = 400
    r, phi, z = 3.0 * np.sqrt(rng.random(n)), 2 * math.pi * rng.random(n), 2 + 20 * rng.random(n)
    pos = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
    types = np.where(z < 2.5, 2, 1)
    before = Snapshot(np.arange(1, n + 1), types, pos, np.full(n, 0.5))
    moved = pos.copy()
    moved[:, 2] += np.where(r > 2.0, 1.0, -0.5)
    after = Snapshot(np.arange(1, n + 1)[::-1].copy(), types[::-1].copy(), moved[::-1].copy(), np.full(n, 0.5))
    disp = obs.displacements(before, after)
    assert len(disp) == int((types == 1).sum())
    assert np.allclose(disp["dz"], np.where(disp["r0"] > 2.0, 1.0, -0.5))
    stats = obs.dz_statistics(disp, 10.0)
    assert stats["n"] == int(((types == 1) & (z >= 10)).sum()) and stats["max"] == pytest.approx(1.0)
    m = obs.dz_map(disp, 3.0, (10.0, 18.0), dr=1.0, dzbin=2.0)
    filled = m[m["n"] > 0]
    assert np.allclose(filled.loc[filled["r_lo"] >= 2.0, "mean_dz"], 1.0)
    assert np.allclose(filled.loc[filled["r_hi"] <= 2.0, "mean_dz"], -0.5)
    assert m["z_lo"].min() == 10.0 and m["z_hi"].max() == 18.0


def test_dz_cuts_paper_values_and_small_piles():
    assert obs.dz_cuts(SETUP, 138.0) == (10.0, 122.0)
    low, high = obs.dz_cuts(SETUP, 14.0)
    assert low == pytest.approx(5.0) and high == pytest.approx(11.0)


DUMP = """ITEM: TIMESTEP
500
ITEM: NUMBER OF ATOMS
3
ITEM: BOX BOUNDS ff ff ff
-4.0 4.0
-4.0 4.0
-1.0 41.0
ITEM: ATOMS id type x y z radius vx vy vz f_side_wall[1] f_side_wall[2] f_side_wall[3] f_side_wall[4] f_side_wall[5] f_side_wall[6] f_side_wall[7]
2 1 -2.5 0.0 5.0 0.5 0 0 0 1 4.0 0.0 1.5 -3.0 0.0 5.0
1 2 0.5 -0.25 1.0 0.5 0 0 0 0 0 0 0 0 0 0
3 1 0.0 1.0 7.5 0.6 0 0 0 0 0 0 0 0 0 0
"""


def test_atoms_dump_readers(tmp_path):
    path = tmp_path / "settle.atoms.dump"
    path.write_text(DUMP)
    atoms = read_atoms(path)
    assert list(atoms["id"]) == [1, 2, 3] and atoms.loc[1, "wall_fx"] == 4.0
    for snap in read_snapshot(path), read_snapshot_mdanalysis(path):  # MDAnalysis: its box-corner shift undone
        assert list(snap.ids) == [1, 2, 3] and list(snap.types) == [2, 1, 1]
        assert np.allclose(snap.positions, [[0.5, -0.25, 1.0], [-2.5, 0.0, 5.0], [0.0, 1.0, 7.5]], atol=1e-5)
        assert np.allclose(snap.radius, [0.5, 0.5, 0.6])
    w = obs.wall_forces(atoms)
    assert w["fn"].iloc[0] == pytest.approx(4.0) and w["ft"].iloc[0] == pytest.approx(1.5)


def test_a_dump_cut_short_or_ragged_is_damaged_and_a_rewritten_one_is_read_again(tmp_path):
    path = tmp_path / "relax.atoms.dump"
    lines = DUMP.splitlines(keepends=True)
    path.write_text("".join(lines[:-1]))  # the last row missing
    with pytest.raises(DamagedFile, match="2 complete rows of 3"):
        read_atoms(path)
    path.write_text("".join(lines[:-1]) + "3 1 0.0 1.0\n")  # a short row
    with pytest.raises(DamagedFile, match="complete rows of 3"):
        read_atoms(path)
    path.write_text("".join(lines[:-1]) + lines[-1].rstrip() + " 9 9\n")  # a row with extra fields
    with pytest.raises(DamagedFile, match="not a complete LAMMPS dump"):
        read_atoms(path)
    path.write_text(DUMP)  # the whole file again: parsed again, not taken from the cache
    assert read_atoms(path)["z"].tolist() == [1.0, 5.0, 7.5]
    path.write_text(DUMP.replace("7.5 0.6", "8.5 0.6"))
    assert read_atoms(path)["z"].tolist() == [1.0, 5.0, 8.5]


def test_pairs_and_log_readers(tmp_path):
    (tmp_path / "p.dump").write_text("ITEM: TIMESTEP\n5\nITEM: NUMBER OF ENTRIES\n2\nITEM: BOX BOUNDS ff ff ff\n"
                                     "-4 4\n-4 4\n-1 41\nITEM: ENTRIES id1 id2 fn ftx fty ftz ft\n"
                                     "1 2 3.0 0.1 0.2 0.2 0.3 \n2 3 1.0 0 0 0 0 \n")
    pairs = read_pairs(tmp_path / "p.dump")
    assert list(pairs["id2"]) == [2, 3] and pairs["ft"].iloc[0] == 0.3
    (tmp_path / "log.lammps").write_text(
        "thermo_modify norm no\n   Step          Time        v_base_load     v_wall_fz\n"
        "       0   0   1.0   2.0\n      10   0.001   3.0   4.0\nLoop time of 1 on 1 procs\n"
        "   Step          Time        v_base_load     v_wall_fz\n      10   0.001   5.0   6.0\n"
        "WARNING: something\n      20   0.002   7.0   8.0\n")
    log = read_log(tmp_path / "log.lammps")
    assert list(log["Step"]) == [0, 10, 20]  # a repeated step keeps its last printing
    assert thermo_at(log, 15)["v_base_load"] == 5.0 and thermo_at(log, -1) == {}
