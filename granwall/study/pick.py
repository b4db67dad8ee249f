"""The run folder of one state point of a campaign, found by its identity, not by a name pattern.

    python -m granwall.study.pick campaigns/paper-small.yaml paper-small_v+0.1_dz0.3_dt0.000414 [-o runs/paper-small]

prints ``OUTDIR/<name>-<hash>``: the hash is the state point's identity computed from the campaign
file (granwall.model.campaign), so a stale folder of the same name pattern (an earlier revision's
parameters) is never picked. Exits 1 with one line naming the state point when the campaign has no
such state point, or its folder is missing or not finished.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from granwall.model.campaign import CampaignError, load
from granwall.runfolder.folder import RunFolder
from granwall.runfolder.files import MANIFEST


def folder_for(campaign_path: Path, name: str, outdir: Path | None = None) -> Path:
    """Where state point ``name`` (or ``packing-<hash>``) of the campaign runs: OUTDIR/<name>-<identity hash>."""
    campaign = load(campaign_path)
    outdir = Path(outdir) if outdir else Path("runs") / campaign.name
    folders = {r.name: r.folder for r in campaign.runs} | {f"packing-{h}": f"packing-{h}" for h in campaign.packings()}
    if name not in folders:
        raise CampaignError(f"{campaign_path}: no state point '{name}' (has: {', '.join(sorted(folders))})")
    return outdir / folders[name]


def pick(campaign_path: Path, name: str, outdir: Path | None = None) -> Path:
    """The finished run folder of state point ``name`` (or ``packing-<hash>`` of a packing)."""
    folder = folder_for(campaign_path, name, outdir)
    if not (folder / MANIFEST).exists():
        raise CampaignError(f"{name}: its run folder {folder} does not exist (granwall run {campaign_path} first)")
    status = RunFolder(folder).state()
    if status != "done":
        raise CampaignError(f"{name}: {folder} is '{status}', not done")
    return folder


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m granwall.study.pick", description=__doc__.split("\n\n")[0])
    ap.add_argument("campaign", type=Path)
    ap.add_argument("name", help="the state point's name (granwall check lists them), or packing-<hash>")
    ap.add_argument("-o", "--outdir", type=Path, help="the campaign's output folder (default runs/<campaign name>)")
    args = ap.parse_args(argv)
    try:
        print(pick(args.campaign, args.name, args.outdir))
    except CampaignError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
