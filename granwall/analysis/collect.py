"""The numbers of an analysis: one run folder -> rows of the tidy tables.

Tables (one row per ...): profiles (slab of a profile), force_balance and heights (profile),
fits (profile x model), the per-state observables' (analysis.observe: zeta_hist, zeta_summary,
coordination, coordination_summary, ...), dz_stats, dz_hist,
dz_map (interval between snapshots) and runs (run). Every profile is keyed by run, source
("stage": a stage end, "series": a block during the wall movement), label, block, step, time
(tau since the packing's start), time_since_move (tau since the wall began to move; NaN in a
packing run) and travel (the wall's displacement Delta z, d).
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from granwall.analysis import fits as fitting
from granwall.analysis import observables as obs
from granwall.analysis import observe
from granwall.analysis.readers import Run, read_atoms, read_pairs, read_profile, read_snapshot, thermo_at
from granwall.runfolder import DamagedFile
from granwall.runfolder.files import ATOMS, PAIRS, PROFILE, SERIES

#: Every table, in the order written: the per-state observables' (analysis.observe) after the profiles'.
TABLES = ["runs", "profiles", "force_balance", "heights", "fits", *observe.tables(),
          "dz_stats", "dz_hist", "dz_map", "validity", "warnings", "damaged"]


class Collector:
    """Rows of every table plus what the figures need, gathered run by run."""

    def __init__(self):
        self.rows = {name: [] for name in TABLES}
        self.ends = {}  # run name -> {label: (profile, z0, fits)}
        self.zeta = {}  # run name -> {label: {region: histogram}}
        self.dz = {}  # run name -> (snapshots [(label, Snapshot)], panels)
        self.series = []  # rows of the series figure
        self.setups = {}  # run name -> observables.Setup
        self.overlaps = {}  # run name -> {label: largest overlap (d) in the stage-end dumps}

    def add(self, table: str, rows) -> None:
        self.rows[table].extend(rows if isinstance(rows, list) else [rows])

    def frames(self) -> dict[str, pd.DataFrame]:
        return {k: pd.DataFrame(v) for k, v in self.rows.items()}


def stage_travel(run: Run, label: str) -> float:
    """Wall displacement Delta z (d) at the end of stage ``label``, as the run's manifest
    recorded it (the deck's own wall_dz); 0 for a packing run's stages."""
    stage = run.stage(label)
    return float(stage.travel) if stage is not None and run.is_motion else 0.0


def move_start(run: Run) -> int | None:
    """Step at which the first wall movement began (manifest), None for a packing run."""
    stage = next((s for s in run.stages if s.kind == "move_wall"), None)
    return None if stage is None or not run.is_motion else int(stage.begin_step)


def paper_model(run: Run) -> str | None:
    """The fit the paper uses for this run's profiles: Vanel-Clement, eq. (2), for the original
    packing (Sec. III, Fig. 5a), Janssen, eq. (1), after upward wall motion (Figs. 5, 6); none for
    a downward move (Fig. 7 shows no fit)."""
    if not run.is_motion:
        return "vanel_clement"
    return "janssen" if (run.wall_velocity or 0.0) > 0 else None


def profile_blocks(run: Run):
    """(source, label, block, step, travel, table) of every series block, then every stage end."""
    series = run.file("move_wall", SERIES)
    if series.exists():
        blocks = read_profile(series, run.profile_slabs)
        start = move_start(run) or blocks[0].step  # the wall starts with the stage, not the first block
        for k, block in enumerate(blocks):
            yield ("series", "move_wall", k, block.step, run.wall_displacement((block.step - start) * run.timestep),
                   block.table)
    for label in run.labels():
        path = run.file(label, PROFILE)
        if path.exists():
            block = read_profile(path, run.profile_slabs)[-1]
            yield "stage", label, -1, block.step, stage_travel(run, label), block.table


def analyze_profiles(run: Run, setup: obs.Setup, c: Collector) -> None:
    """Profiles, force balance, heights and fits of every profile of ``run``."""
    ends, start = c.ends.setdefault(run.name, {}), move_start(run)
    for source, label, k, step, travel, table in profile_blocks(run):
        since = math.nan if start is None else (step - start) * run.timestep
        key = dict(run=run.name, source=source, label=label, block=k, step=step, time=step * run.timestep,
                   time_since_move=since, travel=travel)
        prof = obs.stress_profile(table, setup)
        z0 = obs.pile_height(prof, setup)
        phi = obs.packing_fraction(prof, setup, z0)
        c.add("profiles", [key | r for r in prof.to_dict("records")])
        thermo = thermo_at(run.log, step)
        c.add("force_balance", key | obs.closure(prof, setup, z0) | obs.loads(prof, setup, thermo))
        heights = dict(pile_height=z0, packing_fraction=phi, sigma_base=obs.sigma_base(prof, setup),
                       log_z_max=float(thermo.get("v_z_max", math.nan)), **obs.near_base_stress(prof, setup))
        c.add("heights", key | heights)
        fitted = obs.fit_profile(prof, setup, z0, phi) if math.isfinite(z0) else {}
        for model, fit in fitted.items():
            row = {"model": model, "error": fit} if isinstance(fit, str) else fit.to_dict()
            c.add("fits", key | row | {"quality": fitting.quality(fit), "paper_fit": model == paper_model(run)})
        if source == "stage":
            ends[label] = (prof, z0, fitted)
        if source == "series" or label == "move_wall":
            balance = c.rows["force_balance"][-1]
            c.series.append(dict(run=run.name, wall_velocity=run.wall_velocity, travel=travel, time_since_move=since,
                                 base_fraction=balance["base_fraction"], **heights))


def analyze_contacts(run: Run, setup: obs.Setup, c: Collector) -> None:
    """Every registered per-state observable (analysis.observe.REGISTRY) at every stage end that has an
    atoms dump, and the largest overlap there; each dump is read once for all of them."""
    observables = [o() for o in observe.REGISTRY]
    for o in observables:
        o.prepare(run.name, setup, c)
    for label, (prof, z0, _) in c.ends.get(run.name, {}).items():
        atoms_path, pairs_path = run.file(label, ATOMS), run.file(label, PAIRS)
        if not atoms_path.exists() or not math.isfinite(z0):
            continue
        atoms = read_atoms(atoms_path)
        pairs = read_pairs(pairs_path) if pairs_path.exists() else None
        c.overlaps.setdefault(run.name, {})[label] = obs.max_overlap(atoms, pairs, setup)
        state = observe.State(run.name, label, setup, z0, atoms, pairs, prof)
        for o in observables:
            o.per_state(state, c)
    for o in observables:
        o.conclude(run.name, c)


def stage_overlap(run: Run, label: str, c: Collector) -> float:
    """Largest overlap (d) of a stage-end state: the log's overlap_end, else the dumps'."""
    value = getattr(run.stage(label), "overlap_end", None)
    if value is None:
        value = c.overlaps.get(run.name, {}).get(label, math.nan)
    return float(value)


def analyze_validity(run: Run, setup: obs.Setup, c: Collector) -> None:
    """Validity flags (observables.validity_flags) of every stage-end profile; the run's own
    log flags (manifest ``flags``: incomplete base, grains under it, ...) join each of them."""
    log_flags = list(run.manifest.flags)
    for label, (_, z0, fitted) in c.ends.get(run.name, {}).items():
        match = lambda r: r["run"] == run.name and r["label"] == label and r["source"] == "stage"  # noqa: E731
        balance = next((r for r in c.rows["force_balance"] if match(r)), {})
        heights = next((r for r in c.rows["heights"] if match(r)), {})
        overlap = stage_overlap(run, label, c)
        flags = obs.validity_flags(balance, heights, fitted, overlap, setup.diameter, log_flags, setup.contact_model)
        state = run.stage(label)
        if state is not None and state.quiescent is False:
            flags.append(f"{label} {state.quiescence()}: affects sigma_zz, the fits, zeta and the wall share "
                         "(a packing still moving, not at rest)")
        c.add("validity", dict(run=run.name, label=label, max_overlap=overlap, n_flags=len(flags),
                               flags="; ".join(flags)))


def snapshot_chain(run: Run, runs: dict[str, Run]) -> list[tuple[str, Path]]:
    """(label, atoms dump) at each stage boundary; a motion run starts at its packing's last stage."""
    chain = []
    parent = runs.get(run.packing or "")
    if run.is_motion and parent is not None:
        chain += [(f"{parent.name}:{lb}", parent.file(lb, ATOMS)) for lb in parent.labels()[-1:]]
    chain += [(lb, run.file(lb, ATOMS)) for lb in run.labels()]
    return [(lb, p) for lb, p in chain if p.exists()]


def analyze_motion(run: Run, runs: dict[str, Run], setup: obs.Setup, c: Collector) -> None:
    """dz statistics, histograms and r-z maps between consecutive snapshots (read by MDAnalysis)."""
    z0 = next((e[1] for e in c.ends.get(run.name, {}).values() if math.isfinite(e[1])), math.nan)
    chain = snapshot_chain(run, runs)
    if not chain or not math.isfinite(z0):
        return
    snaps = [(label, read_snapshot(path)) for label, path in chain]
    cuts = obs.dz_cuts(setup, z0)
    panels = []
    for (a, before), (b, after) in zip(snaps, snaps[1:]):
        disp = obs.displacements(before, after)
        key = dict(run=run.name, interval=f"{a} -> {b}", z_start_min=cuts[0], z_image_max=cuts[1])
        c.add("dz_stats", key | obs.dz_statistics(disp, cuts[0]))
        dz = disp.loc[disp["z0"] >= cuts[0], "dz"]
        hist = obs.histogram(dz, obs.dz_edges(dz.to_numpy()))
        dzmap = obs.dz_map(disp, setup.radius, cuts)
        c.add("dz_hist", [key | r for r in hist.to_dict("records")])
        c.add("dz_map", [key | r for r in dzmap.to_dict("records")])
        panels.append({"label": f"{a} $\\to$ {b}", "hist": hist, "map": dzmap})
    c.dz[run.name] = (snaps, panels, z0)


def run_row(run: Run, c: Collector) -> dict:
    """Row of the runs table: wall velocity, fits, kappa, closure and zeta means at the last stage."""
    row = dict(run=run.name, kind=run.kind, status=run.status, packing=run.packing,
               wall_velocity=run.wall_velocity, move_time=run.move_time,
               stop_time=None if run.move_spec is None else run.move_spec.stop_time)
    ends = c.ends.get(run.name, {})
    if run.status != "done" or not ends:
        return row
    label = list(ends)[-1]
    _, z0, fitted = ends[label]
    match = lambda r: r["run"] == run.name and r["label"] == label and r["source"] == "stage"  # noqa: E731
    balance = next(r for r in c.rows["force_balance"] if match(r))
    heights = next(r for r in c.rows["heights"] if match(r))
    row.update(stage=label, travel=stage_travel(run, label), pile_height=z0,
               packing_fraction=heights["packing_fraction"], sigma_base=heights["sigma_base"],
               sigma_bottom=heights["sigma_bottom"], sigma_above=heights["sigma_above"],
               closure_rms=balance["closure_rms"], wall_fraction=balance["wall_fraction"],
               base_load=balance["base_load"], floor_load=balance["floor_load"],
               floor_contacts=balance["floor_contacts"])
    row["paper_fit"] = paper_model(run)
    for model, fit in fitted.items():
        if isinstance(fit, str):
            continue
        determined = not fitting.undetermined_params(fit) and not obs.undetermined(fit)
        row[f"{model}_fit"] = "ok" if determined else "undetermined"
        row[f"{model}_rms"] = fit.rms  # how well the form fits, kept for an undetermined fit too
        if determined:  # an undetermined fit gives no numbers
            row.update({f"{model}_l": fit.params["janssen_length"], f"{model}_l_stderr": fit.stderr["janssen_length"],
                        f"{model}_kappa": fit.kappa, f"{model}_kappa_stderr": fit.kappa_stderr})
            if model == "vanel_clement":
                row.update(vanel_clement_a=fit.params["a"], vanel_clement_a_stderr=fit.stderr["a"])
    validity = next((v for v in c.rows["validity"] if v["run"] == run.name and v["label"] == label), None)
    if validity:
        row.update(max_overlap=validity["max_overlap"], flags=validity["flags"], n_flags=validity["n_flags"])
    base = run.manifest.base or {}
    row.update(base_requested=base.get("requested"), base_placed=base.get("placed"),
               warnings=len(run.manifest.warnings))
    for s in c.rows["zeta_summary"]:
        if s["run"] == run.name and s["label"] == label:
            row[f"zeta_{s['region']}"] = s["mean"]
            row[f"coulomb_{s['region']}"] = s["coulomb_fraction"]
    state = run.stage(label)
    row.update(quiescent=getattr(state, "quiescent", None), ke_pp=getattr(state, "ke_pp", None))
    return row


def collect(runs: dict[str, Run]) -> Collector:
    """Tables of every run; packing runs first (motion runs refer to them); not-done runs listed only."""
    c = Collector()
    for run in sorted(runs.values(), key=lambda r: (r.is_motion, r.name)):
        if run.status == "done" and run.scene is not None:
            setup = c.setups[run.name] = obs.Setup.from_run(run)
            for step in (analyze_profiles, analyze_contacts, analyze_validity):
                _guarded(c, run, step, run, setup, c)
            _guarded(c, run, analyze_motion, run, runs, setup, c)
        c.add("runs", run_row(run, c))
        c.add("warnings", [dict(run=run.name, warning=w) for w in (run.manifest.warnings if run.manifest else [])])
    return c


def _guarded(c: Collector, run: Run, step, *args) -> None:
    """Run one analysis step; a damaged file leaves that step's observables missing for this run
    (listed in the 'damaged' table) instead of a wrong number."""
    try:
        step(*args)
    except DamagedFile as exc:
        c.add("damaged", {"run": run.name, "step": step.__name__, "file": exc.path.name, "reason": exc.reason})
