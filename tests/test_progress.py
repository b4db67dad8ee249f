"""Live progress: plain lines a log can read off a terminal, bars that fit the terminal on one."""

from __future__ import annotations

import io
import math
import re
from pathlib import Path

from rich.console import Console

from granwall.execute import pipeline
from granwall.execute.monitor import LogFollower, LogState, StageRecord, parse_log, progress
from granwall.execute.progress import LineProgress, RunProgress, bar_layout, expected_steps, live_progress, stage_eta
from granwall.model import plan

from scenes import small_campaign

LINE = re.compile(r"^granwall progress: (?P<run>\S+) stage (?P<stage>\S+) (?P<pct>[\d.]+)% step (?P<step>\d+)"
                  r"(?: t = (?P<tau>[\d.]+) tau E_k/N = (?P<ke>[-+.e\d]+) mgd)? ETA (?P<eta>.+)$")


class Clock:
    def __init__(self):
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


def state(label: str, step: int, begin: int = 0, max_steps: int = 1000, ke: float = 2e-3,
          dt: float = 1e-3, done: bool = False) -> LogState:
    s = LogState(stages=[StageRecord(label, label, begin, max_steps)], step=step,
                 thermo={"Step": step, "Time": step * dt, "v_ke_pp": ke}, done=done)
    return s


def test_plain_lines_at_each_stage_change_and_about_every_minute():
    out, clock = io.StringIO(), Clock()
    lines = LineProgress(out, every=60.0, clock=clock)
    lines.update("packing-abc", state("settle", 0))  # first sight: a line
    clock.now += 30
    lines.update("packing-abc", state("settle", 250))  # 30 s later: none
    clock.now += 31
    lines.update("packing-abc", state("settle", 500))  # 61 s after the last line: a line
    clock.now += 1
    lines.update("packing-abc", state("relax", 600, begin=600, max_steps=4000))  # new stage: at once
    clock.now += 1
    lines.update("packing-abc", state("relax", 800, begin=600, max_steps=4000, done=True))  # done: at once
    text = out.getvalue().splitlines()
    assert len(text) == 4, text
    first, minute, relax = (LINE.match(t) for t in text[:3])
    assert (first["stage"], first["step"], first["eta"]) == ("settle", "0", "--")
    # 500 of 1000 steps in 61 s: half done, as long again to go
    assert (minute["pct"], minute["step"], float(minute["tau"]), minute["eta"]) == ("50.0", "500", 0.5, "61 s")
    assert float(minute["ke"]) == 2e-3 and minute["run"] == "packing-abc"
    assert relax["stage"] == "relax" and relax["pct"] == "0.0"
    assert text[3] == "granwall progress: packing-abc stage relax done at step 800 t = 0.80 tau"
    assert "\x1b" not in out.getvalue()  # no terminal codes in a log


def test_two_runs_keep_their_own_minute():
    out, clock = io.StringIO(), Clock()
    lines = LineProgress(out, every=60.0, clock=clock)
    lines.update("a", state("settle", 10))
    clock.now += 40
    lines.update("b", state("settle", 10))
    clock.now += 30  # a: 70 s since its line, b: 30 s
    lines.update("a", state("settle", 20))
    lines.update("b", state("settle", 20))
    runs = [LINE.match(t)["run"] for t in out.getvalue().splitlines()]
    assert runs == ["a", "b", "a"]


def test_fill_progress_and_eta_follow_simulated_time_not_grains():
    fill = LogState(stages=[StageRecord("fill", "fill", 0, 50_000_000, target=1000)], step=100_000,
                    thermo={"Step": 100_000, "Time": 10.0, "v_n_mobile": 500.0, "v_ke_pp": 1.0})
    assert progress(fill) == ("fill", 0.002)  # of the 5000 tau cap; half the grains do not count
    assert progress(fill, {"fill": 400_000}) == ("fill", 0.25)  # of the plan's pour
    assert stage_eta(30.0, 0.25) == 90.0 and math.isnan(stage_eta(5.0, 0.0))  # too early to say
    assert math.isnan(stage_eta(80.0, 1.0))  # a pour running past the plan's length: no ETA, not "0 s"
    out, clock = io.StringIO(), Clock()
    lines = LineProgress(out, expected={"packing-x": {"fill": 400_000}}, clock=clock)
    lines.update("packing-x", fill)
    assert LINE.match(out.getvalue().strip())["pct"] == "25.0"


