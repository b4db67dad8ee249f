"""The radius trend of the original packing and the lead on claim 8 (issue 17), from run folders.

    python -m granwall.study.radius runs/radius runs/paper-r10 --moves runs/paper-r10 runs/claim8-r5 \\
        -o results/radius --update REPRODUCTION.md

writes ``radius.csv`` (one row per original packing: the end of its settle), ``claim8.csv`` (one row
per upward move at the end of its movement: the measured saturation stress over rho g R beside
Janssen's with the mobilised friction), ``radius_trend.csv`` (the packings grouped by radius: mean
and standard deviation over the pours) and ``radius_trend.png`` (each quantity against R, the
paper's value at R = 10 d marked). Quantities and units: granwall.study.mobilisation.

``--previous results/radius`` keeps the rows of an earlier output whose run folders are gone and adds
the outdirs' rows to them (a packing poured again under the same name is a second pour).
"""

from __future__ import annotations

import argparse
import math
from datetime import date
from pathlib import Path

import pandas as pd

from granwall.analysis import observables as obs
from granwall.analysis.readers import discover_runs, read_atoms, read_profile
from granwall.analysis.observe import mobilisation as mob
from granwall.runfolder.files import ATOMS, LOG, PROFILE, SERIES

#: The paper's values at R = 10 d for the original packing (Landry & Grest 2004, Sec. V and Fig. 10(a);
#: kappa of the Vanel-Clement form from their Ref. [8], "slightly greater than 1", quoted in Sec. III).
PAPER_R10 = {"wall_zeta_mean": 0.9, "kappa": 1.0}
#: Quantities of the trend, in the figure's panel order.
TREND = ["wall_zeta_mean", "wall_zeta_median", "wall_zeta_above_0.9", "mobilisation", "K_wall", "kappa",
         "sigma_sat_scaled", "wall_share"]


def stage_value(run, label: str, name: str):
    """Field ``name`` of the manifest's record of stage ``label`` (None when absent)."""
    return getattr(run.stage(label), name, None)


def log_stage_step(run, label: str, edge: str) -> int | None:
    """The step of the deck's own 'GRANWALL-STAGE <edge> <label> step N' line in the run's log: a running run's
    manifest records its stages only when it ends."""
    path = run.path / LOG
    if not path.exists():
        return None
    marker = f"GRANWALL-STAGE {edge} {label} step "
    for line in path.read_text(errors="replace").splitlines():
        if line.startswith(marker):
            return int(line[len(marker):].split()[0])
    return None


def stage_step(run, label: str, edge: str) -> int | None:
    """Begin or end step (``edge``: "begin" / "end") of stage ``label``: the manifest's, else the log's."""
    value = stage_value(run, label, f"{edge}_step")
    return value if value is not None else log_stage_step(run, label, edge)


def series_minimum(run, setup: obs.Setup) -> dict:
    """The smallest sigma_base (mg/d^2) of the movement's series and the wall travel (d) there."""
    path = run.file("move_wall", SERIES)
    if not path.exists():
        return {}
    blocks = read_profile(path, run.profile_slabs)
    start = stage_step(run, "move_wall", "begin") or blocks[0].step
    values = [obs.sigma_base(obs.stress_profile(b.table, setup), setup) for b in blocks]
    k = int(pd.Series(values).idxmin())
    return {"series_sigma_min": values[k], "series_travel_at_min": run.wall_displacement((blocks[k].step - start) * run.timestep)}


def state_row(run, label: str, model: str) -> dict:
    """Every quantity of granwall.study.mobilisation for the end of stage ``label`` of ``run``."""
    setup = obs.Setup.from_run(run)
    block = read_profile(run.file(label, PROFILE), run.profile_slabs)[-1]
    profile = obs.stress_profile(block.table, setup)
    z0 = obs.pile_height(profile, setup)
    atoms = read_atoms(run.file(label, ATOMS))
    contacts = mob.wall_contacts(atoms, setup, z0, obs.ZetaRegions().middle)
    row = {"run": run.name, "state": label, "radius": setup.radius, "grains": setup.n_mobile,
           "seed": run.params.get("seed"), "mu_wall": setup.mu_wall, "wall_velocity": run.wall_velocity,
           "travel": 0.0 if run.move_time is None else run.wall_displacement(run.move_time),
           **{k: stage_value(run, label, k) for k in ("quiescent", "verdict", "ke_pp")}}
    row |= mob.profile_summary(profile, setup, z0, model) | {"sigma_base": obs.sigma_base(profile, setup)}
    if label == "move_wall":
        row |= series_minimum(run, setup)
    row |= mob.wall_summary(contacts, profile, setup, z0, obs.ZetaRegions().middle)
    return row


