"""``analyze``: every run under OUTDIR -> tidy tables, paper-style figures, report.md/.html.

Run folders are only read. Everything is written under the analysis folder (OUTDIR/analysis by
default): first into a staging folder inside it, then moved into place file by file with
os.replace, so a reader never sees half a file. ``index.json`` lists the files and a fingerprint
of the inputs (every run file's size and mtime, and the analysis code): a rerun on unchanged
inputs returns at once; files an older index listed and this analysis did not write are removed.
Units: lengths d, times tau, forces mg, stresses mg/d^2.
"""

from __future__ import annotations

import hashlib
import json
import math
import multiprocessing as mp
import os
import shutil
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from granwall.analysis.readers import ANALYSIS, discover_runs
from granwall.runfolder import RunFolderError

#: Packages whose source enters the fingerprint (a code change re-analyses): the analysis and this report.
CODE = [Path(__file__).resolve().parents[1] / "analysis", Path(__file__).resolve().parent]


def analyze(outdir: Path, out: Path | None = None, force: bool = False, jobs: int = 1, pdf: bool = False) -> Path:
    """Analyse every run under ``outdir``; write tables (CSV + Parquet), figures (PNG; PDF too with ``pdf``),
    report.md and report.html into ``out`` (default OUTDIR/analysis) and return that folder.
    Runs whose status is not "done" are listed in the runs table but not analysed. Unchanged
    inputs (see the module doc) are not analysed again unless ``force``. ``jobs``: processes that
    draw the figures.

    The report opens with the result: each run's headline numbers beside the paper's
    (report.summary), then the flags, the figures, the tables and the provenance last. A layer
    above adds its own section to the finished pages (granwall.study.claims_report.attach puts the
    claims right after the result): the report never imports study."""
    outdir = Path(outdir)
    out = Path(out) if out is not None else outdir / ANALYSIS
    runs = {r.name: r for r in discover_runs(outdir) if r.path.resolve() != out.resolve()}
    if not runs:
        raise RunFolderError(f"{outdir}: no run folders to analyse (folders holding a manifest.json)")
    stamp = fingerprint(runs.values()) + (":pdf" if pdf else "")
    if not force and _up_to_date(out, stamp):
        return out
    out.mkdir(parents=True, exist_ok=True)
    clean_staging(out)
    staging = out / f".staging-{os.getpid()}"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir()
    from granwall.report.pages import write_pages  # noqa: PLC0415 - heavy imports only when there is work
    from granwall.report.provenance import provenance  # noqa: PLC0415
    from granwall.report.logs import warning_counts  # noqa: PLC0415
    from granwall.analysis.collect import collect  # noqa: PLC0415
    from granwall.analysis.replicates import replicates  # noqa: PLC0415

    try:
        c = collect(runs)
        from granwall.report import figures  # noqa: PLC0415 - matplotlib only when drawing

        figures.FORMATS = ("png", "pdf") if pdf else ("png",)
        figs = draw(c, staging, jobs)
        frames = c.frames() | {"provenance": provenance(runs)}
        frames["warnings"] = warning_counts(runs, frames["warnings"])  # a count per distinct warning
        frames["replicates"] = replicates(frames["runs"], {n: r.params for n, r in runs.items()})
        files = [p for name, df in frames.items() for p in write_table(df, staging / name)]
        files += write_pages(frames, figs, staging)
        publish(staging, out, files + figs, stamp)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return out


def fingerprint(runs) -> str:
    """sha256 over each run file's name, size and mtime, the analysis code's source and the git
    commit of the code (the report names it)."""
    from granwall.report.provenance import git_commit  # noqa: PLC0415

    h = hashlib.sha256(git_commit().encode())
    for run in sorted(runs, key=lambda r: r.name):
        for f in sorted(run.path.iterdir()):
            if f.is_file():
                st = f.stat()
                h.update(f"{run.name}/{f.name}:{st.st_size}:{st.st_mtime_ns}\n".encode())
    for package in CODE:
        for source in sorted(package.rglob("*.py")):
            h.update(source.read_bytes())
    return h.hexdigest()


def clean_staging(out: Path) -> None:
    """Remove the staging folders of analyses that were killed (their process is gone)."""
    from granwall.runfolder.integrity import alive  # noqa: PLC0415

    for old in out.glob(".staging-*"):
        pid = old.name.removeprefix(".staging-")
        if old.is_dir() and not (pid.isdigit() and alive(int(pid))):
            shutil.rmtree(old, ignore_errors=True)


