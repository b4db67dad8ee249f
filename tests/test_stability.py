"""Stability limits computed from the contact law, not guessed: pure numbers, no LAMMPS.

granwall.model.physics gives each kind of contact its contact time, restitution and stable time
step; granwall.model.schema refuses a timestep above the stable limit of the stiffest contact the
scene will have, and granwall.model.plan warns when a contact gets fewer than 20 steps. The
measurements behind the margin (STABILITY_MARGIN = 0.35 of the single-contact velocity-Verlet
limit) are in granwall/physics.py; tests/test_hard_cases.py runs LAMMPS at 0.95 of the limit.
"""

from __future__ import annotations

import math

import pytest
from pydantic import ValidationError

from granwall.model import physics

from granwall.model import plan

from granwall.deck import render
from granwall.model.schema import Contact, Container, Fill, Relax, Scene, Settle

PAPER = Contact()  # kn = 2e5 mg/d, kt = 2/7 kn, gamma_n = 50 /tau, gamma_t = 0, mu = mu_wall = 0.5


def scene(**kw) -> Scene:
    """A small valid scene (the checks here do not depend on N) with overrides."""
    fill = kw.pop("fill", {"height": 180.0})
    return Scene(particles={"count": 500}, container=kw.pop("container", {"radius": 4.0}),
                 protocol=[{"stage": "fill", **fill}, {"stage": "settle"}], **kw)


def times_of(s: Scene) -> dict[str, physics.ContactTimes]:
    return {t.kind: t for t in s.contact_times()}


# ---- the paper's constants ---------------------------------------------------------------


def test_paper_contacts_give_e_0883_and_tc_497e_3():
    pair = physics.hooke_times(PAPER.kn, PAPER.gamma_n, 0.5, "particle-particle")
    assert pair.restitution == pytest.approx(0.883, abs=5e-4)
    assert pair.contact_time == pytest.approx(4.97e-3, rel=1e-3)
    wall = physics.hooke_times(PAPER.kn, PAPER.gamma_n, 1.0, "particle-wall")
    assert wall.restitution == pytest.approx(0.839, abs=5e-4)
    assert wall.contact_time == pytest.approx(7.04e-3, rel=1e-3)
    # the paper's dt = 1e-4 tau: ~50 steps per pair contact, no warning
    paper = scene()
    assert times_of(paper)["particle-particle"].steps_per_contact(1e-4) == pytest.approx(49.7, abs=0.1)
    assert plan.warnings(paper) == []


def test_stable_step_is_the_margin_times_the_damped_verlet_limit():
    omega = math.sqrt(PAPER.kn / 0.5)
    assert physics.verlet_limit(omega) == pytest.approx(2 / omega)
    zeta = PAPER.gamma_n / 2 / omega
    damped = 2 / omega * (math.sqrt(1 + zeta**2) - zeta)
    assert physics.verlet_limit(omega, zeta) == pytest.approx(damped) and damped < 2 / omega
    pair = times_of(scene())["particle-particle"]
    assert pair.critical_timestep == pytest.approx(physics.STABILITY_MARGIN * damped)
    assert pair.critical_timestep == pytest.approx(1.064e-3, rel=1e-3)
    # kt = 2/7 kn makes the tangential spring exactly as fast as the normal one
    assert pair.omega_t == pytest.approx(pair.omega_0)


def test_the_pair_contact_is_the_stiffest_hookean_contact():
    t = times_of(scene())
    assert set(t) == {"particle-particle", "particle-wall"}
    assert t["particle-particle"].critical_timestep < t["particle-wall"].critical_timestep
    assert t["particle-wall"].critical_timestep == pytest.approx(
        math.sqrt(2) * t["particle-particle"].critical_timestep, rel=0.03)  # m_eff m vs m/2; damping differs


# ---- refusal ------------------------------------------------------------------------------


def test_a_timestep_above_the_limit_is_refused_with_the_reason():
    limit = times_of(scene())["particle-particle"].critical_timestep
    scene(timestep=0.99 * limit)  # accepted
    with pytest.raises(ValidationError) as exc:
        scene(timestep=1.01 * limit)
    message = str(exc.value)
    for word in ["timestep = 0.00107", "above the stable limit 0.00106 tau", "particle-particle",
                 "Hookean kn = 200000", "normal spring", "omega = 632.5", "use timestep <= 0.00106",
                 "20 steps per contact needs <= 0.000249"]:
        assert word in message, message


