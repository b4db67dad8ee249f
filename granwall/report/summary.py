"""The report's opening: each run's headline numbers with the paper's beside them.

One row per run at its last stage end (a packing's settle, a motion's relax), followed by a
"paper" row giving the paper's value for the nearest state it reports, with that state's
conditions: the pile height z0 (d; a motion run's change from its original packing in %), the
saturation stress sigma_base (mg/d^2) and sigma_base / (rho g R), the side wall's share of the
weight, kappa of the fit the paper uses for that state (Vanel-Clement for an original packing,
Janssen after upward motion), and the mean zeta of the wall and bulk contacts (the paper gives
peaks). A number of a flagged state carries its mark (report.paper.marks).
Units: d, tau, mg, mg/d^2.
"""

from __future__ import annotations

import math

import pandas as pd

from granwall.analysis import fits
from granwall.model.schema import GRAIN_DENSITY
from granwall.report import paper
from granwall.report.captions import run_state

#: The summary's columns, in order (documented in report.columns under "summary").
COLUMNS = ["run", "state", "z0", "sigma_base", "wall share", "kappa", "zeta wall", "zeta bulk"]
#: The paper's wall speeds with a quoted Janssen kappa after relaxation (Fig. 5, Sec. III).
PAPER_KAPPA = {0.1: 0.44, 5e-4: 0.63}
#: The paper's own system, said once above the table.
PAPER_SYSTEM = "N = 50,000, R = 10 d, dt = 1e-4 τ"
PAPER = "↳ paper"
PAPER_PACKING = {"state": "original packing", "z0": "–", "sigma_base": "> 3× its minimum (Fig. 2)",
                 "wall share": "–", "kappa": "≳ 1 (VC) [8]", "zeta wall": "peak ≈ 0.9",
                 "zeta bulk": "peak ≈ 0.2"}
PAPER_DOWN = {"state": "-1e-1 … -1e-5 d/τ, 1e3 τ, relaxed", "z0": "slightly lower", "sigma_base": "rises, stays",
              "wall share": "–", "kappa": "no fit", "zeta wall": "–", "zeta bulk": "–"}
PAPER_FAST = {"state": "≥ 1e-3 d/τ, 1e3 τ, relaxed", "z0": "+3.7 %", "sigma_base": "grows with v_s (Fig. 4)",
              "wall share": "–", "zeta wall": "peak at 1", "zeta bulk": "peaks at 1, 0.2"}
PAPER_SLOW = {"state": "5e-4 d/τ, Δz = 5.7 d, relaxed", "z0": "no change", "sigma_base": "near its minimum (Fig. 4)",
              "wall share": "–", "zeta wall": "peak at 1", "zeta bulk": "peaks at 1, 0.2"}


def headline(frames: dict, flagged: dict) -> pd.DataFrame:
    """The summary table: for every done run its row, then the paper's row (see the module doc)."""
    runs, prov = paper._indexed(frames), paper._prov(frames)
    out = []
    for name in _order(runs):
        row, setup = runs.loc[name].to_dict(), prov.get(name, {})
        out.append(_run_row(row, setup, _original_height(runs, frames.get("heights"), name), flagged))
        out.append(_paper_row(row))
    return pd.DataFrame(out, columns=COLUMNS)


def _order(runs: pd.DataFrame) -> list[str]:
    """Packings, then upward moves fastest first, then downward moves fastest first."""
    v = {n: paper.velocity(runs, n) for n in paper.ordered(runs, lambda _: True)}
    return ([n for n, s in v.items() if s is None] + [n for n, s in v.items() if s is not None and s > 0]
            + [n for n, s in v.items() if s is not None and s <= 0])


def _original_height(runs: pd.DataFrame, heights: pd.DataFrame | None, name: str) -> float:
    if heights is None or not len(heights) or not runs.loc[name].get("kind") == "motion":
        return math.nan
    _, orig = paper._original(runs, heights, name)
    return orig.get("pile_height", math.nan)


