"""The child process that runs one deck through the LAMMPS Python module, in the run's folder:
``python -m granwall.execute.worker DECK LOG [LAMMPS ARGS...]``.

It imports only ``granwall.execute.engine`` (the standard library and LAMMPS), so that a run
starts in ~0.1 s rather than the ~0.35 s of granwall's run-folder, schema and monitor modules
(docs/performance.md: what ``granwall exec`` adds to ``lmp -in``).
"""

from __future__ import annotations

import signal
import sys

from granwall.execute import engine


def run_deck(deck: str, log: str, extra: list[str]) -> int:
    """Run ``deck`` in the current folder, its log to ``log``; 1 (and the reason on stderr) when
    LAMMPS stops on an error."""
    lmp = engine.new_instance(log=log, extra=extra)
    try:
        lmp.file(deck)
    except Exception as exc:  # LAMMPS raises on its own errors; the log holds the ERROR line
        print(f"LAMMPS error: {exc}", file=sys.stderr)
        return 1
    finally:
        lmp.close()
    return 0


if __name__ == "__main__":
    # Ctrl-C stops LAMMPS at once (Python's handler would only raise after lmp.file() returns)
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    sys.exit(run_deck(sys.argv[1], sys.argv[2], sys.argv[3:]))
