"""How the figures across runs (Figs. 4 and 6, the series) tell their states apart, with a legend of
a few entries however many runs there are.

A run's name carries its campaign's sweep point (granwall.model.campaign: ``<campaign>_v+0.01_dz1.6_
dt0.0001-<hash>``; also stoptime, muwall, kt, gammat, ... whatever the campaign sweeps). Every swept
field that differs among the runs drawn, other than the wall velocity and the seed (replicates are one
state), makes a run's *state*; the wall velocity v_s gets a colour, each state a symbol (a marker for
points, a line style for lines), and a flagged state (the report's section Flags) is drawn open (points)
or crossed (lines). The legend lists each colour, each symbol and the flag once.
"""

from __future__ import annotations

import re

import matplotlib
from matplotlib.lines import Line2D

HASH = re.compile(r"-[0-9a-f]{10}$")
MARKERS = "osD^vP*Xh<>p"
LINES = ["-", "--", "-.", ":", (0, (5, 1, 1, 1)), (0, (3, 1, 1, 1, 1, 1)), (0, (1, 3)), (0, (8, 2))]
#: How a swept field's short name reads in a legend (model.campaign._SHORT and the fields' own names).
FIELDS = {"dz": "Δz = {} d", "dt": "dt = {} τ", "stoptime": "stop over {} τ", "t": "t_s = {} τ",
          "muwall": "μ_w = {}", "mu": "μ = {}", "kt": "kt = {}", "gammat": "γt = {}", "gamman": "γn = {}",
          "kn": "kn = {}", "N": "N = {}", "R": "R = {} d", "layers": "{} layers", "model": "{}"}
FLAGGED = "flagged state (⚠, the report's section Flags)"


def tokens(name: str) -> list[str]:
    """The parts of a run's name: its campaign, then one per swept field (the hash left off)."""
    return HASH.sub("", str(name)).split("_")


def _is_velocity(token: str) -> bool:
    return bool(re.fullmatch(r"v[+-][0-9.e+-]+", token))


def readable(token: str) -> str:
    """A swept field's token as a legend reads it: 'dz1.6' -> 'Δz = 1.6 d', 'modelhertz' -> 'hertz'."""
    m = re.fullmatch(r"([A-Za-z]+?)([-+]?[0-9].*|default)", token)
    if token.startswith("model") and len(token) > len("model"):
        return FIELDS["model"].format(token[len("model"):])
    if not m or m.group(1) not in FIELDS:
        return token
    if m.group(1) == "stoptime" and m.group(2) == "0":
        return "stopped at once"
    return FIELDS[m.group(1)].format(m.group(2))


def swept(runs: dict[str, float | None]) -> dict[str, str]:
    """Each run's state: the swept fields of its name that differ among the motion runs of ``runs``
    ({name: wall velocity, None or nan for a packing}), but v_s and the seed, readable ('Δz = 1.6 d,
    dt = 0.0001 τ'); 'original packing' for a packing run, '' where none differ."""
    split = {n: tokens(n) for n, v in runs.items() if v is not None and v == v}
    common = set.intersection(*(set(t) for t in split.values())) if split else set()
    out = {name: "original packing" for name in runs if name not in split}
    for name, parts in split.items():
        kept = [p for p in parts[1:] if p not in common and not _is_velocity(p) and not p.startswith("seed")]
        out[name] = ", ".join(readable(p) for p in kept)
    return out


def palette(n: int) -> list:
    """``n`` distinct colours: tab10's while they last, else evenly spaced along viridis."""
    if n <= 10:
        return list(matplotlib.colormaps["tab10"].colors[:n])
    return [matplotlib.colormaps["viridis"](i / (n - 1)) for i in range(n)]


def velocity_label(v) -> str:
    return "original packing" if v is None or v != v else rf"$v_s = {v:+.3g}\,d/\tau$"


