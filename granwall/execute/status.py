"""The status of an output folder: one row per run folder, with what its campaign renders today."""

from __future__ import annotations

from datetime import datetime, timezone
from pathlib import Path

from rich.table import Table

from granwall.execute.monitor import parse_log, progress
from granwall.execute.progress import expected_steps
from granwall.model.campaign import Campaign, CampaignError, from_dict
from granwall.runfolder import DamagedFile, Identity, Outdir, RunFolder, RunFolderError
from granwall.runfolder.files import CAMPAIGN, JOB, read_json


def status_table(outdir: Path) -> Table:
    """One row per run folder under ``outdir``; runs whose campaign renders them differently
    today are 'stale', runs the outdir's campaign no longer lists say so."""
    out = Outdir(outdir)
    table = Table(title=f"granwall runs in {outdir}")
    for col in ("run", "kind", "packing", "state", "stage", "progress", "elapsed", "note"):
        table.add_column(col, overflow="fold")
    campaign = owner(out)
    current, members = current_identities(campaign, out.path), out.members()
    expected = expected_steps(campaign) if campaign else {}
    for folder in out.folders():
        row = _row(folder, current.get(folder.name), expected.get(folder.name))
        if members is not None and folder.name not in members:
            row[-1] = ("not in the campaign now; " + row[-1]).strip("; ")
        row.insert(2, packing_cell(folder, campaign))
        table.add_row(*row)
    return table


def packing_cell(folder: RunFolder, campaign: Campaign | None) -> str:
    """The packing a run starts from (a motion run) or what sets this packing apart (the sweep's
    packing axes, e.g. 'seed=11'), so runs that share a pile read as such."""
    if folder.name.startswith("packing-"):
        return campaign.packing_label(folder.name.removeprefix("packing-")) if campaign else ""
    try:
        packing = folder.manifest().packing or ""
    except (DamagedFile, RunFolderError):
        return ""
    label = campaign.packing_label(packing.removeprefix("packing-")) if campaign and packing else ""
    return f"{packing} ({label})" if label else packing


def owner(out: Outdir) -> Campaign | None:
    """The campaign that owns the outdir (campaign.json), None when unknown or unreadable."""
    try:
        return from_dict((out.record() or {}).get("source"), source=str(out.path / CAMPAIGN))
    except (CampaignError, DamagedFile):
        return None


def current_identities(campaign: Campaign | None, outdir: Path) -> dict[str, Identity]:
    """What ``campaign``'s runs are today, by folder name, without rendering a deck (today's
    parameters and versions; the deck as recorded: ``granwall run`` and ``render`` compare the
    deck too); {} if unknown."""
    from granwall.execute.pipeline import unrendered_identity

    if campaign is None:
        return {}
    found, packings = {}, {}
    for run in campaign.runs:
        if run.packing_folder not in packings:
            packings[run.packing_folder] = unrendered_identity(run, "packing", outdir)
        found[run.packing_folder] = packings[run.packing_folder]
        if run.has_motion:
            found[run.folder] = unrendered_identity(run, "motion", outdir, packings[run.packing_folder])
    return {k: v for k, v in found.items() if v is not None}


def _row(folder: RunFolder, current: Identity | None, expected: dict | None) -> list[str]:
    status = folder.state(current)
    if status.startswith("damaged"):
        return [folder.name, "", "damaged", "", "", "", status.removeprefix("damaged: ")]
    m = folder.manifest().model_dump(mode="json")
    state = parse_log(folder.log) if status == "running" else None
    stage, frac = progress(state, expected) if state else ("", 1.0 if status == "done" else 0.0)
    notes = []
    if status == "stale":
        notes.append("stale: " + ", ".join(RunFolder.stale_parts(folder.manifest(), current)) + " changed")
    if m.get("stopped") and status == "interrupted":
        notes.append(m["stopped"] + "; continue with --resume")
    if m.get("error"):
        notes.append(f"{m['error']['stage']}: {m['error']['reason']}"[:80])
    elif folder.manifest().quiescence_note():
        notes.append(folder.manifest().quiescence_note())
    if m.get("flags"):
        notes.append("flags: " + "; ".join(m["flags"]))
    if m.get("warnings"):
        notes.append(warning_note(m["warnings"], folder.warning_lines()))
    note = "; ".join(notes)
    job = read_json(folder.file(JOB))
    if job:
        state = job_state(job) if status in ("pending", "missing") else ""
        note = f"{job['scheduler']} job {job['job_id']} {state} {note}".strip()
    elapsed = f"{m['wall_seconds']:.0f} s" if m.get("wall_seconds") else ""
    if status == "running" and m.get("started"):
        elapsed = f"{(datetime.now(timezone.utc) - datetime.fromisoformat(m['started'])).total_seconds():.0f} s"
    return [folder.name, m.get("kind", ""), status, stage, f"{100 * frac:.0f}%", elapsed, note]


def warning_note(warnings: list[str], lines: list[str]) -> str:
    """'11 LAMMPS warning lines (1 distinct): WARNING: ...' from a manifest's distinct ``warnings``
    and the logs' warning ``lines`` (a warning the logs no longer hold counts once)."""
    total = sum(max(1, lines.count(w)) for w in warnings)
    return f"{total} LAMMPS warning line(s) ({len(warnings)} distinct): {warnings[0][:60]}"


def job_state(job: dict) -> str:
    """The batch system's word on a queued job ('pending', 'running', 'failed', ...)."""
    from granwall.execute.scheduler import job_state as query

    try:
        return query(job["job_id"], job["scheduler"])
    except (RuntimeError, ValueError, OSError):
        return "unknown"
