"""zeta = Ft / (mu Fn) at every stage end, in the paper's three regions (Fig. 10): bulk pair contacts,
wall contacts in the middle of the pile and at its top (observables.ZetaRegions)."""

from __future__ import annotations

from granwall.analysis import observables as obs
from granwall.analysis.observe.base import Observable, State


class Zeta(Observable):
    """zeta histograms (bins of observables.ZETA_EDGES) and summaries per region; the histograms are kept
    for the figures in ``c.zeta`` (run -> label -> region -> histogram)."""

    name = "zeta"
    reads = frozenset({"atoms", "pairs"})
    tables = {"zeta_hist": "one row per ζ bin of a region at a stage end",
              "zeta_summary": "one row per region and stage end: ζ statistics"}
    columns = {
        ("zeta_summary", "n"): ("", "contacts in the region"),
        ("zeta_summary", "mean"): ("", "mean ζ"), ("zeta_summary", "median"): ("", "median ζ"),
        ("zeta_summary", "coulomb_fraction"): ("", "fraction of contacts at the Coulomb criterion, ζ > 0.99"),
        ("zeta_hist", "bin_lo"): ("", "ζ bin lower edge"), ("zeta_hist", "bin_hi"): ("", "ζ bin upper edge"),
        ("zeta_hist", "density"): ("", "P(ζ): count / (contacts × bin width)"),
    }
    regions = obs.ZetaRegions()

    def prepare(self, run: str, setup, c) -> None:
        c.zeta.setdefault(run, {})

    def per_state(self, state: State, c) -> None:
        panels = c.zeta[state.run][state.label] = {}
        sets = obs.zeta_sets(state.pairs, state.atoms, state.setup, state.z0, self.regions)
        for region, zeta in sets.items():
            hist = obs.histogram(zeta, obs.ZETA_EDGES)
            panels[region] = hist
            key = state.key | {"region": region}
            c.add("zeta_hist", [key | r for r in hist.to_dict("records")])
            c.add("zeta_summary", key | obs.zeta_summary(zeta, self.regions.coulomb))
