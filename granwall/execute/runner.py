"""Running one deck: in a child process through the LAMMPS Python module, or with mpirun lmp.

A run folder holds the deck, ``params.json`` (the resolved scene), ``manifest.json`` (status,
versions, timings per stage), the LAMMPS log and every output. A failing run is marked failed
with the stage, the step and LAMMPS' own error line; nothing in the folder is deleted.
"""

from __future__ import annotations

import ctypes
import json
import os
import signal
import platform
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

from granwall import __version__

from granwall.execute import engine
from granwall.execute.monitor import LogFollower, LogState

LOG = "log.lammps"


class RunError(RuntimeError):
    """A run that did not finish: which run, which stage, why."""

    def __init__(self, run: str, stage: str, reason: str):
        super().__init__(f"run {run} failed in stage '{stage}': {reason}")
        self.run, self.stage, self.reason = run, stage, reason


def write_json(path: Path, data: dict) -> None:
    """Write JSON atomically (a reader never sees half a file)."""
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=False, default=str) + "\n")
    os.replace(tmp, path)


def read_json(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        return None


def versions() -> dict:
    import numpy

    lmp = engine.info()
    return {"granwall": __version__, "lammps": lmp["version"], "lammps_packages": lmp["packages"],
            "python": platform.python_version(), "numpy": numpy.__version__, "host": platform.node()}


def now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def command(deck: str, mpi: int, omp: int, launcher: str | None = None, lmp: str | None = None) -> list[str]:
    """The argv that runs ``deck`` in its folder: Python module for one rank, an MPI launcher
    (the wheel's mpirun, or e.g. srun) with an lmp executable for more."""
    accel = ["-sf", "omp", "-pk", "omp", str(omp)] if omp > 1 else []
    if mpi <= 1 and lmp is None:
        return [sys.executable, "-m", "granwall.execute.runner", deck, *accel]
    exe = [lmp or engine.lmp_executable(), "-in", deck, "-log", LOG, "-screen", "none", *accel]
    if mpi <= 1:
        return exe
    launch = launcher or engine.mpirun_executable()
    return [launch, "-n" if launch.endswith("srun") else "-np", str(mpi), *exe]


def _batch_job() -> dict | None:
    """The batch job this run executes in, from the scheduler's environment."""
    for scheduler, var in (("slurm", "SLURM_JOB_ID"), ("pbs", "PBS_JOBID"), ("lsf", "LSB_JOBID")):
        if os.environ.get(var):
            return {"scheduler": scheduler, "job_id": os.environ[var]}
    return None


def _die_with_parent() -> None:
    """In the child: get SIGKILL when the granwall process dies, so no orphan keeps writing."""
    libc = ctypes.CDLL("libc.so.6", use_errno=True)
    libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG


def execute(folder: Path, mpi: int = 1, omp: int = 1,
            on_progress: Callable[[LogState], None] | None = None, poll: float = 0.5,
            launcher: str | None = None, lmp: str | None = None, deck: str | None = None) -> dict:
    """Run the deck in ``folder`` (its own, or ``deck``, e.g. a resume deck) to the end;
    update and return its manifest."""
    manifest = read_json(folder / "manifest.json") or {}
    argv = command(deck or manifest["deck"], mpi, omp, launcher, lmp)
    env = engine.subprocess_env() | {"OMP_NUM_THREADS": str(omp)}
    manifest.update(status="running", started=now(), command=argv, mpi_ranks=mpi, omp_threads=omp,
                    versions=versions(), pid=None, error=None, batch_job=_batch_job())
    follower = LogFollower(folder / LOG)
    if (folder / LOG).exists():  # an interrupted earlier try: keep its log
        os.replace(folder / LOG, folder / f"log.{int(time.time())}.interrupted")
    t0 = time.monotonic()
    with open(folder / "stdout.txt", "w") as out, open(folder / "stderr.txt", "w") as err:
        proc = subprocess.Popen(argv, cwd=folder, env=env, stdout=out, stderr=err, stdin=subprocess.DEVNULL,
                                preexec_fn=_die_with_parent)
        manifest["pid"] = proc.pid
        write_json(folder / "manifest.json", manifest)
        while proc.poll() is None:
            time.sleep(poll)
            if on_progress:
                on_progress(follower.poll())
    state = follower.poll()
    return _finish(folder, manifest, state, proc.returncode, time.monotonic() - t0)


def _finish(folder: Path, manifest: dict, state: LogState, rc: int, seconds: float) -> dict:
    from granwall.execute.resume import earlier_logs, merged_stages

    dt = manifest["timestep"]
    stages = merged_stages([*earlier_logs(folder), folder / LOG])
    manifest.update(stages=[s.to_dict(dt) for s in stages], finished=now(), pid=None,
                    wall_seconds=round(seconds + manifest.get("earlier_wall_seconds", 0.0), 2))
    capped = [s["label"] for s in manifest["stages"] if s.get("quiescent") is False]
    manifest["not_quiescent"] = capped
    if rc == 0 and state.done:
        manifest["status"] = "done"
        write_json(folder / "manifest.json", manifest)
        return manifest
    stage = state.current.label if state.current and not state.current.done else "setup"
    reason = state.error or _tail(folder / "stderr.txt") or f"exit code {rc}"
    manifest.update(status="failed", error={"stage": stage, "step": state.step, "reason": reason})
    write_json(folder / "manifest.json", manifest)
    log = folder / LOG
    if log.exists():
        os.replace(log, folder / f"log.{int(time.time())}.failed")
    raise RunError(manifest.get("name", folder.name), stage, f"{reason} (step {state.step}; see {folder})")


def _tail(path: Path, lines: int = 3) -> str:
    try:
        text = [t for t in path.read_text(errors="replace").splitlines() if t.strip()]
    except FileNotFoundError:
        return ""
    return " | ".join(text[-lines:])


def _worker(deck: str, extra: list[str]) -> int:
    """Child-process entry: run ``deck`` in the current folder through the LAMMPS Python module."""
    lmp = engine.new_instance(log=LOG, extra=extra)
    try:
        lmp.file(deck)
    except Exception as exc:  # LAMMPS raises on its own errors; the log holds the ERROR line
        print(f"LAMMPS error: {exc}", file=sys.stderr)
        return 1
    finally:
        lmp.close()
    return 0


if __name__ == "__main__":
    sys.exit(_worker(sys.argv[1], sys.argv[2:]))
