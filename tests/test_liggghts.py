"""LIGGGHTS as granwall's second engine: contact physics and a small fill on the real binary.

Every deck here runs through the ``liggghts`` executable (Debian's 3.8.0; CI installs it with
.ci/liggghts-install.sh) with the contact tables, pair style and wall fixes exactly as
``granwall.deck.liggghts`` renders them for the paper's ``Contact()`` (Hookean, kn = 2e5 mg/d,
kt = 2/7 kn, gamma_n = 50 /tau, gamma_t = 0, mu = mu_wall = 0.5; dt = 1e-4 tau). The tests are
skipped, saying why, only when no usable LIGGGHTS is installed.

What they prove, the same facts tests/test_contact_physics.py proves for LAMMPS:

1. A sphere pushed onto the zcylinder side wall (R = 2.5 d) by 10 mg, held along y and z and
   unable to roll (fix nve), feels Fn = 10 mg and |Ft|/Fn = mu_wall within 1 % once the wall
   slides along z at +-0.01 d/tau, Ft along the wall's motion; the same on the floor plane
   sliding along x (``shear x``).
2. Two spheres meeting head-on at 1 d/tau separate at e = 0.88 +- 0.01, within 0.005 of
   ``physics.hooke_times`` (m_eff = m/2), and stay in contact t_c = pi / sqrt(2 kn/m - gamma_n^2/4)
   within 2 %; a sphere on the floor plane obeys the same law with m_eff = m. So LIGGGHTS'
   hooke/stiffness damping (absolute_damping off) is m_eff gamma_n v_n, as in the paper.
3. granwall's rendered LIGGGHTS packing deck (tests further down) pours a small pile with no
   lost atoms over a base that does not move.
"""

from __future__ import annotations

import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from granwall.deck import liggghts as lig
from granwall.execute import liggghts_engine
from granwall.model import physics
from granwall.model.schema import GRAIN_DENSITY, Contact

AVAILABLE, WHY = liggghts_engine.available()
pytestmark = pytest.mark.skipif(not AVAILABLE, reason=f"LIGGGHTS not usable here: {WHY}")

CONTACT = Contact()
TIMESTEP = 1e-4
WALL_SPEED = 0.01
TRANSIENT, SETTLED = 0.1, 0.3  # tau: as in tests/test_contact_physics.py


def preamble(contact: Contact, half: float, zlo: float, zhi: float) -> str:
    """An empty box with granwall's LIGGGHTS system settings, contact tables and pair style."""
    tables = "\n".join(lig.material_commands(contact))
    return f"""
units           lj
atom_style      granular
atom_modify     map array
dimension       3
boundary        f f f
newton          off
communicate     single vel yes
region          box block {-half} {half} {-half} {half} {zlo} {zhi} units box
create_box      {lig.N_TYPES} box
neighbor        0.2 bin
neigh_modify    delay 0
{tables}
pair_style      {lig.pair_style(contact)}
pair_coeff      * *
timestep        {TIMESTEP}
"""


def sphere(ident: int, position, velocity=(0.0, 0.0, 0.0)) -> str:
    return (f"create_atoms    1 single {position[0]} {position[1]} {position[2]} units box\n"
            f"set             atom {ident} diameter 1.0 density {GRAIN_DENSITY!r}\n"
            f"group           s{ident} id {ident}\n"
            f"velocity        s{ident} set {velocity[0]} {velocity[1]} {velocity[2]} units box\n")


def run_deck(tmp: Path, name: str, text: str) -> np.ndarray:
    """Run ``text`` with liggghts in ``tmp``; the thermo rows of its last run as an array."""
    deck = tmp / f"{name}.in"
    deck.write_text(text)
    exe = liggghts_engine.executable()
    proc = subprocess.run([exe, "-in", deck.name, "-log", f"{name}.log", "-screen", "/dev/null"], cwd=tmp,
                          env=liggghts_engine.subprocess_env(), capture_output=True, text=True, timeout=120,
                          stdin=subprocess.DEVNULL)
    log = (tmp / f"{name}.log").read_text(errors="replace")
    assert proc.returncode == 0 and "ERROR" not in log, f"liggghts failed: {log[-2000:]}{proc.stderr[-500:]}"
    return thermo_rows(log)


