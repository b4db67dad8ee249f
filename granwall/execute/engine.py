"""Loading the LAMMPS engine: the Python module, its MPI library, its version and styles.

The ``lammps[mpi]`` wheel links against the ``mpich`` wheel's ``libmpi.so.12``, which sits in
the environment's ``lib/`` folder, off the loader path. The wheel's ``lmp`` wrapper sets
LD_LIBRARY_PATH itself; the Python module does not, so granwall preloads the library.
"""

from __future__ import annotations

import ctypes
import functools
import importlib.util
import json
import os
import shutil
import sys
from pathlib import Path

#: The LAMMPS release granwall's physics tests were run on (wall models differ between releases).
PINNED_LAMMPS = 20250722


def mpi_library_dirs() -> list[Path]:
    """Folders that may hold the mpich wheel's libmpi.so.12 (the running environment first)."""
    dirs = [Path(sys.prefix) / "lib", Path(sys.base_prefix) / "lib"]
    return [d for d in dirs if (d / "libmpi.so.12").exists()]


@functools.lru_cache(maxsize=1)
def preload_mpi() -> Path | None:
    """Load libmpi.so.12 globally so that ``import lammps`` finds it; return its folder."""
    for folder in mpi_library_dirs():
        ctypes.CDLL(str(folder / "libmpi.so.12"), mode=ctypes.RTLD_GLOBAL)
        return folder
    return None


def import_lammps():
    """The ``lammps`` Python module, importable whatever LD_LIBRARY_PATH says."""
    preload_mpi()
    import lammps  # noqa: PLC0415 - needs the preload above

    return lammps


def new_instance(log: str | os.PathLike = "none", screen: bool = False, extra: list[str] | None = None):
    """A fresh LAMMPS instance writing its log to ``log``."""
    lammps = import_lammps()
    args = ["-log", str(log)] + ([] if screen else ["-screen", "none"]) + list(extra or [])
    return lammps.lammps(cmdargs=args)


@functools.lru_cache(maxsize=1)
def info() -> dict:
    """Version and capabilities of the installed LAMMPS (recorded in every manifest). Asking a
    LAMMPS instance takes ~0.15 s, so the answer is kept in ``$XDG_CACHE_HOME/granwall`` (else
    ~/.cache/granwall) under granwall's version and the shared library's path, size and
    modification time: a rebuilt or replaced LAMMPS, or another granwall, asks again."""
    from granwall import __version__  # noqa: PLC0415

    lib, path = _library_key(), _cache_dir() / "lammps-info.json"
    key = f"{lib}:granwall {__version__}"
    try:
        cached = json.loads(path.read_text())
        info = cached.get("info") if isinstance(cached, dict) and cached.get("key") == key and lib else None
        if isinstance(info, dict) and INFO_KEYS <= set(info):
            return info
    except (OSError, ValueError):
        pass  # unreadable or another granwall's entry: asked again and rewritten
    found = _ask_lammps()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps({"key": key, "info": found}))
        os.replace(tmp, path)
    except OSError:
        pass  # no writable cache: ask again next time
    return found


#: What info() answers (a cached entry lacking one is asked again).
INFO_KEYS = {"version", "python_module", "packages", "mpi", "has_zcylinder", "has_pair_gran", "has_wall_region"}


def _ask_lammps() -> dict:
    lmp = new_instance()
    try:
        return {
            "version": lmp.version(),
            "python_module": import_lammps().__version__,
            "packages": [p for p in lmp.installed_packages if p in ("GRANULAR", "OPENMP", "EXTRA-FIX")],
            "mpi": bool(lmp.has_mpi_support),
            "has_zcylinder": lmp.version() < 20260201,
            "has_pair_gran": lmp.has_style("pair", "gran/hooke/history"),
            "has_wall_region": lmp.has_style("fix", "wall/gran/region"),
        }
    finally:
        lmp.close()


def _cache_dir() -> Path:
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "granwall"


def _library_key() -> str:
    """'path:size:mtime_ns' of the lammps module's liblammps.so; '' when it cannot be found."""
    spec = importlib.util.find_spec("lammps")
    if spec is None or not spec.submodule_search_locations:
        return ""
    for folder in spec.submodule_search_locations:
        lib = Path(folder) / "liblammps.so"
        if lib.exists():
            st = lib.resolve().stat()
            return f"{lib.resolve()}:{st.st_size}:{st.st_mtime_ns}"
    return ""


@functools.lru_cache(maxsize=8)
def executable_info(lmp: str) -> dict:
    """Version and packages of a LAMMPS executable other than the wheel's (``lmp -h``: its banner
    '... Simulator - 29 Sep 2021 - Update 2' and 'Installed packages:'), for the run's manifest;
    'unknown' where it does not answer within 30 s."""
    import subprocess  # noqa: PLC0415

    try:
        out = subprocess.run([lmp, "-h"], capture_output=True, text=True, timeout=30, env=subprocess_env()).stdout
    except (OSError, subprocess.SubprocessError):
        out = ""
    banner = next((ln for ln in out.splitlines() if "Simulator - " in ln), "")
    lines = out.splitlines()
    start = next((i for i, ln in enumerate(lines) if ln.startswith("Installed packages")), None)
    packages = []
    for ln in (lines[start + 1:] if start is not None else []):
        if packages and not ln.strip():
            break
        packages += ln.split()
    return {"version": banner.split("Simulator - ", 1)[1].strip() if banner else "unknown", "packages": packages}


def lmp_executable() -> str:
    """The LAMMPS executable of this environment (the wheel's ``lmp`` wrapper)."""
    here = Path(sys.prefix) / "bin" / "lmp"
    return str(here) if here.exists() else (shutil.which("lmp") or "lmp")


def mpirun_executable() -> str:
    """The MPI launcher that matches the wheel's MPICH."""
    here = Path(sys.prefix) / "bin" / "mpirun"
    return str(here) if here.exists() else (shutil.which("mpirun") or "mpirun")


def subprocess_env() -> dict[str, str]:
    """Environment for ``mpirun lmp``: the MPI library folder on LD_LIBRARY_PATH."""
    env = dict(os.environ)
    libs = [str(d) for d in mpi_library_dirs()]
    if env.get("LD_LIBRARY_PATH"):
        libs.append(env["LD_LIBRARY_PATH"])
    env["LD_LIBRARY_PATH"] = os.pathsep.join(libs)
    return env
