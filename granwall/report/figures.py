"""Figures in the style of Landry & Grest, PRE 69, 031303: Fig. 1 (snapshot), Figs. 2-5, 7
(sigma_zz profiles, mg/d^2, against height z, d), Fig. 6 (Janssen length and kappa against wall
velocity), Figs. 8-9 (dz histograms and r-z maps), Fig. 10 (zeta distributions), plus the force
balance, the pile height over the wall movement and, for downward moves, the stress near the
base against travel and time (log axes: it grows by orders of magnitude, and never shares axes
with upward moves or the original packing). Each function saves PNG and PDF.
"""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib
import matplotlib.cm  # noqa: F401 - ScalarMappable for the colour bars
import matplotlib.colors  # noqa: F401

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from granwall.analysis import fits  # noqa: E402
from granwall.report import states  # noqa: E402

SIGMA_LABEL = r"$\sigma_{zz}$ ($mg/d^2$)"
Z_LABEL = r"$z$ ($d$)"
ZETA_STYLES = {"bulk": "-", "wall": "--", "wall_top": "-."}
ZETA_NAMES = {"bulk": "bulk", "wall": "wall", "wall_top": "wall top"}


#: The formats every figure is written in: PNG (150 dpi) always, PDF when the analysis asks for it
#: (``granwall analyze --pdf``: vector figures, ~1.5x the drawing time). Set by report.analyze.
FORMATS: tuple[str, ...] = ("png", "pdf")


def save(fig, stem: Path) -> list[Path]:
    """Write ``stem``.png (150 dpi) and, with "pdf" in FORMATS, ``stem``.pdf; close the figure;
    return the paths."""
    paths = [stem.parent / f"{stem.name}.{ext}" for ext in FORMATS]  # names hold dots
    fig.tight_layout()
    for p in paths:
        fig.savefig(p, dpi=150)
    plt.close(fig)
    return paths


def velocity_text(v: float | None) -> str:
    """'v_s = 1e-2 d/tau' for a legend or title; 'packing' for None."""
    return "original packing" if v is None else rf"$v_s = {v:.3g}\,d/\tau$"


def snapshot(panels: list[tuple[str, object]], initial, radius: float, stem: Path,
             band: float = 10.0, slice_half: float = 1.0) -> list[Path]:
    """Fig. 1: side views (x, z) of the slice |y| < slice_half (d) of each (title, Snapshot);
    mobile grains coloured by alternating bands of initial height (``band`` d wide), base grains blue."""
    start = dict(zip(initial.ids, initial.positions[:, 2]))
    fig, axes = plt.subplots(1, len(panels), figsize=(2.2 * len(panels) + 1, 6), sharey=True, squeeze=False)
    for ax, (title, snap) in zip(axes[0], panels):
        sel = np.abs(snap.positions[:, 1]) < slice_half
        z_init = np.array([start.get(i, np.nan) for i in snap.ids[sel]])
        colour = np.where(np.floor(np.nan_to_num(z_init) / band) % 2 == 0, "tab:red", "tab:green")
        colour = np.where(snap.types[sel] == 2, "tab:blue", colour)
        circles = [Circle((x, z), r) for x, z, r in zip(snap.positions[sel, 0], snap.positions[sel, 2],
                                                        snap.radius[sel])]
        ax.add_collection(PatchCollection(circles, facecolors=colour, edgecolors="k", linewidths=0.2))
        ax.axvline(-radius, color="0.3")
        ax.axvline(radius, color="0.3")
        ax.set_xlim(-radius - 0.5, radius + 0.5)
        ax.set_ylim(0, max(snap.positions[:, 2].max() + 2, 5))
        ax.set_aspect("equal")
        panel_title(ax, title)
        ax.set_xlabel(r"$x$ ($d$)")
    axes[0][0].set_ylabel(Z_LABEL)
    return save(fig, stem)


