"""What granwall adds to bare LAMMPS: its deck per stage, its runner, and the side-wall backend.

    python benchmarks/overhead.py [-o runs/bench-overhead] [--steps 5000] [--pairs 5]
                                  [--run-steps 4000 20000] [--run-pairs 4] [--only decks exec backend]

Everything runs on one settled packing: the demo's (campaigns/demo.yaml: 1,000 grains poured
into R = 3 d and settled to E_k <= 1e-8 mgd per grain), made once by ``granwall exec`` of the
packing folder of a small campaign (``overhead.yaml``, written into the output folder: the demo
with one wall velocity, 0.1 d/tau, and short motion stages) and reused by later calls.

``decks``: granwall's decks, rendered from the templates with the demo's observe settings
(thermo every 0.5 tau, profiles every 2 tau, checkpoints every 5 tau) and only the stage
lengths cut to ``--steps`` steps (settle and relax never reach their threshold, 1e-30 mgd),
against a **bare** deck made from the same rendered text: the same system, contacts, floor and
side-wall fixes (their ``contacts`` per-atom arrays dropped), gravity, nve/sphere and freeze, the
same wall movement, and nothing else (no thermo variables, guards, profiles, dumps, checkpoints).
Cost per stage is LAMMPS' CPU time in the stage's run loops (``Loop time`` x ``% CPU use`` of
every run between the stage's begin marker and the next, its stage-end sample included; the
decks' runs print LAMMPS' timing summary, ``post yes``), and the same ratio normalised by each
run's Pair time (loop / Pair of A over that of B): both decks do the same pair work, and the
ratio then cancels the neighbours' load, which on this 2-core VM slows a whole run by up to
1.5x at 99 % CPU use. The goal is judged on the normalised ratio. The whole process's CPU
time (``wait4`` user + system) and the CPU outside the loops are given too. Ablations say what
in the deck costs it: granwall's deck without the speed guard (``fix halt 10``), with it every
100 steps, with it reading ``compute ke/atom`` instead of an atom-style variable, without the
move's profile series, with the overlap guard and record every 10^6 steps instead of 1,000,
and the bare deck with the walls' ``contacts`` arrays kept.

``exec``: ``granwall exec`` of a fresh copy of the motion folder against plain ``lmp -in
motion.in`` in another fresh copy of the same folder (back to back), at two lengths
(``--run-steps``: steps of move_wall + relax): wall, CPU and loop seconds, and granwall's extra
wall time outside LAMMPS' loops (start-up, bookkeeping); that extra over the wall time of the
demo's shortest motion run (2e5 steps at ``lmp``'s measured rate) is the goal's ratio. And
``granwall run overhead.yaml`` (both motion runs, a fresh output folder holding the finished
packing) against the two ``lmp -in``.

``backend``: granwall's motion deck with the side wall as a moving ``region``
(``wall/gran/region``) against the ``zcylinder`` wall (``wall/gran ... zcylinder``, moved by
``shear``), and the same for the bare deck.

Every comparison runs in interleaved rounds (A B, then B A, ...; all variants of a block in one
round) and reports the median ratio over the rounds with its range. Before and after each block
the load average and the other processes' CPU use (sampled over 3 s) are recorded; a block
with other work on the machine is labelled busy. Exits 1 when a goal is missed: granwall's deck
<= 1.05x the bare deck per stage (Pair-normalised), ``granwall exec`` <= 1.02x ``lmp -in``'s wall
time for the demo's shortest motion run.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from granwall.deck.render import render_deck  # noqa: E402
from granwall.execute import engine  # noqa: E402
from granwall.model.schema import Scene  # noqa: E402

GOAL_DECK = 1.05  # granwall's deck against the bare deck, CPU per stage
GOAL_EXEC = 1.02  # granwall exec against lmp -in, wall time of a demo-length motion run
DEMO_MOTION_STEPS = 100_000 + 100_000  # the demo's shortest motion run: 1 d at 0.1 d/tau, relax ~10 tau
STAGES = ("settle", "move_wall", "relax")
SECTIONS = ("Pair", "Neigh", "Comm", "Modify", "Output", "Other")
GRANWALL = str(Path(sys.prefix) / "bin" / "granwall")


# ---- the machine: load and what else runs -------------------------------------------------------


def _proc_times() -> dict[int, tuple[int, float, str]]:
    """pid -> (parent pid, CPU seconds so far, command line) of every process."""
    out, tick = {}, os.sysconf("SC_CLK_TCK")
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
            fields = stat[stat.rindex(")") + 2:].split()
            cmd = Path(f"/proc/{entry}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        out[int(entry)] = (int(fields[1]), (int(fields[11]) + int(fields[12])) / tick, cmd.strip())
    return out


def _ours(procs: dict[int, tuple[int, float, str]]) -> set[int]:
    """This benchmark's process and its descendants."""
    mine, grew = {os.getpid()}, True
    while grew:
        grew = False
        for pid, (ppid, _, _) in procs.items():
            if ppid in mine and pid not in mine:
                mine.add(pid)
                grew = True
    return mine


def machine_state(sample: float = 3.0) -> dict:
    """Load average and the other processes' CPU use (cores, over ``sample`` s), busiest first."""
    before = _proc_times()
    time.sleep(sample)
    after = _proc_times()
    mine = _ours(after) | _ours(before)
    others = []
    for pid, (_, cpu, cmd) in after.items():
        if pid in mine or pid not in before:
            continue
        used = (cpu - before[pid][1]) / sample
        if used >= 0.05:
            others.append((round(used, 2), cmd[:90]))
    others.sort(reverse=True)
    return {"at": time.strftime("%H:%M:%S", time.gmtime()) + " UTC", "load": [round(x, 2) for x in os.getloadavg()],
            "others_cores": round(sum(u for u, _ in others), 2), "others": others[:6]}


