"""Seed replicates: runs whose parameters differ only in their seed (the pour's random insertion,
and so the packing), gathered so that each observable of the runs table is shown with its spread
from pour to pour (mean, sample standard deviation, range).

Units: those of the runs table's columns (stresses mg/d^2, lengths d; kappa, zeta, fractions
dimensionless).
"""

from __future__ import annotations

import json
import math

import pandas as pd
from pydantic import ValidationError

from granwall.model.campaign import identity_params
from granwall.model.schema import Scene

#: The runs table's observables given per group of replicates.
OBSERVABLES = ["sigma_base", "pile_height", "packing_fraction", "wall_fraction", "janssen_kappa", "janssen_l",
               "vanel_clement_kappa", "vanel_clement_l", "vanel_clement_a", "zeta_bulk", "zeta_wall", "coulomb_wall",
               "zeta_wall_top"]


def replicate_key(params: dict) -> str:
    """The parameters of a run but its seed, as a canonical JSON text (equal for replicates): as
    its identity counts them (fields added later at their inert defaults left out), or as written
    when they no longer validate."""
    try:
        params = identity_params(Scene.model_validate(params))
    except ValidationError:
        pass
    return json.dumps({k: v for k, v in params.items() if k != "seed"}, sort_keys=True, default=str)


def groups(params: dict[str, dict]) -> list[list[str]]:
    """Run names (with params) that differ only in the seed, in groups of two or more, each in name order."""
    by_key: dict[str, list[str]] = {}
    for name, p in sorted(params.items()):
        by_key.setdefault(replicate_key(p), []).append(name)
    return [names for names in by_key.values() if len(names) > 1]


def spread(values: pd.Series) -> dict:
    """n, mean, sample standard deviation (NaN for one value), min and max of the finite values."""
    v = pd.to_numeric(values, errors="coerce").dropna()
    n = len(v)
    return dict(n=n, mean=float(v.mean()) if n else math.nan, std=float(v.std(ddof=1)) if n > 1 else math.nan,
                min=float(v.min()) if n else math.nan, max=float(v.max()) if n else math.nan)


def replicates(runs: pd.DataFrame, params: dict[str, dict]) -> pd.DataFrame:
    """One row per group of seed replicates and observable of the runs table (its done runs only)."""
    done = runs[runs["status"] == "done"].set_index("run") if len(runs) else runs
    out = []
    for names in groups({n: p for n, p in params.items() if n in done.index}):
        group = done.loc[names]
        label = f"{names[0]} (+{len(names) - 1} seeds)"
        flagged = int((pd.to_numeric(group.get("n_flags", 0), errors="coerce").fillna(0) > 0).sum())
        for column in [c for c in OBSERVABLES if c in group]:
            row = spread(group[column])
            if row["n"]:
                out.append(dict(group=label, kind=group["kind"].iloc[0], seeds=" ".join(str(params[n].get("seed")) for n in names),
                                flagged=flagged, observable=column, **row))
    return pd.DataFrame(out)
