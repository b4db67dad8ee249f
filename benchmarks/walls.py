"""Where each stage deck's time goes, and what its walls cost: instruction counts, and interleaved timings.

    python benchmarks/walls.py instructions [-o runs/bench-walls] [--rev main] [--steps 2000] [--no-ablations]
    python benchmarks/walls.py timings [-o runs/bench-walls] [--rev main] [--steps 20000] [--rounds 5]

Decks: the demo's (campaigns/demo.yaml, one wall velocity, 0.1 d/tau) stage decks as this checkout renders
them ("new") and as REV renders them ("old": REV's tree from ``git archive``, the same code below run with
REV's granwall first on the path), every stage cut to ``--steps`` steps:

* ``fill_start``: the packing deck from step 0 (the base built, the first batches falling);
* ``fill_mid``: the packing deck read from a restart at half the pour (500 of 1,000 grains in, made once by
  running the new packing deck until then), the pour going on;
* ``settle``: the packing deck read from the demo's settled packing, the fill taken out;
* ``move_wall`` and ``relax``: the motion deck on the settled packing.

The settled packing is benchmarks/overhead.py's (made once by ``granwall exec``, ~70 s of one core).

``instructions``: each deck once under valgrind's callgrind, collecting in LAMMPS' run loops only
(deterministic: the machine's load changes nothing). Per stage: instructions per step of the old and the new
deck and, inclusive, of each fix and compute (FUNCTIONS); then the new decks' ablations, each piece taken
off (a fix moved onto an empty group, where its per-atom loop is a mask test, or dropped), against the
new deck. Writes walls.md and walls.json into the output folder. ~20 min of one core at --steps 2000.

``timings`` (issue 22 item 4: run it on a quiet machine): old and new decks run alternately (old new, then
new old, ...) ``--rounds`` times with LAMMPS' timing summary on; per stage the median loop, Pair and Modify
seconds and the old / new ratio of loop times with its range, and the machine's load and other processes
before and after (benchmarks/overhead.py). Writes timings.md and timings.json.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
TREE = Path(os.environ.get("GRANWALL_TREE", HERE))  # whose granwall renders the decks
sys.path.insert(0, str(TREE))
sys.path.insert(0, str(HERE / "benchmarks"))

from granwall.deck.render import render_deck  # noqa: E402  (TREE's: imported before overhead, which puts HERE first)
import overhead  # noqa: E402

STAGES = ("fill_start", "fill_mid", "settle", "move_wall", "relax")
HALF = 500  # grains in when the mid-pour restart is written
#: inclusive callgrind counts that say where a step goes (name -> start of the callgrind name)
FUNCTIONS = {
    "Pair (gran/hooke/history)": "PairGranHookeHistory::compute(",
    "Neigh: list builds": "Neighbor::build(", "Neigh: the every-step check": "Neighbor::decide(",
    "side wall (wall/gran/region)": "FixWallGranRegion::post_force(",
    "  of it, the moving region's v_wall_dz": "Region::prematch(",
    "floor (wall/gran zplane)": "FixWallGran::post_force(",
    "both walls: contact arrays cleared": "FixWallGran::clear_stored_contacts(",
    "integration (nve/sphere)": "FixNVESphere::", "gravity": "FixGravity::post_force(",
    "freeze (base)": "FixFreeze::post_force(", "pour": "FixPour::pre_exchange(",
    "halt (guards, quiescence)": "FixHalt::end_of_step(", "ave/time (profiles)": "FixAveTime::end_of_step(",
    "ave/histo (overlap record)": "FixAveHisto::end_of_step(", "balance": "FixBalance::",
    "output (thermo, checkpoints)": "Output::write(",
}


# ---- decks -----------------------------------------------------------------------------------------


def cut_fill(text: str, steps: int) -> str:
    """The packing deck's fill as one run of ``steps`` steps (timing summary on), the deck ending there."""
    text = re.sub(r"^variable        fill_chunk loop \d+$", "variable        fill_chunk loop 1", text, count=1,
                  flags=re.M)
    text, n = re.subn(r"^run             \d+ post no$", f"run             {steps} post yes", text, count=1,
                      flags=re.M)
    end = text.index("\n", text.index('"GRANWALL-STAGE end fill'))
    if n != 1:
        raise ValueError("no fill run in the packing deck")
    return text[:end + 1]


