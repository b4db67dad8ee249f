"""Hostile campaign files are refused before anything runs, fast, in one line per problem.

Each case is a file a demanding user wrote (issue 8): an alias bomb, duplicate keys, a bool for a
count, infinite or absurd times, a sweep of a million points, profiles a million slabs thick, an
output folder that cannot be made. None may run, allocate much, or print a traceback.
"""

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from granwall.model import budget, campaign, schema, yamlsafe
from granwall.model.campaign import CampaignError

SMALL = """\
name: hostile
particles: {count: 500}
container: {radius: 4.0}
protocol:
  - {stage: fill, height: 60.0}
  - {stage: settle}
  - {stage: move_wall, wall_velocity: 0.01, time: 10.0}
"""

BOMB = "name: bomb\nl0: &l0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(
    f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 9) + "]\n" for i in range(1, 9))


def write(tmp_path: Path, text: str, name: str = "hostile.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def refusal(path: Path) -> str:
    with pytest.raises(CampaignError) as exc:
        campaign.load(path)
    return str(exc.value)


def granwall(*args, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "granwall", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=os.environ | {"COLUMNS": "80"})


def assert_one_line_refusal(proc: subprocess.CompletedProcess, *words: str, problems: int = 0) -> None:
    """Exit 2, no traceback, the words present; one line (a header plus ``problems`` lines)."""
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 + problems, proc.stderr
    for word in words:
        assert word in proc.stderr, proc.stderr


# ---- YAML: size, nesting, aliases, duplicate keys --------------------------------------------

def test_a_billion_laughs_bomb_is_refused_in_milliseconds(tmp_path):
    path = write(tmp_path, BOMB)
    assert len(BOMB) < 1000  # 9^9 = 387,420,489 strings once expanded
    start = time.perf_counter()
    message = refusal(path)
    elapsed = time.perf_counter() - start
    assert "not valid YAML" in message and "expands to more than 20,000 values" in message, message
    assert elapsed < 0.2, f"the bomb took {elapsed:.3f} s to refuse"
    assert_one_line_refusal(granwall("check", path), "line", "aliases counted in full")


def test_deep_nesting_recursive_aliases_and_alias_floods_are_refused(tmp_path):
    deep = refusal(write(tmp_path, "name: deep\nx: " + "[" * 100_000 + "]" * 100_000 + "\n"))
    assert "nested deeper than 20 levels" in deep and "line 2" in deep, deep
    loop = refusal(write(tmp_path, "name: loop\nx: &x [1, *x]\n"))
    assert "recursive alias" in loop, loop
    flood = "name: flood\nv: &v 1\nx: [" + ", ".join(["*v"] * 101) + "]\n"
    assert "more than 100 aliases" in refusal(write(tmp_path, flood))


def test_a_file_over_1_mb_is_refused_unread(tmp_path):
    path = write(tmp_path, SMALL + "#" + "x" * yamlsafe.MAX_BYTES + "\n")
    assert "larger than 1 MB" in refusal(path)
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"name: \xff\xfe\n")
    assert "not UTF-8" in refusal(binary)


def test_duplicate_keys_are_refused_naming_the_key_and_both_lines(tmp_path):
    message = refusal(write(tmp_path, SMALL + "container: {radius: 9.0}\n"))
    assert "duplicate key 'container'" in message and "line 8" in message and "line 3" in message, message
    nested = refusal(write(tmp_path, "name: x\nparticles: {count: 500, count: 600}\n"))
    assert "duplicate key 'count'" in nested and "line 2" in nested, nested
    assert_one_line_refusal(granwall("check", tmp_path / "hostile.yaml"), "duplicate key 'count'")


def test_honest_yaml_still_reads_anchors_merges_and_exponents(tmp_path):
    text = SMALL.replace("container: {radius: 4.0}", "container: &c {radius: 4.0}") + (
        "timestep: 1e-4\ncontact: {kn: 2e5, gamma_n: 5.0E1}\n"
        "sweep: {axes: {protocol.move_wall.wall_velocity: [1e-2, -1e-2]}}\n")
    camp = campaign.load(write(tmp_path, text))
    scene = camp.runs[0].scene
    assert scene.timestep == 1e-4 and scene.contact.kn == 2e5 and scene.contact.gamma_n == 50.0
    assert [r.scene.protocol[2].wall_velocity for r in camp.runs] == [0.01, -0.01]
    assert yamlsafe.load_yaml("a: &a {x: 1, y: 2}\nb: {<<: *a, y: 3}\n")["b"] == {"x": 1, "y": 3}


# ---- strict types ----------------------------------------------------------------------------

