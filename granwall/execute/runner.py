"""Running one deck: in a child process through the LAMMPS Python module, or with mpirun lmp.

The run folder (granwall.runfolder.RunFolder) holds the deck, the resolved parameters, the
typed manifest, the LAMMPS log and every output; this module only runs the deck and writes
what the log says into the manifest. A failing run is marked failed with the stage, the step
and LAMMPS' own error line; nothing in the folder is deleted.
"""

from __future__ import annotations

import ctypes
import platform
import signal
import subprocess
import threading
import time
from pathlib import Path
from datetime import datetime, timezone
from typing import Callable

from granwall import __version__
from granwall.execute import engines, schedulers
from granwall.execute.errors import RunError, RunInterrupted  # noqa: F401 - part of this module's API
from granwall.execute.checkpoints import CheckpointWatcher
from granwall.execute.monitor import LogFollower, LogState, run_flags
from granwall.model.engines import LAMMPS
from granwall.runfolder import Manifest, RunFolder, RunFolderError
from granwall.runfolder.integrity import start_time
from granwall.runfolder.identity import git_commit
from granwall.runfolder.files import STDERR, STDOUT


#: Signals that interrupt a run (it stays resumable) rather than fail it.
STOP_SIGNALS = {signal.SIGINT: "SIGINT (Ctrl-C)", signal.SIGTERM: "SIGTERM", signal.SIGHUP: "SIGHUP"}
def stop_signal(rc: int) -> int | None:
    """The stop signal that ended a child with exit status ``rc``: killed by it (rc = -signal), or,
    once granwall was asked to stop, an MPI launcher that passed it on and exited with the signal's
    number or 128 + it (mpirun -np 2 exits 15 on SIGTERM); None for any other end."""
    if -rc in STOP_SIGNALS:
        return -rc
    passed_on = {128 + int(s): s for s in STOP_SIGNALS} | {int(s): s for s in STOP_SIGNALS if s != signal.SIGHUP}
    return passed_on.get(rc) if STOP.is_set() else None  # exit 1 (SIGHUP's number) is LAMMPS' own error exit


#: Set once granwall is asked to stop: no new run starts; the LAMMPS children running now.
STOP = threading.Event()
_CHILDREN: set[subprocess.Popen] = set()
_CHILDREN_LOCK = threading.Lock()


def stop_all(signum: int = signal.SIGINT) -> int:
    """Stop every LAMMPS child this process runs with ``signum``; no new run starts. The number signalled."""
    STOP.set()
    with _CHILDREN_LOCK:
        children = [p for p in _CHILDREN if p.poll() is None]
    for proc in children:
        try:
            proc.send_signal(signum)
        except ProcessLookupError:
            pass
    return len(children)


def signal_reason(rc: int) -> str:
    """What a negative return code means: 'killed by SIGKILL (9: the out-of-memory killer, or kill -9)'."""
    names = {signal.SIGKILL: "the out-of-memory killer, or kill -9", signal.SIGSEGV: "a segmentation fault",
             signal.SIGABRT: "an abort", signal.SIGBUS: "a bus error"}
    try:
        name = signal.Signals(-rc).name
    except ValueError:
        return f"exit code {rc}"
    return f"LAMMPS was killed by {name}" + (f" ({names[-rc]})" if -rc in names else "")


def versions(lmp_exe: str | None = None, engine_name: str = LAMMPS.name) -> dict:
    """Versions of everything that runs the deck (``lmp_exe``: a cluster's own LAMMPS, or LIGGGHTS)."""
    import numpy

    return {"granwall": __version__, "granwall_commit": git_commit(), **engines.get(engine_name).versions(lmp_exe),
            "python": platform.python_version(), "numpy": numpy.__version__, "host": platform.node()}


def now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def command(deck: str, mpi: int, omp: int, launcher: str | None = None, lmp: str | None = None,
            engine_name: str = LAMMPS.name) -> list[str]:
    """The argv that runs ``deck`` in its folder: the engine's own (execute.engines: for LAMMPS the
    Python module for one rank, an MPI launcher such as the wheel's mpirun or srun with an lmp
    executable for more; for LIGGGHTS its executable, under the system's mpirun)."""
    return engines.get(engine_name).command(deck, mpi, omp, launcher, lmp)


def _die_with_parent() -> None:
    """In the child: get SIGKILL when the granwall process dies, so no orphan keeps writing."""
    libc = ctypes.CDLL("libc.so.6", use_errno=True)
    libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG


