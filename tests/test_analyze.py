"""granwall.report.build.analyze and the observables on real LAMMPS output.

A session fixture renders and runs a small scene once (300 spheres, R = 3 d: a packing deck,
~25 s of one core, then a motion deck moving the wall at 0.1 d/tau for 5 tau and relaxing,
~10 s), writes the manifests a runner would write, and adds a failed run folder.
"""

import json
import re
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.spatial import cKDTree

from granwall.execute import engine
from granwall.analysis import observables as obs
from granwall.analysis.readers import load_run, read_atoms, read_pairs, read_profile
from granwall.deck.render import render_deck
from granwall.model.budget import profile_estimate
from scenes import write_manifest
from granwall.report.build import analyze
from granwall.analysis.collect import TABLES, Collector
from granwall.analysis.observe import State, coordination
from granwall.model.schema import Scene

SCENE = {
    "particles": {"count": 300}, "container": {"radius": 3.0},
    "protocol": [{"stage": "fill", "height": 40.0, "thickness": 10.0}, {"stage": "settle", "max_time": 20.0},
                 {"stage": "move_wall", "wall_velocity": 0.1, "time": 5.0}, {"stage": "relax", "max_time": 5.0}],
    "observe": {"profiles": {"slab": 1.0, "every": 2.0}},
}
STAGE = re.compile(r"GRANWALL-STAGE (begin|end) (\w+) step (\d+)(.*)")


def stages_from_log(log: Path, dt: float) -> list[dict]:
    """The manifest's stage list, read from the deck's GRANWALL-STAGE lines."""
    out, current, travel = [], {}, 0.0
    for line in log.read_text().splitlines():
        m = STAGE.match(line)
        if not m:
            continue
        if m[1] == "begin":
            current = {"label": m[2], "kind": m[2], "begin_step": int(m[3])}
            continue
        ke = re.search(r"ke_pp (\S+)", m[4])
        ke_pp = float(ke[1]) if ke else None
        dz = re.search(r"wall_dz (\S+)", m[4])
        travel = float(dz[1]) if dz else travel
        current.update(end_step=int(m[3]), time=int(m[3]) * dt, ke_pp=ke_pp, travel=travel,
                       quiescent=None if ke_pp is None else ke_pp <= 1e-8)
        out.append(current)
    return out


def run_deck(folder: Path, scene: Scene, kind: str, packing: str | None) -> None:
    restart = None if kind == "packing" else f"../{packing}/final.restart"
    deck = render_deck(scene, kind, {"name": folder.name, "hash": "test"}, restart=restart)
    folder.mkdir()
    (folder / deck.filename).write_text(deck.text)
    (folder / "params.json").write_text(scene.model_dump_json(indent=1))
    with open(folder / "stdout.txt", "w") as out:
        subprocess.run([engine.lmp_executable(), "-in", deck.filename], cwd=folder, env=engine.subprocess_env(),
                       stdout=out, stderr=subprocess.STDOUT, check=True, timeout=600)
    write_manifest(folder, kind=kind, packing=packing, status="done", deck=deck.filename,
                   stages=stages_from_log(folder / "log.lammps", scene.timestep), timestep=scene.timestep,
                   particles=scene.particles.count, profile_slabs=profile_estimate(scene)[0])



@pytest.fixture(scope="session")
def outdir(tmp_path_factory):
    if shutil.which(engine.lmp_executable()) is None and not Path(engine.lmp_executable()).exists():
        pytest.skip("no LAMMPS executable")
    root = tmp_path_factory.mktemp("campaign")
    scene = Scene.model_validate(SCENE)
    run_deck(root / "packing-test", scene, "packing", None)
    run_deck(root / "motion-up", scene, "motion", "packing-test")
    failed = root / "motion-failed"
    failed.mkdir()
    write_manifest(failed, kind="motion", status="failed", packing="packing-test", deck="motion.in",
                   timestep=1e-4, particles=300)
    (failed / "params.json").write_text(scene.model_dump_json(indent=1))  # a failed run keeps its parameters
    return root


def settled(outdir):
    run = load_run(outdir / "packing-test")
    setup = obs.Setup.from_run(run)
    prof = obs.stress_profile(read_profile(run.file("settle", "profile.dat"))[-1].table, setup)
    return run, setup, prof, obs.pile_height(prof, setup)


def test_real_packing_force_balance_closes(outdir):
    run, setup, prof, z0 = settled(outdir)
    assert setup.weight == 300.0 and 9.0 < z0 < 14.0
    result = obs.closure(prof, setup, z0)
    assert result["closure_windows"] >= 2
    assert result["closure_rms"] < 0.04, result  # measured 0.031 on the lattice base after a 20 tau settle
    loads = obs.loads(prof, setup, run.log.iloc[-1].to_dict())
    # base load (fix freeze) + side wall = weight, within the residual motion of the settle
    assert loads["log_base_load"] + loads["log_wall_fz"] == pytest.approx(300.0, rel=0.03)
    assert loads["wall_fz"] == pytest.approx(loads["log_wall_fz"], abs=1e-3)


