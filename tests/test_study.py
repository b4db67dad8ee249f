"""The accuracy study without LAMMPS: variant generation (one setting at a time, dt following the
contact time, stable kn variants) and the table logic on fabricated run folders."""

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from granwall.model import physics

from granwall.study import accuracy as study

from granwall.study import table as study_table
from granwall.model.schema import Scene
from scenes import write_manifest
from granwall.model.campaign import CampaignError, from_dict

BASE = Path(__file__).resolve().parents[1] / "campaigns" / "accuracy.yaml"


@pytest.fixture(scope="module")
def variants():
    return study.variants(study.load_raw(BASE))


def by_name(vs):
    return {v.name: v for v in vs}


#: The scene paths each axis may change (replicates add the seed).
EXPECTED = {"reference": set(), "ranks": set(), "threads": set(), "seed": {"seed"}, "timestep": {"timestep"},
            "stiffness": {"contact.kn", "timestep"}, "contact_law": {"contact.model"},
            "size": {"particles.count", "container.radius", "protocol.0.height", "protocol.0.thickness"},
            "quiescence": {"protocol.1.ke_threshold", "protocol.3.ke_threshold"}}


def test_every_variant_changes_exactly_its_one_setting(variants):
    ref = variants[0].scene
    assert variants[0].name == "reference"
    assert {v.axis for v in variants} == set(EXPECTED)
    for v in variants:
        expected = EXPECTED[v.axis] | ({"seed"} if v.role == "replicate" else set())
        assert study.changed_paths(ref, v.scene) == expected, v.name
    names = [v.name for v in variants]
    assert len(set(names)) == len(names)


def test_replicates_repeat_a_setting_with_the_noise_seeds(variants):
    vs = by_name(variants)
    seeds = sorted(v.scene.seed for v in variants if v.role == "noise")
    for setting in study.REPLICATED:
        reps = [v for v in variants if v.setting == setting]
        assert sorted(v.scene.seed for v in reps) == seeds
        for v in reps:
            assert study.changed_paths(vs[setting].scene, v.scene) == {"seed"}
    assert {v.group for v in variants if v.role == "noise"} == {"reference"}


def test_ranks_and_threads_run_the_reference_scene_only(variants):
    vs = by_name(variants)
    assert (vs["mpi2"].mpi, vs["mpi2"].omp, vs["omp2"].mpi, vs["omp2"].omp) == (2, 1, 1, 2)
    assert [v.name for v in variants if (v.mpi, v.omp) != (1, 1)] == ["mpi2", "omp2"]
    hashes = {from_dict(v.raw).runs[0].hash for v in (vs["reference"], vs["mpi2"], vs["omp2"])}
    assert len(hashes) == 1


def test_timestep_is_a_fraction_of_the_contact_time(variants):
    vs = by_name(variants)
    assert study.contact_time(vs["reference"].scene) / vs["reference"].scene.timestep == pytest.approx(49.7, abs=0.1)
    for name, n in (("dt-tc25", 25), ("dt-tc12", 12)):
        s = vs[name].scene
        assert study.contact_time(s) / s.timestep == pytest.approx(n)


def test_kn_variants_scale_dt_with_the_contact_time_and_stay_stable(variants):
    ref = by_name(variants)["reference"].scene
    kns = [v for v in variants if v.axis == "stiffness" and v.role == "setting"]
    assert sorted(v.scene.contact.kn for v in kns) == [2e3, 2e4]
    for v in kns:
        s = v.scene
        steps = study.contact_time(s) / s.timestep
        assert steps == pytest.approx(study.contact_time(ref) / ref.timestep)
        # dt ~ 1/sqrt(kn), up to the damping's shift of the contact time
        assert s.timestep / ref.timestep == pytest.approx(math.sqrt(ref.contact.kn / s.contact.kn), rel=0.1)
        for t in s.contact_times():
            assert s.timestep <= t.critical_timestep
            assert t.steps_per_contact(s.timestep) >= physics.MIN_STEPS_PER_CONTACT
            assert t.restitution > 0  # still a bouncing (underdamped) contact


def test_size_variant_keeps_height_to_radius(variants):
    ref, big = by_name(variants)["reference"].scene, by_name(variants)["R4"].scene
    s = big.container.radius / ref.container.radius
    assert big.particles.count == round(ref.particles.count * s**3)
    assert big.fill.height / ref.fill.height == pytest.approx(s)


