"""report.md and report.html of an analysis, in reading order: the result (each run's headline
numbers beside the paper's, report.summary; `granwall analyze` adds the claims after it), the flags,
the paper's Figs. 1-10 with the paper's values beside granwall's and each figure's own conditions
beside the paper's, the runs, fits, regions and other tables, the provenance, and what every table
column means.

Both pages are built from one list of blocks (report.render: heading, paragraph, key-value list,
table, columns, image); report.html holds its PNGs inline (base64) and fits a 1,400 px screen
(tables wider than that are split, render.split_wide), report.md links the PNGs by file name next
to it. A number from a flagged stage-end state carries the state's mark (⚠F1, ...), listed with its
reasons under "Flags"; a fit whose parameter's standard error exceeds its value reads
"undetermined". Units: d, τ, mg, mg/d².
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from granwall.report import captions
from granwall.report import columns as docs
from granwall.report import paper
from granwall.report import provenance
from granwall.report.render import markdown, page
from granwall.report.summary import summary_blocks
from granwall.analysis.observables import ZetaRegions

#: The runs table as shown: its columns, in order (those present).
RUN_COLUMNS = ["run", "kind", "status", "wall_velocity", "stop_time", "travel", "stage", "pile_height", "packing_fraction",
               "sigma_base", "sigma_bottom", "base_load", "floor_load", "wall_fraction", "closure_rms", "paper_fit",
               "janssen_fit", "janssen_l", "janssen_kappa", "janssen_rms", "vanel_clement_fit", "vanel_clement_a",
               "vanel_clement_l", "vanel_clement_rms", "zeta_bulk", "zeta_wall", "zeta_wall_top", "coulomb_wall",
               "quiescent", "max_overlap", "warnings", "flags"]
#: Columns that are labels, not measured numbers (never marked).
LABELS = {"run", "kind", "status", "packing", "stage", "label", "source", "model", "region", "interval", "paper_fit",
          "janssen_fit", "vanel_clement_fit", "flags", "n_flags", "quiescent", "warnings", "block", "step",
          "wall_velocity", "travel", "time", "time_since_move", "weight", "z_start_min", "z_image_max", "n",
          "n_points", "move_time", "stop_time"}
#: (value column, stderr column) of the runs table's fits; shown as 'value ± error'.
RUN_FITS = {"janssen_l": ("janssen_fit", "janssen_l_stderr"), "janssen_kappa": ("janssen_fit", "janssen_kappa_stderr"),
            "vanel_clement_a": ("vanel_clement_fit", "vanel_clement_a_stderr"),
            "vanel_clement_l": ("vanel_clement_fit", "vanel_clement_l_stderr")}
FIGURE_NOTES = {
    1: "granwall: fig01_snapshot_<run>, side views of the slice |y| < 1 d at each stage end; pile height changes "
       "in the 'upward' table under Fig. 2 (height_move, height_relaxed).",
    2: "granwall: fig02_profiles_<run> of the original packings and of the upward runs with v_s ≥ 1e-3 d/τ: σ_zz at "
       "each stage end and series block (each the mean over its sampling interval), the original packing first; "
       "the paper's fit of each state drawn (Vanel-Clement dashed, Janssen dotted). The 'upward' table below "
       "gives σ_base before, at its minimum during the movement (with the travel there and scaled by ρgR), at "
       "the end of the movement and after relaxation.",
    3: "granwall: fig02_profiles_<run> of the upward runs slower than 1e-3 d/τ; their minimum, the travel at it "
       "and its scaled value are in the 'upward' table under Fig. 2. The 'fronts' table below follows every upward "
       "run's drop (and, where the stress comes back, its rise) band by band up the pile.",
    4: "granwall: fig04_final_profiles, the last stage-end profile of every original packing and upward run with "
       "its paper's fit; final σ_base and height change in the 'upward' table under Fig. 2.",
    5: "granwall: fig05_fits_<run>, the original packing with its Vanel-Clement fit against the relaxed packing "
       "with its Janssen fit; κ and l/R in the table below (the paper's R = 10 d; compare l/R).",
    6: "granwall: fig06_kappa, l/R and κ of the relaxed upward runs with a determined Janssen fit (± standard "
       "error), the paper's two quoted values as open squares; the numbers are in the table under Fig. 5.",
    7: "granwall: fig07_downward (σ_zz in the bottom 3 d and the base load against travel and time, log axes) and "
       "fig02_profiles_<run> of the downward runs; the table below gives the stress near the base before, at the "
       "end of the movement and after relaxation, and the share of the rise that stays.",
    8: "granwall: fig08_dz_<run> (δz histograms and r-z maps of the mean δz) of the runs with |v_s| ≥ 1e-3 d/τ; "
       "the table below gives the mean δz at the wall, 1-2 d in and in the centre, per interval.",
    9: "granwall: fig08_dz_<run> of the runs with |v_s| < 1e-3 d/τ; numbers in the table under Fig. 8.",
    10: "granwall: fig10_zeta_<run>, P(ζ) per region at each stage end (the original packing first); the table "
        "below gives each region's peak, mean and fraction at the Coulomb criterion beside the paper's statement.",
}
#: PNG stem prefix -> paper figures it can belong to.
PREFIXES = {"fig01_snapshot_": (1,), "fig02_profiles_": (2, 3, 7), "fig04_final_profiles": (4,), "fig05_fits_": (5,),
            "fig06_kappa": (6,), "fig07_downward": (7,), "fig08_dz_": (8, 9), "fig10_zeta_": (10,)}
OTHER_CAPTIONS = {
    "balance": "Force balance: vertical force through the horizontal plane from the stress (points) and from the "
               "weight above minus the wall force above (lines), mg.",
    "series": "Pile height, σ_zz near the base and packing fraction against the wall travel during the movement.",
}
# ---- formatting ------------------------------------------------------------------------------

def _fmt(v) -> str:
    return paper.num(v)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and not (isinstance(v, float) and math.isnan(v))


def mark_frame(df: pd.DataFrame, flagged: dict, label_col: str | None) -> pd.DataFrame:
    """``df`` as text: numbers with 4 significant digits, those of a flagged state (run, label)
    followed by its mark."""
    out = df.astype(object).copy()
    for i, row in df.iterrows():
        key = (row.get("run"), _state(row.get(label_col)) if label_col else None)
        for col in df.columns:
            v = row[col]
            if col in LABELS or not _is_number(v):
                out.at[i, col] = _fmt(v) if not isinstance(v, str) else v
            else:
                out.at[i, col] = paper.marked(v, key, flagged)
    return out


def _state(label) -> str | None:
    """The stage-end state of a label or an interval 'a -> b' (its end, b)."""
    return None if label is None or (isinstance(label, float) and math.isnan(label)) else str(label).split(" -> ")[-1]


# ---- tables as shown ------------------------------------------------------------------------

def runs_table(runs: pd.DataFrame, flagged: dict | None = None) -> pd.DataFrame:
    """The runs table as shown: fits as 'value ± error', an undetermined fit's numbers read
    "undetermined", a flagged state's numbers marked."""
    flagged = flagged or {}
    runs = runs.copy()
    for col, (status, _) in RUN_FITS.items():
        if status in runs and col not in runs:  # every fit of that model undetermined: no numbers at all
            runs[col] = math.nan
    shown = mark_frame(runs, flagged, "stage")
    for col, (status, err) in RUN_FITS.items():
        if col not in runs:
            continue
        for i, row in runs.iterrows():
            bad = row.get(status) == "undetermined"
            if bad or (_is_number(row[col]) and err in runs):
                key = (row["run"], row.get("stage"))
                shown.at[i, col] = paper._mark(paper.with_error(row[col], row.get(err), bad), key, flagged)
    cols = [c for c in RUN_COLUMNS if c in runs.columns]
    return shown[cols]


