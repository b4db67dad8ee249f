"""Provenance of an analysis: what each run was (grains, container, base, contacts, dt, protocol,
seed), what ran it (engine and version, granwall version) and which code analysed it (granwall's
git commit), for the report's opening block.

Units: lengths d, times tau, stiffness mg/d, damping 1/tau, energies mgd.
"""

from __future__ import annotations

import math
from datetime import datetime

import pandas as pd

import granwall
from granwall.model.engines import ENGINES
from granwall.runfolder import quiescence_words
from granwall.runfolder.identity import git_commit  # noqa: F401 - re-exported

REFERENCE = ("J. W. Landry and G. S. Grest, “Granular packings with moving side walls”, "
             "Phys. Rev. E 69, 031303 (2004), doi:10.1103/PhysRevE.69.031303")
#: The paper's own setup (Sec. II), quoted beside granwall's.
PAPER_SETUP = ("N = 50,000 monodisperse spheres (diameter d, mass m) in a cylinder of radius R = 10 d on a rough base "
               "of immobilised grains ~2 d high, poured from z = 180 d; Hookean contacts kn = 2e5 mg/d, kt = 2/7 kn, "
               "γn = 50 τ⁻¹, γt = 0, μ = μw = 0.5; dt = 1e-4 τ; quiescent at E_k ≤ 1e-8 mgd per grain; "
               "wall speeds 1e-1 to 1e-5 d/τ, up and down, usually for 1e3 τ.")


def engine_version(versions: dict) -> str:
    """'LAMMPS 22 Jul 2025 (20250722)' or 'LIGGGHTS <version>' from a manifest's ``versions``
    (the engine it names, else the first of model.engines.ENGINES whose version it holds);
    'unknown' when the manifest has none."""
    versions = versions or {}
    spec = ENGINES.get(versions.get("engine")) or next((e for e in ENGINES.values() if e.version_key in versions), None)
    raw = versions.get(spec.version_key) if spec else None
    if raw is None:
        return f"{spec.label} unknown version" if spec else "unknown"
    if not spec.dated_versions:
        return f"{spec.label} {raw}"
    try:
        date = datetime.strptime(str(raw), "%Y%m%d").strftime("%-d %b %Y")
    except ValueError:
        return f"{spec.label} {raw}"
    return f"{spec.label} {date} ({raw})"


def _num(v) -> str:
    return f"{v:g}" if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)


def stage_text(stage: dict) -> str:
    """One protocol stage with its numbers, e.g. 'move_wall (v_s = 0.01 d/τ over Δz = 5 d)'."""
    kind = stage.get("stage", "?")
    if kind == "fill":
        top, thick = stage.get("height"), stage.get("thickness")
        text = (f"pour from z = {_num(top - thick)}-{_num(top)} d, volume fraction {_num(stage.get('volume_fraction'))}"
                if top is not None and thick is not None else "pour")
        if stage.get("drop_height"):
            text += f", entering at the speed of a fall from {_num(stage['drop_height'])} d"
        return f"fill ({text}, at most {_num(stage.get('max_time'))} τ)"
    if kind in ("settle", "relax"):
        return (f"{kind} (to E_k ≤ {_num(stage.get('ke_threshold'))} mgd per grain, checked every "
                f"{_num(stage.get('check_every'))} τ, at most {_num(stage.get('max_time'))} τ, "
                f"rattlers: {stage.get('rattlers')})")
    if kind == "move_wall":
        v = stage.get("wall_velocity")
        span = (f"for {_num(stage['time'])} τ" if stage.get("time") else
                f"over Δz = {_num(stage.get('distance'))} d")
        stop = (f", then to rest over {_num(stage['stop_time'])} τ" if stage.get("stop_time") else ", stopped at once")
        return f"move_wall (v_s = {_num(v)} d/τ {span}{stop})"
    rest = ", ".join(f"{k} {_num(v)}" for k, v in stage.items() if k != "stage")
    return f"{kind} ({rest})"


def protocol_text(protocol: list[dict]) -> str:
    """The protocol as 'stage (numbers) → stage (numbers) → ...'."""
    return " → ".join(stage_text(s) for s in protocol or [])


def stages_run(manifest: dict) -> str:
    """What the stages did, from the manifest: label, end time (τ), E_k per grain at its end and
    whether it was quiescent, the wall travel at its end (d)."""
    parts = []
    for s in manifest.get("stages") or []:
        text = f"{s.get('label')} to t = {_num(round(float(s.get('time', 0.0)), 4))} τ"
        if s.get("ke_pp") is not None:
            words = (quiescence_words(s) or "not quiescent").replace("not quiescent", "NOT quiescent")
            text += f", E_k = {s['ke_pp']:.3g} mgd ({words})"
        if s.get("travel"):
            text += f", Δz = {_num(round(float(s['travel']), 6))} d"
        parts.append(text)
    return "; ".join(parts)


def record(run) -> dict:
    """The run's manifest as manifest.json holds it (empty for a damaged run)."""
    return run.manifest.model_dump(mode="json") if run.manifest is not None else {}


