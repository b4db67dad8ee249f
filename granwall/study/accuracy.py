"""``granwall study accuracy``: what accuracy costs in time.

From a base campaign (the reference settings) the study makes variants that change ONE setting
at a time: the time step as a fraction of the contact time (t_c/dt), the normal stiffness kn
(dt scaled with the contact time, so t_c/dt stays the reference's), the system size (R and N at
a fixed height-to-radius ratio, the pour region scaled with R), the quiescence threshold of
every settle/relax stage, the contact law (Hooke / Hertz), and, on the reference scene, MPI
ranks and OpenMP threads (cost only) and other seeds (the packing-to-packing noise). Each
variant is a full granwall campaign run by pipeline.run_campaign in OUTDIR/<variant>/, so a
rerun skips finished variants. granwall.study.table turns the run folders into the table,
the Pareto plots and a summary. Units: lj, d = m = g = 1; times in tau, CPU time in seconds.
"""

from __future__ import annotations

import copy
import json
import resource
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from granwall.model import campaign as campaign_mod
from granwall.model.campaign import CampaignError
from granwall.model.schema import Scene

#: t_c/dt of the time-step variants (the paper's dt = 1e-4 tau is t_c/dt = 49.7).
STEPS_PER_CONTACT = (25.0, 12.0)
#: Normal stiffnesses kn (mg/d) of the stiffness variants; dt follows the contact time.
STIFFNESSES = (2e5, 2e4, 2e3)
#: Container radii R (d) of the size variants; N scales as R^3.
RADII = (3.0, 4.0)
#: Quiescence thresholds E_k per grain (mgd) of the settle and relax stages.
THRESHOLDS = (1e-8, 1e-6, 1e-4)
#: MPI ranks and OpenMP threads tried on the reference scene (cost, not physics).
RANKS = (2,)
THREADS = (2,)
#: Added to the reference seed for the noise variants (other poured packings, same settings).
SEED_OFFSETS = (1000, 2000, 3000)
#: Settings also run with every seed of SEED_OFFSETS (role replicate): the cheap ones a user is
#: most likely to pick, so that their deviations can be told from the scatter of one packing.
REPLICATED = ("dt-tc12", "kn2e4")


@dataclass(frozen=True)
class Variant:
    """One point of the study: its folder ``name``, the ``axis`` it changes, a readable
    ``label``, its campaign dict ``raw`` (a resolved scene plus name/description), the MPI
    ranks and OpenMP threads it runs with, its ``role`` (reference, setting, noise: the
    reference's settings with another seed, replicate: a setting with another seed, cost:
    other ranks/threads) and the ``setting`` its runs belong to (default: its own name)."""

    name: str
    axis: str
    label: str
    raw: dict = field(repr=False)
    mpi: int = 1
    omp: int = 1
    role: str = "setting"
    setting: str = ""

    @property
    def group(self) -> str:
        """The setting whose ensemble this variant belongs to."""
        return self.setting or self.name

    @property
    def scene(self) -> Scene:
        return campaign_mod.from_dict(self.raw, source=self.name).runs[0].scene

    def run_folders(self) -> tuple[str, str] | None:
        """Names of its (packing, motion) run folders; None for a variant without a scene."""
        if not self.raw:
            return None
        run = campaign_mod.from_dict(self.raw, source=self.name).runs[0]
        return run.packing_folder, run.folder


def load_raw(path: Path) -> dict:
    """The base campaign file as a dict; a sweep is refused (the study makes its own points)."""
    camp = campaign_mod.load(path)
    if camp.source.get("sweep"):
        raise CampaignError(f"{path}: the accuracy study needs a campaign without a sweep (one reference)")
    return reference_raw(camp.source, str(path))


def reference_raw(raw: dict, source: str = "<campaign>") -> dict:
    """``raw`` with every scene field resolved (defaults filled in), so variants diff cleanly."""
    camp = campaign_mod.from_dict({k: v for k, v in raw.items() if k != "sweep"}, source=source)
    scene = camp.runs[0].scene
    if [s.stage for s in scene.protocol][:2] != ["fill", "settle"] or not camp.runs[0].has_motion:
        raise CampaignError(f"{source}: the accuracy study needs fill, settle, move_wall (and relax) stages")
    return {"name": camp.name, "description": camp.description, **scene.model_dump(mode="json")}


