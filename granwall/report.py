"""``analyze``: every run under OUTDIR -> tidy tables, paper-style figures and report.md/.html.

Only OUTDIR/analysis (or ``out``) is written, each file first into a staging folder inside it and
then moved into place with os.replace; run folders are only read. Files a previous analysis
listed in ``index.json`` and this one did not write are removed. Units: d, tau, mg, mg/d^2.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from . import figures
from . import observables as obs
from .readers import ANALYSIS, Run, discover_runs, read_atoms, read_pairs, read_profile, read_snapshot, thermo_at
from .report_pages import write_pages

TABLES = ["runs", "profiles", "force_balance", "heights", "fits", "zeta_hist", "zeta_summary",
          "dz_stats", "dz_hist", "dz_map"]
DZ_EDGES = np.arange(-10.0, 10.01, 0.25)


class Collector:
    """Rows of every table, and the figure inputs, gathered over the runs."""

    def __init__(self):
        self.rows = {name: [] for name in TABLES}
        self.final = {}  # run name -> (profile, fit dict) of its last stage
        self.series = []  # rows for the series figure

    def add(self, table: str, rows) -> None:
        self.rows[table].extend(rows if isinstance(rows, list) else [rows])

    def frames(self) -> dict[str, pd.DataFrame]:
        return {k: pd.DataFrame(v) for k, v in self.rows.items()}


def stage_travel(run: Run, label: str) -> float:
    """Wall displacement Delta z (d) accumulated by the end of stage ``label``."""
    travel, moves = 0.0, iter(s for s in run.params.get("protocol", []) if s.get("stage") == "move_wall")
    for s in run.stages:
        if s.get("kind") == "move_wall":
            m = next(moves, None)
            if m:
                duration = m["time"] if m.get("time") else m["distance"] / abs(m["wall_velocity"])
                travel += m["wall_velocity"] * duration
        if s.get("label") == label:
            break
    return travel


def profile_blocks(run: Run):
    """(source, label, block, step, time tau, travel d, table) of every stage end and series block."""
    v = run.wall_velocity or 0.0
    for label in run.labels():
        path, stage = run.file(label, "profile.dat"), run.stage(label) or {}
        if path.exists():
            block = read_profile(path)[-1]
            yield "stage", label, -1, block.step, stage.get("time", math.nan), stage_travel(run, label), block.table
    series = run.file("move_wall", "series.dat")
    if series.exists():
        blocks = read_profile(series)
        for k, block in enumerate(blocks):
            t = (block.step - blocks[0].step) * run.timestep
            yield "series", "move_wall", k, block.step, t, v * t, block.table


def analyze_profiles(run: Run, setup: obs.Setup, c: Collector) -> dict:
    """Profiles, force balance, heights and fits of one run; returns {label: (profile, z0, fits)}."""
    ends = {}
    for source, label, k, step, t, travel, table in profile_blocks(run):
        key = dict(run=run.name, source=source, label=label, block=k, step=step, time=t, travel=travel)
        prof = obs.stress_profile(table, setup)
        z0 = obs.pile_height(prof, setup)
        phi = obs.packing_fraction(prof, setup, z0)
        c.add("profiles", [key | r for r in prof.to_dict("records")])
        thermo = thermo_at(run.log, step)
        c.add("force_balance", key | obs.closure(prof, setup, z0) | obs.loads(prof, setup, thermo))
        sigma_base = _sigma_base(prof, setup)
        c.add("heights", key | dict(pile_height=z0, packing_fraction=phi, sigma_base=sigma_base,
                                    log_z_max=float(thermo.get("v_z_max", math.nan))))
        fitted = obs.fit_profile(prof, setup, z0, phi) if math.isfinite(z0) else {}
        for model, fit in fitted.items():
            c.add("fits", key | ({"model": model, "error": fit} if isinstance(fit, str) else fit.to_dict()))
        if source == "stage":
            ends[label] = (prof, z0, fitted)
        else:
            c.series.append(dict(label=f"{run.name} ({figures.velocity_text(run.wall_velocity)})", travel=travel,
                                 pile_height=z0, sigma_base=sigma_base, packing_fraction=phi))
    return ends


def _sigma_base(prof: pd.DataFrame, setup: obs.Setup) -> float:
    """Mean sigma_zz (mg/d^2) over the 5 d from 1 d above the base top: the saturation stress."""
    try:
        return obs.fits.saturation_stress_estimate(prof["z"], prof["sigma_zz"], setup.base_top + 1.0)
    except ValueError:
        return math.nan


def analyze_contacts(run: Run, setup: obs.Setup, ends: dict, c: Collector) -> dict:
    """zeta histograms and summaries at every stage end with an atoms dump; {label: {region: hist}}."""
    regions, panels = obs.ZetaRegions(), {}
    for label, (_, z0, _) in ends.items():
        atoms_path, pairs_path = run.file(label, "atoms.dump"), run.file(label, "pairs.dump")
        if not atoms_path.exists() or not math.isfinite(z0):
            continue
        atoms = read_atoms(atoms_path)
        pairs = read_pairs(pairs_path) if pairs_path.exists() else None
        panels[label] = {}
        for region, zeta in obs.zeta_sets(pairs, atoms, setup, z0, regions).items():
            hist = obs.histogram(zeta, obs.ZETA_EDGES)
            panels[label][region] = hist
            key = dict(run=run.name, label=label, region=region)
            c.add("zeta_hist", [key | r for r in hist.to_dict("records")])
            c.add("zeta_summary", key | obs.zeta_summary(zeta, regions.coulomb))
    return panels


def snapshots(run: Run, runs: dict[str, Run]) -> list[tuple[str, Path]]:
    """(label, atoms dump) at each stage boundary: the packing's settle end first for a motion run."""
    chain = []
    parent = runs.get(run.manifest.get("packing") or "")
    if run.kind == "motion" and parent is not None:
        chain += [(f"{parent.name}:{lb}", parent.file(lb, "atoms.dump")) for lb in parent.labels()[-1:]]
    chain += [(lb, run.file(lb, "atoms.dump")) for lb in run.labels()]
    return [(lb, p) for lb, p in chain if p.exists()]


