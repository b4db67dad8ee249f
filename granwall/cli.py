"""The ``granwall`` command line: check, render, run, status, analyze, submit, exec."""

from __future__ import annotations

import logging
import os
import shutil
import sys
from pathlib import Path

import click
from rich.console import Console
from rich.markup import escape

from granwall import __version__
from granwall.model.campaign import CampaignError, load
from granwall.execute.runner import RunError
from granwall.execute.schedulers import SCHEDULERS
from granwall.runfolder import RunFolderError
from granwall.runfolder import files

console = Console(stderr=True)


class _NoteHandler(logging.Handler):
    """Prints the package's warnings (a resume that starts a run over, ...) as 'note' lines."""

    def emit(self, record: logging.LogRecord) -> None:
        console.print(f"[yellow]note[/] {escape(record.getMessage())}", highlight=False, soft_wrap=True)


def _show_notes() -> None:
    logger = logging.getLogger("granwall")
    if not any(isinstance(h, _NoteHandler) for h in logger.handlers):
        logger.addHandler(_NoteHandler())
        logger.propagate = False


def _fail(exc: Exception, code: int = 2):
    """Print a granwall error and exit with ``code`` (2: bad input, 1: a run failed)."""
    text = escape(str(exc))  # a user's key or value is text, never rich markup
    console.print(f"[bold red]error:[/] {text}", highlight=False, soft_wrap=True)  # one line a problem
    sys.exit(code)


def _load(path: str):
    try:
        return load(path)
    except CampaignError as exc:
        _fail(exc)


def _outdir(campaign, output: str | None, create: bool = True) -> Path:
    return check_outdir(Path(output) if output else Path("runs") / campaign.name, create)


def check_outdir(path: Path, create: bool = True) -> Path:
    """``path`` as a folder granwall can write in (made if ``create``); else one line and exit 2."""
    path = Path(path)
    real = path.resolve()  # through any symlink
    run = next((p for p in [real, *real.parents] if (p / files.MANIFEST).is_file()), None)
    if run is not None:
        _fail(f"{path}: cannot be the output folder: {'it is' if run == real else 'it lies inside'} the run "
              f"folder {run} (it holds {files.MANIFEST}); choose another -o")
    try:
        existing = next((p for p in [path, *path.parents] if p.exists()), Path.cwd())
        if not existing.is_dir():
            where = "it is a file" if existing == path else f"{existing} is a file"
            _fail(f"{path}: cannot be the output folder: {where}, not a folder")
        if create:
            path.mkdir(parents=True, exist_ok=True)
            existing = path
    except OSError as exc:
        _fail(f"{path}: cannot create the output folder: {exc.strerror or exc}")
    if not os.access(existing, os.W_OK | os.X_OK):
        _fail(f"{path}: cannot write in the output folder: {existing} is not writable")
    return path


def resolve_lmp(lmp: str | None) -> str | None:
    """``--lmp`` as an absolute path (found on PATH, or relative to here): runs and the pre-run
    check start it from other folders. One line and exit 2 when it is missing or not executable."""
    import shutil

    if lmp is None:
        return None
    found = shutil.which(lmp) if os.sep not in lmp else (lmp if os.access(lmp, os.X_OK) and Path(lmp).is_file() else None)
    if not found:
        what = "is not an executable file" if Path(lmp).exists() else "does not exist (nor is it on PATH)"
        _fail(f"--lmp {lmp}: {what}")
    return str(Path(found).resolve())


def _existing_folder(path: str) -> Path:
    """``path``, a folder that exists; else one line and exit 2."""
    folder = Path(path)
    if not folder.is_dir():
        _fail(f"{folder}: " + ("not a folder" if folder.exists() else "no such folder"))
    return folder


class _Commands(click.Group):
    """granwall's commands: a file-system error (disk full, read-only or vanished folder, a name
    too long) is one line, never a traceback; SIGTERM stops like Ctrl-C (runs stay resumable)."""

    def invoke(self, ctx):
        import errno
        import signal

        signal.signal(signal.SIGTERM, _terminated)
        try:
            return super().invoke(ctx)
        except OSError as exc:
            if exc.errno not in (errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.ENOENT, errno.EACCES,
                                 errno.ENAMETOOLONG, errno.EIO, errno.ENOTDIR, errno.EPERM):
                raise
            where = f"{exc.filename}: " if exc.filename else ""
            _fail(f"{where}{exc.strerror or exc}" + (": free some space, then run again (--resume keeps the work)"
                                                     if exc.errno in (errno.ENOSPC, errno.EDQUOT) else ""), 1)