def describe_state(state: dict) -> str:
    """One line: time, load average, other processes' CPU."""
    load = " ".join(f"{x:.2f}" for x in state["load"])
    who = "; ".join(f"{u:.2f} {c}" for u, c in state["others"][:3]) or "nothing"
    return f"{state['at']} load {load}, others {state['others_cores']:.2f} cores ({who})"


def wait_quiet(limit: float, max_wait: float) -> dict:
    """Wait (60 s at a time, at most ``max_wait`` s) until the 1-min load average is <= ``limit``
    and other processes use < 0.3 cores; the machine's state at the end."""
    t0 = time.monotonic()
    while True:
        state = machine_state()
        if (state["load"][0] <= limit and state["others_cores"] < 0.3) or time.monotonic() - t0 >= max_wait:
            return state
        print(f"  busy, waiting: {describe_state(state)}", flush=True)
        time.sleep(60)


class Block:
    """A timed block: the machine's state before and after, and whether others used it meanwhile."""

    def __init__(self, name: str, notes: dict):
        self.name, self.notes = name, notes

    def __enter__(self):
        self.before = machine_state()
        print(f"[{self.name}] before: {describe_state(self.before)}", flush=True)
        return self

    def __exit__(self, *exc):
        self.after = machine_state()
        busy = max(self.before["others_cores"], self.after["others_cores"]) >= 0.2
        print(f"[{self.name}] after:  {describe_state(self.after)}{'  -- BUSY machine' if busy else ''}",
              flush=True)
        self.notes[self.name] = {"before": self.before, "after": self.after, "busy": busy}
        return False


# ---- running and reading ---------------------------------------------------------------------------


def timed(argv: list[str], cwd: Path, stdout=subprocess.DEVNULL) -> tuple[float, float]:
    """Run ``argv`` (niced) in ``cwd``; its wall and CPU seconds (user + system, children included)."""
    t0 = time.monotonic()
    proc = subprocess.Popen(["nice", "-n", "5", *argv], cwd=cwd, env=engine.subprocess_env(), stdout=stdout,
                            stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    wall = time.monotonic() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(argv)} in {cwd} failed (exit {proc.returncode})")
    return wall, usage.ru_utime + usage.ru_stime


def run_lmp(deck: Path, tag: str) -> dict:
    """``lmp -in deck`` (log ``deck.tag.log``): wall, CPU and per-stage timings."""
    log = deck.with_suffix(f".{tag}.log")
    wall, cpu = timed([engine.lmp_executable(), "-in", deck.name, "-log", log.name, "-screen", "none"], deck.parent)
    return {"wall": wall, "cpu": cpu, "stages": stage_timings(log.read_text())}


LOOP = re.compile(r"^Loop time of ([\d.eE+-]+) on (\d+) procs for (\d+) steps")
CPU_USE = re.compile(r"^([\d.]+)% CPU use")
SECTION = re.compile(r"^(Pair|Neigh|Comm|Output|Modify|Other)\s*\|\s*([\d.eE+-]+)\s*\|\s*([\d.eE+-]+)"
                     r"\s*\|\s*([\d.eE+-]+)")
BEGIN = re.compile(r"^GRANWALL-STAGE begin (\w+)")


def stage_timings(log: str) -> dict[str, dict]:
    """Per stage: loop seconds, CPU seconds in the loops (loop x % CPU use), steps and the
    sections' average (min, max: ``Pair_min``, ``Pair_max``) seconds over the ranks, summed over
    every run from the stage's begin marker to the next one."""
    out, stage, last = {}, None, None
    for line in log.splitlines():
        if m := BEGIN.match(line):
            stage = m.group(1)
            out.setdefault(stage, {"loop": 0.0, "cpu": 0.0, "steps": 0, "runs": 0}
                           | {f"{k}{end}": 0.0 for k in SECTIONS for end in ("", "_min", "_max")})
        elif stage and (m := LOOP.match(line)):
            last = float(m.group(1))
            out[stage]["loop"] += last
            out[stage]["steps"] += int(m.group(3))
            out[stage]["runs"] += 1
        elif stage and last is not None and (m := CPU_USE.match(line)):
            out[stage]["cpu"] += last * float(m.group(1)) / 100
            last = None
        elif stage and (m := SECTION.match(line)):
            out[stage][m.group(1)] += float(m.group(3))
            out[stage][m.group(1) + "_min"] += float(m.group(2))
            out[stage][m.group(1) + "_max"] += float(m.group(4))
    return out


def median_range(values: list[float]) -> str:
    return f"{statistics.median(values):.3f} ({min(values):.3f}-{max(values):.3f})"


# ---- the packing and the decks -----------------------------------------------------------------------


def campaign_data(run_steps: list[int]) -> dict:
    """The demo, one wall velocity (0.1 d/tau), motion runs of ``run_steps`` steps (move_wall + a
    2,000-step relax that never reaches its threshold)."""
    data = yaml.safe_load((ROOT / "campaigns" / "demo.yaml").read_text())
    data["name"] = "overhead"
    data["description"] = "benchmarks/overhead.py: the demo's packing, short motion runs"
    relax = 2000
    protocol = [s for s in data["protocol"] if s["stage"] in ("fill", "settle")]
    protocol += [{"stage": "move_wall", "wall_velocity": 0.1, "time": (run_steps[0] - relax) * data["timestep"]},
                 {"stage": "relax", "ke_threshold": 1e-30, "max_time": relax * data["timestep"],
                  "check_every": relax * data["timestep"]}]
    data["protocol"] = protocol
    data["sweep"] = {"mode": "product", "axes": {
        "protocol.move_wall.time": [round((n - relax) * data["timestep"], 6) for n in run_steps]}}
    return data


