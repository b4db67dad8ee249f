"""Seed replicates (granwall.analysis.replicates): runs that differ only in the seed are grouped and
each observable gets its spread; a run that differs in anything else stays out."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from granwall.analysis import replicates
from granwall.model import campaign

RAW = {"name": "rep", "particles": {"count": 500}, "container": {"radius": 4.0},
       "protocol": [{"stage": "fill", "height": 60.0}, {"stage": "settle"}]}


def params(**fields) -> dict:
    return campaign.from_dict(RAW | fields).runs[0].scene.model_dump(mode="json")


def test_runs_differing_only_in_the_seed_are_one_group_with_their_spread():
    p = {"a": params(seed=1), "b": params(seed=2), "c": params(seed=3), "stiff": params(seed=1, contact={"kn": 1e5})}
    runs = pd.DataFrame({"run": ["a", "b", "c", "stiff"], "kind": "packing", "status": "done",
                         "sigma_base": [30.0, 32.0, 34.0, 50.0], "zeta_wall": [0.3, 0.35, math.nan, 0.5],
                         "n_flags": [0, 1, 0, 0]})
    table = replicates.replicates(runs, p).set_index("observable")
    assert replicates.groups(p) == [["a", "b", "c"]]
    sigma = table.loc["sigma_base"]
    assert sigma["group"] == "a (+2 seeds)" and sigma["seeds"] == "1 2 3" and sigma["flagged"] == 1
    assert (sigma["n"], sigma["mean"], sigma["std"], sigma["min"], sigma["max"]) == (3, 32.0, 2.0, 30.0, 34.0)
    assert table.loc["zeta_wall", "n"] == 2 and table.loc["zeta_wall", "std"] == pytest.approx(0.05 / math.sqrt(2))


def test_a_stop_time_at_its_default_does_not_split_a_group():
    """params.json of a run made before stop_time existed lacks it; it is the same state point."""
    raw = RAW | {"protocol": RAW["protocol"] + [{"stage": "move_wall", "wall_velocity": 0.01, "time": 5.0}]}
    old = campaign.from_dict(raw | {"seed": 1}).runs[0].scene.model_dump(mode="json")
    del old["protocol"][2]["stop_time"]
    new = campaign.from_dict(raw | {"seed": 2}).runs[0].scene.model_dump(mode="json")
    assert replicates.groups({"old": old, "new": new}) == [["new", "old"]]
