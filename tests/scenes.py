"""Small real-LAMMPS scenes shared by the tests (sized for a 2-core CI machine)."""

from __future__ import annotations

from pathlib import Path

from granwall.model import campaign

from granwall.execute import pipeline


def small_campaign(name: str = "small", count: int = 200, radius: float = 3.0, sweep: dict | None = None,
                   settle_time: float = 15.0, move: dict | None = None, relax_time: float = 5.0,
                   **scene) -> campaign.Campaign:
    """A pour of ``count`` spheres from 25 d, a settle, optionally a wall move and a relax."""
    protocol = [{"stage": "fill", "height": 25.0, "thickness": 6.0},
                {"stage": "settle", "max_time": settle_time, "check_every": 0.2}]
    if move:
        protocol += [{"stage": "move_wall", **move}, {"stage": "relax", "max_time": relax_time, "check_every": 0.2}]
    raw = {"name": name, "particles": {"count": count}, "container": {"radius": radius}, "protocol": protocol,
           "observe": {"thermo_every": 0.5, "profiles": {"slab": 1.0, "every": 1.0}, "checkpoint_every": 2.0},
           **scene}
    if sweep:
        raw["sweep"] = {"axes": sweep}
    return campaign.from_dict(raw, source=name)


def write_manifest(folder: Path, **fields) -> None:
    """A typed manifest (granwall.runfolder.Manifest) for a hand-made run folder."""
    from granwall.runfolder import Manifest, RunFolder, identity

    fields = {"state_point": "test", "deck": "packing.in", "timestep": 1e-4, "particles": 1} | fields
    RunFolder(folder).write(Manifest(name=folder.name, identity=identity({}, "", "test", "test"), **fields))


def run_small(outdir: Path, **kwargs) -> tuple[campaign.Campaign, pipeline.Outcome]:
    camp = small_campaign(**kwargs)
    return camp, pipeline.run_campaign(camp, outdir, jobs=2)