def prepare(folder: Path, run_steps: list[int]) -> tuple[Path, dict[int, Path]]:
    """The campaign under ``folder/campaign`` with its packing run (once); the packing folder and
    the pristine motion folder for each length in ``run_steps``."""
    yml = folder / "overhead.yaml"
    yml.write_text(yaml.safe_dump(campaign_data(run_steps), sort_keys=False))
    outdir = folder / "campaign"
    done = subprocess.run([GRANWALL, "render", str(yml), "-o", str(outdir)], capture_output=True, text=True)
    if done.returncode != 0 and "stale" in done.stdout + done.stderr:
        # granwall's decks changed since the packing was made: make it again (one rank: the same packing)
        print(f"note: {outdir} was made by an earlier granwall (stale); made again", flush=True)
        shutil.rmtree(outdir)
        done = subprocess.run([GRANWALL, "render", str(yml), "-o", str(outdir)], capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"granwall render {yml}: {(done.stdout + done.stderr).strip()[-400:]}")
    packing = next(outdir.glob("packing-*"))
    if json.loads((packing / "manifest.json").read_text())["status"] != "done":
        print(f"making the settled packing once: granwall exec {packing} (~1-2 min of one core)", flush=True)
        subprocess.run(["nice", "-n", "5", GRANWALL, "exec", str(packing)], check=True)
    motions = {}
    for path in outdir.iterdir():
        params = path / "params.json"
        if path.is_dir() and not path.name.startswith("packing-") and params.exists():
            move = next(s for s in json.loads(params.read_text())["protocol"] if s["stage"] == "move_wall")
            motions[round(move["time"] / 1e-4) + 2000] = path
    return packing, motions


def scene_for(steps: int, backend: str = "auto", grains: int | None = None, radius: float | None = None,
              fill_height: float | None = None) -> Scene:
    """The demo's scene with settle, move_wall and relax cut to ``steps`` steps each; optionally
    another grain count, radius (d) and pour height (d; the pour region 20 d thick)."""
    data = campaign_data([steps])
    data.pop("sweep")
    for key in ("name", "description"):
        data.pop(key)
    if grains:
        data["particles"]["count"] = grains
    if radius:
        data["container"]["radius"] = radius
    if fill_height:
        data["protocol"][0] |= {"height": fill_height, "thickness": 20.0}
    tau = steps * data["timestep"]
    for stage in data["protocol"]:
        if stage["stage"] == "settle":
            stage |= {"ke_threshold": 1e-30, "max_time": tau, "check_every": min(tau, 0.5)}
        elif stage["stage"] == "move_wall":
            stage["time"] = tau
        elif stage["stage"] == "relax":
            stage |= {"max_time": tau, "check_every": min(tau, 0.5)}
    data["container"]["wall_backend"] = backend
    return Scene.model_validate(data)


def granwall_decks(scene: Scene, restart: Path) -> dict[str, str]:
    """granwall's settle deck (the packing deck read from ``restart``, its fill taken out) and
    motion deck (move_wall, relax), each run with LAMMPS' timing summary (``post yes``)."""
    run = {"name": "bench-overhead", "hash": "-"}
    packing = render_deck(scene, "packing", run, restart=str(restart)).text
    begin = packing.index('print           "GRANWALL-STAGE begin fill')
    end = packing.index("\n", packing.index('"GRANWALL-STAGE end fill'))
    packing = packing[:begin] + "# (fill taken out: the settled packing is read from the restart file)" + packing[end:]
    motion = render_deck(scene, "motion", run, restart=str(restart)).text
    return {"settle": with_timing(packing), "motion": with_timing(motion)}


def with_timing(text: str) -> str:
    """``text`` with LAMMPS' end-of-run summary (CPU use, timing breakdown) after every run:
    granwall's runs say ``post no``, which prints only the loop time."""
    out, n = re.subn(r"^(run\s.*) post no$", r"\1 post yes", text, flags=re.M)
    if n == 0:
        raise ValueError("no 'run ... post no' in the deck")
    return out


#: commands of granwall's preamble that the bare deck keeps (with the wall fixes' ``contacts`` dropped)
BARE_KEEP = re.compile(r"^(units|atom_style|dimension|boundary|newton|comm_modify|read_restart|neighbor|"
                       r"neigh_modify|pair_style|pair_coeff|timestep|fix\s+(floor|side_wall|gravity|integrate|freeze)"
                       r"|region\s+side_wall|variable\s+wall_\w+)\b")
#: the preamble's observables of the floor and the grains under the base (all the bare deck drops there)
BARE_DROP = re.compile(r"^(compute\s+floor_sum|variable\s+(floor_contacts|floor_load|under_base)|region\s+under_base)\b")


def bare_deck(text: str, steps: int, contacts: bool = False) -> str:
    """The bare deck of granwall's deck ``text``: its system, contacts, walls, gravity,
    integration and freeze, the same wall movement per stage, and ``run steps`` per stage.
    ``contacts``: keep the walls' per-atom contact arrays (nothing reads them)."""
    head = text[:text.index("\n# ---- Domain decomposition")]
    lines = ["# granwall benchmark: the BARE deck (pair, walls, gravity, nve/sphere, freeze only)"]
    for line in head.splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        if BARE_KEEP.match(line):
            lines.append(line if contacts else line.removesuffix(" contacts"))
        elif not BARE_DROP.match(line):
            raise ValueError(f"bare deck: unexpected command in granwall's preamble: {line}")
    for block in text.split("\n# Stage: ")[1:]:
        stage = block.split()[0]
        if stage == "fill" or 'GRANWALL-STAGE begin' not in block:
            continue
        body = block[:block.index("\n# ---- Sample")] if "\n# ---- Sample" in block else block
        pre, post = body.split("\nlabel ", 1)
        wall = re.compile(r"^(variable\s+wall_(z0|t0|velocity)|unfix\s+side_wall|fix\s+side_wall)\b")
        lines.append(f'print           "GRANWALL-STAGE begin {stage}"')
        lines += [ln if contacts else ln.removesuffix(" contacts") for ln in pre.splitlines() if wall.match(ln)]
        lines.append(f"run             {steps}")
        lines += [ln if contacts else ln.removesuffix(" contacts") for ln in post.splitlines() if wall.match(ln)]
        lines.append(f'print           "GRANWALL-STAGE end {stage}"')
    return "\n".join(lines) + "\n"