def analyze_motion(run: Run, setup: obs.Setup, chain, z0: float, c: Collector) -> list[dict]:
    """dz statistics, histograms and r-z maps between consecutive snapshots; figure panels."""
    snaps = [(label, read_snapshot(path)) for label, path in chain]
    cuts = obs.dz_cuts(setup, z0)
    panels = []
    for (a, before), (b, after) in zip(snaps, snaps[1:]):
        disp = obs.displacements(before, after)
        key = dict(run=run.name, interval=f"{a} -> {b}", z_start_min=cuts[0])
        c.add("dz_stats", key | obs.dz_statistics(disp, cuts[0]))
        hist = obs.histogram(disp.loc[disp["z0"] >= cuts[0], "dz"], DZ_EDGES)
        dzmap = obs.dz_map(disp, setup.radius, cuts)
        c.add("dz_hist", [key | r for r in hist.to_dict("records")])
        c.add("dz_map", [key | r for r in dzmap.to_dict("records")])
        panels.append({"label": f"{a} $\\to$ {b}", "hist": hist, "map": dzmap})
    return [{"snaps": snaps}] + panels


def run_row(run: Run, ends: dict, zeta: dict, c: Collector) -> dict:
    """One row of the runs table: wall velocity, fits, kappa, closure and zeta means of the last stage."""
    row = dict(run=run.name, kind=run.kind, status=run.status, packing=run.manifest.get("packing"),
               wall_velocity=run.wall_velocity, move_time=run.move_time)
    if run.status != "done" or not ends:
        return row
    label = list(ends)[-1]
    prof, z0, fitted = ends[label]
    balance = next(r for r in reversed(c.rows["force_balance"]) if r["run"] == run.name and r["label"] == label
                   and r["source"] == "stage")
    heights = next(r for r in reversed(c.rows["heights"]) if r["run"] == run.name and r["label"] == label)
    row.update(stage=label, travel=stage_travel(run, label), pile_height=z0,
               packing_fraction=heights["packing_fraction"], sigma_base=heights["sigma_base"],
               closure_rms=balance["closure_rms"], wall_fraction=balance["wall_fraction"])
    for model, fit in fitted.items():
        if not isinstance(fit, str):
            row[f"{model}_l"] = fit.params["janssen_length"]
            row[f"{model}_kappa"] = fit.kappa
            row[f"{model}_rms"] = fit.rms
            if model == "vanel_clement":
                row["vanel_clement_a"] = fit.params["a"]
    for s in c.rows["zeta_summary"]:
        if s["run"] == run.name and s["label"] == label:
            row[f"zeta_{s['region']}"] = s["mean"]
            row[f"coulomb_{s['region']}"] = s["coulomb_fraction"]
    state = run.stage(label) or {}
    row.update(quiescent=state.get("quiescent"), ke_pp=state.get("ke_pp"))
    return row


def analyze_run(run: Run, runs: dict[str, Run], c: Collector, staging: Path) -> list[Path]:
    """All tables and figures of one finished run; returns the figure paths."""
    setup = obs.Setup.from_run(run)
    ends = analyze_profiles(run, setup, c)
    zeta = analyze_contacts(run, setup, ends, c)
    c.add("runs", run_row(run, ends, zeta, c))
    if ends:
        prof, z0, fitted = ends[list(ends)[-1]]
        c.final[run.name] = (run, prof, fitted)
    out, tag = [], _safe(run.name)
    z0 = next((v[1] for v in ends.values() if math.isfinite(v[1])), math.nan)
    chain = snapshots(run, runs)
    if chain and math.isfinite(z0):
        snap, *panels = analyze_motion(run, setup, chain, z0, c)
        band = max(2.0, min(10.0, (z0 - setup.base_top) / 4))
        out += figures.snapshot(snap["snaps"], snap["snaps"][0][1], setup.radius, staging / f"fig01_snapshot_{tag}",
                                band=band)
        if panels:
            out += figures.dz_figure(panels, setup.radius, staging / f"fig08_dz_{tag}",
                                     f"{run.name}: {figures.velocity_text(run.wall_velocity)}")
    if zeta:
        out += figures.zeta_figure([{"label": f"{run.name}: {lb}", "hists": h} for lb, h in zeta.items()],
                                   staging / f"fig10_zeta_{tag}")
    out += _profile_figures(run, ends, c, staging, tag)
    return out


