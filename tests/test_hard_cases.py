"""Hard cases through real LAMMPS: they must stay numerically stable, or fail explaining why.

Every scene is small (100-200 grains in R = 3 d) so that the whole file runs in a few minutes
on one core; each test checks what can go wrong in a granular run, with assertions that fail
when it does:

* no grain is lost (the thermo count and the dumps keep every mobile grain) and nothing is NaN;
* the largest overlap stays below a bound from the contact law: 1.5 x the deepest undamped
  impact overlap at the pour's free-fall speed (granwall.model.physics via Scene.contact_times, the
  wall/base entry with m_eff = m; a head-on pair collision at (1 + e) v overlaps 1.33 x as much
  for Hooke, 1.30 x for Hertz, so 1.5 covers it) while grains fall, and the whole pile's weight
  N m g on a single spring (no contact of a poured, settled pile carries more) once it rests.
  Impact overlaps are sampled every 5 steps (the deck's own record samples every 0.1 tau, too
  seldom for a 50-step collision; the tests change only that interval), resting overlaps come
  from the atoms dump positions and the pairs dump ids;
* the kinetic energy per grain (v_ke_pp, thermo) never exceeds what the fall can give, m g H;
* the stage reaches the paper's quiescence, E_k per grain <= 1e-8 mgd, or the manifest says
  which stage did not and why (rattlers, ke_pp_rest).

The measured numbers of each case are printed (pytest -s) and summarised in docs/rattlers.md
and the module docstring of granwall/physics.py.
"""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from granwall.model import campaign

from granwall.execute import engine

from granwall.model import physics

from granwall.execute import pipeline

from granwall.deck import render

from granwall.deck import styles
from granwall.analysis.readers import read_log
from pydantic import ValidationError

from granwall.model.schema import Contact, Scene

OBSERVE = {"thermo_every": 0.5, "profiles": {"slab": 1.0, "every": 1.0}, "checkpoint_every": 5.0}
THRESHOLD = 1e-8  # mgd, the paper's quiescence criterion
IMPACT_SAFETY = 1.5  # see the module docstring
RECORD = re.compile(r"(fix\s+overlap_record all ave/histo) (\d+) 1 (\d+)")


# ---- helpers ------------------------------------------------------------------------------


def raw_campaign(name: str, count: int, height: float, thickness: float, settle: float, radius: float = 3.0,
                 move: dict | None = None, relax: float = 20.0, relax_extra: dict | None = None,
                 sweep: dict | None = None, **scene) -> dict:
    protocol = [{"stage": "fill", "height": height, "thickness": thickness},
                {"stage": "settle", "max_time": settle, "check_every": 0.2}]
    if move:
        protocol += [{"stage": "move_wall", **move},
                     {"stage": "relax", "max_time": relax, "check_every": 0.2, **(relax_extra or {})}]
    raw = {"name": name, "particles": {"count": count}, "container": {"radius": radius},
           "protocol": protocol, "observe": OBSERVE, **scene}
    if sweep:
        raw["sweep"] = {"axes": sweep}
    return raw


def run(out: Path, raw: dict, sample_every: int | None = None) -> campaign.Campaign:
    """Prepare and run a campaign; ``sample_every`` samples the overlap record more often."""
    camp = campaign.from_dict(raw, source=raw["name"])
    pairs = pipeline.prepare_all(camp, out)
    if sample_every:
        for folder in {f for pair in pairs for f in pair if f is not None}:
            deck = folder.file(folder.manifest().deck)
            deck.write_text(RECORD.sub(rf"\1 {sample_every} 1 {sample_every}", deck.read_text()))
    outcome = pipeline.run_campaign(camp, out, jobs=1)
    assert not outcome.failed, outcome.failed
    return camp


def manifest(folder: Path) -> dict:
    return json.loads((folder / "manifest.json").read_text())


def stage(folder: Path, label: str) -> dict:
    return next(s for s in manifest(folder)["stages"] if s["label"] == label)


def read_dump(path: Path) -> dict[str, np.ndarray]:
    """Columns of the (single-snapshot) atoms or pairs dump granwall writes at a stage end."""
    lines = path.read_text().splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith(("ITEM: ATOMS", "ITEM: ENTRIES")))
    names = lines[head].split()[2:]
    rows = [line.split() for line in lines[head + 1:] if line.strip()]
    data = np.array(rows, dtype=float).reshape(-1, len(names))
    return {n: data[:, k] for k, n in enumerate(names)}


