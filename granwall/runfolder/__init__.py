"""The run folder: one object owns a run's files, parameters, typed manifest and states.

In the spirit of signac's ``Job``: :class:`RunFolder` alone knows the file names of a run
folder, reads and writes its manifest (validated on every read, written atomically), its
parameters (a validated Scene), its lock and its outputs. Running writes through it; status,
analysis, study and batch only ask it. A damaged file makes that one run ``damaged``.
"""

from granwall.runfolder.files import DamagedFile, RunFolderError
from granwall.runfolder.folder import RunFolder
from granwall.runfolder.identity import Identity, deck_commands, identity
from granwall.runfolder.manifest import Manifest, RunFailure, StageResult, quiescence_words
from granwall.runfolder.outdir import Outdir

__all__ = ["DamagedFile", "Identity", "Manifest", "Outdir", "RunFailure", "RunFolder", "RunFolderError",
           "StageResult", "deck_commands", "identity", "quiescence_words"]
