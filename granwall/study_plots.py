"""Figures and summary of the accuracy study: one Pareto plot per quantity, a markdown table.

A Pareto plot puts every variant at (CPU seconds, |relative deviation| from the mean of the
reference ensemble -- the runs with the reference's settings: the reference, other seeds,
other ranks/threads) for one observable, labels the points by variant, draws the front of the
variants no other beats (cheaper and closer) and shades the scatter of one packing (the
ensemble's std / mean), below which a deviation means nothing. Ensemble runs are grey.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from .study_table import STATES, pareto_front

TITLES = {"sat_stress": "saturation stress (fit)", "kappa": "kappa", "janssen_l": "Janssen length l",
          "sigma_base": "sigma_zz at the base (model-free)", "packing_fraction": "packing fraction",
          "pile_height": "pile height", "wall_zeta": "mean wall zeta", "max_overlap": "max pair overlap"}
FITTED = {"sat_stress", "kappa", "janssen_l"}
STATE_TEXT = {"orig": "original packing", "relax": "after the relax"}
#: Columns of the markdown summary: (error column, heading).
SUMMARY = [("dev_orig_sigma_base", "sigma_base orig"), ("dev_relax_sigma_base", "sigma_base relax"),
           ("dev_relax_sat_stress", "sat. stress relax"),
           ("dev_relax_kappa", "kappa relax"), ("dev_orig_packing_fraction", "phi orig"),
           ("dev_relax_pile_height", "height relax"), ("dev_relax_wall_zeta", "wall zeta relax"),
           ("dev_relax_max_overlap", "max overlap relax")]
#: Roles drawn grey and kept off the Pareto front: same settings as the reference.
ENSEMBLE_ONLY = ("noise", "cost")


def pareto_plot(df: pd.DataFrame, column: str, noise_level: float, stem: Path) -> list[Path]:
    """Pareto plot of |dev_<column>| against cost_seconds; writes stem.png and stem.pdf."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    done = df[(df["status"] == "done") & df[f"dev_{column}"].notna()]
    cost, err = done["cost_seconds"].to_numpy(float), 100 * np.abs(done[f"dev_{column}"].to_numpy(float))
    member = done["role"].isin(ENSEMBLE_ONLY).to_numpy()
    front = pareto_front(np.where(member, np.nan, cost), err)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    if math.isfinite(noise_level):
        ax.axhspan(0, 100 * noise_level, color="0.88", label=f"scatter of one packing ({100 * noise_level:.2g}%)")
    order = np.argsort(cost[front])
    ax.step(cost[front][order], err[front][order], where="post", color="C3", lw=1, label="Pareto front")
    for (_, row), x, y, on, grey in zip(done.iterrows(), cost, err, front, member):
        ax.plot(x, y, "o", color="0.55" if grey else ("C3" if on else "C0"), ms=5, mfc="none" if grey else None)
        ax.annotate(row["variant"], (x, y), textcoords="offset points", xytext=(4, 3), fontsize=7,
                    color="0.45" if grey else "black")
    state, name = column.split("_", 1)
    ok = df.loc[df["variant"] == "reference", f"{state}_fit_ok"] if f"{state}_fit_ok" in df else pd.Series([True])
    note = "" if name not in FITTED or bool(ok.iloc[0]) else "\n(fit undetermined at the reference: l stderr > l/2)"
    ax.set(xscale="log", xlabel="CPU seconds (measured; else loop time x ranks x threads)",
           ylabel="|deviation| from the reference-settings mean (%)", title=f"{TITLES[name]}, {STATE_TEXT[state]}{note}")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_ylim(0, max(float(np.nanmax(err)) if err.size else 1.0, 100 * noise_level if math.isfinite(noise_level)
                       else 0.0, 1.0) * 2.0)
    plain = matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}")
    ax.xaxis.set_major_formatter(plain)
    ax.xaxis.set_minor_formatter(plain)
    ax.tick_params(axis="x", which="minor", labelsize=7)
    ax.yaxis.set_major_formatter(plain)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
    fig.tight_layout()
    stem.parent.mkdir(parents=True, exist_ok=True)
    out = [stem.with_suffix(".png"), stem.with_suffix(".pdf")]
    for path in out:
        fig.savefig(path, dpi=130)
    plt.close(fig)
    return out


def pareto_plots(df: pd.DataFrame, noise: pd.Series, folder: Path) -> list[Path]:
    """One Pareto plot (PNG + PDF) per state and quantity with any finite error."""
    from .study_table import QUANTITIES  # noqa: PLC0415

    out = []
    for state in STATES:
        for q in QUANTITIES:
            col = f"{state}_{q}"
            if f"dev_{col}" in df and df[f"dev_{col}"].notna().any():
                out += pareto_plot(df, col, float(noise.get(f"dev_{col}", math.nan)), Path(folder) / col)
    return out


def _pct(x, sigma=math.nan) -> str:
    """'+12.3%', in bold when beyond twice the scatter of one packing ``sigma``."""
    if x is None or not np.isfinite(x):
        return ""
    text = f"{100 * x:+.1f}%"
    return f"**{text}**" if np.isfinite(sigma) and abs(x) > 2 * sigma else text


def summary_markdown(df: pd.DataFrame, noise: pd.Series) -> str:
    """A markdown table: variant, cost, speedup, throughput and the main deviations from the
    reference-settings mean (bold: beyond 2 x the scatter of one packing), then the scatter row."""
    heads = ["variant", "setting", "CPU s", "loop x cores s", "wall s", "speedup", "M atom-steps/s"]
    heads += [h for _, h in SUMMARY]
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for _, r in df.iterrows():
        if r.get("status") != "done":
            lines.append(f"| {r['variant']} | {r['label']} | {r.get('status')} |" + " |" * (len(heads) - 3))
            continue
        cells = [r["variant"], r["label"], f"{r['cost_seconds']:.0f}", f"{r['cpu_seconds']:.0f}",
                 f"{r['wall_seconds']:.0f}", f"{r['speedup']:.2f}", f"{r['matom_steps_per_s']:.2f}"]
        cells += [_pct(r.get(c), noise.get(c, math.nan)) for c, _ in SUMMARY]
        lines.append("| " + " | ".join(cells) + " |")
    cells = ["scatter", "std/mean of one packing", "", "", "", "", ""] + [
        "" if not np.isfinite(noise.get(c, math.nan)) else f"{100 * noise[c]:.1f}%" for c, _ in SUMMARY]
    lines.append("| " + " | ".join(cells) + " |")
    intro = ("Deviations from the mean of the reference ensemble (roles reference, noise, cost); "
             "bold: beyond twice the scatter of one packing. CPU s: measured (getrusage) where known.\n\n")
    return "# Accuracy study\n\n" + intro + "\n".join(lines) + "\n"
