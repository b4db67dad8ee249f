"""Rendered decks: only the effects a scene calls for, readable, and nothing but validated values."""

from __future__ import annotations

import re

import pytest

from granwall.model import campaign

from granwall.deck import render
from granwall.model.campaign import CampaignError


def scene(**fields):
    raw = {"name": "r", "particles": {"count": 300}, "container": {"radius": 3.0},
           "protocol": [{"stage": "fill", "height": 40.0}, {"stage": "settle"},
                        {"stage": "move_wall", "wall_velocity": -0.01, "time": 5.0}, {"stage": "relax"}], **fields}
    return campaign.from_dict(raw).runs[0].scene


def decks(s):
    run = {"name": "r", "hash": "0123456789"}
    return (render.render_deck(s, "packing", run).text,
            render.render_deck(s, "motion", run, restart="../p/final.restart").text)


def commands(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]


def test_paper_scene_renders_the_asked_styles():
    packing, motion = decks(scene())
    assert "pair_style      gran/hooke/history 200000 57142.85714 50 0 0.5 0" in packing
    assert "wall/gran/region granular hooke 200000 50 damping mass_velocity tangential linear_history" in packing
    assert "fix             freeze base freeze" in packing and "neigh_modify    exclude type 2 2" in packing
    assert "fix             pour mobile pour 300" in packing and "read_restart" not in packing
    assert "read_restart    ../p/final.restart" in motion and "create_atoms" not in motion
    assert "variable        wall_velocity equal -0.01" in motion
    assert "fix             quiescent all halt" in motion and "fix             pour" not in motion


def test_frictionless_grains_have_no_tangential_history():
    packing, _ = decks(scene(contact={"mu": 0.0, "mu_wall": 0.0}))
    assert "pair_style      gran/hooke 200000" in packing and "history" not in packing.split("pair_style")[1].split("\n")[0]
    assert "tangential linear_nohistory 0 0" in packing


def test_unobserved_quantities_are_not_computed():
    packing, motion = decks(scene(observe={"profiles": None, "contacts": None, "snapshots": False}))
    for text in (packing, motion):
        # the floor's contacts are always kept: every manifest reports the floor load and contact count
        body = "\n".join(c for c in commands(text) if not c.startswith("fix             floor "))
        assert "stress/atom" not in body and "pair/local" not in body and "chunk/atom" not in body
        assert " contacts" not in body and "dump " not in body and "ave/time" not in body


def test_no_wall_motion_means_no_motion_deck_and_a_static_wall():
    s = scene(protocol=[{"stage": "fill", "height": 40.0}, {"stage": "settle"}])
    assert render.split_protocol(s)[1] == []
    packing = "\n".join(commands(render.render_deck(s, "packing", {"name": "r", "hash": "h"}).text))
    assert "shear" not in packing and "wall_velocity equal 0.0" in packing and "wall_velocity equal -" not in packing


def test_zcylinder_backend_slides_with_shear_and_says_history_resets():
    _, motion = decks(scene(container={"radius": 3.0, "wall_backend": "zcylinder"}))
    assert "zcylinder 3.0 shear z -0.01 contacts" in motion
    assert "resets the wall's tangential contact history" in motion
    assert "region          side_wall" not in motion


def test_hertz_uses_hertzian_pair_and_wall():
    packing, _ = decks(scene(contact={"model": "hertz"}, timestep=5e-5))
    assert "pair_style      gran/hertz/history" in packing and "granular hertz 200000 50 damping viscoelastic" in packing


def test_decks_are_commented_and_every_stage_is_marked():
    packing, motion = decks(scene())
    for label in ("fill", "settle"):
        assert f"GRANWALL-STAGE begin {label}" in packing
    for label in ("move_wall", "relax"):
        assert f"GRANWALL-STAGE begin {label}" in motion
    for text in (packing, motion):
        assert text.startswith("# =====") and "Units: LAMMPS lj" in text
        assert sum(line.startswith("#") for line in text.splitlines()) > 20


def test_no_undefined_template_values_and_only_numbers_reach_commands():
    packing, motion = decks(scene())
    allowed = re.compile(r"^[A-Za-z0-9_/\[\]().,:;*+\-<>=$&|{}\"%' ]+$")
    for line in commands(packing) + commands(motion):
        assert allowed.match(line), line


@pytest.mark.parametrize("name", ["bad name", "x; shell rm -rf /", "a\nshell ls", "$(ls)"])
def test_campaign_names_cannot_carry_commands(name):
    with pytest.raises(CampaignError, match="name"):
        campaign.from_dict({"name": name})


