"""The paper's Figs. 1-10 beside granwall's numbers: for each figure its shortened caption, the
paper's statement with its values (Landry & Grest, PRE 69, 031303 (2004)), the granwall files
that draw it and small comparison tables computed from the analysis tables.

Where the paper's R (10 d) differs from granwall's, stresses are compared as sigma / (rho g R)
and lengths as l / R (rho g = phi x grain density x g, mg/d^3). A number taken from a flagged
stage-end state carries that state's mark (see ``marks``). Units: d, tau, mg, mg/d^2.
"""

from __future__ import annotations

import math
import re

import pandas as pd

from granwall.analysis import fits, propagation
from granwall.model.schema import GRAIN_DENSITY
from granwall.report.captions import PAPER  # noqa: F401 - the report reads it here

#: Below this |v_s| (d/tau) a run belongs with the paper's slow figures (3, 9), else with 2, 8.
SLOW = 1e-3
FIT_FLAG = re.compile(r"^(janssen|vanel_clement) fit undetermined")


def file_tag(name: str) -> str:
    """A run name as figure file names hold it: characters other than letters, digits and -_.+ as _."""
    return "".join(ch if ch.isalnum() or ch in "-_.+" else "_" for ch in name)


def _isnan(v) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))


def num(v, digits: int = 4) -> str:
    """A number as shown: 4 significant digits, '–' when missing."""
    if _isnan(v):
        return "–"
    if isinstance(v, (bool, str)):
        return str(v)
    v = float(v)
    if v.is_integer() and abs(v) < 1e9:
        return str(int(v))
    return f"{v:.{digits}g}"


def marks(validity: pd.DataFrame) -> dict[tuple[str, str], tuple[str, str]]:
    """(run, label) -> (mark 'F<k>', reasons) of every stage-end state with a flag other than an
    undetermined fit (that one is shown in the fit's own quality)."""
    out = {}
    if validity is None or not len(validity):
        return out
    for row in validity.itertuples(index=False):
        reasons = [f for f in str(row.flags or "").split("; ") if f and not FIT_FLAG.match(f)]
        if reasons:
            out[(row.run, row.label)] = (f"F{len(out) + 1}", "; ".join(reasons))
    return out


def marked(v, key, flagged: dict, digits: int = 4) -> str:
    """``v`` as shown, with the flag mark of state ``key`` = (run, label) where it has one."""
    text = num(v, digits)
    return f"{text} ⚠{flagged[key][0]}" if key in flagged and text != "–" else text


def with_error(value, err, bad: bool, digits: int = 3) -> str:
    """'value ± err', or 'undetermined' for ``bad`` (a standard error above the value)."""
    if bad:
        return "undetermined"
    if _isnan(value):
        return "–"
    return f"{num(value, digits)} ± {num(err, 2)}"


# ---- which runs go with which figure -----------------------------------------------------------

def velocity(runs: pd.DataFrame, name: str) -> float | None:
    v = runs.loc[name, "wall_velocity"] if name in runs.index and "wall_velocity" in runs else None
    return None if _isnan(v) else float(v)


def ordered(runs: pd.DataFrame, select) -> list[str]:
    """Names of the done runs ``select(v)`` accepts (v = None for a packing), fastest first."""
    done = runs.index if "status" not in runs else runs.index[runs["status"] == "done"]
    names = [n for n in done if select(velocity(runs, n))]
    return sorted(names, key=lambda n: (velocity(runs, n) is not None, -abs(velocity(runs, n) or 0.0), n))


def figure_runs(runs: pd.DataFrame) -> dict[int, list[str]]:
    """Paper figure -> the runs whose per-run granwall figures belong with it."""
    up_fast = lambda v: v is not None and v > 0 and v >= SLOW  # noqa: E731
    up_slow = lambda v: v is not None and 0 < v < SLOW  # noqa: E731
    down = lambda v: v is not None and v < 0  # noqa: E731
    return {1: ordered(runs, lambda v: v is None or v > 0) + ordered(runs, down),
            2: ordered(runs, lambda v: v is None or up_fast(v)), 3: ordered(runs, up_slow), 7: ordered(runs, down),
            8: ordered(runs, lambda v: v is not None and abs(v) >= SLOW),
            9: ordered(runs, lambda v: v is not None and abs(v) < SLOW),
            10: ordered(runs, lambda v: True), 5: ordered(runs, lambda v: v is not None and v > 0)}


# ---- comparison tables ---------------------------------------------------------------------------

def _stage(frame: pd.DataFrame, run: str, label: str) -> dict:
    if frame is None or not len(frame) or "source" not in frame:
        return {}
    sel = frame[(frame["run"] == run) & (frame["source"] == "stage") & (frame["label"] == label)]
    return sel.iloc[-1].to_dict() if len(sel) else {}


