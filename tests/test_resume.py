"""kill -9 in the middle of a wall movement, then --resume: the run finishes as if uninterrupted.

Granular pair styles do not restart bitwise exactly in LAMMPS (the first force evaluation
after read_restart uses full-step velocities), so the test measures how far the resumed run's
final positions are from the uninterrupted run's and asserts the physics is unchanged: the
same stages, the same wall travel, sigma_zz profiles equal to a small tolerance.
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

from granwall import pipeline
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
    wait_for_step(folder / "log.lammps", begin + 60_000)  # past the checkpoints at +20,000 and +40,000
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    time.sleep(1.0)  # the LAMMPS child dies with its parent (PR_SET_PDEATHSIG)
    killed = json.loads((folder / "manifest.json").read_text())
    assert killed["status"] == "running"  # what a crash leaves behind
    assert subprocess.run(["kill", "-0", str(killed["pid"])], capture_output=True).returncode != 0

    resumed = subprocess.run(argv + ["--resume"], capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    m = json.loads((folder / "manifest.json").read_text())
    assert m["status"] == "done" and m["resumed_from"]["stage"] == "move_wall"
    assert m["resumed_from"]["step"] >= begin + 40_000
    assert [s["label"] for s in m["stages"]] == ["move_wall", "relax"]
    assert m["stages"][0]["begin_step"] == begin and m["stages"][0]["wall_dz"] == pytest.approx(1.0)

    # How far the continuation is from the uninterrupted run, and the physics it leaves unchanged.
    drift = np.abs(positions(folder / "move_wall.atoms.dump") - positions(ref / run.folder / "move_wall.atoms.dump"))
    print(f"max |dx| at the end of move_wall after resume: {drift.max():.3e} d")
    assert drift.max() < 0.05
    a, b = profile(folder / "move_wall.profile.dat"), profile(ref / run.folder / "move_wall.profile.dat")
    weight = 150.0
    assert np.array_equal(a[:, 1], b[:, 1]) or np.abs(a[:, 1] - b[:, 1]).sum() <= 4  # grains per slab
    assert np.abs(a[:, 2] - b[:, 2]).max() < 0.05 * weight  # slab pair stress x volume (mg d)
