"""Drop and rise fronts (granwall.analysis.propagation) on profiles with known fronts."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from granwall.analysis import propagation

ORIGINAL, LOW, END = 30.0, 8.0, 12.0  # mg/d^2


def piecewise(t: np.ndarray, drop: float, rise: float) -> np.ndarray:
    """sigma_zz: linear from ORIGINAL at t = 0 to LOW at 2 drop, LOW until rise - 0.5, linear to END at rise + 0.5."""
    down = ORIGINAL + (LOW - ORIGINAL) * np.clip(t / (2 * drop), 0, 1)
    up = (END - LOW) * np.clip((t - (rise - 0.5)) / 1.0, 0, 1)
    return down + up


def profiles(drops: list[float], rises: list[float], travel: np.ndarray) -> pd.DataFrame:
    """Series profiles, slabs 1 d thick from z = 0.5 to 99.5 d; band k of propagation.bands has the kth fronts."""
    rows = []
    for block, t in enumerate(travel):
        for z in np.arange(0.5, 100.0, 1.0):
            k = min(int((z - propagation.FIRST) // propagation.SPACING), len(drops) - 1) if z >= 5 else 0
            rows.append(dict(block=block, travel=t, z=z, sigma_zz=float(piecewise(np.array([t]), drops[k], rises[k])[0])))
    return pd.DataFrame(rows)


def test_fronts_are_found_where_the_stress_is_half_way():
    drops, rises = [0.015, 0.05, 0.1, 0.2], [1.5, 2.0, 2.5, 3.0]
    travel = np.arange(1, 501) * 0.01  # 0.01 ... 5 d
    original = pd.DataFrame({"z": np.arange(0.5, 100.0, 1.0), "sigma_zz": ORIGINAL})
    rows = propagation.fronts(profiles(drops, rises, travel), original, pile_height=85.0)
    assert [(r["z_lo"], r["z_hi"]) for r in rows] == [(5, 15), (25, 35), (45, 55), (65, 75)]
    for r, drop, rise in zip(rows, drops, rises):
        assert r["sigma_orig"] == ORIGINAL and r["sigma_min"] == pytest.approx(LOW)
        # the first profile is at 0.01 d: a front before it is interpolated from the original at zero travel
        assert r["travel_half_drop"] == pytest.approx(drop, rel=1e-6)
        assert r["travel_half_rise"] == pytest.approx(rise, abs=1e-6)


def test_no_rise_front_without_a_rise_and_a_single_dip_is_not_the_minimum():
    travel = np.arange(1, 101) * 0.01
    sigma = np.full(travel.size, LOW)
    sigma[50] = 1.0  # one profile's dip
    sigma[-1] = LOW + 0.5  # back up by 2 % of the drop: no rise
    row = propagation.band_front(travel, sigma, ORIGINAL)
    assert row["sigma_min"] == LOW and math.isnan(row["travel_half_rise"])
    assert row["travel_half_drop"] == pytest.approx(0.01 * (ORIGINAL - (ORIGINAL + LOW) / 2) / (ORIGINAL - LOW))
