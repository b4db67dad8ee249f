"""granwall: LAMMPS decks, runs and analyses of granular packings with moving side walls."""

__version__ = "0.1.0"
