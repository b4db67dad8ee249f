"""LAMMPS style arguments for the contact model: pair style, wall model, their descriptions.

Pair contacts use the classic ``gran/*`` styles the paper's model is (Silbert et al. 2001).
Wall contacts use the ``granular`` wall model: on LAMMPS 22 Jul 2025 the classic
``hooke/history`` wall never holds Ft = mu_w Fn on a sliding wall, the granular one does
(tests/test_contact_physics.py proves it).
"""

from __future__ import annotations

from granwall.model.schema import Contact


def g(x: float) -> str:
    """A number as LAMMPS reads it, without losing precision."""
    return f"{float(x):.10g}"


def pair_style(c: Contact) -> str:
    """``pair_style`` arguments: kn kt gamma_n gamma_t mu dampflag."""
    dampflag = 1 if c.gamma_t > 0 else 0
    args = f"{g(c.kn)} {g(c.kt_value)} {g(c.gamma_n)} {g(c.gamma_t)} {g(c.mu)} {dampflag}"
    if c.model == "hertz":
        return f"gran/hertz/history {args}"
    # frictionless grains need no tangential history: plain gran/hooke
    return f"gran/hooke/history {args}" if c.has_friction else f"gran/hooke {args}"


def pair_description(c: Contact) -> str:
    law = "Hertzian" if c.model == "hertz" else "Hookean"
    friction = f"Coulomb friction mu = {g(c.mu)}" if c.has_friction else "frictionless (no tangential history)"
    return f"{law} spring-dashpot, {friction}"


def wall_model(c: Contact) -> str:
    """``granular`` wall model arguments, matched to the pair law and mu_wall."""
    ratio = c.gamma_t / c.gamma_n if c.gamma_n > 0 else 0.0
    if c.model == "hertz":
        normal = f"hertz {g(c.kn)} {g(c.gamma_n)} damping viscoelastic"
        tangential = f"mindlin {g(c.kt_value)} {g(ratio)} {g(c.mu_wall)}"
    else:
        normal = f"hooke {g(c.kn)} {g(c.gamma_n)} damping mass_velocity"
        tangential = f"linear_history {g(c.kt_value)} {g(ratio)} {g(c.mu_wall)}"
    if not c.wall_has_friction:
        tangential = "linear_nohistory 0 0"
    return f"granular {normal} tangential {tangential}"


def wall_description(c: Contact) -> str:
    law = "Hertzian" if c.model == "hertz" else "Hookean"
    friction = f"mu_wall = {g(c.mu_wall)} with history" if c.wall_has_friction else "frictionless"
    return f"granular {law}, {friction}"