def test_a_stiff_tangential_spring_lowers_the_limit():
    default = times_of(scene())["particle-particle"]
    stiff = times_of(scene(contact={"kt": 2e5}))["particle-particle"]
    assert stiff.omega_t == pytest.approx(math.sqrt(3.5) * stiff.omega_0)
    assert stiff.critical_timestep < default.critical_timestep / 1.75
    dt = 0.8 * default.critical_timestep  # fine with kt = 2/7 kn, unstable with kt = kn (measured)
    scene(timestep=dt)
    with pytest.raises(ValidationError, match="stiffest oscillator is the tangential spring"):
        scene(timestep=dt, contact={"kt": 2e5})


def test_frictionless_contacts_have_no_tangential_spring():
    frictionless = times_of(scene(contact={"kt": 2e5, "mu": 0.0, "mu_wall": 0.0}))
    for t in frictionless.values():
        assert t.omega_t == 0.0 and t.limiting_mode == "normal"
    normal_only = physics.STABILITY_MARGIN * physics.verlet_limit(
        math.sqrt(2e5 / 0.5), 50 / 2 / math.sqrt(2e5 / 0.5))
    assert frictionless["particle-particle"].critical_timestep == pytest.approx(normal_only)
    # a frictionless wall keeps the pair's tangential spring: the wall entry covers base grains too
    wall_only = times_of(scene(contact={"kt": 2e5, "mu_wall": 0.0}))["particle-wall"]
    assert wall_only.omega_t > wall_only.omega_0


def test_tangential_damping_lowers_the_limit():
    undamped = times_of(scene(contact={"kt": 2e5}))["particle-particle"]
    damped = times_of(scene(contact={"kt": 2e5, "gamma_t": 50.0}))["particle-particle"]
    assert damped.critical_timestep < undamped.critical_timestep


# ---- Hertzian contacts --------------------------------------------------------------------


def test_hertz_impact_matches_the_analytic_undamped_impact():
    for m, r, v in [(0.5, 0.25, 1.0), (1.0, 0.5, 19.0)]:
        peak, t_c, e = physics.hertz_impact(2e5, 0.0, m, r, v)
        assert peak == pytest.approx(physics.hertz_max_overlap(2e5, m, r, v), rel=1e-5)
        assert t_c == pytest.approx(2.9432 * peak / v, rel=1e-4)  # Hertz: t_c = 2.9432 delta_max / v
        assert e == pytest.approx(1.0, abs=1e-6)
    _, _, e_damped = physics.hertz_impact(2e5, 50.0, 0.5, 0.25, 1.0)
    assert 0.9 < e_damped < 1.0


def test_hertz_stiffens_with_impact_speed():
    """The Hertzian limit is evaluated at the largest overlap, which the fastest impact sets."""
    hertz = {"model": "hertz"}
    low = times_of(scene(contact=hertz, fill={"height": 25.0, "thickness": 10.0}))["particle-particle"]
    high = times_of(scene(contact=hertz, fill={"height": 180.0}))["particle-particle"]
    assert high.impact_speed == pytest.approx(math.sqrt(360)) and low.impact_speed == pytest.approx(math.sqrt(50))
    assert high.max_overlap > low.max_overlap
    assert high.critical_timestep < low.critical_timestep
    assert high.critical_timestep / low.critical_timestep == pytest.approx(
        (high.impact_speed / low.impact_speed) ** -0.2, rel=0.05)  # omega ~ v^(1/5)
    assert high.contact_time < low.contact_time


def test_hertz_limit_is_smaller_than_hooke_when_impacts_are_fast():
    """At the same kn number, LAMMPS' Hertz contact is *softer* than the Hookean one for any
    overlap below 4/(9 R_eff) (it multiplies kn by 1.5 sqrt(R_eff delta) < 1), so its limit is
    larger. Matched at a slow impact (same stable step at 1 d/tau), the Hertzian contact is
    the stiffer one for the pour's fast impacts, and its limit the smaller."""
    hooke = times_of(scene())["particle-particle"]
    same_kn = times_of(scene(contact={"model": "hertz"}))["particle-particle"]
    assert same_kn.critical_timestep > hooke.critical_timestep
    # kn_hertz with 1.5 kn_h sqrt(R delta(1 d/tau)) = kn_hooke: delta ~ kn^(-2/5), so solve by iteration
    kn_h = PAPER.kn
    for _ in range(50):
        delta = physics.hertz_max_overlap(kn_h, 0.5, 0.25, 1.0)
        kn_h = PAPER.kn / (1.5 * math.sqrt(0.25 * delta))
    slow = physics.hertz_times(kn_h, PAPER.gamma_n, 0.5, 0.25, 1.0, "pp", PAPER.kt_value)
    assert slow.omega_0 == pytest.approx(hooke.omega_0, rel=1e-6)
    fast = times_of(scene(contact={"model": "hertz", "kn": kn_h}))["particle-particle"]
    assert fast.critical_timestep < 0.6 * hooke.critical_timestep


