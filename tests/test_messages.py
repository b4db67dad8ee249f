"""One meaning per word: quiescence with rattlers, the overlap rule per contact model, flags
that say which numbers they affect (issue 21)."""

from __future__ import annotations

import math

from granwall.analysis import observables as obs
from granwall.execute import monitor
from granwall.model import physics
from granwall.runfolder import Manifest, StageResult, quiescence_words


def _stage(**end) -> dict:
    return {"label": "relax", "kind": "relax", "begin_step": 0, "end_step": 10, **end}


def test_a_stage_whose_only_motion_is_rattlers_is_quiescent_with_the_count():
    rattling = _stage(ke_pp=2.03e-7, threshold=1e-8, rattlers=1, ke_pp_rest=2.8e-9, verdict="rattlers",
                      quiescent=False)  # as a manifest written before the rule says it
    stage = StageResult(**rattling)
    assert stage.quiescent is True and stage.n_rattlers == 1
    assert stage.quiescence().startswith("quiescent, 1 rattler excluded") and "2.8e-09" in stage.quiescence()
    moving = StageResult(**_stage(ke_pp=2e-7, threshold=1e-8, rattlers=0, ke_pp_rest=2e-7, verdict="moving",
                                  quiescent=False))
    assert moving.quiescent is False and moving.quiescence().startswith("not quiescent at its cap")
    assert quiescence_words(_stage(ke_pp=1e-9, threshold=1e-8, verdict="quiescent", quiescent=True)) == "quiescent"


def test_the_manifest_lists_as_not_quiescent_only_stages_still_moving():
    ident = {"key": "k", "params": "p", "deck": "d", "granwall": "g", "lammps": "e"}
    m = Manifest(name="r", state_point="s", identity=ident, kind="motion", deck="motion.in", timestep=1e-4,
                 particles=10, not_quiescent=["settle", "relax"],
                 stages=[_stage(label="settle", ke_pp=2e-7, threshold=1e-8, verdict="moving", quiescent=False),
                         _stage(ke_pp=2e-7, threshold=1e-8, rattlers=2, verdict="rattlers", quiescent=False)])
    assert m.not_quiescent == ["settle"]
    assert m.quiescence_note() == "not quiescent at cap: settle; quiescent with rattlers: relax (2)"


def test_the_monitor_calls_a_rattlers_verdict_quiescent():
    rec = monitor.StageRecord("relax", "relax", 0, 100, end={"step": 10, "ke_pp": 2e-7, "threshold": 1e-8,
                                                              "rattlers": 1, "verdict": "rattlers"})
    assert rec.to_dict(1e-4)["quiescent"] is True


def test_the_overlap_rule_carries_the_hookean_load_over_to_hertz():
    hooke, hertz = physics.overlap_limit("hooke"), physics.overlap_limit("hertz")
    assert hooke == 0.01
    # the load a Hookean contact of kn carries at 1 % of d, 0.01 kn d, reached by F = kn sqrt(d/4 delta) delta
    kn = 2e5
    assert math.isclose(kn * math.sqrt(0.25 * hertz) * hertz, physics.HOOKE_OVERLAP * kn, rel_tol=1e-12)
    assert 0.073 < hertz < 0.074
    # the 800-grain Hertz campaign of issue 21 (0.0306 d) is in range for Hertz, not for Hooke
    assert physics.overlap_flag(0.0306, "hertz") is None
    flag = physics.overlap_flag(0.0306, "hooke")
    assert "hooke contacts out of range" in flag and "sigma_zz" in flag
    assert physics.overlap_flag(0.08, "hertz") is not None


def test_every_validity_flag_names_the_numbers_it_affects():
    balance = {"closure_rms": 0.08, "base_load": 4000.0, "floor_load": 0.0, "weight": 1000.0}
    stress = {"sigma_bottom": 300.0, "sigma_hydrostatic": 35.0}
    flags = obs.validity_flags(balance, stress, {}, overlap=0.02)
    assert len(flags) == 4 and all("affects" in f for f in flags)
    assert obs.validity_flags({}, {}, {}, overlap=0.02, model="hertz") == []


def test_check_names_the_kn_that_ends_its_soft_contact_warning():
    import re

    from granwall.model import campaign, plan

    raw = {"name": "hz", "particles": {"count": 1000}, "container": {"radius": 3.0},
           "contact": {"model": "hertz", "kn": 2e5},
           "protocol": [{"stage": "fill", "height": 70.0, "thickness": 16.0}, {"stage": "settle"}]}
    (warning,) = [w for w in plan.warnings(campaign.from_dict(raw).runs[0].scene) if "soft" in w]
    kn = float(re.search(r"set contact.kn >= (\S+) mg/d\^2", warning).group(1))
    stiffer = campaign.from_dict(raw | {"contact": {"model": "hertz", "kn": kn * 1.01}}).runs[0].scene
    assert not any("soft" in w for w in plan.warnings(stiffer))


def test_run_says_which_done_runs_stopped_at_a_cap_or_are_flagged(tmp_path):
    """'4 done, 0 failed' alone hid the Hertz campaign's capped stages (issue 21): each such run gets a line."""
    from granwall.cli import _done_notes

    ident = {"key": "k", "params": "p", "deck": "d", "granwall": "g", "lammps": "e"}
    runs = {"capped": dict(not_quiescent=["settle"], flags=["settle: largest overlap 0.03 d > 0.01 d"],
                           stages=[_stage(label="settle", ke_pp=2e-7, threshold=1e-8, verdict="moving",
                                          quiescent=False)]),
            "fine": dict(stages=[_stage(ke_pp=1e-9, threshold=1e-8, verdict="quiescent", quiescent=True)])}
    for name, extra in runs.items():
        (tmp_path / name).mkdir()
        m = Manifest(name=name, state_point="s", identity=ident, kind="motion", deck="motion.in", timestep=1e-4,
                     particles=10, **extra)
        (tmp_path / name / "manifest.json").write_text(m.model_dump_json())
    lines = _done_notes(tmp_path, ["capped", "fine"])
    assert len(lines) == 1 and "capped: not quiescent at cap: settle; 1 flagged state(s)" in lines[0]