@pytest.mark.parametrize("line, words", [
    ("particles: {count: true}", ["particles.count", "must be an integer, not true/false"]),
    ("particles: {count: '500'}", ["particles.count", "must be an integer, not a string"]),
    ("particles: {count: 500.5}", ["particles.count", "valid integer", "500.5"]),
    ("seed: yes", ["seed", "not true/false"]),
    ("contact: {kn: true}", ["contact.kn", "must be a number, not true/false"]),
    ("contact: {mu: '0.5'}", ["contact.mu", "must be a number, not a string"]),
    ("observe: {snapshots: 1}", ["observe.snapshots", "valid boolean"]),
    ("name: 12", ["name", "valid string"]),
])
def test_types_are_strict(tmp_path, line, words):
    key = line.split(":")[0]
    text = "\n".join(l for l in SMALL.splitlines() if not l.startswith(key + ":")) + "\n" + line + "\n"
    message = refusal(write(tmp_path, text))
    for word in words:
        assert word in message, message


def test_an_int_is_taken_for_a_float():
    scene = schema.Scene.model_validate({"container": {"radius": 4}, "particles": {"count": 500},
                                         "protocol": [{"stage": "fill", "height": 60}]})
    assert scene.container.radius == 4.0 and isinstance(scene.container.radius, float)


# ---- floats: finite and bounded; steps, intervals and output a run implies --------------------

@pytest.mark.parametrize("section, words", [
    ("container: {radius: .inf}", ["container.radius", "finite number", "inf"]),
    ("container: {radius: 2.0e3}", ["container.radius", "less than or equal to 1000 d (got 2000.0)"]),
    ("contact: {kn: 1.0e12}", ["contact.kn", "less than or equal to 10000000000 mg/d"]),
    ("particles: {count: 500, diameter: .nan}", ["particles.diameter", "finite number"]),
    ("observe: {checkpoint_every: .inf}", ["observe.checkpoint_every", "finite number"]),
    ("timestep: -1e-4", ["timestep", "greater than 0"]),
])
def test_non_finite_and_absurd_floats_are_refused(tmp_path, section, words):
    key = section.split(":")[0]
    text = "\n".join(l for l in SMALL.splitlines() if not l.startswith(key + ":")) + "\n" + section + "\n"
    message = refusal(write(tmp_path, text))
    for word in words:
        assert word in message, message


def test_an_infinite_or_huge_time_fails_check_and_render_writes_nothing(tmp_path):
    for i, value in enumerate([".inf", "1e308", "1.0e9"]):
        path = write(tmp_path, SMALL.replace("{stage: fill, height: 60.0}",
                                             f"{{stage: fill, height: 60.0, max_time: {value}}}"), f"t{i}.yaml")
        out = tmp_path / f"out{i}"
        proc = granwall("render", path, "-o", out)
        assert_one_line_refusal(proc, "protocol.0.fill.max_time", "100000000 tau" if i else "finite", problems=1)
        assert not out.exists()


@pytest.mark.parametrize("section, words", [
    ("timestep: 1.0e-6\nobserve: {checkpoint_every: 5.0e3}",
     ["observe.checkpoint_every", "5e+09 steps", "at most 2147483647 steps", "use <= 2.15e+03 tau"]),
    ("observe: {checkpoint_every: 1.0e-5}", ["observe.checkpoint_every", "shorter than one step", ">= 0.0001 tau"]),
    ("observe: {thermo_every: 1.0e-6}", ["observe.thermo_every", "shorter than one step"]),
    ("observe: {thermo_every: 1.0e-3}", ["observe.thermo_every", "thermo lines", "MB of log", "at most 1,000,000"]),
    ("observe: {checkpoint_every: 1.0e-3}", ["observe.checkpoint_every", "checkpoints", "at most 100,000"]),
    ("observe: {profiles: {every: 1.0e-5}}", ["observe.profiles.every", "shorter than one step"]),
])
def test_intervals_are_at_least_a_step_and_bounded(tmp_path, section, words):
    key = section.split(":")[0]
    text = "\n".join(l for l in SMALL.splitlines() if not l.startswith(key + ":")) + "\n" + section + "\n"
    message = refusal(write(tmp_path, text))
    for word in words:
        assert word in message, message


def test_a_stage_of_more_than_1e11_steps_is_refused(tmp_path):
    text = SMALL.replace("{stage: settle}", "{stage: settle, max_time: 2.0e7}")
    message = refusal(write(tmp_path, text + "observe: {thermo_every: 100.0, checkpoint_every: 1000.0}\n"))
    assert "protocol.1.settle.max_time" in message and "2e+11 steps" in message, message
    assert "at most 1e+11 steps" in message and "under 1e+07 tau" in message, message


def test_a_wall_travel_longer_than_the_time_bound_is_refused(tmp_path):
    text = SMALL.replace("wall_velocity: 0.01, time: 10.0", "wall_velocity: 1.0e-5, distance: 1.0e4")
    message = refusal(write(tmp_path, text))
    assert "move_wall" in message and "1e+09 tau" in message and "at most 1e+08 tau" in message, message


