"""Cost estimates: the arithmetic of the plan and the cached throughput of this machine (no timing)."""

from __future__ import annotations

import json
import math
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from granwall.execute import calibrate, engine
from granwall.model import campaign, plan
from granwall.model.schema import split_protocol


ROOT = Path(__file__).resolve().parents[1]


def demo_like():
    """campaigns/demo.yaml: 1,000 grains, settle cap 40 tau, moves of 1 d at +-0.1, +-0.05 d/tau, relax cap 30 tau."""
    return campaign.load(ROOT / "campaigns" / "demo.yaml")


def test_fill_steps_count_the_insertions_and_stop_at_the_cap():
    run = demo_like().runs[0]
    scene, fill = run.scene, run.scene.protocol[0]
    per, interval = plan.insertions(scene, fill)
    batches = math.ceil(scene.particles.count / (per * plan.pour_yield(scene.container.radius)))
    assert plan.fill_steps(scene, fill) == round(((batches - 1) * interval + interval / 2) / scene.timestep)
    capped = fill.model_copy(update={"max_time": 0.5})
    assert plan.fill_steps(scene, capped) == round(0.5 / scene.timestep)


def test_the_pour_yield_falls_with_the_radius_and_gives_the_measured_paper_scale_pour():
    """fix pour places a smaller share of its insertions in a wider container (plan.POUR_YIELD); the
    50,000-grain pour into R = 10 d (campaigns/paper-r10.yaml) took 230 tau on 16 and 21 Dec 2026."""
    assert plan.pour_yield(2.0) == plan.pour_yield(3.0) == 0.82
    assert plan.pour_yield(4.5) == pytest.approx(0.615)
    assert plan.pour_yield(20.0) == plan.pour_yield(10.0) == 0.47
    yields = [plan.pour_yield(r) for r in (3, 4, 5, 7, 10)]
    assert yields == sorted(yields, reverse=True)
    scene = campaign.load(ROOT / "campaigns" / "paper-r10.yaml").runs[0].scene
    assert plan.fill_steps(scene, scene.protocol[0]) * scene.timestep == pytest.approx(230, rel=0.05)


def test_quiescence_is_expected_at_a_fraction_of_its_cap_and_bounded_by_it():
    scene = demo_like().runs[0].scene
    settle, move, relax = scene.protocol[1:]
    assert plan.stage_time(scene, settle) == 40.0 and plan.stage_time(scene, relax) == 30.0
    assert plan.stage_time(scene, settle, typical=True) == 40.0 * plan.QUIESCE_FRACTION["settle"]
    assert plan.stage_time(scene, relax, typical=True) == 30.0 * plan.QUIESCE_FRACTION["relax"]
    assert plan.stage_time(scene, move) == plan.stage_time(scene, move, typical=True) == 10.0


def test_work_is_steps_times_grains_times_the_deck_cost():
    scene = demo_like().runs[0].scene
    fill, settle, move, _ = scene.protocol
    steps = 10.0 / scene.timestep
    assert plan.stage_work(scene, move) == pytest.approx(steps * 1000 * plan.DECK_COST["move_wall"])
    fill_steps = plan.fill_steps(scene, fill)
    assert plan.stage_work(scene, fill) == pytest.approx(fill_steps * 500 * plan.DECK_COST["fill"])  # half, on average
    stages = scene.protocol
    total = sum(plan.stage_work(scene, s) for s in stages)
    assert plan.core_seconds(scene, stages, 2e6) == pytest.approx(total / 2e6)
    assert plan.core_seconds(scene, stages, 4e6) == pytest.approx(plan.core_seconds(scene, stages, 2e6) / 2)
    assert plan.core_seconds(scene, stages, typical=True) <= plan.core_seconds(scene, stages)