def contact_time(scene: Scene) -> float:
    """Particle-particle contact time t_c (tau) of ``scene``'s contact law."""
    return scene.contact_times()[0].contact_time


def _sci(x: float, prefix: str = "") -> str:
    """2e+04 -> '2e4', 1e-06 -> '1e-6' (folder names and labels)."""
    mantissa, exponent = f"{x:.0e}".split("e")
    return f"{prefix}{mantissa}e{int(exponent)}"


def _variant(ref: dict, name: str, axis: str, label: str, edit=None, **kw) -> Variant:
    raw = copy.deepcopy(ref)
    if edit:
        edit(raw)
    return Variant(name, axis, label, raw, **kw)


def _set(path: str, value):
    def edit(raw):
        *keys, last = path.split(".")
        node = raw
        for k in keys:
            node = node[int(k)] if k.isdigit() else node[k]
        node[last] = value
    return edit


def timestep_variants(ref: dict, scene: Scene) -> list[Variant]:
    """dt = t_c / n for each n of STEPS_PER_CONTACT."""
    t_c = contact_time(scene)
    return [_variant(ref, f"dt-tc{n:g}", "timestep", f"t_c/dt = {n:g}", _set("timestep", t_c / n))
            for n in STEPS_PER_CONTACT if abs(t_c / scene.timestep - n) > 0.5]


def stiffness_variants(ref: dict, scene: Scene) -> list[Variant]:
    """kn from STIFFNESSES with dt = dt_ref t_c(kn) / t_c(kn_ref), i.e. dt ~ 1/sqrt(kn)."""
    out, t_ref = [], contact_time(scene)
    for kn in STIFFNESSES:
        if kn == scene.contact.kn:
            continue
        probe = copy.deepcopy(ref)
        probe["contact"]["kn"] = kn
        t_c = contact_time(Scene.model_validate(_scene_part(probe) | {"timestep": 1e-9}))
        dt = scene.timestep * t_c / t_ref

        def edit(raw, kn=kn, dt=dt):
            raw["contact"]["kn"], raw["timestep"] = kn, dt
        out.append(_variant(ref, _sci(kn, "kn"), "stiffness", f"kn = {_sci(kn)} mg/d", edit))
    return out


def size_variants(ref: dict, scene: Scene) -> list[Variant]:
    """R from RADII with N ~ R^3 (fixed height/radius) and the pour region's height and
    thickness scaled by R / R_ref (a geometrically similar pour)."""
    out, r0 = [], scene.container.radius
    for radius in RADII:
        if radius == r0:
            continue
        s = radius / r0

        def edit(raw, s=s, radius=radius):
            raw["container"]["radius"] = radius
            raw["particles"]["count"] = int(round(raw["particles"]["count"] * s**3))
            fill = raw["protocol"][0]
            fill["height"], fill["thickness"] = fill["height"] * s, fill["thickness"] * s
        count = int(round(scene.particles.count * s**3))
        out.append(_variant(ref, f"R{radius:g}", "size", f"R = {radius:g} d, N = {count}", edit))
    return out


def threshold_variants(ref: dict, scene: Scene) -> list[Variant]:
    """Every settle and relax stage's ke_threshold set to each value of THRESHOLDS."""
    current = {s.ke_threshold for s in scene.protocol if hasattr(s, "ke_threshold")}
    out = []
    for ke in THRESHOLDS:
        if current == {ke}:
            continue

        def edit(raw, ke=ke):
            for stage in raw["protocol"]:
                if "ke_threshold" in stage:
                    stage["ke_threshold"] = ke
        out.append(_variant(ref, _sci(ke, "ke"), "quiescence", f"E_k <= {_sci(ke)} mgd", edit))
    return out


