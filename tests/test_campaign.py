"""The campaign schema refuses bad input before anything runs, naming field, value and range."""

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from granwall.model import campaign
from granwall.model.campaign import CampaignError

GOOD = {"name": "ok", "particles": {"count": 500}, "container": {"radius": 4.0},
        "protocol": [{"stage": "fill", "height": 60.0}, {"stage": "settle"},
                     {"stage": "move_wall", "wall_velocity": 0.01, "time": 10.0}, {"stage": "relax"}]}


def error_of(raw) -> str:
    with pytest.raises(CampaignError) as exc:
        campaign.from_dict(raw, source="test.yaml")
    return str(exc.value)


def with_(path: str, value):
    raw = yaml.safe_load(yaml.safe_dump(GOOD))
    node = raw
    *keys, last = path.split(".")
    for k in keys:
        node = node[int(k)] if k.isdigit() else node.setdefault(k, {})
    node[last] = value
    return raw


def test_paper_defaults_are_valid():
    scene = campaign.from_dict({"name": "paper"}).runs[0].scene
    assert scene.particles.count == 50_000 and scene.container.radius == 10.0
    assert scene.contact.kn == 2e5 and scene.contact.kt_value == pytest.approx(2 / 7 * 2e5)
    assert scene.contact.gamma_t == 0 and scene.contact.mu == scene.contact.mu_wall == 0.5
    assert scene.timestep == 1e-4 and scene.fill.height == 180.0


@pytest.mark.parametrize("path, value, words", [
    ("contact.kn", -5.0, ["contact.kn", "greater than 0", "-5"]),
    ("particles.count", 0, ["particles.count", "-", "0"]),
    ("container.radius", 0.5, ["container.radius", "0.5", "1.5"]),
    ("particles.count", 100_000, ["particles.count", "100000", "cannot fit"]),
    ("timestep", 0.01, ["timestep", "0.01", "stable limit"]),
    ("contact.mu", "lots", ["contact.mu", "lots"]),
    ("protocol.2.wall_velocity", 0.0, ["wall_velocity", "nonzero"]),
    ("protocol.2.distance", 3.0, ["exactly one of 'time'", "distance"]),
    ("contact.kkn", 1.0, ["contact.kkn", "unknown key", "allowed: model, kn"]),
])
def test_bad_values_are_refused_with_field_value_and_range(path, value, words):
    message = error_of(with_(path, value))
    for word in words:
        assert word in message, message


def test_protocol_order_is_checked():
    raw = with_("protocol", [{"stage": "fill"}, {"stage": "move_wall", "wall_velocity": 0.1, "time": 1.0}])
    assert "'settle' stage must come between" in error_of(raw)


def test_sweep_expands_and_shares_one_packing():
    raw = dict(GOOD, sweep={"axes": {"protocol.move_wall.wall_velocity": [0.1, -0.1, 0.01],
                                     "protocol.move_wall.distance": [1.0]}})
    camp = campaign.from_dict(raw)
    assert [r.scene.protocol[2].wall_velocity for r in camp.runs] == [0.1, -0.1, 0.01]
    assert all(r.scene.protocol[2].time is None and r.scene.protocol[2].distance == 1.0 for r in camp.runs)
    assert len(camp.packings()) == 1 and len({r.folder for r in camp.runs}) == 3
    assert camp.runs[0].folder.startswith("ok_v+0.1_dz1-")


def test_sweep_over_a_packing_field_makes_distinct_packings():
    raw = dict(GOOD, sweep={"axes": {"contact.kn": [2e5, 2e4]}})
    assert len(campaign.from_dict(raw).packings()) == 2


def test_a_null_sweep_value_takes_the_default_and_names_it():
    camp = campaign.from_dict(dict(GOOD, sweep={"axes": {"contact.kt": [None, 2e5]}}))
    assert [r.scene.contact.kt_value for r in camp.runs] == [pytest.approx(2e5 * 2 / 7), 2e5]
    assert camp.runs[0].folder.startswith("ok_ktdefault-") and camp.runs[1].folder.startswith("ok_kt200000-")


def test_bad_sweep_axis_names_the_axis():
    raw = dict(GOOD, sweep={"axes": {"contact.nope": [1]}})
    assert "sweep axis 'contact.nope'" in error_of(raw)
    raw = dict(GOOD, sweep={"mode": "zip", "axes": {"contact.kn": [1e5, 2e5], "contact.mu": [0.1]}})
    assert "equal length" in error_of(raw)


def test_cli_refuses_a_malformed_campaign_and_writes_nothing(tmp_path: Path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(with_("contact.kn", -1.0)))
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "granwall", "run", str(bad), "-o", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "contact.kn" in proc.stderr and "-1.0" in proc.stderr
    assert not out.exists()


def test_yaml_syntax_error_is_reported(tmp_path: Path):
    bad = tmp_path / "broken.yaml"
    bad.write_text("name: x\nparticles: {count: 3\n")
    with pytest.raises(CampaignError, match="not valid YAML"):
        campaign.load(bad)


def test_readme_example_and_shipped_campaigns_are_valid():
    root = Path(__file__).parent.parent
    block = (root / "README.md").read_text().split("```yaml")[1].split("```")[0]
    assert len(campaign.from_dict(yaml.safe_load(block)).runs) == 3
    for path in sorted((root / "campaigns").glob("*.yaml")):
        assert campaign.load(path).runs, path


def test_inert_fields_at_their_defaults_stay_out_of_a_runs_identity():
    """stop_time = 0 and layers = 1 render the deck granwall rendered before those fields existed:
    a run made then is not stale now; set to anything else they are part of the identity."""
    plain = campaign.from_dict(GOOD).runs[0].scene
    params = campaign.identity_params(plain)
    assert "stop_time" not in params["protocol"][2] and "layers" not in params["protocol"][0]
    assert "layer_ke" not in params["protocol"][0] and params["protocol"][2]["wall_velocity"] == 0.01
    changed = campaign.from_dict(with_("protocol.2.stop_time", 2.0)).runs[0].scene
    assert campaign.identity_params(changed)["protocol"][2]["stop_time"] == 2.0
    layered = campaign.from_dict(with_("protocol.0.layers", 3)).runs[0].scene
    assert campaign.identity_params(layered)["protocol"][0]["layers"] == 3