def fit_summary(fits: pd.DataFrame, prov: pd.DataFrame, flagged: dict) -> pd.DataFrame:
    """The stage-end fits as shown: parameters ± standard errors, 'undetermined' for a fit whose
    parameter's error exceeds its value, the paper's fit marked ★."""
    if fits is None or not len(fits) or "source" not in fits:
        return pd.DataFrame()
    radius = {} if prov is None or not len(prov) else dict(zip(prov["run"], prov["radius"]))
    out = []
    for row in fits[fits["source"] == "stage"].to_dict("records"):
        failed = isinstance(row.get("error"), str)
        bad = paper.undetermined(row, "janssen_length") or (_is_number(row.get("a")) and paper.undetermined(row, "a"))
        key, r = (row["run"], row["label"]), radius.get(row["run"], math.nan)

        def val(v, e, bad=bad, key=key):
            return "no fit" if failed else paper._mark(paper.with_error(v, e, bad), key, flagged)

        l, l_err = row.get("janssen_length", math.nan), row.get("janssen_length_stderr", math.nan)
        out.append({"run": row["run"], "label": row["label"], "model": row["model"],
                    "paper's fit": "★" if row.get("paper_fit") is True else "",
                    "l": val(l, l_err), "a": val(row["a"], row.get("a_stderr")) if _is_number(row.get("a")) else "–",
                    "kappa": val(row.get("kappa"), row.get("kappa_stderr")),
                    "l/R": val(l / r if _is_number(l) else math.nan, l_err / r if _is_number(l_err) else math.nan),
                    "saturation_stress": val(row.get("saturation_stress"), row.get("saturation_stress_stderr")),
                    "rms": paper.marked(row.get("rms"), key, flagged, 3), "n_points": _fmt(row.get("n_points")),
                    "quality": row.get("quality") or "–"})
    return pd.DataFrame(out)


