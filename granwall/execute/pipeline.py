"""A campaign on this machine: prepare every run folder, then run packings and their motions.

Packing runs (fill, settle) go first, once per distinct packing; each motion run waits for
its packing and starts from its restart file. Independent runs go in parallel (``jobs``);
finished runs are skipped; one failed or damaged run never stops the others. The outdir's
lock keeps two ``granwall run`` out of one outdir, and each run folder's own lock keeps
``granwall run``, ``granwall exec`` and batch jobs out of each other's folders.
"""

from __future__ import annotations

import logging
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Literal

from granwall.deck import render
from granwall.execute import engines
from granwall.execute.resume import resume_point, trim_series
from granwall.execute import runner
from granwall.execute.runner import RunError, RunInterrupted, execute
from granwall.model.campaign import Campaign, CampaignError, StatePoint, digest, identity_params
from granwall.model.budget import profile_estimate
from granwall.runfolder import DamagedFile, Identity, Manifest, Outdir, RunFolder, RunFolderError, identity
from granwall.runfolder.identity import from_parts
from granwall.runfolder.integrity import input_problem
from granwall.runfolder.files import PARAMS, SERIES, stage_file
from granwall import __version__

#: Where a run's resume decision goes at once (the command line prints it: an interrupted fill
#: that starts over costs the user its whole pour, and the manifest alone would say so too late).
log = logging.getLogger("granwall")

#: What to do with a finished run whose identity changed: refuse (default), rerun it, keep it.
StalePolicy = Literal["refuse", "rerun", "keep"]


@dataclass
class Outcome:
    done: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    interrupted: dict[str, str] = field(default_factory=dict)


def check_engine(campaign: Campaign) -> None:
    """Refuse a scene the installed engine cannot run as asked (before anything is written)."""
    for name in dict.fromkeys(r.scene.engine for r in campaign.runs):
        why = engines.get(name).problem([r.scene for r in campaign.runs if r.scene.engine == name])
        if why:
            raise CampaignError(why)


def engine_version(scene) -> str:
    """The version of the engine ``scene``'s decks run on, as the run's identity holds it: the
    LAMMPS module's, or LIGGGHTS' ("liggghts 3.8.0")."""
    return engines.get(scene.engine).identity_version()


def render_run(run: StatePoint, kind: str, packing: Identity | None = None,
               outdir: Path | None = None) -> tuple[render.Deck, Identity]:
    """The deck of ``run``'s packing or motion, and the identity it gives the run. A packing is
    shared by state points that differ only in their checkpoint cadence (the packing key leaves
    it out): an existing packing under ``outdir`` keeps the cadence it was made with."""
    folder = run.packing_folder if kind == "packing" else run.folder
    key = run.packing_hash if kind == "packing" else run.hash
    scene = run_scene(run, kind, outdir)
    restart = None if kind == "packing" else f"../{run.packing_folder}/{render.FINAL_RESTART}"
    deck = render.render_deck(scene, kind, {"name": folder, "hash": key}, restart=restart)
    ident = identity(identity_params(scene), deck.text, __version__, engine_version(scene),
                     packing.key if packing else None)
    return deck, ident


def run_scene(run: StatePoint, kind: str, outdir: Path | None = None):
    """The scene of ``run``'s packing or motion; an existing packing under ``outdir`` keeps the
    checkpoint cadence it was made with."""
    folder = run.packing_folder if kind == "packing" else run.folder
    scene = run.packing_scene if kind == "packing" else run.scene
    if kind == "packing" and outdir is not None and (outdir / folder / PARAMS).exists():
        made = (RunFolder(outdir / folder).raw_params().get("observe") or {}).get("checkpoint_every")
        if made is not None:
            scene = scene.model_copy(update={"observe": scene.observe.model_copy(update={"checkpoint_every": made})})
    return scene


def unrendered_identity(run: StatePoint, kind: str, outdir: Path, packing: Identity | None = None) -> Identity | None:
    """``run``'s identity today without rendering its deck (what ``status`` shows): today's
    parameters and versions with the deck as its manifest recorded it (None: no manifest)."""
    folder = RunFolder(outdir / (run.packing_folder if kind == "packing" else run.folder))
    try:
        recorded = folder.manifest().identity
    except RunFolderError:
        return None
    scene = run_scene(run, kind, outdir)
    return from_parts(digest(identity_params(scene)), recorded.deck, __version__, engine_version(scene),
                      packing.key if packing else None)


