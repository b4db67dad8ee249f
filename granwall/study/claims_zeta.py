"""The claims' observables of the contacts (zeta = Ft / (mu Fn), from zeta_summary and zeta_hist, bins
of 0.04) and of the grains' vertical displacements dz (d, from dz_stats and dz_map, grains starting
at z >= 10 d): each a function (tables, run, stage, *args) -> (value, stderr, table)."""

from __future__ import annotations

import math

import pandas as pd

from granwall.study.claims_tables import Tables, last_value, stage_label

NAN = math.nan
#: The rings of the paper's Figs. 8-9 (d from the wall): the wall ring, the second ring, the centre (r < R/2).
RINGS = {"wall": (-1.0, 0.0), "second": (-2.0, -1.0)}


def _hist(t: Tables, run: str, stage: str, region: str) -> pd.DataFrame:
    h = t.of("zeta_hist", run)
    if not len(h):
        return h
    return h[(h["label"] == stage_label(stage)) & (h["region"] == region)]


def top_bin(h: pd.DataFrame) -> float:
    """P(zeta) in the top bin (0.96-1) over its mean over 0.3-0.9 (> 1: a peak at Coulomb)."""
    plateau = h.loc[(h["bin_lo"] >= 0.3 - 1e-9) & (h["bin_hi"] <= 0.9 + 1e-9), "density"].mean()
    top = h.loc[h["bin_lo"] >= 0.96 - 1e-9, "density"]
    return float(top.iloc[-1] / plateau) if len(top) and plateau > 0 else NAN


def zeta_top_bin(t, run, stage, region):
    return top_bin(_hist(t, run, stage, region)), NAN, "zeta_hist"


def zeta_peak(t, run, stage, region):
    h = _hist(t, run, stage, region)
    if not len(h) or not h["count"].sum():
        return NAN, NAN, "zeta_hist"
    best = h.loc[h["count"].idxmax()]
    return float((best["bin_lo"] + best["bin_hi"]) / 2), float((best["bin_hi"] - best["bin_lo"]) / 2), "zeta_hist"


def zeta_above(t, run, stage, region, cut):
    h = _hist(t, run, stage, region)
    total = h["count"].sum() if len(h) else 0
    return (h.loc[h["bin_lo"] >= cut - 1e-9, "count"].sum() / total if total else NAN), NAN, "zeta_hist"


def _summary(t: Tables, run: str, stage: str, region: str, column: str) -> float:
    return last_value(t.stage("zeta_summary", run, stage_label(stage), region=region), column)


def zeta_n_change(t, run, stage, region):
    return _summary(t, run, "relax", region, "n") / _summary(t, run, "move_wall", region, "n") - 1.0, NAN, "zeta_summary"


def zeta_change(t, run, stage, region, stat):
    if stat == "top_bin":
        a, b = (top_bin(_hist(t, run, s, region)) for s in ("move_wall", "relax"))
        return b / a - 1.0, NAN, "zeta_hist"
    a, b = (_summary(t, run, s, region, stat) for s in ("move_wall", "relax"))
    return b / a - 1.0, NAN, "zeta_summary"


def coulomb_gain(t, run, stage, region):
    parent = t.meta.loc[run, "packing"]
    now = _summary(t, run, stage, region, "coulomb_fraction")
    orig = _summary(t, parent, "settle", region, "coulomb_fraction")
    return now / max(orig, 1e-3), NAN, "zeta_summary"


def subsidiary_peak(t, run, stage):
    """A local maximum of bulk P(zeta) over 0.1-0.4: its height over the higher of the lowest bin
    (0-0.04) and the lowest density over 0.4-0.8 (> 1: lower on both sides)."""
    h = _hist(t, run, stage, "bulk")
    if not len(h):
        return NAN, NAN, "zeta_hist"
    peak = h.loc[(h["bin_lo"] >= 0.1 - 1e-9) & (h["bin_hi"] <= 0.4 + 1e-9), "density"].max()
    left = h.loc[h["bin_hi"] <= 0.04 + 1e-9, "density"].max()
    right = h.loc[(h["bin_lo"] >= 0.4 - 1e-9) & (h["bin_hi"] <= 0.8 + 1e-9), "density"].min()
    floor = max(left, right)
    return (float(peak / floor) if floor > 0 else NAN), NAN, "zeta_hist"


def _interval(mine: pd.DataFrame, stage: str) -> pd.DataFrame:
    if not len(mine):
        return mine
    if stage == "relax":
        return mine[mine["interval"] == "move_wall -> relax"]
    return mine[mine["interval"].str.endswith("-> move_wall")]


def ring_dz(t: Tables, run: str, stage: str, ring: str) -> float:
    m = _interval(t.of("dz_map", run), stage)
    radius = t.meta.loc[run, "radius"]
    lo, hi = (0.0, radius / 2) if ring == "centre" else (radius + RINGS[ring][0], radius + RINGS[ring][1])
    sel = m[(m["r_lo"] >= lo - 1e-9) & (m["r_hi"] <= hi + 1e-9) & (m["n"] > 0)] if len(m) else m
    return float((sel["mean_dz"] * sel["n"]).sum() / sel["n"].sum()) if len(sel) else NAN


def dz_ring(t, run, stage, ring):
    return ring_dz(t, run, stage, ring), NAN, "dz_map"


def ring_lead(t, run, stage, ring):
    return ring_dz(t, run, stage, ring) / ring_dz(t, run, stage, "centre"), NAN, "dz_map"


def _stats(t: Tables, run: str, stage: str, column: str) -> float:
    return last_value(_interval(t.of("dz_stats", run), stage), column)


def dz_max(t, run, stage):
    return _stats(t, run, "move_wall", "max"), NAN, "dz_stats"


def settle_ratio(t, run, stage):
    return abs(_stats(t, run, "relax", "mean")) / _stats(t, run, "move_wall", "mean"), NAN, "dz_stats"


def centre_settles_more(t, run, stage):
    return ring_dz(t, run, "relax", "wall") - ring_dz(t, run, "relax", "centre"), NAN, "dz_map"


ZETA_OBSERVABLES = dict(zeta_top_bin=zeta_top_bin, zeta_peak=zeta_peak, zeta_above=zeta_above,
                        zeta_n_change=zeta_n_change, zeta_change=zeta_change, coulomb_gain=coulomb_gain,
                        subsidiary_peak=subsidiary_peak, dz_ring=dz_ring, ring_lead=ring_lead, dz_max=dz_max,
                        settle_ratio=settle_ratio, centre_settles_more=centre_settles_more)