def law_variants(ref: dict, scene: Scene) -> list[Variant]:
    """The other contact law at the same kn, gamma_n and dt."""
    other = "hertz" if scene.contact.model == "hooke" else "hooke"
    return [_variant(ref, other, "contact_law", f"{other.capitalize()} contacts", _set("contact.model", other))]


def noise_variants(ref: dict, scene: Scene) -> list[Variant]:
    """The reference settings with other seeds: other poured packings, the noise of one packing."""
    return [_variant(ref, _seed_name(k), "seed", f"seed {scene.seed + offset}",
                     _set("seed", scene.seed + offset), role="noise", setting="reference")
            for k, offset in enumerate(SEED_OFFSETS, start=1)]


def _seed_name(k: int) -> str:
    return "seed" if k == 1 else f"seed{k}"


def replicate_variants(settings: list[Variant], scene: Scene) -> list[Variant]:
    """Each REPLICATED setting again with every seed of SEED_OFFSETS."""
    out = []
    for v in (v for v in settings if v.name in REPLICATED):
        for k, offset in enumerate(SEED_OFFSETS, start=1):
            out.append(_variant(v.raw, f"{v.name}-{_seed_name(k)}", v.axis, f"{v.label}, seed {scene.seed + offset}",
                                _set("seed", scene.seed + offset), role="replicate", setting=v.name))
    return out


def cost_variants(ref: dict, scene: Scene) -> list[Variant]:
    """The reference scene on more MPI ranks or OpenMP threads (same physics, other cost)."""
    out = [_variant(ref, f"mpi{n}", "ranks", f"{n} MPI ranks", mpi=n, role="cost") for n in RANKS]
    return out + [_variant(ref, f"omp{n}", "threads", f"{n} OpenMP threads", omp=n, role="cost") for n in THREADS]


def variants(raw: dict) -> list[Variant]:
    """The reference and every one-setting variant of the campaign dict ``raw``."""
    ref = reference_raw(raw)
    scene = Scene.model_validate(_scene_part(ref))
    out = [Variant("reference", "reference", "reference", ref, role="reference")]
    for make in (timestep_variants, stiffness_variants, size_variants, threshold_variants, law_variants,
                 noise_variants):
        out += make(ref, scene)
    out += replicate_variants(out, scene) + cost_variants(ref, scene)
    for v in out:
        v.scene  # validates: a variant the schema refuses (unstable dt, ...) fails here, before any run
    return out


def _scene_part(raw: dict) -> dict:
    return {k: v for k, v in raw.items() if k not in ("name", "description", "sweep")}


def flatten(data, prefix: str = "") -> dict:
    """{dotted path: leaf value} of nested dicts and lists (lists by index)."""
    if isinstance(data, dict):
        items = data.items()
    elif isinstance(data, list):
        items = ((str(i), v) for i, v in enumerate(data))
    else:
        return {prefix: data}
    out = {}
    for key, value in items:
        out |= flatten(value, f"{prefix}.{key}" if prefix else str(key))
    return out


def changed_paths(reference: Scene, other: Scene) -> set[str]:
    """Scene paths whose values differ between two scenes."""
    a, b = flatten(reference.model_dump(mode="json")), flatten(other.model_dump(mode="json"))
    return {k for k in a.keys() | b.keys() if a.get(k) != b.get(k)}


