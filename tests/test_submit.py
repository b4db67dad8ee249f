"""Batch submission: job scripts, dependencies, and a tiny campaign through a real local Slurm."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml


CAMPAIGN = {
    "name": "tiny",
    "particles": {"count": 60},
    "container": {"radius": 2.5},
    "protocol": [{"stage": "fill", "height": 20.0, "thickness": 5.0},
                 {"stage": "settle", "max_time": 2.0},
                 {"stage": "move_wall", "wall_velocity": 0.1, "distance": 0.1},
                 {"stage": "relax", "max_time": 1.0}],
    "observe": {"profiles": {"slab": 1.0, "every": 0.5}, "checkpoint_every": 1.0},
    "sweep": {"axes": {"protocol.move_wall.wall_velocity": [0.1, -0.1]}},
}


def granwall(*args, env=None, check=True, cwd=None) -> subprocess.CompletedProcess:
    proc = subprocess.run([sys.executable, "-m", "granwall", *map(str, args)], capture_output=True, text=True,
                          env=env, cwd=cwd)
    assert not check or proc.returncode == 0, f"granwall {' '.join(map(str, args))}: rc {proc.returncode}\n{proc.stderr}"
    return proc


@pytest.fixture
def campaign_file(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(CAMPAIGN))
    return path


def test_dry_run_prints_scripts_with_dependencies_and_writes_nothing(campaign_file, tmp_path):
    out = tmp_path / "out"
    proc = granwall("submit", campaign_file, "-o", out, "--scheduler", "slurm", "--dry-run", "--tasks", "2",
                    "--launcher", "srun", "--partition", "debug")
    text = proc.stdout
    assert text.count("#!/bin/bash") == 3  # one packing job, two motion jobs
    assert text.count("--dependency=afterok:<id:tiny.packing-") == 2
    assert "#SBATCH --partition=debug" in text and "--launcher srun" in text and "--mpi 2" in text
    assert not out.exists()


def wait_done(out: Path, folders: list[str], timeout: float = 240.0) -> dict[str, dict]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        manifests = {f: json.loads((out / f / "manifest.json").read_text()) for f in folders}
        states = {m["status"] for m in manifests.values()}
        if states <= {"done", "failed"}:
            return manifests
        time.sleep(1.0)
    raise AssertionError(f"jobs not finished after {timeout} s: {states}")


@pytest.mark.slurm
def test_campaign_through_a_real_slurm(slurm, campaign_file, tmp_path):
    out = tmp_path / "out"
    proc = granwall("submit", campaign_file, "-o", out, "--scheduler", "slurm", "--walltime", "00:10:00",
                    "--partition", slurm.partition, env=slurm.env)
    assert proc.stderr.count("submitted") == 3, proc.stderr
    folders = sorted(p.parent.name for p in out.glob("*/manifest.json"))
    jobs = {f: json.loads((out / f / "job.json").read_text()) for f in folders}
    packing = next(f for f in folders if f.startswith("packing-"))
    assert all(jobs[f]["after"] == [f"tiny.{packing}"] for f in folders if f != packing)
    manifests = wait_done(out, folders)
    assert {m["status"] for m in manifests.values()} == {"done"}, {f: m.get("error") for f, m in manifests.items()}
    for folder, m in manifests.items():
        assert m["batch_job"] == {"scheduler": "slurm", "job_id": jobs[folder]["job_id"]}
    motions = [m for f, m in manifests.items() if f != packing]
    assert all(m["started"] >= manifests[packing]["finished"] for m in motions)  # after the packing job
    for m in motions:
        move = next(s for s in m["stages"] if s["kind"] == "move_wall")
        assert move["wall_dz"] == pytest.approx(0.1 * (1 if m["overrides"]["protocol.move_wall.wall_velocity"] > 0 else -1))
        atoms = (out / next(f for f in folders if manifests[f] is m) / "relax.atoms.dump").read_text().splitlines()
        assert sum(1 for line in atoms[9:] if line.split()[1] == "1") == 60
    table = granwall("status", out, env=slurm.env).stdout
    assert "done" in table and "slurm job" in table, table


def test_resources_from_a_profile_with_command_line_overrides(campaign_file, tmp_path):
    lmp = tmp_path / "opt" / "lammps" / "bin" / "lmp"   # the cluster's own LAMMPS: an executable file
    lmp.parent.mkdir(parents=True)
    lmp.write_text("#!/bin/sh\n")
    lmp.chmod(0o755)
    profile = tmp_path / "cluster.yaml"
    profile.write_text(yaml.safe_dump({"partition": "long", "account": "granular", "walltime": "2-00:00:00",
                                       "tasks": 4, "launcher": "srun", "lmp_exe": str(lmp)}))
    text = granwall("submit", campaign_file, "-o", tmp_path / "out", "--scheduler", "pbs", "--dry-run",
                    "--profile", profile, "--tasks", "8").stdout
    assert "#PBS -A granular" in text and "#PBS -q long" in text and "48:00:00" in text
    assert "--mpi 8" in text and "--launcher srun" in text and str(lmp) in text
    relative = granwall("submit", campaign_file, "-o", tmp_path / "out", "--scheduler", "slurm", "--dry-run",
                        "--lmp", "opt/lammps/bin/lmp", cwd=tmp_path).stdout   # a job runs in its run folder
    assert f"--lmp {lmp}" in relative and "--lmp opt/" not in relative, relative
    missing = granwall("submit", campaign_file, "--scheduler", "slurm", "--dry-run", "--lmp", "/opt/nowhere/lmp",
                       check=False)   # checked even in a dry run, before anything is written
    assert missing.returncode == 2 and "--lmp /opt/nowhere/lmp: does not exist" in missing.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text("queue: x\n")
    proc = granwall("submit", campaign_file, "--scheduler", "slurm", "--dry-run", "--profile", bad, check=False)
    assert proc.returncode == 2 and "unknown keys ['queue']" in proc.stderr


@pytest.mark.slurm
def test_profile_with_setup_lines_through_a_real_slurm(slurm, campaign_file, tmp_path):
    """A cluster profile's setup lines run in each job, in order, before its command."""
    out = tmp_path / "out"
    profile = tmp_path / "cluster.yaml"
    profile.write_text(yaml.safe_dump({
        "partition": slurm.partition, "walltime": "00:10:00", "ranks": 1,
        "setup": ["export GW_SETUP_MARK=from-profile",
                  "printf '%s %s\\n' \"$GW_SETUP_MARK\" \"$SLURM_JOB_ID\" > setup.mark"]}))
    proc = granwall("submit", campaign_file, "-o", out, "--scheduler", "slurm", "--profile", profile,
                    env=slurm.env)
    assert proc.stderr.count("submitted") == 3, proc.stderr
    folders = sorted(p.parent.name for p in out.glob("*/manifest.json"))
    manifests = wait_done(out, folders)
    assert {m["status"] for m in manifests.values()} == {"done"}, {f: m.get("error") for f, m in manifests.items()}
    for folder in folders:
        job = json.loads((out / folder / "job.json").read_text())
        assert (out / folder / "setup.mark").read_text() == f"from-profile {job['job_id']}\n"
        script = (out / folder / "job.slurm.sh").read_text().splitlines()
        assert script.index("export GW_SETUP_MARK=from-profile") < script.index("set -u") < len(script) - 1
    again = granwall("submit", campaign_file, "-o", out, "--scheduler", "slurm", "--profile", profile,
                     env=slurm.env)
    assert "nothing to submit" in again.stderr and "submitted" not in again.stderr