def resting_overlaps(folder: Path, label: str, scene: Scene) -> dict[str, np.ndarray]:
    """Overlaps (d) at the end of a stage: pairs from the pairs dump ids and the atoms dump positions,
    mobile grains with the side wall and the floor. Also the pair heights, for where they sit."""
    atoms, pairs = read_dump(folder / f"{label}.atoms.dump"), read_dump(folder / f"{label}.pairs.dump")
    assert np.isfinite(np.column_stack(list(atoms.values()))).all(), f"NaN in {label}.atoms.dump"
    index = {int(i): k for k, i in enumerate(atoms["id"])}
    xyz = np.column_stack([atoms["x"], atoms["y"], atoms["z"]])
    i1 = np.array([index[int(i)] for i in pairs["id1"]], dtype=int)
    i2 = np.array([index[int(i)] for i in pairs["id2"]], dtype=int)
    d, radius = scene.particles.diameter, scene.container.radius
    pair = d - np.linalg.norm(xyz[i1] - xyz[i2], axis=1)
    mobile = atoms["type"] == 1
    return {"pair": pair, "pair_z": 0.5 * (xyz[i1, 2] + xyz[i2, 2]),
            "wall": np.hypot(atoms["x"], atoms["y"])[mobile] + d / 2 - radius,
            "floor": d / 2 - atoms["z"][mobile], "wall_z": atoms["z"][mobile]}


def impact_bound(scene: Scene) -> float:
    """IMPACT_SAFETY x the deepest undamped impact overlap the scene's contacts predict (d)."""
    return IMPACT_SAFETY * max(t.max_overlap for t in scene.contact_times())


def resting_bound(scene: Scene) -> float:
    """Overlap (d) of one spring carrying the whole pile's weight N m g."""
    c, p = scene.contact, scene.particles
    weight = p.count * p.mass
    if c.model == "hooke":
        return weight / c.kn
    return (weight / (c.kn * math.sqrt(p.diameter / 4))) ** (2 / 3)  # F = kn sqrt(R delta) delta, R = d/4


def check_sane(folder: Path, scene: Scene, dumped: list[str], height: float) -> dict:
    """No lost grain, no NaN, E_k per grain within the fall's energy; returns measured numbers.

    The thermo count v_n_mobile must be N on every row once the fill has ended (thermo_modify
    lost error would also stop the run), the atoms dump of every stage in ``dumped`` must hold
    N mobile grains, and E_k per grain must stay below m g H, H the top of the pour.
    """
    log = read_log(folder / "log.lammps")
    assert not log.empty
    values = log.drop(columns=["Step"]).to_numpy(dtype=float)
    assert np.isfinite(values).all(), "NaN or inf in the thermo output"
    n = scene.particles.count
    kinds = {s["label"]: s for s in manifest(folder)["stages"]}
    settled = log[log["Step"] >= kinds["fill"]["end_step"]] if "fill" in kinds else log
    assert len(settled) and (settled["v_n_mobile"] == n).all(), "mobile grains lost"
    ke_limit = scene.particles.mass * height  # m g H per grain
    assert log["v_ke_pp"].max() <= ke_limit, f"E_k per grain {log['v_ke_pp'].max()} > m g H = {ke_limit}"
    for label in dumped:
        atoms = read_dump(folder / f"{label}.atoms.dump")
        assert (atoms["type"] == 1).sum() == n, f"{label}: mobile grains lost from the dump"
    return {"ke_pp_max": float(log["v_ke_pp"].max()), "ke_limit": ke_limit, "log": log}


def quiescent_or_reported(folder: Path, label: str) -> dict:
    s = stage(folder, label)
    m = manifest(folder)
    assert s["quiescent"] == (s["ke_pp"] <= s["threshold"] or s["verdict"] == "rattlers")  # rattlers only: quiescent
    assert (label in m["not_quiescent"]) == (not s["quiescent"])
    if not s["quiescent"]:  # honestly reported: what holds the packing above the threshold
        assert s["verdict"] in ("rattlers", "moving") and "ke_pp_rest" in s and "hottest_id" in s
    return s


