"""The one shape of a per-state observable, after MDAnalysis' ``AnalysisBase`` (prepare, one call
per frame, conclude), with a stage-end state of a run as the frame.

An observable is a class in a module of its own under ``granwall.analysis.observe`` that says

* ``reads``: what of a state it reads ("atoms": the atoms dump, "pairs": the pair-contact dump,
  "profile": the stage-end stress profile of ``observables.stress_profile``);
* ``tables``: the tables it writes, each with one line saying what a row is;
* ``columns``: (table, column) -> (unit, meaning) of every column of those tables that the shared
  columns of ``granwall.report.columns`` (run, label, region, n, count, bin_lo, ...) do not explain;

and computes in ``per_state(state, c)``, adding its rows with ``c.add(table, rows)``. ``prepare`` and
``conclude`` run before the first and after the last state of a run. The registry
(``granwall.analysis.observe.REGISTRY``) lists them: the collector calls them, the table writers
write their tables and the report's column docs read their columns from there.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import pandas as pd

from granwall.analysis.observables import Setup

#: What a state offers an observable to read.
READABLE = frozenset({"atoms", "pairs", "profile"})


@dataclass(frozen=True)
class State:
    """One stage-end state of a run: its run's name, stage label, the scene's Setup, the pile height z0 (d),
    the atoms (ids, types, positions in d, wall contact columns), the pair contacts (None when the state
    has no pairs dump) and the stage-end stress profile (one row per slab)."""

    run: str
    label: str
    setup: Setup
    z0: float
    atoms: pd.DataFrame
    pairs: pd.DataFrame | None
    profile: pd.DataFrame

    @property
    def key(self) -> dict:
        """The columns every row of a per-state table starts with."""
        return {"run": self.run, "label": self.label}


class Observable:
    """Base of every per-state observable (see the module doc)."""

    name: ClassVar[str] = ""
    reads: ClassVar[frozenset] = frozenset()
    tables: ClassVar[dict[str, str]] = {}
    columns: ClassVar[dict[tuple[str, str], tuple[str, str]]] = {}

    def prepare(self, run: str, setup: Setup, c) -> None:
        """Before the first state of run ``run`` (``c``: the collector)."""

    def per_state(self, state: State, c) -> None:
        """Add this observable's rows of ``state`` to the collector ``c`` (``c.add(table, rows)``)."""
        raise NotImplementedError

    def conclude(self, run: str, c) -> None:
        """After the last state of run ``run``."""
