"""The run folder owns its files: identity, staleness, collisions, ownership, locks, damage.

Folders are prepared by the real pipeline (decks rendered, LAMMPS asked for its version);
nothing here runs a simulation except through LAMMPS' own restart reader.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from granwall.analysis import readers
from granwall.deck import render
from granwall.execute import pipeline
from granwall.execute.status import status_table
from granwall.execute.resume import latest_checkpoint, trim_series
from granwall.model.campaign import CampaignError
from granwall.runfolder import DamagedFile, Outdir, RunFolder, RunFolderError
from granwall.runfolder.integrity import record
from scenes import small_campaign, write_manifest

MOVE = {"wall_velocity": 0.1, "distance": 0.3}


def granwall(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "granwall", *map(str, args)], capture_output=True, text=True,
                          timeout=120)


def finish(folder: RunFolder) -> None:
    """Mark a prepared run done, as if it had run (what staleness is about)."""
    folder.update(status="done")


def states(out: Path) -> dict[str, str]:
    table = status_table(out)
    column = {c.header: c._cells for c in table.columns}
    names, kinds = column["run"], column["state"]
    return dict(zip(names, kinds))


def test_two_close_velocities_get_two_folders_and_two_names(tmp_path):
    camp = small_campaign(move=MOVE, sweep={"protocol.move_wall.wall_velocity": [0.1, 0.12]})
    pairs = pipeline.prepare_all(camp, tmp_path)
    motions = [m for _, m in pairs]
    assert len({m.name for m in motions}) == 2
    assert {m.manifest().name for m in motions} == {m.name for m in motions}
    assert any("v+0.12" in m.name for m in motions) and any("v+0.1-" in m.name for m in motions)


def test_a_template_change_makes_finished_runs_stale_for_run_not_status(tmp_path, monkeypatch):
    camp = small_campaign(move=MOVE)
    packing, motion = pipeline.prepare_all(camp, tmp_path)[0]
    finish(packing)
    finish(motion)
    assert states(tmp_path) == {packing.name: "done", motion.name: "done"}

    templates = tmp_path / "templates"
    shutil.copytree(render.template_dir(), templates)
    side = templates / "fragments" / "integrate.j2"
    side.write_text(side.read_text() + "neigh_modify    one 3000\n")
    monkeypatch.setattr(render, "template_dir", lambda: templates)
    # status never renders (issue 20: seconds at any radius), so it cannot see a deck change; run and render do
    assert states(tmp_path) == {packing.name: "done", motion.name: "done"}
    with pytest.raises(CampaignError, match=r"2 finished run\(s\) are stale.*deck.*--stale rerun"):
        pipeline.prepare_all(camp, tmp_path)

    pipeline.prepare_all(camp, tmp_path, stale="keep")  # the user keeps the results
    assert states(tmp_path) == {packing.name: "done", motion.name: "done"}
    assert "neigh_modify    one 3000" not in packing.file("packing.in").read_text()

    side.write_text(side.read_text() + "neigh_modify    page 200000\n")
    pipeline.prepare_all(camp, tmp_path, stale="rerun")  # a second change: rerun them
    assert states(tmp_path) == {packing.name: "pending", motion.name: "pending"}
    previous = list(packing.path.glob("previous-*/manifest.json"))
    assert len(previous) == 1 and json.loads(previous[0].read_text())["status"] == "done"
    assert "page 200000" in packing.file("packing.in").read_text()


def test_a_comment_change_is_not_a_new_identity(tmp_path, monkeypatch):
    camp = small_campaign(move=MOVE)
    packing, _ = pipeline.prepare_all(camp, tmp_path)[0]
    finish(packing)
    templates = tmp_path / "templates"
    shutil.copytree(render.template_dir(), templates)
    side = templates / "fragments" / "integrate.j2"
    side.write_text("# a new comment\n" + side.read_text())
    monkeypatch.setattr(render, "template_dir", lambda: templates)
    assert states(tmp_path)[packing.name] == "done"


def test_an_outdir_belongs_to_one_campaign(tmp_path):
    pipeline.prepare_all(small_campaign(name="first"), tmp_path)
    with pytest.raises(RunFolderError, match="belongs to campaign 'first'.*--force-outdir"):
        pipeline.prepare_all(small_campaign(name="second", count=150), tmp_path)
    pipeline.prepare_all(small_campaign(name="second", count=150), tmp_path, force_outdir=True)
    # as the message says: the second campaign's runs are added, the first's stay (status, analyze)
    assert Outdir(tmp_path).members() == {f.name for f in Outdir(tmp_path).folders()} and \
        len(Outdir(tmp_path).members()) == 2


def test_an_edited_campaign_lists_only_its_own_runs(tmp_path):
    pipeline.prepare_all(small_campaign(move=MOVE), tmp_path)
    camp = small_campaign(move={"wall_velocity": 0.05, "distance": 0.3})
    pipeline.prepare_all(camp, tmp_path)
    record = json.loads((tmp_path / "campaign.json").read_text())
    assert len(record["history"]) == 1 and record["runs"] == [camp.runs[0].folder]
    folders = [f.name for f in Outdir(tmp_path).folders()]
    assert len(folders) == 3  # one packing, two motions: the old one is kept, not listed
    assert {r.name for r in readers.discover_runs(tmp_path)} == {camp.runs[0].folder, camp.runs[0].packing_folder}
    notes = dict(zip(status_table(tmp_path).columns[0]._cells, status_table(tmp_path).columns[-1]._cells))
    old = next(f for f in folders if f not in notes or "not in the campaign" in notes[f])
    assert "not in the campaign" in notes[old]


def test_one_garbage_manifest_damages_one_run_only(tmp_path):
    camp = small_campaign(move=MOVE)
    packing, motion = pipeline.prepare_all(camp, tmp_path)[0]
    motion.file("manifest.json").write_text("{ not json")
    s = states(tmp_path)
    assert s[packing.name] == "pending" and s[motion.name] == "damaged"
    runs = {r.name: r for r in readers.discover_runs(tmp_path)}
    assert runs[motion.name].status.startswith("damaged: ") and "manifest.json" in runs[motion.name].status
    result = granwall("status", tmp_path)
    assert result.returncode == 0 and "damaged" in result.stdout and "Traceback" not in result.stderr


def test_exec_takes_the_run_folders_lock(tmp_path):
    packing, _ = pipeline.prepare_all(small_campaign(), tmp_path)[0]
    with packing.lock():
        result = granwall("exec", packing.path)
    assert result.returncode == 2
    assert "in use by another granwall process" in result.stderr and "Traceback" not in result.stderr
    assert not list(packing.path.glob("previous-*"))  # nothing of the live run moved


@pytest.mark.parametrize("args", [["exec", "{empty}"], ["analyze", "{empty}"], ["status", "{empty}/nope"]])
def test_file_system_problems_are_one_line(tmp_path, args):
    (tmp_path / "empty").mkdir()
    result = granwall(*[a.format(empty=tmp_path / "empty") for a in args])
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) <= 2


def test_corrupted_checkpoints_are_skipped_not_hung(tmp_path):
    folder = RunFolder(tmp_path)
    (tmp_path / "checkpoint.a.restart").write_bytes(b"LammpS RestartT" + bytes(range(256)) * 40)
    (tmp_path / "checkpoint.b.restart").write_bytes(b"")
    write_manifest(tmp_path, kind="motion")
    found = latest_checkpoint(folder)  # never recorded: not even read
    assert found.path is None and len(found.notes) == 2
    assert all("skipped: not recorded when it was written" in n for n in found.notes), found.notes
    key = folder.manifest().identity.key  # recorded as this run's (as if LAMMPS wrote them): LAMMPS reads them
    folder.update(checkpoints={n: record(tmp_path / n) | {"step": 100, "identity": key}
                               for n in ("checkpoint.a.restart", "checkpoint.b.restart")})
    found = latest_checkpoint(folder)
    assert found.path is None and len(found.notes) == 2
    assert all("skipped" in n and "not recorded" not in n for n in found.notes), found.notes


def test_a_changed_output_is_named_and_never_read(tmp_path):
    folder = RunFolder(tmp_path)
    camp = small_campaign()
    packing, _ = pipeline.prepare_all(camp, tmp_path / "out")[0]
    profile = packing.file("settle.profile.dat")
    rows = "".join(f"{i} {i} -1.0 0.0\n" for i in range(1, packing.manifest().profile_slabs + 1))
    profile.write_text(f"# a\n# b\n# c\n100 {packing.manifest().profile_slabs}\n{rows}")
    packing.update(status="done", outputs=packing.record_outputs())
    run = readers.load_run(packing.path)
    assert run.file("settle", "profile.dat") == profile
    assert len(readers.read_profile(profile, run.profile_slabs)) == 1
    profile.write_text(profile.read_text()[: len(profile.read_text()) // 2])
    with pytest.raises(DamagedFile, match=r"settle.profile.dat: \d+ bytes, the run wrote \d+"):
        readers.load_run(packing.path).file("settle", "profile.dat")
    with pytest.raises(DamagedFile, match="cut short|slabs"):
        readers.read_profile(profile, run.profile_slabs)
    del folder


def test_trim_series_keeps_complete_blocks_up_to_the_checkpoint(tmp_path):
    series = tmp_path / "move_wall.series.dat"
    block = lambda step: f"{step} 2\n1 1 -1 0\n2 1 -2 0\n"  # noqa: E731
    series.write_text("# a\n# b\n# c\n" + block(10) + block(20) + block(30) + "40 2\n1 1 -1")
    kept = trim_series(series, 20)
    assert series.read_text() == "# a\n# b\n# c\n" + block(10) + block(20)
    assert kept.exists() and "40 2" in kept.read_text()