def _original(runs: pd.DataFrame, heights: pd.DataFrame, run: str) -> tuple[tuple, dict]:
    """((packing, label), heights row) of the original packing state a motion run starts from."""
    parent = runs.loc[run, "packing"] if "packing" in runs else None
    if _isnan(parent) or parent not in runs.index:
        return (None, None), {}
    label = runs.loc[parent, "stage"]
    return (parent, label), _stage(heights, parent, label)


#: The minimum of sigma_base during an upward move is looked for over the first 1.6 d of travel (where the
#: paper's rise begins), in every run alike: a run that moves further does not find another minimum there.
MIN_WINDOW = 1.6


def _percent(new, old) -> float:
    return math.nan if _isnan(new) or _isnan(old) or not old else 100.0 * (new - old) / old


def height_percent(new, old, base: float) -> float:
    """Per cent change of the pile's height above its frozen base, from surface heights ``new`` and
    ``old`` (absolute z, d) over a base ``base`` d thick: the grains' own column, as the paper's."""
    return math.nan if _isnan(new) or _isnan(old) else _percent(new - base, old - base)


def base_thickness(prov: dict, run: str) -> float:
    value = prov.get(run, {}).get("base_thickness", 0.0)
    return 0.0 if _isnan(value) else float(value)


def upward(frames: dict, flagged: dict) -> pd.DataFrame:
    """Saturation stress and pile height of every upward run: original, minimum during the movement
    (and the travel there), end of movement, after relaxation; the minimum scaled by rho g R."""
    runs, heights, prov = _indexed(frames), frames["heights"], _prov(frames)
    out = []
    for name in ordered(runs, lambda v: v is not None and v > 0):
        okey, orig = _original(runs, heights, name)
        move, relax = _stage(heights, name, "move_wall"), _stage(heights, name, "relax")
        series = (heights[(heights["run"] == name) & (heights["source"] == "series")].dropna(subset=["sigma_base"])
                  if "source" in heights else heights)
        series = series[series["travel"].abs() <= MIN_WINDOW + 1e-9] if "travel" in series else series
        row = dict(run=name, wall_velocity=num(velocity(runs, name)),
                   travel_total=num(runs.loc[name].get("travel") if "travel" in runs else None))
        row["sigma_orig"] = marked(orig.get("sigma_base"), okey, flagged)
        if len(series):
            low = series.loc[series["sigma_base"].idxmin()]
            rho_g = fits.bulk_weight_density(low["packing_fraction"], prov.get(name, {}).get("density", GRAIN_DENSITY))
            radius = prov.get(name, {}).get("radius", math.nan)
            row.update(sigma_min=num(low["sigma_base"]), travel_at_min=num(low["travel"], 3),
                       **{"sigma_min/(rho g R)": num(low["sigma_base"] / (rho_g * radius), 3)},
                       drop=num(orig.get("sigma_base", math.nan) / low["sigma_base"], 3))
        row["sigma_end_move"] = marked(move.get("sigma_base"), (name, "move_wall"), flagged)
        row["sigma_relaxed"] = marked(relax.get("sigma_base"), (name, "relax"), flagged)
        base = base_thickness(prov, name)
        row["height_move"] = marked(height_percent(move.get("pile_height"), orig.get("pile_height"), base),
                                    (name, "move_wall"), flagged, 3)
        row["height_relaxed"] = marked(height_percent(relax.get("pile_height"), orig.get("pile_height"), base),
                                       (name, "relax"), flagged, 3)
        out.append(row)
    return pd.DataFrame(out)


def _fit_row(fits_frame: pd.DataFrame, run: str, label: str, model: str) -> dict:
    if fits_frame is None or not len(fits_frame):
        return {}
    sel = fits_frame[(fits_frame["run"] == run) & (fits_frame["source"] == "stage") & (fits_frame["label"] == label)
                     & (fits_frame["model"] == model)]
    return sel.iloc[-1].to_dict() if len(sel) else {}


def undetermined(row: dict, *params: str) -> bool:
    """A fits-table row whose quality is not ok, or whose named parameters' errors exceed them."""
    if not row or not str(row.get("quality", "ok")).startswith("ok"):
        return True
    return any(_isnan(row.get(p)) or _isnan(row.get(f"{p}_stderr")) or row[f"{p}_stderr"] > abs(row[p])
               for p in params)


