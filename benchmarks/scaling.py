"""How granwall's runs spread over MPI ranks: the decomposition table and 1-against-2-rank timings.

    python benchmarks/scaling.py decomposition [-o runs/bench-decomposition] [--ranks 8 32 64]
                                               [--stages fill settle move_wall]
    python benchmarks/scaling.py speedup [-o runs/bench-speedup] [--grains 1000 8000] [--steps 10000]
                                         [--rounds 3]

``decomposition`` reads the atom imbalance factor (the busiest rank's atoms over the mean) of
granwall's own decks for the vsweep geometry (campaigns/vsweep.yaml: 50,000 grains, R = 10 d)
in each stage. Ranks may be oversubscribed: a decomposition is read, not timed. A poured
pile would take days to make, so the benchmark builds a cheap stand-in: the base of granwall's
deck, then grains on an fcc lattice (nearest neighbours 1.02 d, shaken by 0.005 d so that no
two share a height) filling the cylinder from the base up. The pour is read on piles of 25, 50
and 75 % of the grains with the next batch of the pour falling in, settle on the full pile
(the fill stage taken out of the packing deck), move_wall and relax on the full pile's restart
file in the motion deck. Every stage runs ``--steps`` steps (the fill: ``--fill-steps``), and
a probe prints the imbalance every ``--every`` steps; the table holds the largest value seen.
``--stages`` reads only the decks listed (``move_wall``: the motion deck, its relax included),
e.g. to fill in the cells a run had to leave out.

``speedup`` times granwall's motion deck (move_wall at 0.1 d/tau, then relax; ``--steps`` steps
each, the demo's observe settings, LAMMPS' timing summary on) on 1 rank, 2 ranks and 1 rank x 2
OpenMP threads (``-sf omp -pk omp 2``), in interleaved rounds (1x1 2x1 1x2, then backwards), on
two packings: the demo's own settled packing (1,000 grains, R = 3 d; made once by
benchmarks/overhead.py under ``--demo-packing``) and a stand-in of ~8,000 grains at R = 5 d (a
lattice of nearly touching spheres, settled with a drag; see ``settled_8000``; delete
``settled-8000/`` to remake it). It prints per stage the median speedup of the loop time against
1 x 1 of the same round with its range, and the Pair (min/avg/max over ranks), Comm, Modify and
Neigh seconds; the machine's load and other processes before and after each packing's block.

Both exit 1 when a goal is missed (imbalance > 1.15; speedup < 1.75 at 1,000 grains or < 1.9 at
8,000). Timings are only meaningful on a quiet machine: say what else ran.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import subprocess
import sys
import time
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from granwall.deck.render import render_deck  # noqa: E402
from granwall.execute import engine  # noqa: E402
from granwall.model.campaign import load  # noqa: E402
from granwall.model.physics import grain_volume  # noqa: E402
from granwall.model.schema import Scene  # noqa: E402

GOAL_IMBALANCE = 1.15
GOAL_SPEEDUP = {1000: 1.75, 8000: 1.9}
NN_DISTANCE = 1.02  # d, lattice neighbour distance of the stand-in pile
STAGES = ("fill", "settle", "move_wall", "relax")


# ---- the stand-in pile --------------------------------------------------------------------------


def in_flight(scene: Scene, pile_top: float, grains: int) -> tuple[int, str]:
    """Grains of earlier batches still falling onto a pile whose top is at ``pile_top`` (d), and
    the LAMMPS lines that place them: the pour's flux (one batch per insertion interval, as
    granwall.model.plan reckons it) spread over their fall, each moving at its free-fall speed."""
    fill, d = scene.fill, scene.particles.diameter
    r = scene.container.radius - 1.05 * d
    batch = fill.volume_fraction * math.pi * r**2 * fill.thickness / grain_volume(d)
    interval = math.sqrt(fill.entry_speed**2 + 2 * fill.thickness) - fill.entry_speed
    start = fill.height - fill.thickness  # bottom of the pour region
    fall = math.sqrt(fill.entry_speed**2 + 2 * (start - pile_top)) - fill.entry_speed
    count = int(batch * fall / interval)
    lo, hi = pile_top + 2 * d, start - d
    if count < 1 or hi <= lo:
        return 0, ""
    return count, f"""