def ablations(motion: str) -> dict[str, str]:
    """granwall's motion deck with one piece taken out or thinned."""
    def drop(text: str, pattern: str) -> str:
        out, n = re.subn(pattern, "", text, flags=re.M)
        if n == 0:
            raise ValueError(f"ablation: {pattern!r} not in the deck")
        return out
    sparse = drop(motion, r"^fix\s+overlap_blowup all halt 1000 .*\n")
    sparse = sparse.replace("fix             overlap_record all ave/histo 1000 1 1000 ",
                            "fix             overlap_record all ave/histo 1000000 1 1000000 ")
    guard = ("compute         ke_grain_trans mobile ke/atom\n"
             "compute         guard_ke_max mobile reduce max c_ke_grain_trans\n")
    if guard not in motion:
        raise ValueError("ablation: the speed guard is not written as expected")
    # the guard as it was before issue 11: an atom-style formula for v^2 (slower than compute ke/atom)
    formula_guard = motion.replace(guard, "compute         ke_grain_trans mobile ke/atom\n"  # the rattlers read it
                                          "variable        grain_speed2 atom vx*vx+vy*vy+vz*vz\n"
                                          "compute         guard_ke_max mobile reduce max v_grain_speed2\n")
    formula_guard = re.sub(r"^variable        max_speed equal .*$", "variable        max_speed equal sqrt(c_guard_ke_max)",
                           formula_guard, flags=re.M)
    return {
        "no_speed_guard": drop(motion, r"^fix\s+speed_blowup .*\n"),
        "speed_guard_every_10": motion.replace("fix             speed_blowup all halt 100 ",
                                               "fix             speed_blowup all halt 10 "),
        "speed_guard_formula": formula_guard,
        "no_profile_series": drop(drop(motion, r"^fix\s+profile_series .*\n"), r"^unfix\s+profile_series\n"),
        "sparse_overlap": sparse,
    }


# ---- the three blocks ------------------------------------------------------------------------------


def interleave(names: list[str], rounds: int):
    """The order of ``names`` in each round: forward, backward, forward, ..."""
    for r in range(rounds):
        yield r, (names if r % 2 == 0 else names[::-1])


def ab_pairs(paths: dict[str, Path], pairs: list[tuple[str, str]], rounds: int,
             on_round=None) -> list[list[tuple[dict, dict]]]:
    """Run each pair (A, B) of decks back to back, A B in even rounds and B A in odd ones (a
    neighbour on the machine slows both alike), ``rounds`` times; per pair, per round (A, B)."""
    out: list[list[tuple[dict, dict]]] = [[] for _ in pairs]
    for r in range(rounds):
        for i, (a, b) in enumerate(pairs):
            order = (a, b) if r % 2 == 0 else (b, a)
            got = {name: run_lmp(paths[name], f"r{r}{'ab'[k]}") for k, name in enumerate(order)}
            out[i].append((got[a], got[b]))
        if on_round:
            on_round(r, out)
    return out


def pair_row(stage: str, a: str, b: str, samples: list[tuple[dict, dict]]) -> dict:
    """One row: A against B in ``stage`` (CPU in the stage's loops), with both breakdowns, and the
    Pair-normalised ratio (A's loop / Pair over B's): both decks do the same pair work (the same
    packing, contacts and steps; a guard or an observable changes no trajectory), and a run's
    Pair and other sections take turns every step, so that a neighbour's load, which slows
    whole runs by up to 1.5x on this machine, cancels."""
    def per_pair(x: dict) -> float:  # loop time over Pair time: what the machine's speed does not change
        return x["stages"][stage]["loop"] / x["stages"][stage]["Pair"]
    return {"stage": stage, "variant": a, "against": b,
            "ratio": [x["stages"][stage]["cpu"] / y["stages"][stage]["cpu"] for x, y in samples],
            "norm": [per_pair(x) / per_pair(y) for x, y in samples],
            "cpu": [x["stages"][stage]["cpu"] for x, _ in samples],
            "against_cpu": [y["stages"][stage]["cpu"] for _, y in samples],
            "sections": {k: statistics.median(x["stages"][stage][k] for x, _ in samples) for k in SECTIONS},
            "against_sections": {k: statistics.median(y["stages"][stage][k] for _, y in samples) for k in SECTIONS},
            "runs": samples[0][0]["stages"][stage]["runs"]}


