"""The report's blocks rendered as Markdown (report.md) and HTML (report.html), and wide tables split
so that none is wider than the page.

A block is a tuple (kind, payload...): ("h1"|"h2"|"h3", text), ("p", text), ("paper", text),
("granwall", text), ("box", text), ("kv", [(what, value)]), ("table", DataFrame),
("columns", table name, [column names]) and ("img", png path, caption).

Width: the HTML page is at most PAGE_PX wide (a 1,400 px screen) with 12 px table text, ~6.7 px a
character: PAGE_CHARS characters of cells (2 characters of padding each). A cell's text wraps at
spaces (the browser narrows a column to fit the page), and a name without spaces (a run folder)
anywhere (CSS overflow-wrap); a column is counted at its widest cell wrapped to lines of
CELL_CHARS characters, a word no wider than NAME_CHARS. ``split_wide`` cuts a table whose columns
need more than PAGE_CHARS characters together into several tables, each repeating the key columns
(run, label, ...) first.
"""

from __future__ import annotations

import base64
import html

import pandas as pd

from granwall.report import columns as docs
from granwall.report import paper

#: Page width (px) and the characters of 12 px sans-serif that fit on it (1,328 px inside the margins).
PAGE_PX = 1360
PAGE_CHARS = 190
#: A cell of text counts as wrapped at spaces to lines of this many characters.
CELL_CHARS = 24
#: A word longer than this (a run folder's name) breaks anywhere (CSS overflow-wrap: anywhere).
NAME_CHARS = 24
#: Columns that say which row it is: repeated first in every part of a split table.
KEYS = ("run", "label", "state", "stage", "model", "region", "interval", "band", "group", "observable", "mark")
CSS = (f"body{{font-family:sans-serif;max-width:{PAGE_PX}px;margin:auto;padding:0 16px;line-height:1.35}}"
       ".scroll{overflow-x:auto;max-width:100%;margin:6px 0}table{border-collapse:collapse;font-size:12px}"
       "td,th{border:1px solid #ccc;padding:2px 6px;vertical-align:top;max-width:38em;overflow-wrap:anywhere}"
       "th{background:#f3f3f3}"
       "img{max-width:100%;height:auto}figure{margin:10px 0}figcaption{font-size:12px;color:#333}"
       ".flags{border:2px solid #c33;background:#fff4f4;padding:4px 12px;margin:8px 0}"
       ".paper{border-left:4px solid #36c;padding-left:8px}.granwall{border-left:4px solid #393;padding-left:8px}"
       "details{margin:4px 0 12px}summary{cursor:pointer;font-size:12px}")


# ---- width ---------------------------------------------------------------------------------------

def _text(v) -> str:
    return v if isinstance(v, str) else paper.num(v)


def cell_chars(text: str) -> int:
    """Characters a cell needs on the page: its longest line once wrapped at spaces to CELL_CHARS,
    a word longer than NAME_CHARS breaking at NAME_CHARS."""
    words = [min(len(w), NAME_CHARS) for w in str(text).split()] or [0]
    return max(max(words), min(len(str(text)), CELL_CHARS))


def column_chars(df: pd.DataFrame, col) -> int:
    """Characters column ``col`` of ``df`` needs (its header and its widest cell) plus 2 of padding."""
    cells = [cell_chars(_text(v)) for v in df[col].tolist()]
    return max([cell_chars(str(col)), *cells]) + 2


def table_chars(df: pd.DataFrame) -> int:
    """Characters a table needs on the page (sum of column_chars)."""
    return sum(column_chars(df, c) for c in df.columns)


def split_wide(df: pd.DataFrame, limit: int = PAGE_CHARS) -> list[pd.DataFrame]:
    """``df`` as tables of at most ``limit`` characters each (table_chars): the leading key columns
    (KEYS) start every part, the other columns follow in order; one table when it fits."""
    if table_chars(df) <= limit or len(df.columns) < 2:
        return [df]
    cols = list(df.columns)
    keys = []
    for c in cols:
        if c not in KEYS or len(keys) == 2:
            break
        keys.append(c)
    keys = keys or cols[:1]
    base = sum(column_chars(df, c) for c in keys)
    parts, current, used = [], [], base
    for c in (c for c in cols if c not in keys):
        width = column_chars(df, c)
        if current and used + width > limit:
            parts.append(current)
            current, used = [], base
        current.append(c)
        used += width
    parts.append(current)
    return [df[keys + part] for part in parts]


