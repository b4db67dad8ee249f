"""Contact physics of exactly what granwall renders, measured on tiny LAMMPS systems.

Every case drives LAMMPS (through ``granwall.execute.engine.new_instance``) with the pair style and
wall model strings of ``granwall.deck.styles`` for the paper's ``Contact()`` defaults (Hookean,
kn = 2e5 mg/d, kt = 2/7 kn, gamma_n = 50 /tau, gamma_t = 0, mu = mu_wall = 0.5; dt = 1e-4 tau).
The systems themselves are built in ``tests/lammps_cases.py``.

What the tests prove:

1. Side-wall friction (``test_side_wall_holds_mu_wall``). A sphere pressed onto the cylindrical
   side wall (R = 2.5 d, sphere centre at R - d/2) by 10 mg, unable to move along z or to roll,
   feels a wall force with |Ft|/Fn = mu_wall to 1 % once the wall slides at +-0.01 d/tau, and Ft
   points along the wall's motion: the sliding wall drags the grains it touches the way the
   paper's wall does. Proven for both side-wall backends granwall renders: ``wall/gran
   zcylinder ... shear z v`` and ``wall/gran/region`` on a cylinder region moved with ``move NULL
   NULL v_wall_dz``. The forces are the wall fix's ``contacts`` per-atom array (columns 2-4).
2. The classic wall is wrong (``test_classic_hooke_history_wall_does_not_hold_mu_wall``): the
   same experiment with ``wall/gran hooke/history 2e5 NULL 50 0 0.5 0`` does NOT reach a steady
   Ft = mu_w Fn on LAMMPS 22 Jul 2025. This is a regression canary for the reason
   ``styles.wall_model`` uses the ``granular`` wall model; if it starts to fail, LAMMPS changed.
3. Flat-wall friction (``test_sliding_plane_holds_mu_wall``): a sphere resting under gravity
   plus 9 mg on the plane ``zplane 0 NULL`` whose surface slides along x (``shear x v``) feels
   Ft/Fn = mu_wall to 1 %, along the plane's motion: the wall model is right on the bottom too.
4. Normal restitution and contact time (``test_head_on_pair_collision``,
   ``test_bounce_on_flat_wall``): two free spheres meeting head-on at 1 d/tau separate at
   e = 0.88 +- 0.01 times the approach speed, e agrees with ``physics.hooke_times`` (m_eff = m/2)
   to 0.005, and the contact lasts t_c = pi / sqrt(2 kn/m - gamma_n^2/4) to 2 %, both as a count
   of steps with overlap and from the interpolated overlap zero crossings. A sphere bouncing on
   the wall/gran plane obeys the same law with m_eff = m (e = 0.839). So LAMMPS' damping is
   m_eff * gamma_n * v_n, as ``granwall.model.physics`` assumes when it prints contact times, restitution
   and the stable time step into every deck.
5. Frictionless contacts (``test_frictionless_pair_has_no_tangential_force``): with mu = 0,
   ``styles.pair_style`` gives plain ``gran/hooke``, and two spheres sliding past each other carry
   no tangential force (< 1e-9 mg, from the force on the sphere and from compute pair/local),
   while the default mu = 0.5 pair style carries Ft = mu Fn in the same graze (positive control).
   The frictionless wall model (``linear_nohistory 0 0``) likewise gives no wall friction.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from granwall.execute import engine

from granwall.model import physics

from granwall.deck import styles
from granwall.model.schema import Contact

import lammps_cases as cases

CONTACT = Contact()  # the paper's defaults
WALL_SPEED = 0.01  # d/tau
# The sphere starts just touching the wall, so Fn rings about its final value, decaying as
# exp(-gamma_n t / 2): ~8 % left at 0.1 tau, < 0.1 % after 0.3 tau. The slip reaches the Coulomb
# limit within ~0.05 tau (mu Fn / (kt v) = 0.009 tau of loading) and |Ft|/Fn stays at mu_wall
# through the rest of the ringing.
TRANSIENT = 0.1  # tau: start of the friction-ratio checks
SETTLED = 0.3  # tau: start of the normal-force checks


def steady(series: cases.WallSeries, after: float = TRANSIENT) -> np.ndarray:
    """|Ft|/Fn samples after the transient (every sample must be in contact)."""
    assert series.in_contact.all(), "the sphere lost contact with the wall"
    return np.abs(series.ratio[series.time > after])


def assert_held(series: cases.WallSeries) -> None:
    """The sphere neither slid along the held directions nor rotated."""
    assert series.drift < 1e-12, f"held sphere moved {series.drift} d"
    assert series.omega == 0.0, f"held sphere rotated: |omega| = {series.omega}"


# ---- 1. the side wall: Ft = mu_wall Fn, along the wall's motion ----------------------------


@pytest.mark.parametrize("backend", ["zcylinder", "region"])
@pytest.mark.parametrize("velocity", [WALL_SPEED, -WALL_SPEED], ids=["up", "down"])
def test_side_wall_holds_mu_wall(tmp_path, backend, velocity):
    s = cases.slide_on_side_wall(tmp_path / "wall.log", CONTACT, backend, velocity)
    assert_held(s)
    assert np.allclose(s.fn[s.time > SETTLED], 10.0, rtol=0.01), "normal force is not the 10 mg push"
    ratio = steady(s)
    assert np.all(np.abs(ratio / CONTACT.mu_wall - 1) < 0.01), (
        f"{backend} wall at v = {velocity}: |Ft|/Fn after {TRANSIENT} tau spans "
        f"{ratio.min():.5f} ... {ratio.max():.5f}, expected mu_wall = {CONTACT.mu_wall} within 1 %"
    )
    ft = s.ft[s.time > TRANSIENT]
    assert np.all(np.sign(ft) == np.sign(velocity)), "wall friction does not point along the wall's motion"


@pytest.mark.parametrize("backend", ["zcylinder", "region"])
def test_classic_hooke_history_wall_does_not_hold_mu_wall(tmp_path, backend):
    """Canary: the classic wall model never settles at Ft = mu_w Fn on LAMMPS 22 Jul 2025.

    Measured there: Ft grows ~190 times slower than kt v (the tangential spring acts as
    kt * sqrt(R delta), an extra contact-radius factor), reaches mu_w Fn after ~1.7 tau and then
    drops back to ~0 and climbs again (a saw-tooth).
    """
    s = cases.slide_on_side_wall(tmp_path / "classic.log", CONTACT, backend, WALL_SPEED,
                                 wall_model=cases.CLASSIC_WALL)
    assert_held(s)
    deviation = np.abs(steady(s) / CONTACT.mu_wall - 1)
    assert deviation.max() > 0.05, (
        f"the classic 'wall/gran {cases.CLASSIC_WALL}' ({backend}) now holds |Ft|/Fn = mu_wall "
        f"within {deviation.max():.2%} after {TRANSIENT} tau: LAMMPS changed (installed version "
        f"{engine.import_lammps().__version__}, granwall pins {engine.PINNED_LAMMPS}). Its "
        "wall friction was wrong on 22 Jul 2025, the reason granwall.deck.styles.wall_model renders "
        "the 'granular' wall model; revisit that choice and this canary."
    )


# ---- 2. the flat wall: Ft = mu_wall Fn under a sliding plane --------------------------------


@pytest.mark.parametrize("velocity", [WALL_SPEED, -WALL_SPEED], ids=["plus_x", "minus_x"])
def test_sliding_plane_holds_mu_wall(tmp_path, velocity):
    s = cases.slide_on_plane(tmp_path / "plane.log", CONTACT, velocity)
    assert_held(s)
    assert np.allclose(s.fn[s.time > SETTLED], 10.0, rtol=0.01), "normal force is not weight + 9 mg"
    ratio = steady(s)
    assert np.all(np.abs(ratio / CONTACT.mu_wall - 1) < 0.01), (
        f"plane sliding at {velocity}: Ft/Fn spans {ratio.min():.5f} ... {ratio.max():.5f}"
    )
    assert np.all(np.sign(s.ft[s.time > TRANSIENT]) == np.sign(velocity))


# ---- 3. restitution and contact time of the normal spring-dashpot ----------------------------

# Gaps (d) put the first overlapping step at different phases of a time step: the measured
# restitution moves by ~0.005 with that phase at dt = 1e-4 (about 50 steps per contact).
GAPS = [0.0123, 0.01025, 0.01075]


def check_collision(hit: cases.Collision, times: physics.ContactTimes, label: str) -> None:
    dt = cases.TIMESTEP
    assert abs(hit.restitution - times.restitution) < 0.005, (
        f"{label}: restitution {hit.restitution:.5f}, physics.hooke_times gives {times.restitution:.5f}"
    )
    assert abs(hit.steps_in_contact * dt / times.contact_time - 1) < 0.02, (
        f"{label}: {hit.steps_in_contact} steps in contact = {hit.steps_in_contact * dt:.5g} tau, "
        f"formula t_c = {times.contact_time:.5g} tau"
    )
    assert abs(hit.duration / times.contact_time - 1) < 0.02, (
        f"{label}: contact lasted {hit.duration:.5g} tau, formula t_c = {times.contact_time:.5g} tau"
    )


@pytest.mark.parametrize("gap", GAPS)
def test_head_on_pair_collision(tmp_path, gap):
    hit = cases.head_on_pair(tmp_path / "pair.log", CONTACT, speed=1.0, gap=gap)
    m = 1.0
    formula = math.pi / math.sqrt(2 * CONTACT.kn / m - CONTACT.gamma_n**2 / 4)
    times = physics.hooke_times(CONTACT.kn, CONTACT.gamma_n, m / 2, "particle-particle")
    assert math.isclose(times.contact_time, formula, rel_tol=1e-12)
    assert abs(hit.restitution - 0.88) <= 0.01, f"pair restitution {hit.restitution:.5f}, paper 0.88"
    check_collision(hit, times, "pair")


@pytest.mark.parametrize("gap", [g / 2 for g in GAPS])
def test_bounce_on_flat_wall(tmp_path, gap):
    hit = cases.bounce_on_plane(tmp_path / "bounce.log", CONTACT, speed=1.0, gap=gap)
    times = physics.hooke_times(CONTACT.kn, CONTACT.gamma_n, 1.0, "particle-wall")
    check_collision(hit, times, "wall")


# ---- 4. frictionless contacts ----------------------------------------------------------------


def test_frictionless_pair_has_no_tangential_force(tmp_path):
    frictionless = Contact(mu=0.0)
    assert styles.pair_style(frictionless).startswith("gran/hooke ")
    graze = cases.graze_pair(tmp_path / "mu0.log", frictionless)
    assert graze.fn.size > 50 and graze.fn.max() > 100.0, "the spheres did not press on each other"
    assert graze.ft_force.max() < 1e-9, f"tangential force {graze.ft_force.max():.3g} mg with mu = 0"
    assert np.nanmax(graze.ft_local) < 1e-9, "compute pair/local reports a tangential force with mu = 0"

    # positive control: the default frictional pair style slides at Ft = mu Fn in the same graze
    rough = cases.graze_pair(tmp_path / "mu05.log", CONTACT)
    sliding = rough.fn > 100.0
    assert np.allclose(rough.ft_force[sliding] / rough.fn[sliding], CONTACT.mu, rtol=0.01)
    assert np.allclose(rough.ft_local[sliding], rough.ft_force[sliding], rtol=1e-6)


def test_frictionless_wall_has_no_tangential_force(tmp_path):
    frictionless = Contact(mu_wall=0.0)
    assert "linear_nohistory 0 0" in styles.wall_model(frictionless)
    s = cases.slide_on_side_wall(tmp_path / "wall_mu0.log", frictionless, "region", WALL_SPEED)
    assert s.in_contact.all() and np.allclose(s.fn[s.time > SETTLED], 10.0, rtol=0.01)
    assert np.abs(s.ft).max() < 1e-9, f"wall friction {np.abs(s.ft).max():.3g} mg with mu_wall = 0"