# {count} grains of earlier batches in flight between z = {lo:.1f} and {hi:.1f} d, at free-fall speed
region          flight cylinder z 0.0 0.0 {r:.4f} {lo:.4f} {hi:.4f} units box
create_atoms    1 random {count} {scene.seed + 11} flight overlap {d} maxtry 50
variable        fall_vz atom -sqrt({fill.entry_speed**2:.6g}+2*({fill.height - fill.thickness / 2:.6g}-z))
variable        flying atom "id > v_n_base + {grains}"
group           flying variable flying
velocity        flying set 0.0 0.0 v_fall_vz units box
group           flying delete
"""


def pile_deck(scene: Scene, grains: int, restart: str, flying: bool = False) -> str:
    """A LAMMPS deck that writes ``restart``: granwall's own packing deck up to its first stage
    (box, base, contacts), then ``grains`` grains on a shaken fcc lattice above the base."""
    rho = 4 / (NN_DISTANCE * math.sqrt(2)) ** 3  # fcc: 4 sites per cube of side a = sqrt(2) nn
    radius = scene.container.radius - 0.55 * scene.particles.diameter
    deck = render_deck(scene, "packing", {"name": "bench-pile", "hash": "-"}).text
    head = deck[:deck.index("\n# ---- Domain decomposition")]
    top = scene.base.thickness + 1.3 * grains / (rho * math.pi * (radius - 0.5) ** 2) + 2
    pile_top = scene.base.thickness + grains / (rho * math.pi * (radius - 0.5) ** 2)
    flight = in_flight(scene, pile_top, grains)[1] if flying else ""
    box_top = max(float(v) for v in re.findall(r"^region\s+box block .* ([-\d.eE+]+) units box", deck, re.M))
    return head + f"""