#: The paper's landmarks of wall travel (d) for the profiles during the movement (Figs. 2, 3, 7).
LANDMARKS = (0.0, 0.1, 0.3, 0.6, 1.6, 5.0)
#: A legend with more entries than this covers the plot: the series are drawn by colour instead.
MAX_LEGEND = 10


def profiles(curves: list[dict], stem: Path, title: str = "", base_top: float | None = None) -> list[Path]:
    """Figs. 2-5, 7 (profiles_figure), saved."""
    return save(profiles_figure(curves, title, base_top), stem)


def profiles_figure(curves: list[dict], title: str = "", base_top: float | None = None):
    """Figs. 2-5, 7: sigma_zz against z. Each curve: {z, sigma_zz, label} and optional ``fit``
    {model: ProfileFit} with ``fit_model`` naming the one to draw (default "janssen"; None: none):
    Janssen dotted, Vanel-Clement dashed, over the fitted range, its parameters +- standard errors
    in the legend; an undetermined fit (fits.undetermined_params) is named, not drawn. The frozen
    base (z < base_top, d) is grey. Curves with source "series" and a ``travel`` (d) are the
    movement's: those nearest the paper's LANDMARKS are drawn coloured by travel (a colour bar, no
    legend entries), and the whole series as a map of sigma_zz over z and travel beside them. The
    legend (stage ends and fits) sits below the axes, never over the data."""
    series = [c for c in curves if c.get("source") == "series" and c.get("travel") is not None]
    others = [c for c in curves if not (c.get("source") == "series" and c.get("travel") is not None)]
    if others and all("run" in c for c in others) and not series:
        return _runs_profiles(others, title, base_top)
    fig, axes = plt.subplots(1, 2 if series else 1, figsize=(11.5 if series else 6.4, 5.2), squeeze=False)
    ax = axes[0][0]
    if base_top:
        ax.axvspan(0, base_top, color="0.9", zorder=0)
    for c in others:
        line, = ax.plot(c["z"], c["sigma_zz"], marker="o", ms=2.5, lw=1, label=c["label"])
        model = c.get("fit_model", "janssen")
        fit = (c.get("fit") or {}).get(model) if model else None
        if isinstance(fit, fits.ProfileFit):
            _draw_fit(ax, fit, line.get_color())
    if series:
        _landmarks(fig, ax, series)
        _series_map(fig, axes[0][1], series, base_top)
    ax.set_xlabel(Z_LABEL)
    ax.set_ylabel(SIGMA_LABEL)
    ax.set_ylim(bottom=0)
    panel_title(ax, title, 10)
    handles, labels = ax.get_legend_handles_labels()
    note = None
    if len(labels) > MAX_LEGEND:      # many runs (fig04): the fits' parameters stay in fig05 and the fits table
        kept = [(h, t) for h, t in zip(handles, labels) if not t.startswith(("Janssen fit", "Vanel-Clement fit"))]
        note = "dotted / dashed: each curve's fit (parameters: fig05_fits_<run>, fits table)" if len(kept) < len(labels) else None
        handles, labels = [h for h, _ in kept], [t for _, t in kept]
    if handles:
        ax.legend(handles, labels, fontsize=6.5, loc="upper left", bbox_to_anchor=(0.0, -0.13),
                  ncol=3 if len(labels) > 6 else 2, frameon=False, title=note, title_fontsize=6.5)
    return fig