def _terminated(signum, frame):
    """SIGTERM: stop the LAMMPS children with it, then unwind as Ctrl-C does."""
    from granwall.execute import runner

    runner.stop_all(signum)
    raise KeyboardInterrupt


def _interrupted(stopped: dict[str, str] | None = None):
    """Say which runs were stopped and how to continue; exit 130."""
    for name, reason in (stopped or {}).items():
        console.print(f"[bold yellow]interrupted[/] {name}: {escape(reason)}", highlight=False, soft_wrap=True)
    console.print("interrupted: continue with --resume (each run goes on from its last checkpoint)",
                  highlight=False)
    sys.exit(130)


@click.group(cls=_Commands, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="granwall")
def main():
    """granwall: granular packings with moving side walls in LAMMPS.

    A campaign YAML describes the container, grains, contacts and protocol (fill, settle,
    move_wall, relax) and optionally a sweep. granwall validates it, renders LAMMPS decks,
    runs them (one core, MPI, or a batch queue) and analyses the stress and contact forces.
    """


@main.command()
@click.argument("campaign", type=click.Path(dir_okay=False))
@click.option("-j", "--jobs", default=1, show_default=True, help="runs at once, for the wall-time estimate")
@click.option("--ranks", "--mpi", "mpi", default=1, show_default=True, help="MPI ranks per run, for the estimate")
@click.option("--no-calibrate", is_flag=True, help="estimate at granwall's constant throughput; measure nothing")
@click.option("--recalibrate", is_flag=True, help="measure this machine's throughput again (ignore the cache)")
def check(campaign, jobs, mpi, no_calibrate, recalibrate):
    """Validate CAMPAIGN and print its runs, contact time scales and estimated cost.

    The cost uses this machine's throughput: a few seconds of LAMMPS on a small dense packing,
    measured once per host, LAMMPS and granwall version and cached in
    ~/.cache/granwall/throughput.json.
    """
    from granwall.model.plan import describe

    camp = _load(campaign)
    rate = _throughput(not no_calibrate, recalibrate)
    click.echo(describe(camp, rate.atom_steps_per_second, rate.source, jobs, mpi))


def _throughput(calibrate: bool, refresh: bool = False, measure: bool = True):
    """This machine's throughput (granwall.execute.calibrate); the constant if LAMMPS fails."""
    from granwall.execute.calibrate import Throughput, throughput
    from granwall.model.plan import ATOM_STEPS_PER_SECOND

    try:
        return throughput(calibrate, refresh, measure=measure)
    except Exception as exc:  # noqa: BLE001 - any failure of the calibration leaves the constant
        reason = " ".join(str(exc).split())[:120]
        return Throughput(ATOM_STEPS_PER_SECOND, f"granwall's constant: the calibration failed: {reason}")


@main.command()
@click.argument("campaign", type=click.Path(dir_okay=False))
@click.option("-o", "--output", type=click.Path(file_okay=False), help="output folder [runs/<name>]")
def render(campaign, output):
    """Write the run folders of CAMPAIGN (decks, params.json, manifest.json) without running.

    Each deck runs by hand with `lmp -in packing.in` (then `lmp -in motion.in` in the
    motion folder).
    """
    from granwall.execute.pipeline import prepare_all
    from granwall.model.plan import describe
    from granwall.runfolder import Outdir

    camp = _load(campaign)
    outdir = _outdir(camp, output)
    click.echo(describe(camp))
    try:
        with Outdir(outdir).lock():
            pairs = prepare_all(camp, outdir)
    except (CampaignError, RunFolderError) as exc:
        _fail(exc)
    for packing, motion in pairs:
        console.print(f"  {packing.file('packing.in')}" + (f"\n  {motion.file('motion.in')}" if motion else ""))