def deck_block(folder: Path, restart: Path, steps: int, rounds: int, notes: dict) -> tuple[list[dict], bool]:
    """granwall's decks against the bare decks, and the ablations against granwall's motion deck
    (the bare deck with contacts against the bare deck); rows and whether a goal was missed."""
    decks_dir = folder / "decks"
    decks_dir.mkdir(exist_ok=True)
    g = granwall_decks(scene_for(steps), restart)
    decks = {"granwall_settle": g["settle"], "bare_settle": bare_deck(g["settle"], steps),
             "granwall_motion": g["motion"], "bare_motion": bare_deck(g["motion"], steps),
             "bare_motion_contacts": bare_deck(g["motion"], steps, contacts=True)} | ablations(g["motion"])
    paths = {}
    for name, text in decks.items():
        paths[name] = decks_dir / f"{name}.in"
        paths[name].write_text(text)
    pairs = [("granwall_settle", "bare_settle"), ("granwall_motion", "bare_motion")]
    pairs += [(name, "granwall_motion") for name in ablations(g["motion"])]
    pairs += [("bare_motion_contacts", "bare_motion")]

    def progress(r, out):
        def norm(x, y, stage):
            return (x["stages"][stage]["loop"] / x["stages"][stage]["Pair"]) / (
                y["stages"][stage]["loop"] / y["stages"][stage]["Pair"])
        print(f"  round {r + 1}/{rounds}: granwall / bare, Pair-normalised: settle "
              f"{norm(*out[0][-1], 'settle'):.3f}, move_wall {norm(*out[1][-1], 'move_wall'):.3f}, "
              f"relax {norm(*out[1][-1], 'relax'):.3f}", flush=True)

    with Block("decks", notes):
        results = ab_pairs(paths, pairs, rounds, progress)
    rows, missed = [], False
    for (a, b), samples in zip(pairs, results):
        for stage in (("settle",) if a.endswith("settle") else ("move_wall", "relax")):
            row = pair_row(stage, a, b, samples)
            rows.append(row)
            if b.startswith("bare_") and a.startswith("granwall_") and statistics.median(row["norm"]) > GOAL_DECK:
                missed = True
    notes["decks_whole_process"] = {kind: [x["cpu"] / y["cpu"] for x, y in results[i]]
                                    for i, kind in ((0, "settle"), (1, "motion"))}

    def outside(x: dict) -> float:  # CPU s outside the run loops: start-up, setup, samples, restart
        return x["cpu"] - sum(t["cpu"] for t in x["stages"].values())
    notes["decks_outside_loops"] = {kind: {"granwall": [outside(x) for x, _ in results[i]],
                                           "bare": [outside(y) for _, y in results[i]]}
                                    for i, kind in ((0, "settle"), (1, "motion"))}
    return rows, missed


def exec_block(folder: Path, motions: dict[int, Path], pairs: int, notes: dict) -> tuple[list[dict], bool]:
    """``granwall exec`` against ``lmp -in`` on fresh copies of the motion folders; ``granwall run``
    against the sum of both ``lmp -in``."""
    outdir = motions[min(motions)].parent
    work = folder / "exec"
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir()
    samples = {n: {"exec": [], "lmp": []} for n in motions}
    runs = []

    def fresh(src: Path, tag: str) -> Path:
        dst = outdir / f"bench-{tag}"
        shutil.rmtree(dst, ignore_errors=True)
        shutil.copytree(src, dst)
        return dst

    def one(what: str, n: int, r: int) -> None:
        if what == "run":  # a fresh outdir with the finished packing: granwall runs both motions
            out = work / f"run-{r}"
            packing = next(p.name for p in outdir.glob("packing-*"))
            shutil.copytree(outdir / packing, out / packing)
            shutil.copy(outdir / "campaign.json", out / "campaign.json")
            wall, cpu = timed([GRANWALL, "run", str(folder / "overhead.yaml"), "-o", str(out)], folder)
            loop = sum(t["loop"] for log in out.glob("overhead_*/log.lammps")
                       for t in stage_timings(log.read_text()).values())
            runs.append({"wall": wall, "cpu": cpu, "loop": loop})
            return
        dst = fresh(motions[n], f"{what}-{n}")
        if what == "exec":
            wall, cpu = timed([GRANWALL, "exec", str(dst)], folder)
        else:
            with open(dst / "screen.txt", "w") as screen:
                wall, cpu = timed([engine.lmp_executable(), "-in", "motion.in"], dst, stdout=screen)
        loop = sum(t["loop"] for t in stage_timings((dst / "log.lammps").read_text()).values())
        samples[n][what].append({"wall": wall, "cpu": cpu, "loop": loop})
        shutil.rmtree(dst)

    with Block("exec", notes):
        for r in range(pairs):  # exec and lmp back to back per length, then granwall run; reversed every other round
            order = [(w, n) for n in sorted(motions) for w in ("exec", "lmp")] + [("run", 0)]
            for what, n in (order if r % 2 == 0 else order[::-1]):
                one(what, n, r)
            print(f"  round {r + 1}/{pairs}: exec/lmp wall "
                  + ", ".join(f"{n} steps {samples[n]['exec'][-1]['wall'] / samples[n]['lmp'][-1]['wall']:.3f}"
                              for n in sorted(samples)), flush=True)
    rows = []
    for n in sorted(samples):
        for group in samples[n].values():
            for x in group:
                x["outside"] = x["wall"] - x["loop"]
        for key in ("wall", "cpu", "loop", "outside"):
            rows.append({"steps": n, "measure": key,
                         "exec": [x[key] for x in samples[n]["exec"]], "lmp": [x[key] for x in samples[n]["lmp"]]})
    # granwall's cost: wall time outside LAMMPS' loops (start-up, setup, bookkeeping) beyond lmp's,
    # and the loop time ratio (the Python module against the lmp binary: the same library)
    longest = max(samples)
    extra = {n: [e["outside"] - m["outside"] for e, m in zip(samples[n]["exec"], samples[n]["lmp"])]
             for n in samples}
    loop_ratio = [e["loop"] / m["loop"] for e, m in zip(samples[longest]["exec"], samples[longest]["lmp"])]
    per_step = statistics.median(m["loop"] / longest for m in samples[longest]["lmp"])
    lmp_outside = statistics.median(m["outside"] for m in samples[longest]["lmp"])
    demo_lmp = per_step * DEMO_MOTION_STEPS + lmp_outside
    extra_all = [x for v in extra.values() for x in v]
    demo_ratio = (demo_lmp + statistics.median(extra_all)) / demo_lmp
    lmp_both = [{k: sum(samples[n]["lmp"][i][k] for n in samples) for k in ("wall", "cpu", "loop")}
                for i in range(pairs)]
    notes["exec_fit"] = {"extra": extra, "extra_all": extra_all, "loop_ratio": loop_ratio,
                         "per_step_us": 1e6 * per_step, "demo_lmp": demo_lmp, "demo_ratio": demo_ratio,
                         "demo_steps": DEMO_MOTION_STEPS,
                         "run_extra": [(r["wall"] - r["loop"]) - (m["wall"] - m["loop"]) for r, m in zip(runs, lmp_both)],
                         "run_wall": [r["wall"] for r in runs], "lmp_both_wall": [m["wall"] for m in lmp_both],
                         "run_cpu": [r["cpu"] for r in runs], "lmp_both_cpu": [m["cpu"] for m in lmp_both]}
    return rows, demo_ratio > GOAL_EXEC