# ---- Markdown --------------------------------------------------------------------------------------

def _cell_md(v) -> str:
    return _text(v).replace("|", "\\|").replace("\n", " ")


def md_table(df: pd.DataFrame) -> list[str]:
    lines = ["| " + " | ".join(_cell_md(str(c)) for c in df.columns) + " |", "|" + "---|" * len(df.columns)]
    lines += ["| " + " | ".join(_cell_md(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return lines + [""]


def columns_frame(name: str, columns) -> pd.DataFrame:
    return pd.DataFrame(docs.rows(name, columns), columns=["column", "unit", "meaning"])


def markdown(content: list[tuple]) -> str:
    lines = []
    for kind, *payload in content:
        if kind in ("h1", "h2", "h3"):
            lines += ["#" * int(kind[1]) + " " + payload[0], ""]
        elif kind in ("p", "granwall"):
            lines += [payload[0], ""]
        elif kind == "paper":
            lines += [f"> {payload[0]}", ""]
        elif kind == "box":
            lines += [f"> **⚠ {payload[0]}**", ""]
        elif kind in ("kv", "table"):
            df = pd.DataFrame(payload[0], columns=["what", "value"]) if kind == "kv" else payload[0]
            parts = split_wide(df)
            for k, part in enumerate(parts):
                if len(parts) > 1:
                    lines += [f"*Part {k + 1} of {len(parts)} (the same rows, further columns):*", ""]
                lines += md_table(part)
        elif kind == "columns":
            lines += [f"*Columns of {payload[0]}:*", ""] + md_table(columns_frame(*payload))
        elif kind == "img":
            lines += [f"![{payload[0].stem}]({payload[0].name})", "", f"*{payload[1]}*", ""]
    return "\n".join(lines)


# ---- HTML ------------------------------------------------------------------------------------------

def html_table(df: pd.DataFrame) -> str:
    out = []
    for part in split_wide(df):
        text = part.to_html(index=False, na_rep="–", float_format=lambda v: f"{v:.4g}", border=0, escape=True)
        out.append(f"<div class='scroll'>{text}</div>")
    return "\n".join(out)


def page(content: list[tuple]) -> str:
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'>"
             "<meta name='viewport' content='width=device-width, initial-scale=1'>"
             f"<title>granwall analysis</title><style>{CSS}</style></head><body>"]
    for kind, *payload in content:
        if kind in ("h1", "h2", "h3"):
            parts.append(f"<{kind}>{html.escape(payload[0])}</{kind}>")
        elif kind == "p":
            parts.append(f"<p>{html.escape(payload[0])}</p>")
        elif kind in ("paper", "granwall"):
            parts.append(f"<p class='{kind}'>{html.escape(payload[0])}</p>")
        elif kind == "box":
            parts.append(f"<div class='flags'><p><b>⚠ {html.escape(payload[0])}</b></p></div>")
        elif kind == "kv":
            parts.append(html_table(pd.DataFrame(payload[0], columns=["what", "value"])))
        elif kind == "table":
            parts.append(html_table(payload[0]))
        elif kind == "columns":
            parts.append(f"<details><summary>Columns of {html.escape(payload[0])} (unit, meaning)</summary>"
                         f"{html_table(columns_frame(*payload))}</details>")
        elif kind == "img":
            data = base64.b64encode(payload[0].read_bytes()).decode()
            parts.append(f"<figure><img src='data:image/png;base64,{data}' alt='{html.escape(payload[0].stem)}'>"
                         f"<figcaption>{html.escape(payload[1])}</figcaption></figure>")
    return "\n".join(parts + ["</body></html>"])