# ---- benchmark stand-in pile: {grains} grains on an fcc lattice above the base ----
variable        n_base equal $(count(all))
lattice         fcc {rho:.6f}
region          pile cylinder z 0.0 0.0 {radius - 0.5} {scene.base.thickness + 0.02} {min(top, box_top - 1)} units box
create_atoms    1 region pile
# keep the lowest {grains} grains (one rank creates them layer by layer, ids rising with z)
variable        extra atom "type == 1 && id > v_n_base + {grains}"
group           extra variable extra
delete_atoms    group extra
group           extra delete
{flight}group           mobile type 1
displace_atoms  mobile random 0.005 0.005 0.005 {scene.seed + 7} units box
set             type 1 diameter {scene.particles.diameter}
set             type 1 density {scene.particles.density}
print           "PILE grains $(count(mobile)) base $(count(base)) top $(bound(mobile,zmax):%.2f)"
write_restart   {restart}
"""


def build_pile(scene: Scene, grains: int, folder: Path, flying: bool = False) -> Path:
    """``folder/pile-N[-pour].restart``, made once (one rank, a second or two); ``flying``: with
    the grains of earlier batches in flight, as in a pour."""
    name = f"pile-{grains}" + ("-pour" if flying else "")
    restart = folder / f"{name}.restart"
    if not restart.exists():
        deck = folder / f"{name}.in"
        deck.write_text(pile_deck(scene, grains, restart.name, flying))
        lmp(deck, 1)
    return restart


# ---- running a deck -----------------------------------------------------------------------------


def lmp(deck: Path, ranks: int, threads: int = 1, timeout: float = 1800) -> str:
    """Run ``deck`` in its folder with ``ranks`` MPI ranks (oversubscribed if need be); its log text."""
    log = deck.with_suffix(f".np{ranks}x{threads}.log")
    argv = [engine.lmp_executable(), "-in", deck.name, "-log", log.name, "-screen", "none"]
    if threads > 1:
        argv += ["-sf", "omp", "-pk", "omp", str(threads)]
    if ranks > 1:
        argv = [engine.mpirun_executable(), "-np", str(ranks), *argv]
    env = engine.subprocess_env() | {"OMP_NUM_THREADS": str(threads)}
    proc = subprocess.run(["nice", "-n", "5", *argv], cwd=deck.parent, env=env, capture_output=True, text=True,
                          timeout=timeout)
    text = log.read_text() if log.exists() else ""
    if proc.returncode != 0:
        tail = "\n".join((text or proc.stdout + proc.stderr).splitlines()[-8:])
        raise RuntimeError(f"{deck} on {ranks} rank(s) failed (exit {proc.returncode}):\n{tail}")
    return text


# ---- the decomposition table ----------------------------------------------------------------------

#: prints the imbalance (busiest rank's atoms / mean) every N steps; c_owner + 1 as chunk ids
PROBE = """
# ---- benchmark probe: atoms per rank ----
compute         bench_owner all property/atom proc
variable        bench_chunk atom c_bench_owner+1
compute         bench_ranks all chunk/atom v_bench_chunk
compute         bench_rank_atoms all property/chunk bench_ranks count
variable        bench_imbalance equal max(c_bench_rank_atoms)*extract_setting(world_size)/count(all)
fix             bench_print all print {every} "BENCH-IMBALANCE step $(step) atoms $(count(all)) imbalance $(v_bench_imbalance:%.4f)"
"""

def probe(text: str, every: int) -> str:
    """``text`` with the probe before the first stage and a reading at the end of every stage."""
    first = text.rindex("\n# ===", 0, text.index("\n# Stage: "))
    text = text[:first] + PROBE.format(every=every) + text[first:]
    reading = 'print           "BENCH-IMBALANCE step $(step) atoms $(count(all)) imbalance $(v_bench_imbalance:%.4f)"\n'
    return text.replace('print           "GRANWALL-STAGE end', reading + 'print           "GRANWALL-STAGE end')


def short(scene: Scene, steps: int) -> Scene:
    """``scene`` with every stage cut to ``steps`` steps (quiescence never reached: threshold 1e-30)."""
    tau = steps * scene.timestep
    protocol = []
    for stage in scene.protocol:
        data = stage.model_dump(exclude_none=True)
        if data["stage"] in ("settle", "relax"):
            data |= {"max_time": tau, "ke_threshold": 1e-30, "check_every": tau}
        elif data["stage"] == "move_wall":
            data.pop("distance", None)
            data |= {"time": tau}
        protocol.append(data)
    observe = scene.observe.model_dump(exclude_none=True) | {"checkpoint_every": 1e6 * scene.timestep}
    observe["thermo_every"] = tau
    if observe.get("profiles"):
        observe["profiles"]["every"] = tau
    return Scene.model_validate(scene.model_dump(exclude_none=True) | {"protocol": protocol, "observe": observe})


def cut_fill(text: str, steps: int, drop: bool) -> str:
    """The packing deck with its pour loop cut to one run of ``steps`` steps, or taken out (``drop``)."""
    text = re.sub(r"^variable\s+fill_chunk loop \d+", "variable        fill_chunk loop 1", text, flags=re.M)
    text = re.sub(r"^(run\s+)\d+( post no\nif\s+\"\$\{n_mobile\})", rf"\g<1>{steps}\2", text, flags=re.M)
    if drop:
        begin = text.index('print           "GRANWALL-STAGE begin fill')
        end = text.index("\n", text.index('"GRANWALL-STAGE end fill'))
        text = text[:begin] + "# (fill taken out: the pile is read from the restart file)" + text[end:]
    return text


def readings(log: str) -> dict[str, float]:
    """Largest imbalance printed in each stage of a log."""
    out, stage = {}, None
    for line in log.splitlines():
        m = re.match(r"GRANWALL-STAGE (begin|end) (\w+)", line)
        if m:
            stage = m.group(2) if m.group(1) == "begin" else None
            continue
        m = re.match(r"BENCH-IMBALANCE step \d+ atoms \d+ imbalance ([\d.]+)", line)
        if m and stage:
            out[stage] = max(out.get(stage, 0.0), float(m.group(1)))
    return out


def static_balance(log: str) -> list[str]:
    return re.findall(r"initial/final imbalance factor\s*=\s*([\d.]+ [\d.]+)", log)


def decomposition_table(args) -> int:
    campaign = load(ROOT / "campaigns" / "vsweep.yaml")
    scene = campaign.runs[0].scene
    folder = Path(args.output).absolute()
    folder.mkdir(parents=True, exist_ok=True)
    n = scene.particles.count
    shortened = short(scene, args.steps)
    run = {"name": "bench-decomposition", "hash": "-"}
    cases = []  # (stage label, pile fraction, deck kind)
    for fraction in args.pour:
        cases.append(("fill", fraction, "packing"))
    cases += [("settle", 1.0, "packing"), ("move_wall", 1.0, "motion")]
    cases = [case for case in cases if case[0] in args.stages]
    decks = {}
    for stage, fraction, kind in cases:
        restart = build_pile(scene, int(round(fraction * n)), folder, flying=stage == "fill")
        key = f"{kind}-{stage}-{int(100 * fraction)}"
        text = render_deck(shortened, kind, run, restart=restart.name).text
        if kind == "packing":
            text = cut_fill(text, args.fill_steps, drop=stage != "fill")
        deck = folder / f"{key}.in"
        deck.write_text(probe(text, args.every))
        decks[key] = (stage, fraction, deck)
    rows, worst = [], 0.0
    for ranks in args.ranks:
        for key, (stage, fraction, deck) in decks.items():
            t0 = time.monotonic()
            log = lmp(deck, ranks)
            seen = readings(log)
            stages = [s for s in STAGES if s in seen and (s == stage or (stage == "move_wall" and s == "relax"))]
            for s in stages:
                where = f"pile {100 * fraction:.0f} % + pour batch" if s == "fill" else "full pile"
                rows.append((ranks, s, where, seen[s], " -> ".join(static_balance(log)[:1]),
                             time.monotonic() - t0))
                worst = max(worst, seen[s])
                print(f"  {ranks:>3} ranks  {s:<10} {where:<26} imbalance {seen[s]:.3f}", flush=True)
    print("\n| ranks | stage | grains | largest imbalance | first `balance` (initial final) | wall s |")
    print("|---|---|---|---|---|---|")
    for ranks, s, where, imb, first, wall in rows:
        print(f"| {ranks} | {s} | {where} | {imb:.3f} | {first} | {wall:.0f} |")
    print(f"\nlargest imbalance {worst:.3f} (goal <= {GOAL_IMBALANCE})")
    return 0 if worst <= GOAL_IMBALANCE else 1


# ---- 1 against 2 ranks ------------------------------------------------------------------------------

#: (ranks, threads) of the speedup table, 1 x 1 first
LAYOUTS = ((1, 1), (2, 1), (1, 2))


#: the 8,000-grain stand-in's lattice: neighbours 1.001 d apart, shaken by 0.0002 d (no overlap)
TOUCHING_NN, TOUCHING_SHAKE = 1.001, 0.0002


def settled_8000(folder: Path, settle_steps: int) -> tuple[Scene, Path]:
    """~8,000 grains in R = 5 d, cheaply: granwall's base, then 8,000 grains on an fcc lattice of
    nearly touching spheres (TOUCHING_NN) out to the side wall, its lowest plane 0.01 d above
    the base, settled for ``settle_steps`` steps by granwall's own settle stage with a viscous
    drag of 5 /tau on the grains (one rank, once; 60,000 steps: ~65 s). At 6 tau the pile (top
    at 89.5 d) has stopped sinking, the side wall carries ~5,600 mg of its 8,000 mg, 15,300 grain-grain
    contacts (coordination ~3.8). The decomposition table's lattice (1.02 d, shaken by 0.005 d, 0.55 d off the wall)
    does not do for timing: its layers fall freely onto each other for tau after tau (after 2 tau,
    0.08 contacts per grain), so Pair would cost next to nothing; touching spheres shaken by
    0.005 d overlap and blow the crystal apart (1,000 mg per 0.005 d)."""
    import overhead

    scene = overhead.scene_for(settle_steps, grains=8000, radius=5.0, fill_height=130.0)
    restart = folder / "settled-8000" / "final.restart"
    if restart.exists():
        return scene, restart
    restart.parent.mkdir(exist_ok=True)
    pile = folder / "pile-8000-touching.restart"
    text = pile_deck(scene, 8000, pile.name)
    a = TOUCHING_NN * math.sqrt(2)  # the cube's side; lattice planes a / 2 apart, the lowest at `bottom`
    bottom = scene.base.thickness + 0.51
    edits = ((r"^lattice\s+fcc [\d.]+", f"lattice         fcc {4 / a ** 3:.6f} origin 0 0 {(bottom % (a / 2)) / a:.6f}"),
             (r"^region\s+pile cylinder z 0.0 0.0 \S+ \S+",
              f"region          pile cylinder z 0.0 0.0 {scene.container.radius - 0.501:.4f} {bottom - 0.001:.4f}"),
             (r"^displace_atoms\s+mobile random 0.005 0.005 0.005",
              f"displace_atoms  mobile random {TOUCHING_SHAKE} {TOUCHING_SHAKE} {TOUCHING_SHAKE}"))
    for pattern, line in edits:
        text, n = re.subn(pattern, line, text, flags=re.M)
        assert n == 1, f"pile deck: {pattern!r} not found"
    deck = folder / "pile-8000-touching.in"
    deck.write_text(text)
    lmp(deck, 1)
    text = overhead.granwall_decks(scene, pile.absolute())["settle"]
    begin = 'print           "GRANWALL-STAGE begin settle'
    drag = "# benchmark stand-in only: a viscous drag brings the lattice to rest quickly\n" \
           "fix             bench_drag mobile viscous 5.0\n"
    deck = restart.parent / "settle.in"
    deck.write_text(text.replace(begin, drag + begin, 1))
    lmp(deck, 1)
    return scene, restart


def speedup_cases(args, folder: Path) -> list[tuple[int, float, Path]]:
    """(grains, R, motion deck) per case: the demo's settled packing (overhead.py makes it once
    under ``--demo-packing``) and the settled 8,000-grain stand-in, each with granwall's motion
    deck at the demo's observe settings, move_wall and relax ``--steps`` steps each."""
    import overhead

    cases = []
    for grains in args.grains:
        if grains == 1000:
            packing, _ = overhead.prepare(Path(args.demo_packing).absolute(), [4000, 20000])
            scene, restart = overhead.scene_for(args.steps), packing / "final.restart"
        elif grains == 8000:
            _, restart = settled_8000(folder, args.settle_steps)
            scene = overhead.scene_for(args.steps, grains=8000, radius=5.0, fill_height=130.0)
        else:
            raise SystemExit(f"--grains {grains}: 1000 (the demo's packing) or 8000 (R = 5 d) only")
        deck = folder / f"motion-{grains}.in"
        deck.write_text(overhead.granwall_decks(scene, restart.absolute())["motion"])
        cases.append((grains, scene.container.radius, deck))
    return cases


