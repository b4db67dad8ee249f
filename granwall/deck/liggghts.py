"""LIGGGHTS decks: the same scene, protocol and observations as granwall's LAMMPS decks,
rendered from templates/liggghts/ for LIGGGHTS 3.8 (an engine switch: ``scene.engine``).

LIGGGHTS' granular contact laws take their constants from ``fix property/global`` tables per
pair of *material types*: type 1 are the mobile grains, type 2 the frozen base grains and type 3
the walls (primitive walls name their material with ``type 3``), so mu_wall sits in the (1, 3)
entry of coefficientFriction and mu everywhere else. ``hooke/stiffness`` with
``absolute_damping off`` (its default) multiplies gamma_n by the effective mass, which is the
paper's (and LAMMPS' gran/hooke/history's) normal damping; tests/test_liggghts.py measures it.

What LIGGGHTS 3.8 lacks (it is built on a 2013 LAMMPS) and what the decks do instead:
no ``fix halt`` (quiescence is checked between short runs in a loop), no ``compute chunk/atom``
(slab profiles are ``compute reduce`` sums of per-slab masked atom variables, written by the same
``fix ave/time mode vector`` in the same format), no ``$(expr:format)``, ``ternary()``,
``quit N`` or ``extract_setting``, no ``wall/gran/region`` (the side wall is the ``zcylinder``
primitive with ``shear z v_s``), no ``fix pour`` (``insert/rate/region``) and no
``create_atoms random ... overlap`` (only the lattice base). docs/engines.md lists them all.
"""

from __future__ import annotations

from dataclasses import replace

from granwall import __version__
from granwall.model.schema import Contact, Scene

#: material types: mobile grains, frozen base grains, walls
GRAIN, BASE, WALL = 1, 2, 3
N_TYPES = 3


def g(x: float) -> str:
    """A number as LIGGGHTS reads it, without losing precision."""
    return f"{float(x):.10g}"


def _table(name: str, value_of) -> str:
    """``fix property/global`` line of a per-type-pair table (3 x 3, row-major)."""
    values = " ".join(g(value_of(i, j)) for i in range(1, N_TYPES + 1) for j in range(1, N_TYPES + 1))
    return f"fix             {name} all property/global {name} peratomtypepair {N_TYPES} {values}"


def material_commands(c: Contact) -> list[str]:
    """The contact constants as LIGGGHTS tables: kn, kt (mg/d), gamma_n, gamma_t (1/tau),
    coefficientFriction (mu between grains, mu_wall against type 3)."""
    def friction(i, j):
        return c.mu_wall if WALL in (i, j) else c.mu
    return [
        _table("kn", lambda i, j: c.kn),
        _table("kt", lambda i, j: c.kt_value),
        _table("gamman", lambda i, j: c.gamma_n),
        _table("gammat", lambda i, j: c.gamma_t),
        _table("coefficientFriction", friction),
    ]


def contact_model(c: Contact) -> str:
    """The ``model ... tangential ...`` words shared by pair_style gran and fix wall/gran."""
    return "model hooke/stiffness tangential history"


def model_keywords(c: Contact) -> str:
    """Model keywords, last on the line: tangential damping only when gamma_t > 0."""
    return f"tangential_damping {'on' if c.gamma_t > 0 else 'off'}"


def pair_style(c: Contact) -> str:
    return f"gran {contact_model(c)} {model_keywords(c)}"


def wall_fix(fix_id: str, group: str, c: Contact, primitive: str, shear: tuple[str, float] | None = None) -> str:
    """``fix wall/gran`` on a primitive wall of material type 3 that stores its force on each
    grain (f_force_<fix_id>[1..3], mg). ``primitive``: e.g. ``zplane 0.0``, ``zcylinder 3 0 0``."""
    moving = f" shear {shear[0]} {g(shear[1])}" if shear else ""
    return (f"fix             {fix_id} {group} wall/gran {contact_model(c)} primitive type {WALL} {primitive}"
            f"{moving} store_force yes {model_keywords(c)}")


def description(c: Contact) -> str:
    friction = f"Coulomb friction mu = {g(c.mu)}, mu_wall = {g(c.mu_wall)}"
    return f"Hookean spring-dashpot (LIGGGHTS hooke/stiffness, tangential history), {friction}"
