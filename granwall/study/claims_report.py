"""The paper's claims in one analysis (``granwall analyze OUTDIR``): every claim of
granwall.study.claims evaluated, by the rules of granwall.study.claims_rules, on the tables the
analysis has just written, as claims.md and claims.csv in the analysis folder and as the section
"The paper's claims" of report.md and report.html, right after their summary.

The report builder (granwall.report) sits below this layer and knows nothing of the claims: the
section goes into the finished pages between ``<!-- claims:begin -->`` and ``<!-- claims:end -->``
(replaced on every call, so a rerun leaves one section): in place of a ``<!-- claims -->`` hook where
the page has one, else before the first section after the opening "Result" (or "Summary"), else
before the first section.
claims.md and claims.csv join the analysis' index.json, so an analysis that no longer writes them
removes them.
"""

from __future__ import annotations

import html
import json
import os
import re
from pathlib import Path

import pandas as pd

from granwall.study import claims
from granwall.study.claims_rules import RULES
from granwall.study.claims_tables import Tables

TITLE = "The paper's claims"
HOOK = "<!-- claims -->"
BEGIN, END = "<!-- claims:begin -->", "<!-- claims:end -->"
INTRO = ("Every claim of the paper that granwall confronts (granwall.study.claims_data, claims_after), decided on "
         "this analysis' own tables by the rules below: a claim is decided only at the paper's own state (its wall "
         "velocity, travel, stop and contact law); where these runs have no such state it is 'not tested', with the "
         "cost of the missing run and the nearest state shown as context only. ⚠: a flagged state (section Flags). "
         "Every part and state: claims.csv. The committed results of every campaign together: results/claims.md.")


def claims_table(folder: Path, campaign: str) -> pd.DataFrame:
    """One row per claim, part and radius (claims.evaluate) from the tables in analysis ``folder``."""
    return claims.evaluate(Tables.load_folders([(campaign, Path(folder))]))


def tally(table: pd.DataFrame) -> str:
    """'holds 5, partly 3, ...': the claims' verdicts over the table's rows (claim and radius)."""
    verdicts = pd.Series([row[4].strip("*").split(":")[0] for row in claims.rows(table)], dtype=object)
    counts = verdicts.value_counts()
    order = ("holds", "partly", "differs", "not decided", "not tested")
    return "Verdicts (one per claim and radius): " + ", ".join(f"{v} {counts[v]}" for v in order if v in counts) + "."


def section_markdown(table: pd.DataFrame) -> str:
    return f"## {TITLE}\n\n{INTRO}\n\n{tally(table)}\n\n{RULES}\n\n{claims.markdown(table)}"


def _bold(text: str) -> str:
    return re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", html.escape(text, quote=False)).replace("&lt;br&gt;", "<br>")


def section_html(table: pd.DataFrame) -> str:
    rules = "".join(f"<li>{_bold(item.strip())}</li>" for item in RULES.split("\n* "))
    head = "".join(f"<th>{html.escape(h, quote=False)}</th>" for h in claims.HEADER)
    body = "".join("<tr>" + "".join(f"<td>{_bold(x)}</td>" for x in row) + "</tr>" for row in claims.rows(table))
    intro = (f"<h2>{html.escape(TITLE, quote=False)}</h2><p>{html.escape(INTRO, quote=False)}</p>"
             f"<p>{html.escape(tally(table), quote=False)}</p>")
    return (f"{intro}<ul>{rules.replace('<li>* ', '<li>')}</ul>"
            f"<div class='scroll'><table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div>\n")


def insert(page: str, section: str, heading: str) -> str:
    """``page`` with ``section`` between BEGIN and END: where it was, else at the HOOK, else before
    the first section (``heading`` starts one: '\\n## ' or '<h2>') after the report's opening result
    ('Result', report.summary; or 'Summary'), else before the first."""
    block = f"{BEGIN}\n{section.rstrip()}\n{END}\n"
    old = re.compile(re.escape(BEGIN) + ".*?" + re.escape(END) + "\n?", re.S)
    if old.search(page):
        return old.sub(lambda _: block, page, count=1)
    if HOOK in page:
        return page.replace(HOOK, block.rstrip("\n"), 1)
    starts = [m.start() for m in re.finditer(re.escape(heading), page)]
    summary = next((i for i, s in enumerate(starts) if page[s:].lstrip("\n").startswith(
        ("## Summary", "<h2>Summary", "## Result", "<h2>Result"))), None)
    after = starts[summary + 1:] if summary is not None else starts
    at = after[0] + (1 if heading.startswith("\n") else 0) if after else len(page)
    return page[:at] + block + ("\n" if heading.startswith("\n") else "") + page[at:]


def _index(folder: Path, names: list[str]) -> None:
    """Add ``names`` to the analysis' index.json (written atomically), if it has one."""
    index = folder / "index.json"
    if not index.exists():
        return
    data = json.loads(index.read_text())
    data["files"] = sorted(set(data.get("files", [])) | set(names))
    tmp = folder / f".index-{os.getpid()}.json"
    tmp.write_text(json.dumps(data, indent=1) + "\n")
    os.replace(tmp, index)


def attach(folder: Path, campaign: str) -> list[Path]:
    """Evaluate the claims on analysis ``folder`` (its campaign named ``campaign``), write claims.md and
    claims.csv there and the section into its report.md and report.html; return the two tables' paths."""
    folder = Path(folder)
    table = claims_table(folder, campaign)
    md, csv = folder / "claims.md", folder / "claims.csv"
    md.write_text(section_markdown(table))
    table.to_csv(csv, index=False)
    for page, section, heading in ((folder / "report.md", section_markdown(table), "\n## "),
                                   (folder / "report.html", section_html(table), "<h2>")):
        if page.exists():  # replaced whole, never half-written (a reader or a second analyze sees one page)
            tmp = page.with_name(f".{page.name}-{os.getpid()}")
            tmp.write_text(insert(page.read_text(), section, heading))
            os.replace(tmp, page)
    _index(folder, [md.name, csv.name])
    return [md, csv]