def test_quiescence_variants_set_every_quiesce_stage(variants):
    values = {v.name: {st.ke_threshold for st in v.scene.protocol if hasattr(st, "ke_threshold")}
              for v in variants if v.axis == "quiescence"}
    assert values == {"ke1e-6": {1e-6}, "ke1e-4": {1e-4}}


def test_a_campaign_with_a_sweep_is_refused(tmp_path):
    raw = yaml.safe_load(BASE.read_text()) | {"sweep": {"axes": {"contact.kn": [2e5, 2e4]}}}
    path = tmp_path / "swept.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(CampaignError, match="without a sweep"):
        study.load_raw(path)


# ---- The table on fabricated run folders ---------------------------------------------------------

RHO_G = 30 * math.pi / 6 / (math.pi * 9.0) * 6 / math.pi  # phi of 30 grains per 1 d slab in R = 3, x grain density


def write_profile(path: Path, l: float) -> None:
    """A Janssen sigma_zz(z) of length ``l`` (d): 30 grains per slab from z = 2 to 18, z0 = 18.5."""
    lines = ["# fabricated", "1000 20"]
    for slab in range(1, 21):
        z, count = slab - 0.5, (30 if 3 <= slab <= 18 else 0)
        sigma = RHO_G * l * -math.expm1(-(18.5 - z) / l) if count else 0.0
        lines.append(f"{slab} {count} {-sigma * math.pi * 9.0} 0")
    path.write_text("\n".join(lines) + "\n")


def write_dumps(folder: Path, label: str, overlap: float) -> None:
    """Two touching grains overlapping by ``overlap`` (d), one grain on the wall with zeta = 0.5."""
    atoms = [(1, 1, 0.0, 0.0, 8.0), (2, 1, 0.0, 0.0, 9.0 - overlap), (3, 1, 2.5, 0.0, 10.0)]
    wall = {3: (1, -2.0, 0.0, 0.5, 3.0, 0.0, 10.0)}
    rows = [f"{i} {t} {x} {y} {z} 0.5 0 0 0 " + " ".join(map(str, wall.get(i, (0,) * 7))) for i, t, x, y, z in atoms]
    head = "ITEM: TIMESTEP\n1000\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff ff\n-4 4\n-4 4\n-1 40\n"
    cols = "id type x y z radius vx vy vz " + " ".join(f"f_side_wall[{i}]" for i in range(1, 8))
    (folder / f"{label}.atoms.dump").write_text(head + f"ITEM: ATOMS {cols}\n" + "\n".join(rows) + "\n")
    (folder / f"{label}.pairs.dump").write_text(
        "ITEM: TIMESTEP\n1000\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS ff ff ff\n-4 4\n-4 4\n-1 40\n"
        "ITEM: ENTRIES id1 id2 fn ftx fty ftz ft\n1 2 1.0 0.1 0 0 0.1\n")


def write_run(folder: Path, kind: str, label: str, l: float, overlap: float, loop: float, mpi: int = 1) -> None:
    folder.mkdir(parents=True)
    params = Scene.model_validate({
        "particles": {"count": 480}, "container": {"radius": 3.0}, "base": {"thickness": 2.0},
        "contact": {"mu": 0.5, "mu_wall": 0.5}, "timestep": 1e-4, "observe": {"profiles": {"slab": 1.0}},
        "protocol": [{"stage": "fill", "height": 40.0}, {"stage": "settle"},
                     {"stage": "move_wall", "wall_velocity": 0.1, "distance": 1.0}, {"stage": "relax"}],
    }).model_dump(mode="json")
    stage = {"label": label, "kind": label, "begin_step": 0, "end_step": 1000, "loop_seconds": loop,
             "matom_steps_per_s": 2.0, "ke_pp": 1e-9, "quiescent": True}
    write_manifest(folder, kind=kind, status="done", timestep=1e-4, mpi_ranks=mpi, omp_threads=1,
                   wall_seconds=loop + 1.0, stages=[stage], particles=480)
    (folder / "params.json").write_text(json.dumps(params))
    write_profile(folder / f"{label}.profile.dat", l)
    write_dumps(folder, label, overlap)


