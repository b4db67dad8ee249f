"""The README's front door stays true: its commands and snippets that run quickly are run here
(`granwall check` on each campaign it shows, its campaign and sweep YAML, its error example, its
profile keys, its MDAnalysis one-liner on a real dump, its OVITO one where OVITO is installed)."""

from __future__ import annotations

import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

from granwall.analysis.dumps import box_lower_corner, read_atoms
from granwall.model import campaign
from granwall.model.campaign import CampaignError
from scenes import run_small

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
DEMO_PACKING = "runs/demo/packing-b0ac3fd2a1"


def blocks(language: str) -> list[str]:
    """The README's fenced code blocks of ``language`` ('' for a block that names none)."""
    found, current, open_as = [], [], None
    for line in README.splitlines():
        if line.startswith("```"):
            if open_as is None:
                open_as, current = line[3:].strip(), []
            else:
                found += ["\n".join(current) + "\n"] if open_as == language else []
                open_as = None
        elif open_as is not None:
            current.append(line)
    return found


def granwall(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "granwall", *map(str, args)], capture_output=True, text=True,
                          cwd=ROOT)


def test_check_runs_on_every_campaign_the_readme_names():
    named = sorted(set(re.findall(r"campaigns/[\w.-]+\.yaml", README)))
    assert "campaigns/demo.yaml" in named and "campaigns/vsweep.yaml" in named
    for path in named:
        proc = granwall("check", path, "--no-calibrate")
        assert proc.returncode == 0 and proc.stdout.startswith(f"campaign {Path(path).stem}"), (path, proc.stderr)


def test_the_readme_campaign_and_sweep_yaml_are_valid():
    found = [yaml.safe_load(b) for b in blocks("yaml")]
    full = next(d for d in found if "protocol" in d)
    camp = campaign.from_dict(full, source="README")
    assert len(camp.runs) == 3 and len(camp.packings()) == 1
    sweep = next(d for d in found if set(d) == {"sweep"})
    one_pour = campaign.from_dict(full | sweep, source="README sweep")
    assert len(one_pour.runs) == 2 and len(one_pour.packings()) == 1  # one pour, as the README says


def test_the_readme_error_example_is_what_granwall_says():
    example = next(b for b in blocks("") if b.startswith("bad.yaml: invalid campaign"))
    with pytest.raises(CampaignError) as err:
        campaign.from_dict({"name": "bad", "contact": {"kn": -5}, "particles": {"colour": "red"}}, source="bad.yaml")
    assert sorted(str(err.value).splitlines()) == sorted(example.strip().splitlines())


def test_the_readme_profile_lists_every_key():
    from granwall.cli import PROFILE_ALIASES, RESOURCE_KEYS

    profile = next(yaml.safe_load(b) for b in blocks("yaml") if "launcher" in b and "setup" in b)
    assert set(profile) == set(RESOURCE_KEYS)
    for alias in PROFILE_ALIASES:
        assert f"alias: {alias}" in README


def test_every_command_in_the_readme_table_has_help():
    for command in re.findall(r"^\| `granwall (\w+)", README, flags=re.M):
        assert granwall(command, "--help").returncode == 0, command


def test_the_snippets_name_the_demos_packing_folder():
    demo = campaign.load(ROOT / "campaigns/demo.yaml")
    assert f"runs/demo/{demo.runs[0].packing_folder}" == DEMO_PACKING
    assert DEMO_PACKING in "".join(blocks("python"))


@pytest.fixture(scope="module")
def packing(tmp_path_factory) -> Path:
    """A real packing: 150 grains poured into R = 3 d (the demo's radius, so the README's shift holds)."""
    root = tmp_path_factory.mktemp("readme")
    camp, outcome = run_small(root, count=150, radius=3.0, settle_time=4.0)
    assert not outcome.failed
    return root / camp.runs[0].packing_folder


def _run_snippet(snippet: str, folder: Path) -> dict:
    scope: dict = {}
    exec(compile(snippet.replace(DEMO_PACKING, str(folder)), "README.md", "exec"), scope)  # noqa: S102
    return scope


def test_the_mdanalysis_one_liner_puts_the_axis_back(packing):
    pytest.importorskip("MDAnalysis")
    snippet = next(b for b in blocks("python") if "MDAnalysis" in b)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # MDAnalysis: "Reader has no dt information"
        scope = _run_snippet(snippet, packing)
    dump = packing / "settle.atoms.dump"
    atoms = read_atoms(dump)
    assert np.allclose(box_lower_corner(dump), (-4.0, -4.0, -1.0))  # the shift the README undoes
    order = np.argsort(scope["u"].atoms.ids)
    assert np.allclose(scope["xyz"][order], atoms[["x", "y", "z"]].to_numpy(), atol=1e-5)
    assert np.hypot(scope["xyz"][:, 0], scope["xyz"][:, 1]).max() <= 3.0  # inside the cylinder about x = y = 0


def test_the_ovito_one_liner_loads_the_contacts_as_bonds(packing):
    pytest.importorskip("ovito", reason="OVITO is not installed (pip install ovito)")
    snippet = next(b for b in blocks("python") if "ovito" in b)
    scope = _run_snippet(snippet, packing)
    bonds = scope["p"].compute().particles.bonds
    pairs = (packing / "settle.pairs.dump").read_text().splitlines()
    assert bonds.count == int(pairs[3]) > 0
    first = [float(v) for v in pairs[9].split()]
    assert bonds["fn"][0] == pytest.approx(first[2]) and bonds["ft"][0] == pytest.approx(first[6])
