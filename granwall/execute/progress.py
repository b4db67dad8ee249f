"""Live progress of running decks: bars on a terminal, plain lines in a log."""

from __future__ import annotations

import threading
import time

from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Column

from granwall.execute.monitor import LogState, progress


#: Widths (characters) of the bar's fixed columns: stage, percentage, elapsed time; the run
#: name gets what is left after the bar, up to RUN_WIDTH, and at least MIN_RUN_WIDTH.
STAGE_WIDTH, PERCENT_WIDTH, ELAPSED_WIDTH = 10, 6, 7
RUN_WIDTH, MIN_RUN_WIDTH, MIN_BAR_WIDTH, MAX_BAR_WIDTH = 34, 12, 10, 40
#: Seconds between two plain progress lines of one run (a stage change prints at once).
LINE_EVERY = 60.0


def stage_eta(elapsed: float, fraction: float) -> float:
    """Seconds left in a stage that took ``elapsed`` s for ``fraction`` of it (nan: too early to
    say, or a stage still running past its expected length, e.g. a pour slower than the plan's)."""
    return elapsed * (1 - fraction) / fraction if 0.01 < fraction < 1 else float("nan")


def _info(state: LogState, eta: float, detail: int) -> str:
    """The bar's text column: 2 = step, simulated time, E_k per grain, ETA; 1 = time, ETA; 0 = ETA."""
    tau, ke = state.thermo.get("Time", 0.0), state.thermo.get("v_ke_pp", float("nan"))
    parts = [f"ETA {_fmt(eta):>6}"]
    if detail >= 1:
        parts.insert(0, f"t = {tau:9.2f} tau")
    if detail >= 2:
        parts[0:0] = [f"step {state.step:>9d}", f"E_k/N = {ke:8.2e}"]
    return "  ".join(parts)


def bar_layout(width: int) -> dict:
    """Column widths of the live bars on a terminal ``width`` characters wide: the most detail
    that leaves the run name MIN_RUN_WIDTH and the bar MIN_BAR_WIDTH, the rest to both."""
    probe = LogState()
    for detail in (2, 1, 0):
        info = len(_info(probe, float("nan"), detail))
        fixed = STAGE_WIDTH + PERCENT_WIDTH + ELAPSED_WIDTH + info + 5  # + one space between 6 columns
        spare = width - fixed - MIN_BAR_WIDTH
        if spare >= MIN_RUN_WIDTH or detail == 0:
            run = max(1, min(RUN_WIDTH, spare))
            bar = max(1, min(MAX_BAR_WIDTH, width - fixed - run))
            return {"run": run, "bar": bar, "info": info, "detail": detail}
    raise AssertionError("unreachable")


class RunProgress:
    """On a terminal: one bar per running run (run, stage, bar, percentage, step, simulated
    time, E_k per grain, ETA of the stage, elapsed), the columns cut to the terminal's width.
    ``expected``: {run folder: {stage label: steps}} for stages whose length the plan knows
    better than their cap (the pour)."""

    def __init__(self, console, expected: dict[str, dict[str, int]] | None = None):
        self.expected = expected or {}
        self.layout = lay = bar_layout(console.width)
        fixed = lambda w: Column(width=w, no_wrap=True, overflow="ellipsis")  # noqa: E731
        self.bars = Progress(TextColumn("{task.fields[run]}", table_column=fixed(lay["run"])),
                             TextColumn("{task.fields[stage]}", table_column=fixed(STAGE_WIDTH)),
                             BarColumn(bar_width=lay["bar"]),
                             TextColumn("{task.percentage:>5.1f}%", table_column=fixed(PERCENT_WIDTH)),
                             TextColumn("{task.fields[info]}", table_column=fixed(lay["info"])),
                             TimeElapsedColumn(table_column=fixed(ELAPSED_WIDTH)), console=console, expand=False)
        self.tasks: dict[str, tuple[int, float, str]] = {}
        self.lock = threading.Lock()

    def __enter__(self):
        self.bars.__enter__()
        return self

    def __exit__(self, *exc):
        return self.bars.__exit__(*exc)

    def update(self, run: str, state: LogState) -> None:
        stage, fraction = progress(state, self.expected.get(run))
        with self.lock:
            if run not in self.tasks:
                name = run if len(run) <= self.layout["run"] else run[: self.layout["run"] - 1] + "~"
                self.tasks[run] = (self.bars.add_task("", total=100, run=name, stage="", info=""), time.monotonic(), "")
            task, started, last_stage = self.tasks[run]
            if stage != last_stage:
                started = time.monotonic()
                self.tasks[run] = (task, started, stage)
            info = _info(state, stage_eta(time.monotonic() - started, fraction), self.layout["detail"])
            self.bars.update(task, completed=100 * fraction, stage=stage, info=info)


