"""Sweeps that pour one packing per value, and the motion's own wall friction that pours once
(protocol.move_wall.mu_wall, issue 21)."""

from __future__ import annotations

import numpy as np
import pytest

from granwall.analysis.readers import read_atoms
from granwall.deck import render
from granwall.execute import pipeline
from granwall.model import campaign, plan
from granwall.model.campaign import CampaignError, identity_params
from scenes import small_campaign

MOVE = {"wall_velocity": 0.1, "distance": 0.5}


def test_a_contact_mu_wall_sweep_pours_two_packings_and_check_says_so():
    camp = small_campaign(move=MOVE, sweep={"contact.mu_wall": [0.1, 0.5]})
    assert len(camp.packings()) == 2 and camp.packing_axes() == {"contact.mu_wall": True}
    text = plan.describe(camp)
    assert "contact.mu_wall changes the packing" in text and "protocol.move_wall.mu_wall" in text
    assert "(contact.mu_wall=0.1)" in text  # the packing line names what sets it apart


def test_a_move_wall_mu_wall_sweep_moves_every_value_from_one_packing():
    camp = small_campaign(move=MOVE, sweep={"protocol.move_wall.mu_wall": [0.1, 0.5]})
    assert len(camp.packings()) == 1 and camp.packing_axes() == {"protocol.move_wall.mu_wall": False}
    assert "changes the packing" not in plan.describe(camp)
    low, high = camp.runs
    deck = render.render_deck(low.scene, "motion", {"name": low.folder, "hash": low.hash}, restart="final.restart")
    side = next(line for line in deck.text.splitlines() if line.startswith("fix             side_wall"))
    floor = next(line for line in deck.text.splitlines() if line.startswith("fix             floor"))
    assert side.split("linear_history")[1].split()[2] == "0.1" and floor.split("linear_history")[1].split()[2] == "0.5"
    packing = render.render_deck(low.packing_scene, "packing", {"name": "p", "hash": low.packing_hash})
    assert "linear_history 57142.9 0 0.1" not in packing.text  # the pour keeps contact.mu_wall


def test_the_motion_friction_is_inert_at_its_default():
    plain, given = small_campaign(move=MOVE), small_campaign(move=MOVE | {"mu_wall": None})
    assert plain.runs[0].folder == given.runs[0].folder
    assert identity_params(plain.runs[0].scene) == identity_params(given.runs[0].scene)
    assert "mu_wall" not in identity_params(plain.runs[0].scene)["protocol"][2]


def test_a_bad_sweep_axis_lists_the_valid_names():
    with pytest.raises(CampaignError) as err:
        small_campaign(move=MOVE, sweep={"contact.muwall": [0.1]})
    assert "no field 'muwall'" in str(err.value) and "mu_wall" in str(err.value) and "kn" in str(err.value)
    with pytest.raises(CampaignError) as err:
        small_campaign(move=MOVE, sweep={"protocol.move.mu_wall": [0.1]})
    assert "stages: fill, settle, move_wall, relax" in str(err.value)


def test_two_different_motion_frictions_in_one_run_are_refused():
    raw = {"name": "x", "protocol": [{"stage": "fill"}, {"stage": "settle"},
                                     {"stage": "move_wall", "wall_velocity": 0.1, "distance": 0.5, "mu_wall": 0.1},
                                     {"stage": "move_wall", "wall_velocity": -0.1, "distance": 0.5, "mu_wall": 0.2}]}
    with pytest.raises(CampaignError, match="move_wall.mu_wall differs"):
        campaign.from_dict(raw)


def test_the_wall_slides_at_the_motions_friction_on_real_lammps(tmp_path):
    """150 grains, one packing, the wall 0.5 d up at 0.1 d/tau with mu_w = 0.1 (~40 s): at the
    end of the move the sliding wall contacts hold Ft <= 0.1 Fn, not the pour's 0.5."""
    camp = small_campaign(count=150, settle_time=8.0, relax_time=1.0, move=MOVE,
                          sweep={"protocol.move_wall.mu_wall": [0.1]})
    outcome = pipeline.run_campaign(camp, tmp_path, jobs=1)
    assert not outcome.failed
    atoms = read_atoms(tmp_path / camp.runs[0].folder / "move_wall.atoms.dump")
    touching = atoms[atoms["wall_flag"] > 0]
    force = touching[["wall_fx", "wall_fy", "wall_fz"]].to_numpy()
    normal = touching[["x", "y"]].to_numpy() / np.hypot(touching["x"], touching["y"]).to_numpy()[:, None]
    fn = np.abs(np.einsum("ij,ij->i", force[:, :2], normal))  # radial: the wall's normal
    ft = np.linalg.norm(force - np.c_[normal * (force[:, :2] * normal).sum(1)[:, None], np.zeros(len(force))], axis=1)
    assert len(touching) > 10
    ratio = ft / fn
    assert 0.09 < ratio.max() <= 0.102  # sliding at the motion's mu_w
