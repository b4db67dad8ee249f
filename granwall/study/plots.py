"""Figures and summary of the accuracy study: one Pareto plot per quantity, a markdown table.

A Pareto plot puts every setting at (CPU seconds, |relative deviation| from the mean of the
reference ensemble -- independent pours with the reference's settings: the reference and
other seeds) for one observable (a setting run with several seeds at its mean), labels the
points, draws the front of the settings no other beats (cheaper and closer) and shades the
scatter of one packing (pooled over the settings run with several seeds), below which a
deviation means nothing. Single seed and replicate runs are grey.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from granwall.study.table import ABSOLUTE, STATES, pareto_front

TITLES = {"sat_stress": "saturation stress (fit)", "kappa": "kappa", "janssen_l": "Janssen length l",
          "sigma_base": "sigma_zz at the base (model-free)", "packing_fraction": "packing fraction",
          "wall_fraction": "weight carried by the side wall",
          "pile_height": "pile height", "wall_zeta": "mean wall zeta", "max_overlap": "max pair overlap"}
FITTED = {"sat_stress", "kappa", "janssen_l"}
STATE_TEXT = {"orig": "original packing", "relax": "after the relax"}
#: Columns of the markdown summary: (error column, heading).
SUMMARY = [("dev_orig_sigma_base", "sigma_base orig"), ("dev_orig_wall_fraction", "wall load orig"),
           ("dev_relax_sigma_base", "sigma_base relax"), ("dev_relax_wall_fraction", "wall load relax"),
           ("dev_relax_sat_stress", "sat. stress relax"),
           ("dev_relax_kappa", "kappa relax"), ("dev_orig_packing_fraction", "phi orig"),
           ("dev_relax_pile_height", "height relax"), ("dev_relax_wall_zeta", "wall zeta relax"),
           ("dev_relax_max_overlap", "max overlap relax")]
#: Roles whose single runs are drawn grey (their setting's mean is the point that counts).
GREY = ("noise", "replicate")


def pareto_plot(df: pd.DataFrame, column: str, noise_level: float, stem: Path,
                settings: pd.DataFrame | None = None) -> list[Path]:
    """Pareto plot of |dev_<column>| against cost_seconds; writes stem.png and stem.pdf.

    Filled points are settings (a setting run with several seeds: the mean, a diamond with the
    standard error); the Pareto front joins the settings no other beats. Single runs of the
    seeds and replicates are grey open circles."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    from granwall.study.table import setting_means  # noqa: PLC0415

    state, name = column.split("_", 1)
    settings = setting_means(df) if settings is None else settings
    done = df[(df["status"] == "done") & df[f"dev_{column}"].notna() & df["role"].isin(GREY)]
    sets = settings[settings[f"dev_{column}"].notna()]
    cost, err = sets["cost_seconds"].to_numpy(float), 100 * np.abs(sets[f"dev_{column}"].to_numpy(float))
    front = pareto_front(cost, err)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    unit = " pp" if name in ABSOLUTE else "%"
    if math.isfinite(noise_level):
        ax.axhspan(0, 100 * noise_level, color="0.88", label=f"scatter of one packing ({100 * noise_level:.2g}{unit})")
    order = np.argsort(cost[front])
    ax.step(cost[front][order], err[front][order], where="post", color="C3", lw=1, label="Pareto front (settings)")
    for _, row in done.iterrows():
        x, y = row["cost_seconds"], 100 * abs(row[f"dev_{column}"])
        ax.plot(x, y, "o", color="0.6", ms=4, mfc="none")
        ax.annotate(row["variant"], (x, y), textcoords="offset points", xytext=(3, 2), fontsize=6, color="0.5")
    for (_, g), x, y, on in zip(sets.iterrows(), cost, err, front):
        color, many = ("C3" if on else "C0"), g["n"] > 1
        ax.errorbar(x, y, yerr=100 * g[f"sem_{column}"] if many else None, fmt="D" if many else "o", color=color,
                    ms=5, capsize=2)
        text = f"{g['setting']} (mean of {g['n']})" if many else g["setting"]
        ax.annotate(text, (x, y), textcoords="offset points", xytext=(4, 3), fontsize=7)
    _decorate(ax, df, state, name, max([*err, 100 * noise_level if math.isfinite(noise_level) else 0.0, 1.0]))
    fig.tight_layout()
    stem.parent.mkdir(parents=True, exist_ok=True)
    out = [stem.with_suffix(".png"), stem.with_suffix(".pdf")]
    for path in out:
        fig.savefig(path, dpi=130)
    plt.close(fig)
    return out


def _decorate(ax, df: pd.DataFrame, state: str, name: str, top: float) -> None:
    """Axes, scales, title (with a note when the reference's fit is undetermined) and legend."""
    import matplotlib  # noqa: PLC0415

    ok = df.loc[df["variant"] == "reference", f"{state}_fit_ok"] if f"{state}_fit_ok" in df else pd.Series([True])
    note = "" if name not in FITTED or bool(ok.iloc[0]) else "\n(fit undetermined at the reference: l stderr > l/2)"
    unit = "pp of the weight" if name in ABSOLUTE else "%"
    ax.set(xscale="log", xlabel="CPU seconds (measured; else loop time x ranks x threads)",
           ylabel=f"|deviation| from the reference mean ({unit})", title=f"{TITLES[name]}, {STATE_TEXT[state]}{note}")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_ylim(0, 2.0 * top)
    plain = matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}")
    ax.xaxis.set_major_formatter(plain)
    ax.xaxis.set_minor_formatter(plain)
    ax.tick_params(axis="x", which="minor", labelsize=7)
    ax.yaxis.set_major_formatter(plain)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)