def thermo_rows(log: str) -> np.ndarray:
    blocks, rows, inside = [], [], False
    for line in log.splitlines():
        if re.match(r"^\s*Step\s", line):
            inside, rows = True, []
        elif line.startswith("Loop time"):
            inside = False
            blocks.append(rows)
        elif inside:
            rows.append([float(w) for w in line.split()])
    return np.array(blocks[-1])


def slide(tmp: Path, name: str, contact: Contact, primitive: str, shear: tuple[str, float], start, push: str,
          hold: str, normal: str, tangential: str) -> dict:
    """One sphere held (fix setforce after the wall fix; fix nve: no rotation) against a sliding
    wall; Fn and Ft from the wall's stored force, sampled every 50 steps over 0.5 tau."""
    text = preamble(contact, 3.5, -3, 3) + sphere(1, start) + f"""
fix             integrate all nve
{push}
{lig.wall_fix("side_wall", "all", contact, primitive, shear)}
fix             hold all setforce {hold}
variable        fn equal {normal}
variable        ft equal {tangential}
variable        wx equal omegax[1]+omegay[1]+omegaz[1]
thermo_style    custom step time v_fn v_ft v_wx
thermo_modify   norm no
thermo          50
run             5000
"""
    a = run_deck(tmp, name, text)
    return {"time": a[:, 1], "fn": a[:, 2], "ft": a[:, 3], "omega": np.abs(a[:, 4]).max()}


def check_slide(s: dict, velocity: float, label: str) -> None:
    assert s["omega"] == 0.0, f"{label}: the held sphere rotated"
    fn = s["fn"][s["time"] > SETTLED]
    assert np.allclose(fn, 10.0, rtol=0.01), f"{label}: Fn spans {fn.min():.4f} ... {fn.max():.4f}, expected 10 mg"
    late = s["time"] > TRANSIENT
    assert np.all(s["fn"][late] > 0), f"{label}: the sphere lost contact with the wall"
    ratio = np.abs(s["ft"][late] / s["fn"][late])
    assert np.all(np.abs(ratio / CONTACT.mu_wall - 1) < 0.01), (
        f"{label}: |Ft|/Fn after {TRANSIENT} tau spans {ratio.min():.5f} ... {ratio.max():.5f}, "
        f"expected mu_wall = {CONTACT.mu_wall} within 1 %")
    assert np.all(np.sign(s["ft"][late]) == np.sign(velocity)), f"{label}: friction not along the wall's motion"


# ---- 1. sliding walls: Ft = mu_wall Fn -----------------------------------------------------


@pytest.mark.parametrize("velocity", [WALL_SPEED, -WALL_SPEED], ids=["up", "down"])
def test_side_wall_holds_mu_wall(tmp_path, velocity):
    radius = 2.5
    s = slide(tmp_path, "side", CONTACT, f"zcylinder {radius} 0. 0.", ("z", velocity), (radius - 0.5, 0, 0),
              "fix             push all addforce 10 0 0", "NULL 0 0",
              "-f_force_side_wall[1][1]", "f_force_side_wall[1][3]")
    check_slide(s, velocity, f"zcylinder side wall at {velocity} d/tau")


@pytest.mark.parametrize("velocity", [WALL_SPEED, -WALL_SPEED], ids=["plus_x", "minus_x"])
def test_sliding_plane_holds_mu_wall(tmp_path, velocity):
    s = slide(tmp_path, "plane", CONTACT, "zplane 0.0", ("x", velocity), (0, 0, 0.5),
              "fix             gravity all gravity 1.0 vector 0 0 -1\nfix             load all addforce 0 0 -9",
              "0 0 NULL", "f_force_side_wall[1][3]", "f_force_side_wall[1][1]")
    check_slide(s, velocity, f"zplane sliding at {velocity} d/tau")


def test_frictionless_wall_has_no_tangential_force(tmp_path):
    smooth = Contact(mu_wall=0.0)
    s = slide(tmp_path, "smooth", smooth, "zcylinder 2.5 0. 0.", ("z", WALL_SPEED), (2.0, 0, 0),
              "fix             push all addforce 10 0 0", "NULL 0 0",
              "-f_force_side_wall[1][1]", "f_force_side_wall[1][3]")
    assert np.allclose(s["fn"][s["time"] > SETTLED], 10.0, rtol=0.01)
    assert np.abs(s["ft"]).max() < 1e-9, f"wall friction {np.abs(s['ft']).max():.3g} mg with mu_wall = 0"


# ---- 2. restitution and contact time -------------------------------------------------------