def stage_decks(steps: int, settled: Path, mid: Path | None) -> dict[str, str]:
    """Deck text per benchmark deck (see the module doc), rendered by TREE's granwall."""
    scene = overhead.scene_for(steps)
    run = {"name": "bench-walls", "hash": "-"}
    decks = {"fill_start": cut_fill(render_deck(scene, "packing", run).text, steps)}
    if mid is not None:
        decks["fill_mid"] = cut_fill(render_deck(scene, "packing", run, restart=str(mid)).text, steps)
    g = overhead.granwall_decks(scene, settled)
    return decks | {"settle": g["settle"], "motion": g["motion"]}


def mid_pour_restart(folder: Path) -> Path:
    """A restart with HALF grains poured (made once: the new packing deck, stopped there)."""
    path = folder / "fill_mid.restart"
    if path.exists():
        return path
    text = render_deck(overhead.scene_for(1000), "packing", {"name": "bench-walls", "hash": "-"}).text
    stop = (f'if              "${{n_mobile}} >= {HALF}" then "write_restart {path.name}" "quit 0"\n')
    text = re.sub(r"^(run             \d+ post no\n)", r"\1" + stop.replace("\\", "\\\\"), text, count=1, flags=re.M)
    deck = folder / "fill_mid_maker.in"
    deck.write_text(text)
    print(f"making {path} (the pour to {HALF} grains, ~30 s of one core)", flush=True)
    overhead.timed([overhead.engine.lmp_executable(), "-in", deck.name, "-log", "fill_mid_maker.log",
                    "-screen", "none"], folder)
    return path


def write_decks(folder: Path, tree: str, steps: int, settled: Path, mid: Path) -> dict[str, Path]:
    """The decks of ``tree`` ("new": this checkout, else a git revision) under folder/decks-<label>."""
    label = "new" if tree == "new" else "old"
    out = folder / f"decks-{label}"
    out.mkdir(parents=True, exist_ok=True)
    if tree == "new":
        decks = stage_decks(steps, settled, mid)
    else:
        work = Path(tempfile.mkdtemp(prefix="granwall-walls-"))
        archive = subprocess.run(["git", "-C", str(HERE), "archive", tree], check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(work)], input=archive, check=True)
        code = (f"import json, sys; sys.argv = ['walls']; import walls; "
                f"print(json.dumps(walls.stage_decks({steps}, walls.Path({str(settled)!r}), "
                f"walls.Path({str(mid)!r}))))")
        env = os.environ | {"GRANWALL_TREE": str(work), "PYTHONPATH": f"{work}{os.pathsep}{HERE / 'benchmarks'}"}
        done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=work)
        if done.returncode:
            sys.exit(f"rendering {tree}'s decks failed:\n{done.stderr[-2000:]}")
        decks = json.loads(done.stdout)
    paths = {}
    for name, text in decks.items():
        paths[name] = out / f"{name}.in"
        paths[name].write_text(text)
    return paths


# ---- ablations: one piece off ----------------------------------------------------------------------------


def _sub(text: str, pattern: str, repl: str) -> str:
    out, n = re.subn(pattern, repl, text, flags=re.M)
    if n == 0:
        raise ValueError(f"ablation: {pattern!r} not in the deck")
    return out


def off(text: str, fix: str) -> str:
    """``fix`` moved onto an empty group: its per-atom work is gone, everything reading it still works."""
    first = text.index("\nfix ")
    text = text[:first] + "\ngroup           nobody empty" + text[first:]
    return _sub(text, rf"^(fix\s+{fix}\s+)\S+", r"\1nobody")


