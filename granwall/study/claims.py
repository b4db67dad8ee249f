"""Every claim of Landry & Grest (2004) against the committed analysis tables: the claims table.

    python -m granwall.study.claims results -o results/claims.md [--update REPRODUCTION.md] [--check]

reads every campaign folder under ``results`` (granwall.study.claims_tables), decides each part of
each claim (granwall.study.claims_data, claims_after) at each radius by the rules of
granwall.study.claims_rules, and writes ``claims.md`` (the rules, then one row per claim and radius)
and ``claims.csv`` (one row per part and radius: the paper's value, granwall's with its uncertainty,
the runs and table it came from, the verdict, the context and cost where not tested). ``--update``
rewrites that file's generated blocks, ``<!-- rules:begin -->`` ... ``<!-- rules:end -->`` and one
``<!-- claims-3.N:begin -->`` ... ``<!-- claims-3.N:end -->`` per section of claims; ``--check``
fails (exit 1) where they differ from what the tables give, and writes nothing.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

import pandas as pd

from granwall.study import claims_after, claims_data
from granwall.study.claims_rules import RULES, Measured, Result, decide, radii
from granwall.study.claims_tables import Tables

CLAIMS = claims_data.CLAIMS + claims_after.CLAIMS
#: At most this many states listed per part in the markdown table (claims.csv has them all).
SHOWN = 5


def fmt(x: float) -> str:
    if x == math.inf:
        return "never settled"
    if math.isnan(x):
        return "–"
    return f"{x:.3g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.2e}"


def shown(m: Measured) -> str:
    err = "" if math.isnan(m.err) or not m.err else f" ± {fmt(m.err)}"
    flag = " ⚠" if m.flags else ""
    state = f"{m.v:+g} d/τ, {m.travel:.3g} d, " if not math.isnan(m.v) else ""
    return f"{fmt(m.value)}{err}{flag} ({state}{m.label}; {m.table})"


def listed(values: list[Measured]) -> str:
    text = "; ".join(shown(m) for m in values[:SHOWN])
    return text + (f"; … {len(values) - SHOWN} more (claims.csv)" if len(values) > SHOWN else "")


def claim_verdict(results: list[Result]) -> str:
    verdicts = [r.verdict for r in results]
    if all(v == "holds" for v in verdicts):
        return "holds"
    if any(v in ("holds", "partly") for v in verdicts):
        return "partly"
    for v in ("differs", "not decided"):
        if v in verdicts:
            return v
    return "not tested"


def evaluate(t: Tables) -> pd.DataFrame:
    """One row per claim, part and radius (the radii of the committed runs)."""
    rows = []
    for claim in CLAIMS:
        for radius in radii(t):
            for i, part in enumerate(claim.parts):
                r = decide(t, part, radius)
                rows.append(dict(claim=claim.number, part=chr(97 + i), radius=radius, section=claim.section,
                                 where=claim.where, statement=claim.statement, sub_claim=part.text, paper=part.paper,
                                 state=part.state.text or part.state.kind, observable=str(part.obs),
                                 test=str(part.test), verdict=r.verdict, detail=r.detail,
                                 value=listed(r.values), context=listed(r.context), cost=r.cost,
                                 figure=claim.figure, note=claim.note, n_values=len(r.values)))
    return pd.DataFrame(rows)


def cell(text: str) -> str:
    """Text safe inside a markdown table cell."""
    return str(text).replace("|", "\\|")


def _part_cell(p: pd.Series) -> str:
    head = f"({p['part']}) {p['sub_claim']} [{p['state']}]: {p['observable']} {p['test']}"
    if p["verdict"] == "not tested":
        cost = f"; cost {p['cost']}" if p["cost"] else ""
        body = f"**not tested** ({p['detail']}{cost})" + (f"; nearest: {p['context']}" if p["context"] else "")
    elif p["verdict"] == "not decided":
        body = f"**not decided** ({p['detail']}): {p['context']}"
    else:
        body = f"{p['value']} → **{p['verdict']}**" + (f" ({p['detail']})" if p["detail"] else "")
    return f"{head}: {body}"


HEADER = ("#", "R", "the paper", "granwall: each part, its state, value ± uncertainty (runs; table)", "verdict", "figure")


def rows(table: pd.DataFrame, section: str | None = None) -> list[tuple[str, ...]]:
    """The claims table's rows (of one section of REPRODUCTION.md, or all), as HEADER's cells in plain
    text (parts joined by <br>, verdicts in **bold**): one row per claim and radius; a radius other than
    the main one only where something was decided there."""
    main = table.groupby("radius")["n_values"].sum().idxmax() if len(table) else None
    table = table if section is None else table[table["section"] == section]
    out = []
    for (number, radius), parts in table.groupby(["claim", "radius"], sort=True):
        results = [Result(v) for v in parts["verdict"]]
        if radius != main and all(r.verdict == "not tested" for r in results):
            continue
        first = parts.iloc[0]
        verdict = claim_verdict(results)
        if verdict == "partly":
            verdict += ": " + ", ".join(f"({p['part']}) {p['verdict']}" for _, p in parts.iterrows())
        paper = f"{first['statement']} ({first['where']}): " + "; ".join(
            f"({p['part']}) {p['paper']}" for _, p in parts.iterrows())
        cells = "<br>".join(_part_cell(p) for _, p in parts.iterrows())
        if first["note"]:
            cells += f"<br>Note (no committed table): {first['note']}"
        out.append((str(number), f"{radius:g} d", paper, cells, f"**{verdict}**", str(first["figure"])))
    return out


def markdown(table: pd.DataFrame, section: str | None = None) -> str:
    """The claims table (of one section of REPRODUCTION.md, or all) as a markdown table (rows)."""
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    lines += ["| " + " | ".join(cell(x) for x in row) + " |" for row in rows(table, section)]
    return "\n".join(lines).replace("\n\n", "\n") + "\n"


def replace_block(text: str, name: str, body: str) -> str:
    pattern = re.compile(rf"(<!-- {name}:begin -->\n).*?(<!-- {name}:end -->)", re.S)
    if not pattern.search(text):
        raise SystemExit(f"no <!-- {name}:begin --> ... <!-- {name}:end --> block to rewrite")
    return pattern.sub(lambda m: m.group(1) + body + m.group(2), text)


def rewrite(text: str, made: dict[str, str]) -> str:
    """``text`` with every generated block replaced by ``made``'s."""
    for name, body in made.items():
        text = replace_block(text, name, body)
    return text