def fabricate(outdir: Path) -> list[study.Variant]:
    """reference (l = 4 d), cheap (half the time, l 10% longer, 3x the overlap), seed (l 2% longer)."""
    specs = [("reference", "reference", "reference", 1.0, 0.001, 50.0),
             ("cheap", "stiffness", "setting", 1.1, 0.003, 25.0),
             ("seed", "seed", "noise", 1.02, 0.001, 50.0)]
    for name, _, _, f, overlap, loop in specs:
        write_run(outdir / name / "packing-x", "packing", "settle", 4.0 * f, overlap, loop)
        write_run(outdir / name / "run-x", "motion", "relax", 4.0 * f, overlap, loop)
    return [study.Variant(name, axis, name, {}, role=role) for name, axis, role, *_ in specs]


def test_table_errors_noise_and_pareto_on_fabricated_runs(tmp_path):
    df = study_table.table(fabricate(tmp_path), tmp_path).set_index("variant")
    assert df.loc["reference", "cpu_seconds"] == pytest.approx(100.0)
    assert df.loc["cheap", "speedup"] == pytest.approx(2.0)  # the ensemble (reference, seed) costs 100 s
    assert df.loc["reference", "matom_steps"] == pytest.approx(200.0)  # 2 stages x 50 s x 2 M/s
    assert df.loc["cheap", "work_speedup"] == pytest.approx(2.0)
    assert df.loc["reference", "relax_janssen_l"] == pytest.approx(4.0, rel=1e-3)
    assert df.loc["cheap", "err_relax_janssen_l"] == pytest.approx(0.10, abs=2e-3)
    assert df.loc["cheap", "err_relax_kappa"] == pytest.approx(1 / 1.1 - 1, abs=2e-3)
    assert df.loc["reference", "relax_max_overlap"] == pytest.approx(0.001, rel=1e-6)
    assert df.loc["cheap", "err_orig_max_overlap"] == pytest.approx(2.0, rel=1e-6)
    assert df.loc["reference", "relax_wall_zeta"] == pytest.approx(0.5)
    assert df.loc["reference", "relax_pile_height"] == pytest.approx(16.5)
    # the reference ensemble (reference + seed): mean l = 4.04 d, scatter std/mean = 1.4 %
    assert df.loc["cheap", "dev_relax_janssen_l"] == pytest.approx(4.4 / 4.04 - 1, abs=2e-3)
    noise = study_table.noise(df.reset_index())
    assert noise["dev_relax_janssen_l"] == pytest.approx(np.std([4.0, 4.08], ddof=1) / 4.04, rel=0.05)
    ens = study_table.ensemble(df.reset_index())
    assert ens.loc["relax_janssen_l", "mean"] == pytest.approx(4.04, rel=1e-3) and ens.loc["relax_janssen_l", "n"] == 2
    assert (df["cost_seconds"] == df["cpu_seconds"]).all()  # no study_cost.json: loop x ranks x threads
    front = study_table.pareto_front(df["cost_seconds"], df["err_relax_janssen_l"])
    assert list(front) == [True, True, False]


def test_measured_cpu_seconds_are_the_cost_where_known(tmp_path):
    vs = fabricate(tmp_path)
    (tmp_path / "cheap" / "study_cost.json").write_text(json.dumps({"cpu_seconds_measured": 20.0}))
    df = study_table.table(vs, tmp_path).set_index("variant")
    assert df.loc["cheap", "cost_seconds"] == 20.0 and df.loc["cheap", "cost_source"] == "getrusage"
    assert df.loc["cheap", "speedup"] == pytest.approx(5.0)  # the ensemble: 100 s of loop time each


def test_size_errors_compare_lengths_in_units_of_r():
    df = pd.DataFrame({"variant": ["reference", "R4"], "role": ["reference", "setting"], "radius": [3.0, 4.0],
                       "cpu_seconds": [10.0, 40.0], "relax_janssen_l": [6.0, 8.0], "relax_kappa": [0.5, 0.5],
                       "relax_packing_fraction": [0.6, 0.57]})
    out = study_table.relative_errors(df).set_index("variant")
    assert out.loc["R4", "err_relax_janssen_l"] == pytest.approx(0.0)
    assert out.loc["R4", "err_relax_packing_fraction"] == pytest.approx(-0.05)
    assert out.loc["R4", "speedup"] == pytest.approx(0.25)


def test_pareto_front_ignores_nan_and_keeps_ties():
    front = study_table.pareto_front([1, 2, 3, 4, np.nan], [0.5, 0.1, 0.1, 0.0, 0.0])
    assert list(front) == [True, True, False, True, False]