def speedup_table(args) -> int:
    """Interleaved rounds of 1 x 1, 2 x 1 and 1 x 2 (ranks x threads) on each case; the median
    speedup of the move_wall stage's loop time (and the relax's) against 1 x 1 of the same round."""
    import statistics

    import overhead

    folder = Path(args.output).absolute()
    folder.mkdir(parents=True, exist_ok=True)
    cases = speedup_cases(args, folder)
    notes, rows, missed = {}, [], False
    for grains, radius, deck in cases:
        runs = {layout: [] for layout in LAYOUTS}
        overhead.wait_quiet(args.quiet_load, args.max_wait)
        with overhead.Block(f"speedup-{grains}", notes):
            for r, order in overhead.interleave(list(LAYOUTS), args.rounds):
                for ranks, threads in order:
                    log = lmp(deck, ranks, threads)
                    (folder / f"motion-{grains}.np{ranks}x{threads}.r{r}.log").write_text(log)
                    runs[(ranks, threads)].append({"stages": overhead.stage_timings(log),
                                                   "balance": static_balance(log)})
        for ranks, threads in LAYOUTS:
            for stage in ("move_wall", "relax"):
                one = [x["stages"][stage]["loop"] for x in runs[(1, 1)]]
                this = [x["stages"][stage]["loop"] for x in runs[(ranks, threads)]]
                gains = [a / b for a, b in zip(one, this)]
                keys = [k for k in runs[(1, 1)][0]["stages"][stage] if k.split("_")[0] in overhead.SECTIONS]
                parts = {k: statistics.median(x["stages"][stage][k] for x in runs[(ranks, threads)]) for k in keys}
                rows.append({"grains": grains, "radius": radius, "ranks": ranks, "threads": threads, "stage": stage,
                             "loop": this, "speedup": gains, "sections": parts,
                             "balance": runs[(ranks, threads)][0]["balance"][:1],
                             "busy": notes[f"speedup-{grains}"]["busy"]})
                if stage == "move_wall" and ranks == 2 and statistics.median(gains) < GOAL_SPEEDUP.get(grains, 0):
                    missed = True
    print("\n| grains | R (d) | stage | ranks x threads | loop s (median) | speedup, median (range) | goal |"
          " Pair s min/avg/max | Comm s avg | Modify s avg | Neigh s avg | static balance |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for row in rows:
        goal = f">= {GOAL_SPEEDUP[row['grains']]}" if row["ranks"] == 2 and row["grains"] in GOAL_SPEEDUP else ""
        p = row["sections"]
        print(f"| {row['grains']} | {row['radius']:g} | {row['stage']} | {row['ranks']} x {row['threads']} | "
              f"{statistics.median(row['loop']):.2f} | {overhead.median_range(row['speedup'])} | {goal} | "
              f"{p['Pair_min']:.2f}/{p['Pair']:.2f}/{p['Pair_max']:.2f} | {p['Comm']:.2f} | {p['Modify']:.2f} | "
              f"{p['Neigh']:.2f} | {' '.join(row['balance']) or '-'} |")
    print()
    for name, n in notes.items():
        print(f"{name}: before {overhead.describe_state(n['before'])}")
        print(f"{name}: after  {overhead.describe_state(n['after'])}" + ("  BUSY" if n["busy"] else ""))
    (folder / "speedup.json").write_text(json.dumps({"rows": rows, "notes": notes}, indent=1))
    return 1 if missed else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="what", required=True)
    dec = sub.add_parser("decomposition", help="atom imbalance of the vsweep decks per stage and rank count")
    dec.add_argument("-o", "--output", default="runs/bench-decomposition")
    dec.add_argument("--ranks", type=int, nargs="+", default=[8, 32, 64])
    dec.add_argument("--pour", type=float, nargs="+", default=[0.25, 0.5, 0.75], help="pile fractions")
    dec.add_argument("--steps", type=int, default=300, help="steps of each settle / move_wall / relax stage")
    dec.add_argument("--fill-steps", type=int, default=1200, help="steps of the pour")
    dec.add_argument("--every", type=int, default=100, help="steps between imbalance readings")
    dec.add_argument("--stages", nargs="+", default=["fill", "settle", "move_wall"],
                     choices=["fill", "settle", "move_wall"],
                     help="decks to read (move_wall: the motion deck, its relax included)")
    spd = sub.add_parser("speedup", help="1 against 2 ranks and 2 threads on the motion deck")
    spd.add_argument("-o", "--output", default="runs/bench-speedup")
    spd.add_argument("--grains", type=int, nargs="+", default=[1000, 8000], choices=[1000, 8000])
    spd.add_argument("--steps", type=int, default=10000, help="steps of move_wall and of relax")
    spd.add_argument("--rounds", type=int, default=3, help="interleaved rounds (1x1, 2x1, 1x2, then backwards)")
    spd.add_argument("--settle-steps", type=int, default=60000, help="settle of the 8,000-grain lattice pile")
    spd.add_argument("--quiet-load", type=float, default=1.5, help="wait until the load average is below this")
    spd.add_argument("--max-wait", type=float, default=1200, help="longest wait for a quiet machine (s)")
    spd.add_argument("--demo-packing", default="runs/bench-overhead",
                     help="folder where benchmarks/overhead.py keeps the demo's settled packing")
    args = parser.parse_args()
    return decomposition_table(args) if args.what == "decomposition" else speedup_table(args)


if __name__ == "__main__":
    sys.exit(main())