GAPS = [0.0123, 0.01025, 0.01075]


def overlap_crossings(overlap: np.ndarray) -> tuple[int, float]:
    inside = np.flatnonzero(overlap > 0)
    assert inside.size, "the spheres never touched"
    first, last = inside[0], inside[-1]
    assert np.all(overlap[first:last + 1] > 0) and 0 < first and last < overlap.size - 1, "not a single bounce"
    t_in = first - overlap[first] / (overlap[first] - overlap[first - 1])
    t_out = last + overlap[last] / (overlap[last] - overlap[last + 1])
    return int(inside.size), float((t_out - t_in) * TIMESTEP)


def check_collision(overlap: np.ndarray, restitution: float, times: physics.ContactTimes, label: str) -> None:
    n_steps, duration = overlap_crossings(overlap)
    assert abs(restitution - times.restitution) < 0.005, (
        f"{label}: restitution {restitution:.5f}, physics.hooke_times gives {times.restitution:.5f}")
    assert abs(n_steps * TIMESTEP / times.contact_time - 1) < 0.02, (
        f"{label}: {n_steps} steps in contact, t_c = {times.contact_time:.5g} tau")
    assert abs(duration / times.contact_time - 1) < 0.02, (
        f"{label}: contact lasted {duration:.5g} tau, t_c = {times.contact_time:.5g} tau")


COLLISION_THERMO = """
thermo_style    custom step v_a v_b v_c
thermo_modify   norm no format float %.15g
thermo          1
run             300
"""


@pytest.mark.parametrize("gap", GAPS)
def test_head_on_pair_collision(tmp_path, gap):
    h = (1.0 + gap) / 2
    text = preamble(CONTACT, 3, -3, 3) + sphere(1, (-h, 0, 0), (0.5, 0, 0)) + sphere(2, (h, 0, 0), (-0.5, 0, 0)) + """
fix             integrate all nve/sphere
variable        a equal x[2]-x[1]
variable        b equal vx[2]-vx[1]
variable        c equal y[2]-y[1]
""" + COLLISION_THERMO
    a = run_deck(tmp_path, "pair", text)
    overlap, separation = 1.0 - a[1:, 1], a[-1, 2]
    formula = math.pi / math.sqrt(2 * CONTACT.kn / 1.0 - CONTACT.gamma_n**2 / 4)
    times = physics.hooke_times(CONTACT.kn, CONTACT.gamma_n, 0.5, "particle-particle")
    assert math.isclose(times.contact_time, formula, rel_tol=1e-12)
    assert abs(separation - 0.88) <= 0.01, f"pair restitution {separation:.5f}, paper 0.88"
    check_collision(overlap, separation, times, "pair")


@pytest.mark.parametrize("gap", [g / 2 for g in GAPS])
def test_bounce_on_flat_wall(tmp_path, gap):
    text = preamble(CONTACT, 3, -1, 3) + sphere(1, (0, 0, 0.5 + gap), (0, 0, -1.0)) + f"""
fix             integrate all nve/sphere
{lig.wall_fix("floor", "all", CONTACT, "zplane 0.0")}
variable        a equal z[1]
variable        b equal vz[1]
variable        c equal x[1]
""" + COLLISION_THERMO
    a = run_deck(tmp_path, "bounce", text)
    overlap, rebound = 0.5 - a[1:, 1], a[-1, 2]
    times = physics.hooke_times(CONTACT.kn, CONTACT.gamma_n, 1.0, "particle-wall")
    check_collision(overlap, rebound, times, "floor")


# ---- 3. granwall's own LIGGGHTS packing deck: a small fill ----------------------------------

SMALL = dict(engine="liggghts", particles={"count": 100}, container={"radius": 3.0},
             protocol=[{"stage": "fill", "height": 20.0, "thickness": 6.0, "volume_fraction": 0.3},
                       {"stage": "settle", "ke_threshold": 1e-8, "max_time": 40.0},
                       {"stage": "move_wall", "wall_velocity": 0.1, "distance": 0.3},
                       {"stage": "relax", "ke_threshold": 1e-8, "max_time": 2.0}],
             observe={"thermo_every": 0.5, "profiles": {"slab": 1.0, "every": 1.0},
                      "contacts": {"at": ["settle", "move_wall"]}, "snapshots": True, "checkpoint_every": 5.0})


