"""The throughput of this machine, measured: atom-steps per CPU second of a dense packing.

``granwall check`` turns simulated work into core-hours with this number. A constant measured
once on one machine (granwall.model.plan.ATOM_STEPS_PER_SECOND) is wrong on every other one, so
granwall measures it where it runs: a few seconds of LAMMPS (through the Python module, one rank,
one thread) on a small dense packing with the paper's contacts (Contact() defaults), both walls
(the side wall as a moving-wall region, the flat floor), gravity and nve/sphere: the work of a
settle, move_wall or relax stage without granwall's observables (granwall.model.plan.DECK_COST
carries those). It counts CPU seconds of this process, not wall seconds, so that other load on
the machine changes the number little (a wall-clock reading on a busy machine can be 10x low).
The packing's rate over DECK_OVERHEAD is the rate of granwall's own deck in a dense stage, the
throughput granwall.model.plan works with.
The result is cached in ``~/.cache/granwall/throughput.json`` (``$XDG_CACHE_HOME/granwall`` if
set), one entry per host, LAMMPS version and granwall version, so a new machine, a new LAMMPS or
a new granwall measures again; ``granwall check --recalibrate`` measures again anyway.
"""

from __future__ import annotations

import json
import math
import os
import re
import socket
import tempfile
import time
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from granwall import __version__
from granwall.deck.styles import g, pair_style, wall_model
from granwall.model.plan import ATOM_STEPS_PER_SECOND
from granwall.model.schema import GRAIN_DENSITY, Contact

#: The calibration packing: grains on an fcc lattice (nearest neighbours NN_DISTANCE d, just in
#: contact) filling a cylinder of radius RADIUS d from the floor up to HEIGHT d (~1,000 grains).
RADIUS = 4.0
HEIGHT = 21.0
NN_DISTANCE = 0.999
TIMESTEP = 1e-4  # tau, the paper's
WARMUP_STEPS = 2000
#: timed runs: the best of REPEATS runs of STEPS steps, timed in CPU seconds of this process
#: (what the run used, not what other load on the machine took from it)
STEPS = 10000
REPEATS = 3
#: CPU time of one grain-step of granwall's deck in a dense stage (settle, move_wall, relax: the
#: base, computes, guards, samples, checkpoints) over one atom-step of the calibration packing,
#: measured on the demo's two motion decks (docs/performance.md: 73.8 CPU s for 5.05e8
#: grain-steps against 19.0 M atom-steps per CPU second of the calibration).
DECK_OVERHEAD = 2.78
_LOOP = re.compile(r"^Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms", re.M)


@dataclass(frozen=True)
class Throughput:
    """Dense-stage grain-steps per CPU second on one core of granwall's deck, and where the
    number came from (one line, for users)."""

    atom_steps_per_second: float
    source: str
    measured: dict | None = None  # the measurement (atoms, steps, cpu_seconds, host, versions, when)

    def describe(self) -> str:
        return f"{self.atom_steps_per_second / 1e6:.2f} M atom-steps/s per core ({self.source})"


def cache_path() -> Path:
    """``$XDG_CACHE_HOME/granwall/throughput.json``, else ``~/.cache/granwall/throughput.json``."""
    root = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(root) / "granwall" / "throughput.json"


def cache_key(host: str, lammps_version: int | str, granwall_version: str = __version__) -> str:
    """The entry of one machine and software: a measurement holds for nothing else."""
    return f"{host} | LAMMPS {lammps_version} | granwall {granwall_version}"


def read_cache(key: str, path: Path | None = None) -> dict | None:
    """The cached measurement under ``key``; None if absent, unreadable or without a positive
    calibration rate (``packing_atom_steps_per_second``)."""
    try:
        entry = json.loads((path or cache_path()).read_text()).get(key)
    except (OSError, ValueError, AttributeError):
        return None
    if not isinstance(entry, dict):
        return None
    rate = entry.get("packing_atom_steps_per_second")
    if not isinstance(rate, (int, float)) or not math.isfinite(rate) or rate <= 0:
        return None
    return entry


def write_cache(key: str, entry: dict, path: Path | None = None) -> None:
    """Store ``entry`` under ``key``, keeping the other machines' entries (written atomically)."""
    path = path or cache_path()
    try:
        data = json.loads(path.read_text())
        data = data if isinstance(data, dict) else {}
    except (OSError, ValueError):
        data = {}
    data[key] = entry
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    tmp.replace(path)


