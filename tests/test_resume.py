"""kill -9 in the middle of a wall movement, then --resume: the run finishes as if uninterrupted.

A LAMMPS restart of a granular pair style is not exact by itself (the first force evaluation
after read_restart uses full-step velocities). granwall's decks therefore run every stage in
segments that end on checkpoint steps, so the uninterrupted run makes the same fresh force
evaluation at each checkpoint that a resumed run makes: the continuation is bitwise identical.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from granwall.execute import pipeline
from scenes import small_campaign

MOVE = {"wall_velocity": 0.1, "distance": 1.0}


def raw_campaign() -> dict:
    camp = small_campaign(name="resume", count=150, move=MOVE, relax_time=3.0, settle_time=8.0)
    return camp.source


def positions(path: Path) -> np.ndarray:
    data = np.loadtxt(path, skiprows=9)
    return data[np.argsort(data[:, 0])][:, 2:5]


def profile(path: Path) -> np.ndarray:
    rows = [line.split() for line in path.read_text().splitlines()[4:]]
    return np.array([[float(v) for v in r] for r in rows if len(r) == 4])


def wait_for_step(log: Path, step: int, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if log.exists():
            rows = [line.split() for line in log.read_text().splitlines() if line[:1] == " "]
            steps = [int(r[0]) for r in rows if r and r[0].isdigit()]
            if steps and max(steps) >= step and "begin move_wall" in log.read_text():
                return
        time.sleep(0.2)
    raise AssertionError(f"{log} never reached step {step}")


def wait_for_recorded_checkpoint(folder: Path, step: int, timeout: float = 120.0) -> None:
    """Until granwall has recorded a checkpoint at or past ``step`` (on a loaded machine its record
    can lag LAMMPS' writes by a checkpoint or two: a kill before it would leave nothing to resume)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            records = json.loads((folder / "manifest.json").read_text()).get("checkpoints") or {}
        except (FileNotFoundError, json.JSONDecodeError):
            records = {}
        if any(r["step"] >= step for r in records.values()):
            return
        time.sleep(0.05)
    raise AssertionError(f"{folder}: no checkpoint at or past step {step} recorded")


def gone(pid: int, timeout: float = 15.0) -> bool:
    """True once ``pid`` no longer runs (exited, or a zombie nobody reaped)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except FileNotFoundError:
            return True
        if state in ("Z", "X"):
            return True
        time.sleep(0.2)
    return False


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("reference")
    camp = small_campaign(name="resume", count=150, move=MOVE, relax_time=3.0, settle_time=8.0)
    outcome = pipeline.run_campaign(camp, out)
    assert not outcome.failed
    return out, camp


def test_kill_minus_nine_then_resume_matches_the_uninterrupted_run(reference, tmp_path):
    ref, camp = reference
    run = camp.runs[0]
    out = tmp_path / "killed"
    out.mkdir()
    shutil.copytree(ref / run.packing_folder, out / run.packing_folder)  # the shared packing, done
    campaign_file = tmp_path / "resume.yaml"
    campaign_file.write_text(yaml.safe_dump(camp.source))
    argv = [sys.executable, "-m", "granwall", "run", str(campaign_file), "-o", str(out)]
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    folder = out / run.folder
    begin = json.loads((ref / run.folder / "manifest.json").read_text())["stages"][0]["begin_step"]
    wait_for_step(folder / "log.lammps", begin + 40_000)
    wait_for_recorded_checkpoint(folder, begin + 40_000)  # the checkpoint at +40,000 recorded: kill now
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    killed = json.loads((folder / "manifest.json").read_text())
    assert killed["status"] == "running"  # what a crash leaves behind
    assert gone(killed["pid"])  # the LAMMPS child dies with its parent (PR_SET_PDEATHSIG)

    resumed = subprocess.run(argv + ["--resume"], capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    m = json.loads((folder / "manifest.json").read_text())
    assert m["status"] == "done" and m["resumed_from"]["stage"] == "move_wall"
    assert m["resumed_from"]["step"] >= begin + 40_000
    assert [s["label"] for s in m["stages"]] == ["move_wall", "relax"]
    assert m["stages"][0]["begin_step"] == begin and m["stages"][0]["wall_dz"] == pytest.approx(1.0)

    # The continuation is the uninterrupted run, bit for bit.
    drift = np.abs(positions(folder / "move_wall.atoms.dump") - positions(ref / run.folder / "move_wall.atoms.dump"))
    assert drift.max() == 0.0, f"max |dx| at the end of move_wall after resume: {drift.max():.3e} d"
    for label in ("move_wall", "relax"):
        a, b = profile(folder / f"{label}.profile.dat"), profile(ref / run.folder / f"{label}.profile.dat")
        assert np.array_equal(a, b), label  # grains, pair stress and wall force per slab
    final = np.abs(positions(folder / "relax.atoms.dump") - positions(ref / run.folder / "relax.atoms.dump"))
    assert final.max() == 0.0

    # ... and so is its analysis: series, profiles, fits, log columns, zeta, displacements.
    assert_same_analysis(ref, out, tmp_path)
    data = lambda p: [ln for ln in p.read_text().splitlines() if not ln.startswith("#")]  # noqa: E731
    # trimmed back to the checkpoint, then appended (LAMMPS repeats its comment header)
    assert data(folder / "move_wall.series.dat") == data(ref / run.folder / "move_wall.series.dat")


def assert_same_analysis(ref: Path, out: Path, tmp_path: Path) -> None:
    """Every analysis table of the resumed outdir equals the uninterrupted one's."""
    import pandas as pd

    from granwall.report.build import analyze

    a, b = analyze(ref, tmp_path / "ref-analysis"), analyze(out, tmp_path / "out-analysis")
    # provenance.csv says when and how long each run ran: the one table that must differ
    tables = sorted(p.name for p in a.glob("*.csv") if p.name != "provenance.csv")
    assert tables and tables == sorted(p.name for p in b.glob("*.csv") if p.name != "provenance.csv")
    for name in tables:
        if (a / name).read_bytes() != (b / name).read_bytes():  # show where
            pd.testing.assert_frame_equal(pd.read_csv(a / name), pd.read_csv(b / name), check_exact=True, obj=name)
            raise AssertionError(f"{name} differs")