def backend_block(folder: Path, restart: Path, steps: int, rounds: int, notes: dict) -> list[dict]:
    """The side wall as a moving region against zcylinder, in granwall's and in the bare deck."""
    decks_dir = folder / "decks"
    decks_dir.mkdir(exist_ok=True)
    paths = {}
    for backend in ("region", "zcylinder"):
        motion = granwall_decks(scene_for(steps, backend), restart)["motion"]
        for kind, text in (("granwall", motion), ("bare", bare_deck(motion, steps))):
            paths[f"{kind}_{backend}"] = decks_dir / f"{kind}_motion_{backend}.in"
            paths[f"{kind}_{backend}"].write_text(text)
    # the bare deck's region without its move keyword: what the moving region costs while the wall stands
    static = paths["bare_region"].read_text().replace(" move NULL NULL v_wall_dz", "")
    paths["bare_region_static"] = decks_dir / "bare_motion_region_static.in"
    paths["bare_region_static"].write_text(static)
    pairs = [("granwall_region", "granwall_zcylinder"), ("bare_region", "bare_zcylinder"),
             ("bare_region", "bare_region_static")]
    with Block("backend", notes):
        results = ab_pairs(paths, pairs, rounds)
    return [pair_row(stage, a, b, samples) for (a, b), samples in zip(pairs, results)
            for stage in (("relax",) if b.endswith("static") else ("move_wall", "relax"))]


# ---- instructions: what the machine's load cannot change ----------------------------------------------

#: functions whose inclusive instruction counts say where a deck's loop goes (callgrind names)
FUNCTIONS = {
    "Pair": "PairGranHookeHistory::compute(", "  of it, energy/virial tally": "Pair::ev_tally_xyz(",
    "side wall, region": "FixWallGranRegion::post_force(", "wall/gran (floor; zcylinder)": "FixWallGran::post_force(",
    "  of it, contacts arrays cleared": "FixWallGran::clear_stored_contacts(",
    "moving region (v_wall_dz)": "Region::prematch(", "fix halt": "FixHalt::end_of_step(",
    "ave/time": "FixAveTime::end_of_step(", "ave/histo": "FixAveHisto::end_of_step(",
    "nve/sphere": "FixNVESphere::", "gravity": "FixGravity::post_force(", "Neigh": "Neighbor::decide(",
    "output": "Output::write(",
}


def lmp_binary() -> Path:
    """The LAMMPS executable inside the wheel (``lmp`` on the PATH is a Python wrapper around it)."""
    import importlib.util

    return Path(importlib.util.find_spec("lammps").submodule_search_locations[0]) / "lmp"


def instructions(deck: Path, functions: dict[str, str] | None = None) -> dict[str, dict]:
    """Per stage: instructions executed in LAMMPS' run loops (callgrind, collecting inside
    Verlet::run only, one profile per run command) and per ``functions`` entry (inclusive; default
    FUNCTIONS: name -> the callgrind name's start)."""
    functions = FUNCTIONS if functions is None else functions
    out_file = deck.with_suffix(".cg")
    for old in deck.parent.glob(out_file.name + "*"):
        old.unlink()
    log = deck.with_suffix(".callgrind.log")
    argv = ["valgrind", "--tool=callgrind", "--toggle-collect=*Verlet::run*", "--dump-after=*Run::command*",
            f"--callgrind-out-file={out_file.name}", str(lmp_binary()), "-in", deck.name, "-log", log.name,
            "-screen", "none"]
    subprocess.run(["nice", "-n", "5", *argv], cwd=deck.parent, env=engine.subprocess_env(), check=True,
                   capture_output=True)
    stages, stage = [], None
    for line in log.read_text().splitlines():
        if m := BEGIN.match(line):
            stage = m.group(1)
        elif LOOP.match(line):
            stages.append(stage)
    dumps = sorted((p for p in deck.parent.glob(out_file.name + ".*") if p.suffix[1:].isdigit()),
                   key=lambda p: int(p.suffix[1:]))
    if len(dumps) != len(stages):
        raise RuntimeError(f"{deck}: {len(dumps)} callgrind profiles for {len(stages)} runs")
    result: dict[str, dict] = {}
    for stage, dump in zip(stages, dumps):
        if stage is None:
            continue
        text = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(dump)],
                              capture_output=True, text=True, check=True).stdout
        row = result.setdefault(stage, {"ir": 0} | {k: 0 for k in functions})
        row["ir"] += int(re.search(r"^summary:\s*(\d+)", dump.read_text(), re.M).group(1))
        for line in text.splitlines():
            m = re.match(r"\s*([\d,]+) \(\s*[\d.]+%\)\s+\S*?LAMMPS_NS::(\S+)", line)
            if not m:
                continue
            for key, name in functions.items():
                if m.group(2).startswith(name) and "'" not in m.group(2):
                    row[key] += int(m.group(1).replace(",", ""))
        dump.unlink()
    return result