def prepare(outdir: Path, run: StatePoint, kind: str, stale: StalePolicy = "refuse",
            packing: Identity | None = None) -> tuple[RunFolder, Identity, str]:
    """Create (or find) the folder of ``run``'s packing or motion deck: (folder, identity,
    state). Results are never overwritten: a stale run is refused, set aside or kept."""
    folder = RunFolder(outdir / (run.packing_folder if kind == "packing" else run.folder))
    deck, ident = render_run(run, kind, packing, outdir)
    if not folder.exists():
        return _create(folder, run, kind, deck, ident), ident, "pending"
    m = folder.manifest()
    point = run.packing_hash if kind == "packing" else run.hash
    if m.state_point != point:
        raise CampaignError(f"{folder.path} holds another run (state point {m.state_point}, expected {point})")
    changed = RunFolder.stale_parts(m, ident)
    edited = input_problem(folder.path, m)  # params.json or the deck changed since written
    if m.status == "pending" and not changed and edited and edited[0].name == m.deck:
        folder.write(folder.record_inputs(m))  # a deck edited by hand before it ran: run as edited
        return folder, ident, "pending"
    if m.status == "pending" and (changed or edited):
        return _create(folder, run, kind, deck, ident), ident, "pending"  # nothing computed yet: write anew
    if edited and stale == "rerun":
        changed = changed or ["inputs"]
    if not changed:
        return folder, ident, m.status
    if stale == "keep":
        folder.update(accepted_identity=ident.key)
        return folder, ident, m.status
    if stale == "rerun":
        with folder.lock():
            folder.set_aside(everything=True)
        return _create(folder, run, kind, deck, ident), ident, "pending"
    return folder, ident, f"stale ({', '.join(changed)} changed)"


def _create(folder: RunFolder, run: StatePoint, kind: str, deck: render.Deck, ident: Identity) -> RunFolder:
    manifest = Manifest(name=folder.name, state_point=run.packing_hash if kind == "packing" else run.hash,
                        identity=ident, kind=kind, deck=deck.filename,
                        packing=run.packing_folder if kind == "motion" else None,
                        overrides=run.overrides if kind == "motion" else {}, timestep=run.scene.timestep,
                        particles=run.scene.particles.count, planned_stages=[s.label for s in deck.stages],
                        profile_slabs=profile_estimate(run.scene)[0] if run.scene.observe.profiles else None)
    scene = run.packing_scene if kind == "packing" else run.scene
    return RunFolder.create(folder.path, scene, deck.filename, deck.text, manifest)


def prepare_all(campaign: Campaign, outdir: Path, stale: StalePolicy = "refuse",
                force_outdir: bool = False) -> list[tuple[RunFolder, RunFolder | None]]:
    """(packing folder, motion folder or None) for every run, all written before anything runs.
    Stale finished runs are refused together, with how to decide, unless ``stale`` says."""
    check_engine(campaign)
    out = Outdir(outdir).check(create=True)
    out.claim(campaign.name, campaign.source, [r.folder for r in campaign.runs if r.has_motion],
              sorted({r.packing_folder for r in campaign.runs}), force=force_outdir)
    pairs, refused, packings = [], [], {}
    for run in campaign.runs:
        if run.packing_folder not in packings:
            packings[run.packing_folder] = _prepared(outdir, run, "packing", stale, None, refused)
        packing, ident = packings[run.packing_folder]
        motion = _prepared(outdir, run, "motion", stale, ident, refused)[0] if run.has_motion else None
        pairs.append((packing, motion))
    if refused:
        raise CampaignError(f"{len(refused)} finished run(s) are stale: what the campaign renders today differs "
                            "from what they ran: " + "; ".join(refused) + ". Rerun them with --stale rerun "
                            "(their outputs move to previous-*/), or keep them with --stale keep")
    return pairs


def _prepared(outdir, run, kind, stale, packing, refused):
    try:
        folder, ident, state = prepare(outdir, run, kind, stale, packing)
    except DamagedFile as exc:  # this run is damaged; the others carry on
        return RunFolder(exc.path.parent), None
    if state.startswith("stale"):
        refused.append(f"{folder.name} {state[6:]}")
    return folder, ident


def status_of(folder: RunFolder) -> str:
    return folder.state()


def resume_deck(folder: RunFolder, m: Manifest, point: dict) -> str:
    """Write the deck that continues ``folder``'s run from ``point``; trim what the killed try
    wrote past the checkpoint from the movement's series (kept beside it)."""
    scene = folder.params()
    restart = None if m.kind == "packing" else f"../{m.packing}/{render.FINAL_RESTART}"
    deck = render.render_deck(scene, m.kind, {"name": m.name, "hash": m.state_point}, restart=restart, resume=point)
    folder.file(deck.filename).write_text(deck.text)
    for stage in deck.stages:
        trim_series(folder.file(stage_file(stage.label, SERIES)), point["step"])
    return deck.filename


