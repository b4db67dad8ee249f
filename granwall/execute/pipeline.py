"""A campaign on this machine: prepare every run folder, then run packings and their motions.

Packing runs (fill, settle) go first, once per distinct packing; each motion run waits for
its packing and starts from its restart file. Independent runs go in parallel (``jobs``);
finished runs are skipped; one failed run never stops the others; a lock keeps two granwall
processes out of the same output folder.
"""

from __future__ import annotations

import fcntl
import time
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from granwall.deck import render
from granwall.model.campaign import Campaign, CampaignError, Run
from granwall.execute.resume import resume_point
from granwall.execute.runner import RunError, execute, read_json, write_json
from granwall.model.schema import Scene


@dataclass
class Outcome:
    done: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)


@contextmanager
def locked(outdir: Path):
    """Hold an exclusive lock on ``outdir`` for as long as this process works in it."""
    outdir.mkdir(parents=True, exist_ok=True)
    with open(outdir / ".granwall.lock", "w") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise CampaignError(f"{outdir} is in use by another granwall process (lock .granwall.lock)") from None
        yield


def prepare(outdir: Path, run: Run, kind: str) -> Path:
    """Create (or find) the folder of ``run``'s packing or motion deck; never overwrite results."""
    folder = outdir / (run.packing_folder if kind == "packing" else run.folder)
    key = run.packing_hash if kind == "packing" else run.hash
    manifest = read_json(folder / "manifest.json")
    if manifest is not None:
        if manifest.get("hash") != key:
            raise CampaignError(f"{folder} holds another run (hash {manifest.get('hash')}, expected {key})")
        return folder
    folder.mkdir(parents=True, exist_ok=True)
    restart = None if kind == "packing" else f"../{run.packing_folder}/{render.FINAL_RESTART}"
    name = f"packing-{run.packing_hash}" if kind == "packing" else run.name
    deck = render.render_deck(run.scene, kind, {"name": name, "hash": key}, restart=restart)
    (folder / deck.filename).write_text(deck.text)
    write_json(folder / "params.json", run.scene.model_dump(mode="json"))
    write_json(folder / "manifest.json", {
        "name": name, "hash": key, "kind": kind, "status": "pending", "deck": deck.filename,
        "packing": run.packing_folder if kind == "motion" else None,
        "overrides": run.overrides if kind == "motion" else {},
        "timestep": run.scene.timestep, "particles": run.scene.particles.count,
        "stages": [], "planned_stages": [s.label for s in deck.stages]})
    return folder


def check_engine(campaign: Campaign) -> None:
    """Refuse a scene the installed LAMMPS cannot run as asked (before anything is written)."""
    from granwall.execute import engine

    if any(r.scene.container.backend == "zcylinder" for r in campaign.runs) and not engine.info()["has_zcylinder"]:
        raise CampaignError(f"container.wall_backend = 'zcylinder': LAMMPS {engine.info()['version']} has no "
                            "zcylinder wall style; use 'region' (or 'auto')")


def prepare_all(campaign: Campaign, outdir: Path) -> list[tuple[Path, Path | None]]:
    """(packing folder, motion folder or None) for every run, all written before anything runs."""
    check_engine(campaign)
    write_json(outdir / "campaign.json", {"name": campaign.name, "source": campaign.source,
                                         "runs": [r.folder for r in campaign.runs]})
    pairs = []
    for run in campaign.runs:
        packing = prepare(outdir, run, "packing")
        pairs.append((packing, prepare(outdir, run, "motion") if run.has_motion else None))
    return pairs


def status_of(folder: Path) -> str:
    return (read_json(folder / "manifest.json") or {}).get("status", "missing")


def set_aside(folder: Path) -> Path | None:
    """Move the outputs of an unfinished earlier try into previous-<time>/ (nothing is deleted)."""
    keep = {"params.json", "manifest.json", render.PACKING_DECK, render.MOTION_DECK}
    batch = ("job.", "previous-")  # the batch job's own files stay where the scheduler writes them
    stale = [p for p in folder.iterdir() if p.name not in keep and not p.name.startswith(batch)
             and p.suffix not in (".out", ".err")]
    if not stale:
        return None
    target = folder / f"previous-{time.strftime('%Y%m%dT%H%M%S')}"
    target.mkdir()
    for p in stale:
        p.rename(target / p.name)
    return target


def start(folder: Path, mpi: int, omp: int, on_progress, resume: bool, **launch) -> dict:
    """Run ``folder`` from its checkpoint (``resume``) when it has one, else from the start.
    ``launch``: ``launcher`` and ``lmp`` for runner.execute."""
    manifest = read_json(folder / "manifest.json")
    if manifest["status"] == "done":
        return manifest
    point = resume_point(folder, manifest["timestep"]) if resume and manifest["status"] != "pending" else None
    if point is None:
        if manifest["status"] != "pending":
            set_aside(folder)
        return execute(folder, mpi, omp, on_progress, **launch)
    scene = Scene.model_validate(read_json(folder / "params.json"))
    restart = None if manifest["kind"] == "packing" else f"../{manifest['packing']}/{render.FINAL_RESTART}"
    deck = render.render_deck(scene, manifest["kind"], {"name": manifest["name"], "hash": manifest["hash"]},
                              restart=restart, resume=point)
    (folder / deck.filename).write_text(deck.text)
    manifest.update(resumed_from=point, earlier_wall_seconds=manifest.get("wall_seconds") or 0.0)
    write_json(folder / "manifest.json", manifest)
    return execute(folder, mpi, omp, on_progress, deck=deck.filename, **launch)


def run_campaign(campaign: Campaign, outdir: Path, jobs: int = 1, mpi: int = 1, omp: int = 1,
                 on_progress: Callable[[str, object], None] | None = None, resume: bool = False) -> Outcome:
    """Run every unfinished run of ``campaign`` under ``outdir``."""
    outcome = Outcome()
    with locked(outdir):
        pairs = prepare_all(campaign, outdir)
        with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
            packings: dict[Path, Future] = {}
            for packing, _ in pairs:
                if packing not in packings:
                    packings[packing] = pool.submit(_one, packing, mpi, omp, on_progress, outcome, resume)
            motions = [pool.submit(_after, packings[p], m, mpi, omp, on_progress, outcome, resume)
                       for p, m in pairs if m is not None]
            for future in [*packings.values(), *motions]:
                future.result()
    return outcome


def _one(folder: Path, mpi: int, omp: int, on_progress, outcome: Outcome, resume: bool) -> bool:
    if status_of(folder) == "done":
        outcome.skipped.append(folder.name)
        return True
    try:
        start(folder, mpi, omp, (lambda s: on_progress(folder.name, s)) if on_progress else None, resume)
    except RunError as exc:
        outcome.failed[folder.name] = str(exc)
        return False
    outcome.done.append(folder.name)
    return True


def _after(packing: Future, folder: Path, mpi: int, omp: int, on_progress, outcome: Outcome, resume: bool) -> bool:
    if not packing.result():
        outcome.failed[folder.name] = "not run: its packing run failed"
        return False
    return _one(folder, mpi, omp, on_progress, outcome, resume)
