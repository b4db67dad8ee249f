"""Throughput of granwall's LAMMPS decks: M atom-steps/s of a dense packing at 1 and 2 MPI ranks.

    python benchmarks/throughput.py run  [-o runs/throughput] [--ranks 1 2] [--count 1000] [--radius 4]
    python benchmarks/throughput.py read DIR [DIR ...]

``run`` pours ``count`` spheres into R = ``radius`` d (the paper's contacts, dt = 1e-4 tau) and then
holds the dense pile in a settle stage for a fixed 8 tau (its threshold is never reached), once
per rank count, each in its own granwall output folder (a rerun reuses finished runs). ``read``
prints the same table for existing run folders (e.g. runs/accuracy/reference, runs/accuracy/mpi2).
Per run and stage: loop seconds, M atom-steps/s (granwall's manifest), and LAMMPS' largest
per-rank memory (its log). Targets below are this machine's (benchmarks/README.md); the script
exits 1 when a run misses one. Speed and memory targets live here, never in unit tests.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

#: Dense-packing throughput a 1-rank settle must reach (M atom-steps/s) on the 2-core dev machine.
TARGET_DENSE_MATOM_PER_S = 2.0
#: Largest LAMMPS per-rank memory allowed for the 1,000-sphere benchmark (MB).
TARGET_RANK_MEMORY_MB = 64.0
MEMORY = re.compile(r"Per MPI rank memory allocation \(min/avg/max\) = \S+ \| \S+ \| (\S+) Mbytes")


def campaign(count: int, radius: float):
    """A pour of ``count`` spheres into R = ``radius`` d and a fixed 8 tau settle of the dense pile."""
    from granwall.model.campaign import from_dict

    height = 10.0 + 1.3 * count * (3.1416 / 6) / (0.6 * 3.1416 * (radius - 0.5) ** 2)
    return from_dict({
        "name": "throughput", "particles": {"count": count}, "container": {"radius": radius},
        "protocol": [{"stage": "fill", "height": round(height, 1), "thickness": 8.0, "volume_fraction": 0.5},
                     {"stage": "settle", "ke_threshold": 1e-30, "max_time": 8.0, "rattlers": "report"}],
        "observe": {"thermo_every": 0.5, "profiles": None, "contacts": None, "snapshots": False,
                    "checkpoint_every": 100.0},
    }, source="benchmarks/throughput.py")


def rank_memory(folder: Path) -> float:
    """Largest 'Per MPI rank memory allocation' max (MB) in the run's LAMMPS log; NaN if none."""
    log = folder / "log.lammps"
    values = [float(m[1]) for m in MEMORY.finditer(log.read_text(errors="replace"))] if log.exists() else []
    return max(values) if values else float("nan")


def rows(folder: Path) -> list[dict]:
    """One row per stage of every run folder at or under ``folder``."""
    if (folder / "manifest.json").exists():
        folders = [folder]
    else:  # run folders at any depth (a study's variant folders), not set-aside earlier tries
        folders = sorted(p.parent for p in folder.rglob("manifest.json") if "previous-" not in str(p))
    out = []
    for f in folders:
        m = json.loads((f / "manifest.json").read_text())
        for s in m.get("stages") or []:
            out.append({"run": f"{folder.name}/{f.relative_to(folder)}" if f != folder else f.name, "stage": s["label"],
                        "ranks": m.get("mpi_ranks"), "threads": m.get("omp_threads"), "atoms": m.get("particles"),
                        "loop_s": s.get("loop_seconds"), "matom_steps_per_s": s.get("matom_steps_per_s"),
                        "rank_memory_mb": rank_memory(f)})
    return out


def show(table: list[dict]) -> None:
    print(f"{'run':44s} {'stage':9s} {'ranks':>5s} {'thr':>3s} {'loop s':>8s} {'Matom-steps/s':>13s} {'MB/rank':>8s}")
    for r in table:
        print(f"{r['run']:44s} {r['stage']:9s} {r['ranks']:>5} {r['threads']:>3} {r['loop_s']:8.1f} "
              f"{r['matom_steps_per_s'] or float('nan'):13.2f} {r['rank_memory_mb']:8.1f}")


def check(table: list[dict]) -> bool:
    """Whether every 1-rank settle meets the speed target and every run the memory target."""
    ok = True
    for r in table:
        if r["stage"] == "settle" and r["ranks"] == 1 and (r["matom_steps_per_s"] or 0) < TARGET_DENSE_MATOM_PER_S:
            print(f"MISSED: {r['run']} settle {r['matom_steps_per_s']} < {TARGET_DENSE_MATOM_PER_S} M atom-steps/s")
            ok = False
        if r["rank_memory_mb"] > TARGET_RANK_MEMORY_MB:
            print(f"MISSED: {r['run']} uses {r['rank_memory_mb']} MB per rank > {TARGET_RANK_MEMORY_MB}")
            ok = False
    return ok


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    run = sub.add_parser("run", help="run the benchmark packing at each rank count")
    run.add_argument("-o", "--output", default="runs/throughput")
    run.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    run.add_argument("--count", type=int, default=1000)
    run.add_argument("--radius", type=float, default=4.0)
    read = sub.add_parser("read", help="tabulate existing run folders")
    read.add_argument("folders", nargs="+")
    args = p.parse_args(argv)
    if args.cmd == "run":
        from granwall.execute.pipeline import run_campaign

        camp, folders = campaign(args.count, args.radius), []
        for n in args.ranks:
            folders.append(Path(args.output) / f"ranks{n}")
            outcome = run_campaign(camp, folders[-1], mpi=n)
            if outcome.failed:
                print(f"ranks {n}: failed: {outcome.failed}", file=sys.stderr)
    else:
        folders = [Path(f) for f in args.folders]
    table = [r for f in folders for r in rows(f)]
    show(table)
    return 0 if check(table) else 1


if __name__ == "__main__":
    sys.exit(main())