@pytest.fixture(scope="module")
def small_fill(tmp_path_factory):
    """granwall's rendered LIGGGHTS packing deck for 100 grains in R = 3 d, run by liggghts."""
    from granwall.deck import render
    from granwall.execute import monitor
    from granwall.model.schema import Scene

    scene = Scene.model_validate(SMALL)
    deck = render.render_deck(scene, "packing", {"name": "small", "hash": "0"})
    folder = tmp_path_factory.mktemp("liggghts_fill")
    (folder / deck.filename).write_text(deck.text)
    proc = subprocess.run([liggghts_engine.executable(), "-in", deck.filename, "-log", "log.lammps", "-screen",
                           "/dev/null"], cwd=folder, env=liggghts_engine.subprocess_env(), capture_output=True,
                          text=True, timeout=300, stdin=subprocess.DEVNULL)
    state = monitor.parse_log(folder / "log.lammps")
    assert proc.returncode == 0 and state.done and not state.error, (
        f"the LIGGGHTS packing deck failed: {state.error} {proc.stderr[-500:]}")
    return scene, render.geometry(scene), folder, state


def test_small_fill_loses_no_grain_and_keeps_the_base_frozen(small_fill):
    from granwall.analysis.readers import read_atoms

    scene, geo, folder, state = small_fill
    fill = next(s for s in state.stages if s.kind == "fill")
    assert fill.end["inserted"] == scene.particles.count, f"inserted {fill.end['inserted']} of 100"
    atoms = read_atoms(folder / "settle.atoms.dump")
    mobile, base = atoms[atoms["type"] == 1], atoms[atoms["type"] == 2]
    assert len(mobile) == scene.particles.count, f"{len(mobile)} mobile grains left of {scene.particles.count}"
    expected = np.array(geo["base_positions"])
    assert len(base) == len(expected)
    assert np.abs(base[["x", "y", "z"]].to_numpy() - expected).max() < 1e-6, "a base grain moved"
    assert np.abs(base[["vx", "vy", "vz"]].to_numpy()).max() == 0.0
    r = np.hypot(mobile["x"], mobile["y"])
    assert (r + 0.5 - scene.container.radius).max() < 0.01, "a grain is outside the side wall"
    assert mobile["z"].min() > scene.base.thickness - 0.5, "a grain fell below the top of the base"
    settle = next(s for s in state.stages if s.kind == "settle")
    assert settle.end["floor_contacts"] == 0 and settle.end["under_base"] == 0


def test_small_fill_settles_and_balances_its_weight(small_fill):
    """Quiescent (E_k <= 1e-8 mgd per grain) and the weight N m g carried by the base and the
    side wall (its vertical force from the slab profile) to 1 %: Newton's third law holds
    between LIGGGHTS' frozen grains, walls and the profile's wall column."""
    from granwall.analysis.readers import read_profile

    scene, geo, folder, state = small_fill
    settle = next(s for s in state.stages if s.kind == "settle")
    assert settle.end["verdict"] == "quiescent", f"settle ended {settle.end['verdict']}, ke_pp {settle.end['ke_pp']}"
    profile = read_profile(folder / "settle.profile.dat")[-1].table
    assert profile["count"].sum() == scene.particles.count + len(geo["base_positions"])
    weight = scene.particles.count * scene.particles.mass
    carried = settle.end["base_load"] + settle.end["floor_load"] + profile["wall_fz"].sum()
    assert abs(carried / weight - 1) < 0.01, f"base + floor + wall carry {carried:.3f} mg of {weight} mg"
    assert profile["szz"].sum() < 0, "the pile is not in compression"


# ---- 4. an older LAMMPS as a cluster's "own LAMMPS" (granwall --lmp): which walls hold ----------

#: LAMMPS executables to check: granwall's pinned wheel and Debian's lammps package (29 Sep 2021).
EXECUTABLES = {"pinned": None, "debian-2021": "/usr/bin/lmp"}


def lammps_executable(which: str) -> str | None:
    from granwall.execute import engine

    exe = EXECUTABLES[which] or engine.lmp_executable()
    return exe if Path(exe).exists() else None


def lammps_release(exe: str) -> str:
    from granwall.execute import engine

    return engine.executable_info(exe)["version"]


