"""HTML of the site: the page frame (navigation, assets), tables that the bundled script sorts
and filters, embedded JSON.  Everything read from the runs is escaped here; nothing else
builds markup from data."""

from __future__ import annotations

import json
import math
from html import escape

import pandas as pd

NAV = (
    ("index.html", "Answer"),
    ("studies/index.html", "Studies"),
    ("claims.html", "Claims"),
    ("instances/index.html", "Instances"),
    ("provenance.html", "Provenance"),
)
NOISE = 1e-12  # below this a value is rounding noise (a gap of 4e-15 % at the optimum), shown as 0


def number_text(value: float) -> str:
    """A number as a table shows it: integers whole, others to 3 decimals (small ones to 3
    significant digits, float noise as 0); the full value stays in ``data-v`` for sorting."""
    if math.isnan(value):
        return "-"
    if abs(value) < NOISE:
        return "0"
    if float(value).is_integer() and abs(value) < 1e15:
        return str(int(value))
    if value != 0 and abs(value) < 0.01:
        return f"{value:.3g}"
    return f"{value:.3f}"


def cell(value: object) -> str:
    """One ``<td>``: numbers carry ``data-v`` (sorting by value, not by text)."""
    if isinstance(value, bool) or value is None:
        return f"<td>{'' if value is None else ('yes' if value else 'no')}</td>"
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        x = float(value)
        key = "" if math.isnan(x) else f' data-v="{x!r}"'
        return f'<td class="num"{key}>{number_text(x)}</td>'
    return f"<td>{escape(str(value))}</td>"


def table(frame: pd.DataFrame, table_id: str, caption: str = "", links: dict[str, list[str]] | None = None) -> str:
    """A sortable, filterable table of ``frame``'s columns (header click sorts; the box filters
    rows by text); ``links``: column -> one relative address per row, its cells link there."""
    head = "".join(f'<th scope="col">{escape(str(c))}</th>' for c in frame.columns)
    links = links or {}
    rows = []
    for i, values in enumerate(frame.itertuples(index=False, name=None)):
        cells = [
            f'<td><a href="{escape(links[c][i])}">{escape(str(v))}</a></td>' if c in links else cell(_plain(v))
            for c, v in zip(frame.columns, values)
        ]
        rows.append("<tr>" + "".join(cells) + "</tr>")
    cap = f"<caption>{escape(caption)}</caption>" if caption else ""
    return (
        f'<div class="table-tools"><input class="filter" type="search" data-table="{table_id}" '
        f'placeholder="filter rows" aria-label="filter {escape(caption or table_id)}"></div>'
        f'<div class="scroll"><table class="sortable" id="{table_id}">{cap}<thead><tr>{head}</tr></thead>'
        f"<tbody>{''.join(rows)}</tbody></table></div>"
    )


def _plain(value: object) -> object:
    """numpy and pandas scalars as Python ones; missing values as NaN."""
    if value is None or (not isinstance(value, str) and pd.isna(value)):
        return float("nan")
    if hasattr(value, "item"):
        return value.item()
    return value


def embedded_json(element_id: str, data: object) -> str:
    """Data for the page's script: sorted keys, no ``</`` that could close the element."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return f'<script type="application/json" id="{element_id}">{text.replace("</", "<" + chr(92) + "/")}</script>'


def page(title: str, body: str, depth: int, scripts: tuple[str, ...] = ()) -> str:
    """A whole page; ``depth``: folders below the site root (links are relative, so the site
    works from any folder and from ``file://``)."""
    up = "../" * depth
    nav = "".join(f'<a href="{up}{href}">{escape(text)}</a>' for href, text in NAV)
    tags = "".join(f'<script src="{up}assets/{s}"></script>' for s in ("site.js", *scripts))
    return (
        "<!DOCTYPE html>\n"
        f'<html lang="en"><head><meta charset="utf-8"><title>{escape(title)} - gtspbench</title>'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f'<link rel="icon" href="data:,"><link rel="stylesheet" href="{up}assets/site.css">{tags}</head>'
        f'<body><header><span class="brand">gtspbench</span><nav>{nav}</nav></header>'
        f"<main><h1>{escape(title)}</h1>{body}</main></body></html>\n"
    )


def notes(items: list[str]) -> str:
    if not items:
        return ""
    return '<ul class="notes">' + "".join(f"<li>{escape(i)}</li>" for i in items) + "</ul>"