def regions_table(zeta: pd.DataFrame, heights: pd.DataFrame) -> pd.DataFrame:
    """Contacts per zeta region at each stage end (rows run, label; columns bulk, wall, wall_top)."""
    if zeta is None or not len(zeta):
        return pd.DataFrame()
    counts = zeta.pivot_table(index=["run", "label"], columns="region", values="n", aggfunc="sum").reset_index()
    counts.columns.name = None
    ends = heights[heights["source"] == "stage"][["run", "label", "pile_height"]].rename(columns={"pile_height": "z0"})
    counts = counts.merge(ends, on=["run", "label"], how="left")
    cols = ["run", "label", "z0"] + [c for c in ("bulk", "wall", "wall_top") if c in counts]
    return counts[cols]


def regions_text(regions: ZetaRegions = ZetaRegions()) -> str:
    lo, hi = regions.middle
    top_lo = regions.top[0]
    return (f"Heights are fractions f = (z − base top) / (z0 − base top) of the pile above the base. "
            f"Bulk: grain-grain contacts with both grains at r < R − {regions.wall_margin:g} d and their mean height "
            f"at {lo:g} ≤ f < {hi:g} (the middle half), ζ = F_t / (μ F_n). Wall: grain-wall contacts at "
            f"{lo:g} ≤ f < {hi:g}, ζ = F_t / (μ_w F_n) (the paper's 'centre of the pile'). Wall top: grain-wall "
            f"contacts at f ≥ {top_lo:g} (the top {100 * (1 - top_lo):.0f} %, the paper's 'near the top'). A contact "
            f"is at the Coulomb criterion when ζ > {regions.coulomb:g}. Contacts with F_n ≤ 0 are left out. The paper "
            "describes its regions but does not define them; these are granwall's.")


# ---- the report's blocks -----------------------------------------------------------------------

def _table(name: str, df: pd.DataFrame) -> list[tuple]:
    """A table and its columns section."""
    if df is None or not len(df):
        return [("p", "(none)")]
    return [("table", df), ("columns", name, list(df.columns))]


def provenance_blocks(frames: dict) -> list[tuple]:
    prov = frames.get("provenance")
    if prov is None or not len(prov):
        return [("h2", "Provenance"), ("p", "(no runs)")]
    shown = prov[[c for c in ("run", "kind", "status", "packing", "particles", "radius", "timestep", "seed",
                              "protocol", "stages_run", "engine", "granwall_version", "wall_seconds") if c in prov]]
    shown = shown.assign(protocol=[provenance.run_part(t, k) for t, k in zip(shown["protocol"], shown["kind"])])
    return [("h2", "Provenance"),
            ("p", "Parameters of every run (params.json), its base as built and the engine version (manifest.json); "
                  "'varies' lists each distinct value. All runs' parameters in full: provenance.csv."),
            ("kv", provenance.summary(prov)), ("h3", "Each run")] + _table("provenance", shown)


