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

from granwall import __version__
from granwall.model.engines import LIGGGHTS
from granwall.model.physics import grain_volume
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


# ---- the deck ---------------------------------------------------------------------------

#: Dump columns of the pairs dump (compute pair/gran/local id force_normal force_tangential):
#: LIGGGHTS names them c_pair_contacts[1..15]; what they are (pos, id, force_normal, force_tangential).
PAIR_COLUMN_NAMES = ["x1", "y1", "z1", "x2", "y2", "z2", "id1", "id2", "periodic",
                     "fnx", "fny", "fnz", "ftx", "fty", "ftz"]
PAIR_DUMP_COLUMNS = {f"c_pair_contacts[{i + 1}]": name for i, name in enumerate(PAIR_COLUMN_NAMES)}

def _is_prime(n: int) -> bool:
    return n > 1 and all(n % k for k in range(2, int(n**0.5) + 1))


def prime_seeds(seed: int, count: int = 3) -> list[int]:
    """LIGGGHTS wants prime seeds above 10,000: the first ``count`` primes from 10,007 + seed."""
    out, n = [], 10_007 + seed
    while len(out) < count:
        if _is_prime(n):
            out.append(n)
        n += 1
    return out


def pour_context(scene: Scene, geo: dict) -> dict:
    """insert/rate/region settings equal to LAMMPS' fix pour: each insertion fills the region to
    ``volume_fraction`` and the next comes when a grain entering at the top has fallen through it."""
    import math

    fill = scene.fill
    height = geo["pour_hi"] - geo["pour_lo"]
    v0 = fill.entry_speed
    fall = -v0 + math.sqrt(v0 * v0 + 2.0 * height)  # tau, g = 1
    every = steps(fall, scene.timestep)
    volume = math.pi * geo["pour_radius"] ** 2 * height
    per = max(1, int(fill.volume_fraction * volume / grain_volume(scene.particles.diameter)))
    return {"every": every, "per_insertion": per, "rate": per / (every * scene.timestep),
            "seeds": prime_seeds(scene.seed)}


def steps(time: float, dt: float) -> int:
    """Number of steps (at least 1) covering ``time`` (tau) at step ``dt`` (tau), as the LAMMPS deck counts."""
    return max(1, int(round(time / dt)))


def render(scene: Scene, run: dict, deck: dict, geo: dict, environment) -> str:
    """The text of the LIGGGHTS deck of ``scene`` whose header (file name, title, stage plans,
    restart, intervals) is ``deck``.

    granwall.deck.render.render_deck calls it with the header, the geometry and the Jinja
    environment it made for the LAMMPS deck (so this module does not import it back)."""
    plans = deck["stages"]
    first = plans[0]
    moving = first.kind == "move_wall" and first.resume and not first.skip_run
    c, radius = scene.contact, scene.container.radius
    side = f"zcylinder {g(radius)} 0. 0."

    def moving_wall(velocity: float) -> str:
        return wall_fix("side_wall_gran", "mobile", c, side, ("z", velocity))

    walls = {"floor": wall_fix("floor", "mobile", c, "zplane 0.0"),
             "side_wall": wall_fix("side_wall_gran", "mobile", c, side), "moving": moving_wall}
    context = dict(
        version=__version__, deck=deck, run=run, scene=scene, obs=scene.observe, geo=geo,
        walls=walls | {"initial": moving_wall(first.spec.wall_velocity) if moving else walls["side_wall"]},
        contact={"pair_style": pair_style(c), "materials": material_commands(c), "description": description(c)},
        times=scene.contact_times(), profile_values="c_slab_count c_slab_szz c_slab_wall_fz",
        prof={"slabs": slab_count(scene)} if scene.observe.profiles else {},
        pour=pour_context(scene, geo) if deck["kind"] == "packing" and not first.resume else {},
    )
    return environment.get_template(LIGGGHTS.template).render(**context)


def slab_count(scene: Scene) -> int:
    """Slabs of a profile: z = 0 ... profile_top (granwall.deck.render.geometry) cut every slab d."""
    import math

    slab = scene.observe.profiles.slab
    top = slab * math.ceil((scene.fill.height + scene.particles.diameter) / slab)
    return int(round(top / slab))


# ---- reading what a LIGGGHTS deck writes -----------------------------------------------------

#: The thermo_style of a LIGGGHTS deck (templates/liggghts/fragments/thermo.j2), the rattler
#: columns only with a quiescence stage. LIGGGHTS heads a variable's column with its name cut to
#: 8 characters and without ``v_`` ("base_loa" for v_base_load); ``thermo_names`` undoes that.
THERMO_KEYWORDS = ["step", "time", "v_n_mobile", "v_ke_pp", "v_z_max", "v_base_load", "v_floor_load",
                   "v_floor_contacts", "v_under_base", "v_wall_fz", "v_wall_contacts"]
RATTLER_KEYWORDS = ["v_n_rattlers", "v_ke_pp_rest", "v_ke_max"]


def thermo_names(header: list[str]) -> list[str]:
    """The LAMMPS names (v_ke_pp, ...) of a LIGGGHTS thermo header's words; others unchanged."""
    known = {k[2:][:8]: k for k in THERMO_KEYWORDS + RATTLER_KEYWORDS if k.startswith("v_")}
    return [known.get(w, w) for w in header]


def pairs_frame(frame):
    """A LIGGGHTS pairs dump (compute pair/gran/local pos id force_normal force_tangential, as
    read by granwall.analysis.readers' dump reader) as the LAMMPS deck's columns: id1 id2,
    fn (mg, > 0 repulsive: the normal force on grain 1 along x1 - x2), ftx fty ftz, ft (mg)."""
    import numpy as np
    import pandas as pd

    col = {name: frame[key].to_numpy(float) for key, name in PAIR_DUMP_COLUMNS.items()}
    fn_vec = np.column_stack([col["fnx"], col["fny"], col["fnz"]])
    branch = np.column_stack([col["x1"] - col["x2"], col["y1"] - col["y2"], col["z1"] - col["z2"]])
    sign = np.where(np.einsum("ij,ij->i", fn_vec, branch) >= 0, 1.0, -1.0)
    ft = np.column_stack([col["ftx"], col["fty"], col["ftz"]])
    return pd.DataFrame({"id1": col["id1"].astype(np.int64), "id2": col["id2"].astype(np.int64),
                         "fn": sign * np.linalg.norm(fn_vec, axis=1), "ftx": ft[:, 0], "fty": ft[:, 1],
                         "ftz": ft[:, 2], "ft": np.linalg.norm(ft, axis=1)})
