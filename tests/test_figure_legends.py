"""Figures a reader can read: the profiles of a long movement series (the report's fig02 of a
paper-small run has 240-1,200 of them) are drawn at the paper's landmarks of travel, coloured by
travel, with the whole series as a map; no legend has more than figures.MAX_LEGEND entries or lies
over plotted data."""

from __future__ import annotations

import matplotlib
import matplotlib.legend
import matplotlib.pyplot as plt
import numpy as np
import pytest

from granwall.report import figures, states

Z = np.arange(2.5, 86.0, 1.0)


def janssen(length: float) -> np.ndarray:
    """A Janssen profile (mg/d^2) of a pile topped at 86 d, rho g = 1.13 mg/d^3."""
    return 1.13 * length * (1.0 - np.exp(-(86.0 - Z) / length))


def long_series(n: int = 1200, travel: float = 5.0) -> list[dict]:
    """The curves the report builds for one upward run: its original packing, ``n`` series profiles
    over ``travel`` d (the stress dropping, then rising), the two stage ends."""
    curves = [dict(z=Z, sigma_zz=janssen(27.0), label="original packing (packing-x: settle end)", source="original")]
    for t in np.linspace(4e-4, travel, n):
        curves.append(dict(z=Z, sigma_zz=janssen(6.5 + 20.0 * np.exp(-t / 0.05) + 0.8 * t),
                           label=f"t = {t * 100:.3g} tau, dz = {t:.3g} d", source="series", travel=float(t)))
    curves += [dict(z=Z, sigma_zz=janssen(11.0), label="move_wall end", source="stage"),
               dict(z=Z, sigma_zz=janssen(13.0), label="relax end", source="stage")]
    return curves


@pytest.mark.parametrize("travel", [0.3, 5.0])
def test_a_long_series_leaves_a_readable_legend(travel):
    fig = figures.profiles_figure(long_series(travel=travel), "Fig. 2 style: a long run name_v+0.01_dz5", 2.0)
    assert figures.legend_problems(fig) == []
    ax = fig.axes[0]
    assert len(ax.get_legend().get_texts()) == 3                   # original, end of move, relaxed
    landmarks = [m for m in figures.LANDMARKS if m <= travel * 1.05]
    assert len(ax.get_lines()) == 3 + len(landmarks)               # one series line per landmark reached
    labels = [a.get_label() for a in fig.axes]
    assert labels.count("<colorbar>") == 2                         # travel and sigma_zz
    assert fig.axes[1].get_xscale() == "log"                       # the map: the drop is fast


def test_the_landmarks_are_the_nearest_profiles():
    picked = figures.landmark_curves(long_series(n=251, travel=5.0)[1:-2])
    assert [round(c["travel"], 2) for c in picked] == [0.0, 0.1, 0.3, 0.6, 1.6, 5.0]


def test_the_check_fails_on_a_legend_with_too_many_entries_or_over_the_data():
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    for i in range(figures.MAX_LEGEND + 5):
        ax.plot(Z, janssen(5.0 + i), label=f"profile {i}")
    ax.legend()
    problems = figures.legend_problems(fig)
    plt.close(fig)
    assert any("entries" in p for p in problems) and any("over the axes" in p for p in problems)


def test_many_runs_keep_one_entry_each_and_the_fits_out_of_the_legend():
    """fig04: a curve per run, each with its fit: the fits' entries go, the runs' stay (below the axes)."""
    from granwall.analysis import fits

    curves = []
    for i in range(9):
        sigma = janssen(8.0 + i)
        fit = fits.fit_janssen(Z, sigma, z0=86.0, rho_g=1.13, radius=5.0, mu_wall=0.5)
        curves.append(dict(z=Z, sigma_zz=sigma, label=f"run {i}", fit={"janssen": fit}, fit_model="janssen"))
    fig = figures.profiles_figure(curves, "Fig. 4 style", 2.0)
    assert figures.legend_problems(fig) == []
    legend = fig.axes[0].get_legend()
    assert [t.get_text() for t in legend.get_texts()] == [f"run {i}" for i in range(9)]
    assert "fit" in legend.get_title().get_text()


# ---- the figures across runs: Figs. 4 and 6 and the series, a campaign of many swept states ---------

def campaign_runs() -> list[dict]:
    """paper-small-stop's kind of campaign: 3 seeds x (v_s, travel) x stop, and a mu_wall sweep; every
    travel-5 run flagged. Names as model.campaign makes them (the sweep point, then a 10-hex hash)."""
    runs = [dict(run="packing-0123456789", wall_velocity=None, flagged=False)]
    for seed in (11, 12, 58712):
        for v, dz in ((0.01, 0.3), (0.01, 5), (0.1, 1.6)):
            for stop in (0, 1):
                runs.append(dict(run=f"c_seed{seed}_v+{v:g}_dz{dz:g}_stoptime{stop}-{len(runs):010x}",
                                 wall_velocity=v, flagged=dz == 5))
    runs += [dict(run=f"m_v+0.01_muwall{mu:g}-{len(runs) + i:010x}", wall_velocity=0.01, flagged=False)
             for i, mu in enumerate((0.3, 0.5, 0.7))]
    return runs