class LineProgress:
    """Off a terminal (a log file, a batch job's output): one plain line per run when it enters
    a stage, when it ends, and every ``every`` seconds in between:

        granwall progress: demo_v+0.1-561b0b5461 stage relax 42.0% step 812000 t = 81.20 tau E_k/N = 3.1e-07 mgd ETA 2 min

    ``expected`` as for RunProgress; ``clock`` (seconds) is replaceable for tests."""

    def __init__(self, stream, expected: dict[str, dict[str, int]] | None = None, every: float = LINE_EVERY,
                 clock=time.monotonic):
        self.stream, self.expected, self.every, self.clock = stream, expected or {}, every, clock
        self.runs: dict[str, dict] = {}  # run: {stage, started, last, done}
        self.lock = threading.Lock()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def update(self, run: str, state: LogState) -> None:
        stage, fraction = progress(state, self.expected.get(run))
        now = self.clock()
        with self.lock:
            seen = self.runs.get(run)
            if seen is None or seen["stage"] != stage:
                seen = self.runs[run] = {"stage": stage, "started": now, "last": None, "done": False}
            due = seen["last"] is None or now - seen["last"] >= self.every or (state.done and not seen["done"])
            if not due:
                return
            seen["last"], seen["done"] = now, state.done
            self.stream.write(self.line(run, stage, fraction, state, stage_eta(now - seen["started"], fraction)) + "\n")
            self.stream.flush()

    @staticmethod
    def line(run: str, stage: str, fraction: float, state: LogState, eta: float) -> str:
        """One line; simulated time and E_k only once the log has a thermo row."""
        head = f"granwall progress: {run} stage {stage}"
        tau = f" t = {state.thermo['Time']:.2f} tau" if "Time" in state.thermo else ""
        if state.done:
            return f"{head} done at step {state.step}{tau}"
        ke = f" E_k/N = {state.thermo['v_ke_pp']:.2e} mgd" if "v_ke_pp" in state.thermo else ""
        return f"{head} {100 * fraction:.1f}% step {state.step}{tau}{ke} ETA {_fmt(eta)}"


def live_progress(console, expected: dict[str, dict[str, int]] | None = None):
    """Bars on a terminal, plain lines (to the console's file) anywhere else."""
    if console.is_terminal:
        return RunProgress(console, expected)
    return LineProgress(console.file, expected)


def expected_steps(campaign) -> dict[str, dict[str, int]]:
    """{packing folder: {"fill": steps}}: each pour's length as the plan estimates it
    (granwall.model.plan.stage_time: the pour, and a layered pour's settling), for the progress
    of the fill by simulated time."""
    from granwall.model.plan import stage_time
    from granwall.model.schema import Fill

    out = {}
    for run in campaign.runs:
        fills = [s for s in run.scene.protocol if isinstance(s, Fill)]
        if fills:
            out[run.packing_folder] = {"fill": round(stage_time(run.scene, fills[0], typical=True) / run.scene.timestep)}
    return out


def _fmt(seconds: float) -> str:
    if seconds != seconds:
        return "--"
    return f"{seconds / 60:.0f} min" if seconds > 90 else f"{seconds:.0f} s"