def run_provenance(run, runs: dict) -> dict:
    """One row: the run's parameters (params.json), its base as built (the manifest's ``base``, else
    its packing's), engine and granwall versions (the manifest's ``versions``)."""
    p, m = run.params or {}, record(run)  # the records as written: a damaged run's are empty
    parent = runs.get(run.packing or "")
    base = m.get("base") or (parent.manifest.base if parent is not None and parent.manifest else None) or {}
    grains, container = p.get("particles") or {}, p.get("container") or {}
    contact, layout = p.get("contact") or {}, p.get("base") or {}
    kn, kt = contact.get("kn"), contact.get("kt")
    versions = m.get("versions") or {}
    return dict(
        run=run.name, kind=run.kind, status=run.status, packing=m.get("packing"),
        particles=grains.get("count", m.get("particles")), diameter=grains.get("diameter"),
        density=grains.get("density"), radius=container.get("radius"), wall_backend=container.get("wall_backend"),
        base_layout=base.get("layout", layout.get("layout")), base_thickness=layout.get("thickness"),
        base_requested=base.get("requested"), base_placed=base.get("placed"),
        base_packing_fraction=base.get("packing_fraction"), base_wall_gap=base.get("wall_gap", layout.get("wall_gap")),
        contact_model=contact.get("model"), kn=kn, kt=(2.0 / 7.0 * kn if kt is None and kn is not None else kt),
        gamma_n=contact.get("gamma_n"), gamma_t=contact.get("gamma_t"), mu=contact.get("mu"),
        mu_wall=contact.get("mu_wall"), timestep=m.get("timestep", p.get("timestep")), seed=p.get("seed"),
        protocol=protocol_text(p.get("protocol")), stages_run=stages_run(m),
        engine=engine_version(versions), granwall_version=versions.get("granwall", "unknown"),
        granwall_commit=versions.get("granwall_commit", "not recorded"),
        mpi_ranks=m.get("mpi_ranks"), omp_threads=m.get("omp_threads"), host=versions.get("host"),
        started=m.get("started"), finished=m.get("finished"), wall_seconds=m.get("wall_seconds"))


def provenance(runs: dict) -> pd.DataFrame:
    """The provenance table: one row per run (run_provenance), packings first."""
    order = sorted(runs.values(), key=lambda r: (r.is_motion, r.name))
    return pd.DataFrame([run_provenance(r, runs) for r in order])


#: (label, provenance columns, unit) of the report's campaign-wide block.
SUMMARY = [
    ("grains N", ["particles"], ""), ("grain diameter, density", ["diameter", "density"], "d, m/d³"),
    ("container radius R", ["radius"], "d"), ("side-wall backend", ["wall_backend"], ""),
    ("base: layout, thickness", ["base_layout", "base_thickness"], "d"),
    ("base: grains placed (of requested), packing fraction", ["base_placed", "base_requested",
                                                               "base_packing_fraction"], ""),
    ("base: clearance to the wall", ["base_wall_gap"], "d"),
    ("contacts: model, kn, kt", ["contact_model", "kn", "kt"], "mg/d"),
    ("contacts: γn, γt", ["gamma_n", "gamma_t"], "τ⁻¹"), ("friction μ, μw", ["mu", "mu_wall"], ""),
    ("time step dt", ["timestep"], "τ"), ("seed", ["seed"], ""),
    ("engine", ["engine"], ""), ("granwall version of the runs", ["granwall_version"], ""),
    ("granwall commit of the runs", ["granwall_commit"], ""),
]


def _values(prov: pd.DataFrame, col: str) -> list:
    vals = [v for v in prov[col].tolist() if not (v is None or (isinstance(v, float) and math.isnan(v)))]
    return list(dict.fromkeys(_num(v) for v in vals))


def summary(prov: pd.DataFrame) -> list[tuple[str, str]]:
    """(what, value) of the opening block: a value common to every run that has it, else each
    distinct value with 'varies (see the runs' provenance table)'."""
    rows = []
    for label, cols, unit in SUMMARY:
        parts = []
        for col in cols:
            vals = _values(prov, col) if col in prov else []
            parts.append(vals[0] if len(vals) == 1 else ("–" if not vals else "varies: " + " / ".join(vals)))
        if label.startswith("base: grains placed"):
            text = f"{parts[0]} (of {parts[1]}), φ_base = {parts[2]}"
        else:
            text = ", ".join(parts)
        rows.append((label + (f" ({unit})" if unit else ""), text))
    packings = prov[prov["kind"] == "packing"] if len(prov) else prov
    protocols = [run_part(t, "packing") for t in _values(packings, "protocol")] if len(prov) else []
    rows.append(("protocol of the packing runs", " | ".join(dict.fromkeys(protocols)) or "–"))
    moves = _values(prov[prov["kind"] == "motion"], "protocol") if len(prov) else []
    rows.append(("protocol of the motion runs (after their packing)",
                 " | ".join(dict.fromkeys(_motion_part(t) for t in moves)) or "–"))
    rows.append(("analysed by granwall", f"{granwall.__version__}, commit {git_commit()}"))
    rows.append(("paper", REFERENCE))
    rows.append(("the paper's setup", PAPER_SETUP))
    return rows


def _motion_part(text: str) -> str:
    """The stages from the first move_wall on."""
    i = text.find("move_wall")
    return text[i:] if i >= 0 else text


def run_part(text: str, kind: str) -> str:
    """The part of a protocol text a run of ``kind`` runs: a packing the stages before the first
    move_wall, a motion run the rest."""
    if kind == "motion":
        return _motion_part(text)
    return text.split(" → move_wall")[0]
