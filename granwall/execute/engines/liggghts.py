"""LIGGGHTS 3.8 (the ``liggghts`` executable, OpenMPI): its version, command line and environment."""

from __future__ import annotations

import shutil

from granwall.execute import liggghts_engine, schedulers
from granwall.execute.engines.base import Engine
from granwall.execute.errors import RunError
from granwall.model.engines import LIGGGHTS
from granwall.runfolder.files import LOG


class Liggghts(Engine):
    spec = LIGGGHTS

    def problem(self, scenes: list) -> str | None:
        """No usable LIGGGHTS installed (or one lacking a style the decks use)."""
        usable, why = liggghts_engine.available()
        return None if usable else f"engine = 'liggghts': {why}"

    def identity_version(self) -> str:
        return f"liggghts {liggghts_engine.info()['version_number']}"

    def versions(self, lmp_exe: str | None) -> dict:
        lig = liggghts_engine.info(lmp_exe)
        return {"engine": "liggghts", "liggghts": lig["version"], "liggghts_executable": lig["executable"]}

    def command(self, deck: str, mpi: int, omp: int, launcher: str | None, lmp: str | None) -> list[str]:
        """Always the liggghts executable (``lmp`` names another one), under the system's (OpenMPI)
        mpirun for more than one rank."""
        exe = lmp or liggghts_engine.executable()
        if not exe:
            raise RunError("-", "setup", "no LIGGGHTS executable (apt-get install liggghts, or name it with --lmp)")
        # The screen is stdout (files.STDOUT; -screen none segfaults LIGGGHTS 3.8), line-buffered by
        # stdbuf: LIGGGHTS' own ERROR line reaches the file before an MPI_Abort, which flushes nothing.
        line_buffered = [shutil.which("stdbuf"), "-oL"] if shutil.which("stdbuf") else []
        argv = [*line_buffered, exe, "-in", deck, "-log", LOG]
        if mpi <= 1:
            return argv
        launch = launcher or liggghts_engine.mpirun_executable()
        args = schedulers.launch_args(launch, mpi, wheel_mpich=False)  # srun, flux run
        return [launch, *(["--allow-run-as-root", "--oversubscribe", "-np", str(mpi)] if args is None else args),
                *argv]

    def env(self) -> dict[str, str]:
        """OpenMPI without the venv's MPICH on the loader path, root allowed."""
        return liggghts_engine.subprocess_env()


ENGINE = Liggghts()
