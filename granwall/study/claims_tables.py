"""The committed analysis tables of every campaign under a results folder, as one set
(results/<campaign>/runs.csv, heights.csv, fits.csv, zeta_summary.csv, zeta_hist.csv, dz_stats.csv,
dz_map.csv, validity.csv, provenance.csv, and the report's 'fronts' table from report.md), with each
run's state: wall velocity (d/tau), travel (d), stop_time (tau), radius (d), time step (tau), seed.

A run that two campaigns share (the same folder name: the same identity) is read once, from the first
campaign in name order.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

TABLES = ("runs", "heights", "fits", "zeta_summary", "zeta_hist", "dz_stats", "dz_map", "validity", "provenance")
#: The paper's tangential spring, kt = 2/7 kn (kn = 2e5 mg/d); gamma_t = 0.
PAPER_KT_OVER_KN = 2.0 / 7.0


def last_value(frame: pd.DataFrame, column: str) -> float:
    """The last row's ``column`` as a float (nan where absent)."""
    return (float(frame[column].iloc[-1]) if len(frame) and column in frame and pd.notna(frame[column].iloc[-1])
            else math.nan)


def stage_label(stage: str) -> str:
    """The stage whose end a state reads: the movement's series belong to move_wall."""
    return "move_wall" if stage == "series" else stage


def _read(path: Path) -> pd.DataFrame:
    try:
        return pd.read_csv(path) if path.exists() and path.stat().st_size > 1 else pd.DataFrame()
    except pd.errors.EmptyDataError:
        return pd.DataFrame()


def report_table(report: Path, name: str) -> pd.DataFrame:
    """The markdown table ``name`` of a report.md ("Table 'name': ..." then a | table |), as text cells."""
    if not report.exists():
        return pd.DataFrame()
    lines = report.read_text().splitlines()
    start = next((i for i, line in enumerate(lines) if line.startswith(f"Table '{name}'")), None)
    if start is None:
        return pd.DataFrame()
    rows = []
    for line in lines[start + 1:]:
        if line.startswith("|"):
            rows.append([cell.strip() for cell in line.strip("|").split("|")])
        elif rows or line.strip():      # the table follows its header line, or there is none
            break
    return pd.DataFrame(rows[2:], columns=rows[0]) if len(rows) > 2 else pd.DataFrame()


def contact_key(prov: dict, layered: bool = False) -> str:
    """'hooke' for the paper's contacts (Hookean, kt = 2/7 kn, gamma_t = 0, one continuous pour), else
    the model with what differs. ``layered``: poured in layers (fill.layers; provenance.csv does not
    record it, so the caller tells it from the run names)."""
    model = str(prov.get("contact_model", "hooke"))
    extra = []
    if not math.isclose(float(prov.get("kt", 0)) / float(prov.get("kn", 1)), PAPER_KT_OVER_KN, rel_tol=1e-6):
        extra.append(f"kt={prov.get('kt'):g}")
    if float(prov.get("gamma_t", 0) or 0):
        extra.append(f"gamma_t={prov.get('gamma_t'):g}")
    if layered or "layer" in str(prov.get("protocol", "")):
        extra.append("layered")
    return " ".join([model] + extra)


@dataclass
class Tables:
    frames: dict[str, pd.DataFrame]
    meta: pd.DataFrame               # one row per run, indexed by run name
    fronts: pd.DataFrame

    def __post_init__(self):
        self._by_run = {name: {run: rows for run, rows in frame.groupby("run", sort=False)} if len(frame) else {}
                        for name, frame in self.frames.items()}

    def of(self, table: str, run: str) -> pd.DataFrame:
        """Every row of ``table`` for ``run``."""
        return self._by_run.get(table, {}).get(run, pd.DataFrame())

    @classmethod
    def load(cls, root: Path) -> "Tables":
        """Every campaign folder under ``root`` that has a runs.csv, named by its folder."""
        return cls.load_folders([(p.name, p) for p in sorted(Path(root).iterdir()) if (p / "runs.csv").exists()])

    @classmethod
    def load_folders(cls, folders: list[tuple[str, Path]]) -> "Tables":
        """The analysis folders ``folders`` = [(campaign name, folder)], in that order (a run two share
        is read from the first)."""
        frames: dict[str, list[pd.DataFrame]] = {name: [] for name in TABLES}
        fronts, seen = [], set()
        for campaign, folder in folders:
            runs = _read(folder / "runs.csv")
            new = set(runs["run"]) - seen if len(runs) else set()
            seen |= new
            for name in TABLES:
                frame = _read(folder / f"{name}.csv")
                if len(frame) and "run" in frame:
                    frames[name].append(frame[frame["run"].isin(new)].assign(campaign=campaign))
            table = report_table(folder / "report.md", "fronts")
            if len(table):
                fronts.append(table[table["run"].isin(new)])
        joined = {k: pd.concat(v, ignore_index=True) if v else pd.DataFrame() for k, v in frames.items()}
        return cls(joined, _meta(joined), pd.concat(fronts, ignore_index=True) if fronts else pd.DataFrame())

    def stage(self, table: str, run: str, label: str, **where) -> pd.DataFrame:
        """Rows of ``table`` for ``run`` at the end of stage ``label`` (and the columns in ``where``)."""
        frame = self.of(table, run)
        if not len(frame):
            return frame
        sel = pd.Series(True, index=frame.index)
        if "label" in frame and table != "runs":
            sel &= frame["label"] == label
        if "source" in frame:
            sel &= frame["source"] == "stage"
        for column, value in where.items():
            if value:
                sel &= frame[column] == value
        return frame[sel]

    def series(self, table: str, run: str) -> pd.DataFrame:
        frame = self.of(table, run)
        if not len(frame) or "source" not in frame:
            return pd.DataFrame()
        return frame[frame["source"] == "series"].sort_values("travel")

    def flags(self, run: str, label: str) -> str:
        """The validity table's flags of ``run`` at the end of ``label`` ('' when none)."""
        v = self.of("validity", run)
        if not len(v):
            return ""
        sel = v[v["label"] == label]
        return "" if not len(sel) or not sel["n_flags"].iloc[-1] else str(sel["flags"].iloc[-1])


def _meta(frames: dict[str, pd.DataFrame]) -> pd.DataFrame:
    runs, prov = frames["runs"], frames["provenance"]
    if not len(runs):
        return pd.DataFrame()
    prov = prov.set_index("run").to_dict("index") if len(prov) else {}
    layered = set(runs.loc[runs["run"].str.contains("layers"), "packing"]) | set(runs.loc[runs["run"].str.contains("layers"), "run"])
    rows = []
    for r in runs.itertuples(index=False):
        p = prov.get(r.run, {})
        rows.append(dict(run=r.run, campaign=r.campaign, kind=r.kind, packing=r.packing,
                         wall_velocity=r.wall_velocity, travel=r.travel,
                         stop_time=0.0 if pd.isna(r.stop_time) else r.stop_time,
                         radius=p.get("radius", math.nan), particles=p.get("particles", math.nan),
                         base_thickness=p.get("base_thickness", 0.0),
                         timestep=p.get("timestep", math.nan), seed=p.get("seed"), density=p.get("density", 6 / math.pi),
                         contact=contact_key(p, r.run in layered), protocol=re.sub(r"\s+", " ", str(p.get("protocol", ""))),
                         wall_seconds=p.get("wall_seconds", math.nan)))
    return pd.DataFrame(rows).set_index("run", drop=False)