def read_index(out: Path, note: bool = True) -> dict:
    """The analysis' index.json ({} when there is none); a damaged one reads as {} with a note
    on stderr (the analysis is made again and the index rewritten)."""
    index = out / "index.json"
    try:
        data = json.loads(index.read_text())
    except FileNotFoundError:
        return {}
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        data = f"not readable JSON ({exc})"
    if isinstance(data, dict) and isinstance(data.get("files", []), list):
        return data
    why = data if isinstance(data, str) else f"holds a {type(data).__name__}, not the index"
    if note:
        print(f"note: {index} is damaged ({why}): analysing again and rewriting it", file=sys.stderr)
    return {}


def _up_to_date(out: Path, stamp: str) -> bool:
    data = read_index(out)
    return bool(data) and data.get("fingerprint") == stamp and all((out / str(n)).exists()
                                                                  for n in data.get("files", []))


def _safe(name: str) -> str:
    """A run name as it appears in figure file names (report.paper.file_tag)."""
    from granwall.report.paper import file_tag  # noqa: PLC0415

    return file_tag(name)


def draw(c, folder: Path, jobs: int = 1) -> list[Path]:
    """Every figure of analysis.collect.Collector ``c``: per run (Figs. 1, 2/3/7 profiles, 5, 8/9, 10,
    force balance), then across runs (Figs. 4, 6, 7 and the series). Profiles carry the fit the
    paper uses for their state (runs table ``paper_fit``). With ``jobs`` > 1 the runs' figures are
    drawn by that many forked processes (matplotlib draws on one core; the figures are most of an
    analysis' time)."""
    names = [*c.ends, None]  # None: the figures across runs
    if jobs > 1 and len(names) > 2 and "fork" in mp.get_all_start_methods():
        global _DRAWING
        _DRAWING = c
        try:
            with ProcessPoolExecutor(min(jobs, len(names)), mp_context=mp.get_context("fork")) as pool:
                drawn = list(pool.map(_forked_figures, names, [folder] * len(names)))
        finally:
            _DRAWING = None
    else:
        drawn = [_figures(c, name, folder) for name in names]
    return [p for paths in drawn for p in paths]


#: The Collector a forked figure process draws from (set only while draw's pool runs).
_DRAWING = None


def _forked_figures(name: str | None, folder: Path) -> list[Path]:
    return _figures(_DRAWING, name, folder)


def _figures(c, name: str | None, folder: Path) -> list[Path]:
    """The figures of run ``name``, or the figures across runs for None."""
    from granwall.report import figures  # noqa: PLC0415 - matplotlib only when drawing

    if name is None:
        return _summary_figures(c, folder)
    out, ends = [], c.ends[name]
    runs = {r["run"]: r for r in c.rows["runs"]}
    row, tag = runs[name], _safe(name)
    title = f"{name}: {figures.velocity_text(row.get('wall_velocity'))}"
    out += _profile_figures(c, name, ends, folder, tag, title)
    out += _fit_figure(c, name, folder, tag)
    if name in c.dz:
        snaps, panels, z0 = c.dz[name]
        band = max(2.0, min(10.0, z0 / 4.0))
        titled = [(_state_title(c, name, label), snap) for label, snap in snaps]
        out += figures.snapshot(titled, snaps[0][1], c.setups[name].radius, folder / f"fig01_snapshot_{tag}", band)
        if panels:
            ends_at = [p["label"].split(" $\\to$ ")[-1] for p in panels]  # 'a $\\to$ b': the state b
            panels = [p | {"label": p["label"] + flag_mark(c, name, b)} for p, b in zip(panels, ends_at)]
            out += figures.dz_figure(panels, c.setups[name].radius, folder / f"fig08_dz_{tag}", title)
    panels = [{"label": f"{name}: {lb}{flag_mark(c, name, lb)}", "hists": h}
              for lb, h in c.zeta.get(name, {}).items()]
    parent = row.get("packing")
    if panels and parent in c.zeta and row.get("kind") == "motion":
        panels = [{"label": f"{parent}: {lb} (original){flag_mark(c, parent, lb)}", "hists": h}
                  for lb, h in list(c.zeta[parent].items())[-1:]] + panels
    if panels:
        out += figures.zeta_figure(panels, folder / f"fig10_zeta_{tag}")
    return out


def _state_title(c, name: str, label: str) -> str:
    """A snapshot's title: 'settle' or 'packing-…: settle' (the packing a motion starts from, with a
    space to wrap at), with the state's flag mark."""
    run, _, state = label.rpartition(":")
    return f"{run}: {state}{flag_mark(c, run, state)}" if run else f"{label}{flag_mark(c, name, label)}"


