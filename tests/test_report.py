"""The report (report.md / report.html of ``granwall analyze``) on a small real campaign.

A session fixture runs a real campaign through the pipeline (200 grains in R = 3 d, a pour and a
short settle, then the wall moved up and down at 0.1 d/tau for 3 tau and relaxed: ~25-40 s of
LAMMPS on 2 cores), then analyses it once. The tests check that the report's provenance is the
runs' own parameters, that undetermined fits read "undetermined", that the figures follow the
paper's Figs. 1-10, that every column of every table is explained, that flagged numbers and
damaged files are marked, and that the HTML page fits a 1,400 px screen.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from html.parser import HTMLParser
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from granwall.analysis import fits
from granwall.report import columns as report_columns, paper as report_paper, provenance as report_provenance
from granwall.report import logs as report_logs, pages, render
from granwall.analysis import observables as obs
from granwall.analysis.readers import load_run, read_profile
from granwall.report.build import analyze
from granwall.execute import engine, status
from scenes import run_small

MOVE = {"wall_velocity": 0.1, "time": 3.0}


@pytest.fixture(scope="session")
def campaign(tmp_path_factory):
    if shutil.which(engine.lmp_executable()) is None and not Path(engine.lmp_executable()).exists():
        pytest.skip("no LAMMPS executable")
    root = tmp_path_factory.mktemp("report") / "small"
    _, outcome = run_small(root, count=200, radius=3.0, settle_time=8.0, relax_time=3.0, move=MOVE,
                           sweep={"protocol.move_wall.wall_velocity": [0.1, -0.1]})
    assert not outcome.failed and len(outcome.done) == 3
    return root, analyze(root)


def runs_by_kind(root: Path) -> dict:
    runs = [load_run(p) for p in sorted(root.iterdir()) if (p / "manifest.json").exists()]
    packing = next(r for r in runs if r.kind == "packing")
    up = next(r for r in runs if r.kind == "motion" and r.wall_velocity > 0)
    down = next(r for r in runs if r.kind == "motion" and r.wall_velocity < 0)
    return {"packing": packing, "up": up, "down": down}


def _read_table(lines: list[str], start: int) -> tuple[pd.DataFrame, int]:
    """The markdown table whose header is lines[start], and the index of the line after it."""
    rows, end = [], start
    for end in range(start, len(lines)):
        if not lines[end].startswith("|"):
            break
        rows.append([c.strip() for c in re.split(r"(?<!\\)\|", lines[end].strip())[1:-1]])
    else:
        end = len(lines)
    return pd.DataFrame(rows[2:], columns=rows[0]), end


PART = re.compile(r"^\*Part (\d+) of (\d+) ")


def md_table(md: str, first_header: str, after: str = "") -> pd.DataFrame:
    """The markdown table whose header row starts with ``| first_header |`` (after text ``after``), its
    parts joined where the report split it."""
    lines = md[md.index(after):].splitlines() if after else md.splitlines()
    return table_at(lines, next(i for i, line in enumerate(lines) if line.startswith(f"| {first_header} |")))


def table_at(lines: list[str], start: int) -> pd.DataFrame:
    """The table whose header is lines[start]; where it is part 1 of n (render.split_wide: a
    '*Part k of n ...*' line before each part, the key columns repeated) the n parts side by side."""
    table, end = _read_table(lines, start)
    split = PART.match(lines[start - 2]) if start >= 2 else None
    for _ in range(int(split[2]) - 1 if split else 0):
        part, end = _read_table(lines, next(i for i in range(end, len(lines)) if lines[i].startswith("|")))
        table = pd.concat([table, part[[c for c in part.columns if c not in table.columns]]], axis=1)
    return table


def table_before(lines: list[str], i: int) -> pd.DataFrame:
    """The table (all its parts) that ends before line ``i``."""
    heads = [k for k in range(i) if lines[k].startswith("|") and lines[k + 1].startswith("|---")]
    k = len(heads) - 1
    while k > 0 and (m := PART.match(lines[heads[k] - 2])) and m[1] != "1":
        k -= 1
    return table_at(lines, heads[k])


def test_provenance_is_the_runs_parameters(campaign):
    root, folder = campaign
    prov = pd.read_csv(folder / "provenance.csv").set_index("run")
    for run in runs_by_kind(root).values():
        p, m, row = run.params, run.manifest.model_dump(mode="json"), prov.loc[run.name]
        assert row["particles"] == p["particles"]["count"] == 200
        assert row["radius"] == p["container"]["radius"] == 3.0
        assert row["timestep"] == m["timestep"] == p["timestep"]
        assert row["seed"] == p["seed"]
        assert row["kn"] == p["contact"]["kn"] and row["kt"] == pytest.approx(2 / 7 * p["contact"]["kn"])
        assert row["gamma_n"] == p["contact"]["gamma_n"] and row["mu_wall"] == p["contact"]["mu_wall"]
        assert row["base_layout"] == m["base"]["layout"] and row["base_thickness"] == p["base"]["thickness"]
        assert row["base_placed"] == m["base"]["placed"]
        assert row["base_packing_fraction"] == m["base"]["packing_fraction"]
        assert str(m["versions"]["lammps"]) in row["engine"] and row["engine"].startswith("LAMMPS ")
        assert row["granwall_version"] == m["versions"]["granwall"]
    up = runs_by_kind(root)["up"]
    assert "move_wall (v_s = 0.1 d/τ for 3 τ, stopped at once)" in prov.loc[up.name, "protocol"]
    md = (folder / "report.md").read_text()
    block = md_table(md, "what").set_index("what")["value"]
    assert block["grains N"] == "200" and block["container radius R (d)"] == "3"
    assert block["time step dt (τ)"] == f"{up.timestep:g}" and block["seed"] == str(up.params["seed"])
    base = up.manifest.base
    assert block["base: layout, thickness (d)"] == f"{base['layout']}, {up.params['base']['thickness']:g}"
    assert block["base: grains placed (of requested), packing fraction"] == \
        f"{base['placed']} (of {base['requested']}), φ_base = {base['packing_fraction']:g}"
    kn = up.params["contact"]["kn"]
    assert block["contacts: model, kn, kt (mg/d)"] == f"hooke, {kn:g}, {2 / 7 * kn:g}"
    assert block["engine"] == report_provenance.engine_version(up.manifest.versions)
    assert "Landry" in block["paper"] and "031303 (2004)" in block["paper"]
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).parents[1], capture_output=True,
                          text=True).stdout.strip()
    if head:
        assert head in block["analysed by granwall"]


def test_commit_is_unknown_outside_a_git_checkout(tmp_path):
    assert report_provenance.git_commit(tmp_path) == "unknown"
    assert report_provenance.engine_version({}) == "unknown"
    assert report_provenance.engine_version({"lammps": 20250722}) == "LAMMPS 22 Jul 2025 (20250722)"


def test_undetermined_fits_read_undetermined(campaign):
    root, folder = campaign
    table = pd.read_csv(folder / "fits.csv").query("source == 'stage'")
    md = (folder / "report.md").read_text()
    shown = md_table(md, "run", "## Fits")
    bad = table[table["quality"].str.startswith("undetermined")]
    assert len(bad) >= 1  # a 7 d pile does not determine a Vanel-Clement a
    for row in bad.itertuples():
        line = shown[(shown["run"] == row.run) & (shown["label"] == row.label) & (shown["model"] == row.model)]
        assert len(line) == 1
        assert (line[["l", "kappa", "l/R", "saturation_stress"]] == "undetermined").all(axis=None), line
        assert row.janssen_length_stderr > row.janssen_length or row.a_stderr > abs(row.a)
    good = table[table["quality"] == "ok"]
    for row in good.itertuples():
        line = shown[(shown["run"] == row.run) & (shown["label"] == row.label) & (shown["model"] == row.model)]
        assert line["l"].iloc[0].startswith(f"{row.janssen_length:.3g} ± ")
    # the paper's fit: Vanel-Clement for the packing, Janssen for the upward run, none for the downward one
    kinds = runs_by_kind(root)
    star = shown[shown["paper's fit"] == "★"]
    assert set(star[star["run"] == kinds["packing"].name]["model"]) == {"vanel_clement"}
    assert set(star[star["run"] == kinds["up"].name]["model"]) == {"janssen"}
    assert kinds["down"].name not in set(star["run"])
    # the runs table: an undetermined fit's numbers are the word, not a number
    runs = md_table(md, "run", "## Runs")
    csv = pd.read_csv(folder / "runs.csv").set_index("run")
    for name, row in csv.iterrows():
        if row.get("vanel_clement_fit") == "undetermined":
            assert runs.set_index("run").loc[name, "vanel_clement_l"] == "undetermined"


def test_a_hydrostatic_top_alone_gives_an_undetermined_fit(campaign):
    root, _ = campaign
    run = runs_by_kind(root)["packing"]
    setup = obs.Setup.from_run(run)
    prof = obs.stress_profile(read_profile(run.file("settle", "profile.dat"))[-1].table, setup)
    z0 = obs.pile_height(prof, setup)
    rho_g = fits.bulk_weight_density(obs.packing_fraction(prof, setup, z0))
    fit = fits.fit_vanel_clement(prof["z"], prof["sigma_zz"], z0, rho_g, setup.radius, setup.mu_wall,
                                 z_min=z0 - 5.0, z_max=z0 - 1.0)
    assert fits.quality(fit).startswith("undetermined")
    from granwall.report.figures import fit_label  # noqa: PLC0415

    assert "undetermined" in fit_label(fit) and f"{fit.params['janssen_length']:.3g}" not in fit_label(fit)


def test_figures_follow_the_papers_order(campaign):
    root, folder = campaign
    md = (folder / "report.md").read_text()
    numbers = [int(n) for n in re.findall(r"^### Fig\. (\d+)\.", md, flags=re.M)]
    assert numbers == list(range(1, 11))
    kinds = runs_by_kind(root)
    where = {}  # image stem -> the paper figure it is shown under
    current = None
    for line in md.splitlines():
        m = re.match(r"^### (Fig\. (\d+)\.|Other figures)", line)
        if m:
            current = int(m[2]) if m[2] else "other"
        img = re.match(r"^!\[([^]]+)\]", line)
        if img:
            assert img[1] not in where, f"{img[1]} shown twice"
            where[img[1]] = current
    pngs = {p.stem for p in folder.glob("*.png")}
    assert set(where) == pngs  # every figure shown, once
    up, down, pack = kinds["up"].name, kinds["down"].name, kinds["packing"].name
    assert where[f"fig01_snapshot_{up}"] == 1 and where[f"fig02_profiles_{pack}"] == 2
    assert where[f"fig02_profiles_{up}"] == 2 and where[f"fig02_profiles_{down}"] == 7
    assert where["fig04_final_profiles"] == 4 and where[f"fig05_fits_{up}"] == 5 and where["fig06_kappa"] == 6
    assert where["fig07_downward"] == 7 and where[f"fig08_dz_{up}"] == 8 and where[f"fig10_zeta_{pack}"] == 10
    assert where[f"balance_{up}"] == "other" and where["series_heights"] == "other"
    # the paper's values beside granwall's
    for text in ("κ = 0.44", "κ = 0.63", "≈ 11 mg/d²", "Δz ≈ 0.3 d", "wall peak ≈ 0.9"):
        assert text in md, text
    upward = md_table(md, "run", "### Fig. 2.")
    heights = pd.read_csv(folder / "heights.csv")
    series = heights[(heights["run"] == up) & (heights["source"] == "series")]
    low = series.loc[series["sigma_base"].idxmin()]
    scaled = low["sigma_base"] / (low["packing_fraction"] * kinds["up"].params["particles"]["density"] * 3.0)
    assert upward.set_index("run").loc[up, "sigma_min/(rho g R)"] == f"{scaled:.3g}"


def test_every_column_of_every_table_is_explained(campaign):
    _, folder = campaign
    frames = {p.stem: pd.read_parquet(p) for p in folder.glob("*.parquet")}
    assert {"runs", "fits", "provenance", "zeta_summary", "dz_map"} <= set(frames)
    assert report_columns.undocumented(frames) == []
    md = (folder / "report.md").read_text()
    assert "(not documented)" not in md
    # every table shown in the report is followed by its columns section, naming exactly its columns
    # (a table split into parts: the columns of all its parts, the key columns once)
    shown_part, files_part = md.split("## Table files and their columns")
    lines = shown_part.splitlines()
    shown = 0
    for i, line in enumerate(lines):
        if line.startswith("*Columns of "):
            table_cols = list(table_before(lines, i).columns)
            doc = md_table("\n".join(lines[i:]), "column")
            assert list(doc["column"]) == table_cols
            assert all(u for u in doc["unit"]) and all(m for m in doc["meaning"])
            shown += 1
    assert shown >= 10
    # and every table file has every one of its columns explained
    for name, df in frames.items():
        if len(df.columns):
            doc = md_table(files_part, "column", f"### {name}.csv")
            assert list(doc["column"]) == list(df.columns), name


def test_flagged_states_are_marked_and_warnings_shown(campaign):
    root, folder = campaign
    md = (folder / "report.md").read_text()
    validity = pd.read_csv(folder / "validity.csv")
    flags = md_table(md, "mark")
    assert len(flags) >= 1  # 8 tau of settling leaves these small piles moving: flagged, not quiet
    runs = md_table(md, "run", "## Runs").set_index("run")
    expected = report_paper.marks(validity)  # every flag but an undetermined fit's, per state
    assert [(r.run, r.state, r.mark, r.reason) for r in flags.itertuples()] == \
        [(run, label, mark, why) for (run, label), (mark, why) in expected.items()]
    for row in flags.itertuples():
        assert not re.search(r"fit undetermined", row.reason)
        if row.run in runs.index and runs.loc[row.run, "stage"] == row.state:
            assert runs.loc[row.run, "pile_height"].endswith(f"⚠{row.mark}")
    for name, row in runs.iterrows():
        if (name, row["stage"]) not in expected:
            assert "⚠" not in row["pile_height"] + row["sigma_base"]
    warnings = [w for r in runs_by_kind(root).values() for w in r.manifest.warnings]
    for w in warnings:
        assert w in md
    assert "LAMMPS warning lines" in md


def test_damaged_files_are_named_first(campaign, tmp_path):
    root, _ = campaign
    copy = tmp_path / "small"
    shutil.copytree(root, copy, ignore=shutil.ignore_patterns("analysis"))
    up = runs_by_kind(copy)["up"]
    damaged = up.file("relax", "profile.dat")
    damaged.write_text(damaged.read_text().replace("1", "2", 3))
    folder = analyze(copy)
    md = (folder / "report.md").read_text()
    box = next(line for line in md.splitlines() if line.startswith("> **⚠"))
    assert re.search(r"[1-9]\d* damaged files", box), box
    assert md.index("Damaged files") < md.index("## Runs")
    table = md_table(md, "run", "### Damaged files")
    assert damaged.name in set(table["file"]) and up.name in set(table["run"])


def test_html_fits_a_1400px_screen(campaign):
    _, folder = campaign
    page = (folder / "report.html").read_text()
    width = int(re.search(r"body\{[^}]*max-width:(\d+)px", page)[1])
    assert width <= 1400
    assert re.search(r"\.scroll\{overflow-x:auto", page) and re.search(r"img\{max-width:100%", page)
    tables = page.count("<table")
    assert tables > 10 and page.count("<div class='scroll'><table") == tables
    assert page.count("<img ") == len(list(folder.glob("*.png")))
    index = json.loads((folder / "index.json").read_text())
    assert "provenance.csv" in index["files"] and "report.html" in index["files"]
    assert np.isfinite(width)


def test_the_top_bin_height_reads_a_peak_at_coulomb_against_the_plateau():
    top_bin_height = report_paper.top_bin_height
    lo = np.arange(25) * 0.04
    flat = pd.DataFrame({"bin_lo": lo, "bin_hi": lo + 0.04, "density": np.ones(25)})
    assert top_bin_height(flat) == pytest.approx(1.0)
    peaked = flat.assign(density=np.where(lo >= 0.96 - 1e-9, 3.0, 1.0))
    assert top_bin_height(peaked) == pytest.approx(3.0)
    emptied = flat.assign(density=np.where(lo >= 0.96 - 1e-9, 0.25, 1.0))
    assert top_bin_height(emptied) == pytest.approx(0.25)


def test_the_report_opens_with_the_result(campaign):
    root, folder = campaign
    md = (folder / "report.md").read_text()
    heads = re.findall(r"^## (.+)$", md, flags=re.M)
    assert heads[0] == "Result: each run beside the paper"
    order = [md.index(f"## {h}") for h in ("Result", "Flags", "Figures", "Runs", "Provenance", "Table files")]
    assert order == sorted(order)
    summary = md_table(md, "run", "## Result")
    runs = pd.read_csv(folder / "runs.csv").set_index("run")
    kinds = runs_by_kind(root)
    assert list(summary["run"][::2]) == [kinds[k].name for k in ("packing", "up", "down")]
    assert set(summary["run"][1::2]) == {"↳ paper"}
    up = summary.set_index("run").loc[kinds["up"].name]
    assert up["kappa"].startswith(report_paper.with_error(runs.loc[kinds["up"].name, "janssen_kappa"],
                                                          runs.loc[kinds["up"].name, "janssen_kappa_stderr"], False))
    assert up["kappa"].endswith("(J)") and up["state"].startswith("+0.1 d/τ over Δz = 0.3 d")
    assert up["wall share"].startswith(f"{100 * runs.loc[kinds['up'].name, 'wall_fraction']:.1f} %")
    paper_up = summary.iloc[list(summary["run"]).index(kinds["up"].name) + 1]
    assert paper_up["kappa"] == "0.44 (J)" and paper_up["z0"] == "+3.7 %"
    assert summary.iloc[1]["zeta wall"] == "peak ≈ 0.9"  # the paper's original packing
    pile = runs.loc[kinds["packing"].name, "pile_height"]
    assert summary.iloc[0]["z0"].startswith(report_paper.num(pile))


class _Tables(HTMLParser):
    """Every <table> of a page as rows of cell texts."""

    def __init__(self):
        super().__init__()
        self.tables, self.cell = [], None

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self.tables.append([])
        elif tag == "tr":
            self.tables[-1].append([])
        elif tag in ("td", "th"):
            self.cell = ""

    def handle_endtag(self, tag):
        if tag in ("td", "th"):
            self.tables[-1][-1].append(self.cell.strip())
            self.cell = None

    def handle_data(self, data):
        if self.cell is not None:
            self.cell += data


def html_tables(page: str) -> list[pd.DataFrame]:
    parser = _Tables()
    parser.feed(page)
    return [pd.DataFrame(rows[1:], columns=rows[0]) for rows in parser.tables if rows]


def test_no_table_is_wider_than_the_page(campaign):
    _, folder = campaign
    tables = html_tables((folder / "report.html").read_text())
    assert len(tables) > 10
    for table in tables:
        assert render.table_chars(table) <= render.PAGE_CHARS, list(table.columns)
    md = (folder / "report.md").read_text()
    runs = pd.read_csv(folder / "runs.csv")
    shown = md_table(md, "run", "## Runs")  # 30-odd columns: shown in parts, rejoined here
    assert list(shown.columns) == list(pages.runs_table(runs).columns) and len(shown.columns) >= 30
    assert shown["run"].tolist() == runs["run"].tolist()
    assert re.search(r"^\*Part 2 of \d+ ", md[md.index("## Runs"):], flags=re.M)


def test_split_wide_keeps_the_keys_and_every_column():
    wide = pd.DataFrame({"run": ["a-very-long-run-name-0123456789"] * 3, "label": ["relax"] * 3,
                         **{f"column_{k:02d}": [1.23456, 2.5, 3.0] for k in range(32)}})
    parts = render.split_wide(wide)
    assert len(parts) > 1 and all(render.table_chars(p) <= render.PAGE_CHARS for p in parts)
    assert all(list(p.columns[:2]) == ["run", "label"] for p in parts)
    assert [c for p in parts for c in p.columns[2:]] == list(wide.columns[2:])
    narrow = wide.iloc[:, :6]
    assert len(render.split_wide(narrow)) == 1


def test_captions_state_the_runs_own_conditions(campaign):
    root, folder = campaign
    md = (folder / "report.md").read_text()
    kinds = runs_by_kind(root)
    captions = dict(re.findall(r"^\*(fig\w+[^:]*): (.*)\*$", md, flags=re.M))
    up, down = kinds["up"], kinds["down"]
    dt = f"dt = {up.timestep:g} τ"
    text = captions[f"fig02_profiles_{up.name}"]
    assert text.startswith("granwall, +0.1 d/τ over Δz = 0.3 d (3 τ), stopped at once, relaxed") and dt in text
    assert "R = 3 d" in text and "Beside it the paper's Fig. 2: " in text and "v_s = 1e-2 d/τ" in text
    assert text.index("+0.1 d/τ") < text.index("1e-2 d/τ")  # the run's own first
    text = captions[f"fig02_profiles_{down.name}"]
    assert text.startswith("granwall, -0.1 d/τ") and "the paper's Fig. 7: " in text and "-1e-4 d/τ" in text
    assert "original packing (settle end)" in captions[f"fig02_profiles_{kinds['packing'].name}"]
    for stem, text in captions.items():
        assert text.startswith("granwall, ") or not stem.startswith(("fig0", "fig1")), stem


def test_warning_counts_count_every_log_line(campaign, tmp_path):
    root, folder = campaign
    table = pd.read_csv(folder / "warnings.csv")
    for row in table.itertuples():
        run = load_run(root / row.run)
        lines = [line.rstrip() for log in run.folder.logs() for line in log.read_text().splitlines()]
        assert row.count == lines.count(row.warning) >= 1
    # a warning printed three more times counts three more
    copy = tmp_path / "small"
    shutil.copytree(root, copy, ignore=shutil.ignore_patterns("analysis"))
    name, text = table.iloc[0]["run"], table.iloc[0]["warning"]
    run = load_run(copy / name)
    with run.folder.log.open("a") as log:
        log.write(f"{text}\n" * 3)
    counts = report_logs.warning_counts({name: run}, table[table["run"] == name][["run", "warning"]])
    assert counts["count"].iloc[0] == table.iloc[0]["count"] + 3
    # granwall status counts the same lines
    total = int(table[table["run"] == name]["count"].sum()) + 3
    note = status.warning_note(run.manifest.warnings, run.folder.warning_lines())
    assert note.startswith(f"{total} LAMMPS warning line(s) ({len(run.manifest.warnings)} distinct): ")
    md = (folder / "report.md").read_text()
    assert f"{int(table['count'].sum())} LAMMPS warning lines ({len(table)} distinct)" in md


def test_titles_wrap_between_words_and_name_parts():
    from granwall.report.figures import wrap_title  # noqa: PLC0415

    assert wrap_title("packing-b0ac3fd2a1:settle", 14).splitlines() == ["packing-", "b0ac3fd2a1:", "settle"]
    lines = wrap_title(r"Fig. 2 style: demo_v+0.1-561b0b5461: $v_s = -0.1\,d/\tau$", 30).splitlines()
    assert lines == ["Fig. 2 style: demo_v+0.1-", "561b0b5461:", r"$v_s = -0.1\,d/\tau$"]  # never inside $...$
    assert wrap_title("short title", 20) == "short title"
    for line in wrap_title("the wall moves up at a speed of one tenth", 12).splitlines():
        assert len(line) <= 12 and not line.startswith(" ")


def test_a_height_change_is_a_share_of_the_grains_column_above_the_frozen_base():
    # a 44 d column on a 2 d base rising by 1 d: +2.27 %, not the +2.17 % of the surface's absolute z
    assert report_paper.height_percent(47.0, 46.0, 2.0) == pytest.approx(100.0 / 44.0)
    assert report_paper.height_percent(47.0, 46.0, 0.0) == pytest.approx(100.0 / 46.0)
    assert math.isnan(report_paper.height_percent(float("nan"), 46.0, 2.0))