def test_hertz_covers_base_grains_floor_and_the_concave_side_wall():
    t = times_of(scene(contact={"model": "hertz"}))
    assert set(t) == {"particle-particle", "particle-base grain", "particle-side wall", "particle-floor"}
    assert t["particle-base grain"].max_overlap > t["particle-floor"].max_overlap  # R_eff d/4 < d/2
    # wall/gran/region uses the wall's curvature: inside a cylinder R_eff > r, stiffer than flat
    assert physics.concave_radius(0.5, 4.0) == pytest.approx(0.5 * 4 / 3.5)
    assert t["particle-side wall"].critical_timestep < t["particle-floor"].critical_timestep
    flat = times_of(scene(contact={"model": "hertz"}, container={"radius": 4.0, "wall_backend": "zcylinder"}))
    assert flat["particle-side wall"].critical_timestep == pytest.approx(flat["particle-floor"].critical_timestep)
    # the scene's limit is the smallest over every kind
    hertz_scene = scene(contact={"model": "hertz"})
    limit = min(x.critical_timestep for x in t.values())
    with pytest.raises(ValidationError, match="Hertzian kn = 200000"):
        scene(contact={"model": "hertz"}, timestep=1.01 * limit)
    assert hertz_scene.timestep < limit


# ---- overlaps and warnings ----------------------------------------------------------------


def test_impact_overlaps_at_the_papers_pour_height():
    t = times_of(scene())
    v = math.sqrt(2 * 180.0)
    assert t["particle-particle"].max_overlap == pytest.approx(v * math.sqrt(0.5 / 2e5))  # 0.030 d
    assert t["particle-wall"].max_overlap == pytest.approx(physics.hooke_max_overlap(2e5, 1.0, v))  # 0.042 d
    assert t["particle-wall"].max_overlap == pytest.approx(0.0424, abs=1e-4)


def test_fewer_than_20_steps_per_contact_warns():
    limit = times_of(scene())["particle-particle"].critical_timestep
    close = scene(timestep=0.95 * limit)
    text = plan.warnings(close)
    assert any("only 5 steps per particle-particle contact (< 20)" in w for w in text), text
    assert plan.warnings(scene(timestep=2.4e-4)) == []  # 20.7 steps per pair contact


def test_soft_contacts_warn_about_deep_impacts():
    soft = scene(contact={"kn": 2e4}, timestep=1e-4 * math.sqrt(10))
    text = plan.warnings(soft)
    assert any("overlaps up to 0.134 d" in w for w in text), text
    assert not any("steps per" in w for w in text)  # dt scaled with the contact time


# ---- what the deck does with it -----------------------------------------------------------


def test_quiescence_stages_exclude_rattlers_by_default():
    assert Settle().rattlers == "exclude" and Relax().rattlers == "exclude"
    with pytest.raises(ValidationError):
        Settle(rattlers="ignore")

    def deck(policy: str) -> str:
        s = Scene(particles={"count": 500}, container={"radius": 4.0},
                  protocol=[{"stage": "fill"}, {"stage": "settle", "rattlers": policy}])
        return render.render_deck(s, "packing", {"name": "t", "hash": "0"}).text

    exclude, quench, report = deck("exclude"), deck("quench"), deck("report")
    assert "v_settle_rattlers_only" in exclude and "velocity        rattlers" not in exclude
    assert "group           rattlers variable rattler" in quench and "set 0.0 0.0 NULL" in quench
    assert "rattlers_only" not in report and "velocity        rattlers" not in report
    for text, policy in [(exclude, "exclude"), (quench, "quench"), (report, "report")]:
        assert f"policy {policy} verdict ${{verdict}}" in text
        assert "fix             speed_blowup all halt" in text and "fix             overlap_blowup all halt" in text
        assert text.count(" ke/atom") == 1  # guard and rattlers share one (LAMMPS warns about a second)
    bare = Scene(particles={"count": 500}, container={"radius": 4.0}, protocol=[{"stage": "fill"}, {"stage": "settle"}],
                 observe={"profiles": None, "contacts": None, "snapshots": False})
    text = render.render_deck(bare, "packing", {"name": "t", "hash": "0"}).text
    assert "fix             speed_blowup all halt" in text  # always guarded
    assert "pair/local" not in text and "overlap_max" not in text  # overlaps only with the contact observables


def test_guard_limits_are_numerical_not_physical():
    s = scene()
    deck = render.render_deck(s, "packing", {"name": "t", "hash": "0"}).text
    geo = render.geometry(s)
    speed = 0.25 * geo["skin"] / s.timestep  # a quarter of the neighbor skin per step
    assert f"v_max_speed > {speed:g} error hard" in deck
    assert "v_max_overlap > 0.5 error hard" in deck
    assert isinstance(Fill().height, float) and isinstance(Container().radius, float)