def janssen_after_motion(frames: dict, flagged: dict) -> pd.DataFrame:
    """Per upward run after relaxation: kappa and l/R of the Janssen fit (the paper's), both fits'
    rms, and the original packing's Vanel-Clement a/R and kappa."""
    runs, fits_frame, prov = _indexed(frames), frames["fits"], _prov(frames)
    out = []
    for name in ordered(runs, lambda v: v is not None and v > 0):
        radius = prov.get(name, {}).get("radius", math.nan)
        jan, vc = _fit_row(fits_frame, name, "relax", "janssen"), _fit_row(fits_frame, name, "relax", "vanel_clement")
        (parent, plabel), _ = _original(runs, frames["heights"], name)
        orig = _fit_row(fits_frame, parent, plabel, "vanel_clement") if parent else {}
        bad, obad = undetermined(jan, "janssen_length"), undetermined(orig, "a", "janssen_length")
        key = (name, "relax")
        row = dict(run=name, wall_velocity=num(velocity(runs, name)),
                   kappa=_mark(with_error(jan.get("kappa"), jan.get("kappa_stderr"), bad), key, flagged),
                   **{"l/R": _mark(with_error(jan.get("janssen_length", math.nan) / radius,
                                              jan.get("janssen_length_stderr", math.nan) / radius, bad), key, flagged)},
                   janssen_rms=marked(jan.get("rms"), key, flagged, 3), vc_rms=marked(vc.get("rms"), key, flagged, 3),
                   **{"orig_vc_a/R": _mark(with_error(orig.get("a", math.nan) / radius,
                                                      orig.get("a_stderr", math.nan) / radius, obad),
                                           (parent, plabel), flagged),
                      "orig_vc_kappa": _mark(with_error(orig.get("kappa"), orig.get("kappa_stderr"), obad),
                                             (parent, plabel), flagged)})
        out.append(row)
    return pd.DataFrame(out)


def _mark(text: str, key, flagged: dict) -> str:
    return f"{text} ⚠{flagged[key][0]}" if key in flagged and text not in ("–", "undetermined") else text


def downward(frames: dict, flagged: dict) -> pd.DataFrame:
    """Per downward run: sigma_zz in the bottom 3 d before, at the end of and after the move, the
    share of the rise kept, the stress above that band before and after, the height change."""
    runs, heights, prov = _indexed(frames), frames["heights"], _prov(frames)
    out = []
    for name in ordered(runs, lambda v: v is not None and v < 0):
        okey, orig = _original(runs, heights, name)
        move, relax = _stage(heights, name, "move_wall"), _stage(heights, name, "relax")
        b0, b1, b2 = (s.get("sigma_bottom", math.nan) for s in (orig, move, relax))
        kept = (b2 - b0) / (b1 - b0) if not any(map(_isnan, (b0, b1, b2))) and b1 != b0 else math.nan
        out.append(dict(run=name, wall_velocity=num(velocity(runs, name)),
                        travel=num(runs.loc[name].get("travel") if "travel" in runs else None),
                        sigma_bottom_orig=marked(b0, okey, flagged),
                        sigma_bottom_move=marked(b1, (name, "move_wall"), flagged),
                        sigma_bottom_relaxed=marked(b2, (name, "relax"), flagged),
                        kept=marked(kept, (name, "relax"), flagged, 3),
                        sigma_above_orig=marked(orig.get("sigma_above"), okey, flagged),
                        sigma_above_relaxed=marked(relax.get("sigma_above"), (name, "relax"), flagged),
                        height_relaxed=marked(height_percent(relax.get("pile_height"), orig.get("pile_height"),
                                                             base_thickness(prov, name)), (name, "relax"), flagged, 3)))
    return pd.DataFrame(out)


def dz_rings(frames: dict, flagged: dict) -> pd.DataFrame:
    """Per interval of a motion run: mean dz (d) of grains starting within 1 d of the wall, 1-2 d
    from it and at r < R/2 (from dz_map), with the interval's largest and median dz."""
    runs, dzmap, stats, prov = _indexed(frames), frames["dz_map"], frames["dz_stats"], _prov(frames)
    out = []
    if not len(stats):
        return pd.DataFrame(out)
    for row in stats.itertuples(index=False):
        radius = prov.get(row.run, {}).get("radius", math.nan)
        m = dzmap[(dzmap["run"] == row.run) & (dzmap["interval"] == row.interval)] if len(dzmap) else dzmap

        def ring(lo, hi, m=m):
            sel = m[(m["r_lo"] >= lo - 1e-9) & (m["r_hi"] <= hi + 1e-9) & (m["n"] > 0)]
            return (sel["mean_dz"] * sel["n"]).sum() / sel["n"].sum() if len(sel) else math.nan

        key = (row.run, str(row.interval).split(" -> ")[-1])
        out.append(dict(run=row.run, wall_velocity=num(velocity(runs, row.run)), interval=row.interval,
                        wall_ring_dz=marked(ring(radius - 1.0, radius), key, flagged, 3),
                        second_ring_dz=marked(ring(radius - 2.0, radius - 1.0), key, flagged, 3),
                        centre_dz=marked(ring(0.0, radius / 2.0), key, flagged, 3),
                        max=marked(getattr(row, "max", math.nan), key, flagged, 3),
                        median=marked(getattr(row, "median", math.nan), key, flagged, 3)))
    return pd.DataFrame(out)