def report(name: str, **numbers) -> None:
    print(f"\n[{name}] " + ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                                       for k, v in numbers.items()))


# ---- a settled pile, and the side wall moving at the paper's fastest speed -----------------


WALL_SPEED = 0.1  # d/tau, the paper's fastest
TRAVEL = 2.0  # d: 20 tau at 0.1 d/tau


@pytest.fixture(scope="module")
def walls(tmp_path_factory):
    """A pile of 200 grains in R = 3 d poured from 25 d, then the wall at +-0.1 d/tau for 2 d."""
    out = tmp_path_factory.mktemp("walls")
    raw = raw_campaign("walls", 200, 25.0, 6.0, settle=40.0, move={"wall_velocity": WALL_SPEED, "distance": TRAVEL},
                       relax=25.0, sweep={"protocol.move_wall.wall_velocity": [WALL_SPEED, -WALL_SPEED]})
    camp = run(out, raw)
    runs = {("up" if r.scene.protocol[2].wall_velocity > 0 else "down"): out / r.folder for r in camp.runs}
    return out / camp.runs[0].packing_folder, runs, camp.runs[0].scene


def displacements(before: Path, after: Path) -> tuple[np.ndarray, np.ndarray, dict]:
    """(distance from the axis, vertical displacement) of every mobile grain, and both dumps."""
    a, b = read_dump(before), read_dump(after)
    ma, mb = a["type"] == 1, b["type"] == 1
    assert np.array_equal(a["id"][ma], b["id"][mb])
    return np.hypot(a["x"][ma], a["y"][ma]), b["z"][mb] - a["z"][ma], {"before": a, "after": b}


def test_settled_pile_is_stable(walls):
    packing, _, scene = walls
    sane = check_sane(packing, scene, ["settle"], height=25.0)
    settle = quiescent_or_reported(packing, "settle")
    ov = resting_overlaps(packing, "settle", scene)
    assert ov["pair"].max() < resting_bound(scene)
    assert max(ov["wall"].max(), ov["floor"].max()) < resting_bound(scene)
    assert settle["overlap_max"] < impact_bound(scene)  # the deck's own record (every 0.1 tau)
    report("pile", ke_pp=settle["ke_pp"], quiescent=settle["quiescent"], resting_overlap=ov["pair"].max(),
           resting_bound=resting_bound(scene), ke_pp_max=sane["ke_pp_max"], time=settle["time"])


def test_upward_wall_fluffs_the_pile_and_drags_the_wall_grains_up(walls):
    packing, runs, scene = walls
    folder = runs["up"]
    check_sane(folder, scene, ["move_wall", "relax"], height=25.0)
    move = stage(folder, "move_wall")
    assert move["wall_dz"] == pytest.approx(TRAVEL)
    r, dz, dumps = displacements(packing / "settle.atoms.dump", folder / "move_wall.atoms.dump")
    z0 = dumps["before"]["z"][dumps["before"]["type"] == 1]
    upper = z0 > np.median(z0)  # the lower half is held by the weight above it
    at_wall, centre = upper & (r > scene.container.radius - 0.75), upper & (r < 1.75)
    # the pile fluffs up at the wall: its upper wall grains rise, more than the central ones
    assert dz[at_wall].mean() > 0.02, f"upper wall grains moved {dz[at_wall].mean():+.4f} d"
    assert dz[at_wall].mean() > dz[centre].mean() + 0.02, (dz[at_wall].mean(), dz[centre].mean())
    com_rise = dz.mean()
    # the wall carries weight while it drags: wall_fz > 0 in the log during the move
    log = read_log(folder / "log.lammps")
    moving = log[(log["Step"] > move["begin_step"]) & (log["Step"] <= move["end_step"])]
    assert moving["v_wall_fz"].mean() > 0.3 * scene.particles.count * scene.particles.mass
    ov = resting_overlaps(folder, "relax", scene)
    assert max(ov["pair"].max(), ov["wall"].max()) < resting_bound(scene)
    relax = quiescent_or_reported(folder, "relax")
    report("wall up", com_rise=com_rise, dz_wall=dz[at_wall].mean(), dz_centre=dz[centre].mean(),
           wall_fz_moving=moving["v_wall_fz"].mean(), resting_overlap=ov["pair"].max(),
           ke_pp=relax["ke_pp"], quiescent=relax["quiescent"], relax_time=relax["time"] - move["time"])


