"""The LIGGGHTS engine: finding the ``liggghts`` executable, its version and its styles.

LIGGGHTS has no Python module in granwall's environment: decks always run through the
executable (serial, or under ``mpirun``). Debian's ``liggghts`` package (3.8.0, OpenMPI) puts
it at /usr/bin/liggghts; ``GRANWALL_LIGGGHTS`` names another one. ``liggghts -h`` prints the
version line and every compiled style, which is all granwall needs to know about it.
"""

from __future__ import annotations

import functools
import os
import re
import shutil
import subprocess

#: The LIGGGHTS release granwall's LIGGGHTS physics tests ran on (tests/test_liggghts.py).
TESTED_LIGGGHTS = "3.8.0"

_VERSION = re.compile(r"LIGGGHTS \(Version ([^,)]+)")
_NUMBER = re.compile(r"(\d+\.\d+(?:\.\d+)?)")


def executable() -> str | None:
    """Path of the LIGGGHTS executable (``$GRANWALL_LIGGGHTS`` or ``liggghts`` on PATH), or None."""
    named = os.environ.get("GRANWALL_LIGGGHTS")
    if named:
        return shutil.which(named) or (named if os.access(named, os.X_OK) else None)
    return shutil.which("liggghts")


def mpirun_executable() -> str:
    """The MPI launcher LIGGGHTS was built against: the system's mpirun (Debian: OpenMPI),
    never the Python wheel's MPICH one (a mismatched launcher starts K serial copies)."""
    for candidate in ("/usr/bin/mpirun", "/usr/bin/mpiexec"):
        if os.access(candidate, os.X_OK):
            return candidate
    return shutil.which("mpirun") or "mpirun"


def subprocess_env() -> dict[str, str]:
    """Environment for LIGGGHTS under OpenMPI: the root user may run it (CI containers), and
    the venv's MPICH library folder stays off the loader path."""
    env = {k: v for k, v in os.environ.items() if k != "LD_LIBRARY_PATH"}
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    env.setdefault("OMPI_MCA_rmaps_base_oversubscribe", "1")
    return env


@functools.lru_cache(maxsize=4)
def help_text(exe: str) -> str:
    """What ``exe -h`` prints (version line and compiled styles)."""
    import tempfile

    with tempfile.TemporaryDirectory() as scratch:  # liggghts -h leaves a log.liggghts behind
        out = subprocess.run([exe, "-h"], capture_output=True, text=True, timeout=60, env=subprocess_env(),
                             stdin=subprocess.DEVNULL, cwd=scratch)
    return out.stdout + out.stderr


def styles(text: str) -> dict[str, set[str]]:
    """Compiled styles by section of ``liggghts -h`` ("Fix styles", "Compute styles", ...)."""
    sections: dict[str, set[str]] = {}
    current = None
    for line in text.splitlines():
        head = re.match(r"^\* (.+?)( styles?)?:?\s*$", line.strip())
        if head:
            current = head.group(1).strip().lower()
            sections[current] = set()
        elif current is not None and line.strip():
            sections[current].update(line.split())
    return sections


@functools.lru_cache(maxsize=4)
def info(exe: str | None = None) -> dict:
    """Version and capabilities of the LIGGGHTS executable ``exe`` (default: the installed one).

    Raises FileNotFoundError when there is none."""
    exe = exe or executable()
    if not exe:
        raise FileNotFoundError("no LIGGGHTS executable: install it (Debian: apt-get install liggghts) "
                                "or name it in GRANWALL_LIGGGHTS")
    text = help_text(exe)
    match = _VERSION.search(text)
    if not match:
        raise RuntimeError(f"{exe} -h does not print a LIGGGHTS version line: is it LIGGGHTS?")
    found = styles(text)
    fixes, computes = found.get("fix", set()), found.get("compute", set())
    number = _NUMBER.search(match.group(1))
    return {
        "engine": "liggghts",
        "version": match.group(1),
        "version_number": number.group(1) if number else match.group(1),
        "executable": exe,
        "has_pair_gran": "gran" in found.get("pair", set()),
        "has_hooke_stiffness": "hooke/stiffness" in found.get("normal models for pair gran", set()),
        "has_wall_gran": "wall/gran" in fixes,
        "has_insert_rate_region": "insert/rate/region" in fixes,
        "has_halt": "halt" in fixes,
        "has_pair_gran_local": "pair/gran/local" in computes,
        "has_stress_atom": "stress/atom" in computes,
    }


