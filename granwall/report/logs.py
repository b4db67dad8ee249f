"""What the report reads from a run's LAMMPS logs itself: how many lines hold each WARNING.

The manifest lists each distinct WARNING line once (execute.monitor); a warning LAMMPS prints on
every run command appears many times in the log, and the report counts them (as ``granwall
status`` does: RunFolder.warning_lines).
"""

from __future__ import annotations

import pandas as pd


def warning_counts(runs: dict, warnings: pd.DataFrame) -> pd.DataFrame:
    """The warnings table (run, warning: each distinct WARNING line a run's manifest lists) with a
    ``count``: how many lines of the run's LAMMPS logs (every try, RunFolder.logs) hold it; at least
    1, since the manifest saw it even where a log is gone."""
    if not len(warnings):
        return pd.DataFrame(columns=["run", "warning", "count"])
    lines = {name: _lines(runs.get(name)) for name in warnings["run"].unique()}
    counts = [max(1, lines[run].count(text)) for run, text in zip(warnings["run"], warnings["warning"])]
    return warnings.assign(count=pd.Series(counts, index=warnings.index, dtype="int64"))


def _lines(run) -> list[str]:
    """Every WARNING line of a run's logs; [] for a run without a folder (a damaged one)."""
    return run.folder.warning_lines() if run is not None and run.folder is not None else []
