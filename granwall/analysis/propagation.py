"""How a moving wall's effect travels up the pile (Landry & Grest, Sec. III, Fig. 3: "the change
propagates from the bottom of the pile up", for the drop and for the later rise).

For each band of height the band's mean sigma_zz is followed through the movement's series of
time-averaged profiles. The drop front is the wall travel at which it has gone half-way from the
original packing's value down to its smallest value during the movement; the rise front, the
travel after that minimum at which it has come half-way back up to its value at the end of the
movement. A band whose stress comes back by less than MIN_RISE of its drop has no rise front.
Lengths d, stresses mg/d^2.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

#: Band height (d) and the spacing of band starts (d): 5-15, 25-35, 45-55, ... above z = 0.
BAND, SPACING, FIRST = 10.0, 20.0, 5.0
#: Bands end below this share of the pile height (the top's stress is ~0 and noisy).
TOP_SHARE = 0.9
#: A rise smaller than this share of the drop is not a rise.
MIN_RISE = 0.1
#: Profiles in the running median through which the minimum and the rise are found (a single
#: profile's dip is not the minimum).
SMOOTH = 5


def bands(pile_height: float) -> list[tuple[float, float]]:
    """(z_lo, z_hi) of every band below TOP_SHARE of the pile height (d)."""
    out, lo = [], FIRST
    while math.isfinite(pile_height) and lo + BAND <= TOP_SHARE * pile_height:
        out.append((lo, lo + BAND))
        lo += SPACING
    return out


def band_mean(profile: pd.DataFrame, lo: float, hi: float) -> float:
    """Mean sigma_zz (mg/d^2) of the slabs whose centre lies in [lo, hi) d."""
    sel = profile["sigma_zz"][(profile["z"] >= lo) & (profile["z"] < hi)]
    return float(sel.mean()) if len(sel) else math.nan


def half_way(travel: np.ndarray, sigma: np.ndarray, target: float, falling: bool) -> float:
    """Travel (d) at which sigma first reaches target, going down (falling) or up, interpolated
    linearly between the profiles around the crossing; NaN if it never does."""
    hit = sigma <= target if falling else sigma >= target
    if not hit.any():
        return math.nan
    k = int(np.argmax(hit))
    if k == 0 or sigma[k] == sigma[k - 1]:
        return float(travel[k])
    share = (target - sigma[k - 1]) / (sigma[k] - sigma[k - 1])
    return float(travel[k - 1] + share * (travel[k] - travel[k - 1]))


def band_front(travel: np.ndarray, sigma: np.ndarray, original: float) -> dict:
    """The drop and rise fronts (d of wall travel) of one band's sigma_zz series (mg/d^2); the
    original value stands at zero travel before the series' first profile. The minimum, the end
    value and the rise are read from the running median of SMOOTH profiles, the drop from the
    profiles themselves."""
    smooth = pd.Series(sigma).rolling(SMOOTH, center=True, min_periods=1).median().to_numpy()
    k = int(np.nanargmin(smooth))
    low, end = float(smooth[k]), float(smooth[-1])
    before = (np.r_[0.0, travel[: k + 1]], np.r_[original, sigma[: k + 1]])
    row = dict(sigma_orig=original, sigma_min=low, travel_at_min=float(travel[k]), sigma_end=end,
               travel_half_drop=half_way(*before, original - (original - low) / 2, True),
               travel_half_rise=math.nan)
    if end - low > MIN_RISE * (original - low):
        row["travel_half_rise"] = half_way(travel[k:], smooth[k:], low + (end - low) / 2, False)
    return row


def fronts(series: pd.DataFrame, original: pd.DataFrame, pile_height: float) -> list[dict]:
    """One row per band: its z range (d) and fronts, from a run's series profiles (columns block,
    travel, z, sigma_zz) and its original packing's profile (z, sigma_zz)."""
    if not len(series):
        return []
    blocks = series.groupby("block", sort=True)
    travel = blocks["travel"].first().to_numpy(float)
    rows = []
    for lo, hi in bands(pile_height):
        sel = series[(series["z"] >= lo) & (series["z"] < hi)]
        sigma = sel.groupby("block", sort=True)["sigma_zz"].mean().reindex(blocks.groups.keys()).to_numpy(float)
        if np.isfinite(sigma).any():
            rows.append(dict(z_lo=lo, z_hi=hi) | band_front(travel, sigma, band_mean(original, lo, hi)))
    return rows
