"""Behaviour unchanged: the decks and the analysis tables of this checkout against an older commit's.

    python benchmarks/unchanged.py OLD_REV --outdir runs/demo          # decks, and the tables of runs/demo
    python benchmarks/unchanged.py OLD_REV --run campaigns/demo.yaml   # run the campaign first (new code)

OLD_REV's tree is taken with ``git archive`` into WORK/old (nothing in this checkout changes). Decks:
every campaign under campaigns/ is rendered (``granwall render``) by the old and by the new code and every
deck and params.json compared byte for byte. Tables: the finished runs of OUTDIR are analysed
(``granwall analyze --force`` into WORK/analysis-old and WORK/analysis-new; the run folders are only read)
and every CSV the old code writes compared byte for byte; tables only the new code writes are listed.
Exit status 0 when nothing differs. Needs LAMMPS only with --run.
"""

from __future__ import annotations

import argparse
import filecmp
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: Render outputs that carry times, versions or paths rather than the deck: not compared.
VOLATILE = {"manifest.json", "campaign.json"}


def old_tree(rev: str, work: Path) -> Path:
    """OLD_REV's files in WORK/old (git archive | tar)."""
    dest = work / "old"
    dest.mkdir(parents=True)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
    return dest


def granwall(tree: Path, *args: str) -> None:
    """``python -m granwall ARGS`` with the package of ``tree`` first on the path."""
    env = os.environ | {"PYTHONPATH": str(tree)}
    done = subprocess.run([sys.executable, "-m", "granwall", *args], cwd=tree, env=env, capture_output=True, text=True)
    if done.returncode:
        sys.exit(f"granwall {' '.join(args)} ({tree}) failed:\n{done.stderr}")


def differing(a: Path, b: Path, pattern: str, skip: set[str] = frozenset()) -> tuple[list[str], list[str]]:
    """(files under ``a`` matching ``pattern`` whose bytes differ from, or are missing in, ``b``; files only in
    ``b``), as paths relative to ``a`` and ``b``."""
    left = {p.relative_to(a) for p in a.rglob(pattern) if p.is_file() and p.name not in skip}
    right = {p.relative_to(b) for p in b.rglob(pattern) if p.is_file() and p.name not in skip}
    bad = [str(p) for p in sorted(left) if p not in right or not filecmp.cmp(a / p, b / p, shallow=False)]
    return bad, [str(p) for p in sorted(right - left)]


def decks(old: Path, work: Path) -> list[str]:
    """Render every campaign with both trees; the files that differ."""
    bad = []
    for campaign in sorted((ROOT / "campaigns").glob("*.yaml")):
        for name, tree in (("old", old), ("new", ROOT)):
            granwall(tree, "render", str(campaign), "-o", str(work / f"decks-{name}" / campaign.stem))
        diff, extra = differing(work / "decks-old" / campaign.stem, work / "decks-new" / campaign.stem, "*",
                                VOLATILE)
        bad += [f"{campaign.stem}/{p}" for p in diff + extra]
    return bad


def tables(old: Path, outdir: Path, work: Path) -> tuple[list[str], list[str]]:
    """Analyse ``outdir`` with both trees; (CSV tables that differ, tables only the new code writes)."""
    for name, tree in (("old", old), ("new", ROOT)):
        granwall(tree, "analyze", str(outdir), "-o", str(work / f"analysis-{name}"))
    return differing(work / "analysis-old", work / "analysis-new", "*.csv")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rev", help="the commit to compare with (e.g. main, a hash)")
    ap.add_argument("--outdir", type=Path, help="finished runs to analyse with both")
    ap.add_argument("--run", type=Path, help="a campaign to run first (new code) into WORK/runs")
    ap.add_argument("--work", type=Path, help="scratch folder [a new temporary one]")
    args = ap.parse_args(argv)
    work = (args.work or Path(tempfile.mkdtemp(prefix="granwall-unchanged-"))).resolve()
    old = old_tree(args.rev, work)
    bad = decks(old, work)
    print(f"decks: {len(bad)} files differ" + "".join(f"\n  {p}" for p in bad))
    outdir = args.outdir
    if args.run is not None:
        outdir = work / "runs"
        granwall(ROOT, "run", str(args.run.resolve()), "-o", str(outdir), "-j", "2")
    if outdir is not None:
        diff, new = tables(old, outdir.resolve(), work)
        same = len(list((work / "analysis-old").glob("*.csv"))) - len(diff)
        print(f"tables: {same} CSV byte-identical, {len(diff)} differ" + "".join(f"\n  {p}" for p in diff))
        print("tables only the new code writes: " + (", ".join(new) or "none"))
        bad += diff
    print(f"work folder: {work}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
