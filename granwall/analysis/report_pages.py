"""report.md and report.html of an analysis: the runs table, summaries and every figure.

Both pages are built from one list of blocks (heading, paragraph, table, image); report.html
holds its PNGs inline (base64), report.md links them by file name next to it.
"""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path

import pandas as pd

RUN_COLUMNS = {
    "run": "run", "kind": "kind", "status": "status", "wall_velocity": "v_s (d/tau)", "travel": "Δz (d)",
    "stage": "stage", "pile_height": "z0 (d)", "packing_fraction": "φ", "sigma_base": "σ_zz base (mg/d²)",
    "sigma_bottom": "σ_zz bottom 3 d (mg/d²)", "base_load": "base load (mg)", "floor_load": "floor load (mg)",
    "floor_contacts": "grains on floor", "base_placed": "base grains", "max_overlap": "max overlap (d)",
    "janssen_l": "Janssen l (d)", "janssen_kappa": "κ", "janssen_rms": "Janssen rms (mg/d²)",
    "vanel_clement_a": "VC a (d)", "vanel_clement_l": "VC l (d)", "vanel_clement_rms": "VC rms (mg/d²)",
    "closure_rms": "closure rms", "wall_fraction": "wall share of weight",
    "zeta_bulk": "⟨ζ⟩ bulk", "zeta_wall": "⟨ζ⟩ wall", "zeta_wall_top": "⟨ζ⟩ wall top",
    "coulomb_wall": "wall ζ>0.99", "quiescent": "quiescent", "warnings": "LAMMPS warnings", "flags": "flags",
}
#: Columns of a fit shown as "undetermined" (not a number) when its ``<model>_fit`` says so.
FIT_COLUMNS = {"janssen": ["janssen_l", "janssen_kappa", "janssen_rms"],
               "vanel_clement": ["vanel_clement_a", "vanel_clement_l", "vanel_clement_rms"]}
CAPTIONS = {
    "fig01": "Fig. 1 style: side view of the slice |y| < 1 d; grains coloured by initial height band, base blue.",
    "fig02": "Figs. 2, 3, 7 style: σ_zz (mg/d²) against z (d) at each stage end and series block; "
             "Janssen fits dotted.",
    "fig04": "Figs. 4, 5 style: final profiles of the original packings and upward moves with Janssen fits "
             "(dotted); downward moves are in fig07.",
    "fig06": "Fig. 6 style: Janssen length l and κ against the wall velocity (upward moves with a determined fit).",
    "fig07": "Fig. 7 companion, downward moves only: σ_zz in the bottom 3 d and the base load / weight against the "
             "wall travel and the time since the wall started (log axes; open markers: after relaxation).",
    "fig08": "Figs. 8, 9 style: δz histograms (grains starting above the bottom cut) and r-z maps of mean δz.",
    "fig10": "Fig. 10 style: ζ = F_t/μF_n distributions: bulk (solid), wall (dashed), wall top (dot-dashed).",
    "balance": "Force balance: force through the horizontal plane from the stress (points) and from the "
               "weight above minus the wall force above (lines), in mg.",
    "series": "Pile height, σ_zz near the base and packing fraction during the wall movement.",
}


