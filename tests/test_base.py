"""The frozen base: complete, closed to falling grains, its load apart from the floor's, and the
validity flags of a downward move (docs/downward.md). Real LAMMPS where a run is needed."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.distance import pdist

from granwall.analysis import observables as obs
from granwall.analysis.readers import read_atoms
from granwall.deck import base as layout
from granwall.deck import render
from granwall.execute import monitor
from granwall.model import campaign
from granwall.model.campaign import CampaignError
from scenes import run_small


@pytest.mark.parametrize("radius, gap", [(3.0, 0.0), (3.0, 1.0), (4.5, 0.0), (7.0, 0.5)])
def test_lattice_base_has_no_hole_a_grain_fits_through(radius, gap):
    grains = layout.lattice_base(radius, 2.0, gap, 58712)
    p = grains.positions
    r = np.hypot(p[:, 0], p[:, 1])
    assert grains.largest_hole < 0.95  # a sphere of 1 d passes only a hole >= 1 d
    assert r.max() <= radius - 0.5 - gap + 1e-6 and p[:, 2].min() >= 0.5 - 1e-9 and p[:, 2].max() <= 1.5 + 1e-9
    assert pdist(p).min() > 0.8  # fillers may come closer than d: base pairs exert no force
    assert 0.35 < grains.packing_fraction < 0.5  # twice the 0.2 a random insertion reaches


def test_a_seed_changes_the_lattice_base_but_not_its_closure():
    a, b = layout.lattice_base(4.5, 2.0, 0.0, 1), layout.lattice_base(4.5, 2.0, 0.0, 2)
    assert not np.allclose(a.positions[-10:], b.positions[-10:])
    assert max(a.largest_hole, b.largest_hole) < 0.95


def _scene(**base):
    raw = {"name": "b", "particles": {"count": 300}, "container": {"radius": 3.0}, "base": base,
           "protocol": [{"stage": "fill", "height": 40.0}, {"stage": "settle"}]}
    return campaign.from_dict(raw)


@pytest.mark.parametrize("base, words", [
    ({"layout": "lattice", "packing_fraction": 0.3}, ["base.packing_fraction", "0.3", "random"]),
    ({"layout": "random", "packing_fraction": 0.3}, ["base.packing_fraction", "0.3", "0.22"]),
    ({"thickness": 0.5}, ["base.thickness", "0.5", "at least one particle diameter"]),
])
def test_a_base_that_cannot_be_built_is_refused(base, words):
    with pytest.raises(CampaignError) as err:
        _scene(**base)
    for word in words:
        assert word in str(err.value)


def test_the_deck_states_the_base_and_stops_if_lammps_holds_another_count():
    scene = _scene().runs[0].scene
    text = render.render_deck(scene, "packing", {"name": "b", "hash": "h"}).text
    n = render.geometry(scene)["base_count"]
    assert text.count("create_atoms    2 single") == n
    assert f"GRANWALL-BASE layout lattice requested {n} placed $(count(base))" in text
    assert f'if              "$(count(base)) < {n} || $(count(base)) > {n}" then' in text and "quit 1" in text


def test_monitor_reads_base_warnings_and_floor(tmp_path: Path):
    log = tmp_path / "log.lammps"
    log.write_text(
        "GRANWALL-BASE layout lattice requested 48 placed 47 packing_fraction 0.4352 wall_gap 0.0\n"
        "GRANWALL-STAGE begin fill step 0 kind fill max_steps 10 target 5\n"
        "WARNING: Fewer insertions than requested (src/src/GRANULAR/fix_pour.cpp:691)\n"
        "WARNING: Fewer insertions than requested (src/src/GRANULAR/fix_pour.cpp:691)\n"
        "WARNING: Only inserted 9 particles out of 14 (src/src/create_atoms.cpp:1)\n"
        "GRANWALL-STAGE end fill step 10 inserted 5 of 5 base_load 4.0e+00 floor_load 1.0e+00 floor_contacts 1 "
        "under_base 2 overlap_end 2.0e-02\n")
    state = monitor.parse_log(log)
    assert state.base == {"layout": "lattice", "requested": 48, "placed": 47, "packing_fraction": 0.4352,
                          "wall_gap": 0.0}
    assert state.warnings == ["WARNING: Fewer insertions than requested (src/src/GRANULAR/fix_pour.cpp:691)",
                              "WARNING: Only inserted 9 particles out of 14 (src/src/create_atoms.cpp:1)"]
    assert state.floor()["fill"] == {"floor_contacts": 1, "under_base": 2, "floor_load": 1.0, "base_load": 4.0,
                                     "overlap_end": 0.02}
    flags = monitor.run_flags(state)
    assert len(flags) == 3 and "47 of 48" in flags[0] and "under the base" in flags[1] and "0.02 d" in flags[2]


def test_validity_flags_name_each_reason():
    balance = {"closure_rms": 0.08, "base_load": 4000.0, "floor_load": 0.0, "weight": 1000.0}
    stress = {"sigma_bottom": 300.0, "sigma_hydrostatic": 35.0}
    flags = obs.validity_flags(balance, stress, {}, overlap=0.02)
    assert len(flags) == 4
    assert any("0.02 d" in f for f in flags) and any("closure rms 0.08" in f for f in flags)
    assert sum("dominated by the base" in f for f in flags) == 2
    calm = obs.validity_flags({"closure_rms": 0.01, "base_load": 700.0, "floor_load": 0.0, "weight": 1000.0},
                              {"sigma_bottom": 20.0, "sigma_hydrostatic": 35.0}, {}, overlap=0.001)
    assert calm == []


def test_an_undetermined_fit_is_flagged_and_a_good_one_is_not():
    z = np.arange(3.5, 40.0)
    good = pd.DataFrame({"z": z, "sigma_zz": 10.0 * (1 - np.exp(-(41.0 - z) / 10.0))})
    setup = obs.Setup(radius=5.0, base_top=2.0)
    fitted = obs.fit_profile(good, setup, 41.0, 0.6)
    assert not obs.undetermined(fitted["janssen"])
    flat = pd.DataFrame({"z": z, "sigma_zz": 0.6 * 6 / math.pi * (41.0 - z)})  # hydrostatic: l -> infinity
    hydro = obs.fit_profile(flat, setup, 41.0, 0.6)["janssen"]
    assert isinstance(hydro, str) or obs.undetermined(hydro) or hydro.params["janssen_length"] > 1e3


def _manifest(folder: Path) -> dict:
    return json.loads((folder / "manifest.json").read_text())


def test_lattice_base_is_complete_closed_and_a_downward_move_is_flagged(tmp_path: Path):
    """200 grains in R = 3 d on the lattice base, the wall 0.3 d down at -0.1 d/tau (~35 s)."""
    camp, outcome = run_small(tmp_path, count=200, radius=3.0, settle_time=8.0, relax_time=3.0,
                              move={"wall_velocity": -0.1, "distance": 0.3})
    assert not outcome.failed
    run = camp.runs[0]
    packing = monitor.parse_log(tmp_path / run.packing_folder / "log.lammps")
    assert packing.base["placed"] == packing.base["requested"] == render.geometry(run.scene)["base_count"]
    motion = monitor.parse_log(tmp_path / run.folder / "log.lammps")
    for state in (packing, motion):
        for label, values in state.floor().items():
            assert values["floor_contacts"] == 0 and values["under_base"] == 0, label
            assert values["floor_load"] == 0.0
    atoms = read_atoms(tmp_path / run.packing_folder / "settle.atoms.dump")
    mobile = atoms[atoms["type"] == 1]
    assert len(mobile) == 200 and mobile["z"].min() > 1.5  # every mobile grain rests on the top layer
    # the wall drags the grains down: the base carries far more than the pile's weight -> flagged
    end = motion.floor()["move_wall"]
    assert end["base_load"] > 1.5 * 200
    flags = obs.validity_flags({"base_load": end["base_load"], "floor_load": end["floor_load"], "weight": 200.0})
    assert any("dominated by the base" in f for f in flags)
    assert monitor.run_flags(packing) == []


def test_random_base_kept_clear_of_the_wall_lets_grains_onto_the_floor(tmp_path: Path):
    """The contrast (granwall <= 0.2's base with wall_gap 1): grains reach the floor (~25 s)."""
    camp, outcome = run_small(tmp_path, count=200, radius=3.0, settle_time=3.0,
                              base={"layout": "random", "wall_gap": 1.0})
    assert not outcome.failed
    state = monitor.parse_log(tmp_path / camp.runs[0].packing_folder / "log.lammps")
    assert state.base["placed"] == state.base["requested"]  # complete, at packing fraction 0.2
    settle = state.floor()["settle"]
    assert settle["floor_contacts"] > 0 and settle["under_base"] > 0 and settle["floor_load"] > 0
    assert state.warnings  # the pour's own warnings at least are kept