def execute(folder: RunFolder, mpi: int = 1, omp: int = 1,
            on_progress: Callable[[LogState], None] | None = None, poll: float = 0.5,
            launcher: str | None = None, lmp: str | None = None, deck: str | None = None) -> Manifest:
    """Run the deck in ``folder`` (its own, or ``deck``, e.g. a resume deck) to the end;
    update and return its manifest. The caller holds the folder's lock."""
    m = folder.manifest()
    engine_name = folder.params().engine
    argv = command(deck or m.deck, mpi, omp, launcher, lmp, engine_name)
    env = engines.get(engine_name).env() | {"OMP_NUM_THREADS": str(omp)}
    if lmp:
        engines.get(engine_name).check_executable(m.name, lmp, folder.file(deck or m.deck), env)
    if STOP.is_set():
        raise RunInterrupted(m.name, "setup", "granwall was asked to stop before it started")
    m = folder.update(status="running", started=now(), command=argv, mpi_ranks=mpi, omp_threads=omp,
                      versions=versions(lmp, engine_name), pid=None, pid_start=None, error=None, stopped=None,
                      batch_job=schedulers.running_job(), finished=None)
    folder.keep_log("interrupted")  # an interrupted earlier try: keep its log
    follower = LogFollower(folder.log)
    watcher = CheckpointWatcher(folder, m.identity.key, time.time_ns())
    t0 = time.monotonic()
    with open(folder.file(STDOUT), "w") as out, open(folder.file(STDERR), "w") as err:
        proc = _launch(argv, folder.path, env, out, err)
        try:
            folder.update(pid=proc.pid, pid_start=start_time(proc.pid))
            while not _exited(proc, poll):  # wakes as soon as LAMMPS ends, or every poll seconds
                if on_progress:
                    on_progress(follower.poll())
                watcher.poll()
        except KeyboardInterrupt:  # granwall exec in the main thread: Ctrl-C or SIGTERM (cli)
            stop_all()
            proc.wait()
        finally:  # granwall itself failed (e.g. the disk is full): LAMMPS stops with it
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            with _CHILDREN_LOCK:
                _CHILDREN.discard(proc)
    return _finish(folder, follower.poll(), proc.returncode, time.monotonic() - t0)


def _launch(argv: list[str], cwd: Path, env: dict, out, err) -> subprocess.Popen:
    """Start LAMMPS (registered, so that stop_all reaches it)."""
    with _CHILDREN_LOCK:
        proc = subprocess.Popen(argv, cwd=cwd, env=env, stdout=out, stderr=err, stdin=subprocess.DEVNULL,
                                preexec_fn=_die_with_parent)
        _CHILDREN.add(proc)
    return proc


def _exited(proc: subprocess.Popen, seconds: float) -> bool:
    """Wait up to ``seconds`` for ``proc``; whether it has ended."""
    try:
        proc.wait(timeout=seconds)
    except subprocess.TimeoutExpired:
        return False
    return True


def stage_results(merged: LogState, dt: float) -> list[dict]:
    """The stages over every log of the run, each with the wall's travel (d) at its end."""
    out, travel = [], 0.0
    for rec in merged.stages:
        row = rec.to_dict(dt)
        travel = float(row.get("wall_dz", travel))
        out.append(row | {"travel": travel})
    return out


def _finish(folder: RunFolder, state: LogState, rc: int, seconds: float) -> Manifest:
    from granwall.execute.resume import merged_log

    m = folder.manifest()
    merged = merged_log(folder.logs())
    merged.base = merged.base or _packing_base(folder, m)
    stages = stage_results(merged, m.timestep)
    changes = dict(stages=stages, finished=now(), pid=None, wall_seconds=round(seconds + m.earlier_wall_seconds, 2),
                   not_quiescent=[s["label"] for s in stages if s.get("quiescent") is False],
                   warnings=merged.warnings, base=merged.base or None,
                   flags=run_flags(merged, folder.params().particles.diameter, folder.params().contact.model))
    if rc == 0 and state.done:
        return folder.update(status="done", outputs=folder.record_outputs(), **changes)
    stage = state.current.label if state.current and not state.current.done else "setup"
    signum = stop_signal(rc)
    if signum:  # interrupted, not failed: the log stays for the next try to keep
        where = state.current.label if state.current else "setup"
        stopped = f"stopped by {STOP_SIGNALS[signum]} at step {state.step} in {where}"
        folder.update(status="running", stopped=stopped, **changes)
        raise RunInterrupted(m.name, where, stopped)
    reason = state.error or _error_line(folder.file(STDOUT)) or _tail(folder.file(STDERR))
    if rc < 0 and not state.error:
        reason = signal_reason(rc) + (f" | {reason}" if reason else "")
    reason = reason or f"exit code {rc}"
    folder.update(status="failed", error={"stage": stage, "step": state.step, "reason": reason}, **changes)
    folder.keep_log("failed")
    raise RunError(m.name, stage, f"{reason} (step {state.step}; see {folder.path})")


def _packing_base(folder: RunFolder, m: Manifest) -> dict:
    """A motion run's base, as its packing's manifest recorded it ({} if unknown)."""
    if not m.packing:
        return {}
    try:
        return RunFolder(folder.path.parent / m.packing).manifest().base or {}
    except RunFolderError:
        return {}


def _error_line(path: Path) -> str:
    """The first ERROR line an engine printed on its screen (stdout), '' if none."""
    try:
        with open(path, errors="replace") as fh:
            return next((line.strip() for line in fh if line.startswith("ERROR")), "")
    except FileNotFoundError:
        return ""


def _tail(path: Path, lines: int = 3) -> str:
    try:
        text = [t for t in path.read_text(errors="replace").splitlines() if t.strip()]
    except FileNotFoundError:
        return ""
    return " | ".join(text[-lines:])
