"""LAMMPS (granwall's pinned release, the lammps wheel): its version, command line and environment."""

from __future__ import annotations

import sys
from pathlib import Path

from granwall.execute import engine, schedulers
from granwall.execute.engines.base import Engine
from granwall.execute.errors import RunError
from granwall.execute.liggghts_engine import refused_commands
from granwall.model.engines import LAMMPS
from granwall.runfolder.files import LOG


class Lammps(Engine):
    spec = LAMMPS

    def problem(self, scenes: list) -> str | None:
        """A zcylinder side wall on a LAMMPS without the zcylinder wall style."""
        if any(s.container.backend == "zcylinder" for s in scenes) and not engine.info()["has_zcylinder"]:
            return (f"container.wall_backend = 'zcylinder': LAMMPS {engine.info()['version']} has no "
                    "zcylinder wall style; use 'region' (or 'auto')")
        return None

    def identity_version(self) -> str:
        return str(engine.info()["version"])

    def versions(self, lmp_exe: str | None) -> dict:
        """The LAMMPS that runs the deck: the wheel's, or the ``--lmp`` executable's own (its banner)."""
        lmp = engine.executable_info(lmp_exe) if lmp_exe else engine.info()
        return {"lammps": lmp["version"], "lammps_packages": lmp["packages"],
                "lammps_executable": lmp_exe or "python module"}

    def command(self, deck: str, mpi: int, omp: int, launcher: str | None, lmp: str | None) -> list[str]:
        """The Python module for one rank, an MPI launcher (the wheel's mpirun, or e.g. srun)
        with an lmp executable for more."""
        accel = ["-sf", "omp", "-pk", "omp", str(omp)] if omp > 1 else []
        if mpi <= 1 and lmp is None:
            return [sys.executable, "-m", "granwall.execute.worker", deck, LOG, *accel]
        exe = [lmp or engine.lmp_executable(), "-in", deck, "-log", LOG, "-screen", "none", *accel]
        if mpi <= 1:
            return exe
        launch = launcher or engine.mpirun_executable()
        args = schedulers.launch_args(launch, mpi, wheel_mpich=lmp is None, threads=omp)  # srun, flux run
        return [launch, *(["-np", str(mpi)] if args is None else args), *exe]

    def env(self) -> dict[str, str]:
        """The wheel's MPICH on the loader path."""
        return engine.subprocess_env()

    def check_executable(self, run: str, lmp: str, deck: Path, env: dict) -> None:
        """Refuse a cluster's own LAMMPS that lacks a command of the deck (parsed with -skiprun;
        e.g. Debian's 29 Sep 2021 release has no extract_setting())."""
        try:
            refused = refused_commands(lmp, deck, env)
        except ValueError as exc:
            raise RunError(run, "setup", f"--lmp {exc}") from None
        if refused:
            listed = "; ".join(f"'{cmd}' ({err})" for cmd, err in refused[:3])
            raise RunError(run, "setup", f"{lmp} cannot run this deck: {listed}")


ENGINE = Lammps()