def available() -> tuple[bool, str]:
    """(True, version) when a usable LIGGGHTS is installed, else (False, why not)."""
    try:
        i = info()
    except (FileNotFoundError, RuntimeError, OSError, subprocess.SubprocessError) as exc:
        return False, str(exc)
    missing = [k for k in ("has_pair_gran", "has_hooke_stiffness", "has_wall_gran", "has_insert_rate_region",
                           "has_stress_atom") if not i[k]]
    if missing:
        return False, f"LIGGGHTS {i['version']} at {i['executable']} lacks {', '.join(missing)}"
    return True, i["version"]


# ---- a cluster's own LAMMPS (or LIGGGHTS): does it take every command of a deck? -------------

#: Errors that ``-skiprun`` itself causes (no run: computes are never current), not refusals.
_SKIPRUN_ARTEFACTS = ("Compute used in variable between runs is not current",
                      "compute cannot be invoked before initialization by a run")


def _probe(exe: str, scratch, env: dict | None) -> list[str]:
    """The log lines of ``exe -skiprun -in probe.in`` in ``scratch``; ValueError when ``exe``
    cannot be started or is not LAMMPS (it writes no LAMMPS log)."""
    from pathlib import Path

    try:
        proc = subprocess.run([exe, "-skiprun", "-in", "probe.in", "-log", "probe.log", "-screen", "none"],
                              cwd=scratch, env=env, capture_output=True, timeout=300, stdin=subprocess.DEVNULL,
                              check=False, text=True, errors="replace")
    except (OSError, subprocess.SubprocessError) as exc:
        raise ValueError(f"{exe} cannot be started ({exc})") from None
    log = Path(scratch) / "probe.log"
    lines = log.read_text(errors="replace").splitlines() if log.exists() else []
    if not any(line.startswith(("LAMMPS (", "LIGGGHTS (")) for line in lines[:5]):
        said = " ".join((proc.stdout + proc.stderr).split())[:80]
        raise ValueError(f"{exe} is not LAMMPS: it wrote no LAMMPS log (exit code {proc.returncode}"
                         + (f", it printed: {said}" if said else "") + ")")
    return lines


def refused_commands(exe: str, deck: str | os.PathLike, env: dict | None = None,
                     max_tries: int = 25) -> list[tuple[str, str]]:
    """(command, error line) for every command of the deck file ``deck`` that the executable
    ``exe`` refuses, found by running it with ``-skiprun`` (every command is parsed and set up,
    no run is made) in a scratch folder, commenting out each refused command and trying again.
    Example: Debian's LAMMPS 29 Sep 2021 refuses extract_setting() in a variable, ``compute
    reduce ... inputs local`` and ``dump_modify ... colname`` of granwall's decks."""
    import tempfile
    from pathlib import Path

    lines = Path(deck).read_text().splitlines()
    refused: list[tuple[str, str]] = []
    with tempfile.TemporaryDirectory() as top:
        # the deck's folder's siblings (a motion deck reads ../packing-*/final.restart), linked
        for sibling in Path(deck).resolve().parent.parent.iterdir():
            if sibling.is_dir() and sibling != Path(deck).resolve().parent:
                (Path(top) / sibling.name).symlink_to(sibling, target_is_directory=True)
        scratch = Path(top) / "deck"
        scratch.mkdir()
        for _ in range(max_tries):
            (Path(scratch) / "probe.in").write_text("\n".join(lines) + "\n")
            log = _probe(exe, scratch, env)
            error = next((i for i, line in enumerate(log) if line.startswith("ERROR")), None)
            if error is None:
                break
            command = next((ln for ln in reversed(log[:error]) if ln.strip() and not ln.startswith(("WARNING", " "))), "")
            index = next((i for i, ln in enumerate(lines) if ln.split()[:3] == command.split()[:3] and ln.split()
                          and not ln.startswith("#")), None)
            if not any(a in log[error] for a in _SKIPRUN_ARTEFACTS):
                refused.append((" ".join(command.split()), log[error].strip()))
            if index is None:
                break
            lines[index] = "# " + lines[index]
            while lines[index].rstrip().endswith("&") and index + 1 < len(lines):
                index += 1
                lines[index] = "# " + lines[index]
    return refused