def run_variant(v: Variant, outdir: Path) -> dict:
    """Run ``v``'s campaign in OUTDIR/<name>/ (finished runs are skipped); write study_cost.json
    with the CPU seconds its LAMMPS processes used (getrusage of the children, user + system)
    when this call ran all of it (None when it only finished part). Clean at jobs = 1 only:
    getrusage counts every child of this process. A variant that cannot start is reported failed;
    the study goes on."""
    from granwall.execute.pipeline import run_campaign  # noqa: PLC0415

    folder = outdir / v.name
    camp = campaign_mod.from_dict(v.raw, source=v.name)
    before, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.monotonic()
    try:
        outcome = run_campaign(camp, folder, jobs=1, mpi=v.mpi, omp=v.omp)
    except (CampaignError, OSError, ValueError) as exc:  # e.g. a folder locked by another process
        return {"variant": v.name, "ran": [], "skipped": [], "failed": {v.name: str(exc)},
                "wall_seconds": time.monotonic() - t0}
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cost = {"variant": v.name, "ran": outcome.done, "skipped": outcome.skipped, "failed": outcome.failed,
            "mpi": v.mpi, "omp": v.omp, "wall_seconds": round(time.monotonic() - t0, 2)}
    if outcome.done:  # only a variant run whole in this call has its CPU time measured
        used = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
        cost["cpu_seconds_measured"] = None if outcome.skipped or outcome.failed else round(used, 2)
        (folder / "study_cost.json").write_text(json.dumps(cost, indent=1) + "\n")
    return cost


def write_plan(vs: list[Variant], outdir: Path, source: Path) -> None:
    """OUTDIR/study.json: the variants (name, axis, label, role, ranks, threads, changed paths)."""
    ref = vs[0].scene
    rows = [{"name": v.name, "axis": v.axis, "label": v.label, "role": v.role, "setting": v.group,
             "mpi": v.mpi, "omp": v.omp,
             "changed": sorted(changed_paths(ref, v.scene))} for v in vs]
    outdir.mkdir(parents=True, exist_ok=True)
    (outdir / "study.json").write_text(json.dumps({"campaign": str(source), "variants": rows}, indent=1) + "\n")
    (outdir / "reference.yaml").write_text(yaml.safe_dump(vs[0].raw, sort_keys=False))


def accuracy(campaign_path: Path, outdir: Path, jobs: int = 1) -> Path:
    """Run the accuracy study of ``campaign_path`` under ``outdir`` and return the table's CSV path.

    The reference runs first; the other variants follow, ``jobs`` at a time (timings are only
    clean at jobs = 1: variants running side by side share the cores). Writes OUTDIR/accuracy.csv
    and .parquet, OUTDIR/pareto/*.png|pdf and OUTDIR/accuracy.md (granwall.study.table)."""

    campaign_path, outdir = Path(campaign_path), Path(outdir)
    vs = variants(load_raw(campaign_path))
    write_plan(vs, outdir, campaign_path)
    _log(f"accuracy study: {len(vs)} variants in {outdir}")
    _log_cost(run_variant(vs[0], outdir))
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        for cost in pool.map(lambda v: run_variant(v, outdir), vs[1:]):
            _log_cost(cost)
    return write_all(vs, outdir)


def _log(text: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {text}", file=sys.stderr, flush=True)


def _log_cost(cost: dict) -> None:
    state = "failed: " + "; ".join(cost["failed"].values()) if cost["failed"] else (
        "ran" if cost["ran"] else "already done")
    _log(f"{cost['variant']}: {state} ({cost['wall_seconds']:.0f} s)")


def write_all(variants, outdir: Path) -> Path:
    """accuracy.csv/.parquet (one row per variant), reference_ensemble.csv/.parquet (mean, std, n
    of each quantity over the reference ensemble), settings.csv/.parquet (setting_means),
    pareto/*.png|pdf and accuracy.md under ``outdir``; return the path of accuracy.csv."""
    from granwall.report.build import write_table  # noqa: PLC0415
    from granwall.study.plots import pareto_plots, summary_markdown  # noqa: PLC0415
    from granwall.study.table import ensemble, pooled_scatter, setting_means, table  # noqa: PLC0415

    outdir = Path(outdir)
    df = table(variants, outdir)
    write_table(df, outdir / "accuracy")
    write_table(ensemble(df).rename_axis("quantity").reset_index(), outdir / "reference_ensemble")
    settings = setting_means(df)
    write_table(settings, outdir / "settings")
    scatter = pooled_scatter(df)
    pareto_plots(df, scatter, outdir / "pareto", settings)
    (outdir / "accuracy.md").write_text(summary_markdown(df, scatter, settings))
    return outdir / "accuracy.csv"