def test_downward_wall_compacts_the_pile_and_loads_the_base(walls):
    packing, runs, scene = walls
    folder = runs["down"]
    check_sane(folder, scene, ["move_wall", "relax"], height=25.0)
    r, dz, _ = displacements(packing / "settle.atoms.dump", folder / "relax.atoms.dump")
    at_wall, centre = r > scene.container.radius - 0.75, r < 1.5
    # the wall drags its grains down, the centre is pushed up (a convection roll), the base is loaded
    assert dz[at_wall].mean() < -0.05 and dz[at_wall].mean() < dz[centre].mean() - 0.1, (
        dz[at_wall].mean(), dz[centre].mean())
    settled, moved = read_log(packing / "log.lammps").iloc[-1], read_log(folder / "log.lammps").iloc[-1]
    weight = scene.particles.count * scene.particles.mass
    for row in (settled, moved):  # base + side wall carry the weight (the floor, under the base, nothing)
        assert row["v_base_load"] + row["v_wall_fz"] == pytest.approx(weight, rel=0.02)
    before, after = settled["v_base_load"], moved["v_base_load"]
    # The wall's friction, reversed, hands load to the base: more than before the move, and it
    # stays after relaxation (docs/downward.md: 59-93 % stays). The closed lattice base lets no
    # grain through, so nothing is wedged in it (the old random base gave +1767 and -5202 mg).
    assert after > before, f"base load {after} mg after the downward move, {before} before"
    assert stage(folder, "relax").get("under_base", 0) == 0
    # Above the base the pile rests as a pile; contacts with the base and the wall stay below the
    # stability guard's 0.5 d.
    ov = resting_overlaps(folder, "relax", scene)
    above = ov["pair_z"] > scene.base.thickness
    bulk_bound = resting_bound(scene)
    assert ov["pair"][above].max() < bulk_bound
    wedge = max(ov["pair"].max(), ov["wall"].max())
    assert wedge < 0.5 * scene.particles.diameter
    relax = quiescent_or_reported(folder, "relax")
    report("wall down", com_drop=-dz.mean(), dz_wall=dz[at_wall].mean(), dz_centre=dz[centre].mean(),
           base_load_before=before, base_load_after=after, bulk_overlap=ov["pair"][above].max(),
           bulk_bound=bulk_bound, base_wedge_overlap=wedge, ke_pp=relax["ke_pp"], quiescent=relax["quiescent"])


# ---- pours from the paper's height, stiff and soft ----------------------------------------


@pytest.mark.parametrize("kn", [2e5, 2e4], ids=["kn2e5", "kn2e4"])
def test_pour_from_the_papers_height(tmp_path, kn):
    """120 grains fall ~170 d and hit the base near 19 d/tau; softer contacts get dt scaled
    with the contact time (t_c ~ kn^-1/2), so both have 50 steps per pair contact."""
    dt = 1e-4 * math.sqrt(2e5 / kn)
    raw = raw_campaign(f"pour{kn:g}", 120, 180.0, 10.0, settle=60.0, contact={"kn": kn}, timestep=dt)
    camp = run(tmp_path, raw, sample_every=5)
    scene, folder = camp.runs[0].scene, tmp_path / camp.runs[0].packing_folder
    sane = check_sane(folder, scene, ["settle"], height=180.0)
    settle = quiescent_or_reported(folder, "settle")
    peak = settle["overlap_max"]  # largest overlap sampled every 5 steps through fill and settle
    predicted = max(t.max_overlap for t in scene.contact_times())
    assert 0.3 * predicted < peak < impact_bound(scene), (peak, predicted)
    ov = resting_overlaps(folder, "settle", scene)
    assert ov["pair"].max() < resting_bound(scene)
    report(f"pour kn={kn:g}", dt=dt, impact_overlap=peak, predicted=predicted, bound=impact_bound(scene),
           ke_pp_max=sane["ke_pp_max"], ke_limit=sane["ke_limit"], ke_pp=settle["ke_pp"],
           quiescent=settle["quiescent"], verdict=settle["verdict"], settled_at=settle["time"])