def test_dry_run_job_names_keep_the_sign_and_walltime_follows_the_estimate(campaign_file, tmp_path):
    proc = granwall("submit", campaign_file, "-o", tmp_path / "out", "--scheduler", "slurm", "--dry-run",
                    "--ranks", "1")
    names = [line.split("=", 1)[1] for line in proc.stdout.splitlines() if line.startswith("#SBATCH --job-name=")]
    assert any("v+0.1" in n for n in names) and any("v-0.1" in n for n in names), names
    times = {line for line in proc.stdout.splitlines() if line.startswith("#SBATCH --time=")}
    assert times and "#SBATCH --time=24:00:00" not in times  # each job asks for its estimate, not a day


def test_bad_setup_line_is_refused_before_anything_is_written(campaign_file, tmp_path):
    profile = tmp_path / "bad.yaml"
    profile.write_text(yaml.safe_dump({"setup": ["module load lammps\nrm -rf ~"]}))
    out = tmp_path / "out"
    proc = granwall("submit", campaign_file, "-o", out, "--scheduler", "slurm", "--profile", profile, check=False)
    assert proc.returncode == 2 and "setup[0]" in proc.stderr and "one line only" in proc.stderr
    assert not list(out.glob("*/job.slurm.sh"))


def test_the_launcher_follows_the_scheduler_and_each_job_asks_for_memory(campaign_file, tmp_path):
    """srun under Slurm, flux under Flux, mpiexec under PBS and LSF, for more than one rank; --launcher wins; one
    rank needs none; --mem is granwall's estimate (plan.memory_request) unless --memory names it."""
    from granwall.model import campaign, plan

    scene = campaign.load(campaign_file).runs[0].scene
    for scheduler, launcher, memory in (("slurm", "srun", "#SBATCH --mem="), ("pbs", "mpiexec", ":mem="),
                                        ("lsf", "mpiexec", "#BSUB -M"), ("flux", "flux", "# memory ")):
        text = granwall("submit", campaign_file, "-o", tmp_path / scheduler, "--scheduler", scheduler,
                        "--dry-run", "--tasks", "2").stdout
        assert text.count(f"--launcher {launcher}") == 3 and memory in text, (scheduler, text)
    text = granwall("submit", campaign_file, "-o", tmp_path / "x", "--scheduler", "slurm", "--dry-run").stdout
    assert "--launcher" not in text and f"#SBATCH --mem={plan.memory_request(scene, 1)}" in text
    text = granwall("submit", campaign_file, "-o", tmp_path / "x", "--scheduler", "slurm", "--dry-run", "--tasks", "2",
                    "--launcher", "mpirun", "--memory", "3G").stdout
    assert text.count("--launcher mpirun") == 3 and "#SBATCH --mem=3G" in text and "--launcher srun" not in text