def test_campaign_wall_time_runs_the_packing_first_then_motions_on_free_cores():
    camp = demo_like()
    assert len(camp.runs) == 4
    rate = 5e6
    (packing_run,) = camp.packings().values()
    packing = plan.core_seconds(packing_run.scene, split_protocol(packing_run.scene)[0], rate, typical=True)
    motions = sorted(plan.core_seconds(r.scene, split_protocol(r.scene)[1], rate, typical=True) for r in camp.runs)
    assert plan.campaign_seconds(camp, rate, jobs=1) == pytest.approx(packing + sum(motions))
    assert plan.campaign_seconds(camp, rate, jobs=4) == pytest.approx(packing + max(motions))
    two = plan.campaign_seconds(camp, rate, jobs=2)
    assert packing + sum(motions) / 2 <= two + 1e-9 and two < packing + sum(motions)


def test_describe_states_the_throughput_and_where_it_came_from():
    camp = demo_like()
    text = plan.describe(camp, 2.5e6, "measured on testhost", jobs=2)
    assert "throughput 2.5 M atom-steps/s per core in a dense stage (measured on testhost)" in text
    wall, bound = plan.campaign_seconds(camp, 2.5e6, 2), plan.campaign_seconds(camp, 2.5e6, 2, typical=False)
    assert f"cost: ~{wall / 60:.3g} min of wall time with -j 2, at most {bound / 60:.3g} min" in text


def test_the_estimate_counts_the_ranks_of_each_run():
    camp = demo_like()
    one, two = plan.campaign_seconds(camp, 2.5e6), plan.campaign_seconds(camp, 2.5e6, ranks=2)
    assert two == pytest.approx(one / (2 * 0.9))   # the demo's 1,000 grains: 2 ranks 1.75-1.9x measured
    bound = plan.campaign_seconds(camp, 2.5e6, typical=False, ranks=2)
    assert bound == pytest.approx(plan.campaign_seconds(camp, 2.5e6, typical=False) / (2 * plan.PARALLEL_EFFICIENCY))
    text = plan.describe(camp, 2.5e6, jobs=1, ranks=2)
    assert f"cost: ~{two / 60:.3g} min of wall time with -j 1 --ranks 2 (each run 1.8x faster" in text
    # at 50,000 grains 2 ranks gave 1.02-1.25x (21 Dec 2026): the estimate must not promise 1.8x there
    assert plan.rank_speedup(2, True, 50_000) == pytest.approx(1.1) and plan.rank_speedup(2, False, 50_000) == 1.1


def test_batch_walltime_uses_the_upper_bound_with_its_margin():
    scene = demo_like().runs[0].scene
    stages = scene.protocol
    bound = plan.core_seconds(scene, stages, 3e6)
    assert plan.walltime_seconds(scene, stages, 1, 3e6) == pytest.approx(
        bound * plan.WALLTIME_MARGIN + plan.WALLTIME_ALLOWANCE)


# ---- the cache of measured throughputs ------------------------------------------------------------

def test_cache_keeps_one_entry_per_host_lammps_and_granwall(tmp_path: Path):
    path = tmp_path / "throughput.json"
    a, b = calibrate.cache_key("host-a", 20250722, "0.1.0"), calibrate.cache_key("host-b", 20250722, "0.1.0")
    assert a != b != calibrate.cache_key("host-a", 20260201, "0.1.0") != calibrate.cache_key("host-a", 20250722, "0.2")
    assert calibrate.read_cache(a, path) is None  # no file
    calibrate.write_cache(a, {"packing_atom_steps_per_second": 1.5e6}, path)
    calibrate.write_cache(b, {"packing_atom_steps_per_second": 7.0e6}, path)
    assert calibrate.read_cache(a, path)["packing_atom_steps_per_second"] == 1.5e6
    assert calibrate.read_cache(b, path)["packing_atom_steps_per_second"] == 7.0e6
    assert set(json.loads(path.read_text())) == {a, b}


@pytest.mark.parametrize("text", ["not json", "[1, 2]", '{"K": {"packing_atom_steps_per_second": -3}}',
                                  '{"K": {"packing_atom_steps_per_second": "fast"}}', '{"K": 5}',
                                  '{"K": {"atom_steps_per_second": 2e6}}'])  # an older entry's format
