"""Engines as plug-ins: one table of what each engine supports (model.engines) that validation,
rendering and the report read; one module per engine behind one interface (execute.engines);
no engine-name comparison anywhere else."""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path

import pytest

from granwall.deck import render
from granwall.execute import engines, runner
from granwall.model import engines as table
from granwall.model.schema import Scene
from granwall.report.provenance import engine_version

ROOT = Path(__file__).resolve().parents[1] / "granwall"
#: Where an engine's name may be compared with: its own modules and the table.
ENGINE_MODULES = {"model/engines.py", "execute/engines", "execute/engine.py", "execute/liggghts_engine.py",
                  "deck/liggghts.py"}


def test_no_engine_name_is_compared_outside_the_engine_modules():
    """No ``x == 'liggghts'`` / ``!= 'lammps'`` / ``in ('lammps', ...)`` outside ENGINE_MODULES."""
    names = set(table.ENGINES)
    found = []
    for path in ROOT.rglob("*.py"):
        rel = path.relative_to(ROOT).as_posix()
        if any(rel == m or rel.startswith(m + "/") for m in ENGINE_MODULES):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Compare):
                consts = [n.value for n in ast.walk(node) if isinstance(n, ast.Constant)]
                if names & {c for c in consts if isinstance(c, str)}:
                    found.append(f"{rel}:{node.lineno}")
    assert not found, found


def test_every_engine_in_the_table_has_a_renderer_an_engine_module_and_a_template():
    assert tuple(table.ENGINES) == ("lammps", "liggghts")
    assert set(render.RENDERERS) == set(engines.REGISTRY) == set(table.ENGINES)
    assert Scene.model_fields["engine"].annotation.__args__ == tuple(table.ENGINES)
    for name, spec in table.ENGINES.items():
        assert engines.get(name).spec is spec
        assert (render.template_dir() / spec.template).is_file(), spec.template
    assert Scene().engine == "lammps"  # the table's first


def test_validation_reads_the_table(monkeypatch):
    """A refusal added to LAMMPS' row refuses LAMMPS scenes with its reason; one taken out of
    LIGGGHTS' row lets the scene through; the slab limit is the row's."""
    with pytest.raises(ValueError, match="contact.model = 'hertz' with engine = 'liggghts': granwall's LIGGGHTS"):
        Scene(engine="liggghts", contact={"model": "hertz"})
    lammps = dataclasses.replace(table.LAMMPS, refusals=(table.Refusal("base.layout = 'random'", "not today"),))
    monkeypatch.setitem(table.ENGINES, "lammps", lammps)
    monkeypatch.setitem(table.ENGINES, "liggghts", dataclasses.replace(table.LIGGGHTS, refusals=()))
    with pytest.raises(ValueError, match="base.layout = 'random' with engine = 'lammps': not today"):
        Scene(base={"layout": "random"})
    assert Scene(engine="liggghts", contact={"model": "hertz"}).contact.model == "hertz"
    monkeypatch.setitem(table.ENGINES, "liggghts", dataclasses.replace(table.LIGGGHTS, max_profile_slabs=10))
    with pytest.raises(ValueError, match=r"slabs; a LIGGGHTS profile has at most 10 \(one variable per slab\)"):
        Scene(engine="liggghts")
    assert Scene(base={"layout": "lattice"}).engine == "lammps"


def test_the_decks_come_from_the_engines_template():
    """LIGGGHTS pours with insert/rate/region, LAMMPS with fix pour: each engine's own renderer."""
    lig = render.render_deck(Scene(engine="liggghts"), "packing", {"name": "p", "hash": "h"}).text
    lmp = render.render_deck(Scene(), "packing", {"name": "p", "hash": "h"}).text
    assert "insert/rate/region" in lig and "\nfix             pour mobile pour" not in lig
    assert "\nfix             pour mobile pour" in lmp and "insert/rate/region" not in lmp


def test_the_report_names_the_engine_from_the_table():
    assert engine_version({"lammps": 20250722}) == "LAMMPS 22 Jul 2025 (20250722)"
    assert engine_version({"engine": "liggghts", "liggghts": "3.8.0", "lammps": 1}) == "LIGGGHTS 3.8.0"
    assert engine_version({}) == "unknown"


def test_each_engine_gives_its_own_command_line():
    """LAMMPS: the worker for one rank, lmp under a launcher for more; LIGGGHTS: its executable,
    under OpenMPI's flags or a scheduler's own launcher."""
    one = runner.command("packing.in", 1, 1)
    assert one[1:3] == ["-m", "granwall.execute.worker"]
    argv = runner.command("packing.in", 2, 1, "mpiexec", "/opt/lmp")
    assert argv == ["mpiexec", "-np", "2", "/opt/lmp", "-in", "packing.in", "-log", "log.lammps", "-screen", "none"]
    lig = runner.command("packing.in", 2, 1, "/usr/bin/mpirun", "/opt/liggghts", engine_name="liggghts")
    assert lig[:5] == ["/usr/bin/mpirun", "--allow-run-as-root", "--oversubscribe", "-np", "2"]
    assert lig[-5:] == ["/opt/liggghts", "-in", "packing.in", "-log", "log.lammps"] and "-screen" not in lig
    assert runner.command("packing.in", 2, 1, "srun", "/opt/liggghts", engine_name="liggghts")[:3] == ["srun", "-n", "2"]
