"""Real LAMMPS runs of small scenes through the whole pipeline: fill, settle, move, relax."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from granwall.execute import pipeline
from granwall.model import campaign
from granwall.runfolder import Outdir, RunFolderError
from scenes import run_small, small_campaign

MOVE = {"wall_velocity": 0.1, "distance": 0.3}


def read_atoms(path: Path) -> np.ndarray:
    """Columns id type x y z radius vx vy vz ... of a granwall atoms dump, sorted by id."""
    return np.loadtxt(path, skiprows=9)


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("small")
    camp, outcome = run_small(out, move=MOVE)
    return out, camp, outcome


def manifest(folder) -> dict:
    return json.loads((getattr(folder, "path", folder) / "manifest.json").read_text())


def test_small_fill_settles_or_reports_the_cap(small_run):
    out, camp, outcome = small_run
    assert not outcome.failed, outcome.failed
    packing = manifest(out / camp.runs[0].packing_folder)
    assert packing["status"] == "done"
    settle = next(s for s in packing["stages"] if s["label"] == "settle")
    assert settle["quiescent"] == (settle["ke_pp"] <= 1e-8 or settle["verdict"] == "rattlers")  # or reported
    assert packing["not_quiescent"] == ([] if settle["quiescent"] else ["settle"])
    assert packing["versions"]["lammps"] == 20250722
    fill = next(s for s in packing["stages"] if s["label"] == "fill")
    assert fill["inserted"] == 200


def test_no_atom_is_lost_and_the_base_never_moves(small_run):
    out, camp, _ = small_run
    before = read_atoms(out / camp.runs[0].packing_folder / "settle.atoms.dump")
    after = read_atoms(out / camp.runs[0].folder / "relax.atoms.dump")
    assert (before[:, 1] == 1).sum() == 200 and (after[:, 1] == 1).sum() == 200
    base_before, base_after = before[before[:, 1] == 2], after[after[:, 1] == 2]
    assert len(base_before) > 10
    assert np.abs(base_after[:, 2:5] - base_before[:, 2:5]).max() < 1e-12
    assert np.abs(base_after[:, 6:9]).max() == 0.0


def test_motion_run_records_wall_travel_and_versions(small_run):
    out, camp, _ = small_run
    m = manifest(out / camp.runs[0].folder)
    move = next(s for s in m["stages"] if s["kind"] == "move_wall")
    assert move["wall_dz"] == pytest.approx(0.3)
    assert move["end_step"] - move["begin_step"] == 30_000
    assert m["packing"] == camp.runs[0].packing_folder and m["status"] == "done"
    assert (out / camp.runs[0].folder / "move_wall.series.dat").exists()


def test_rerun_skips_finished_runs(small_run):
    out, camp, _ = small_run
    outcome = pipeline.run_campaign(camp, out)
    assert sorted(outcome.skipped) == sorted([camp.runs[0].packing_folder, camp.runs[0].folder])
    assert not outcome.done and not outcome.failed


def test_a_second_process_cannot_enter_a_locked_outdir(small_run):
    out, camp, _ = small_run
    with Outdir(out).lock():
        with pytest.raises(RunFolderError, match="in use by another granwall process"):
            pipeline.run_campaign(camp, out)


def test_a_failing_run_names_run_stage_and_reason_and_spares_the_others(tmp_path):
    camp = small_campaign(count=60, sweep={"seed": [11, 12]}, settle_time=1.0)
    pairs = pipeline.prepare_all(camp, tmp_path)
    broken = pairs[0][0].file("packing.in")
    text = broken.read_text()
    broken.write_text(text.replace("fix             quiescent", "fix             nonsense all no/such/style\n"
                                   "fix             quiescent", 1))
    outcome = pipeline.run_campaign(camp, tmp_path, jobs=2)
    failed = manifest(pairs[0][0])
    assert failed["status"] == "failed" and failed["error"]["stage"] == "settle"
    assert "no/such/style" in failed["error"]["reason"]
    assert f"run {failed['name']} failed in stage 'settle'" in outcome.failed[pairs[0][0].name]
    assert manifest(pairs[1][0])["status"] == "done"
    assert broken.exists() and list(pairs[0][0].path.glob("log.*.failed"))


def test_mpi_run_through_mpirun_and_plain_lmp(tmp_path):
    """--mpi 2 runs the same deck with `mpirun -np 2 lmp -in packing.in`."""
    camp = small_campaign(count=60, settle_time=1.0)
    outcome = pipeline.run_campaign(camp, tmp_path, mpi=2)
    assert not outcome.failed, outcome.failed
    m = manifest(tmp_path / camp.runs[0].packing_folder)
    assert m["mpi_ranks"] == 2 and m["command"][0].endswith("mpirun") and "-in" in m["command"]
    assert all(s["loop_seconds"] > 0 for s in m["stages"])
    atoms = read_atoms(tmp_path / camp.runs[0].packing_folder / "settle.atoms.dump")
    assert (atoms[:, 1] == 1).sum() == 60


def test_damaged_outputs_are_named_and_left_out(small_run, tmp_path):
    """A truncated profile and a garbage manifest: analyze names both, analyses the rest."""
    import shutil
    import subprocess
    import sys

    import pandas as pd

    out, camp, _ = small_run
    copy = tmp_path / "copy"
    shutil.copytree(out, copy, ignore=shutil.ignore_patterns("analysis"))
    profile = copy / camp.runs[0].folder / "relax.profile.dat"
    profile.write_text(profile.read_text()[: len(profile.read_text()) // 2])
    result = subprocess.run([sys.executable, "-m", "granwall", "analyze", str(copy)], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 1 and "Traceback" not in result.stderr
    assert "relax.profile.dat" in result.stderr and "bytes, the run wrote" in result.stderr
    runs = pd.read_csv(copy / "analysis" / "runs.csv").set_index("run")
    assert pd.isna(runs.loc[camp.runs[0].folder].get("janssen_l", float("nan")))  # missing, not wrong
    assert runs.loc[camp.runs[0].packing_folder, "status"] == "done"

    (copy / camp.runs[0].packing_folder / "manifest.json").write_text("garbage")
    status = subprocess.run([sys.executable, "-m", "granwall", "status", str(copy)], capture_output=True, text=True)
    assert status.returncode == 0 and "damaged" in status.stdout and "manifest.json" in status.stdout


def test_a_gradual_stop_brings_the_wall_to_rest_over_stop_time(small_run):
    """move_wall.stop_time: the wall decelerates uniformly after its 0.5 tau at 0.1 d/tau; LAMMPS'
    own v_wall_dz at the end is v_s (t_s + T/2), and the packing is the one already poured."""
    out, camp, _ = small_run
    slow = small_campaign(move={"wall_velocity": 0.1, "time": 0.5, "stop_time": 1.0})
    outcome = pipeline.run_campaign(slow, out)
    assert not outcome.failed, outcome.failed
    assert slow.runs[0].packing_folder == camp.runs[0].packing_folder
    m = manifest(out / slow.runs[0].folder)
    move = next(s for s in m["stages"] if s["kind"] == "move_wall")
    assert move["wall_dz"] == pytest.approx(0.1 * (0.5 + 1.0 / 2), rel=1e-9)
    assert move["end_step"] - move["begin_step"] == 15_000
    deck = (out / slow.runs[0].folder / m["deck"]).read_text()
    assert "variable        wall_stop_time equal 1\n" in deck


def test_a_layered_pour_lets_each_layer_settle_before_the_next(tmp_path):
    """fill.layers = 3: three pours of 67, 67 and 66 grains; before the second and the third the
    pile's E_k per grain is down to layer_ke (the deck's own GRANWALL-LAYER lines)."""
    layered = campaign.from_dict({
        "name": "layered", "particles": {"count": 200}, "container": {"radius": 3.0}, "timestep": 4e-4,
        "protocol": [{"stage": "fill", "height": 25.0, "thickness": 6.0, "layers": 3, "layer_ke": 1e-4,
                      "layer_max_time": 30.0}, {"stage": "settle", "max_time": 10.0, "check_every": 0.5}],
        "observe": {"thermo_every": 0.5, "profiles": None, "contacts": None, "snapshots": False}})
    outcome = pipeline.run_campaign(layered, tmp_path)
    assert not outcome.failed, outcome.failed
    folder = tmp_path / layered.runs[0].packing_folder
    lines = [ln.split() for ln in (folder / "log.lammps").read_text().splitlines() if ln.startswith("GRANWALL-LAYER")]
    assert [int(ln[5]) for ln in lines] == [67, 134]
    assert all(float(ln[7]) <= 1e-4 for ln in lines)
    fill = next(s for s in manifest(folder)["stages"] if s["label"] == "fill")
    assert fill["inserted"] == 200


def test_analyze_decides_the_papers_claims_on_its_runs(small_run, tmp_path):
    """granwall analyze evaluates every claim on the tables it has just written: claims.md and claims.csv
    in the analysis folder (listed in its index), and one section of report.md after its summary, kept
    single when the analysis is up to date and run again."""
    import re
    import shutil
    import subprocess
    import sys

    import pandas as pd

    out, camp, _ = small_run
    copy = tmp_path / "copy"
    shutil.copytree(out, copy, ignore=shutil.ignore_patterns("analysis"))
    for _ in range(2):
        result = subprocess.run([sys.executable, "-m", "granwall", "analyze", str(copy)], capture_output=True,
                                text=True, timeout=300)
        assert result.returncode == 0, result.stderr
    analysis = copy / "analysis"
    table = pd.read_csv(analysis / "claims.csv")
    assert sorted(set(table["claim"])) == list(range(1, 39))
    assert set(table["verdict"]) <= {"holds", "partly", "differs", "not tested", "not decided"}
    assert (table["verdict"] != "not tested").any()        # the original packing's claims are decided here
    named = " ".join(str(x) for x in table[["value", "context"]].to_numpy().ravel())
    assert set(re.findall(r"([\w.-]+):[0-9a-f]{10}\b", named)) == {"copy"}     # campaign:run of these runs only
    report = (analysis / "report.md").read_text()
    assert report.count("## The paper's claims") == 1 and report.count("<!-- claims:begin -->") == 1
    assert report.index("## The paper's claims") < report.index("## Provenance")
    assert {"claims.md", "claims.csv"} <= set(json.loads((analysis / "index.json").read_text())["files"])
    assert "claims.md" in result.stdout
