"""How a run that did not finish is reported: failed (RunError) or interrupted (RunInterrupted)."""

from __future__ import annotations


class RunError(RuntimeError):
    """A run that did not finish: which run, which stage, why."""

    def __init__(self, run: str, stage: str, reason: str):
        super().__init__(f"run {run} failed in stage '{stage}': {reason}")
        self.run, self.stage, self.reason = run, stage, reason


class RunInterrupted(RunError):
    """A run stopped by a signal (Ctrl-C, SIGTERM, SIGHUP): interrupted, to be resumed."""

    def __init__(self, run: str, stage: str, reason: str):
        RuntimeError.__init__(self, f"run {run} interrupted in stage '{stage}': {reason}; "
                                    "continue it with --resume")
        self.run, self.stage, self.reason = run, stage, reason