def ablations(text: str) -> dict[str, str]:
    """The deck ``text`` with one piece taken off (the ones it has)."""
    out = {}
    for name, fix in (("side wall", "side_wall"), ("floor", "floor"), ("gravity", "gravity"),
                      ("integration", "integrate"), ("freeze", "freeze")):
        out[f"no {name}"] = off(text, fix)
    sparse = re.sub(r"^fix\s+overlap_blowup .*\n", "", text, flags=re.M)
    sparse = re.sub(r"(fix\s+overlap_record all ave/histo )1000 1 1000 ", r"\g<1>1000000 1 1000000 ", sparse)
    if sparse != text:
        out["no pair/local (overlap guard and record)"] = sparse
    out["no guards (speed, overlap)"] = _sub(sparse, r"^fix\s+speed_blowup .*\n", "")
    if re.search(r"^fix\s+quiescent all halt \d+ v_\w+_stop", text, re.M):
        out["no rattler bookkeeping (quiescence on E_k alone)"] = _sub(
            text, r"^(fix\s+quiescent all halt \d+) v_\w+_stop > 0.5", r"\1 v_ke_pp < 0.0")
    if re.search(r"^fix\s+profile_series ", text, re.M):
        out["no profile series (chunks)"] = _sub(_sub(text, r"^fix\s+profile_series .*\n", ""),
                                                 r"^unfix\s+profile_series\n", "")
    return out


# ---- the two modes ---------------------------------------------------------------------------------------


def prepare(folder: Path, settled: Path | None) -> tuple[Path, Path]:
    """The demo's settled packing (``settled``, else benchmarks/overhead.py's) and the mid-pour restart."""
    if settled is None:
        packing, _ = overhead.prepare(folder / "packing", [4000, 20000])
        settled = packing / "final.restart"
    return settled.absolute(), mid_pour_restart(folder)


def count(path: Path) -> dict[str, dict]:
    """Per stage (a fill window named by its deck): instructions and FUNCTIONS' counts."""
    rows = overhead.instructions(path, FUNCTIONS)
    label = path.stem.split("-")[0] if path.stem.startswith("fill") else None  # an ablation: fill_mid-no_floor
    return {(label or st): row for st, row in rows.items()}


def instructions_mode(args) -> int:
    from concurrent.futures import ThreadPoolExecutor

    folder = Path(args.output).absolute()
    settled, mid = prepare(folder, args.settled)
    jobs = [(key, None, path) for key, tree in (("old", args.rev), ("new", "new"))
            for path in write_decks(folder, tree, args.steps, settled, mid).values()]
    if not args.no_ablations:
        abl_dir = folder / "ablations"
        abl_dir.mkdir(exist_ok=True)
        for name, path in write_decks(folder, "new", args.steps, settled, mid).items():
            if args.ablate and name not in args.ablate:
                continue
            for label, text in ablations(path.read_text()).items():
                deck = abl_dir / f"{name}-{re.sub(r'[^a-z]+', '_', label).strip('_')}.in"
                deck.write_text(text)
                jobs.append(("ablations", label, deck))
    with ThreadPoolExecutor(args.jobs) as pool:
        counted = list(pool.map(lambda job: count(job[2]), jobs))
    result = {"steps": args.steps, "rev": args.rev, "old": {}, "new": {}, "ablations": {}}
    for (key, label, _), rows in zip(jobs, counted):
        for stage, row in rows.items():
            if label is None:
                result[key][stage] = {k: v / args.steps for k, v in row.items()}
            else:
                result[key].setdefault(stage, {})[label] = row["ir"] / args.steps
    (folder / "walls.json").write_text(json.dumps(result, indent=1))
    (folder / "walls.md").write_text(instructions_report(result) + "\n")
    print(instructions_report(result))
    return 0