def zeta_statement(kind: str, label: str, v: float | None, region: str) -> str:
    """The paper's statement (Fig. 10, Sec. V) for a region in a state: the original packing, the
    end of an upward move, the relaxation after one; '–' where the paper says nothing."""
    if kind == "packing":
        return {"bulk": "peak ≈ 0.2", "wall": "peak ≈ 0.9", "wall_top": "far from 1"}[region]
    if v is None or v <= 0:
        return "–"
    if label == "move_wall":
        return "peak at 1" + (" (subsidiary peak at the original ≈ 0.2)" if region == "bulk" else "")
    if label == "relax":
        if v < SLOW:
            return "unchanged from the end of the movement (5e-4)"
        return "peak at 1 persists, more low-ζ contacts (1e-2)"
    return "–"


def top_bin_height(h: pd.DataFrame) -> float:
    """P(zeta) in the top bin (0.96-1) over its mean over 0.3-0.9: > 1 a peak at the Coulomb limit,
    ~1 none, < 1 a deficit (a histogram with bin_lo, bin_hi, density)."""
    top = h.loc[h["bin_lo"] >= 0.96 - 1e-9, "density"]
    plateau = h.loc[(h["bin_lo"] >= 0.3 - 1e-9) & (h["bin_hi"] <= 0.9 + 1e-9), "density"].mean()
    return float(top.iloc[-1] / plateau) if len(top) and plateau > 0 else math.nan


def zeta_peaks(frames: dict, flagged: dict) -> pd.DataFrame:
    """Per region and stage end: n, the peak of P(zeta), the top bin's height, mean and Coulomb
    fraction, and the paper's statement for that state."""
    runs, summary, hist = _indexed(frames), frames["zeta_summary"], frames["zeta_hist"]
    out = []
    for row in summary.itertuples(index=False) if len(summary) else []:
        h = hist[(hist["run"] == row.run) & (hist["label"] == row.label) & (hist["region"] == row.region)]
        peak = ((h["bin_lo"] + h["bin_hi"]) / 2).loc[h["count"].idxmax()] if len(h) and h["count"].sum() else math.nan
        kind = runs.loc[row.run, "kind"] if row.run in runs.index else "?"
        key = (row.run, row.label)
        out.append(dict(run=row.run, label=row.label, region=row.region, n=row.n, peak=marked(peak, key, flagged, 2),
                        top_bin=marked(top_bin_height(h), key, flagged, 2) if len(h) else "–",
                        mean=marked(row.mean, key, flagged, 3),
                        coulomb_fraction=marked(row.coulomb_fraction, key, flagged, 3),
                        paper=zeta_statement(kind, row.label, velocity(runs, row.run), row.region)))
    return pd.DataFrame(out)


def fronts(frames: dict, flagged: dict) -> pd.DataFrame:
    """Drop and rise fronts of every upward run, per 10 d band (granwall.analysis.propagation)."""
    runs, heights, profiles = _indexed(frames), frames["heights"], frames.get("profiles")
    out = []
    for name in ordered(runs, lambda v: v is not None and v > 0) if profiles is not None and len(profiles) else []:
        (parent, label), orig = _original(runs, heights, name)
        mine = profiles[profiles["run"].isin([name, parent])]
        series = mine[(mine["run"] == name) & (mine["source"] == "series")]
        original = mine[(mine["run"] == parent) & (mine["source"] == "stage") & (mine["label"] == label)]
        for r in propagation.fronts(series, original, orig.get("pile_height", math.nan)):
            out.append(dict(run=name, wall_velocity=num(velocity(runs, name)), band=f"{r['z_lo']:g}-{r['z_hi']:g}",
                            sigma_orig=marked(r["sigma_orig"], (parent, label), flagged),
                            sigma_min=num(r["sigma_min"]), travel_at_min=num(r["travel_at_min"], 3),
                            travel_half_drop=num(r["travel_half_drop"], 3), sigma_end=num(r["sigma_end"]),
                            travel_half_rise=num(r["travel_half_rise"], 3)))
    return pd.DataFrame(out)


def _indexed(frames: dict) -> pd.DataFrame:
    runs = frames["runs"]
    return runs.set_index("run", drop=False) if len(runs) else pd.DataFrame(columns=["run"]).set_index("run")


def _prov(frames: dict) -> dict:
    prov = frames.get("provenance")
    return {} if prov is None or not len(prov) else prov.set_index("run").to_dict("index")


#: Paper figure -> [(table name, builder)] shown beside it.
TABLES = {2: [("upward", upward)], 3: [("fronts", fronts)], 5: [("janssen_after_motion", janssen_after_motion)], 7: [("downward", downward)],
          8: [("dz_rings", dz_rings)], 10: [("zeta_peaks", zeta_peaks)]}
