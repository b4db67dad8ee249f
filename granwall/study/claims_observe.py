"""The observables the claims query (granwall.study.claims_data), each a function of the committed
tables (granwall.study.claims_tables.Tables), a run and a stage end ("settle", "move_wall", "relax";
"series": the movement's profiles). Each returns (value, standard error or nan, table it came from).
sigma_base is mean sigma_zz over the 5 d from 1 d above the base (mg/d^2); rho g = phi x grain
density x g (mg/d^3); dz in d; times in tau; zeta = Ft / (mu Fn).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from granwall.report.paper import MIN_WINDOW  # the minimum's window of travel, as in the report's table under Fig. 2
from granwall.study.claims_tables import Tables
from granwall.study.claims_tables import last_value
from granwall.study.claims_tables import last_value as _one
from granwall.study.claims_tables import stage_label as _stage
from granwall.study.claims_zeta import ZETA_OBSERVABLES

NAN = math.nan
#: The drop of sigma_base is over where 90 % of it (original packing -> minimum) is done: the 10 % left, ~2 mg/d^2
#: of a ~20 mg/d^2 drop, is four times the series noise (~0.5 mg/d^2), so one noisy sample in the flat valley
#: after the drop does not move it (the travel to within 5 % of the minimum did: the valley is as flat as noisy).
DROP_DONE = 0.9


def col(t: Tables, run, stage, table, column, err="", model="", region=""):
    """One column of ``table`` at the stage end (runs.csv: the run's last stage)."""
    rows = t.stage(table, run, _stage(stage), model=model, region=region)
    return _one(rows, column), _one(rows, err) if err else NAN, table


def _original(t: Tables, run: str) -> tuple[str, str]:
    parent = t.meta.loc[run, "packing"] if run in t.meta.index else None
    return (parent, "settle") if isinstance(parent, str) else (run, "settle")


def rms_ratio(t, run, stage):
    vc, jan = (_one(t.stage("fits", run, _stage(stage), model=m), "rms") for m in ("vanel_clement", "janssen"))
    return vc / jan, NAN, "fits"


def flatness(t, run, stage):
    h = t.stage("heights", run, _stage(stage))
    bottom, above = _one(h, "sigma_bottom"), _one(h, "sigma_above")
    return abs(bottom - above) / above, NAN, "heights"


def ratio_to_original(t, run, stage, column):
    parent, label = _original(t, run)
    now, orig = (_one(t.stage("heights", r, s), column) for r, s in ((run, _stage(stage)), (parent, label)))
    return now / orig, NAN, "heights"


def height_change(t, run, stage):
    """Per cent change of the pile's height above its frozen base (the grains' own column, the
    paper's height: pile_height is the absolute z of the surface) from the original packing."""
    parent, label = _original(t, run)
    now, orig = (_one(t.stage("heights", r, s), "pile_height") for r, s in ((run, _stage(stage)), (parent, label)))
    base = float(t.meta.loc[run, "base_thickness"]) if "base_thickness" in t.meta else 0.0
    return 100.0 * (now - orig) / (orig - base), NAN, "heights"


def relax_change(t, run, stage):
    move, relax = (_one(t.stage("heights", run, s), "sigma_base") for s in ("move_wall", "relax"))
    return relax / move - 1.0, NAN, "heights"


def _series(t: Tables, run: str) -> pd.DataFrame:
    return t.series("heights", run).dropna(subset=["sigma_base"])


def _early(t: Tables, run: str) -> pd.DataFrame:
    """The series over the first MIN_WINDOW d of travel."""
    s = _series(t, run)
    return s[s["travel"].abs() <= MIN_WINDOW + 1e-9] if len(s) else s


def series_min(t, run, stage):
    s = _early(t, run)
    return (float(s["sigma_base"].min()) if len(s) else NAN), NAN, "heights (series)"


def series_min_scaled(t, run, stage):
    s = _early(t, run)
    if not len(s):
        return NAN, NAN, "heights (series)"
    low = s.loc[s["sigma_base"].idxmin()]
    m = t.meta.loc[run]
    return float(low["sigma_base"] / (low["packing_fraction"] * m["density"] * m["radius"])), NAN, "heights (series)"


def drop(t, run, stage):
    parent, label = _original(t, run)
    low, _, table = series_min(t, run, stage)
    return _one(t.stage("heights", parent, label), "sigma_base") / low, NAN, table


def travel_drop_done(t, run, stage):
    """The first travel (d) where sigma_base has made DROP_DONE of its drop from the original packing's
    to the minimum (series_min); the first sample's travel where the drop was over before it."""
    s = _early(t, run)
    parent, label = _original(t, run)
    if not len(s):
        return NAN, NAN, "heights (series)"
    original, low = _one(t.stage("heights", parent, label), "sigma_base"), s["sigma_base"].min()
    done = s[s["sigma_base"] <= low + (1 - DROP_DONE) * (original - low)]
    return float(done["travel"].iloc[0]), NAN, "heights (series)"


def travel_half_drop(t, run, stage):
    s = _early(t, run)
    parent, label = _original(t, run)
    if not len(s):
        return NAN, NAN, "heights (series)"
    half = (_one(t.stage("heights", parent, label), "sigma_base") + s["sigma_base"].min()) / 2
    below = s[s["sigma_base"] <= half]
    return float(below["travel"].iloc[0]), NAN, "heights (series)"


def rise_from_min(t, run, stage):
    low, _, table = series_min(t, run, stage)
    return _one(t.stage("heights", run, "move_wall"), "sigma_base") / low - 1.0, NAN, table


def over_min(t, run, stage):
    low, _, table = series_min(t, run, stage)
    return _one(t.stage("heights", run, "relax"), "sigma_base") / low - 1.0, NAN, table


def late_change(t, run, stage, travel):
    s = _series(t, run)
    late = s[s["travel"] >= travel]
    if not len(late):
        return NAN, NAN, "heights (series)"
    return float(late["sigma_base"].iloc[-1] / late["sigma_base"].iloc[0] - 1.0), NAN, "heights (series)"


def _janssen_series(t: Tables, run: str) -> pd.DataFrame:
    f = t.series("fits", run)
    return f[f["model"] == "janssen"] if len(f) else f


def series_janssen_rms(t, run, stage, travel):
    f = _janssen_series(t, run)
    if not len(f):
        return NAN, NAN, "fits (series)"
    return float(f.loc[(f["travel"] - travel).abs().idxmin(), "rms"]), NAN, "fits (series)"


def series_rms_ratio(t, run, stage):
    f = _janssen_series(t, run)
    start, _, _ = travel_drop_done(t, run, stage)
    after = f[f["travel"] > start] if len(f) else f
    relaxed = _one(t.stage("fits", run, "relax", model="janssen"), "rms")
    return (float(after["rms"].median()) / relaxed if len(after) else NAN), NAN, "fits (series)"


def front_order(t, run, stage, column):
    """Spearman rank correlation of the 10 d bands' height and their front travel (1: bottom-up)."""
    f = t.fronts[t.fronts["run"] == run] if len(t.fronts) else t.fronts
    if not len(f):
        return NAN, NAN, "report.md 'fronts'"
    lo = f["band"].str.split("-").str[0].astype(float)
    travel = pd.to_numeric(f[column], errors="coerce")
    ok = travel.notna()
    if ok.sum() < 3:
        return NAN, NAN, "report.md 'fronts'"
    return float(lo[ok].rank().corr(travel[ok].rank())), NAN, "report.md 'fronts'"


def relax_time(t, run, stage):
    """Time from the end of the move to the end of relaxation; inf where it never settled."""
    times = [_one(t.stage("heights", run, s), "time") for s in ("move_wall", "relax")]
    settled = bool(last_value(t.of("runs", run), "quiescent"))
    return (times[1] - times[0]) if settled else math.inf, NAN, "heights, runs (quiescent)"


def kappa_over_original(t, run, stage):
    parent, _ = _original(t, run)
    k, ke, _ = col(t, run, stage, "runs", "janssen_kappa", "janssen_kappa_stderr")
    k0, k0e, _ = col(t, parent, "settle", "runs", "vanel_clement_kappa", "vanel_clement_kappa_stderr")
    return k / k0, (k / k0) * math.hypot(ke / k, k0e / k0), "runs"


def bottom_kept(t, run, stage):
    parent, label = _original(t, run)
    b0, b1, b2 = (_one(t.stage("heights", r, s), "sigma_bottom")
                  for r, s in ((parent, label), (run, "move_wall"), (run, "relax")))
    return (b2 - b0) / (b1 - b0), NAN, "heights"


#: name -> function(tables, run, stage, *args) -> (value, stderr, table)
OBSERVABLES = dict(col=col, rms_ratio=rms_ratio, flatness=flatness, ratio_to_original=ratio_to_original, height_change=height_change,
                   relax_change=relax_change, series_min=series_min, series_min_scaled=series_min_scaled, drop=drop,
                   travel_drop_done=travel_drop_done, travel_half_drop=travel_half_drop, rise_from_min=rise_from_min,
                   over_min=over_min, late_change=late_change, series_janssen_rms=series_janssen_rms,
                   series_rms_ratio=series_rms_ratio, front_order=front_order, relax_time=relax_time,
                   kappa_over_original=kappa_over_original, bottom_kept=bottom_kept, **ZETA_OBSERVABLES)


def measure(t: Tables, obs, run: str, stage: str) -> tuple[float, float, str]:
    """(value, stderr, table) of ``obs`` at a run's state; nan where the tables lack what it reads (an
    analysis of a campaign without that table or column: a few runs, no series, no contacts)."""
    observable = OBSERVABLES[obs.name]  # outside the try: a misspelt name is an error, not "not decided"
    try:
        value, err, table = observable(t, run, stage, *obs.args)
    except (KeyError, IndexError, ZeroDivisionError):
        return NAN, NAN, ""
    value = float(value) if value is not None and np.isfinite(value) or value == math.inf else NAN
    return value, float(err) if err is not None else NAN, table
