"""The headline results: committed data files (``docs/data/headline.csv``) as Markdown tables.

``headline.csv`` holds one row per suite, method, execution, number of agents and metric:
``suite, method, execution, num_agents, metric, value, source, command`` and, where measured,
``stderr`` (the value's standard error: the front page's verdicts read it). ``value`` is kept
as written (the precision it was stated with); ``source`` is ``measured`` for tokf's own rows,
whose ``command`` measures them, or says where a published row is from. A second file
(``headline_suites.csv``: ``suite, title, setting``) says what each suite is.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from tokf.io import markdown_table
from tokf.report.results import method_label

COLUMNS = ("suite", "method", "execution", "num_agents", "metric", "value", "source", "command")
OPTIONAL = ("stderr",)  # the value's standard error, where it was measured (blank: unknown)
MEASURED = "measured"


def load_headline(path: str | Path) -> pd.DataFrame:
    """The rows of a headline file, every cell as text (blank, not NaN, where empty)."""
    rows = pd.read_csv(path, dtype=str, keep_default_na=False)
    missing = set(COLUMNS) - set(rows.columns)
    if missing:
        raise ValueError(f"{path}: missing columns {sorted(missing)}")
    for column in OPTIONAL:
        if column not in rows:
            rows[column] = ""
    return rows


def load_suites(path: str | Path | None) -> dict[str, dict]:
    """``suite -> {title, setting}`` (none where the file is absent)."""
    if path is None or not Path(path).is_file():
        return {}
    rows = pd.read_csv(path, dtype=str, keep_default_na=False)
    return {row["suite"]: row for row in rows.to_dict("records")}


def suite_table(rows: pd.DataFrame) -> tuple[list[str], list[list[str]]]:
    """One suite's rows as a table: a row per method and execution (in the file's order), a
    column per number of agents (one metric), per metric (one number of agents), or per both."""
    rows = rows.assign(
        label=[method_label(m, e) for m, e in zip(rows["method"], rows["execution"])]
    )
    metrics = list(dict.fromkeys(rows["metric"]))
    counts = list(dict.fromkeys(rows["num_agents"]))
    if len(metrics) == 1:
        rows = rows.assign(column=rows["num_agents"])
    elif len(counts) == 1:
        rows = rows.assign(column=rows["metric"])
    else:
        rows = rows.assign(column=rows["metric"] + " " + rows["num_agents"])
    columns = list(dict.fromkeys(rows["column"]))
    cells = rows.set_index(["label", "column"])["value"]
    if cells.index.duplicated().any():
        twice = cells.index[cells.index.duplicated()].tolist()
        raise ValueError(f"headline: two values for {twice[:3]}")
    body = [
        [label, *(cells.get((label, column), "") for column in columns)]
        for label in dict.fromkeys(rows["label"])
    ]
    first = "method · execution"
    if len(metrics) == 1:
        first += f" ({metrics[0]} by number of agents)"
    return [first, *columns], body


def how_to_measure(rows: pd.DataFrame) -> list[str]:
    """A line per table row: the command that measures it, or where it was published."""
    lines = []
    for (method, execution), group in rows.groupby(["method", "execution"], sort=False):
        label = method_label(method, execution)
        commands = [c for c in dict.fromkeys(group["command"]) if c]
        sources = [s for s in dict.fromkeys(group["source"]) if s != MEASURED]
        said = [f"`{c}`" for c in commands] + sources
        lines.append(f"- {label}: " + "; ".join(said))
    return lines


def headline_markdown(
    headline_csv: str | Path, suites_csv: str | Path | None = None, level: int = 2
) -> str:
    """Every suite of the headline file: its setting, its table and how each row is measured,
    under headings of ``level``."""
    rows = load_headline(headline_csv)
    suites = load_suites(suites_csv)
    parts = []
    for suite, group in rows.groupby("suite", sort=False):
        about = suites.get(suite, {})
        header, body = suite_table(group)
        parts.append(
            f"{'#' * level} {about.get('title') or suite}\n\n"
            + (f"{about['setting']}\n\n" if about.get("setting") else "")
            + markdown_table(header, body)
            + "\n\nHow to measure each row (published rows: where they are from):\n\n"
            + "\n".join(how_to_measure(group))
            + "\n"
        )
    return "\n".join(parts)


# The README's generated block: `tokf-report docs_dir=docs` rewrites what lies between.
BLOCK_START = "<!-- results:start"
BLOCK_END = "<!-- results:end -->"
SUMMARY_SUITES = ("pogema_random", "pogema_mazes")


def summary_markdown(headline_csv: str | Path) -> str:
    """The README's one summary table: CSR on the POGEMA suites at their largest team, a
    column per suite, a row per method under its best measured execution (named in the row;
    best by the mean over the suites), methods in the order they are first met in the file."""
    rows = load_headline(headline_csv)
    rows = rows[rows["suite"].isin(SUMMARY_SUITES) & (rows["metric"] == "CSR")]
    if rows.empty:
        raise ValueError(f"{headline_csv}: no CSR rows of {SUMMARY_SUITES} to summarize")
    largest = rows.groupby("suite")["num_agents"].transform(lambda n: n.astype(int).max())
    rows = rows[rows["num_agents"].astype(int) == largest]
    score = rows.assign(value=rows["value"].astype(float))
    score = score.groupby(["method", "execution"], sort=False)["value"].mean().reset_index()
    # on a tie, the later row of the file (the newer measurement)
    best = score.loc[score.iloc[::-1].groupby("method", sort=False)["value"].idxmax()]
    rows = rows.merge(best[["method", "execution"]], on=["method", "execution"])
    rows = rows.assign(
        label=[method_label(m, e) for m, e in zip(rows["method"], rows["execution"])]
    )
    suites = [s for s in SUMMARY_SUITES if s in set(rows["suite"])]
    agents = {s: rows.loc[rows["suite"] == s, "num_agents"].iloc[0] for s in suites}
    cells = rows.set_index(["label", "suite"])["value"]
    header = ["method · execution", *(f"{s} CSR, {agents[s]} agents" for s in suites)]
    body = [
        [label, *(cells.get((label, suite), "") for suite in suites)]
        for label in dict.fromkeys(rows["label"])
    ]
    return markdown_table(header, body)


def fill_block(path: str | Path, text: str) -> str:
    """``path``'s text with the generated block (between :data:`BLOCK_START` and
    :data:`BLOCK_END`) replaced by ``text``; an error that names the file if it has none."""
    original = Path(path).read_text()
    start, end = original.find(BLOCK_START), original.find(BLOCK_END)
    if start < 0 or end < start:
        raise ValueError(f"{path}: no generated block ({BLOCK_START} ... {BLOCK_END}) to fill")
    opening_end = original.index("\n", start) + 1
    return original[:opening_end] + text.rstrip("\n") + "\n" + original[end:]