def start(folder: RunFolder, mpi: int, omp: int, on_progress, resume: bool, **launch) -> Manifest:
    """Run ``folder`` (under its lock) from its checkpoint (``resume``) when it has a readable
    one, else from the start. ``launch``: ``launcher`` and ``lmp`` for runner.execute."""
    with folder.lock():
        m = folder.manifest()
        if m.status == "done":
            return m
        folder.check_inputs(m)  # an edited params.json or deck is never run or resumed from
        point, notes = resume_point(folder, m.timestep) if resume and m.status != "pending" else (None, [])
        for note in notes + ([f"resumes in {point['stage']} from {point['checkpoint']} at step {point['step']}"]
                             if point else []):
            log.warning("%s: %s", folder.name, note)
        if point is None:
            if m.status != "pending":
                folder.set_aside()
            if notes:
                folder.update(resume_notes=m.resume_notes + notes, resumed_from=None)
            return execute(folder, mpi, omp, on_progress, **launch)
        deck = resume_deck(folder, m, point)
        folder.update(resumed_from=point, earlier_wall_seconds=m.wall_seconds or 0.0,
                      resume_notes=m.resume_notes + notes + [f"resumed in {point['stage']} from "
                                                            f"{point['checkpoint']} at step {point['step']}"])
        return execute(folder, mpi, omp, on_progress, deck=deck, **launch)


def run_campaign(campaign: Campaign, outdir: Path, jobs: int = 1, mpi: int = 1, omp: int = 1,
                 on_progress: Callable[[str, object], None] | None = None, resume: bool = False,
                 stale: StalePolicy = "refuse", force_outdir: bool = False, **launch) -> Outcome:
    """Run every unfinished run of ``campaign`` under ``outdir``; ``launch``: ``launcher`` and
    ``lmp`` (an MPI launcher and a LAMMPS executable) for runner.execute."""
    outcome = Outcome()
    runner.STOP.clear()
    with Outdir(outdir).lock():
        pairs = prepare_all(campaign, outdir, stale, force_outdir)
        with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
            packings: dict[Path, Future] = {}
            for packing, _ in pairs:
                if packing.path not in packings:
                    packings[packing.path] = pool.submit(_one, packing, mpi, omp, on_progress, outcome, resume,
                                                         launch)
            motions = [pool.submit(_after, packings[p.path], m, mpi, omp, on_progress, outcome, resume, launch)
                       for p, m in pairs if m is not None]
            try:
                for future in [*packings.values(), *motions]:
                    future.result()
            except KeyboardInterrupt:  # Ctrl-C, or SIGTERM (the command line raises it): stop LAMMPS now
                runner.stop_all()
                pool.shutdown(wait=True, cancel_futures=True)
                raise
    return outcome


def _one(folder: RunFolder, mpi: int, omp: int, on_progress, outcome: Outcome, resume: bool,
         launch: dict) -> bool:
    state = folder.state()
    if state == "done":
        outcome.skipped.append(folder.name)
        return True
    if state.startswith("damaged"):
        outcome.failed[folder.name] = state + ("; restore it, or rerun with --stale rerun (the outputs move to "
                                               "previous-*/)" if "changed since the run" in state else "")
        return False
    try:
        start(folder, mpi, omp, (lambda s: on_progress(folder.name, s)) if on_progress else None, resume, **launch)
    except RunInterrupted as exc:
        outcome.interrupted[folder.name] = str(exc)
        return False
    except (RunError, RunFolderError) as exc:
        outcome.failed[folder.name] = str(exc)
        return False
    except OSError as exc:  # disk full, read-only or vanished outdir: this run stops, named
        outcome.failed[folder.name] = f"run {folder.name}: {os_reason(exc)}"
        return False
    outcome.done.append(folder.name)
    return True


def os_reason(exc: OSError) -> str:
    """One line for a file-system error: 'cannot write .../manifest.json: No space left on device'."""
    where = f" {exc.filename}" if exc.filename else ""
    return f"cannot write{where}: {exc.strerror or exc}" + (
        " (free some space, then run again with --resume)" if exc.errno in (28, 122) else "")


def _after(packing: Future, folder: RunFolder, mpi: int, omp: int, on_progress, outcome: Outcome,
           resume: bool, launch: dict) -> bool:
    if not packing.result():
        if folder.name not in outcome.interrupted and runner.STOP.is_set():
            outcome.interrupted[folder.name] = "not started: granwall was asked to stop"
            return False
        outcome.failed[folder.name] = "not run: its packing run failed"
        return False
    return _one(folder, mpi, omp, on_progress, outcome, resume, launch)