def test_the_memory_estimate_grows_with_ranks_and_grains():
    from granwall.model import campaign, plan

    small = campaign.load("campaigns/demo.yaml").runs[0].scene
    big = campaign.load("campaigns/vsweep.yaml").runs[0].scene
    mib = lambda text: int(text.removesuffix("M"))  # noqa: E731
    assert mib(plan.memory_request(small, 1)) == 256
    assert mib(plan.memory_request(big, 32)) > mib(plan.memory_request(big, 1)) >= mib(plan.memory_request(small, 1))
    assert mib(plan.memory_request(big.model_copy(update={"particles": big.particles.model_copy(
        update={"count": 500_000})}), 1)) > 1024  # ~1.3 kB per grain
    assert mib(plan.memory_request(big, 32, nodes=2)) < mib(plan.memory_request(big, 32))


@pytest.mark.slurm
def test_two_ranks_under_srun_through_a_real_slurm(slurm, tmp_path):
    """The default launcher under Slurm (srun, with PMI-2 for the wheel's MPICH) runs one LAMMPS
    on two ranks, with --mem (one packing job)."""
    out, campaign_file = tmp_path / "out", tmp_path / "packing.yaml"
    campaign_file.write_text(yaml.safe_dump({k: v for k, v in CAMPAIGN.items() if k != "sweep"}
                                            | {"protocol": CAMPAIGN["protocol"][:2]}))
    granwall("submit", campaign_file, "-o", out, "--scheduler", "slurm", "--walltime", "00:10:00", "--tasks", "2",
             "--partition", slurm.partition, env=slurm.env)
    folders = sorted(p.parent.name for p in out.glob("*/manifest.json"))
    packing = next(f for f in folders if f.startswith("packing-"))
    script = (out / packing / "job.slurm.sh").read_text()
    assert "--launcher srun" in script and "#SBATCH --mem=" in script
    manifests = wait_done(out, folders)
    assert {m["status"] for m in manifests.values()} == {"done"}, {f: m.get("error") for f, m in manifests.items()}
    log = (out / packing / "log.lammps").read_text()
    assert "on 2 procs" in log and manifests[packing]["mpi_ranks"] == 2
    assert manifests[packing]["command"][0].endswith("srun")