def instruction_block(folder: Path, restart: Path, steps: int, notes: dict) -> list[dict]:
    """Instructions per stage of granwall's decks, the bare decks, the ablations and the
    zcylinder wall, each run once under callgrind (deterministic: no rounds needed)."""
    if not shutil.which("valgrind"):
        print("no valgrind: instruction counts left out", flush=True)
        return []
    decks_dir = folder / "instructions"
    decks_dir.mkdir(exist_ok=True)
    g = granwall_decks(scene_for(steps), restart)
    z = granwall_decks(scene_for(steps, "zcylinder"), restart)
    decks = {"granwall_settle": g["settle"], "bare_settle": bare_deck(g["settle"], steps),
             "granwall_motion": g["motion"], "bare_motion": bare_deck(g["motion"], steps),
             "bare_motion_contacts": bare_deck(g["motion"], steps, contacts=True),
             "granwall_zcylinder": z["motion"], "bare_zcylinder": bare_deck(z["motion"], steps)} | ablations(g["motion"])
    counts = {}
    with Block("instructions", notes):
        for name, text in decks.items():
            path = decks_dir / f"{name}.in"
            path.write_text(text)
            counts[name] = instructions(path)
            print(f"  {name}: " + ", ".join(f"{st} {v['ir'] / steps:,.0f}/step" for st, v in counts[name].items()),
                  flush=True)
    rows = []
    against = {"granwall_settle": "bare_settle", "granwall_motion": "bare_motion",
               "bare_motion_contacts": "bare_motion", "granwall_zcylinder": "granwall_motion",
               "bare_zcylinder": "bare_motion"} | {k: "granwall_motion" for k in ablations(g["motion"])}
    for name, base in against.items():
        for stage, row in counts[name].items():
            other = counts[base][stage]
            rows.append({"stage": stage, "variant": name, "against": base, "ir": row["ir"], "against_ir": other["ir"],
                         "ratio": row["ir"] / other["ir"], "functions": {k: row[k] for k in FUNCTIONS},
                         "against_functions": {k: other[k] for k in FUNCTIONS}, "steps": steps})
    return rows


# ---- the report ---------------------------------------------------------------------------------------


def sections_line(s: dict) -> str:
    return " ".join(f"{k} {s[k]:.3f}" for k in SECTIONS)


