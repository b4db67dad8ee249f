"""What a simulation engine must provide to granwall's execute layer.

An engine module (``lammps.py``, ``liggghts.py``) holds one :class:`Engine` subclass and its
``ENGINE`` instance; ``granwall.execute.engines.REGISTRY`` lists them. The interface:

* :attr:`Engine.spec`: its row of ``model.engines.ENGINES`` (what it supports: validation,
  the deck template, the report's name for it);
* :meth:`Engine.problem`: why the installed engine cannot run these scenes (None: it can);
* :meth:`Engine.identity_version` and :meth:`Engine.versions`: the version a run's identity
  holds, and what the manifest records of the engine;
* :meth:`Engine.command` and :meth:`Engine.env`: the argv that runs a deck in its folder, and
  the child's environment; :meth:`Engine.check_executable`: refuse a named executable that
  cannot run the deck, before anything runs.

Its deck renderer is one module of ``granwall.deck`` (``deck.render.RENDERERS``, a layer below);
what its outputs call things is read from the files themselves (``deck.liggghts.thermo_names``,
``pairs_frame``).
"""

from __future__ import annotations

from pathlib import Path

from granwall.model.engines import EngineSpec


class Engine:
    """One simulation engine. Subclasses set :attr:`spec` and implement the methods."""

    spec: EngineSpec

    @property
    def name(self) -> str:
        return self.spec.name

    def problem(self, scenes: list) -> str | None:
        """Why the installed engine cannot run ``scenes`` (a campaign's, this engine's), else None."""
        return None

    def identity_version(self) -> str:
        """The engine's version as a run's identity holds it (a change makes finished runs stale)."""
        raise NotImplementedError

    def versions(self, lmp_exe: str | None) -> dict:
        """What the manifest records of the engine (``lmp_exe``: an executable named with --lmp)."""
        raise NotImplementedError

    def command(self, deck: str, mpi: int, omp: int, launcher: str | None, lmp: str | None) -> list[str]:
        """The argv that runs ``deck`` in its folder on ``mpi`` ranks of ``omp`` threads."""
        raise NotImplementedError

    def env(self) -> dict[str, str]:
        """The environment the engine's process runs in."""
        raise NotImplementedError

    def check_executable(self, run: str, lmp: str, deck: Path, env: dict) -> None:
        """RunError when the executable ``lmp`` cannot run ``deck`` (default: nothing is checked)."""
        return None