def _run_row(row: dict, setup: dict, z_orig: float, flagged: dict) -> dict:
    key = (row["run"], row.get("stage"))
    z0 = paper.marked(row.get("pile_height"), key, flagged)
    change = paper.height_percent(row.get("pile_height"), z_orig, paper.base_thickness({row["run"]: setup}, row["run"]))
    if not paper._isnan(change):
        z0 += f" ({change:+.2g} % of the pile above its base)"
    rho_g = fits.bulk_weight_density(row.get("packing_fraction", math.nan), setup.get("density", GRAIN_DENSITY))
    scaled = row.get("sigma_base", math.nan) / (rho_g * setup.get("radius", math.nan))
    sigma = paper.marked(row.get("sigma_base"), key, flagged)
    share = row.get("wall_fraction")
    return {"run": row["run"], "state": run_state(row, with_time=False), "z0": z0,
            "sigma_base": sigma + ("" if paper._isnan(scaled) else f" ({paper.num(scaled, 3)} ρgR)"),
            "wall share": "–" if paper._isnan(share) else paper._mark(f"{100.0 * share:.1f} %", key, flagged),
            "kappa": _kappa(row, key, flagged),
            "zeta wall": paper.marked(row.get("zeta_wall"), key, flagged, 3),
            "zeta bulk": paper.marked(row.get("zeta_bulk"), key, flagged, 3)}


def _kappa(row: dict, key, flagged: dict) -> str:
    """'0.448 ± 0.012 (J)' (Janssen) or '... (VC)' (Vanel-Clement) of the paper's fit for the state."""
    model = row.get("paper_fit")
    if model not in ("janssen", "vanel_clement"):
        return "no fit" if model == "none" else "–"
    bad = row.get(f"{model}_fit") == "undetermined"
    text = paper.with_error(row.get(f"{model}_kappa"), row.get(f"{model}_kappa_stderr"), bad)
    return f"{paper._mark(text, key, flagged)} ({'J' if model == 'janssen' else 'VC'})"


def _paper_row(row: dict) -> dict:
    """The paper's values for the state nearest the run's: its original packing, its fast (v_s >=
    1e-3 d/tau) or slow upward moves, its downward moves."""
    v = None if paper._isnan(row.get("wall_velocity")) else float(row["wall_velocity"])
    if v is None:
        return {"run": PAPER} | PAPER_PACKING
    if v < 0:
        return {"run": PAPER} | PAPER_DOWN
    return {"run": PAPER} | (PAPER_FAST if v >= paper.SLOW else PAPER_SLOW) | {"kappa": f"{paper_kappa(v)} (J)"}


def paper_kappa(v: float) -> str:
    """The paper's Janssen kappa after relaxation at wall speed ``v`` (d/tau): its quoted value where
    v is one of its speeds (within 10 %), else the range of its Fig. 6 (0.44 at 0.1 d/tau, 0.63 at
    5e-4 d/tau; kappa falls as v_s grows); '–' below 5e-4 d/tau."""
    for speed, kappa in PAPER_KAPPA.items():
        if abs(v / speed - 1.0) <= 0.1:
            return f"{kappa:g}"
    if 5e-4 < v < 0.1:
        return "0.44-0.63"
    return "< 0.44" if v > 0.1 else "–"


def summary_blocks(frames: dict, flagged: dict) -> list[tuple]:
    """The report's first section: a sentence on the scales, the headline table and its columns."""
    table = headline(frames, flagged)
    if not len(table):
        return [("h2", "Result"), ("p", "No run is done: nothing to compare with the paper yet.")]
    return [("h2", "Result: each run beside the paper"),
            ("p", "Each run at its last stage end; under it (↳ paper) the paper's value for the nearest state it "
                  f"reports, at the paper's conditions ({PAPER_SYSTEM}). granwall's own system (N, R, dt) is in the "
                  "provenance at the end and in each figure's caption. Where its R differs from 10 d, compare the "
                  "stress as σ_base / ρgR. ⚠F<k>: a flagged state (section Flags: which numbers it affects). ζ: "
                  "granwall's means, the paper's peaks. J: Janssen, VC: Vanel-Clement."),
            ("table", table), ("columns", "summary", list(table.columns))]