def moved(run) -> bool:
    """Whether the run's wall movement has ended and its end state is on disk (the relax may still run)."""
    return stage_step(run, "move_wall", "end") is not None and run.file("move_wall", ATOMS).exists()


def collect(outdirs) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(original packings at the end of settle, upward moves at the end of move_wall)."""
    packings, moves = [], []
    for outdir in outdirs:
        for run in discover_runs(Path(outdir)):
            if run.kind == "packing" and run.status == "done":
                packings.append(state_row(run, "settle", "vanel_clement"))
            elif (run.wall_velocity or 0) > 0 and moved(run):
                moves.append(state_row(run, "move_wall", "janssen") | {"run_status": run.status})
    return pd.DataFrame(packings), claim8(pd.DataFrame(moves))


def with_previous(folder: Path, packings: pd.DataFrame, moves: pd.DataFrame,
                  label: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``packings`` and ``moves`` (collected now, from outdirs named by ``label``) after the rows of an
    earlier output ``folder`` (radius.csv, claim8.csv), each row tagged with where it came from (``source``). A run folder poured again under the same name
    (the same identity: a second pour on other ranks) is a second pour, not a duplicate: both rows stay."""
    def joined(name: str, new: pd.DataFrame) -> pd.DataFrame:
        old = pd.read_csv(folder / name) if (folder / name).exists() else pd.DataFrame()
        old = old.assign(source=old["source"] if "source" in old else f"{folder.name} (earlier)")
        return pd.concat([old, new.assign(source=label)], ignore_index=True)

    return joined("radius.csv", packings), joined("claim8.csv", moves)


def claim8(moves: pd.DataFrame) -> pd.DataFrame:
    """Janssen's saturation stress with the mobilised friction beside the measured one."""
    if moves.empty:
        return moves
    band = moves["sigma_zz_band"] / moves["rho_g_R"]
    return moves.assign(
        sigma_band_scaled=band,
        janssen_pred_scaled=mob.janssen_prediction(moves["K_wall"], moves["mu_wall"], moves["mobilisation"]),
        janssen_full_mobilisation=mob.janssen_prediction(moves["K_wall"], moves["mu_wall"], 1.0))


def trend(packings: pd.DataFrame) -> pd.DataFrame:
    """The packings grouped by radius: n pours, and mean and standard deviation of each quantity."""
    grouped = packings.groupby("radius")[TREND]
    out = grouped.mean().add_suffix("_mean").join(grouped.std().add_suffix("_std"))
    settled = packings["verdict"].isin(["quiescent", "rattlers"])
    return out.assign(pours=packings.groupby("radius").size(),
                      unsettled=(~settled).groupby(packings["radius"]).sum()).reset_index()


def _cell(mean: float, std: float, digits: int = 3) -> str:
    """'mean +/- std' (std over the pours; the mean alone for one pour)."""
    if not math.isfinite(mean):
        return "-"
    return f"{mean:.{digits}g}" + (f" +/- {std:.2g}" if math.isfinite(std) else "")


def markdown(table: pd.DataFrame) -> str:
    """The trend table as Markdown: one row per radius, mean +/- standard deviation over the pours."""
    head = "| R (d) | pours | " + " | ".join(n.replace("_", " ") for n in TREND) + " |"
    rows = [head, "|" + "---|" * (len(TREND) + 2)]
    for _, r in table.iterrows():
        cells = [_cell(r[f"{n}_mean"], r[f"{n}_std"]) for n in TREND]
        pours = f"{int(r['pours'])}" + (f" ({int(r['unsettled'])} not settled)" if r["unsettled"] else "")
        rows.append(f"| {r['radius']:g} | {pours} | " + " | ".join(cells) + " |")
    paper = " | ".join(f"{PAPER_R10[n]:g}" if n in PAPER_R10 else "" for n in TREND)
    return "\n".join(rows + [f"| 10 (paper) | | {paper} |"]) + "\n"


#: The paper's minimum saturation stress over rho g R at R = 10 d (REPRODUCTION.md section 1, derived).
PAPER_MIN_SCALED = (0.92, 0.96)


