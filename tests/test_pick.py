"""granwall.study.pick: a state point's run folder by its identity (results/regenerate.sh), never a
folder that only matches its name pattern."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from granwall.model.campaign import CampaignError
from granwall.study.pick import folder_for, main, pick

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "campaigns" / "demo.yaml"


@pytest.fixture(scope="module")
def rendered(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("pick") / "demo"
    subprocess.run([sys.executable, "-m", "granwall", "render", str(DEMO), "-o", str(out)], check=True,
                   capture_output=True)
    return out


def test_the_folder_is_the_identity_hash_not_the_first_name_match(rendered):
    real = folder_for(DEMO, "demo_v+0.1", rendered)
    assert real.is_dir() and real.name.startswith("demo_v+0.1-")
    decoy = rendered / "demo_v+0.1-0000000000"        # sorts first: what `ls ... | head -1` picked
    shutil.copytree(real, decoy)
    assert sorted(p.name for p in rendered.glob("demo_v+0.1-*"))[0] == decoy.name
    assert folder_for(DEMO, "demo_v+0.1", rendered) == real


def test_an_unfinished_run_is_refused_with_its_state(rendered, capsys):
    with pytest.raises(CampaignError, match="demo_v-0.05: .* is 'pending', not done"):
        pick(DEMO, "demo_v-0.05", rendered)
    assert main([str(DEMO), "demo_v-0.05", "-o", str(rendered)]) == 1
    assert "pending" in capsys.readouterr().err


def test_an_unknown_state_point_names_the_ones_there_are(rendered):
    with pytest.raises(CampaignError, match=r"no state point 'demo_v\+9'.*demo_v\+0\.1"):
        folder_for(DEMO, "demo_v+9", rendered)


def test_regenerate_sh_makes_every_committed_campaign_and_the_radius_study():
    """results/regenerate.sh: valid bash; its default list holds every campaign with a committed analysis
    (results/<name>/runs.csv) and those whose runs only feed the radius study; it prunes by the index and
    picks the investigations' runs by identity."""
    import re

    root = Path(__file__).resolve().parents[1]
    script = (root / "results" / "regenerate.sh").read_text()
    assert subprocess.run(["bash", "-n", str(root / "results" / "regenerate.sh")]).returncode == 0
    default = re.search(r"campaigns=\(([^)$]*)\)", script).group(1).split()
    analysed = {p.parent.name for p in (root / "results").glob("*/runs.csv")}
    assert analysed <= set(default) and {"radius", "claim8-r5"} <= set(default)
    assert all((root / "campaigns" / f"{name}.yaml").exists() for name in default)
    assert "granwall.study.radius runs/radius runs/paper-r10 --moves runs/paper-r10 runs/claim8-r5" in script
    assert "granwall.study.pick" in script and "index.json" in script and "ls " not in script
    for name in default:                                   # each campaign's cost in the header
        assert re.search(rf"^#   {re.escape(name)}\s", script, re.M), name
