"""Per-state observables in one shape (base.Observable) and their registry.

To add one: a module here with an Observable subclass (what it reads, its tables and columns, what it
computes per state) and a line in REGISTRY; the collector (analysis.collect), the table writers and the
report's column docs (report.columns) find it here.
"""

from granwall.analysis.observe.base import Observable, State  # noqa: F401 - the shape, re-exported
from granwall.analysis.observe.coordination import Coordination
from granwall.analysis.observe.mobilisation import WallMobilisation
from granwall.analysis.observe.zeta import Zeta

#: Every per-state observable, in the order their tables are written.
REGISTRY: tuple[type[Observable], ...] = (Zeta, Coordination, WallMobilisation)


def tables() -> dict[str, str]:
    """Table -> what one row is, of every registered observable."""
    return {name: line for o in REGISTRY for name, line in o.tables.items()}


def columns() -> dict[tuple[str, str], tuple[str, str]]:
    """(table, column) -> (unit, meaning) of every registered observable's tables."""
    return {k: v for o in REGISTRY for k, v in o.columns.items()}
