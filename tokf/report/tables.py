"""Tables as the report writes them: a CSV (every value) and a Markdown twin (numbers formatted),
through the one Markdown writer, :func:`tokf.io.markdown_table`."""

from __future__ import annotations

import pandas as pd

from tokf.io import markdown_table


def cell_text(value: object, floatfmt: str = ".3f") -> str:
    """A cell as the report prints it: floats formatted by ``floatfmt`` (NaN blank, never
    ``-0.00``), anything else as ``str``."""
    if isinstance(value, float):
        return "" if value != value else f"{value + 0.0:{floatfmt}}"
    return str(value)


def frame_markdown(table: pd.DataFrame, floatfmt: str = ".3f") -> str:
    """A frame as a Markdown table: its index first (names, left), then its columns (right).

    Formatted cell by cell, so a frame's integer columns stay integers."""
    header = [table.index.name or "", *map(str, table.columns)]
    rows = [
        [cell_text(name, floatfmt), *(cell_text(value, floatfmt) for value in values)]
        for name, values in zip(table.index, table.astype(object).itertuples(index=False))
    ]
    return markdown_table(header, rows)


def table_files(table: pd.DataFrame, stem: str, floatfmt: str = ".3f") -> dict[str, str]:
    """``{<stem>.csv, <stem>.md}``: the table's CSV and its Markdown."""
    return {f"{stem}.csv": table.to_csv(), f"{stem}.md": frame_markdown(table, floatfmt) + "\n"}


def rows_not_in(rows: pd.DataFrame, other: pd.DataFrame, key: list[str]) -> pd.DataFrame:
    """``rows`` whose ``key`` values no row of ``other`` has: a committed per-run table's rows
    that the rows measured here do not replace."""
    if other.empty:
        return rows
    measured = pd.MultiIndex.from_frame(other[key])
    return rows[~pd.MultiIndex.from_frame(rows[key]).isin(measured)]