def blocks(results: Path) -> tuple[dict[str, str], pd.DataFrame]:
    """The generated blocks of REPRODUCTION.md (rules; claims-3.1 ... claims-3.7) and the parts table."""
    table = evaluate(Tables.load(results))
    made = {"rules": RULES + "\n"}
    for section in sorted(set(table["section"])):
        made[f"claims-{section}"] = markdown(table, section)
    return made, table


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m granwall.study.claims", description=__doc__.split("\n\n")[0])
    ap.add_argument("results", type=Path, help="folder of campaign result folders (results/)")
    ap.add_argument("-o", "--output", type=Path, help="claims.md to write (claims.csv beside it)")
    ap.add_argument("--update", type=Path, help="a markdown file whose claims and rules blocks to rewrite")
    ap.add_argument("--check", action="store_true", help="with --update: fail where the file differs, write nothing")
    args = ap.parse_args(argv)
    made, table = blocks(args.results)
    if args.output:
        args.output.parent.mkdir(parents=True, exist_ok=True)
        args.output.write_text(RULES + "\n\n" + markdown(table))
        table.to_csv(args.output.with_suffix(".csv"), index=False)
    if args.update:
        old = args.update.read_text()
        new = rewrite(old, made)
        if args.check:
            if new != old:
                print(f"{args.update}: the claims table is stale; run python -m granwall.study.claims "
                      f"{args.results} --update {args.update}", file=sys.stderr)
                return 1
        elif new != old:
            args.update.write_text(new)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