def lammps_slide(tmp: Path, exe: str, wall: str, backend: str, velocity: float) -> dict:
    """The LAMMPS twin of ``slide``: one held sphere pushed by 10 mg onto a sliding side wall
    (R = 2.5 d), as tests/lammps_cases.py builds it, but as a deck run by the executable."""
    from granwall.deck import styles
    from granwall.execute import engine

    if backend == "zcylinder":
        side = f"fix side_wall all wall/gran {wall} zcylinder 2.5 shear z {velocity} contacts"
    else:
        side = (f"variable wall_dz equal {velocity}*time\n"
                "region side_wall cylinder z 0.0 0.0 2.5 -10 10 side in open 1 open 2 units box move NULL NULL v_wall_dz\n"
                f"fix side_wall all wall/gran/region {wall} region side_wall contacts")
    text = f"""
units           lj
atom_style      sphere
boundary        f f f
newton          off
comm_modify     vel yes
region          box block -3.5 3.5 -3.5 3.5 -3 3 units box
create_box      1 box
pair_style      {styles.pair_style(CONTACT)}
pair_coeff      * *
neighbor        0.2 bin
neigh_modify    delay 0 every 1 check yes
timestep        {TIMESTEP}
create_atoms    1 single 2.0 0 0 units box
set             atom 1 diameter 1.0 density {GRAIN_DENSITY!r}
fix             integrate all nve
fix             push all addforce 10 0 0
{side}
fix             hold all setforce NULL 0 0
compute         wall_force all reduce sum f_side_wall[2] f_side_wall[4]
compute         spin all erotate/sphere
variable        fn equal -c_wall_force[1]
variable        ft equal c_wall_force[2]
variable        wx equal c_spin
thermo_style    custom step time v_fn v_ft v_wx
thermo_modify   norm no
thermo          50
run             5000
"""
    (tmp / "wall.in").write_text(text)
    proc = subprocess.run([exe, "-in", "wall.in", "-log", "wall.log", "-screen", "none"], cwd=tmp,
                          env=engine.subprocess_env(), capture_output=True, text=True, timeout=120,
                          stdin=subprocess.DEVNULL)
    log = (tmp / "wall.log").read_text(errors="replace")
    assert proc.returncode == 0 and "ERROR" not in log, f"{exe} failed: {log[-1500:]}"
    a = thermo_rows(log)
    return {"time": a[:, 1], "fn": a[:, 2], "ft": a[:, 3], "omega": np.abs(a[:, 4]).max()}


def holds_mu_wall(s: dict) -> bool:
    late = s["time"] > TRANSIENT
    if not np.all(s["fn"][late] > 0):
        return False
    return bool(np.all(np.abs(np.abs(s["ft"][late] / s["fn"][late]) / CONTACT.mu_wall - 1) < 0.01))


#: Which wall models hold Ft = mu_w Fn (to 1 %, up and down) on each release: measured by the
#: test below, which fails when a release behaves otherwise (docs/engines.md has the numbers).
WALL_HOLDS = {
    ("pinned", "classic", "zcylinder"): False, ("pinned", "classic", "region"): False,
    ("pinned", "granular", "zcylinder"): True, ("pinned", "granular", "region"): True,
    ("debian-2021", "classic", "zcylinder"): True, ("debian-2021", "classic", "region"): True,
    ("debian-2021", "granular", "zcylinder"): True, ("debian-2021", "granular", "region"): True,
}
CLASSIC_WALL = "hooke/history 2e5 NULL 50 0 0.5 0"


@pytest.mark.parametrize("which", list(EXECUTABLES))
@pytest.mark.parametrize("model", ["classic", "granular"])
@pytest.mark.parametrize("backend", ["zcylinder", "region"])
def test_which_lammps_walls_hold_mu_wall(tmp_path, which, model, backend):
    from granwall.deck import styles

    exe = lammps_executable(which)
    if exe is None:
        pytest.skip(f"no {which} LAMMPS executable here ({EXECUTABLES[which]}; .ci/liggghts-install.sh installs it)")
    wall = CLASSIC_WALL if model == "classic" else styles.wall_model(CONTACT)
    held = []
    for velocity in (WALL_SPEED, -WALL_SPEED):
        s = lammps_slide(tmp_path, exe, wall, backend, velocity)
        assert s["omega"] == 0.0
        held.append(holds_mu_wall(s))
    expected = WALL_HOLDS[(which, model, backend)]
    assert all(held) == expected, (
        f"{which} LAMMPS ({lammps_release(exe)}, {exe}): the {model} wall on {backend} "
        f"{'now holds' if all(held) else 'no longer holds'} Ft = mu_w Fn (up, down: {held}); update WALL_HOLDS "
        "and docs/engines.md")


