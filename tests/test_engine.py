"""The engine layer: the child that runs a deck, and what granwall records of the LAMMPS it runs on."""

from __future__ import annotations

import json
import subprocess
import sys

from granwall.execute import engine


def test_the_lammps_version_is_asked_once_and_asked_again_for_another_library(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    engine.info.cache_clear()
    first = engine.info()
    cached = json.loads((tmp_path / "granwall" / "lammps-info.json").read_text())
    assert first["version"] >= 20250722 and "GRANULAR" in first["packages"]
    assert cached["info"] == first and cached["key"].split(":")[0].endswith("liblammps.so")
    # a different library (another size or mtime) is asked again: the stale answer is not used
    (tmp_path / "granwall" / "lammps-info.json").write_text(json.dumps(
        {"key": cached["key"] + "0", "info": dict(first, version=1)}))
    engine.info.cache_clear()
    assert engine.info()["version"] == first["version"]
    engine.info.cache_clear()


def test_the_worker_runs_a_deck_and_reports_a_lammps_error(tmp_path):
    (tmp_path / "ok.in").write_text("units lj\nregion b block 0 1 0 1 0 1\ncreate_box 1 b\nprint 'fine'\n")
    (tmp_path / "bad.in").write_text("units lj\nnot_a_command 1\n")
    env = engine.subprocess_env()
    ok = subprocess.run([sys.executable, "-m", "granwall.execute.worker", "ok.in", "ok.log"], cwd=tmp_path,
                        env=env, capture_output=True, text=True, timeout=120)
    bad = subprocess.run([sys.executable, "-m", "granwall.execute.worker", "bad.in", "bad.log"], cwd=tmp_path,
                         env=env, capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0 and "fine" in (tmp_path / "ok.log").read_text()
    assert bad.returncode == 1 and "LAMMPS error" in bad.stderr and "not_a_command" in bad.stderr
