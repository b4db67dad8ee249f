"""The coordination number Z: mean contacts per grain, rattlers left out, as a profile over z in the
bulk and at the wall, and its mean over the middle of the pile, at every stage end with an atoms and
a pairs dump.

A grain's contacts are the pairs of the pairs dump it belongs to (LAMMPS' pair/local lists the pairs
closer than the contact distance: overlapping grains, whatever the sign of fn; frozen base grains count
as partners) plus one for a side-wall contact (the atoms dump's wall_flag). Rattlers, grains with fewer
than RATTLER_CONTACTS contacts, carry no load: they are removed with their contacts, and again until none
is left (a grain held by a rattler alone becomes one too); Z is then the mean over the grains that remain.
These are the contact network's rattlers, not the kinetic ones of docs/rattlers.md. Only mobile grains
(type 1) are counted. Units: heights d; Z is a number of contacts.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from granwall.analysis import observables as obs
from granwall.analysis.observe.base import Observable, State

#: A grain with fewer contacts than this is a rattler (2: at least two contacts to be held in place).
RATTLER_CONTACTS = 2
#: "At the wall": grain centres within this distance (d) of the side wall, the first layer.
WALL_LAYER = 1.0
#: "Bulk": grain centres at least this far (d) from the side wall, as for zeta (observables.ZetaRegions).
BULK_MARGIN = obs.ZetaRegions().wall_margin
#: The pile's middle (fractions of the height above the base) the summary averages over, as for zeta.
MIDDLE = obs.ZetaRegions().middle


def contact_counts(atoms: pd.DataFrame, pairs: pd.DataFrame | None, rattlers: np.ndarray | None = None) -> np.ndarray:
    """Contacts of each grain of ``atoms`` (in its row order): pair contacts plus a side-wall contact,
    the contacts with grains marked in ``rattlers`` (a mask over the rows) left out."""
    ids = atoms["id"].to_numpy()
    counts = (atoms["wall_flag"].to_numpy() > 0).astype(int) if "wall_flag" in atoms else np.zeros(len(ids), int)
    if pairs is None or not len(pairs):
        return counts
    i = np.searchsorted(ids, pairs["id1"].to_numpy())
    j = np.searchsorted(ids, pairs["id2"].to_numpy())
    if rattlers is not None:
        keep = ~(rattlers[i] | rattlers[j])
        i, j = i[keep], j[keep]
    return counts + np.bincount(i, minlength=len(ids)) + np.bincount(j, minlength=len(ids))


def find_rattlers(atoms: pd.DataFrame, pairs: pd.DataFrame | None) -> tuple[np.ndarray, np.ndarray]:
    """(rattler mask, contacts without the rattlers) over the rows of ``atoms`` (sorted by id, as
    dumps.read_atoms gives them): mobile grains with fewer than RATTLER_CONTACTS contacts, removed
    until none is left."""
    mobile = atoms["type"].to_numpy() == 1
    rattlers = np.zeros(len(atoms), bool)
    while True:
        counts = contact_counts(atoms, pairs, rattlers)
        new = mobile & ~rattlers & (counts < RATTLER_CONTACTS)
        if not new.any():
            return rattlers, counts
        rattlers |= new


def regions(atoms: pd.DataFrame, setup: obs.Setup) -> dict[str, np.ndarray]:
    """{"bulk", "wall"}: masks of the mobile grains at least BULK_MARGIN from the side wall and within
    WALL_LAYER of it."""
    r = np.hypot(atoms["x"].to_numpy(), atoms["y"].to_numpy())
    mobile = atoms["type"].to_numpy() == 1
    return {"bulk": mobile & (r < setup.radius - BULK_MARGIN), "wall": mobile & (r >= setup.radius - WALL_LAYER)}


def profile(z: np.ndarray, rattlers: np.ndarray, counts: np.ndarray, slab: float, slabs: int) -> pd.DataFrame:
    """Per slab of thickness ``slab`` (d; slab k holds (k-1) slab <= z < k slab, as the stress profiles):
    grains, rattlers, contacts of the others and their mean Z (NaN where no grain is left)."""
    k = np.clip((z // slab).astype(int), 0, slabs - 1)
    grains = np.bincount(k, minlength=slabs)
    ratt = np.bincount(k, weights=rattlers, minlength=slabs).astype(int)
    contacts = np.bincount(k, weights=np.where(rattlers, 0, counts), minlength=slabs).astype(int)
    held = grains - ratt
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(held > 0, contacts / np.maximum(held, 1), np.nan)
    slab_no = np.arange(1, slabs + 1)
    return pd.DataFrame({"slab": slab_no, "z": (slab_no - 0.5) * slab, "grains": grains, "rattlers": ratt,
                         "contacts": contacts, "coordination": mean})


def summary(z: np.ndarray, rattlers: np.ndarray, counts: np.ndarray, setup: obs.Setup, z0: float) -> dict:
    """Grains, rattlers, rattler fraction and Z over the middle of the pile (MIDDLE of z0 - base top)."""
    f = (z - setup.base_top) / (z0 - setup.base_top)
    sel = (f >= MIDDLE[0]) & (f < MIDDLE[1])
    held = sel & ~rattlers
    n = int(sel.sum())
    return {"grains": n, "rattlers": int((sel & rattlers).sum()),
            "rattler_fraction": float((sel & rattlers).sum() / n) if n else np.nan,
            "coordination": float(counts[held].mean()) if held.any() else np.nan}


class Coordination(Observable):
    """The coordination profile and summary of every stage end that has a pairs dump."""

    name = "coordination"
    reads = frozenset({"atoms", "pairs"})
    tables = {"coordination": "one row per slab and region (bulk, wall) at a stage end: the coordination "
                              "number Z, rattlers left out",
              "coordination_summary": "one row per region (bulk, wall) and stage end: Z over the middle half "
                                      "of the pile"}
    columns = {
        ("coordination", "slab"): ("", "slab index (1 = bottom), as in profiles"),
        ("coordination", "z"): ("d", "slab centre height"),
        ("coordination", "grains"): ("", "mobile grains of the region with their centre in the slab"),
        ("coordination", "rattlers"): ("", "of them, rattlers: fewer than 2 contacts, removed until none is left"),
        ("coordination", "contacts"): ("", "contacts of the other grains (pairs and the side wall; none with a "
                                           "rattler)"),
        ("coordination", "coordination"): ("", "Z = contacts / (grains − rattlers)"),
        ("coordination_summary", "grains"): ("", "mobile grains of the region in the middle half of the pile"),
        ("coordination_summary", "rattlers"): ("", "of them, rattlers (fewer than 2 contacts)"),
        ("coordination_summary", "rattler_fraction"): ("", "rattlers / grains"),
        ("coordination_summary", "coordination"): ("", "mean contacts per grain, rattlers left out"),
    }

    def per_state(self, state: State, c) -> None:
        if state.pairs is None:
            return
        atoms = state.atoms
        rattlers, counts = find_rattlers(atoms, state.pairs)
        z = atoms["z"].to_numpy()
        mobile = atoms["type"].to_numpy() == 1
        slabs = max(int(z[mobile].max(initial=0.0) // state.setup.slab) + 1, 1)
        for region, mask in regions(atoms, state.setup).items():
            key = state.key | {"region": region}
            prof = profile(z[mask], rattlers[mask], counts[mask], state.setup.slab, slabs)
            c.add("coordination", [key | r for r in prof.to_dict("records")])
            c.add("coordination_summary", key | summary(z[mask], rattlers[mask], counts[mask], state.setup, state.z0))