def claim8_markdown(moves: pd.DataFrame) -> str:
    """The claim-8 table: per upward move, the series minimum and the band stress beside Janssen's with mu_w M."""
    paper = sum(PAPER_MIN_SCALED) / 2.0
    pours = "source" in moves and moves["source"].nunique() > 1   # which pour a row is, where there are several
    rows = ["| R (d) | v_s (d/tau) | travel (d) | minimum sigma_base during the move (mg/d^2), at travel (d) "
            "| that minimum / (rho g R) | wall zeta mean | M | K at the wall | band sigma / (rho g R) "
            "| Janssen 1 / (2 K mu_w M) | Janssen at M = 1 | M that the paper's 0.92-0.96 needs at this K |"
            + (" pour |" if pours else ""),
            "|---|---|---|---|---|---|---|---|---|---|---|---|" + ("---|" if pours else "")]
    for _, r in moves.sort_values(["radius", "wall_velocity"]).iterrows():
        needed = 1.0 / (2.0 * r["K_wall"] * r["mu_wall"] * paper)
        low = r.get("series_sigma_min", math.nan)
        rows.append(f"| {r['radius']:g} | {r['wall_velocity']:g} | {r['travel']:.2g} "
                    f"| {low:.2f} at {r.get('series_travel_at_min', math.nan):.2f} | {low / r['rho_g_R']:.2f} "
                    f"| {r['wall_zeta_mean']:.3f} | {r['mobilisation']:.3f} +/- {r['mobilisation_err']:.3f} "
                    f"| {r['K_wall']:.3f} +/- {r['K_wall_err']:.3f} | {r['sigma_band_scaled']:.3f} "
                    f"| {r['janssen_pred_scaled']:.3f} | {r['janssen_full_mobilisation']:.3f} | {needed:.2f} |"
                    + (f" {r['source']} |" if pours else ""))
    return "\n".join(rows) + "\n"


def update_markdown(path: Path, name: str, table: str) -> None:
    """Rewrite the block between ``<!-- name:begin -->`` and ``<!-- name:end -->`` of ``path``."""
    text = path.read_text()
    begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
    if begin not in text or end not in text:
        raise SystemExit(f"{path}: no {begin} ... {end} block to update")
    head, rest = text.split(begin, 1)
    path.write_text(head + begin + "\n" + table + end + rest.split(end, 1)[1])


def plot(packings: pd.DataFrame, path: Path) -> None:
    """One panel per quantity against R (d): each pour, the mean, the paper's value at 10 d."""
    import matplotlib  # imported here: plotting is the slow part of the import

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 4, figsize=(13, 6), constrained_layout=True)
    means = packings.groupby("radius")[TREND].mean()
    for ax, name in zip(axes.ravel(), TREND):
        err = packings.get(f"{name}_err")
        ax.errorbar(packings["radius"], packings[name], yerr=err, fmt="o", mfc="none", color="0.5", capsize=2,
                    label="each pour (+/- its standard error)")
        ax.plot(means.index, means[name], "-s", color="C0", label="mean")
        if name in PAPER_R10:
            ax.plot([10.0], [PAPER_R10[name]], "*", ms=14, color="C3", label="paper, R = 10 d")
        ax.set_xlabel("R (d)")
        ax.set_xlim(2.5, 10.5)
        ax.set_title(name.replace("_", " "), fontsize=10)
    axes[0, 0].legend(fontsize=8, loc="best")
    fig.suptitle("Original packing, middle of the pile (0.25-0.75 of its height): against the radius")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("outdirs", nargs="+", type=Path, help="outdirs whose original packings make the trend")
    parser.add_argument("--moves", nargs="*", type=Path, default=None,
                        help="outdirs whose upward moves make the claim-8 table (default: the trend's outdirs)")
    parser.add_argument("-o", "--out", type=Path, required=True)
    parser.add_argument("--update", type=Path, help="rewrite the radius and claim8 blocks of this Markdown file")
    parser.add_argument("--previous", type=Path, help="an earlier output folder (its radius.csv and claim8.csv) "
                        "whose rows join these: pours whose run folders are gone, e.g. the committed results/radius")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    packings, moves = collect(args.outdirs)
    if args.moves is not None:
        moves = collect(args.moves)[1]
    if args.previous:
        packings, moves = with_previous(args.previous, packings, moves,
                                        f"{' '.join(p.name for p in args.outdirs)} ({date.today():%d %b %Y})")
    packings.to_csv(args.out / "radius.csv", index=False, float_format="%.6g")
    moves.to_csv(args.out / "claim8.csv", index=False, float_format="%.6g")
    if not packings.empty:
        table = trend(packings)
        table.to_csv(args.out / "radius_trend.csv", index=False, float_format="%.6g")
        (args.out / "radius_trend.md").write_text(markdown(table))
        plot(packings, args.out / "radius_trend.png")
    if args.update:
        update_markdown(args.update, "radius", (args.out / "radius_trend.md").read_text())
        update_markdown(args.update, "claim8", claim8_markdown(moves))
    print(f"{len(packings)} packing(s), {len(moves)} upward move(s) -> {args.out}")


if __name__ == "__main__":
    main()