def test_thin_profile_slabs_are_refused_from_the_estimate_before_the_fill(tmp_path):
    out = tmp_path / "out"
    proc = granwall("render", write(tmp_path, SMALL + "observe: {profiles: {slab: 1.0e-6}}\n"), "-o", out)
    assert_one_line_refusal(proc, "observe.profiles.slab", "61 d tall box", "6.1e+07 slabs", "GB in LAMMPS",
                            "at most 100,000 slabs", "use slab >= 0.00061 d", problems=1)
    assert not out.exists()


def test_profile_rows_are_capped_from_slabs_times_samples(tmp_path):
    text = SMALL.replace("time: 10.0", "time: 1.0e4") + "observe: {profiles: {slab: 0.01, every: 0.01}}\n"
    slabs, rows = budget.profile_estimate(campaign.from_dict({**yaml.safe_load(SMALL), "observe": {
        "profiles": {"slab": 0.01, "every": 0.01}}}).runs[0].scene)
    assert slabs == 6100  # ceil((60 + 1) / 0.01): the box up to fill.height + d
    message = refusal(write(tmp_path, text))
    assert "observe.profiles.every" in message and "6100 slabs" in message and "GB on disk" in message, message
    assert "at most 10,000,000 rows" in message, message


def test_the_paper_defaults_and_shipped_campaigns_are_within_every_bound():
    assert budget.budget_problems(schema.Scene()) == []
    for path in sorted((Path(__file__).parent.parent / "campaigns").glob("*.yaml")):
        for run in campaign.load(path).runs:
            assert budget.budget_problems(run.scene) == [], path


# ---- sweeps ----------------------------------------------------------------------------------

def test_a_million_point_sweep_is_refused_before_it_is_expanded(tmp_path):
    axes = "".join(f"    contact.{k}: [{', '.join(str(0.1 + 0.01 * i) for i in range(10))}]\n"
                   for k in ("mu", "mu_wall"))
    axes += "".join(f"    {k}: [{', '.join(str(1 + i) for i in range(10))}]\n"
                    for k in ("protocol.settle.max_time", "protocol.move_wall.time", "observe.thermo_every",
                              "observe.checkpoint_every"))
    start = time.perf_counter()
    message = refusal(write(tmp_path, SMALL + "sweep:\n  axes:\n" + axes))
    assert time.perf_counter() - start < 0.5
    assert "1,000,000 state points" in message and "10 x 10 x 10 x 10 x 10 x 10" in message, message
    assert "at most 1,000" in message, message


def test_a_sweep_of_1000_points_runs_and_1001_is_refused(tmp_path):
    mus = ", ".join(f"{0.01 * (i + 1):.2f}" for i in range(100))
    ten = ", ".join(f"{0.01 * (i + 1):.2f}" for i in range(10))
    ok = SMALL + f"sweep:\n  axes:\n    contact.mu: [{mus}]\n    contact.mu_wall: [{ten}]\n"
    assert len(campaign.load(write(tmp_path, ok)).runs) == 1000
    zipped = SMALL + "sweep:\n  mode: zip\n  axes:\n    seed: [" + ", ".join(str(i + 1) for i in range(1001)) + "]\n"
    assert "1,001 state points (zip of 1001)" in refusal(write(tmp_path, zipped))


# ---- the file system -------------------------------------------------------------------------

def test_an_outdir_under_a_regular_file_is_one_line(tmp_path):
    campaign_file = write(tmp_path, SMALL)
    blocker = tmp_path / "results"
    blocker.write_text("not a folder")
    proc = granwall("render", campaign_file, "-o", blocker / "run1")
    assert_one_line_refusal(proc, f"{blocker} is a file, not a folder")
    assert blocker.read_text() == "not a folder"


def test_an_outdir_that_cannot_be_created_is_one_line(tmp_path):
    proc = granwall("render", write(tmp_path, SMALL), "-o", "/proc/granwall-hostile/out")
    assert_one_line_refusal(proc, "cannot create the output folder")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes in any folder")
def test_an_outdir_that_is_not_writable_is_one_line(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    proc = granwall("render", write(tmp_path, SMALL), "-o", locked / "out")
    assert_one_line_refusal(proc, "locked")


def test_analyze_and_status_of_a_missing_folder_are_one_line(tmp_path):
    for command in ("analyze", "status"):
        assert_one_line_refusal(granwall(command, tmp_path / "nope"), "nope: no such folder")
    (tmp_path / "file").write_text("x")
    assert_one_line_refusal(granwall("analyze", tmp_path / "file"), "not a folder")


def test_a_missing_or_unreadable_campaign_is_one_line(tmp_path):
    assert_one_line_refusal(granwall("check", tmp_path / "nope.yaml"), "no such campaign file")
    assert_one_line_refusal(granwall("check", write(tmp_path, "name: x\nparticles: {count: 3\n")),
                            "not valid YAML: line 3, column 1")


def test_markup_in_a_key_is_printed_as_text(tmp_path):
    proc = granwall("check", write(tmp_path, 'name: x\nparticles: {"[/red]": 1}\n'))
    assert_one_line_refusal(proc, "particles.[/red]: unknown key", problems=1)