@pytest.mark.parametrize("which", list(EXECUTABLES))
def test_older_lammps_refuses_commands_of_granwall_decks(tmp_path, which):
    """granwall's LAMMPS packing deck parsed by each executable (-skiprun): the pinned release
    takes every command; Debian's 29 Sep 2021 refuses three, so `--lmp` pointing at it must be
    refused before a run (liggghts_engine.refused_commands names them)."""
    from granwall.deck import render
    from granwall.execute import engine
    from granwall.model.schema import Scene

    exe = lammps_executable(which)
    if exe is None:
        pytest.skip(f"no {which} LAMMPS executable here")
    scene = Scene.model_validate({k: v for k, v in SMALL.items() if k != "engine"})
    deck = render.render_deck(scene, "packing", {"name": "small", "hash": "0"})
    (tmp_path / deck.filename).write_text(deck.text)
    refused = liggghts_engine.refused_commands(exe, tmp_path / deck.filename, env=engine.subprocess_env())
    words = " | ".join(f"{c} -> {e}" for c, e in refused)
    if which == "pinned":
        assert refused == [], f"the pinned LAMMPS refuses: {words}"
    else:
        for needed in ("extract_setting", "inputs local", "colname"):
            assert any(needed in c or needed in e for c, e in refused), f"expected {needed!r} refused: {words}"


@pytest.mark.parametrize("which", sorted(EXECUTABLES))
def test_a_runs_versions_name_the_lammps_executable_that_ran_it(which):
    """--lmp pointing at another LAMMPS: the manifest (and the report's provenance) records that
    executable's own release and packages, not the wheel's."""
    from granwall.execute import engine
    from granwall.execute.engines.lammps import Lammps

    exe = lammps_executable(which)
    if exe is None:
        pytest.skip(f"no {which} LAMMPS executable here")
    versions = Lammps().versions(EXECUTABLES[which] and exe)
    if which == "pinned":
        assert versions["lammps"] == engine.info()["version"] and versions["lammps_executable"] == "python module"
    else:
        assert versions["lammps"].startswith("29 Sep 2021") and "GRANULAR" in versions["lammps_packages"], versions
        assert versions["lammps_executable"] == exe


def test_moving_wall_lifts_load_off_the_base(small_fill):
    """The motion deck from the small fill's restart: the zcylinder wall sliding up at 0.1 d/tau
    drags the grains it touches upward (the end-of-movement sample is taken before the wall is
    stopped and its fix re-created), so the base carries less than after settling."""
    from granwall.analysis.readers import read_atoms
    from granwall.deck import render
    from granwall.execute import monitor

    scene, geo, folder, state = small_fill
    deck = render.render_deck(scene, "motion", {"name": "small-motion", "hash": "0"}, restart="final.restart")
    assert "primitive type 3 zcylinder 3 0. 0. shear z 0.1" in deck.text
    (folder / deck.filename).write_text(deck.text)
    proc = subprocess.run([liggghts_engine.executable(), "-in", deck.filename, "-log", "motion.log", "-screen",
                           "/dev/null"], cwd=folder, env=liggghts_engine.subprocess_env(), capture_output=True,
                          text=True, timeout=300, stdin=subprocess.DEVNULL)
    motion = monitor.parse_log(folder / "motion.log")
    assert proc.returncode == 0 and motion.done and not motion.error, f"motion deck failed: {motion.error}"
    settled = next(s for s in state.stages if s.kind == "settle").end["base_load"]
    moved = next(s for s in motion.stages if s.kind == "move_wall").end["base_load"]
    assert moved < 0.8 * settled, f"base load {moved:.1f} mg at the end of the movement, {settled:.1f} mg settled"
    atoms = read_atoms(folder / "move_wall.atoms.dump")
    touching = atoms[atoms["wall_flag"] > 0]
    up = (touching["wall_fz"] > 0).mean()
    assert len(touching) > 10 and touching["wall_fz"].sum() > 0.1 * scene.particles.count and up > 0.6, (
        f"{len(touching)} wall contacts carry {touching['wall_fz'].sum():.1f} mg upward, {up:.0%} of them pull up")
    assert (folder / "move_wall.series.dat").exists() and (folder / "move_wall.pairs.dump").exists()