# ---- other contact laws ------------------------------------------------------------------


CASES = {
    "hertz": {"contact": {"model": "hertz"}},
    "frictionless": {"contact": {"mu": 0.0, "mu_wall": 0.0}},
}


@pytest.mark.parametrize("case", list(CASES))
def test_other_contact_laws_pour_and_settle(tmp_path, case):
    raw = raw_campaign(case, 120, 25.0, 6.0, settle=30.0, timestep=2e-4, **CASES[case])
    camp = run(tmp_path, raw, sample_every=5)
    scene, folder = camp.runs[0].scene, tmp_path / camp.runs[0].packing_folder
    assert not any("steps per" in w for w in plan_warnings(scene))  # Hertz warns about its deep impacts
    sane = check_sane(folder, scene, ["settle"], height=25.0)
    settle = quiescent_or_reported(folder, "settle")
    assert settle["overlap_max"] < impact_bound(scene)
    ov = resting_overlaps(folder, "settle", scene)
    assert ov["pair"].max() < resting_bound(scene)
    if case == "frictionless":  # no friction: no wall support, the base carries the whole weight
        assert read_log(folder / "log.lammps")["v_base_load"].iloc[-1] == pytest.approx(
            scene.particles.count * scene.particles.mass, rel=0.02)
    report(case, impact_overlap=settle["overlap_max"], bound=impact_bound(scene), resting_overlap=ov["pair"].max(),
           ke_pp_max=sane["ke_pp_max"], ke_pp=settle["ke_pp"], quiescent=settle["quiescent"], verdict=settle["verdict"])


def plan_warnings(scene: Scene) -> list[str]:
    from granwall.model import plan

    return plan.warnings(scene)


@pytest.mark.parametrize("speed", [1.0, 5.0])
def test_hertz_impacts_match_the_contact_law(tmp_path, speed):
    """physics.hertz_impact (which sets Hertzian contact times, restitution and overlaps) against
    LAMMPS: a head-on pair (gran/hertz/history) and a bounce on the flat granular-hertz wall."""
    import lammps_cases as cases

    c = Contact(model="hertz")
    for hit, m_eff, r_eff in [(cases.head_on_pair(tmp_path / "pair.log", c, speed=speed, steps=600), 0.5, 0.25),
                              (cases.bounce_on_plane(tmp_path / "wall.log", c, speed=speed, steps=800), 1.0, 0.5)]:
        _, t_c, e = physics.hertz_impact(c.kn, c.gamma_n, m_eff, r_eff, speed)
        assert hit.restitution == pytest.approx(e, abs=1e-4)
        assert hit.duration == pytest.approx(t_c, rel=1e-3)
    report(f"hertz impact {speed:g} d/tau", restitution=e, contact_time=t_c, lammps_restitution=hit.restitution)


# ---- a time step close to the limit ------------------------------------------------------


@pytest.mark.parametrize("model", ["hooke", "hertz"])
def test_timestep_at_095_of_the_limit_is_stable(tmp_path, model):
    """Pour, settle, move the wall at 0.1 d/tau and relax at 0.95 x the stable limit (5 steps per
    contact: warned, accepted); 1.05 x the limit is refused before anything runs."""
    probe = Scene.model_validate(raw_scene(model, 1e-4))
    limit = min(t.critical_timestep for t in probe.contact_times())
    with pytest.raises(campaign.CampaignError, match="above the stable limit"):
        campaign.from_dict({"name": "refused", **raw_scene(model, 1.05 * limit)})
    raw = raw_campaign(f"near-{model}", 120, 25.0, 6.0, settle=30.0, contact={"model": model},
                       timestep=0.95 * limit, move={"wall_velocity": 0.1, "distance": 0.5}, relax=15.0)
    camp = run(tmp_path, raw, sample_every=1)
    scene = camp.runs[0].scene
    assert any("steps per" in w for w in plan_warnings(scene))
    packing, motion = tmp_path / camp.runs[0].packing_folder, tmp_path / camp.runs[0].folder
    sane = check_sane(packing, scene, ["settle"], height=25.0)
    check_sane(motion, scene, ["move_wall", "relax"], height=25.0)
    settle = quiescent_or_reported(packing, "settle")
    relax = quiescent_or_reported(motion, "relax")
    assert settle["overlap_max"] < impact_bound(scene)
    for folder, label in [(packing, "settle"), (motion, "relax")]:
        ov = resting_overlaps(folder, label, scene)
        assert ov["pair"].max() < resting_bound(scene)
    report(f"dt near limit ({model})", dt=scene.timestep, limit=limit, impact_overlap=settle["overlap_max"],
           bound=impact_bound(scene), ke_pp_max=sane["ke_pp_max"], settle_ke_pp=settle["ke_pp"],
           relax_ke_pp=relax["ke_pp"], relax_verdict=relax["verdict"])