def _runs_profiles(curves: list[dict], title: str, base_top: float | None):
    """Fig. 4: the final profile of each of many runs (each curve with its ``run``, ``wall_velocity``,
    ``flagged``): colour v_s, line style the other swept fields (travel, dt, stop, ...), crosses a
    flagged state, the original packings black; the legends right of the axes list each colour and
    style once. The fits are in fig05_fits_<run> and the fits table."""
    fig, ax = plt.subplots(figsize=(9.6, 5.2))
    if base_top:
        ax.axvspan(0, base_top, color="0.9", zorder=0)
    styles = states.Styles({c["run"]: c.get("wall_velocity") for c in curves})
    for c in curves:
        packing = styles.state.get(c["run"]) == "original packing"
        z = np.asarray(c["z"], float)
        ax.plot(z, c["sigma_zz"], ls="-" if packing else styles.line(c["run"]), color=styles.colour(c["run"]),
                lw=1.6 if packing else 1.1, marker="x" if c.get("flagged") else None, markevery=max(1, len(z) // 10),
                ms=5)
    ax.set_xlabel(Z_LABEL)
    ax.set_ylabel(SIGMA_LABEL)
    ax.set_ylim(bottom=0)
    panel_title(ax, title + " (fits: fig05_fits_<run>, fits table)", 10)
    states.place(ax, styles, "line", any(c.get("flagged") for c in curves), max_entries=MAX_LEGEND)
    return fig


def _travel_norm(series: list[dict]):
    travels = np.array([abs(c["travel"]) for c in series], dtype=float)
    floor = max(travels[travels > 0].min(), 1e-4) if (travels > 0).any() else 1e-4
    return matplotlib.colors.LogNorm(vmin=floor, vmax=max(travels.max(), floor * 10)), np.maximum(travels, floor)


def landmark_curves(series: list[dict]) -> list[dict]:
    """The series profile nearest each landmark travel the movement reaches (|travel|, d), each once."""
    travels = np.array([abs(c["travel"]) for c in series], dtype=float)
    picked: list[int] = []
    for mark in LANDMARKS:
        if mark <= travels.max() * 1.05:
            i = int(np.argmin(np.abs(travels - mark)))
            picked += [] if i in picked else [i]
    return [series[i] for i in picked]


def _landmarks(fig, ax, series: list[dict]) -> None:
    norm, _ = _travel_norm(series)
    cmap = plt.get_cmap("viridis")
    for c in landmark_curves(series):
        ax.plot(c["z"], c["sigma_zz"], lw=1.2, color=cmap(norm(max(abs(c["travel"]), norm.vmin))))
    bar = fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, pad=0.02)
    bar.set_label(r"during the movement: wall travel $\Delta z$ ($d$), at " +
                  ", ".join(f"{m:g}" for m in LANDMARKS), fontsize=7)


def _series_map(fig, ax, series: list[dict], base_top: float | None) -> None:
    """sigma_zz over travel (log axis: the drop is fast) and z, every profile of the movement."""
    _, travels = _travel_norm(series)
    order = np.argsort(travels)
    z = np.asarray(series[order[0]]["z"], dtype=float)
    grid = np.array([np.interp(z, np.asarray(series[i]["z"], float), np.asarray(series[i]["sigma_zz"], float),
                               left=np.nan, right=np.nan) for i in order])
    mesh = ax.pcolormesh(travels[order], z, grid.T, shading="nearest", cmap="magma")
    ax.set_xscale("log")
    for mark in LANDMARKS[1:]:
        if mark <= travels.max() * 1.05:
            ax.axvline(mark, color="w", lw=0.6, ls="--")
    if base_top:
        ax.axhspan(0, base_top, color="0.8")
    ax.set_xlabel(r"wall travel $\Delta z$ ($d$)")
    ax.set_ylabel(Z_LABEL)
    panel_title(ax, "the whole movement (dashed: the landmarks)", 9)
    fig.colorbar(mesh, ax=ax, pad=0.02).set_label(SIGMA_LABEL, fontsize=8)


def legend_problems(fig) -> list[str]:
    """What makes a figure's legends unreadable: more than MAX_LEGEND entries, or a legend over
    the plotted area of any axes (display coordinates, after drawing). Every legend counts, also a
    second one an axes keeps beside its own."""
    from matplotlib.legend import Legend  # noqa: PLC0415

    fig.canvas.draw()
    problems = []
    panels = [a for a in fig.axes if a.get_label() != "<colorbar>"]
    legends = list(fig.legends) + [c for ax in fig.axes for c in ax.get_children() if isinstance(c, Legend)]
    for legend in dict.fromkeys(legends):
        n = len(legend.get_texts())
        if n > MAX_LEGEND:
            problems.append(f"legend of {n} entries (> {MAX_LEGEND})")
        box = legend.get_window_extent()
        problems += [f"legend over the axes '{a.get_title()[:40]}'" for a in panels if box.overlaps(a.bbox)]
    return problems