@main.command()
@click.argument("campaign", type=click.Path(dir_okay=False))
@click.option("-o", "--output", type=click.Path(file_okay=False), help="output folder [runs/<name>]")
@click.option("-j", "--jobs", default=1, show_default=True, help="independent runs in parallel")
@click.option("--ranks", "--mpi", "mpi", default=1, show_default=True, help="MPI ranks per run (mpirun -np K lmp)")
@click.option("--threads", "--omp", "omp", default=1, show_default=True, help="OpenMP threads per rank (-sf omp)")
@click.option("--dry-run", is_flag=True, help="validate and show the plan; write and run nothing")
@click.option("--resume", is_flag=True, help="continue interrupted runs from their last checkpoint")
@click.option("--stale", type=click.Choice(["refuse", "rerun", "keep"]), default="refuse", show_default=True,
              help="finished runs whose deck, parameters or versions changed: refuse to go on, rerun them "
                   "(their outputs move to previous-*/), or keep their results")
@click.option("--force-outdir", is_flag=True, help="write into an outdir that belongs to another campaign")
@click.option("--launcher", default=None, help="MPI launcher for --ranks > 1 (e.g. srun) [the wheel's mpirun]")
@click.option("--lmp", "lmp_exe", default=None, help="LAMMPS executable [the wheel's lmp for --ranks > 1]")
def run(campaign, output, jobs, mpi, omp, dry_run, resume, stale, force_outdir, launcher, lmp_exe):
    """Run every unfinished run of CAMPAIGN; finished runs are skipped.

    The fill and settle stages run once per distinct packing; every wall-motion run starts
    from that packing's restart file. Progress shows stage, step, simulated time and ETA.
    """
    from granwall.execute.pipeline import run_campaign
    from granwall.model.plan import describe
    from granwall.execute.progress import expected_steps, live_progress

    camp = _load(campaign)
    rate = _throughput(True, measure=False)  # this machine's cached measurement, else the constant
    click.echo(describe(camp, rate.atom_steps_per_second, rate.source, jobs, mpi))
    if dry_run:
        return
    outdir = _outdir(camp, output)
    _show_notes()
    try:
        with live_progress(console, expected_steps(camp)) as bar:
            outcome = run_campaign(camp, outdir, jobs=jobs, mpi=mpi, omp=omp, on_progress=bar.update,
                                   resume=resume, stale=stale, force_outdir=force_outdir,
                                   launcher=launcher, lmp=resolve_lmp(lmp_exe))
    except (CampaignError, RunFolderError) as exc:
        _fail(exc)
    except KeyboardInterrupt:
        _interrupted()
    console.print(f"{outdir}: {len(outcome.done)} done, {len(outcome.skipped)} already done, "
                  f"{len(outcome.failed)} failed", highlight=False)
    for name, reason in outcome.failed.items():
        console.print(f"[bold red]failed[/] {escape(name)}: {escape(reason)}", highlight=False, soft_wrap=True)
    for line in _done_notes(outdir, outcome.done):
        console.print(line, highlight=False, soft_wrap=True)
    if outcome.interrupted:
        _interrupted(outcome.interrupted)
    sys.exit(1 if outcome.failed else 0)


def _done_notes(outdir: Path, names: list[str]) -> list[str]:
    """A line for each run just done whose stages stopped at their time cap, or whose states are flagged:
    'done' alone would hide that its numbers are not results (granwall status, the report's Flags)."""
    from granwall.runfolder import RunFolder

    lines = []
    for name in names:
        manifest = RunFolder(outdir / name).manifest()
        notes = ["not quiescent at cap: " + ", ".join(manifest.not_quiescent)] if manifest.not_quiescent else []
        if manifest.flags:
            notes.append(f"{len(manifest.flags)} flagged state(s): {manifest.flags[0]}"
                         + (" ..." if len(manifest.flags) > 1 else ""))
        if notes:
            lines.append(f"[yellow]note[/] {escape(name)}: {escape('; '.join(notes))} (granwall status {escape(str(outdir))})")
    return lines