def calibration_deck(contact: Contact = Contact()) -> str:
    """The LAMMPS deck of the calibration up to the timed runs: a dense packing between both
    walls, warmed up."""
    a = math.sqrt(2) * NN_DISTANCE  # fcc cube edge for that neighbour distance
    half = RADIUS + 1
    wall = wall_model(contact)
    return f"""# granwall throughput calibration: a dense packing with the paper's contacts and both walls
units           lj
atom_style      sphere
dimension       3
boundary        f f f
newton          off
comm_modify     vel yes
region          box block -{half} {half} -{half} {half} -0.5 {HEIGHT + 2} units box
create_box      1 box
neighbor        0.2 bin
neigh_modify    delay 0 every 1 check yes

# ---- grains on an fcc lattice, just touching, filling the cylinder from the floor up ----
lattice         fcc {4 / a**3:.6f}
region          pile cylinder z 0.0 0.0 {RADIUS - 0.55} 0.55 {HEIGHT} units box
create_atoms    1 region pile
displace_atoms  all random 0.002 0.002 0.002 48211 units box
set             type 1 diameter 1.0
set             type 1 density {g(GRAIN_DENSITY)}

# ---- contacts: {pair_style(contact)} ----
pair_style      {pair_style(contact)}
pair_coeff      * *

# ---- walls: the side wall as a (resting) moving-wall region, the flat floor ----
variable        wall_dz equal 0.0
region          side_wall cylinder z 0.0 0.0 {RADIUS} -0.5 {HEIGHT + 2} side in open 1 open 2 units box move NULL NULL v_wall_dz
fix             side_wall all wall/gran/region {wall} region side_wall
fix             floor all wall/gran {wall} zplane 0.0 NULL

# ---- gravity along -z, nve/sphere ----
fix             gravity all gravity 1.0 vector 0 0 -1
fix             integrate all nve/sphere
timestep        {TIMESTEP}
thermo          1000

# ---- warm-up: the lattice sags into contact (the timed runs follow from Python) ----
run             {WARMUP_STEPS}
"""


def measure_now(contact: Contact = Contact(), steps: int = STEPS, repeats: int = REPEATS) -> dict:
    """Run the calibration now (one rank, one thread): the packing's atom-steps per CPU second,
    the best of ``repeats`` runs of ``steps`` steps (their wall-clock loop time is kept too)."""
    from granwall.execute import engine

    with tempfile.TemporaryDirectory(prefix="granwall-calibrate-") as tmp:
        deck, log = Path(tmp) / "calibrate.in", Path(tmp) / "log.lammps"
        deck.write_text(calibration_deck(contact))
        lmp = engine.new_instance(log)
        try:
            lmp.file(str(deck))
            atoms, version, cpu = int(lmp.get_natoms()), lmp.version(), []
            for _ in range(repeats):
                start = time.process_time()
                lmp.command(f"run {steps} pre no post no")
                cpu.append(time.process_time() - start)
        finally:
            lmp.close()
        loops = [float(m[0]) for m in _LOOP.findall(log.read_text())[1:]]  # the first is the warm-up
    best = min(cpu)
    return {"packing_atom_steps_per_second": steps * atoms / best, "atoms": atoms, "steps": steps,
            "cpu_seconds": round(best, 6), "loop_seconds": round(min(loops), 4) if loops else None,
            "runs": repeats, "host": socket.gethostname(), "lammps": version, "granwall": __version__,
            "measured_at": datetime.now(timezone.utc).isoformat(timespec="seconds")}


def throughput(calibrate: bool = True, refresh: bool = False, path: Path | None = None,
               measure: bool = True) -> Throughput:
    """This machine's throughput: cached, else measured now and cached (``measure`` False: the
    constant instead); with ``calibrate`` False or nothing to measure with, granwall's constant
    (measured on the 2-core development machine)."""
    constant = "granwall's constant from the 2-core development machine"
    if not calibrate:
        return Throughput(ATOM_STEPS_PER_SECOND, f"{constant}; no calibration")
    from granwall.execute import engine

    host = socket.gethostname()
    key = cache_key(host, engine.info()["version"])
    path = path or cache_path()
    entry = None if refresh else read_cache(key, path)
    if entry is not None:
        return Throughput(deck_rate(entry), f"{_measured(entry)} on {host} at {entry.get('measured_at', '?')}, "
                                            f"cached in {path}", entry)
    if not measure:
        return Throughput(ATOM_STEPS_PER_SECOND, f"{constant}; `granwall check` measures this machine's")
    entry = measure_now()
    try:
        write_cache(key, entry, path)
        where = f"cached in {path}"
    except OSError as exc:
        where = f"not cached: {path}: {exc.strerror or exc}"
    return Throughput(deck_rate(entry), f"{_measured(entry)} now on {host}: {entry['atoms']} grains x "
                                        f"{entry['steps']} steps in {entry['cpu_seconds']:.2f} CPU s, {where}", entry)


def deck_rate(entry: dict) -> float:
    """Dense-stage grain-steps per CPU second of granwall's deck from a calibration entry."""
    return entry["packing_atom_steps_per_second"] / DECK_OVERHEAD


def _measured(entry: dict) -> str:
    return (f"calibration packing {entry['packing_atom_steps_per_second'] / 1e6:.3g} M atom-steps per CPU s "
            f"/ {DECK_OVERHEAD:g} deck overhead, measured")