FIT_STYLES = {"janssen": ":", "vanel_clement": "--"}


def fit_label(fit) -> str:
    """Legend text of a fit: its form and parameters +- standard errors, or 'undetermined'."""
    name = {"janssen": "Janssen", "vanel_clement": "Vanel-Clement"}[fit.model]
    bad = fits.undetermined_params(fit)
    if bad:
        names = ", ".join("l" if b == "janssen_length" else b for b in bad)
        return f"{name} fit undetermined ({names}: standard error > value)"
    text = rf"{name} fit, $l$ = {fit.params['janssen_length']:.3g} $\pm$ {fit.stderr['janssen_length']:.2g} $d$"
    if "a" in fit.params:
        text += rf", $a$ = {fit.params['a']:.3g} $\pm$ {fit.stderr['a']:.2g} $d$"
    return text + rf", $\kappa$ = {fit.kappa:.2f} $\pm$ {fit.kappa_stderr:.2f}"


def _draw_fit(ax, fit, colour) -> None:
    """The fitted curve over its range up to z0 (a determined fit), or only its legend entry."""
    if fits.undetermined_params(fit):
        ax.plot([], [], FIT_STYLES[fit.model], color=colour, lw=0, label=fit_label(fit))
        return
    z = np.linspace(fit.z_range[0], fit.fixed["z0"], 100)
    depth = fit.fixed["z0"] - z
    if fit.model == "janssen":
        model = fits.janssen(depth, fit.params["janssen_length"], fit.fixed["rho_g"])
    else:
        model = fits.vanel_clement(depth, fit.params["a"], fit.params["janssen_length"], fit.fixed["rho_g"])
    ax.plot(z, model, FIT_STYLES[fit.model], color=colour, lw=1.5, label=fit_label(fit))


#: The paper's Fig. 6 points it gives in numbers (Sec. III): |v_s| (d/tau) -> kappa; l/R = 1/(2 kappa mu_w).
PAPER_KAPPA = {0.1: 0.44, 5e-4: 0.63}
#: The paper's wall friction mu_w, which turns its kappa = R / (2 mu_w l) into l/R.
PAPER_MU_WALL = 0.5


def kappa_plot(rows: list[dict], stem: Path) -> list[Path]:
    """Fig. 6 (kappa_figure), saved."""
    return save(kappa_figure(rows), stem)