def raw_scene(model: str, dt: float) -> dict:
    return {"particles": {"count": 120}, "container": {"radius": 3.0}, "contact": {"model": model},
            "timestep": dt, "protocol": [{"stage": "fill", "height": 25.0, "thickness": 6.0}, {"stage": "settle"}]}


# ---- the rolling rattler ------------------------------------------------------------------


LAUNCH_SPEED = 4.0  # d/tau, as seen in the 2,900-grain packing


def launch_rattler(packing: Path, scene: Scene, height: float) -> int:
    """Add one sphere touching the side wall ``height`` d above the pile's top, moving along the
    wall at LAUNCH_SPEED and spinning about z so that it rolls on the wall without slipping, into
    the packing's final.restart (kept as final.restart.orig); return its atom id."""
    restart = packing / render.FINAL_RESTART
    shutil.copy(restart, packing / "final.restart.orig")
    c, radius = scene.contact, scene.container.radius
    lmp = engine.new_instance(log=packing / "launch.log")
    try:
        lmp.command(f"read_restart {restart}")
        # the fixes whose per-atom history the restart holds, as the decks define them
        lmp.commands_string(f"""
            fix floor mobile wall/gran {styles.wall_model(c)} zplane 0.0 NULL
            region side_wall cylinder z 0.0 0.0 {radius} -100 100 side in open 1 open 2 units box
            fix side_wall mobile wall/gran/region {styles.wall_model(c)} region side_wall
            variable z_top equal bound(mobile,zmax)
            run 0 post no
        """)
        ident = int(np.max(lmp.numpy.extract_atom("id"))) + 1
        z = lmp.extract_variable("z_top") + height
        lmp.commands_string(f"""
            create_atoms 1 single {radius - 0.5} 0.0 {z} units box
            group rattler id {ident}
            set group rattler diameter {scene.particles.diameter} density {scene.particles.density!r}
            velocity rattler set 0.0 {LAUNCH_SPEED} 0.0 units box
            set group rattler omega 0.0 0.0 {-2 * LAUNCH_SPEED / scene.particles.diameter}
            group mobile union mobile rattler
            write_restart {restart}
        """)
        return ident
    finally:
        lmp.close()


@pytest.fixture(scope="module")
def rattler(walls, tmp_path_factory):
    """The settled pile plus one sphere rolling round the wall 3.5 d above its top, relaxed under
    each policy: 'report' (never intervene, 12 tau), 'exclude' (the default) and 'quench'.
    The protocol needs a wall move before the relax: 1e-7 d at 1e-5 d/tau disturbs nothing."""
    packing, _, scene = walls
    out = tmp_path_factory.mktemp("rattler")
    shutil.copytree(packing, out / packing.name)
    ident = launch_rattler(out / packing.name, scene, height=3.5)
    raw = raw_campaign("walls", 200, 25.0, 6.0, settle=40.0, move={"wall_velocity": 1e-5, "distance": 1e-7})
    raw["sweep"] = {"mode": "zip", "axes": {"protocol.relax.rattlers": list(RELAX_TIME),
                                            "protocol.relax.max_time": list(RELAX_TIME.values())}}
    camp = run(out, raw)
    assert {r.packing_folder for r in camp.runs} == {packing.name}  # the same packing, plus the rattler
    runs = {r.scene.protocol[3].rattlers: out / r.folder for r in camp.runs}
    return runs, ident, scene


RELAX_TIME = {"report": 12.0, "exclude": 12.0, "quench": 40.0}  # tau: caps of the relax stage