def instructions_report(r: dict) -> str:
    stages = [s for s in STAGES if s in r["new"]]
    out = [f"## Instructions per step in the run loops (callgrind, {r['steps']} steps per stage; old = {r['rev']})", "",
           "| | " + " | ".join(f"{s} old | {s} new" for s in stages) + " |", "|---|" + "---|---|" * len(stages)]
    for key in ["ir", *FUNCTIONS]:
        cells = [f"{r[k][s].get(key, 0):,.0f}" for s in stages for k in ("old", "new")]
        out.append(f"| {'whole step' if key == 'ir' else key} | " + " | ".join(cells) + " |")
    if r["ablations"]:
        out += ["", "Ablations of the new decks: instructions per step saved by taking the piece off (share of the step);",
                "without the side wall, gravity or integration the grains move otherwise, so those rows measure",
                "another trajectory (read the inclusive counts above for their own cost); a fill window's pour",
                "inserts a batch on its first step, which the real pour does once every ~56,000 steps",
                "", "| piece | " + " | ".join(stages) + " |", "|---|" + "---|" * len(stages)]
        labels = sorted({k for v in r["ablations"].values() for k in v}, key=lambda k: list(r["ablations"].get(
            "settle", {})).index(k) if k in r["ablations"].get("settle", {}) else 99)
        for label in labels:
            cells = []
            for s in stages:
                v = r["ablations"].get(s, {}).get(label)
                whole = r["new"][s]["ir"]
                cells.append("-" if v is None else f"{whole - v:,.0f} ({(whole - v) / whole:.1%})")
            out.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def timings_mode(args) -> int:
    folder = Path(args.output).absolute()
    settled, mid = prepare(folder, args.settled)
    decks = {t: write_decks(folder, t, args.steps, settled, mid) for t in ("new", args.rev)}
    old, new = decks[args.rev], decks["new"]
    samples = {name: [] for name in new}
    notes: dict = {}
    with overhead.Block("timings", notes):
        for r in range(args.rounds):
            for name in new:
                order = (("old", old), ("new", new)) if r % 2 == 0 else (("new", new), ("old", old))
                got = {k: overhead.run_lmp(d[name], f"r{r}{k}")["stages"] for k, d in order}
                samples[name].append(got)
            print(f"  round {r + 1}/{args.rounds} done", flush=True)
    rows = []
    for name, runs in samples.items():
        for stage in runs[0]["new"]:
            ratio = [x["old"][stage]["loop"] / x["new"][stage]["loop"] for x in runs]
            med = {k: {s: statistics.median(x[k][stage][s] for x in runs) for s in ("loop", "Pair", "Modify")}
                   for k in ("old", "new")}
            rows.append({"deck": name, "stage": stage, "ratio": ratio, "median": med})
    text = ["| deck | stage | old loop / Pair / Modify s | new loop / Pair / Modify s | old / new loop, median (range) |",
            "|---|---|---|---|---|"]
    for row in rows:
        m = row["median"]
        text.append(f"| {row['deck']} | {row['stage']} | " + " | ".join(
            f"{m[k]['loop']:.3f} / {m[k]['Pair']:.3f} / {m[k]['Modify']:.3f}" for k in ("old", "new"))
            + f" | {overhead.median_range(row['ratio'])} |")
    n = notes["timings"]
    text += ["", f"machine before: {overhead.describe_state(n['before'])}",
             f"machine after:  {overhead.describe_state(n['after'])}" + ("  BUSY: not a quiet measurement" if n["busy"] else "")]
    (folder / "timings.json").write_text(json.dumps({"rows": rows, "notes": notes}, indent=1))
    (folder / "timings.md").write_text("\n".join(text) + "\n")
    print("\n".join(text))
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mode", choices=["instructions", "timings"])
    ap.add_argument("-o", "--output", default="runs/bench-walls")
    ap.add_argument("--rev", default="main", help="the revision whose decks are 'old'")
    ap.add_argument("--steps", type=int, help="steps per stage [instructions 2000, timings 20000]")
    ap.add_argument("--rounds", type=int, default=5, help="timings: interleaved rounds")
    ap.add_argument("--no-ablations", action="store_true", help="instructions: old against new only")
    ap.add_argument("--ablate", nargs="+", choices=["fill_start", "fill_mid", "settle", "motion"],
                    help="instructions: ablate only these decks [all]")
    ap.add_argument("-j", "--jobs", type=int, default=2, help="instructions: callgrind runs at a time")
    ap.add_argument("--settled", type=Path, help="a settled demo packing's final.restart [overhead.py's, made once]")
    args = ap.parse_args(argv)
    args.steps = args.steps or (2000 if args.mode == "instructions" else 20000)
    return instructions_mode(args) if args.mode == "instructions" else timings_mode(args)


if __name__ == "__main__":
    sys.exit(main())