def kappa_figure(rows: list[dict]):
    """Fig. 6: the scaled Janssen length l/R and kappa against |v_s| (d/tau), with standard errors;
    each state (every swept field but v_s and the seed: travel, dt, stop, mu_w, ...) its own colour and
    marker, a flagged state open; the paper's two quoted values (R = 10 d) as open black squares.
    rows: {run, wall_velocity, janssen_length, janssen_length_stderr, kappa, kappa_stderr, radius, flagged}."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8.2, 5.8), sharex=True)
    rows = [r for r in rows if r.get("janssen_length") is not None]
    styles = states.Styles({r.get("run", str(i)): r["wall_velocity"] for i, r in enumerate(rows)})
    for i, r in enumerate(rows):
        name = r.get("run", str(i))
        colour, marker = styles.state_colour(name), styles.marker(name)
        face = "none" if r.get("flagged") else colour
        radius = r.get("radius", np.nan)
        v = abs(r["wall_velocity"])
        a1.errorbar([v], [r["janssen_length"] / radius], yerr=[r.get("janssen_length_stderr", np.nan) / radius],
                    fmt=marker, color=colour, mfc=face, capsize=2)
        a2.errorbar([v], [r["kappa"]], yerr=[r.get("kappa_stderr", np.nan)], fmt=marker, color=colour, mfc=face,
                    capsize=2)
    v_paper, k_paper = list(PAPER_KAPPA), np.array(list(PAPER_KAPPA.values()))
    a1.plot(v_paper, 1.0 / (2.0 * k_paper * PAPER_MU_WALL), "s", mfc="none", color="k", ms=8)
    a2.plot(v_paper, k_paper, "s", mfc="none", color="k", ms=8)
    a1.set_ylabel(r"$l / R$")
    a2.set_ylabel(r"$\kappa = R / 2\mu_w l$")
    a2.set_xlabel(r"$|v_s|$ ($d/\tau$), upward moves")
    a2.set_xscale("log")
    handles, labels = styles.symbol_legend("marker", False, MAX_LEGEND, coloured=True)
    if handles:
        a1.legend(handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False,
                  title="each state (all swept fields but v_s)", title_fontsize=7)
    handles, labels = [Line2D([], [], color="k", lw=0, marker="s", mfc="none", ms=8)], ["paper (R = 10 d)"]
    if any(r.get("flagged") for r in rows):
        handles.append(Line2D([], [], color="0.3", lw=0, marker="o", mfc="none", ms=7))
        labels.append(states.FLAGGED + ": open")
    a2.legend(handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    a1.set_title("Fig. 6: after wall movement and relaxation", fontsize=10)
    return fig


def dz_figure(panels: list[dict], radius: float, stem: Path, title: str = "") -> list[Path]:
    """Figs. 8-9: per interval, a histogram of dz/d and an r-z map of the mean dz (d).
    Each panel: {label, hist (bin_lo, bin_hi, density), map (r_lo, r_hi, z_lo, z_hi, mean_dz)}."""
    fig, axes = plt.subplots(2, len(panels), figsize=(4 * len(panels), 6.5), squeeze=False)
    for col, p in enumerate(panels):
        h = p["hist"]
        ax = axes[0][col]
        ax.stairs(h["density"], np.append(h["bin_lo"].to_numpy(), h["bin_hi"].iloc[-1]), fill=True, alpha=0.7)
        ax.set_yscale("log")
        ax.set_xlabel(r"$\delta z / d$")
        ax.set_ylabel(r"$P(\delta z)$ ($1/d$)")
        panel_title(ax, p["label"])
        _dz_map(axes[1][col], p["map"], radius)
    fig.suptitle(title, fontsize=10)
    return save(fig, stem)


def _dz_map(ax, table, radius: float) -> None:
    ax.set_xlabel(r"initial $r$ ($d$)")
    ax.set_ylabel(r"initial $z$ ($d$)")
    if table is None or len(table) == 0:
        ax.text(0.5, 0.5, "no grains in range", transform=ax.transAxes, ha="center")
        return
    r = np.unique(np.append(table["r_lo"], table["r_hi"]))
    z = np.unique(np.append(table["z_lo"], table["z_hi"]))
    grid = table["mean_dz"].to_numpy().reshape(len(r) - 1, len(z) - 1)
    lim = np.nanmax(np.abs(grid)) if np.isfinite(grid).any() else 1.0
    mesh = ax.pcolormesh(r, z, grid.T, cmap="coolwarm", vmin=-lim, vmax=lim)
    ax.figure.colorbar(mesh, ax=ax, label=r"mean $\delta z$ ($d$)")
    ax.set_xlim(0, radius)


def panel_title(ax, text: str, fontsize: int = 9) -> None:
    """A panel's title, wrapped to the panel's width (wrap_title)."""
    width = ax.get_position().width * ax.figure.get_figwidth()  # inches
    ax.set_title(wrap_title(text, max(12, int(width * 72 / (0.6 * fontsize)))), fontsize=fontsize)


#: The characters a title breaks at, and the control characters they stand in as inside $...$.
_GLUE = str.maketrans({" ": "\0", "-": "\1", "_": "\2", ":": "\3"})
_UNGLUE = {ord(v): k for k, v in _GLUE.items()}


def wrap_title(text: str, chars: int) -> str:
    """``text`` in lines of at most ``chars`` characters where it can be: broken at spaces, and in a
    name without spaces (a run folder: 'packing-b0ac3fd2a1', 'demo_v+0.1-561b0b5461') after a
    '-', '_' or ':' between its parts, never inside a word part nor inside a $...$ (mathtext)."""
    parts = text.split("$")  # keep each $...$ on one line: its breaking characters stand in as controls
    glued = "$".join(p.translate(_GLUE) if k % 2 else p for k, p in enumerate(parts))
    lines, line = [], ""
    for piece in re.split(r"(?<=[ _:-])", glued):
        if line and len((line + piece).rstrip()) > chars:
            lines.append(line.rstrip())
            line = ""
        line += piece
    lines.append(line.rstrip())
    return "\n".join(lines).translate(_UNGLUE)


def zeta_figure(panels: list[dict], stem: Path) -> list[Path]:
    """Fig. 10 (zeta_fig), saved."""
    return save(zeta_fig(panels), stem)


def zeta_fig(panels: list[dict]):
    """Fig. 10: P(zeta) of bulk (solid), wall (dashed), wall top (dot-dashed) contacts per panel.
    Each panel: {label, hists: {region: table with bin_lo, bin_hi, density}}."""
    fig, axes = plt.subplots(1, len(panels), figsize=(3.6 * len(panels), 4.0), squeeze=False, sharey=True)
    for ax, p in zip(axes[0], panels):
        for region, h in p["hists"].items():
            if h["count"].sum() == 0:
                continue
            centre = (h["bin_lo"] + h["bin_hi"]) / 2
            ax.plot(centre, h["density"], ZETA_STYLES[region], label=f"{ZETA_NAMES[region]} (n={h['count'].sum()})")
        ax.set_xlabel(r"$\zeta = F_t / \mu F_n$")
        panel_title(ax, p["label"])
        if ax.get_legend_handles_labels()[0]:   # below the panel, never over its curves
            ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), frameon=False)
    axes[0][0].set_ylabel(r"$P(\zeta)$")
    return fig


def balance_figure(curves: list[dict], stem: Path, title: str = "", base_top: float | None = None) -> list[Path]:
    """The force balance (balance_fig), saved."""
    return save(balance_fig(curves, title, base_top), stem)


def balance_fig(curves: list[dict], title: str = "", base_top: float | None = None):
    """Force through the horizontal plane (mg) from the stress (points) and from the weight above
    minus the wall force above (lines), against z (d). Each curve: {label, z, force_stress, force_balance}."""
    fig, ax = plt.subplots(figsize=(6.4, 5.0))
    if base_top:
        ax.axvspan(0, base_top, color="0.9", zorder=0)
    for c in curves:
        line, = ax.plot(c["z"], c["force_stress"], "o", ms=3, label=f"{c['label']}: $-\\Sigma s_{{zz}}/dz$")
        ax.plot(c["z"], c["force_balance"], "-", color=line.get_color(), label=f"{c['label']}: weight - wall")
    ax.set_xlabel(Z_LABEL)
    ax.set_ylabel("vertical force through the plane ($mg$)")
    panel_title(ax, title, 10)
    if curves:   # below the axes, never over the profiles
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.13), ncol=2, frameon=False)
    return fig


def series_figure(rows: list[dict], stem: Path) -> list[Path]:
    """The movement's series (series_fig), saved."""
    return save(series_fig(rows), stem)