def sigma_zz(folder: Path, scene: Scene) -> np.ndarray:
    """Slab sigma_zz (mg/d^2) at the end of the relax: -sum of the per-atom pair virial / (pi R^2 dz)."""
    rows = np.loadtxt(folder / "relax.profile.dat", comments="#", skiprows=4)
    return -rows[:, 2] / (math.pi * scene.container.radius**2 * OBSERVE["profiles"]["slab"])


def test_the_rolling_rattler_orbits_forever_without_the_option(rattler):
    runs, ident, scene = rattler
    folder = runs["report"]
    relax = stage(folder, "relax")
    m = manifest(folder)
    # ran to its cap; only the rattler moves, so quiescent with one rattler (one meaning of the word)
    assert relax["quiescent"] is True and "relax" not in m["not_quiescent"]
    assert relax["end_step"] - relax["begin_step"] == render.steps(RELAX_TIME["report"], scene.timestep)
    assert relax["verdict"] == "rattlers" and relax["rattlers"] == 1  # the rest is quiescent
    assert relax["ke_pp_rest"] <= THRESHOLD
    assert relax["hottest_id"] == ident and relax["hottest_contacts"] == 0
    assert relax["hottest_r"] == pytest.approx(scene.container.radius - 0.5, abs=0.01)  # on the wall
    atoms = read_dump(folder / "relax.atoms.dump")
    pile_top = atoms["z"][(atoms["type"] == 1) & (atoms["id"] != ident)].max()
    assert relax["hottest_z"] > pile_top + 1.0  # still up in the air, touching nothing but the wall
    n = scene.particles.count + 1
    rolling = 0.5 * LAUNCH_SPEED**2 * (1 + 0.4)  # E = (1/2 + 1/5) m v^2 when rolling without slip
    assert relax["ke_max"] > 0.8 * rolling  # it has lost (almost) nothing in 12 tau
    assert relax["ke_pp"] == pytest.approx(relax["ke_max"] / n, rel=1e-3)
    assert relax["quenched"] == 0 and relax["policy"] == "report"
    report("rattler, report", ke_pp=relax["ke_pp"], ke_max=relax["ke_max"], r=relax["hottest_r"],
           z=relax["hottest_z"], ke_pp_rest=relax["ke_pp_rest"])


def test_excluding_the_rattler_ends_the_stage_and_says_why(rattler):
    runs, ident, scene = rattler
    folder = runs["exclude"]
    relax = stage(folder, "relax")
    spent = relax["time"] - stage(folder, "move_wall")["time"]
    # stopped once the rest was quiescent (the restart's first force evaluation nudges the pile:
    # that took 1.2 and 5.4 tau on two packings), not at the cap
    assert relax["end_step"] - relax["begin_step"] < 0.75 * render.steps(RELAX_TIME["exclude"], scene.timestep)
    assert relax["quiescent"] is True and "relax" not in manifest(folder)["not_quiescent"]  # with 1 rattler
    assert relax["verdict"] == "rattlers" and relax["rattlers"] == 1 and relax["hottest_id"] == ident
    assert relax["ke_pp_rest"] <= THRESHOLD and relax["quenched"] == 0
    # nothing was done to the physics: the pile's stress is that of the orbiting case
    diff = np.abs(sigma_zz(folder, scene) - sigma_zz(runs["report"], scene)).max()
    scale = scene.particles.count * scene.particles.mass / (math.pi * scene.container.radius**2)
    assert diff < 0.01 * scale, (diff, scale)
    report("rattler, exclude", stopped_after=spent, largest_sigma_zz_change=diff, weight_per_area=scale)


