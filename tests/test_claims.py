"""The claims table (granwall.study.claims) from the committed results/: REPRODUCTION.md's generated
blocks are what the tables give, the rules give the verdicts a referee would, and the uncertainties
over seeds are the replicates table's."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pandas as pd
import pytest

from granwall.study import claims
from granwall.study.claims_rules import Measured, decide, passes, pooled
from granwall.study.claims_schema import PACKING, Obs, Part, Test, st
from granwall.study.claims_tables import Tables

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"


@pytest.fixture(scope="module")
def made() -> tuple[dict, pd.DataFrame]:
    return claims.blocks(RESULTS)


@pytest.fixture(scope="module")
def table(made) -> pd.DataFrame:
    return made[1]


@pytest.fixture(scope="module")
def tables() -> Tables:
    return Tables.load(RESULTS)


def verdict(table: pd.DataFrame, number: int, radius: float = 5.0) -> str:
    parts = table[(table["claim"] == number) & (table["radius"] == radius)]
    return claims.claim_verdict([claims.Result(v) for v in parts["verdict"]])


def test_reproduction_md_blocks_match_the_committed_tables(made):
    text = (ROOT / "REPRODUCTION.md").read_text()
    assert claims.rewrite(text, made[0]) == text, "run python -m granwall.study.claims results --update REPRODUCTION.md"
    assert (RESULTS / "claims.md").read_text() == claims.RULES + "\n\n" + claims.markdown(made[1])


def test_check_fails_on_a_stale_block_and_update_repairs_it(tmp_path, made, monkeypatch):
    good = (ROOT / "REPRODUCTION.md").read_text()
    stale = tmp_path / "R.md"
    stale.write_text(good.replace("**differs**", "**holds**", 1))
    monkeypatch.setattr(claims, "blocks", lambda results: made)       # the tables were read once above
    assert claims.main([str(RESULTS), "--update", str(stale), "--check"]) == 1
    assert claims.main([str(RESULTS), "--update", str(stale)]) == 0
    assert stale.read_text() == good


def test_a_file_without_the_blocks_is_refused(tmp_path, made):
    with pytest.raises(SystemExit, match="block to rewrite"):
        claims.rewrite("no blocks here\n", made[0])


def test_every_claim_once():
    assert [c.number for c in claims.CLAIMS] == list(range(1, 39))
    assert all(c.parts for c in claims.CLAIMS)


@pytest.mark.parametrize("number, expected", [
    (2, "not tested"),       # the original stress is absolute at R = 10 d: a need not scale with R
    (3, "differs"), (5, "differs"),
    (8, "partly"),           # a drop > 3x, but the scaled minimum is above the paper's
    (10, "differs"),         # 90 % of the drop is done within ~0.08 d at every speed (not ~0.3 d)
    (17, "not tested"), (18, "not tested"),   # 100 d and 5.7 d of travel were never run
    (19, "partly"), (21, "not tested"),
    (22, "differs"),         # most relaxations take longer than 10 tau
    (23, "not tested"), (24, "not tested"),
    (26, "not decided"), (28, "not decided"), (29, "not decided"),   # every downward state is flagged
    (27, "not tested"), (30, "not tested"), (32, "not tested"),
    (34, "partly"), (36, "not decided"), (37, "not tested"), (38, "partly"),
])
def test_verdicts_follow_the_rules(table, number, expected):
    assert verdict(table, number) == expected


def test_not_tested_gives_cost_and_the_nearest_state(table):
    row = table[(table["claim"] == 17) & (table["part"] == "a") & (table["radius"] == 5.0)].iloc[0]
    assert "core-h at R = 5 d" in row["cost"]
    assert "+0.1 d/τ, 5 d" in row["context"]       # the longest 0.1 d/tau move, as context only
    assert row["value"] == ""


def test_not_decided_names_the_flag(table):
    row = table[(table["claim"] == 26) & (table["radius"] == 5.0)].iloc[0]
    assert "largest overlap" in row["detail"]


def test_seed_spread_is_the_replicates_tables(tables):
    t = tables
    part = Part("wall zeta", "", PACKING, Obs("col", ("runs", "zeta_wall")), Test("below", hi=1.0))
    runs = t.meta[(t.meta["kind"] == "packing") & (t.meta["radius"] == 5.0) & (t.meta["timestep"] > 4e-4)]
    (group,) = pooled(t, part, runs)
    rep = pd.read_csv(RESULTS / "paper-small-stop" / "replicates.csv")
    row = rep[(rep["kind"] == "packing") & (rep["observable"] == "zeta_wall")].iloc[0]
    assert "3 seeds" in group.label
    assert math.isclose(group.value, row["mean"], rel_tol=1e-9) and math.isclose(group.err, row["std"], rel_tol=1e-9)


def test_a_state_with_only_flagged_runs_is_not_decided_and_one_without_runs_not_tested(tables):
    t = tables
    down = Part("", "", st((-0.01,), -1.6, "relax", sign=-1), Obs("height_change"), Test("below", hi=0.0))
    assert decide(t, down, 5.0).verdict == "not decided"
    far = Part("", "", st((-0.01,), -40.0, "relax", sign=-1), Obs("height_change"), Test("below", hi=0.0))
    result = decide(t, far, 5.0)
    assert result.verdict == "not tested" and "over 40 d" in result.detail and result.context


def test_value_tests_count_the_uncertainty():
    test = Test("between", lo=1.0, hi=1.3)
    assert passes(test, Measured(0.9, 0.15, "", ""))
    assert not passes(test, Measured(0.9, 0.05, "", ""))
    assert not passes(Test("above", lo=3.0), Measured(2.0, math.nan, "", ""))


# ---- the claims in a report (granwall analyze) ---------------------------------------------------

def test_the_claims_section_goes_after_the_summary_or_at_the_hook_once():
    from granwall.study.claims_report import BEGIN, END, insert

    page = "# t\n\nintro\n\n## Summary\n\ns\n\n## Provenance\n\np\n"
    once = insert(page, "## The paper's claims\n\nrows\n", "\n## ")
    assert once.index("## Summary") < once.index(BEGIN) < once.index(END) < once.index("## Provenance")
    again = insert(once, "## The paper's claims\n\nnew rows\n", "\n## ")
    assert again.count(BEGIN) == 1 and "new rows" in again and "\nrows" not in again.replace("new rows", "")
    hooked = insert("# t\n\n<!-- claims -->\n\n## Runs\n", "## C\n", "\n## ")
    assert hooked.index(BEGIN) == hooked.index("# t\n\n") + len("# t\n\n")
    no_summary = insert("<h1>t</h1><h2>Provenance</h2>", "<h2>C</h2>", "<h2>")
    assert no_summary.index("<h2>C</h2>") < no_summary.index("<h2>Provenance</h2>")


def test_attach_writes_the_claims_of_one_analysis_into_its_report(tmp_path):
    """On a copy of a committed analysis folder: claims.md, claims.csv, the report's section, the index."""
    import json
    import shutil

    from granwall.study import claims_report

    folder = tmp_path / "analysis"
    shutil.copytree(RESULTS / "paper-r10", folder)
    (folder / "report.html").write_text("<h1>t</h1><h2>Summary</h2><p>s</p><h2>Provenance</h2>")
    paths = claims_report.attach(folder, "paper-r10")
    table = pd.read_csv(paths[1])
    one = table[(table["claim"] == 2) & (table["radius"] == 10.0)].iloc[0]
    assert one["verdict"] == "holds" and "paper-r10:81710d4870" in one["value"]  # the run and its table
    report = (folder / "report.md").read_text()
    assert report.count("## The paper's claims") == 1 and "| 2 | 10 d |" in report
    tally = re.search(r"Verdicts \(one per claim and radius\): (.*)\.", report).group(1)
    block = report[report.index("| # |"):report.index("<!-- claims:end -->")]
    assert sum(int(x.rsplit(" ", 1)[1]) for x in tally.split(", ")) == block.count("\n| ")   # one per row
    page = (folder / "report.html").read_text()
    assert page.index("<h2>Summary</h2>") < page.index("<h2>The paper's claims</h2>") < page.index("<h2>Provenance")
    assert "<b>holds</b>" in page and "**" not in page
    assert {"claims.md", "claims.csv"} <= set(json.loads((folder / "index.json").read_text())["files"])


def test_the_end_of_the_drop_is_not_the_lowest_sample_of_the_flat_valley(tables):
    """Claim 10: at 0.1 d/tau the stress is in its valley from the first series sample on; the valley's
    lowest (noisiest) sample lies past 0.3 d, which the travel of the drop's end must not follow."""
    from granwall.study.claims_observe import travel_drop_done

    run = "paper-small_v+0.1_dz5_dt0.000414-246c1b7e53"
    s = tables.series("heights", run)
    s = s[s["travel"] <= 1.6]
    lowest = float(s.loc[s["sigma_base"].idxmin(), "travel"])
    done, _, _ = travel_drop_done(tables, run, "series")
    assert lowest > 0.3 and done == pytest.approx(float(s["travel"].iloc[0]))


def test_every_part_of_every_claim_names_an_observable_that_exists():
    from granwall.study.claims_data import CLAIMS
    from granwall.study.claims_observe import OBSERVABLES

    unknown = [(c.number, p.obs.name) for c in CLAIMS for p in c.parts if p.obs.name not in OBSERVABLES]
    assert not unknown, unknown