def series_fig(rows: list[dict]):
    """Pile height z0 (d), saturation stress (mg/d^2) and packing fraction against the wall travel
    Delta z (d) during the movement, on a log travel axis (the stress drops within ~0.1 d); colour: v_s,
    line style: the other swept fields, crosses: a flagged end of the move.
    rows: {run, label, wall_velocity, travel, pile_height, sigma_base, packing_fraction, flagged}."""
    fig, axes = plt.subplots(3, 1, figsize=(8.4, 7), sharex=True)
    names = list(dict.fromkeys(r.get("run", r["label"]) for r in rows))
    styles = states.Styles({n: next(r.get("wall_velocity") for r in rows if r.get("run", r["label"]) == n)
                            for n in names})
    for name in names:
        sel = [r for r in rows if r.get("run", r["label"]) == name and abs(r["travel"]) > 0]
        x = [abs(r["travel"]) for r in sel]
        flagged = any(r.get("flagged") for r in sel)
        for ax, key in zip(axes, ("pile_height", "sigma_base", "packing_fraction")):
            ax.plot(x, [r[key] for r in sel], ls=styles.line(name), color=styles.colour(name), lw=1,
                    marker="x" if flagged else None, markevery=max(1, len(x) // 12), ms=5)
    axes[0].set_ylabel(r"pile height $z_0$ ($d$)")
    axes[1].set_ylabel(r"$\sigma_{zz}$ near the base ($mg/d^2$)")
    axes[2].set_ylabel(r"packing fraction $\phi$")
    axes[2].set_xlabel(r"wall travel $|\Delta z|$ ($d$), log axis")
    axes[2].set_xscale("log")
    states.place(axes[0], styles, "line", any(r.get("flagged") for r in rows), symbols_ax=axes[1],
                 max_entries=MAX_LEGEND)
    axes[0].set_title("the movement's series (Figs. 2, 3: the drop and the rise)", fontsize=9)
    return fig


def downward_figure(series: list[dict], ends: list[dict], stem: Path) -> list[Path]:
    """Fig. 7 companion for downward moves: sigma_zz near the base (mean over the bottom slabs,
    mg/d^2) and the base load / weight against the wall travel |Delta z| (d) and the time since
    the wall started (tau), on log axes, one line per run (its series during the move); after
    the relaxation each run's value is an open marker at its final travel. The hydrostatic
    stress N m g / pi R^2 (dotted) is the most a pile at rest exerts on its base.
    series rows: {label, travel, time_since_move, sigma_bottom, sigma_hydrostatic, base_fraction};
    ends rows: {label, travel, sigma_bottom, base_fraction} (after the relaxation)."""
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(13, 5.0))
    colours = {}
    for label in dict.fromkeys(r["label"] for r in series):
        sel = [r for r in series if r["label"] == label and abs(r["travel"]) > 0]
        if not sel:
            continue
        x = [abs(r["travel"]) for r in sel]
        line, = a1.plot(x, [r["sigma_bottom"] for r in sel], "-", lw=1, label=label)
        colours[label] = line.get_color()
        a2.plot([r["time_since_move"] for r in sel], [r["sigma_bottom"] for r in sel], "-", lw=1,
                color=line.get_color())
        a3.plot(x, [r["base_fraction"] for r in sel], "-", lw=1, color=line.get_color())
    for r in ends:
        colour = colours.get(r["label"], "k")
        a1.plot(abs(r["travel"]), r["sigma_bottom"], "o", mfc="none", color=colour)
        a3.plot(abs(r["travel"]), r["base_fraction"], "o", mfc="none", color=colour)
    hydro = [r["sigma_hydrostatic"] for r in series if np.isfinite(r.get("sigma_hydrostatic", np.nan))]
    for ax in (a1, a2):
        if hydro:
            ax.axhline(hydro[0], ls=":", color="0.4", label="hydrostatic $Nmg/\\pi R^2$")
        ax.set_yscale("log")
        ax.set_ylabel(r"$\sigma_{zz}$ in the bottom 3 $d$ ($mg/d^2$)")
    a3.axhline(1.0, ls=":", color="0.4")
    a3.set_yscale("log")
    a3.set_ylabel("base load / weight")
    for ax in (a1, a3):
        ax.set_xscale("log")
        ax.set_xlabel(r"wall travel $|\Delta z|$ ($d$)")
    a2.set_xscale("log")
    a2.set_xlabel(r"time since the wall started ($\tau$)")
    a1.set_title("during the move (lines), after relaxation (open)", fontsize=9)
    a1.legend(fontsize=6, loc="upper left", bbox_to_anchor=(0.0, -0.15), frameon=False)   # below, off the data
    return save(fig, stem)
