"""The accuracy study's numbers: run folders -> one row per variant, errors, Pareto fronts, plots.

Per variant (OUTDIR/<variant>/, one packing run and one motion run): the cost -- CPU seconds as
the sum of stage loop_seconds x ranks x threads (``cpu_seconds``; the core-seconds the run held),
the CPU seconds its processes really used when the study ran it (``cpu_seconds_measured``,
getrusage), ``cost_seconds`` (the measured one where known: the plots' axis), wall seconds,
M atom-steps/s -- and the paper's observables for the original
packing (``orig_*``, end of settle) and after the relax (``relax_*``): saturation stress,
kappa and Janssen length l (Vanel-Clement fit for the original packing, Janssen after the
relax, as in the paper), the model-free sigma_base, packing fraction, pile height, mean wall
zeta (middle of the pile) and the largest pair overlap. Units: d, tau, mg, mg/d^2, seconds.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from granwall.analysis import observables as obs
from granwall.analysis.readers import discover_runs, load_run, read_atoms, read_pairs, read_profile
from granwall.runfolder.files import ATOMS, MANIFEST, PAIRS, PROFILE

#: Physics quantities per state; LENGTHS scale with R (Janssen: l, sigma_sat, H ~ R), so the
#: size variant's values are compared after multiplying by R_ref / R.
QUANTITIES = ["sat_stress", "kappa", "janssen_l", "sigma_base", "wall_fraction", "packing_fraction",
              "pile_height", "wall_zeta", "max_overlap"]
LENGTHS = {"sat_stress", "janssen_l", "sigma_base", "pile_height"}
#: Quantities near zero whose errors are absolute differences (fraction of the weight), not relative.
ABSOLUTE = {"wall_fraction"}
STATES = {"orig": "vanel_clement", "relax": "janssen"}  # state -> fit model whose l, kappa are reported


def overlaps(atoms: pd.DataFrame, pairs: pd.DataFrame) -> np.ndarray:
    """Overlap r_i + r_j - |x_i - x_j| (d) of every pair contact (= d - |x_i - x_j| for equal
    spheres of diameter d), from an atoms dump (id, x, y, z, radius) and a pairs dump (id1, id2)."""
    pos = atoms.set_index("id")
    a, b = pos.loc[pairs["id1"]], pos.loc[pairs["id2"]]
    gap = np.linalg.norm(a[["x", "y", "z"]].to_numpy() - b[["x", "y", "z"]].to_numpy(), axis=1)
    return a["radius"].to_numpy() + b["radius"].to_numpy() - gap


def state_physics(run, label: str, model: str) -> dict:
    """Observables of ``run`` at the end of stage ``label`` (profile, atoms and pairs dumps)."""
    setup = obs.Setup.from_run(run)
    prof = obs.stress_profile(read_profile(run.file(label, PROFILE), run.profile_slabs)[-1].table, setup)
    z0 = obs.pile_height(prof, setup)
    phi = obs.packing_fraction(prof, setup, z0)
    out = {"pile_height": z0 - setup.base_top, "packing_fraction": phi,
           "wall_fraction": obs.loads(prof, setup)["wall_fraction"]}
    fit = obs.fit_profile(prof, setup, z0, phi).get(model)
    if not isinstance(fit, str) and fit is not None:
        out |= {"sat_stress": fit.saturation_stress, "kappa": fit.kappa, "janssen_l": fit.params["janssen_length"],
                "janssen_l_stderr": fit.stderr["janssen_length"], "fit_rms": fit.rms,
                "fit_ok": bool(fit.stderr["janssen_length"] < 0.5 * fit.params["janssen_length"])}
    if math.isfinite(saturation := obs.sigma_base(prof, setup)):
        out["sigma_base"] = saturation
    atoms_path, pairs_path = run.file(label, ATOMS), run.file(label, PAIRS)
    if atoms_path.exists():
        atoms = read_atoms(atoms_path)
        out["wall_zeta"] = obs.zeta_summary(obs.wall_zeta(atoms, setup, z0, obs.ZetaRegions().middle))["mean"]
        if pairs_path.exists():
            ov = overlaps(atoms, read_pairs(pairs_path))
            out["max_overlap"] = float(ov.max()) if ov.size else math.nan
    stage = run.stage(label)
    out |= {"quiescent": getattr(stage, "quiescent", None), "ke_pp": getattr(stage, "ke_pp", None)}
    return out


def run_cost(runs) -> dict:
    """Cost of a variant's runs: cpu_seconds (sum of loop_seconds x ranks x threads), loop and
    wall seconds, steps, matom_steps (the work, M atom-steps: unlike seconds, other load on the
    machine does not change it) and M atom-steps/s (all stages together)."""
    loop = cpu = wall = msteps = steps = 0.0
    for run in runs:
        share = int(run.manifest.mpi_ranks or 1) * int(run.manifest.omp_threads or 1)
        for s in run.stages:
            t = float(s.loop_seconds or 0.0)
            loop, cpu = loop + t, cpu + t * share
            msteps += t * float(s.matom_steps_per_s or 0.0)
            steps += (s.end_step or 0) - (s.begin_step or 0)
        wall += float(run.manifest.wall_seconds or 0.0)
    return {"cpu_seconds": cpu, "loop_seconds": loop, "wall_seconds": wall, "steps": int(steps),
            "matom_steps": msteps, "matom_steps_per_s": msteps / loop if loop else math.nan}


def measure(folder: Path, names: tuple[str, str] | None = None) -> dict:
    """One row of the study table for the variant folder ``folder`` (status 'missing' when
    nothing ran, 'failed' when a run failed; physics only where the runs are done). ``names``:
    the (packing, motion) run folders of the variant's current parameters -- a folder may also
    hold runs of older parameters; without ``names`` the first packing and motion run found."""
    folder = Path(folder)
    if names is not None:
        runs = [load_run(folder / n) for n in names if (folder / n / MANIFEST).exists()]
    else:
        runs = discover_runs(folder) if folder.exists() else []
    packing = next((r for r in runs if not r.is_motion), None)
    motion = next((r for r in runs if r.is_motion), None)
    if packing is None or motion is None:
        return {"status": "missing"}
    status = "done" if packing.status == motion.status == "done" else "failed"
    row = {"status": status, "mpi_ranks": packing.manifest.mpi_ranks,
           "omp_threads": packing.manifest.omp_threads, "timestep": packing.timestep,
           "radius": packing.radius, "particles": packing.scene.particles.count} | run_cost([packing, motion])
    measured = folder / "study_cost.json"
    if measured.exists():
        row["cpu_seconds_measured"] = json.loads(measured.read_text()).get("cpu_seconds_measured")
    if status != "done":
        return row
    for state, run in (("orig", packing), ("relax", motion)):
        label = run.labels()[-1]
        row |= {f"{state}_{k}": v for k, v in state_physics(run, label, STATES[state]).items()}
    return row


def table(variants, outdir: Path) -> pd.DataFrame:
    """The study table: one row per variant (name, axis, label, role, cost, physics), with
    relative errors against the reference."""
    rows = [{"variant": v.name, "axis": v.axis, "label": v.label, "role": v.role, "setting": v.group}
            | measure(Path(outdir) / v.name, v.run_folders()) for v in variants]
    return relative_errors(pd.DataFrame(rows))


def columns() -> list[str]:
    return [f"{s}_{q}" for s in STATES for q in QUANTITIES]


#: Roles of the reference ensemble: independent pours with the reference's settings (the reference
#: and other seeds). Ranks/threads runs (role cost) share the settings too but follow the
#: reference's trajectory for a while (the same pour), so they are not independent packings.
ENSEMBLE = ("reference", "noise")


def scaled(df: pd.DataFrame, col: str, r_ref: float) -> pd.Series:
    """Column ``col`` as numbers, LENGTHS multiplied by R_ref / R (Janssen scaling)."""
    values = pd.to_numeric(df[col], errors="coerce")
    if col.split("_", 1)[1] in LENGTHS and "radius" in df:
        values = values * r_ref / pd.to_numeric(df["radius"], errors="coerce")
    return values


def relative_errors(df: pd.DataFrame, reference: str = "reference") -> pd.DataFrame:
    """Add, for every physics column, err_<col> = (x - x_ref) / |x_ref| against the reference
    variant and dev_<col> = (x - mean) / |mean| against the mean of the reference ensemble (the
    done runs with the reference's settings: roles ENSEMBLE); LENGTHS are scaled by R_ref / R
    first; ABSOLUTE quantities get plain differences x - x_ref and x - mean. Add cost_seconds,
    cost_source and speedup = the ensemble's mean cost_seconds / cost_seconds
    (one packing's cost scatters too: its quiescence stages end when they end)."""
    df = df.copy()
    is_ref = df["variant"] == reference
    r_ref = float(df.loc[is_ref, "radius"].iloc[0]) if "radius" in df else 1.0
    same = df["role"].isin(ENSEMBLE) & (df.get("status", pd.Series("done", index=df.index)) == "done")
    for col in columns():
        if col not in df:
            continue
        values = scaled(df, col, r_ref)
        for prefix, base in (("err", values[is_ref].iloc[0]), ("dev", values[same].mean())):
            if col.split("_", 1)[1] in ABSOLUTE:
                df[f"{prefix}_{col}"] = values - base
            else:
                df[f"{prefix}_{col}"] = (values - base) / abs(base) if base and math.isfinite(base) else math.nan
    if "cpu_seconds" in df:
        df = with_cost(df)
        df["speedup"] = df.loc[same, "cost_seconds"].mean() / df["cost_seconds"]
        if "matom_steps" in df:
            df["work_speedup"] = df.loc[same, "matom_steps"].mean() / df["matom_steps"]
    return df


def with_cost(df: pd.DataFrame) -> pd.DataFrame:
    """cost_seconds: the measured CPU seconds (getrusage, robust to other load on the machine)
    where the study ran the variant itself, else cpu_seconds (loop time x ranks x threads, which
    other processes on the same cores inflate); cost_source says which."""
    measured = pd.to_numeric(df.get("cpu_seconds_measured", pd.Series(np.nan, index=df.index)), errors="coerce")
    df["cost_seconds"] = measured.fillna(df["cpu_seconds"])
    df["cost_source"] = np.where(measured.notna(), "getrusage", "loop x ranks x threads")
    return df


def noise(df: pd.DataFrame) -> pd.Series:
    """Per dev_<col> (and cost_seconds): the scatter of one packing, std / |mean| (ddof 1) over the
    reference ensemble (the reference and other seeds); NaN with fewer than 2 runs."""
    same = df[df["role"].isin(ENSEMBLE) & (df["status"] == "done")]
    devs = same[[c for c in df if c.startswith("dev_")]].apply(pd.to_numeric, errors="coerce")
    out = devs.std(ddof=1)
    for col in ("cost_seconds", "matom_steps"):
        if col in same:
            out[col] = same[col].std(ddof=1) / same[col].mean()
    return out


def pooled_scatter(df: pd.DataFrame) -> pd.Series:
    """Per dev_<col>: the relative scatter of one packing pooled over every setting run with
    several seeds (the reference ensemble and the replicated settings): sqrt(sum over settings of
    the squared deviations from the setting's own mean, relative to it (absolute for ABSOLUTE) /
    sum of (n - 1)). Falls back to ``noise`` where no setting has 2 runs."""
    done = df[(df["status"] == "done") & (df["role"] != "cost")]
    cols = [c for c in columns() if f"dev_{c}" in df]
    r_ref = float(df.loc[df["variant"] == "reference", "radius"].iloc[0]) if "radius" in df else 1.0
    squares, dof = pd.Series(0.0, index=[f"dev_{c}" for c in cols]), 0
    for _, g in done.groupby("setting"):
        if len(g) < 2:
            continue
        for c in cols:
            v = scaled(g, c, r_ref)
            rel = v - v.mean() if c.split("_", 1)[1] in ABSOLUTE else (v - v.mean()) / abs(v.mean())
            squares[f"dev_{c}"] += float((rel**2).sum())
        dof += len(g) - 1
    base = noise(df)
    out = np.sqrt(squares / dof) if dof else base[squares.index]
    return pd.concat([out, base.drop(squares.index, errors="ignore")])


def ensemble(df: pd.DataFrame) -> pd.DataFrame:
    """Mean, std and count of every physics column over the reference ensemble."""
    same = df[df["role"].isin(ENSEMBLE) & (df["status"] == "done")]
    keep = [c for c in [*columns(), "cost_seconds", "matom_steps"] if c in df]
    values = same[keep].apply(pd.to_numeric, errors="coerce")
    return pd.DataFrame({"mean": values.mean(), "std": values.std(ddof=1), "n": values.count()})


def setting_means(df: pd.DataFrame) -> pd.DataFrame:
    """One row per setting (the reference's ensemble, each variant with its replicates): n runs,
    mean and standard error (std / sqrt n; NaN for one run) of every dev_ column, mean cost and
    work, and their speedups against the reference ensemble."""
    done = df[df["status"] == "done"]
    devs = [c for c in df if c.startswith("dev_")]
    rows = []
    for setting, g in done.groupby("setting", sort=False):
        values = g[devs].apply(pd.to_numeric, errors="coerce")
        row = {"setting": setting, "label": g["label"].iloc[0], "n": len(g),
               "cost_seconds": g["cost_seconds"].mean(), "matom_steps": g["matom_steps"].mean()}
        row |= values.mean().to_dict() | {f"sem_{c[4:]}": v for c, v in (values.std(ddof=1) / np.sqrt(len(g))).items()}
        rows.append(row)
    out = pd.DataFrame(rows)
    if out.empty:
        return out
    ref = out.loc[out["setting"] == "reference"].iloc[0]
    out["speedup"] = ref["cost_seconds"] / out["cost_seconds"]
    out["work_speedup"] = ref["matom_steps"] / out["matom_steps"]
    return out


def pareto_front(cost, error) -> np.ndarray:
    """Mask of the points no other point beats: none has cost <= and |error| <= with one strict.
    NaN points are never on the front."""
    cost, error = np.asarray(cost, float), np.abs(np.asarray(error, float))
    ok = np.isfinite(cost) & np.isfinite(error)
    front = np.zeros(cost.size, bool)
    for i in np.nonzero(ok)[0]:
        better = ok & (cost <= cost[i]) & (error <= error[i]) & ((cost < cost[i]) | (error < error[i]))
        front[i] = not better.any()
    return front