def pareto_plots(df: pd.DataFrame, noise: pd.Series, folder: Path, settings: pd.DataFrame | None = None) -> list[Path]:
    """One Pareto plot (PNG + PDF) per state and quantity with any finite error."""
    from granwall.study.table import QUANTITIES  # noqa: PLC0415

    out = []
    for state in STATES:
        for q in QUANTITIES:
            col = f"{state}_{q}"
            if f"dev_{col}" in df and df[f"dev_{col}"].notna().any():
                out += pareto_plot(df, col, float(noise.get(f"dev_{col}", math.nan)), Path(folder) / col, settings)
    return out


def _pct(x, sigma=math.nan, unit="%") -> str:
    """'+12.3%' (or ' pp', percentage points), in bold when beyond twice the scatter ``sigma``."""
    if x is None or not np.isfinite(x):
        return ""
    text = f"{100 * x:+.1f}{unit}"
    return f"**{text}**" if np.isfinite(sigma) and abs(x) > 2 * sigma else text


def _scatter(noise: pd.Series, key: str) -> str:
    value = noise.get(key, math.nan)
    return "" if not np.isfinite(value) else f"{100 * value:.0f}%"


def settings_markdown(settings: pd.DataFrame) -> str:
    """Settings run more than once: mean deviation +- standard error over their runs."""
    rows = settings[settings["n"] > 1] if not settings.empty else settings
    if rows.empty:
        return ""
    heads = ["setting", "runs", "CPU s (mean)", "speedup", "work speedup"] + [h for _, h in SUMMARY]
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for _, r in rows.iterrows():
        cells = [r["setting"], str(r["n"]), f"{r['cost_seconds']:.0f}", f"{r['speedup']:.2f}",
                 f"{r['work_speedup']:.2f}"]
        for c, _ in SUMMARY:
            unit = " pp" if c.split("_", 2)[2] in ABSOLUTE else "%"
            cells.append(f"{100 * r[c]:+.1f} ± {100 * r['sem_' + c[4:]]:.1f}{unit}")
        lines.append("| " + " | ".join(cells) + " |")
    return ("\n## Settings run with several seeds\n\nMean deviation from the reference ensemble's mean "
            "± standard error of that mean (the reference row: the ensemble itself, mean 0).\n\n"
            + "\n".join(lines) + "\n")


def summary_markdown(df: pd.DataFrame, noise: pd.Series, settings: pd.DataFrame | None = None) -> str:
    """A markdown table: variant, cost, speedup, throughput and the main deviations from the
    reference-settings mean (bold: beyond 2 x the scatter of one packing), then the scatter row."""
    heads = ["variant", "setting", "CPU s", "loop x cores s", "wall s", "speedup", "G atom-steps", "work speedup",
             "M atom-steps/s"]
    heads += [h for _, h in SUMMARY]
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for _, r in df.iterrows():
        if r.get("status") != "done":
            lines.append(f"| {r['variant']} | {r['label']} | {r.get('status')} |" + " |" * (len(heads) - 3))
            continue
        cells = [r["variant"], r["label"], f"{r['cost_seconds']:.0f}", f"{r['cpu_seconds']:.0f}",
                 f"{r['wall_seconds']:.0f}", f"{r['speedup']:.2f}", f"{r['matom_steps'] / 1e3:.3f}",
                 f"{r['work_speedup']:.2f}", f"{r['matom_steps_per_s']:.2f}"]
        cells += [_pct(r.get(c), noise.get(c, math.nan), " pp" if c.split("_", 2)[2] in ABSOLUTE else "%")
                  for c, _ in SUMMARY]
        lines.append("| " + " | ".join(cells) + " |")
    cells = ["scatter", "one packing (pooled)", _scatter(noise, "cost_seconds"), "", "", "",
             _scatter(noise, "matom_steps"), "", ""] + [
        "" if not np.isfinite(noise.get(c, math.nan)) else
        f"{100 * noise[c]:.1f}{' pp' if c.split('_', 2)[2] in ABSOLUTE else '%'}" for c, _ in SUMMARY]
    lines.append("| " + " | ".join(cells) + " |")
    intro = ("Deviations from the mean of the reference ensemble (the reference and the other seeds); "
             "bold: beyond twice the scatter of one packing (rough: a few seeds per setting). "
             "CPU s: measured (getrusage) where known; "
             "speedup: the ensemble's mean CPU s / CPU s; work: atom-steps, which other load on the machine "
             "does not change. Scatter: the spread of one packing, pooled over every setting run with "
             "several seeds (physics) or over the reference ensemble (CPU s, work).\n\n")
    extra = settings_markdown(settings) if settings is not None else ""
    return "# Accuracy study\n\n" + intro + "\n".join(lines) + "\n" + extra
