"""The simulation engines granwall runs decks on, one module each, found through :data:`REGISTRY`.

Adding one is: its row in ``granwall.model.engines.ENGINES`` (what it supports), its deck
renderer in ``granwall.deck`` (one module, one line in ``deck.render.RENDERERS``) with its
template tree, one module here with an :class:`~granwall.execute.engines.base.Engine` subclass
and its ``ENGINE`` instance, one line in :data:`REGISTRY`, and its tests.
"""

from __future__ import annotations

from granwall.execute.engines import lammps, liggghts
from granwall.execute.engines.base import Engine

#: name (a scene's ``engine``) -> the engine that runs its decks.
REGISTRY: dict[str, Engine] = {e.name: e for e in (lammps.ENGINE, liggghts.ENGINE)}


def get(name: str) -> Engine:
    """The engine a scene names (the scene's validation has already refused any other)."""
    return REGISTRY[name]