@main.command("exec")
@click.argument("folder", type=click.Path(file_okay=False, exists=True))
@click.option("--ranks", "--mpi", "mpi", default=1, show_default=True, help="MPI ranks")
@click.option("--threads", "--omp", "omp", default=1, show_default=True, help="OpenMP threads per rank")
@click.option("--launcher", default=None, help="MPI launcher for --ranks > 1 (e.g. srun) [the wheel's mpirun]")
@click.option("--lmp", "lmp_exe", default=None, help="LAMMPS executable for --ranks > 1 [the wheel's lmp]")
@click.option("--resume", is_flag=True, help="continue from the folder's last checkpoint if it has one")
def exec_(folder, mpi, omp, launcher, lmp_exe, resume):
    """Run one prepared run FOLDER (what batch jobs call, with --resume)."""
    from granwall.execute.pipeline import start
    from granwall.runfolder import RunFolder

    try:
        manifest = start(RunFolder(folder), mpi, omp, None, resume, launcher=launcher, lmp=resolve_lmp(lmp_exe))
    except KeyboardInterrupt:
        _interrupted()
    except RunError as exc:
        _fail(exc, 1)
    except RunFolderError as exc:
        _fail(exc)
    console.print(f"{folder}: {manifest.status} in {manifest.wall_seconds} s", highlight=False)


@main.command()
@click.argument("outdir", type=click.Path())
def status(outdir):
    """Table of the runs under OUTDIR: stage, progress, state, elapsed time."""
    from granwall.execute.status import status_table

    _existing_folder(outdir)
    out = Console()
    if not out.is_terminal:
        out = Console(width=200)
    out.print(status_table(Path(outdir)))


@main.command()
@click.argument("outdir", type=click.Path())
@click.option("-o", "--output", type=click.Path(file_okay=False), help="analysis folder [OUTDIR/analysis]")
@click.option("-j", "--jobs", type=click.IntRange(1, 64), default=min(4, os.cpu_count() or 1), show_default=True,
              help="processes that draw the figures")
@click.option("--pdf", is_flag=True, help="also write every figure as PDF (vector; ~1.5x the drawing time)")
def analyze(outdir, output, jobs, pdf):
    """Read every run under OUTDIR into tables, the paper's figures and a report page."""
    from granwall.report.build import analyze as run_analysis

    outdir = _existing_folder(outdir)
    check_outdir(Path(output) if output else outdir / files.ANALYSIS, create=False)
    try:
        folder = run_analysis(Path(outdir), Path(output) if output else None, jobs=jobs, pdf=pdf)
    except RunFolderError as exc:
        _fail(exc)
    from granwall.study.claims_report import attach  # noqa: PLC0415 - the claims, on the tables just written

    attach(folder, Path(outdir).resolve().name)
    damaged = _damaged(folder)
    for line in damaged:
        console.print(f"[bold red]damaged:[/] {escape(line)}", highlight=False, soft_wrap=True)
    click.echo(f"tables and figures in {folder}\nreport: {folder / 'report.html'} (and report.md); the paper's "
               f"claims: {folder / 'claims.md'}")
    if damaged:
        sys.exit(1)


def _damaged(analysis: Path) -> list[str]:
    """One line per damaged file the analysis left out (analysis/damaged.csv) and damaged run."""
    import pandas as pd

    lines = []
    for name, column in (("damaged.csv", None), ("runs.csv", "status")):
        try:
            df = pd.read_csv(analysis / name)
        except (FileNotFoundError, pd.errors.EmptyDataError):
            continue
        if column is None:
            lines += [f"{r.run}: {r.file}: {r.reason} ({r.step} left out)" for r in df.itertuples()]
        else:
            lines += [f"{r.run}: {r.status.removeprefix('damaged: ')}" for r in df.itertuples()
                      if str(r.status).startswith("damaged")]
    return lines


RESOURCE_KEYS = ("nodes", "tasks", "cpus_per_task", "walltime", "memory", "partition", "account", "launcher",
                 "lmp_exe", "setup")
#: profile keys named like the command-line options (ranks, threads, lmp) stand for these
PROFILE_ALIASES = {"ranks": "tasks", "threads": "cpus_per_task", "lmp": "lmp_exe"}


def _profile(path: str | None) -> dict:
    """Resources from a YAML profile (RESOURCE_KEYS)."""
    if not path:
        return {}
    import yaml

    from granwall.model import yamlsafe

    try:
        data = yamlsafe.load_yaml(yamlsafe.read_text(Path(path))) or {}
    except yaml.YAMLError as exc:
        _fail(f"{path}: not valid YAML: {yamlsafe.one_line(exc)}")
    if not isinstance(data, dict):
        raise click.BadParameter(f"{path}: expected a mapping of resources ({', '.join(RESOURCE_KEYS)})")
    data = {PROFILE_ALIASES.get(k, k): v for k, v in data.items()}
    unknown = sorted(set(data) - set(RESOURCE_KEYS))
    if unknown:
        raise click.BadParameter(f"{path}: unknown keys {unknown}; allowed: {', '.join(RESOURCE_KEYS)} "
                                 f"(or {', '.join(PROFILE_ALIASES)})")
    return data


