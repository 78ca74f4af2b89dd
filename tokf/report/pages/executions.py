"""The executions page (``executions.md``): what each part of the execution adds, the lever
study and the settings chosen on selection sets."""

from __future__ import annotations

import logging
from pathlib import Path

import pandas as pd

from tokf.report import results
from tokf.report.headline import headline_markdown
from tokf.report.pages import Inputs, Page, Section, case_labels, labelled
from tokf.report.pages.suites import _suite_tables
from tokf.report.tables import frame_markdown, table_files

log = logging.getLogger(__name__)


def _by_robots(summary: pd.DataFrame) -> pd.DataFrame:
    """Methods (rows) x robot counts (columns) of "success rate / flowtime increase" cells."""
    summary = summary.assign(
        cell=[
            f"{sr:.2f} / {fi:.3f}" if pd.notna(fi) else f"{sr:.2f} / -"
            for sr, fi in zip(summary["success_rate"], summary["flowtime_increase"])
        ]
    )
    return summary.pivot(index="method", columns="num_agents", values="cell")


def levers_section(inputs: Inputs) -> Section | None:
    """The lever study (``sweeps/levers.yaml``): each planner under each execution, SR and
    flowtime increase per robot count, beside PIBT's distances under each execution (the
    sweep's ``pibt-<execution>``; greedy PIBT from ``agents_data`` where the sweep has none)."""
    cases = inputs.evaluations(inputs.levers_data)
    if cases.empty:
        return None
    baseline = inputs.evaluations(inputs.agents_data)
    if not baseline.empty and "pibt-pibt" not in set(cases["method"]):  # the sweep's own first
        pibt = baseline[(baseline["method"] == "pibt") & baseline["split"].isin(cases["split"])]
        cases = pd.concat([cases, pibt.assign(method="pibt-pibt")], ignore_index=True)
    ran = results.executions(cases)
    table = _by_robots(results.summarize_cases(cases, ["method", "num_agents"]))
    rows = []
    for name in table.index:
        planner, _, preset = name.rpartition("-") if "-" in name else (name, "", "")
        rows.append((results.method_label(planner), ran.get(name) or preset))
    table.index = pd.MultiIndex.from_tuples(rows, names=["planner", "execution"])
    table = table.sort_index().reset_index().set_index("planner")
    table.columns = [str(c) if c == "execution" else f"{c} robots" for c in table.columns]
    return Section(
        "## Levers (`sweeps/levers.yaml`)\n\n"
        f"Each planner under each execution (`conf/execution/`) on `{inputs.agents_data}`'s "
        "20x20 splits: success rate / flowtime increase over the successful cases; PIBT's "
        "distances under each execution (no learning) and each model under `paper` (the "
        "network alone) on the same cases beside them. The training levers (cost-to-go, "
        "DAgger, longer training) are the models (`_ctg`: recipe=ctg).\n\n"
        + frame_markdown(table, "s")
        + "\n",
        files=table_files(table, "levers", "s"),
    )


def selection_section(inputs: Inputs) -> Section | None:
    """Execution parameters chosen on a selection set (``sweeps/execution_select.yaml``)."""
    cases = inputs.evaluations("select")
    if cases.empty:
        return None
    table = labelled(
        _by_robots(results.summarize_cases(cases, ["method", "num_agents"])), case_labels(cases)
    )
    table.columns = [f"{c} robots" for c in table.columns]
    return Section(
        "## Execution parameters, chosen on a selection set (`sweeps/execution_select.yaml`)\n\n"
        "`pibt_unstuck`'s loop length k and temperature T per planner (`<policy>-k<k>-t<T>`), "
        "and whole executions beside them (`<policy>-<execution>`), on `data=mixed`'s "
        "validation splits, maps that no test set shares: success rate / flowtime increase."
        "\n\n" + frame_markdown(table, "s") + "\n",
        files=table_files(table, "execution_select", "s"),
    )


def pogema_selection_section(inputs: Inputs) -> Section | None:
    """Execution settings tried on POGEMA's held-out seed-1 episodes
    (``sweeps/pogema_select.yaml``)."""
    root = Path(inputs.eval_dir) / "select_pogema"
    tables, files = _suite_tables(sorted(root.glob("pogema_*")), "select_", lambda _: True)
    if not tables:
        return None
    return Section(
        "## Execution settings, chosen on POGEMA's seed-1 episodes "
        "(`sweeps/pogema_select.yaml`)\n\n"
        "The suites' maps with starts and targets of seed 1 (the test runs above and the "
        "published rows are seed 0), in tokf's world (`suite.simulator=tokf`, move for move "
        "as inside POGEMA): CSR and SoC per team size.\n\n" + "\n".join(tables),
        files=files,
    )


def headline_section(inputs: Inputs) -> Section | None:
    """Every committed headline row (``docs/data/headline.csv``): each planner under each
    execution it was measured with, and the command that measures it."""
    if inputs.headline_csv is None or not Path(inputs.headline_csv).is_file():
        return None
    return Section(
        f"Every row of `{inputs.headline_csv}`: each planner under every execution it was "
        "measured with (`conf/execution/`), and how to measure it.\n\n"
        + headline_markdown(inputs.headline_csv, inputs.headline_suites_csv, level=2)
    )


PAGE = Page(
    "executions.md",
    "What the execution adds",
    "every measured row of the headline suites (each planner under each execution, with its "
    "command), the lever study and the settings chosen on selection sets",
    (
        (headline_section, None),
        (levers_section, None),
        (selection_section, None),
        (pogema_selection_section, None),
    ),
)