def test_quenching_the_rattler_lets_the_packing_reach_quiescence(rattler):
    runs, ident, scene = rattler
    folder = runs["quench"]
    relax = stage(folder, "relax")
    assert relax["quiescent"] is True and manifest(folder)["not_quiescent"] == []
    assert relax["quenched"] >= 1 and relax["verdict"] == "quiescent"
    lines = [ln for ln in (folder / "log.lammps").read_text().splitlines() if ln.startswith("GRANWALL-RATTLERS")]
    assert lines and f"hottest id {ident} " in lines[0], lines
    time_to_quiet = relax["time"] - stage(folder, "move_wall")["time"]
    assert time_to_quiet < RELAX_TIME["quench"]
    # the rattler came to rest on the pile
    atoms = read_dump(folder / "relax.atoms.dump")
    k = int(np.flatnonzero(atoms["id"] == ident)[0])
    top = np.sort(atoms["z"][atoms["type"] == 1])[-10:]
    speed = math.sqrt(atoms["vx"][k] ** 2 + atoms["vy"][k] ** 2 + atoms["vz"][k] ** 2)
    assert atoms["z"][k] <= top.max() + 1e-9  # among the pile's top grains, no longer above them
    assert 0.5 * scene.particles.mass * speed**2 <= (scene.particles.count + 1) * THRESHOLD  # no rattler
    # its landing rearranges the small pile: slab sigma_zz move by a few % of N m g / (pi R^2)
    # (measured 1.8 to 5.2 % on three packings); 10 % would be more than one grain's landing
    diff = np.abs(sigma_zz(folder, scene) - sigma_zz(runs["report"], scene)).max()
    scale = scene.particles.count * scene.particles.mass / (math.pi * scene.container.radius**2)
    assert diff < 0.1 * scale, (diff, scale)
    report("rattler, quench", quenched=relax["quenched"], time_to_quiescence=time_to_quiet,
           ke_pp=relax["ke_pp"], largest_sigma_zz_change=diff, weight_per_area=scale)


# ---- a failing run explains itself -------------------------------------------------------


def test_a_blow_up_names_stage_step_and_cause_and_keeps_the_checkpoints(walls, tmp_path):
    """The settled pile moves its wall for 1 tau at the paper's dt, then relaxes at dt = 3e-3 tau.
    That dt passes the single-contact velocity-Verlet limit (omega dt = 1.90 < 2), not the
    packing's (~1.9 omega): validation refuses it, so the test writes it into the rendered deck.
    The run must fail in 'relax', at a step past the stage's beginning, naming the blow-up, with
    the move's checkpoints and the failed log kept."""
    packing, _, scene = walls
    bad_dt = 3e-3
    with pytest.raises(ValidationError, match="above the stable limit"):
        scene.model_validate(scene.model_dump() | {"timestep": bad_dt})
    shutil.copytree(packing, tmp_path / packing.name)
    raw = raw_campaign("walls", 200, 25.0, 6.0, settle=40.0, move={"wall_velocity": 0.1, "distance": 0.1}, relax=5.0)
    raw["observe"] = OBSERVE | {"checkpoint_every": 0.25}  # not part of the packing's identity
    camp = campaign.from_dict(raw, source="blow-up")
    (_, folder), = pipeline.prepare_all(camp, tmp_path)
    motion = folder.path
    deck = motion / manifest(motion)["deck"]
    begin = re.compile(r'^(print\s+"GRANWALL-STAGE begin relax .*)$', re.M)
    deck.write_text(begin.sub(rf"\1\ntimestep        {bad_dt}", deck.read_text()))
    outcome = pipeline.run_campaign(camp, tmp_path)
    failed = manifest(motion)
    assert failed["status"] == "failed" and stage(motion, "move_wall")["wall_dz"] == pytest.approx(0.1)
    error = failed["error"]
    assert error["stage"] == "relax", error
    cause = re.search(r"fix-id (speed|overlap)_blowup met on step (\d+) with value (\S+)|Lost atoms", error["reason"])
    assert cause, error["reason"]
    relax_begin = stage(motion, "relax")["begin_step"]
    if cause.group(2):
        assert int(cause.group(2)) > relax_begin
    assert error["step"] >= relax_begin
    message = outcome.failed[motion.name]
    assert "failed in stage 'relax'" in message and error["reason"] in message and f"step {error['step']}" in message
    checkpoints = sorted(motion.glob("checkpoint.*.restart"))
    assert checkpoints and all(p.stat().st_size > 0 for p in checkpoints), "the checkpoints were not kept"
    assert list(motion.glob("log.*.failed")) and (motion / "motion.in").exists()
    report("blow-up", reason=error["reason"], stage=error["stage"], relax_begins=relax_begin,
           checkpoints=" ".join(p.name for p in checkpoints))