def _fmt(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def runs_table(runs: pd.DataFrame) -> pd.DataFrame:
    """The runs table as shown: an undetermined fit's numbers read "undetermined"."""
    runs = runs.copy()
    for model, cols in FIT_COLUMNS.items():
        status = f"{model}_fit"
        if status not in runs.columns:
            continue
        for col in cols:
            if col in runs.columns:
                runs[col] = runs[col].astype(object)
                runs.loc[runs[status] == "undetermined", col] = "undetermined"
    cols = [c for c in RUN_COLUMNS if c in runs.columns]
    return runs[cols].rename(columns=RUN_COLUMNS)


def blocks(frames: dict[str, pd.DataFrame], figs: list[Path]) -> list[tuple]:
    """The report's content as (kind, payload) blocks."""
    runs = frames["runs"]
    done = int((runs["status"] == "done").sum()) if len(runs) else 0
    out = [("h1", "granwall analysis"),
           ("p", f"{len(runs)} runs, {done} done and analysed (runs not done are listed only). "
                 "Units: lengths d, times τ, forces mg, stresses mg/d². Closure = rms over the pile interior "
                 "of (force from the stress − weight above + wall force above) / total weight, on 2 d windows."),
           ("h2", "Runs"), ("table", runs_table(runs) if len(runs) else runs)]
    balance = frames["force_balance"]
    if len(balance):
        cols = ["run", "label", "time", "travel", "closure_rms", "closure_rms_slab", "weight", "wall_fz", "base_load",
                "floor_load", "floor_contacts", "support_residual"]
        cols = [c for c in cols if c in balance.columns]
        out += [("h2", "Force balance at stage ends"),
                ("p", "Each support measured on its own (mg): wall_fz, the side wall's upward force on the grains; "
                      "base_load, the force on the frozen base grains (fix freeze); floor_load, the flat floor's "
                      "(its contacts); support_residual = (weight − wall − base − floor) / weight."),
                ("table", balance[balance["source"] == "stage"][cols])]
    validity = frames.get("validity")
    if validity is not None and len(validity):
        flagged = validity[validity["n_flags"] > 0]
        out += [("h2", "Validity"),
                ("p", f"{len(flagged)} of {len(validity)} stage-end states flagged: an overlap above 1 % of d, a "
                      "closure rms above 5 % of the weight, a profile dominated by the base (σ_zz near the base or the "
                      "base load above 1.5 × the hydrostatic stress or the weight), an undetermined fit (standard "
                      "error above the value), or what the run's log says. Flagged numbers are artefacts until "
                      "explained, not results."),
                ("table", flagged[["run", "label", "max_overlap", "flags"]] if len(flagged) else flagged)]
    warnings = frames.get("warnings")
    if warnings is not None and len(warnings):
        out += [("h2", "LAMMPS warnings"), ("table", warnings)]
    zeta = frames["zeta_summary"]
    if len(zeta):
        out += [("h2", "ζ = F_t / μ F_n"), ("table", zeta)]
    dz = frames["dz_stats"]
    if len(dz):
        out += [("h2", "Displacements δz (d)"), ("table", dz)]
    out.append(("h2", "Figures"))
    for png in sorted(p for p in figs if p.suffix == ".png"):
        caption = next((t for k, t in CAPTIONS.items() if png.name.startswith(k)), "")
        out.append(("img", png, f"{png.stem}: {caption}"))
    out += [("h2", "Tables"), ("p", ", ".join(f"{n}.csv / {n}.parquet" for n in frames))]
    return out


def markdown(content: list[tuple]) -> str:
    lines = []
    for kind, *payload in content:
        if kind in ("h1", "h2"):
            lines += ["#" * int(kind[1]) + " " + payload[0], ""]
        elif kind == "p":
            lines += [payload[0], ""]
        elif kind == "table":
            df = payload[0]
            lines.append("| " + " | ".join(map(str, df.columns)) + " |")
            lines.append("|" + "---|" * len(df.columns))
            lines += ["| " + " | ".join(_fmt(v) for v in row) + " |" for row in df.itertuples(index=False)]
            lines.append("")
        elif kind == "img":
            lines += [f"![{payload[0].stem}]({payload[0].name})", "", f"*{payload[1]}*", ""]
    return "\n".join(lines)


def page(content: list[tuple]) -> str:
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'><title>granwall analysis</title>",
             "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}table{border-collapse:collapse;"
             "font-size:12px}td,th{border:1px solid #ccc;padding:2px 6px}img{max-width:100%}</style></head><body>"]
    for kind, *payload in content:
        if kind in ("h1", "h2"):
            parts.append(f"<{kind}>{html.escape(payload[0])}</{kind}>")
        elif kind == "p":
            parts.append(f"<p>{html.escape(payload[0])}</p>")
        elif kind == "table":
            parts.append(payload[0].to_html(index=False, na_rep="–", float_format=lambda v: f"{v:.4g}"))
        elif kind == "img":
            data = base64.b64encode(payload[0].read_bytes()).decode()
            parts.append(f"<figure><img src='data:image/png;base64,{data}' alt='{payload[0].stem}'>"
                         f"<figcaption>{html.escape(payload[1])}</figcaption></figure>")
    return "\n".join(parts + ["</body></html>"])


def write_pages(frames: dict[str, pd.DataFrame], figs: list[Path], folder: Path) -> list[Path]:
    """Write report.md and report.html into ``folder`` (figures already there); return their paths."""
    content = blocks(frames, figs)
    md, htm = folder / "report.md", folder / "report.html"
    md.write_text(markdown(content))
    htm.write_text(page(content))
    return [md, htm]