def flag_blocks(frames: dict, flagged: dict) -> list[tuple]:
    """Flags, LAMMPS warnings, damaged files and runs not done: first, in a box."""
    validity, warnings = frames.get("validity"), frames.get("warnings")
    damaged, runs = frames.get("damaged"), frames["runs"]
    n_states = len(validity) if validity is not None else 0
    fit_only = [] if validity is None or not len(validity) else [
        (r.run, r.label, r.flags) for r in validity.itertuples(index=False)
        if r.n_flags > 0 and (r.run, r.label) not in flagged]
    not_done = runs[runs["status"] != "done"] if len(runs) else runs
    n_warn = 0 if warnings is None or not len(warnings) else int(warnings["count"].sum())
    n_damaged = 0 if damaged is None else len(damaged)
    out = [("h2", "Flags, warnings and damaged files"),
           ("box", f"{len(flagged)} of {n_states} stage-end states flagged (their numbers carry the mark below; each "
                   "reason says which numbers it affects, the others stand; a stage quiescent but for free "
                   "rattlers is not flagged: provenance counts them); "
                   f"{len(fit_only)} more with only an undetermined fit; {n_warn} LAMMPS warning lines "
                   f"({0 if not n_warn else len(warnings)} distinct) in "
                   f"{0 if not n_warn else warnings['run'].nunique()} runs; {n_damaged} damaged files; "
                   f"{len(not_done)} runs not done.")]
    if flagged:
        rows = [dict(mark=m, run=k[0], state=k[1], reason=why) for k, (m, why) in flagged.items()]
        out += [("h3", "Flagged states")] + _table("flags", pd.DataFrame(rows))
    if fit_only:
        out += [("h3", "States whose only flag is an undetermined fit"),
                ("p", "Their fits read 'undetermined' in the tables; their other numbers stand.")]
        out += _table("validity", pd.DataFrame(fit_only, columns=["run", "label", "flags"]))
    if n_warn:
        out += [("h3", "LAMMPS warnings"), ("p", "Each distinct warning of a run once, with how many lines of "
                                                 "its logs hold it.")] + _table("warnings", warnings)
    if n_damaged:
        out += [("h3", "Damaged files (those analysis steps left out)")] + _table("damaged", damaged)
    if len(not_done):
        out += [("h3", "Runs not done (listed only)")] + _table("runs", not_done[["run", "kind", "status"]])
    return out


def figure_blocks(frames: dict, figs: list[Path], flagged: dict) -> list[tuple]:
    """The paper's Figs. 1-10 in order: caption, the paper's statement, granwall's note, the
    comparison tables and the granwall figures, each captioned with its runs' own conditions and the
    paper's beside them; then the figures the paper has no match for."""
    runs = paper._indexed(frames)
    members = paper.figure_runs(runs)
    pngs = sorted(p for p in figs if p.suffix == ".png")
    placed, out = set(), [("h2", "Figures, as the paper's Figs. 1-10")]
    for number, (caption, statement) in paper.PAPER.items():
        images = _images_for(number, pngs, members, runs)
        placed |= {png for png, _ in images}
        out += [("h3", f"Fig. {number}. The paper's: {caption}"), ("paper", f"Paper: {statement}"),
                ("granwall", FIGURE_NOTES[number] + ("" if images else " No granwall figure of this kind in this "
                                                                       "analysis (no run of that kind)."))]
        for name, build in paper.TABLES.get(number, []):
            out += [("p", f"Table '{name}': {docs.TABLES[name]}.")] + _table(name, build(frames, flagged))
        out += [("img", png, _caption(png, number, shown, frames, flagged)) for png, shown in images]
    rest = [p for p in pngs if p not in placed]
    if rest:
        out.append(("h3", "Other figures"))
        for png in rest:
            caption = next((t for k, t in OTHER_CAPTIONS.items() if png.name.startswith(k)), "")
            out.append(("img", png, f"{png.stem}: {caption}"))
    return out


#: Figures across runs -> which runs they draw (the paper's figure_runs key, or a selection of v_s).
ACROSS = {"fig04_final_profiles": lambda v: v is None or v > 0, "fig06_kappa": lambda v: v is not None and v > 0,
          "fig07_downward": lambda v: v is not None and v < 0}


def _images_for(number: int, pngs: list[Path], members: dict, runs: pd.DataFrame) -> list[tuple[Path, list[str]]]:
    """(PNG, the runs it draws) of every figure that goes with paper figure ``number``, in the order
    of its runs."""
    out = []
    for prefix, numbers in PREFIXES.items():
        if number not in numbers:
            continue
        if not prefix.endswith("_"):
            out += [(p, paper.ordered(runs, ACROSS[prefix])) for p in pngs if p.stem == prefix]
            continue
        for run in members.get(number, []):
            out += [(p, [run]) for p in pngs if p.stem == f"{prefix}{paper.file_tag(run)}"]
    return out


def _caption(png: Path, number: int, shown: list[str], frames: dict, flagged: dict) -> str:
    """The caption of a granwall figure: its runs' own conditions, the paper's beside them, and the
    flagged states among its runs' last states (their points carry no mark in every figure)."""
    runs, prov = paper._indexed(frames), paper._prov(frames)
    own = [(runs.loc[r].to_dict(), prov.get(r, {})) for r in shown if r in runs.index]
    text = captions.figure_caption(png.stem, number, own)
    marks = [f"{r} ⚠{flagged[(r, runs.loc[r, 'stage'])][0]}" for r in shown
             if r in runs.index and (r, runs.loc[r, "stage"]) in flagged]
    return text + (f" Flagged (section Flags): {', '.join(marks)}." if marks and len(shown) > 1 else "")


