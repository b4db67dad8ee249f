"""Fault injection: what a cluster user meets, and the one-line answer or correct continuation
granwall gives (issue 20).

How to add a fault: write a test that (1) starts from ``finished`` (a done 150-grain packing and
wall move, run once for the module; copy it, never change it) or from ``started`` (that campaign
running in a child ``granwall run``, stopped at a point you choose), (2) injects the fault (edit a
file, kill a process, fill a folder), (3) asserts the answer: a named one-line refusal (see
``assert_one_line``) or a continuation whose analysis tables equal the uninterrupted run's
(``assert_same_analysis``). Real LAMMPS throughout; keep scenes this small.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml

from granwall.execute import batch, engine, pipeline
from granwall.execute import scheduler as sched
from granwall.runfolder import RunFolder
from scenes import small_campaign
from test_resume import assert_same_analysis, gone

MOVE = {"wall_velocity": 0.1, "distance": 0.8}


def campaign(name: str = "faults", **kwargs):
    return small_campaign(name=name, count=150, move=MOVE, relax_time=2.0, settle_time=8.0, **kwargs)


def granwall(*args, cwd=None, env=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "granwall", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=(env or os.environ) | {"COLUMNS": "200"}, timeout=900)


def assert_one_line(proc: subprocess.CompletedProcess, *words: str, code: int | None = None) -> None:
    """No traceback; the words on stderr; an error is one line."""
    assert "Traceback" not in proc.stderr, proc.stderr
    errors = [ln for ln in proc.stderr.splitlines() if ln.startswith("error:")]
    assert len(errors) <= 1, proc.stderr
    if code is not None:
        assert proc.returncode == code, proc.stderr
    for word in words:
        assert word in proc.stderr, proc.stderr


def manifest(folder: Path) -> dict:
    return json.loads((folder / "manifest.json").read_text())


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """(outdir, campaign file, campaign) of the uninterrupted run: the reference."""
    top = tmp_path_factory.mktemp("faults")
    camp = campaign()
    path = top / "faults.yaml"
    path.write_text(yaml.safe_dump(camp.source))
    outcome = pipeline.run_campaign(camp, top / "reference")
    assert not outcome.failed, outcome.failed
    return top / "reference", path, camp


def started(finished, tmp_path: Path, checkpoints: int = 2, **popen):
    """A child ``granwall run`` of the reference campaign in a fresh outdir (its packing copied,
    done), left running once the wall move has ``checkpoints`` recorded checkpoints: (process,
    outdir, motion folder)."""
    ref, path, camp = finished
    run = camp.runs[0]
    out = tmp_path / "out"
    out.mkdir()
    shutil.copytree(ref / run.packing_folder, out / run.packing_folder)
    proc = subprocess.Popen([sys.executable, "-m", "granwall", "run", str(path), "-o", str(out)],
                            stdout=subprocess.DEVNULL, stderr=open(tmp_path / "stderr.txt", "w"), **popen)
    folder = out / run.folder
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline:
        try:
            m = manifest(folder)
        except (FileNotFoundError, json.JSONDecodeError):
            m = {}
        begin = manifest(ref / run.folder)["stages"][0]["begin_step"]
        if len([c for c in (m.get("checkpoints") or {}).values() if c["step"] > begin]) >= checkpoints:
            return proc, out, folder
        assert proc.poll() is None, (tmp_path / "stderr.txt").read_text()
        time.sleep(0.1)
    raise AssertionError("the wall move never recorded its checkpoints")


def paused_with_two_good_checkpoints(folder: Path, child: int) -> None:
    """Stop LAMMPS (SIGSTOP) at a moment when both checkpoint files match their records. While
    the child is stopped its files cannot change, so granwall (still running) records a file
    LAMMPS had just rewritten within ``SETTLED`` s: wait for that rather than let the child run
    on, or a fast machine lets it finish the whole move first."""
    from granwall.runfolder.integrity import record

    def both_recorded() -> bool:
        recs = manifest(folder)["checkpoints"]
        return len(recs) == 2 and all(record(folder / n) == {"bytes": r["bytes"], "sha256": r["sha256"]}
                                      for n, r in recs.items())

    for _ in range(20):
        os.kill(child, signal.SIGSTOP)
        for _ in range(30):
            if both_recorded():
                return
            time.sleep(0.1)
        os.kill(child, signal.SIGCONT)
        time.sleep(0.05)
    raise AssertionError("never two recorded checkpoints at once")


def resume(finished, out: Path) -> subprocess.CompletedProcess:
    return granwall("run", finished[1], "-o", out, "--resume")


# ---- 1. nothing a run depends on changes unnoticed --------------------------------------------

def test_a_hand_edited_params_json_is_named_and_never_analysed(finished, tmp_path):
    ref, path, camp = finished
    out = tmp_path / "edited"
    shutil.copytree(ref, out, ignore=shutil.ignore_patterns("analysis"))
    params = out / camp.runs[0].folder / "params.json"
    params.write_text(params.read_text().replace('"mu_wall": 0.5', '"mu_wall": 0.25'))
    state = RunFolder(params.parent).state()
    assert state.startswith("damaged") and "changed since the run: mu_wall 0.5 -> 0.25" in state, state
    proc = granwall("run", path, "-o", out)  # not skipped as done: refused, named
    assert proc.returncode == 1 and "mu_wall 0.5 -> 0.25" in proc.stderr and "--stale rerun" in proc.stderr
    done = granwall("analyze", out)
    assert done.returncode == 1 and "mu_wall 0.5 -> 0.25" in done.stderr, done.stderr
    runs = pd.read_csv(out / "analysis" / "runs.csv")
    assert runs.set_index("run").loc[camp.runs[0].folder, "status"].startswith("damaged")
    edited_deck = out / camp.runs[0].folder / "motion.in"
    params.write_text(params.read_text().replace('"mu_wall": 0.25', '"mu_wall": 0.5'))
    assert RunFolder(params.parent).state() == "done"  # put back: the run counts again
    edited_deck.write_text(edited_deck.read_text() + "\n")
    assert "motion.in: changed since the run" in RunFolder(params.parent).state()


@pytest.mark.parametrize("signum", [signal.SIGKILL, signal.SIGSEGV])
def test_a_killed_or_crashed_lammps_child_and_a_flipped_checkpoint_resume_from_the_older_one(finished, tmp_path,
                                                                                            signum):
    proc, out, folder = started(finished, tmp_path)
    child = manifest(folder)["pid"]
    paused_with_two_good_checkpoints(folder, child)
    os.kill(child, signum)  # the OOM killer (the child alone), or a segmentation fault
    os.kill(child, signal.SIGCONT)
    assert proc.wait(timeout=120) == 1
    killed = manifest(folder)
    assert killed["status"] == "failed" and signum.name in killed["error"]["reason"], killed["error"]
    assert killed["error"]["stage"] == "move_wall"
    records = sorted(killed["checkpoints"].items(), key=lambda kv: kv[1]["step"])
    (older, old), (newest, new) = records[-2], records[-1]
    assert (folder / newest).stat().st_size == new["bytes"]
    with open(folder / newest, "r+b") as fh:  # one bit flipped: LAMMPS might still read it
        fh.seek(new["bytes"] // 2)
        byte = fh.read(1)
        fh.seek(new["bytes"] // 2)
        fh.write(bytes([byte[0] ^ 0x10]))
    done = resume(finished, out)
    assert done.returncode == 0, done.stderr
    m = manifest(folder)
    assert m["status"] == "done" and m["resumed_from"]["stage"] == "move_wall", m["resume_notes"]
    assert m["resumed_from"]["step"] == old["step"], m["resume_notes"]
    assert any(f"{newest} skipped: contents changed" in n for n in m["resume_notes"]), m["resume_notes"]
    assert not any("lies in the fill" in n or "starts over" in n for n in m["resume_notes"])
    # said on the command line as it happens, not only in the manifest
    assert f"{newest} skipped: contents changed" in done.stderr, done.stderr
    assert f"resumes in move_wall from {older} at step {old['step']}" in done.stderr, done.stderr
    assert_same_analysis(finished[0], out, tmp_path)


def test_ctrl_c_interrupts_at_once_and_resume_refuses_an_edit_then_continues(finished, tmp_path):
    proc, out, folder = started(finished, tmp_path, checkpoints=1, start_new_session=True)
    child = manifest(folder)["pid"]
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the whole foreground process group
    assert proc.wait(timeout=60) == 130
    stderr = (tmp_path / "stderr.txt").read_text()
    assert "Traceback" not in stderr and "interrupted" in stderr and "--resume" in stderr, stderr
    assert gone(child)
    m = manifest(folder)
    assert m["status"] == "running" and "SIGINT" in m["stopped"] and m["error"] is None, m
    assert RunFolder(folder).state() == "interrupted"
    # another run's checkpoint copied over this run's: never resumed from
    foreign = next(n for n in m["checkpoints"] if (out / m["packing"] / n).exists())
    shutil.copy(out / m["packing"] / foreign, folder / foreign)
    params = folder / "params.json"
    original = params.read_text()
    params.write_text(original.replace('"mu_wall": 0.5', '"mu_wall": 0.1'))
    refused = resume(finished, out)
    assert refused.returncode == 1 and "mu_wall 0.5 -> 0.1" in refused.stderr, refused.stderr
    params.write_text(original)
    done = resume(finished, out)
    assert done.returncode == 0, done.stderr
    m = manifest(folder)
    assert any(f"{foreign} skipped" in n for n in m["resume_notes"]), m["resume_notes"]
    assert m["status"] == "done"
    if m["resumed_from"] is not None:  # the other checkpoint was recorded: resumed inside the move
        assert m["resumed_from"]["stage"] == "move_wall"
    assert_same_analysis(finished[0], out, tmp_path)


def test_sigterm_to_granwall_stops_lammps_and_the_run_resumes_inside_the_move(finished, tmp_path):
    proc, out, folder = started(finished, tmp_path, checkpoints=1)
    child = manifest(folder)["pid"]
    proc.send_signal(signal.SIGTERM)  # granwall alone (a batch system's first word): it stops its child
    assert proc.wait(timeout=60) == 130
    assert gone(child)
    m = manifest(folder)
    assert m["status"] == "running" and "SIGTERM" in m["stopped"] and "move_wall" in m["stopped"], m["stopped"]
    done = granwall("status", out)
    assert "interrupted" in done.stdout, done.stdout
    done = resume(finished, out)
    assert done.returncode == 0, done.stderr
    m = manifest(folder)
    assert m["status"] == "done" and m["resumed_from"]["stage"] == "move_wall", m["resume_notes"]
    assert_same_analysis(finished[0], out, tmp_path)


# ---- 3. no run dropped -----------------------------------------------------------------------

def test_long_campaign_names_give_one_job_per_run_and_collisions_are_refused(tmp_path, monkeypatch):
    camp = small_campaign(name="c" * 64, count=150, move=MOVE,
                          sweep={"protocol.move_wall.wall_velocity": [0.1, 0.05, -0.1]})
    jobs = batch.plan_jobs(camp, tmp_path, sched.Resources(), None, None)
    assert len(jobs) == 4 and len({j.name for j in jobs}) == 4, [j.name for j in jobs]
    assert all(len(j.name) <= 128 and sched.validate_name(j.name) for j in jobs)
    scripts = [s.script_text for s in sched.submit(jobs, "slurm", dry_run=True)]
    assert len(scripts) == 4
    monkeypatch.setattr(sched, "unique_name", lambda text: "same")
    with pytest.raises(ValueError, match="would stand for both"):
        batch.plan_jobs(camp, tmp_path, sched.Resources(), None, None)


def test_the_local_scheduler_names_the_runs_it_did_not_finish(tmp_path):
    path = tmp_path / "local.yaml"
    path.write_text(yaml.safe_dump(small_campaign(name="local", count=150, move=MOVE).source))
    proc = granwall("submit", path, "-o", tmp_path / "out", "--scheduler", "local", "--lmp", "/bin/true")
    assert_one_line(proc, "2 of 2 run(s) not finished", "packing-", "after a job it depends on failed", code=2)


# ---- 4. one line, never a traceback -----------------------------------------------------------

def test_a_full_or_read_only_disk_is_one_line(tmp_path, monkeypatch):
    from click.testing import CliRunner

    from granwall import cli
    from granwall.runfolder import files

    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(small_campaign(name="disk", count=150).source))
    for code in (errno.ENOSPC, errno.EROFS):
        def full(target, data, code=code):
            raise OSError(code, os.strerror(code), str(target))

        monkeypatch.setattr(files, "write_json", full)
        monkeypatch.setattr("granwall.runfolder.folder.write_json", full)
        monkeypatch.setattr("granwall.runfolder.outdir.write_json", full)
        result = CliRunner().invoke(cli.main, ["render", str(path), "-o", str(tmp_path / f"out{code}")])
        assert result.exit_code == 1 and not isinstance(result.exception, OSError), result.output
        assert os.strerror(code) in result.output and "campaign.json" in result.output, result.output


def test_inf_in_a_dump_is_named_damaged_and_the_other_runs_are_analysed(finished, tmp_path):
    ref, _, camp = finished
    out = tmp_path / "inf"
    shutil.copytree(ref, out, ignore=shutil.ignore_patterns("analysis"))
    folder = RunFolder(out / camp.runs[0].folder)
    dump = folder.file("relax.atoms.dump")
    lines = dump.read_text().splitlines(keepends=True)
    row = lines[-1].split()
    row[4] = "inf"  # z of the last grain
    lines[-1] = " ".join(row) + "\n"
    dump.write_text("".join(lines))
    folder.update(outputs=folder.record_outputs())  # the recorded hash matches: only the value is wrong
    proc = granwall("analyze", out)
    assert_one_line(proc, "relax.atoms.dump", "inf", code=1)
    assert (out / "analysis" / "runs.csv").exists() and (out / "analysis" / "report.html").exists()
    damaged = pd.read_csv(out / "analysis" / "damaged.csv")
    assert set(damaged["file"]) == {"relax.atoms.dump"}


def test_an_overlong_folder_name_is_cut_keeping_its_hash():
    camp = small_campaign(name="n" * 64, count=150, move=MOVE,
                          sweep={"protocol.move_wall.wall_velocity": [0.1, 0.05]})
    for run in camp.runs:
        long = type(run)(name=run.name * 5, scene=run.scene, hash=run.hash, packing_hash=run.packing_hash,
                         overrides=run.overrides)
        assert len(long.folder.encode()) < 255 and long.folder.endswith(run.hash) and "~" in long.folder
        assert run.folder == f"{run.name}-{run.hash}"  # a name of usual length is kept whole


def test_a_missing_fake_or_relative_lmp(finished, tmp_path, monkeypatch):
    ref, _, camp = finished
    folder = tmp_path / "run"
    shutil.copytree(ref / camp.runs[0].packing_folder, folder)
    assert_one_line(granwall("exec", folder, "--lmp", tmp_path / "nope"), "does not exist", code=2)
    RunFolder(folder).update(status="pending")
    fake = tmp_path / "fake"
    fake.write_text("#!/bin/sh\necho garbage\n")
    fake.chmod(0o755)
    for exe in ("/bin/true", str(fake)):
        assert_one_line(granwall("exec", folder, "--lmp", exe), "is not LAMMPS", code=1)
    from granwall import cli
    from granwall.execute.liggghts_engine import refused_commands

    (tmp_path / "lmp").symlink_to(engine.lmp_executable())
    monkeypatch.chdir(tmp_path)
    resolved = cli.resolve_lmp("./lmp")
    assert Path(resolved).is_absolute()
    assert refused_commands(resolved, folder / "packing.in", engine.subprocess_env()) == []


def test_a_damaged_index_or_cache_is_rebuilt_with_a_note(finished, tmp_path, monkeypatch, capsys):
    from granwall.report.build import analyze

    out = tmp_path / "index"
    shutil.copytree(finished[0], out, ignore=shutil.ignore_patterns("analysis"))
    analysis = analyze(out)
    for damage in ("[1, 2]", '{"fingerprint": "x", "fil'):
        (analysis / "index.json").write_text(damage)
        assert analyze(out) == analysis
        assert "index.json is damaged" in capsys.readouterr().err
        assert isinstance(json.loads((analysis / "index.json").read_text()), dict)
    staging = analysis / ".staging-999999999"  # a killed analyze's (no such process)
    staging.mkdir()
    analyze(out, force=True)
    assert not staging.exists()
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    cache = tmp_path / "cache" / "granwall" / "lammps-info.json"
    cache.parent.mkdir(parents=True)
    for entry in ({"key": engine._library_key() + ":granwall 0.0.1", "info": {"version": 1}},
                  {"key": "x", "info": []}, [1], "not json"):
        cache.write_text(entry if isinstance(entry, str) else json.dumps(entry))
        engine.info.cache_clear()
        assert engine.INFO_KEYS <= set(engine.info())
    engine.info.cache_clear()


# ---- 5. bounded work -------------------------------------------------------------------------

def test_the_base_measures_holes_once_per_layer_and_status_never_renders(finished, monkeypatch):
    from granwall.deck import base, render
    from granwall.execute.status import status_table

    calls = []
    real = base.hole_sizes
    monkeypatch.setattr(base, "hole_sizes", lambda *a: calls.append(1) or real(*a))
    layout = base.lattice_base.__wrapped__(12.0, 2.0, 0.0, 5)
    assert len(calls) == len(layout.layers)  # not once per filler grain
    monkeypatch.setattr(render, "render_deck", lambda *a, **k: pytest.fail("status rendered a deck"))
    table = status_table(finished[0])
    assert list({c.header: c._cells for c in table.columns}["state"]) == ["done", "done"]


# ---- 6. say what happens ---------------------------------------------------------------------

def test_a_recycled_pid_is_not_a_live_run(finished, tmp_path):
    ref, _, camp = finished
    folder = RunFolder(tmp_path / "run")
    shutil.copytree(ref / camp.runs[0].folder, folder.path)
    from granwall.runfolder.integrity import start_time

    folder.update(status="running", pid=os.getpid(), pid_start=start_time(os.getpid()))
    assert folder.state() == "running"
    folder.update(pid_start=start_time(os.getpid()) - 1)  # the PID now belongs to another process
    assert folder.state() == "interrupted"


def test_output_into_a_run_folder_or_through_a_symlink_is_refused(finished, tmp_path):
    ref, path, camp = finished
    target = tmp_path / "copy"
    shutil.copytree(ref / camp.runs[0].folder, target)
    (tmp_path / "link").symlink_to(target)
    for where in (target, tmp_path / "link", tmp_path / "link" / "sub"):
        assert_one_line(granwall("render", path, "-o", where), "run folder", "choose another -o", code=2)
    assert not (target / "campaign.json").exists() and not (target / "sub").exists()


@pytest.mark.skipif(shutil.which("liggghts") is None, reason="no liggghts executable (bash .ci/liggghts-install.sh)")
def test_liggghts_own_error_line_reaches_the_manifest(tmp_path):
    """An insertion region no grain fits in (the deck edited, and recorded again): LIGGGHTS stops
    in error->one, whose MPI_Abort flushes no log; its screen is line-buffered stdout."""
    import re

    from granwall.execute.runner import RunError

    camp = small_campaign(name="lig", count=200, radius=2.5, engine="liggghts")
    packing, _ = pipeline.prepare_all(camp, tmp_path)[0]
    deck = packing.file("packing.in")
    deck.write_text(re.sub(r"(region\s+pour_zone cylinder z 0.0 0.0) \S+", r"\1 0.3", deck.read_text()))
    packing.write(packing.record_inputs(packing.manifest()))
    with pytest.raises(RunError, match="ERROR: Unable to calculate region volume"):
        pipeline.start(packing, 2, 1, None, False)
    error = packing.manifest().error
    assert error.stage == "fill" and error.reason.startswith("ERROR: Unable to calculate region volume")
    assert "You may or may not see output" not in error.reason


def test_a_stop_that_an_mpi_launcher_passes_on_is_an_interruption_not_a_failure():
    """mpirun -np 2 exits 15 when granwall, asked to stop, sends it SIGTERM (seen on the 50,000-grain
    campaign of 21 Dec 2026: the run was marked 'failed: exit code 15'). Only once granwall was asked to
    stop; exit 1 stays LAMMPS' own error."""
    from granwall.execute import runner

    assert runner.stop_signal(-signal.SIGKILL) is None and runner.stop_signal(15) is None
    assert runner.stop_signal(-signal.SIGTERM) == signal.SIGTERM
    runner.STOP.set()
    try:
        assert runner.stop_signal(15) == signal.SIGTERM and runner.stop_signal(128 + 2) == signal.SIGINT
        assert runner.stop_signal(1) is None and runner.stop_signal(0) is None
    finally:
        runner.STOP.clear()