def test_a_damaged_cache_entry_is_ignored_and_rewritten(tmp_path: Path, text: str):
    path = tmp_path / "throughput.json"
    path.write_text(text)
    assert calibrate.read_cache("K", path) is None
    calibrate.write_cache("K", {"packing_atom_steps_per_second": 2e6}, path)
    assert calibrate.read_cache("K", path)["packing_atom_steps_per_second"] == 2e6


def test_cache_lives_under_xdg_cache_home(monkeypatch, tmp_path: Path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert calibrate.cache_path() == tmp_path / "granwall" / "throughput.json"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert calibrate.cache_path() == Path.home() / ".cache" / "granwall" / "throughput.json"


def test_a_cached_measurement_is_used_without_measuring_again(tmp_path: Path):
    path = tmp_path / "throughput.json"
    key = calibrate.cache_key(socket.gethostname(), engine.info()["version"])
    calibrate.write_cache(key, {"packing_atom_steps_per_second": 12.34e6, "measured_at": "2026-01-01T00:00:00+00:00"},
                          path)
    rate = calibrate.throughput(path=path)
    assert rate.atom_steps_per_second == pytest.approx(12.34e6 / calibrate.DECK_OVERHEAD)
    assert "cached in" in rate.source and "2026-01-01" in rate.source and "12.3 M atom-steps per CPU s" in rate.source
    assert calibrate.throughput(calibrate=False, path=path).atom_steps_per_second == plan.ATOM_STEPS_PER_SECOND
    other = tmp_path / "empty.json"
    fallback = calibrate.throughput(path=other, measure=False)
    assert fallback.atom_steps_per_second == plan.ATOM_STEPS_PER_SECOND and not other.exists()


def test_a_real_calibration_measures_a_dense_packing_and_caches_it(tmp_path: Path):
    """A short real calibration (LAMMPS, ~1,000 grains): what it measured lands under this
    machine's key. The speed itself is not asserted (it depends on the machine)."""
    entry = calibrate.measure_now(steps=200, repeats=2)
    assert 900 <= entry["atoms"] <= 1100 and entry["steps"] == 200 and entry["runs"] == 2
    assert entry["packing_atom_steps_per_second"] == pytest.approx(200 * entry["atoms"] / entry["cpu_seconds"],
                                                                   rel=1e-3)
    assert calibrate.deck_rate(entry) == entry["packing_atom_steps_per_second"] / calibrate.DECK_OVERHEAD
    assert entry["lammps"] == engine.info()["version"] and entry["host"] == socket.gethostname()
    deck = calibrate.calibration_deck()
    assert "wall/gran/region granular hooke 200000 50" in deck and "zplane 0.0 NULL" in deck
    assert "pair_style      gran/hooke/history 200000" in deck and "fix             gravity" in deck


def test_check_states_the_throughput_it_used(tmp_path: Path):
    """`granwall check` reads this machine's cached measurement; --no-calibrate the constant."""
    env = dict(os.environ, XDG_CACHE_HOME=str(tmp_path))
    key = calibrate.cache_key(socket.gethostname(), engine.info()["version"])
    calibrate.write_cache(key, {"packing_atom_steps_per_second": 3.21e6 * calibrate.DECK_OVERHEAD,
                                "measured_at": "2026-02-03T04:05:06+00:00"}, tmp_path / "granwall" / "throughput.json")
    demo = str(ROOT / "campaigns" / "demo.yaml")
    run = lambda *a: subprocess.run([sys.executable, "-m", "granwall", "check", demo, *a], env=env,  # noqa: E731
                                    capture_output=True, text=True, timeout=300)
    cached = run("-j", "2")
    assert cached.returncode == 0, cached.stderr
    assert "throughput 3.21 M atom-steps/s per core in a dense stage (calibration packing" in cached.stdout
    assert "with -j 2" in cached.stdout and "2026-02-03" in cached.stdout
    constant = run("--no-calibrate")
    assert constant.returncode == 0, constant.stderr
    assert f"throughput {plan.ATOM_STEPS_PER_SECOND / 1e6:.3g} M atom-steps/s" in constant.stdout
    assert "constant" in constant.stdout
