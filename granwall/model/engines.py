"""What each simulation engine supports, as data: the table that validation, rendering and the
report read (``ENGINES``).

An engine's code lives in its own modules (``granwall.execute.engines.<name>``: version, command
line, environment; ``granwall.deck``: its deck renderer and what its outputs call things); what
a scene may ask of it is written here, once, where the lowest layer that needs it (the scene's
validation, ``model.schema._check_engine``) can read it. A scene that asks for something its
engine refuses stops with one line naming the field, the value and why (``Refusal.why``).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Refusal:
    """A choice of the scene the engine cannot render: ``choice`` (the key
    ``model.schema.engine_choices`` gives it, e.g. ``contact.model = 'hertz'``), and why not."""

    choice: str
    why: str


@dataclass(frozen=True)
class EngineSpec:
    """One engine's entry in the table.

    ``name``: the scene's ``engine`` value; ``label``: how reports name it ("LAMMPS");
    ``version_key``: the key of its version in a manifest's ``versions``; ``dated_versions``: its
    versions are release dates (YYYYMMDD, "22 Jul 2025" in a report); ``template``: its deck's
    top template under templates/; ``refusals``: what it cannot do, in the order they are checked;
    ``wall_stop``: it can decelerate the side wall (move_wall.stop_time > 0, on a region wall);
    ``max_profile_slabs``: most slabs of one profile (None: granwall's general limit only).
    """

    name: str
    label: str
    description: str
    version_key: str
    template: str
    dated_versions: bool = False
    refusals: tuple[Refusal, ...] = ()
    wall_stop: bool = True
    max_profile_slabs: int | None = None

    def refusal(self, choices: set[str]) -> Refusal | None:
        """The first of ``refusals`` whose choice is among ``choices`` (what a scene asks), else None."""
        return next((r for r in self.refusals if r.choice in choices), None)


LAMMPS = EngineSpec(
    name="lammps", label="LAMMPS", description="granwall's pinned LAMMPS", version_key="lammps",
    template="deck.lmp.j2", dated_versions=True,
)

LIGGGHTS = EngineSpec(
    name="liggghts", label="LIGGGHTS", description="LIGGGHTS 3.8, templates/liggghts/; docs/engines.md",
    version_key="liggghts", template="liggghts/deck.lig.j2", wall_stop=False,
    max_profile_slabs=2000,  # one atom variable per slab and quantity
    refusals=(
        Refusal("contact.model = 'hertz'", "granwall's LIGGGHTS decks render Hookean contacts only "
                "(hooke/stiffness); LIGGGHTS' hertz/stiffness is parametrised differently; use 'hooke'"),
        Refusal("container.wall_backend = 'region'", "LIGGGHTS has no wall/gran/region; its side wall is the "
                "zcylinder primitive: use 'auto' or 'zcylinder'"),
        Refusal("base.layout = 'random'", "LIGGGHTS' create_atoms random has no overlap check; use the "
                "'lattice' base"),
        Refusal("fill.layers > 1", "the LIGGGHTS deck pours in one continuous rain; use layers = 1"),
        Refusal("protocol rattlers = 'quench'", "the LIGGGHTS deck offers 'exclude' and 'report' only"),
        Refusal("protocol move_wall.mu_wall", "the LIGGGHTS deck has one wall friction (contact.mu_wall); use that"),
    ),
)

#: name -> what the engine supports; the scene's ``engine`` choices, in this order (the first is the default).
ENGINES: dict[str, EngineSpec] = {e.name: e for e in (LAMMPS, LIGGGHTS)}
