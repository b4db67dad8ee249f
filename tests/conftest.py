"""Shared test setup: the local Slurm fixture and small real-LAMMPS scenes."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

pytest_plugins = ["slurm_cluster"]