def test_fig04_of_many_runs_names_each_colour_and_state_once_and_marks_the_flagged():
    runs = campaign_runs()[:19]
    curves = [dict(z=Z, sigma_zz=janssen(8.0 + i * 0.5), label=r["run"], **r) for i, r in enumerate(runs)]
    fig = figures.profiles_figure(curves, "Fig. 4 style: final profiles", 2.0)
    assert figures.legend_problems(fig) == []
    texts = [t.get_text() for leg in _legends(fig) for t in leg.get_texts()]
    assert "original packing" in texts and any("0.01" in t for t in texts) and any("0.1" in t for t in texts)
    assert {"Δz = 0.3 d, stopped at once", "Δz = 5 d, stop over 1 τ", "Δz = 1.6 d, stop over 1 τ"} <= set(texts)
    assert states.FLAGGED in texts
    crossed = [line for line in fig.axes[0].get_lines() if line.get_marker() == "x"]
    assert len(crossed) == sum(r["flagged"] for r in runs)


def test_fig06_gives_every_swept_field_its_own_symbol_and_flagged_points_open():
    rows = [dict(r, janssen_length=10.0 + i, janssen_length_stderr=0.1, kappa=0.5, kappa_stderr=0.01, radius=5.0)
            for i, r in enumerate(campaign_runs()) if r["wall_velocity"]]
    fig = figures.kappa_figure(rows)
    assert figures.legend_problems(fig) == []
    texts = [t.get_text() for leg in _legends(fig) for t in leg.get_texts()]
    mu_rows = [r for r in rows if "muwall" in r["run"]]
    styles = states.Styles({r["run"]: r["wall_velocity"] for r in rows})
    assert len({(styles.marker(r["run"]), styles.state_colour(r["run"])) for r in mu_rows}) == 3
    assert any("μ_w = 0.7" in t for t in texts) and states.FLAGGED + ": open" in texts
    points = [line for line in fig.axes[1].get_lines() if line.get_linestyle() == "None" and line.get_marker() != "s"]
    assert sum(line.get_markerfacecolor() == "none" for line in points) == sum(r["flagged"] for r in rows)


def test_the_series_are_on_a_log_travel_axis_with_short_legends():
    rows = [dict(run=r["run"], label=r["run"], wall_velocity=r["wall_velocity"], travel=t, pile_height=86 + t,
                 sigma_base=8 + 20 * np.exp(-t / 0.02), packing_fraction=0.59, flagged=r["flagged"])
            for r in campaign_runs()[1:] for t in np.linspace(0.002, 1.6, 50)]
    fig = figures.series_fig(rows)
    assert figures.legend_problems(fig) == []
    assert fig.axes[2].get_xscale() == "log"
    texts = [t.get_text() for leg in _legends(fig) for t in leg.get_texts()]
    assert states.FLAGGED in texts and "μ_w = 0.3" in texts


def _legends(fig):
    from matplotlib.legend import Legend

    return [c for ax in fig.axes for c in ax.get_children() if isinstance(c, Legend)]


def test_the_per_run_figures_keep_their_legends_off_the_data():
    """Fig. 10's panels and the force balance: the legends sit below the axes."""
    import pandas as pd

    lo = np.arange(0, 1.0, 0.04)
    hist = pd.DataFrame(dict(bin_lo=lo, bin_hi=lo + 0.04, density=np.exp(-((lo - 0.2) / 0.1) ** 2) + (lo > 0.95) * 3,
                             count=np.full(len(lo), 40)))
    panels = [dict(label=f"a_long_run_name_v+0.01_dz5: {s} ⚠F{i} (flagged)", hists={r: hist for r in figures.ZETA_STYLES})
              for i, s in enumerate(("settle (original)", "move_wall", "relax"))]
    assert figures.legend_problems(figures.zeta_fig(panels)) == []
    curves = [dict(label=f"{s} end", z=Z, force_stress=janssen(9.0) * 78.5, force_balance=janssen(9.0) * 78.0)
              for s in ("move_wall", "relax", "settle")]
    assert figures.legend_problems(figures.balance_fig(curves, "a_long_run_name_v+0.01_dz5_stoptime1-0123456789", 2.0)) == []


def test_a_campaign_named_packing_and_a_swept_contact_model_read_as_their_states():
    runs = {"packing-0123456789": None, "packing-test_v+0.1_dz1_modelhertz-0123456789": 0.1,
            "packing-test_v+0.1_dz1_modelhooke-abcdef0123": 0.1, "packing-test_v+0.01_dz1_modelhooke-abcdef0124": 0.01}
    state = states.swept(runs)
    assert state["packing-0123456789"] == "original packing"
    # the motions are told apart by what differs among them: not 'original packing', and not Δz, which they share
    assert state["packing-test_v+0.1_dz1_modelhertz-0123456789"] == "hertz"
    assert state["packing-test_v+0.01_dz1_modelhooke-abcdef0124"] == "hooke"


def test_more_wall_velocities_than_a_palette_get_distinct_colours_and_the_legend_says_what_it_leaves_out():
    runs = {f"c_v+{v:g}_dz1-{i:010d}": v for i, v in enumerate(10.0 ** np.linspace(-5, -1, 14))}
    styles = states.Styles(runs)
    assert len({tuple(c) for c in styles.colours.values()}) == 14
    fig, ax = plt.subplots()
    states.place(ax, styles, "marker", flagged=False)
    (legend,) = fig.findobj(matplotlib.legend.Legend)
    texts = [t.get_text() for t in legend.get_texts()]
    assert len(texts) == 10 and texts[-1] == "+5 more wall velocities (run names)", texts
    plt.close(fig)