def report(deck_rows, exec_rows, backend_rows, notes, steps, instr_rows=()) -> str:
    out = []
    if deck_rows:
        out += [f"\n## Deck against bare deck, CPU s in the stage's run loops ({steps} steps per stage, 1,000 grains)",
                "", "| stage | deck A | against B | A CPU s (median) | B CPU s | A / B CPU, median (range) | "
                "A / B Pair-normalised, median (range) | goal |",
                "|---|---|---|---|---|---|---|---|"]
        for row in deck_rows:
            goal = f"<= {GOAL_DECK}" if row["against"].startswith("bare") and row["variant"].startswith("granwall") else ""
            out.append(f"| {row['stage']} | {row['variant']} | {row['against']} | {statistics.median(row['cpu']):.3f} | "
                       f"{statistics.median(row['against_cpu']):.3f} | {median_range(row['ratio'])} | "
                       f"{median_range(row['norm'])} | {goal} |")
        whole = notes["decks_whole_process"]
        out.append("")
        out.append("Whole process CPU (wait4: start-up, restart read, stage-end samples included), granwall / bare: "
                   + ", ".join(f"{k} {median_range(v)}" for k, v in whole.items()))
        out.append("CPU s outside the run loops (start-up, run setup, stage-end samples, final restart): " + ", ".join(
            f"{k} granwall {median_range(v['granwall'])}, bare {median_range(v['bare'])}"
            for k, v in notes["decks_outside_loops"].items()))
        out += ["", "Timing breakdown (median s, LAMMPS' MPI task timing breakdown summed over the stage's runs):"]
        for row in deck_rows:
            if row["against"].startswith("bare") and row["variant"].startswith("granwall"):
                out.append(f"  {row['stage']:<9} granwall: {sections_line(row['sections'])}  ({row['runs']} runs)")
                out.append(f"  {'':<9} bare:     {sections_line(row['against_sections'])}")
    if exec_rows:
        fit = notes["exec_fit"]
        out += ["", "## granwall exec / run against lmp -in (the same motion deck, fresh folder copies)", "",
                "| steps (move + relax) | measure | exec s (median) | lmp s (median) | ratio, median (range) |",
                "|---|---|---|---|---|"]
        for row in exec_rows:
            ratios = [a / b for a, b in zip(row["exec"], row["lmp"])] if row["measure"] != "outside" else None
            out.append(f"| {row['steps']} | {row['measure'].replace('outside', 'wall - loop')} | "
                       f"{statistics.median(row['exec']):.3f} | {statistics.median(row['lmp']):.3f} | "
                       f"{median_range(ratios) if ratios else '-'} |")
        out += ["", "granwall exec's extra wall time outside LAMMPS' loops, per run: " + "; ".join(
            f"{n} steps {median_range(v)} s" for n, v in fit["extra"].items())
            + f"; loop time exec / lmp {median_range(fit['loop_ratio'])}",
                f"At the demo's shortest motion run ({fit['demo_steps']:,} steps, lmp ~{fit['demo_lmp']:.0f} s at "
                f"{fit['per_step_us']:.0f} us/step): exec / lmp = {fit['demo_ratio']:.3f} (goal <= {GOAL_EXEC})",
                f"granwall run (both motions, a fresh outdir) against the two lmp -in: extra wall outside the loops "
                f"{median_range(fit['run_extra'])} s; wall {median_range(fit['run_wall'])} s against "
                f"{median_range(fit['lmp_both_wall'])} s; CPU {median_range(fit['run_cpu'])} s against "
                f"{median_range(fit['lmp_both_cpu'])} s"]
    if backend_rows:
        out += ["", f"## Side wall: region against zcylinder, CPU s in the stage's run loops ({steps} steps)", "",
                "| stage | A | B | A CPU s | B CPU s | A / B CPU, median (range) | A / B Pair-normalised |",
                "|---|---|---|---|---|---|---|"]
        for row in backend_rows:
            out.append(f"| {row['stage']} | {row['variant']} | {row['against']} | {statistics.median(row['cpu']):.3f} | "
                       f"{statistics.median(row['against_cpu']):.3f} | {median_range(row['ratio'])} | "
                       f"{median_range(row['norm'])} |")
        out += ["", "Breakdown (median s):"]
        for row in backend_rows:
            out.append(f"  {row['stage']:<9} {row['variant']:<16} {sections_line(row['sections'])}")
            out.append(f"  {'':<9} {row['against']:<16} {sections_line(row['against_sections'])}")
    if instr_rows:
        steps_i = instr_rows[0]["steps"]
        out += ["", f"## Instructions in the run loops (callgrind; {steps_i} steps per stage; independent of the load)",
                "", "| stage | deck A | against B | A instructions per step | B per step | A / B | goal |",
                "|---|---|---|---|---|---|---|"]
        for row in instr_rows:
            goal = f"<= {GOAL_DECK}" if row["against"].startswith("bare") and row["variant"].startswith("granwall") else ""
            out.append(f"| {row['stage']} | {row['variant']} | {row['against']} | {row['ir'] / steps_i:,.0f} | "
                       f"{row['against_ir'] / steps_i:,.0f} | {row['ratio']:.3f} | {goal} |")
        out += ["", "Where the instructions go (per step, inclusive; A against B) for granwall's decks against the bare ones:"]
        for row in instr_rows:
            if row["variant"] in ("granwall_settle", "granwall_motion", "granwall_zcylinder"):
                diffs = [f"{k.strip()} {row['functions'][k] / steps_i:,.0f} vs {row['against_functions'][k] / steps_i:,.0f}"
                         for k in FUNCTIONS if row["functions"][k] or row["against_functions"][k]]
                out.append(f"  {row['stage']} {row['variant']} vs {row['against']}: " + "; ".join(diffs))
    out += ["", "## The machine"]
    for name in ("start", "decks", "exec", "backend", "instructions"):
        if name == "start" and name in notes:
            out.append(f"  start: {describe_state(notes['start'])}")
        elif name in notes:
            n = notes[name]
            out.append(f"  {name}: before {describe_state(n['before'])}")
            out.append(f"  {'':<{len(name)}}  after  {describe_state(n['after'])}" + ("  BUSY" if n["busy"] else ""))
    return "\n".join(out)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("-o", "--output", default="runs/bench-overhead")
    parser.add_argument("--steps", type=int, default=5000, help="steps per stage in the deck comparisons")
    parser.add_argument("--pairs", type=int, default=5, help="interleaved rounds of the deck and backend blocks")
    parser.add_argument("--run-steps", type=int, nargs=2, default=[4000, 20000],
                        help="steps (move_wall + a 2,000-step relax) of the two motion runs for exec / lmp")
    parser.add_argument("--run-pairs", type=int, default=4, help="interleaved rounds of the exec block")
    parser.add_argument("--only", nargs="+", default=["instructions", "decks", "exec", "backend"],
                        choices=["instructions", "decks", "exec", "backend"])
    parser.add_argument("--instr-steps", type=int, default=1000,
                        help="steps per stage under callgrind (~50x slower than a plain run)")
    parser.add_argument("--quiet-load", type=float, default=1.5, help="wait until the load average is below this")
    parser.add_argument("--max-wait", type=float, default=1200, help="longest wait for a quiet machine (s)")
    args = parser.parse_args()
    folder = Path(args.output).absolute()
    folder.mkdir(parents=True, exist_ok=True)
    packing, motions = prepare(folder, args.run_steps)
    restart = packing / "final.restart"
    notes: dict = {"start": wait_quiet(args.quiet_load, args.max_wait)}
    print(f"start: {describe_state(notes['start'])}", flush=True)
    deck_rows, exec_rows, backend_rows, missed = [], [], [], False
    if "decks" in args.only:
        deck_rows, miss = deck_block(folder, restart, args.steps, args.pairs, notes)
        missed |= miss
    if "exec" in args.only:
        exec_rows, miss = exec_block(folder, motions, args.run_pairs, notes)
        missed |= miss
    if "backend" in args.only:
        backend_rows = backend_block(folder, restart, args.steps, args.pairs, notes)
    instr_rows = instruction_block(folder, restart, args.instr_steps, notes) if "instructions" in args.only else []
    missed |= any(r["ratio"] > GOAL_DECK for r in instr_rows
                  if r["variant"] in ("granwall_settle", "granwall_motion") and r["against"].startswith("bare"))
    text = report(deck_rows, exec_rows, backend_rows, notes, args.steps, instr_rows)
    print(text)
    (folder / "overhead.md").write_text(text + "\n")
    (folder / "overhead.json").write_text(json.dumps({"decks": deck_rows, "exec": exec_rows, "backend": backend_rows,
                                                      "instructions": instr_rows, "notes": notes}, indent=1))
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