def flag_mark(c, run: str, label: str) -> str:
    """' ⚠F<k>' for a flagged stage-end state (the mark the report's tables give it), else ''."""
    import pandas as pd  # noqa: PLC0415

    from granwall.report.paper import marks  # noqa: PLC0415

    found = marks(pd.DataFrame(c.rows["validity"])).get((run, label))
    return f" ⚠{found[0]} (flagged)" if found else ""


def original_end(c, name: str):
    """(packing name, label, (profile, z0, fits)) of the original packing a motion run starts from."""
    row = next((r for r in c.rows["runs"] if r["run"] == name), {})
    parent = row.get("packing")
    ends = c.ends.get(parent) or {}
    if row.get("kind") != "motion" or not ends:
        return None
    label = list(ends)[-1]
    return parent, label, ends[label]


def _original_curve(c, name: str) -> list[dict]:
    """The original packing's last stage-end profile as the first curve of a motion run's profiles
    (the paper's profile 1), with its Vanel-Clement fit."""
    found = original_end(c, name)
    if found is None:
        return []
    parent, label, (prof, z0, fitted) = found
    prof = prof[prof["z"] <= z0 + 2.0]
    return [dict(z=prof["z"], sigma_zz=prof["sigma_zz"], force_stress=prof["force_stress"],
                 force_balance=prof["force_balance"],
                 label=f"original packing ({parent}: {label} end){flag_mark(c, parent, label)}",
                 source="original", fit=fitted, fit_model="vanel_clement")]


def _profile_figures(c, name: str, ends: dict, folder: Path, tag: str, title: str) -> list[Path]:
    import pandas as pd  # noqa: PLC0415

    from granwall.report import figures  # noqa: PLC0415

    rows = pd.DataFrame([r for r in c.rows["profiles"] if r["run"] == name])
    if rows.empty:
        return []
    model = next((r.get("paper_fit") for r in c.rows["runs"] if r["run"] == name), None)
    z_top = max(e[1] for e in ends.values()) + 2.0 if ends else rows["z"].max()
    rows = rows[rows["z"] <= z_top]
    curves = _original_curve(c, name)
    for (source, label, block), g in rows.groupby(["source", "label", "block"], sort=False):
        t, travel = g["time_since_move"].iloc[0], g["travel"].iloc[0]
        text = (f"{label} end{flag_mark(c, name, label)}" if source == "stage"
                else f"t = {t:.3g} $\\tau$, $\\Delta z$ = {travel:.3g} $d$")
        curves.append(dict(z=g["z"], sigma_zz=g["sigma_zz"], force_stress=g["force_stress"],
                           force_balance=g["force_balance"], label=text, source=source, travel=travel,
                           fit=ends[label][2] if source == "stage" and label in ends else None, fit_model=model))
    base = c.setups[name].base_top
    number = figure_number(c, name)
    out = figures.profiles(curves, folder / f"fig02_profiles_{tag}", f"Fig. {number} style: {title}", base)
    stage_curves = [cv for cv in curves if cv["source"] == "stage"]
    return out + figures.balance_figure(stage_curves, folder / f"balance_{tag}", title, base)


def figure_number(c, name: str) -> str:
    """The paper's figure a run's profiles belong with: 2 (original packing, fast upward), 3
    (upward slower than 1e-3 d/tau), 7 (downward)."""
    from granwall.report.paper import SLOW  # noqa: PLC0415

    v = next((r.get("wall_velocity") for r in c.rows["runs"] if r["run"] == name), None)
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "2"
    return "7" if v < 0 else ("3" if v < SLOW else "2")


def _fit_figure(c, name: str, folder: Path, tag: str) -> list[Path]:
    """Fig. 5 of an upward run: its original packing with the Vanel-Clement fit against the same
    packing after the movement and relaxation with the Janssen fit."""
    from granwall.report import figures  # noqa: PLC0415

    row = next((r for r in c.rows["runs"] if r["run"] == name), {})
    ends, found = c.ends.get(name) or {}, original_end(c, name)
    if found is None or not (row.get("wall_velocity") or 0) > 0 or not ends:
        return []
    label = list(ends)[-1]
    prof, z0, fitted = ends[label]
    prof = prof[prof["z"] <= z0 + 2.0]
    curves = _original_curve(c, name) + [dict(z=prof["z"], sigma_zz=prof["sigma_zz"], fit=fitted, fit_model="janssen",
                                              label=f"after the movement: {label} end{flag_mark(c, name, label)}")]
    title = f"Fig. 5 style: {name}: {figures.velocity_text(row.get('wall_velocity'))}"
    return figures.profiles(curves, folder / f"fig05_fits_{tag}", title, c.setups[name].base_top)


