"""Figures and summary of the accuracy study: one Pareto plot per quantity, a markdown table.

A Pareto plot puts every variant at (CPU seconds, |relative error| against the reference) for
one observable, labels the points by variant, draws the front of the variants no other beats
(cheaper and more accurate) and shades the packing-to-packing noise (runs with the
reference's physics: another seed, other ranks/threads), below which an error means nothing.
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
SUMMARY = [("err_orig_sigma_base", "sigma_base orig"), ("err_relax_sigma_base", "sigma_base relax"),
           ("err_relax_sat_stress", "sat. stress relax"),
           ("err_relax_kappa", "kappa relax"), ("err_orig_packing_fraction", "phi orig"),
           ("err_relax_pile_height", "height relax"), ("err_relax_wall_zeta", "wall zeta relax"),
           ("err_relax_max_overlap", "max overlap relax")]


def pareto_plot(df: pd.DataFrame, column: str, noise_level: float, stem: Path) -> list[Path]:
    """Pareto plot of err_<column> against cpu_seconds; writes stem.png and stem.pdf."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    done = df[(df["status"] == "done") & df[f"err_{column}"].notna()]
    cost, err = done["cost_seconds"].to_numpy(float), 100 * np.abs(done[f"err_{column}"].to_numpy(float))
    front = pareto_front(cost, err)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    if math.isfinite(noise_level):
        ax.axhspan(0, 100 * noise_level, color="0.88", label=f"packing noise ({100 * noise_level:.2g}%)")
    order = np.argsort(cost[front])
    ax.step(cost[front][order], err[front][order], where="post", color="C3", lw=1, label="Pareto front")
    for (_, row), x, y, on in zip(done.iterrows(), cost, err, front):
        ax.plot(x, y, "o", color="C3" if on else "C0", ms=5)
        ax.annotate(row["variant"], (x, y), textcoords="offset points", xytext=(4, 3), fontsize=7)
    state, name = column.split("_", 1)
    ok = df.loc[df["variant"] == "reference", f"{state}_fit_ok"] if f"{state}_fit_ok" in df else pd.Series([True])
    note = "" if name not in FITTED or bool(ok.iloc[0]) else "\n(fit undetermined at the reference: l stderr > l/2)"
    ax.set(xscale="log", xlabel="CPU seconds (measured; else loop time x ranks x threads)",
           ylabel="|relative error| vs reference (%)", title=f"{TITLES[name]}, {STATE_TEXT[state]}{note}")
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
            if f"err_{col}" in df and df[f"err_{col}"].notna().any():
                out += pareto_plot(df, col, float(noise.get(f"err_{col}", math.nan)), Path(folder) / col)
    return out


def _pct(x) -> str:
    return "" if x is None or not np.isfinite(x) else f"{100 * x:+.1f}%"


def summary_markdown(df: pd.DataFrame, noise: pd.Series) -> str:
    """A markdown table: variant, cost, speedup, throughput and the main relative errors, then
    the noise row (rms error of the runs with the reference's physics)."""
    heads = ["variant", "setting", "CPU s", "loop x cores s", "wall s", "speedup", "M atom-steps/s"] + [h for _, h in SUMMARY]
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for _, r in df.iterrows():
        if r.get("status") != "done":
            lines.append(f"| {r['variant']} | {r['label']} | {r.get('status')} |" + " |" * (len(heads) - 3))
            continue
        cells = [r["variant"], r["label"], f"{r['cost_seconds']:.0f}", f"{r['cpu_seconds']:.0f}",
                 f"{r['wall_seconds']:.0f}",
                 f"{r['speedup']:.2f}", f"{r['matom_steps_per_s']:.2f}"]
        cells += [_pct(r.get(c)) for c, _ in SUMMARY]
        lines.append("| " + " | ".join(cells) + " |")
    cells = ["noise", "rms of seed/ranks/threads", "", "", "", "", ""] + [
        "" if not np.isfinite(noise.get(c, math.nan)) else f"{100 * noise[c]:.1f}%" for c, _ in SUMMARY]
    lines.append("| " + " | ".join(cells) + " |")
    return "# Accuracy study\n\n" + "\n".join(lines) + "\n"