def test_write_all_makes_table_plots_and_summary(tmp_path, monkeypatch):
    monkeypatch.setattr(study_table, "QUANTITIES", ["kappa", "sat_stress"])  # fewer figures: faster
    csv = study.write_all(fabricate(tmp_path), tmp_path)
    assert csv == tmp_path / "accuracy.csv" and (tmp_path / "accuracy.parquet").exists()
    assert len(pd.read_parquet(tmp_path / "accuracy.parquet")) == 3
    assert (tmp_path / "pareto" / "relax_kappa.png").exists() and (tmp_path / "pareto" / "relax_kappa.pdf").exists()
    summary = (tmp_path / "accuracy.md").read_text()
    assert "| cheap |" in summary and "**+8.9%**" in summary and "| scatter |" in summary
    assert (tmp_path / "reference_ensemble.csv").exists()


def test_a_variant_that_never_ran_is_listed_as_missing(tmp_path):
    vs = fabricate(tmp_path) + [study.Variant("absent", "timestep", "absent", {})]
    df = study_table.table(vs, tmp_path).set_index("variant")
    assert df.loc["absent", "status"] == "missing" and math.isnan(df.loc["absent", "err_relax_kappa"])


def test_setting_means_average_a_setting_over_its_seeds():
    df = pd.DataFrame({
        "variant": ["reference", "seed", "cheap", "cheap-seed", "mpi2"],
        "role": ["reference", "noise", "setting", "replicate", "cost"],
        "setting": ["reference", "reference", "cheap", "cheap", "mpi2"], "label": ["r", "s", "c", "c2", "m"],
        "status": ["done"] * 5, "radius": [3.0] * 5, "cpu_seconds": [100.0, 100.0, 40.0, 60.0, 300.0],
        "matom_steps": [200.0, 200.0, 50.0, 50.0, 200.0], "relax_kappa": [0.4, 0.6, 0.6, 0.7, 0.5]})
    out = study_table.setting_means(study_table.relative_errors(df)).set_index("setting")
    assert list(out.index) == ["reference", "cheap", "mpi2"]
    assert out.loc["mpi2", "speedup"] == pytest.approx(1 / 3)
    assert out.loc["cheap", "n"] == 2 and out.loc["cheap", "speedup"] == pytest.approx(2.0)
    assert out.loc["cheap", "work_speedup"] == pytest.approx(4.0)
    assert out.loc["cheap", "dev_relax_kappa"] == pytest.approx(0.3)  # mean 0.65 against 0.5
    assert out.loc["cheap", "sem_relax_kappa"] == pytest.approx(np.std([0.2, 0.4], ddof=1) / math.sqrt(2))
    assert out.loc["reference", "dev_relax_kappa"] == pytest.approx(0.0)


def test_pooled_scatter_uses_every_replicated_setting():
    df = pd.DataFrame({
        "variant": ["reference", "seed", "cheap", "cheap-seed", "lone"],
        "role": ["reference", "noise", "setting", "replicate", "setting"],
        "setting": ["reference", "reference", "cheap", "cheap", "lone"], "label": list("abcde"),
        "status": ["done"] * 5, "radius": [3.0] * 5, "cpu_seconds": [1.0] * 5, "matom_steps": [1.0] * 5,
        "relax_kappa": [0.45, 0.55, 0.6, 0.8, 0.9]})
    scatter = study_table.pooled_scatter(study_table.relative_errors(df))
    # deviations from each setting's own mean, relative to it: +-0.05/0.5 and +-0.1/0.7; 'lone' has 1 run
    assert scatter["dev_relax_kappa"] == pytest.approx(math.sqrt((2 * 0.1**2 + 2 * (0.1 / 0.7) ** 2) / 2))


def test_measure_reads_the_runs_of_the_current_parameters(tmp_path):
    fabricate(tmp_path)
    write_run(tmp_path / "reference" / "packing-aaa-old", "packing", "settle", 8.0, 0.001, 50.0)  # listed first
    row = study_table.measure(tmp_path / "reference", ("packing-x", "run-x"))
    assert row["status"] == "done" and row["orig_janssen_l"] == pytest.approx(4.0, rel=1e-3)
    assert study_table.measure(tmp_path / "reference", ("packing-new", "run-new"))["status"] == "missing"