def _profile_figures(run: Run, ends: dict, c: Collector, staging: Path, tag: str) -> list[Path]:
    rows = pd.DataFrame([r for r in c.rows["profiles"] if r["run"] == run.name])
    if rows.empty:
        return []
    title = f"{run.name}: {figures.velocity_text(run.wall_velocity)}"
    curves = []
    for (source, label, block), g in rows.groupby(["source", "label", "block"], sort=False):
        t, travel = g["time"].iloc[0], g["travel"].iloc[0]
        name = f"{label} end" if source == "stage" else f"t = {t:.3g} $\\tau$, $\\Delta z$ = {travel:.3g} $d$"
        curves.append(dict(z=g["z"], sigma_zz=g["sigma_zz"], force_stress=g["force_stress"],
                           force_balance=g["force_balance"], label=name,
                           fit=ends.get(label, (None, None, {}))[2] if source == "stage" else None))
    out = figures.profiles(curves, staging / f"fig02_profiles_{tag}", title)
    stage_curves = [cv for cv in curves if cv["label"].endswith(" end")]
    return out + figures.balance_figure(stage_curves, staging / f"balance_{tag}", title)


def _safe(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name)


def _summary_figures(c: Collector, staging: Path) -> list[Path]:
    out = []
    if c.final:
        curves = [dict(z=prof["z"], sigma_zz=prof["sigma_zz"], fit=fitted,
                       label=f"{name}: {figures.velocity_text(run.wall_velocity)}")
                  for name, (run, prof, fitted) in c.final.items()]
        out += figures.profiles(curves, staging / "fig04_final_profiles", "final (relaxed) profiles")
    moved = [r | {"janssen_length": r.get("janssen_l"), "kappa": r.get("janssen_kappa")}
             for r in c.rows["runs"] if r.get("wall_velocity") and r.get("janssen_l") is not None]
    if moved:
        out += figures.kappa_plot(moved, staging / "fig06_kappa")
    if c.series:
        out += figures.series_figure(c.series, staging / "series_heights")
    return out


def analyze(outdir: Path, out: Path | None = None) -> Path:
    """Analyse every run under ``outdir``; write tables (CSV + Parquet), figures (PNG + PDF),
    report.md and report.html into ``out`` (default OUTDIR/analysis); return that folder.
    Runs whose status is not "done" are listed in the runs table but not analysed."""
    outdir = Path(outdir)
    out = Path(out) if out is not None else outdir / ANALYSIS
    out.mkdir(parents=True, exist_ok=True)
    staging = out / f".staging-{os.getpid()}"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir()
    try:
        runs = {r.name: r for r in discover_runs(outdir) if r.path.resolve() != out.resolve()}
        c, figs = Collector(), []
        for run in runs.values():
            if run.status == "done":
                figs += analyze_run(run, runs, c, staging)
            else:
                c.add("runs", run_row(run, {}, {}, c))
        figs += _summary_figures(c, staging)
        frames = c.frames()
        written = [p for name, df in frames.items() for p in _write_table(df, staging / name)]
        written += write_pages(frames, figs, staging)
        _publish(staging, out, written + figs)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return out


def _write_table(df: pd.DataFrame, stem: Path) -> list[Path]:
    df = df.copy()
    for col in df.columns:
        if df[col].dtype == object:
            df[col] = df[col].map(lambda v: v if v is None or isinstance(v, str) else str(v))
    df.to_csv(stem.with_suffix(".csv"), index=False)
    df.to_parquet(stem.with_suffix(".parquet"), index=False)
    return [stem.with_suffix(".csv"), stem.with_suffix(".parquet")]


def _publish(staging: Path, out: Path, files: list[Path]) -> None:
    """Move the staged files into ``out`` (atomic per file); drop files only the old index lists."""
    names = sorted({p.name for p in files})
    index = out / "index.json"
    old = set(json.loads(index.read_text()).get("files", [])) if index.exists() else set()
    for name in names:
        os.replace(staging / name, out / name)
    for name in old - set(names):
        (out / name).unlink(missing_ok=True)
    tmp = staging / "index.json"
    tmp.write_text(json.dumps({"files": names}, indent=1) + "\n")
    os.replace(tmp, index)