def test_real_packing_zeta(outdir):
    run, setup, prof, z0 = settled(outdir)
    atoms, pairs = read_atoms(run.file("settle", "atoms.dump")), read_pairs(run.file("settle", "pairs.dump"))
    zeta = obs.zeta_sets(pairs, atoms, setup, z0)
    bulk, wall = obs.zeta_summary(zeta["bulk"]), obs.zeta_summary(zeta["wall"])
    assert bulk["n"] >= 20 and wall["n"] >= 20
    assert 0.1 < bulk["mean"] < 0.4  # the paper's bulk peak is near 0.2
    assert wall["mean"] > bulk["mean"]
    assert np.all(zeta["bulk"] <= 1.0 + 1e-6) and np.all(zeta["wall"] <= 1.0 + 1e-3)


def run_files(outdir: Path) -> dict:
    return {p: p.stat().st_mtime_ns for p in outdir.rglob("*") if p.is_file() and "analysis" not in p.parts}


def test_real_packing_coordination(outdir):
    """Contacts per grain from the pairs dump equal the overlaps found from the atoms dump's positions alone;
    the bulk coordination of a poured frictional packing lies between the frictional (4) and frictionless (6)
    isostatic values, near 4.5-5.5."""
    run, setup, prof, z0 = settled(outdir)
    atoms, pairs = read_atoms(run.file("settle", "atoms.dump")), read_pairs(run.file("settle", "pairs.dump"))
    pos, radius = atoms[["x", "y", "z"]].to_numpy(), atoms["radius"].to_numpy()
    i, j = np.array(sorted(cKDTree(pos).query_pairs(2 * radius.max()))).T
    touching = np.linalg.norm(pos[i] - pos[j], axis=1) < radius[i] + radius[j]
    mobile = atoms["type"].to_numpy() == 1
    touching &= mobile[i] | mobile[j]  # frozen base grains never push on each other
    geometric = np.bincount(i[touching], minlength=len(atoms)) + np.bincount(j[touching], minlength=len(atoms))
    geometric += (atoms["wall_flag"].to_numpy() > 0).astype(int)
    counts = coordination.contact_counts(atoms, pairs)
    assert np.array_equal(counts[mobile], geometric[mobile])
    c = Collector()
    coordination.Coordination().per_state(State(run.name, "settle", setup, z0, atoms, pairs, prof), c)
    summary = c.frames()["coordination_summary"].set_index("region")
    assert summary.loc["bulk", "grains"] >= 20 and summary.loc["wall", "grains"] >= 20
    assert 4.0 < summary.loc["bulk", "coordination"] < 6.0, summary
    assert summary.loc["bulk", "rattler_fraction"] < 0.2


def test_analyze_writes_tables_figures_report(outdir):
    before = run_files(outdir)
    t0 = time.monotonic()
    folder = analyze(outdir, force=True, pdf=True)
    first = time.monotonic() - t0
    assert folder == outdir / "analysis"
    for name in TABLES:
        assert (folder / f"{name}.csv").exists() and (folder / f"{name}.parquet").exists()
    for stem in ["fig01_snapshot_motion-up", "fig02_profiles_motion-up", "fig04_final_profiles", "fig06_kappa",
                 "fig08_dz_motion-up", "fig10_zeta_motion-up", "fig10_zeta_packing-test", "balance_packing-test",
                 "series_heights"]:
        assert (folder / f"{stem}.png").exists() and (folder / f"{stem}.pdf").exists(), stem
    states = lambda t: set(map(tuple, pd.read_csv(folder / f"{t}.csv")[["run", "label"]].to_numpy()))  # noqa: E731
    assert states("coordination") == states("coordination_summary") == states("zeta_summary")  # every state
    assert len(states("coordination")) >= 3
    runs = pd.read_csv(folder / "runs.csv").set_index("run")
    assert runs.loc["motion-failed", "status"] == "failed" and pd.isna(runs.loc["motion-failed", "stage"])
    assert runs.loc["motion-up", "wall_velocity"] == 0.1 and runs.loc["motion-up", "stage"] == "relax"
    assert pd.isna(runs.loc["packing-test", "wall_velocity"])
    assert runs.loc["packing-test", "closure_rms"] < 0.04
    series = pd.read_parquet(folder / "heights.parquet").query("source == 'series'")
    # 5 tau of movement, a profile every 2 tau: the averages at 2 and 4 tau
    assert len(series) >= 2 and np.allclose(series["travel"], 0.1 * series["time_since_move"])
    dz = pd.read_csv(folder / "dz_stats.csv")
    assert list(dz["interval"]) == ["packing-test:settle -> move_wall", "move_wall -> relax"]
    html = (folder / "report.html").read_text()
    assert "data:image/png;base64," in html and "motion-up" in html
    assert "fig04_final_profiles.png" in (folder / "report.md").read_text()
    assert not list(folder.glob(".staging*"))
    assert run_files(outdir) == before  # run data untouched, nothing new in run folders
    t0 = time.monotonic()
    analyze(outdir, pdf=True)  # unchanged inputs: nothing to redo
    assert time.monotonic() - t0 < max(2.0, first / 3)
    assert run_files(outdir) == before


def test_analyze_other_folder_and_stale_files(outdir, tmp_path):
    out = tmp_path / "elsewhere"
    out.mkdir()
    (out / "index.json").write_text(json.dumps({"files": ["old_figure.png"]}))
    (out / "old_figure.png").write_bytes(b"stale")
    (out / "keep.txt").write_text("not ours")
    assert analyze(outdir, out, jobs=2) == out  # figures drawn by 2 forked processes
    assert not (out / "old_figure.png").exists() and (out / "keep.txt").exists()
    assert (out / "report.md").exists()
    assert list(out.glob("*.png")) and not list(out.glob("*.pdf"))  # PDFs only with pdf=True (--pdf)