@main.command()
@click.argument("campaign", type=click.Path(dir_okay=False))
@click.option("-o", "--output", type=click.Path(file_okay=False), help="output folder [runs/<name>]")
@click.option("--scheduler", type=click.Choice(SCHEDULERS), required=True)
@click.option("--dry-run", is_flag=True, help="print the job scripts, submit nothing")
@click.option("--profile", type=click.Path(dir_okay=False, exists=True),
              help="YAML file of resources (the keys below, and 'setup': a list of shell lines such as "
                   "'module load lammps' run verbatim in each job before its command); options given here override it")
@click.option("--nodes", type=int, help="nodes per job [1]")
@click.option("--ranks", "--tasks", "tasks", type=int, help="MPI ranks per run [1]")
@click.option("--threads", "--cpus-per-task", "cpus_per_task", type=int, help="OpenMP threads per rank [1]")
@click.option("--walltime", help="HH:MM:SS or D-HH:MM:SS [each job's own estimate x 1.5 + 10 min]")
@click.option("--partition", default=None, help="partition / queue")
@click.option("--account", default=None, help="account to charge")
@click.option("--memory", default=None, help="memory per node, e.g. 4G [granwall's estimate for the run x 1.5]")
@click.option("--launcher", default=None, help="MPI launcher inside the job for more than one rank [srun under "
              "slurm, flux run under flux, mpiexec under pbs and lsf, the wheel's mpirun for local]")
@click.option("--lmp", "lmp_exe", default=None, help="a cluster's own LAMMPS executable [the wheel's lmp]")
def submit(campaign, output, scheduler, dry_run, profile, **given):
    """Submit CAMPAIGN to a batch queue: the packing job first, motion jobs after it."""
    from granwall.execute.batch import submit_campaign

    camp = _load(campaign)
    resources = _profile(profile) | {k: v for k, v in given.items() if v is not None}
    if resources.get("lmp_exe"):
        resources["lmp_exe"] = _check_job_lmp(resources["lmp_exe"], bool(resources.get("setup")))
    try:
        submit_campaign(camp, _outdir(camp, output, create=not dry_run), scheduler, dry_run, console=console, **resources)
    except (CampaignError, RuntimeError, ValueError) as exc:
        _fail(exc)


def _check_job_lmp(lmp: str, has_setup: bool) -> str:
    """The jobs' LAMMPS executable, checked before anything is written (a dry run too): a path must
    be an executable file here (the cluster's file system) and is passed on absolute (a job runs
    in its run folder, where a relative path means something else); a bare name must be on PATH
    unless the profile's setup lines (``module load ...``) may provide it in the job, which is then
    said, and is passed on as it is, for the job's own PATH."""
    if os.sep in lmp:
        return resolve_lmp(lmp)
    if not has_setup:
        resolve_lmp(lmp)
    elif not shutil.which(lmp):
        console.print(f"note: --lmp {escape(lmp)} is not on PATH here; the jobs' setup lines must provide it",
                      highlight=False)
    return lmp


@main.group()
def study():
    """Studies that help choose settings (what accuracy costs in time)."""


@study.command("accuracy")
@click.argument("campaign", type=click.Path(dir_okay=False, exists=True))
@click.option("-o", "--output", type=click.Path(file_okay=False), default="runs/accuracy", show_default=True,
              help="study folder (one sub-folder per variant; finished variants are reused)")
@click.option("-j", "--jobs", default=1, show_default=True, help="variants in parallel (timings are cleaner at 1)")
def study_accuracy(campaign, output, jobs):
    """Vary dt, kn, size, quiescence threshold, contact law, ranks and threads one at a time
    against CAMPAIGN's settings; tabulate CPU cost against the error of the paper's observables."""
    from granwall.study.accuracy import accuracy

    check_outdir(Path(output))
    try:
        table = accuracy(Path(campaign), Path(output), jobs=jobs)
    except CampaignError as exc:
        _fail(exc)
    click.echo(f"study table: {table}")