def test_decks_balance_the_ranks_and_a_two_rank_run_keeps_every_atom(tmp_path):
    """Every deck reads its rank count and, on more than one rank, cuts the box with rcb where the
    grains are (docs/performance.md); on 2 real ranks the cut happens and no grain is lost."""
    from granwall.execute import pipeline
    from granwall.execute.monitor import parse_log

    from scenes import small_campaign

    for text in decks(scene()):
        body = "\n".join(commands(text))
        assert "variable        ranks equal extract_setting(world_size)" in body
        assert re.search(r'if\s+"\$\{ranks\} > 1" then &\n\s+"comm_style tiled" &\n\s+"balance 1.0 rcb" &\n'
                         r'\s+"fix decomposition all balance 0 [\d.]+ rcb"', body), body
    camp = small_campaign(count=60, settle_time=1.0)
    outcome = pipeline.run_campaign(camp, tmp_path, mpi=2)
    assert not outcome.failed, outcome.failed
    log = (tmp_path / camp.runs[0].packing_folder / "log.lammps").read_text()
    assert re.search(r"initial/final imbalance factor\s*=\s*[\d.]+ [\d.]+", log)  # the rcb balance ran
    base = int(re.search(r"^(\d+) atoms in group base$", log, re.M)[1])
    atoms = [int(n) for n in re.findall(r"Loop time of \S+ on 2 procs for \d+ steps with (\d+) atoms", log)]
    state = parse_log(tmp_path / camp.runs[0].packing_folder / "log.lammps")
    assert state.stages[0].end["inserted"] == 60 and atoms[-1] == 60 + base  # every grain, on 2 ranks


def test_a_gradual_stop_is_rendered_only_when_asked_and_is_continuous():
    """move_wall.stop_time: the deck's wall formula starts decelerating at t_s and the recorded
    travel includes v_s T / 2; without it no stop variable is rendered."""
    move = {"stage": "move_wall", "wall_velocity": 0.02, "time": 5.0, "stop_time": 2.0}
    s = scene(protocol=[{"stage": "fill", "height": 40.0}, {"stage": "settle"}, move, {"stage": "relax"}])
    _, motion = decks(s)
    assert "variable        wall_stop_begin equal 5\n" in motion and "wall_stop_time equal 2\n" in motion
    assert "variable        wall_z0 equal 0.12\n" in motion  # v_s (t_s + T/2) once stopped
    assert "wall_stop" not in decks(scene())[1]
    spec = s.protocol[2]
    assert spec.travel == pytest.approx(0.12) and spec.total_time == 7.0
    z = [spec.displacement(t) for t in (4.999999, 5.0, 5.000001, 6.999999, 7.0, 9.0)]
    assert z[1] == pytest.approx(0.1) and abs(z[2] - z[0]) < 1e-7  # no jump where the stop begins
    assert (z[4] - z[3]) / 1e-6 == pytest.approx(0.0, abs=1e-6)  # at rest at the end
    assert z[4] == z[5] == pytest.approx(0.12)


def test_a_layered_pour_renders_one_pour_per_layer_and_the_liggghts_deck_refuses_it():
    fill = {"stage": "fill", "height": 40.0, "layers": 4, "layer_ke": 1e-5, "layer_max_time": 20.0}
    s = scene(protocol=[fill, {"stage": "settle"}])
    packing = render.render_deck(s, "packing", {"name": "r", "hash": "0123456789"}).text
    pours = re.findall(r"^fix +pour mobile pour (\d+) 1 (\d+) ", packing, re.M)
    assert [int(n) for n, _ in pours] == [75, 75, 75, 75] and len({seed for _, seed in pours}) == 4
    assert packing.count('if              "${ke_pp} <= 1e-05" then') == 3  # no settling after the last layer
    assert "fill_settle" not in decks(scene())[0]
    with pytest.raises(CampaignError) as exc:
        scene(protocol=[fill, {"stage": "settle"}], engine="liggghts")
    assert "fill.layers > 1 with engine = 'liggghts'" in str(exc.value)


@pytest.mark.parametrize("where", [{"container": {"radius": 3.0, "wall_backend": "zcylinder"}},
                                   {"engine": "liggghts"}])
def test_a_gradual_stop_needs_the_region_wall(where):
    move = {"stage": "move_wall", "wall_velocity": 0.02, "time": 5.0, "stop_time": 2.0}
    with pytest.raises(CampaignError) as exc:
        scene(protocol=[{"stage": "fill", "height": 40.0}, {"stage": "settle"}, move, {"stage": "relax"}], **where)
    assert "protocol[2].stop_time = 2 tau" in str(exc.value) and "cannot decelerate" in str(exc.value)