def downward(row: dict | None) -> bool:
    """A run whose wall moves down (v_s < 0)."""
    v = (row or {}).get("wall_velocity")
    return v is not None and v < 0


def _summary_figures(c, folder: Path) -> list[Path]:
    """Across runs: fig04 (final profiles) and fig06 (l, kappa) of the original packings and the
    upward moves, the series of the upward moves, and fig07 for the downward moves alone (their
    base stresses reach ~100x the others: on shared linear axes they would flatten them)."""
    from granwall.report import figures  # noqa: PLC0415

    out, runs = [], {r["run"]: r for r in c.rows["runs"]}
    curves = []
    for name, ends in c.ends.items():
        if ends and not downward(runs.get(name)):
            last = list(ends)[-1]
            prof, z0, fitted = ends[last]
            prof = prof[prof["z"] <= z0 + 2.0]
            curves.append(dict(z=prof["z"], sigma_zz=prof["sigma_zz"], fit=fitted, run=name,
                               wall_velocity=runs[name].get("wall_velocity"), flagged=bool(flag_mark(c, name, last)),
                               fit_model=runs[name].get("paper_fit"),
                               label=f"{name}: {figures.velocity_text(runs[name].get('wall_velocity'))}"
                                     f"{flag_mark(c, name, last)}"))
    if curves:
        out += figures.profiles(curves, folder / "fig04_final_profiles",
                                "Fig. 4 style: final profiles, original packings and upward moves (downward: fig07)")
    moved = [dict(wall_velocity=r["wall_velocity"], janssen_length=r.get("janssen_l"),
                  janssen_length_stderr=r.get("janssen_l_stderr"), kappa=r.get("janssen_kappa"),
                  kappa_stderr=r.get("janssen_kappa_stderr"), radius=c.setups[r["run"]].radius,
                  run=r["run"], flagged=bool(flag_mark(c, r["run"], str(r.get("stage")))))
             for r in c.rows["runs"] if r.get("wall_velocity") and not downward(r) and r.get("janssen_l") is not None
             and not (isinstance(r.get("janssen_l"), float) and math.isnan(r["janssen_l"])) and r["run"] in c.setups]
    if moved:
        out += figures.kappa_plot(moved, folder / "fig06_kappa")
    up = [r | {"label": r["run"], "flagged": bool(flag_mark(c, r["run"], "move_wall"))}  # styled by run and flag
          for r in c.series if not downward(r)]
    if up:
        out += figures.series_figure(up, folder / "series_heights")
    label = lambda r: (f"{r['run']} ({figures.velocity_text(r['wall_velocity'])})"  # noqa: E731 - flagged, all
                       f"{flag_mark(c, r['run'], 'move_wall')}")
    down = [r | {"label": label(r)} for r in c.series if downward(r)]
    if down:
        ends = [dict(label=label(runs[h["run"]] | {"run": h["run"]}), travel=h["travel"],
                     sigma_bottom=h["sigma_bottom"], base_fraction=b["base_fraction"])
                for h, b in zip(c.rows["heights"], c.rows["force_balance"])
                if h["source"] == "stage" and h["label"].startswith("relax") and downward(runs.get(h["run"]))]
        out += figures.downward_figure(down, ends, folder / "fig07_downward")
    return out


def write_table(df, stem: Path) -> list[Path]:
    """``stem``.csv and ``stem``.parquet of ``df`` (mixed object columns stored as text)."""
    df = df.copy()
    for col in df.columns:
        if df[col].dtype == object:
            df[col] = df[col].map(lambda v: v if v is None or isinstance(v, str) else str(v))
    df.to_csv(stem.with_suffix(".csv"), index=False)
    df.to_parquet(stem.with_suffix(".parquet"), index=False)
    return [stem.with_suffix(".csv"), stem.with_suffix(".parquet")]


def publish(staging: Path, out: Path, files: list[Path], stamp: str) -> None:
    """Move the staged files into ``out`` (atomic per file), drop files only the old index lists,
    then write the new index (last, so an interrupted publish is redone next time)."""
    names = sorted({p.name for p in files})
    index = out / "index.json"
    old = {str(n) for n in read_index(out, note=False).get("files", [])}
    for name in names:
        os.replace(staging / name, out / name)
    for name in old - set(names):
        if Path(name).name == name:  # only plain names of this folder
            (out / name).unlink(missing_ok=True)
    tmp = staging / "index.json"
    tmp.write_text(json.dumps({"fingerprint": stamp, "files": names}, indent=1) + "\n")
    os.replace(tmp, index)