def test_expected_fill_steps_come_from_the_plan():
    camp = small_campaign(count=300)
    run = camp.runs[0]
    expected = expected_steps(camp)
    assert expected == {run.packing_folder: {"fill": plan.fill_steps(run.scene, run.scene.protocol[0])}}
    assert 0 < expected[run.packing_folder]["fill"] < run.scene.protocol[0].max_time / run.scene.timestep


def _rendered(bars: RunProgress, width: int) -> list[str]:
    out = Console(file=io.StringIO(), width=width, force_terminal=True, color_system=None)
    out.print(bars.bars.make_tasks_table(bars.bars.tasks))
    return out.file.getvalue().rstrip("\n").split("\n")


def test_bars_fit_the_terminal_width_and_cut_the_run_name():
    name = "vsweep_v+0.001_zeta_long_state_point-0123456789"
    for width in (60, 80, 100, 132, 200):
        console = Console(file=io.StringIO(), width=width, force_terminal=True, color_system=None)
        bars = RunProgress(console)
        bars.update(name, state("settle", 4000, max_steps=10000))
        bars.update("packing-0123456789", state("fill", 10, max_steps=10000))
        rows = _rendered(bars, width)
        assert len(rows) == 2, (width, rows)  # one line a run: nothing wraps
        assert all(len(r) <= width for r in rows), (width, rows)
        layout = bar_layout(width)
        shown = rows[0].split()[0]
        if layout["run"] < len(name):
            assert shown.endswith("~") and len(shown) == layout["run"] and name.startswith(shown[:-1])
        else:
            assert shown == name
        assert "40.0%" in rows[0] and "settle" in rows[0] and "ETA" in rows[0]
        if width >= 132:
            assert "step      4000" in rows[0] and "E_k/N" in rows[0] and "t =" in rows[0]
    assert bar_layout(80)["detail"] < bar_layout(200)["detail"]


def test_plain_lines_off_a_terminal_bars_on_one():
    assert isinstance(live_progress(Console(file=io.StringIO())), LineProgress)
    assert isinstance(live_progress(Console(file=io.StringIO(), force_terminal=True)), RunProgress)


def test_lines_from_a_real_growing_log(tmp_path: Path):
    """A small real pour and settle, its log fed to the lines as it would have grown."""
    camp = small_campaign(count=60, settle_time=1.0)
    outcome = pipeline.run_campaign(camp, tmp_path / "run")
    assert not outcome.failed, outcome.failed
    folder = camp.runs[0].packing_folder
    log = (tmp_path / "run" / folder / "log.lammps").read_text().splitlines(keepends=True)
    growing, out, clock = tmp_path / "growing.lammps", io.StringIO(), Clock()
    follower = LogFollower(growing)
    lines = LineProgress(out, expected=expected_steps(camp), every=60.0, clock=clock)
    with growing.open("w") as fh:
        for i in range(0, len(log), 3):
            fh.write("".join(log[i:i + 3]))
            fh.flush()
            clock.now += 20
            lines.update(folder, follower.poll())
    text = out.getvalue().splitlines()
    stages = [LINE.match(t)["stage"] for t in text if LINE.match(t)]
    assert "fill" in stages and "settle" in stages and stages.index("fill") < stages.index("settle")
    assert text[-1].startswith(f"granwall progress: {folder} stage settle done at step ")
    final = parse_log(tmp_path / "run" / folder / "log.lammps")
    assert text[-1].endswith(f"step {final.step} t = {final.thermo['Time']:.2f} tau")
    fill_steps = expected_steps(camp)[folder]["fill"]
    for m in filter(None, map(LINE.match, text)):
        assert 0 <= float(m["pct"]) <= 100 and (m["tau"] is None or float(m["tau"]) >= 0)
        if m["stage"] == "fill" and m["tau"] and float(m["pct"]) < 100:  # by time: the step over the plan's pour
            assert float(m["pct"]) == round(min(100.0, 100 * int(m["step"]) / fill_steps), 1)
    assert any(m["stage"] == "fill" and 0 < float(m["pct"]) < 100 for m in filter(None, map(LINE.match, text)))