class Styles:
    """Colours (by v_s), symbols (by state) and the legend of one figure's runs.
    runs: {run name: wall velocity (None for a packing)}."""

    def __init__(self, runs: dict[str, float | None]):
        self.state = swept(runs)
        velocities = sorted({v for v in runs.values() if v is not None and v == v}, key=lambda v: (v < 0, abs(v)))
        self.colours = dict(zip(velocities, palette(len(velocities))))
        states = list(dict.fromkeys(s for s in self.state.values() if s != "original packing"))
        self.symbols = {s: i for i, s in enumerate(states)}
        self.runs = runs

    def colour(self, name: str):
        """The colour of the run's v_s (black: a packing)."""
        return self.colours.get(self.runs.get(name), "k")

    def state_colour(self, name: str):
        """A colour of the run's state (where v_s is the x axis already)."""
        palette = matplotlib.colormaps["tab10"].colors
        return palette[self.symbols.get(self.state.get(name, ""), 0) % len(palette)]

    def marker(self, name: str) -> str:
        return MARKERS[self.symbols.get(self.state.get(name, ""), 0) % len(MARKERS)]

    def line(self, name: str):
        return LINES[self.symbols.get(self.state.get(name, ""), 0) % len(LINES)]

    def colour_legend(self, kind: str) -> tuple[list, list[str]]:
        """Proxy handles and labels: the original packing, then one per v_s colour."""
        handles, labels = [], []
        if any(s == "original packing" for s in self.state.values()):
            handles.append(Line2D([], [], color="k", lw=1.5))
            labels.append("original packing")
        for v, colour in self.colours.items():
            handles.append(Line2D([], [], color=colour, lw=2.5 if kind == "line" else 0,
                                  marker=None if kind == "line" else "s", ms=7))
            labels.append(velocity_label(v))
        return handles, labels

    def symbol_legend(self, kind: str, flagged: bool, room: int, coloured: bool = False) -> tuple[list, list[str]]:
        """Proxy handles and labels: one per state symbol ('marker' or 'line'; in its state colour where
        ``coloured``), then the flag; at most ``room``."""
        handles, labels = [], []
        states = [s for s in self.symbols if s] if len(self.symbols) > 1 or coloured else []
        shown = states if len(states) <= room - flagged else states[:room - flagged - 1]
        palette = matplotlib.colormaps["tab10"].colors
        for s in shown:
            i = self.symbols[s]
            colour = palette[i % len(palette)] if coloured else "0.3"
            handles.append(Line2D([], [], color=colour, lw=1.2 if kind == "line" else 0,
                                  ls=LINES[i % len(LINES)] if kind == "line" else "none",
                                  marker=None if kind == "line" else MARKERS[i % len(MARKERS)]))
            labels.append(s)
        if len(shown) < len(states):
            handles.append(Line2D([], [], lw=0))
            labels.append(f"+{len(states) - len(shown)} more states (run names)")
        if flagged:
            handles.append(Line2D([], [], color="0.3", lw=0, marker="o" if kind != "line" else "x", mfc="none", ms=7))
            labels.append(FLAGGED)
        return handles, labels


def place(ax, styles: Styles, kind: str, flagged: bool, symbols_ax=None, max_entries: int = 10) -> None:
    """The colour legend right of ``ax`` (top) and the symbol legend right of ``symbols_ax`` (bottom of
    ``ax`` where None): never over the data, each of at most ``max_entries`` entries."""
    handles, labels = styles.colour_legend(kind)
    if len(handles) > max_entries:  # say what is left out rather than drop it silently
        left = len(handles) - max_entries + 1
        handles, labels = handles[:max_entries - 1] + [Line2D([], [], lw=0)], \
            labels[:max_entries - 1] + [f"+{left} more wall velocities (run names)"]
    first = ax.legend(handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    handles, labels = styles.symbol_legend(kind, flagged, max_entries)
    if not handles:
        return
    title = "the swept fields" if len(labels) > flagged else None
    if symbols_ax is None or symbols_ax is ax:
        ax.add_artist(first)
        ax.legend(handles, labels, fontsize=7, loc="lower left", bbox_to_anchor=(1.02, 0.0), frameon=False,
                  title=title, title_fontsize=7)
    else:
        symbols_ax.legend(handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False,
                          title=title, title_fontsize=7)
