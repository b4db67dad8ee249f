"""The cheaper walls (issue 22) change no force: the decks as rendered against the same decks with the
walls as they were (every mobile grain checked against the floor every step, the side wall's region
with open end caps and, in the packing deck, moving), on a real pour, settle, wall move and relax.

Each pair of runs must agree bit for bit: every grain's position, velocity and wall force at each stage
end, every pair contact, the profiles, and at every thermo line the number of side-wall and floor
contacts and their loads. A contact the cheaper walls missed, or one they invented, would change them.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from granwall.analysis.readers import read_log
from granwall.deck.render import render_deck
from granwall.execute import engine
from tests.scenes import small_campaign

#: the region as it was before issue 22 (templates of 0f5bdeb): open end caps, moving in every deck
OPEN_MOVING = " side in open 1 open 2 units box move NULL NULL v_wall_dz"


def every_grain(text: str) -> str:
    """``text`` with the walls as before: the floor on every mobile grain, the region open and moving."""
    floor = text.replace("fix             floor floor_reach wall/gran", "fix             floor mobile wall/gran")
    region = floor.replace(" side in units box move NULL NULL v_wall_dz", OPEN_MOVING)
    if " side in units box\n" in region:
        region = region.replace(" side in units box\n", OPEN_MOVING + "\n")
    assert floor != text and region != floor, "the deck's walls are not written as expected"
    return region


def run(folder: Path, text: str, name: str) -> Path:
    folder.mkdir(parents=True)
    (folder / name).write_text(text)
    subprocess.run([engine.lmp_executable(), "-in", name], cwd=folder, env=engine.subprocess_env(),
                   stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT, check=True, timeout=900)
    return folder


def same_outputs(a: Path, b: Path, names: list[str]) -> None:
    for name in names:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    log_a, log_b = read_log(a / "log.lammps"), read_log(b / "log.lammps")
    columns = ["v_wall_contacts", "v_wall_fz", "v_floor_contacts", "v_floor_load", "v_base_load"]
    assert len(log_a) == len(log_b) > 3
    assert log_a[columns].equals(log_b[columns])


@pytest.fixture(scope="module")
def scene():
    if not Path(engine.lmp_executable()).exists():
        pytest.skip("no LAMMPS executable")
    camp = small_campaign("walls", count=150, radius=3.0, settle_time=2.0, relax_time=1.0,
                          move={"wall_velocity": 0.1, "distance": 0.1},
                          observe={"thermo_every": 0.1, "profiles": {"slab": 1.0, "every": 0.5},
                                   "contacts": {"at": ["settle", "move_wall", "relax"]}, "checkpoint_every": 2.0})
    return camp.runs[0].scene


def test_the_cheaper_walls_change_no_contact_and_no_force(scene, tmp_path):
    """150 grains poured into R = 3 d over the lattice base, settled 2 tau, the wall 0.1 d up, relaxed 1 tau (~1 min)."""
    meta = {"name": "walls", "hash": "test"}
    packing = render_deck(scene, "packing", meta).text
    assert "fix             floor floor_reach wall/gran" in packing and " side in units box\n" in packing
    new = run(tmp_path / "new", packing, "packing.in")
    old = run(tmp_path / "old", every_grain(packing), "packing.in")
    same_outputs(new, old, ["settle.atoms.dump", "settle.pairs.dump", "settle.profile.dat"])
    log = read_log(new / "log.lammps")
    assert log["v_wall_contacts"].max() > 5 and log["v_floor_contacts"].max() == 0  # the wall works, the floor idles
    motion = render_deck(scene, "motion", meta, restart="../new/final.restart").text
    assert " side in units box move NULL NULL v_wall_dz" in motion
    new_m = run(tmp_path / "new_motion", motion, "motion.in")
    old_m = run(tmp_path / "old_motion", every_grain(motion), "motion.in")
    same_outputs(new_m, old_m, [f"{s}.{k}" for s in ("move_wall", "relax") for k in ("atoms.dump", "pairs.dump")]
                 + ["move_wall.series.dat"])