def table_file_blocks(frames: dict) -> list[tuple]:
    """Every table file with what a row is and every column explained."""
    out = [("h2", "Table files and their columns"),
           ("p", "Each table is written as <name>.csv and <name>.parquet next to this report.")]
    for name, df in frames.items():
        out += [("h3", f"{name}.csv"), ("p", docs.TABLES.get(name, "") + f" ({len(df)} rows).")]
        out.append(("columns", name, list(df.columns)) if len(df.columns) else ("p", "(empty)"))
    return out


def blocks(frames: dict[str, pd.DataFrame], figs: list[Path]) -> list[tuple]:
    """The report's content as (kind, payload) blocks (report.render): the result first (each run
    beside the paper, then the flags), the figures, the tables, the provenance last."""
    runs = frames["runs"]
    flagged = paper.marks(frames.get("validity"))
    done = int((runs["status"] == "done").sum()) if len(runs) else 0
    out = [("h1", "granwall analysis: granular packings with moving side walls"),
           ("p", f"Reproduces {provenance.REFERENCE}. {len(runs)} runs, {done} done and analysed. Units: lengths d, "
                 "times τ, forces mg, stresses mg/d², energies mgd (d = m = g = 1).")]
    out += summary_blocks(frames, flagged) + flag_blocks(frames, flagged)
    out += figure_blocks(frames, figs, flagged)
    out += [("h2", "Runs"), ("p", "Each run at its last stage end. Fits read 'value ± standard error'; paper_fit "
                                  "names the fit the paper uses for that state.")]
    out += _table("runs", runs_table(runs, flagged) if len(runs) else runs)
    reps = frames.get("replicates")
    if reps is not None and len(reps):
        out += [("h2", "Seed replicates"),
                ("p", "Runs whose parameters differ only in the seed (the pour): each observable of the runs table "
                      "as mean, sample standard deviation and range over the seeds, the spread one pour gives. "
                      "flagged counts the members with a flag (section Flags): their numbers are in the spread.")]
        out += _table("replicates", reps)
    out += [("h2", "Fits"),
            ("p", "Both forms fitted to every stage-end profile (slabs from 3 d above the base to 1 d below the top, "
                  "ρg fixed from the measured φ). ★ marks the paper's fit for that state: Vanel-Clement, eq. (2), for "
                  "the original packing, Janssen, eq. (1), after upward motion; the figures draw that one. A fit "
                  "whose parameter's standard error exceeds its value is 'undetermined' (its rms is still given). "
                  "Every series fit: fits.csv.")]
    out += _table("fit_summary", fit_summary(frames.get("fits"), frames.get("provenance"), flagged))
    out += [("h2", "Regions"), ("p", regions_text()), ("p", "Contacts in each region at each stage end:")]
    out += _table("regions", regions_table(frames.get("zeta_summary"), frames["heights"]))
    out += _other_tables(frames, flagged) + provenance_blocks(frames) + table_file_blocks(frames)
    return out


def _other_tables(frames: dict, flagged: dict) -> list[tuple]:
    out = []
    balance = frames["force_balance"]
    if len(balance):
        cols = [c for c in ("run", "label", "time", "travel", "closure_rms", "closure_rms_slab", "weight", "wall_fz",
                            "base_load", "floor_load", "floor_contacts", "support_residual") if c in balance.columns]
        out += [("h2", "Force balance at stage ends"),
                ("p", "Each support measured on its own; at rest weight = wall_fz + base_load + floor_load.")]
        out += _table("force_balance", mark_frame(balance[balance["source"] == "stage"][cols], flagged, "label"))
    dz = frames["dz_stats"]
    if len(dz):
        out += [("h2", "Displacements δz (d)")] + _table("dz_stats", mark_frame(dz, flagged, "interval"))
    return out


def write_pages(frames: dict[str, pd.DataFrame], figs: list[Path], folder: Path) -> list[Path]:
    """Write report.md and report.html into ``folder`` (figures already there); return their paths."""
    content = blocks(frames, figs)
    md, htm = folder / "report.md", folder / "report.html"
    md.write_text(markdown(content))
    htm.write_text(page(content))
    return [md, htm]
