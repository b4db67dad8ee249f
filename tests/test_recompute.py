"""The independent recomputation of granwall's observables (results/recompute/recompute.py) agrees with
granwall's analysis on a real pile, and its own definitions hold on a hand-made column of grains.

The script lives beside its committed output, outside the package (granwall never imports it); it is
loaded here by its path. One real LAMMPS run: 300 grains poured into R = 3 d and settled for 8 tau,
then the side wall moved up 0.1 d at 0.1 d/tau and the pile relaxed for 1 tau, so that three stage
ends (settle, move_wall, relax) are compared.
"""

from __future__ import annotations

import importlib.util
import math
import shutil
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from granwall.analysis.collect import collect
from granwall.analysis.readers import discover_runs
from granwall.execute import engine
from scenes import run_small

SCRIPT = Path(__file__).resolve().parents[1] / "results" / "recompute" / "recompute.py"

#: What the dumps' and the profile's printed digits allow: LAMMPS writes the pair forces and the
#: profile's sums with %g (6 significant digits), the atoms dump with %.15g.
SIGMA_REL = 1e-4  # per slab, of the profile's largest |sigma_zz|
WALL_SHARE_ABS = 1e-5
CLOSURE_ABS = 1e-4


@pytest.fixture(scope="module")
def recompute():
    spec = importlib.util.spec_from_file_location("recompute", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def test_a_stacked_column_gives_every_definition_its_hand_computed_stress(recompute):
    # three grains on the axis at z = 2.2, 3.2, 4.2 d on a base grain at 1.2 d (slabs of 1 d, base top 2 d),
    # m g = 1; the wall holds grain 1 up with 0.5 mg, so the contacts carry 1, 2 and 2.5 mg from the top
    geo = recompute.Geometry(radius=3.0, slab=1.0, base_top=2.0, mass=1.0, mu=0.5, mu_wall=0.5, n_slabs=6)
    atoms = pd.DataFrame({"id": [1, 2, 3, 4], "type": [1, 1, 1, 2], "x": 0.0, "y": 0.0,
                          "z": [2.2, 3.2, 4.2, 1.2], "wall_fz": [0.5, 0.0, 0.0, 0.0]})
    pairs = pd.DataFrame({"id1": [2, 2, 1], "id2": [1, 3, 4], "fn": [2.0, 1.0, 2.5], "ftx": 0.0, "fty": 0.0,
                          "ftz": 0.0})
    area = math.pi * 9.0
    virial = recompute.virial_sigma(atoms, pairs, geo) * area
    plane = recompute.plane_sigma(atoms, pairs, geo) * area
    exact = recompute.balance_sigma(atoms, geo) * area
    half = recompute.balance_sigma(atoms, geo, exact=False) * area
    # the virial puts half of each contact's r_z F_z on each grain: slab [2, 3) holds grain 1, (2.5 + 2) / 2
    assert virial[1:5] == pytest.approx([1.25, 2.25, 1.5, 0.5])
    # the planar stress: 0.2 d of the 2.5 mg contact's branch and 0.8 d of the 2 mg one lie in [2, 3)
    assert plane[2:5] == pytest.approx([0.2 * 2.5 + 0.8 * 2.0, 0.2 * 2.0 + 0.8 * 1.0, 0.2 * 1.0])
    # at rest the weight above each plane (less the wall's force) is the force through it, plane by plane
    assert exact[2:5] == pytest.approx(plane[2:5])
    # granwall's half-slab balance counts half of each slab's grains as above: the virial's split
    assert half[2:5] == pytest.approx(virial[2:5])


@pytest.fixture(scope="module")
def compared(tmp_path_factory, recompute):
    if shutil.which(engine.lmp_executable()) is None and not Path(engine.lmp_executable()).exists():
        pytest.skip("no LAMMPS executable")
    root = tmp_path_factory.mktemp("recompute") / "small"
    _, outcome = run_small(root, count=300, radius=3.0, settle_time=8.0, relax_time=1.0,
                           move={"wall_velocity": 0.1, "distance": 0.1})
    assert not outcome.failed and len(outcome.done) == 2
    analysis = root.parent / "analysis"  # granwall's tables, as `granwall analyze` writes them
    analysis.mkdir()
    tables = collect({r.name: r for r in discover_runs(root)}).frames()
    for name in recompute.TABLES:
        tables[name].to_csv(analysis / f"{name}.csv", index=False)
    out, profiles = root.parent / "recompute.csv", root.parent / "profiles.csv"
    assert recompute.main([str(root), "--analysis", str(analysis), "-o", str(out), "--profiles", str(profiles)]) == 0
    return pd.read_csv(out), pd.read_csv(profiles), root


def _rows(table: pd.DataFrame, quantity: str) -> pd.DataFrame:
    rows = table[table["quantity"] == quantity]
    assert len(rows) == 3, f"{quantity}: {len(rows)} states"  # settle, move_wall, relax
    return rows


def test_the_recomputed_profile_heights_and_wall_share_are_granwalls(compared):
    table, profiles, _ = compared
    assert (_rows(table, "slab count sum |count difference|")["difference"] == 0).all()
    assert (_rows(table, "pile_height")["difference"] == 0).all()
    assert (_rows(table, "wall_share")["difference"].abs() < WALL_SHARE_ABS).all()
    for q in ("closure_rms_slab", "closure_rms"):
        assert (_rows(table, q)["difference"].abs() < CLOSURE_ABS).all()
    # every slab of every stage end, not only the worst one of the table
    assert profiles["sigma_granwall"].notna().all() and profiles.groupby(["run", "label"]).ngroups == 3
    for _, state in profiles.groupby(["run", "label"]):
        scale = state["sigma_granwall"].abs().max()
        assert scale > 0 and np.abs(state["sigma_granwall"] - state["sigma_virial"]).max() <= SIGMA_REL * scale


def test_the_recomputed_zeta_is_granwalls_contact_for_contact(compared):
    table = compared[0]
    for region in ("bulk", "wall", "wall_top"):
        n = _rows(table, f"zeta_{region}_n")
        assert (n["difference"] == 0).all() and n["recompute"].sum() > 0, region
        assert (_rows(table, f"zeta_{region}_hist sum |count difference|")["difference"] == 0).all()
        for stat in ("mean", "median", "coulomb_fraction"):
            rows = table[table["quantity"] == f"zeta_{region}_{stat}"]
            assert len(rows) == (n["recompute"] > 0).sum() and (rows["difference"].abs() < 1e-9).all()
    assert (_rows(table, "zeta_bulk_n")["recompute"] > 0).all() and (_rows(table, "zeta_wall_n")["recompute"] > 0).all()
    assert (_rows(table, "zeta_wall_above_0.9")["difference"].abs() < 1e-12).all()


def test_the_exact_planar_stress_balances_the_weight_of_the_pile_nearest_rest(compared):
    table, root = compared[0], compared[2]
    ke = {f"{r.name}:{s.label}": s.ke_pp for r in discover_runs(root) for s in r.stages if getattr(s, "ke_pp", None) is not None}
    calmest = min(ke, key=ke.get)  # the stage end of least kinetic energy per grain (inertia ~ 0)
    own = table[table["state"] == calmest].set_index("quantity")["recompute"]
    # Newton's law for the grains above each plane: within 1 % of the weight per slab
    assert own["plane_vs_balance_rms_slab"] < 0.01
    # granwall's half-and-half split of each contact (its closure) misses it by more than that
    assert own["virial_vs_plane_rms_slab"] > 2 * own["plane_vs_balance_rms_slab"]
