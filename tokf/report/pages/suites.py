"""The suites page (``suites.md``): every suite's runs in full (POGEMA one-shot and lifelong,
the League of Robot Runners), the many-robots and dense-crowd tables."""

from __future__ import annotations

import json
import logging
import re
from pathlib import Path

import pandas as pd

from tokf.report import figures, lorr, results
from tokf.report.pages import Inputs, Page, Section
from tokf.report.tables import frame_markdown, table_files

log = logging.getLogger(__name__)

# The published rows of a POGEMA suite.csv: the MAPF track's, then the lifelong track's.
PUBLISHED_SUITE_ROWS = ["LaCAM", "SCRIMP", "DCC", "MAPF-GPT-DDG", "MAMBA"]
PUBLISHED_SUITE_ROWS += ["RHCR", "Follower", "MATS-LP", "ASwitcher", "LSwitcher"]


LIFELONG_SUITES = "pogema_lmapf_*"  # their measure is throughput, not CSR and SoC


SUITE_METHOD = re.compile(r"(?P<name>\S+) \((?P<execution>.+)\)")  # "pibt (argmax, pibt)"


TOKF_WORLD = " · tokf world"  # a lifelong suite's run in tokf's world on POGEMA's episodes


def suite_row_label(method: str) -> str:
    """A suite table's ``<policy> (<execution>)`` named as every table names it, the marks after
    it kept (`` · tokf world``, :data:`TOKF_WORLD`; `` · K of N episodes``); the published rows
    as they are."""
    base, dot, marks = method.partition(" · ")
    match = SUITE_METHOD.fullmatch(base)
    if match:
        return results.method_label(match["name"], match["execution"]) + dot + marks
    return results.method_label(base) + dot + marks  # a planner without an execution (rhcr)


def _run_summary(path: Path) -> dict:
    """The ``summary.json`` beside a suite run's ``path`` (``{}`` where there is none)."""
    summary = path.with_name("summary.json")
    return json.loads(summary.read_text()) if summary.is_file() else {}


def _simulator(summary: dict) -> str:
    """The world a suite's run stepped in (runs from before the choice existed: POGEMA)."""
    return summary.get("simulator", "pogema")


def _suite_rows(suite_dir: Path, keep, mark_tokf_world: bool = False) -> pd.DataFrame | None:
    """The ``suite.csv`` rows of a suite folder's runs that ``keep`` keeps, a row per
    (method, team size): ours first, the published rows after; ``mark_tokf_world``: our rows
    of runs in tokf's world named with :data:`TOKF_WORLD`."""
    frames = []
    for path in sorted(suite_dir.glob("*/suite.csv")):
        if not keep(path):
            continue
        frame = pd.read_csv(path)
        ours = ~frame["method"].isin(PUBLISHED_SUITE_ROWS)
        summary = _run_summary(path)
        if mark_tokf_world and _simulator(summary) != "pogema":
            frame.loc[ours, "method"] = frame.loc[ours, "method"] + TOKF_WORLD
        if summary.get("complete") is False:  # a lifelong run stopped or still running
            part = f" · {summary['cases']} of {summary['episodes']} episodes"
            frame.loc[ours, "method"] = frame.loc[ours, "method"] + part
        frames.append(frame)
    if not frames:
        return None
    return pd.concat(frames).drop_duplicates(subset=["method", "num_agents"])


def _suite_tables(
    suite_dirs: list[Path], stem: str, keep, mark_tokf_world: bool = False
) -> tuple[list[str], dict[str, str]]:
    """A table per POGEMA suite folder and measure (a row per method, a column per team size):
    CSR and the sums of costs (MAPF), or throughput (lifelong); ours first, the published rows
    after."""
    tables, files = [], {}
    for suite_dir in suite_dirs:
        rows = _suite_rows(suite_dir, keep, mark_tokf_world)
        if rows is None:
            continue
        lifelong = "throughput" in rows.columns
        measures = [("throughput", ".3f")] if lifelong else [("CSR", ".3f"), ("SoC", ".0f")]
        for metric, floatfmt in measures:
            table = rows.pivot(index="method", columns="num_agents", values=metric)
            ours = [m for m in table.index if m not in PUBLISHED_SUITE_ROWS]
            table = table.loc[ours + [m for m in PUBLISHED_SUITE_ROWS if m in table.index]]
            table.index = [suite_row_label(m) for m in table.index]
            table.index.name = "method"
            name = f"{stem}{suite_dir.name}_{metric.lower()}"
            files.update(table_files(table, name, floatfmt))
            tables.append(
                f"### {suite_dir.name}: {metric}\n\n" + frame_markdown(table, floatfmt) + "\n"
            )
    return tables, files


def _inside_pogema(path: Path) -> bool:
    return _simulator(_run_summary(path)) == "pogema"


def _every_run(path: Path) -> bool:
    return True


def pogema_section(inputs: Inputs) -> Section | None:
    """Every POGEMA MAPF suite evaluated under ``eval_dir``: CSR and SoC per team size, beside
    the published rows of the same episodes. Runs in tokf's world (``suite.simulator=tokf``,
    for choosing settings) are left out: the section is of runs inside POGEMA."""
    lifelong = set(Path(inputs.eval_dir).glob(LIFELONG_SUITES))
    suite_dirs = sorted(set(Path(inputs.eval_dir).glob("pogema_*")) - lifelong)
    tables, files = _suite_tables(suite_dirs, "", _inside_pogema)
    if not tables:
        return None
    return Section(
        "## POGEMA suites (inside POGEMA 1.4.0)\n\n"
        "`tokf-evaluate suite=pogema_*`: POGEMA's public episodes, max_episode_steps 128, soft "
        "collisions; CSR = all agents on target at the end, SoC POGEMA's sum of costs. Methods "
        "are named with their execution; LaCAM, SCRIMP and DCC are the published rows of the "
        "same episodes.\n\n" + "\n".join(tables),
        files=files,
    )


def lifelong_section(inputs: Inputs) -> Section | None:
    """POGEMA's lifelong track (``suite=pogema_lmapf_*``, inside POGEMA, or in tokf's world on
    the same episodes, marked :data:`TOKF_WORLD`): throughput per team size, a table and a
    figure per suite, beside the published rows of the same episodes."""
    suite_dirs = sorted(Path(inputs.eval_dir).glob(LIFELONG_SUITES))
    tables, files = _suite_tables(suite_dirs, "", _every_run, mark_tokf_world=True)
    if not tables:
        return None
    section_figures = {}
    for suite_dir in suite_dirs:
        rows = _suite_rows(suite_dir, _every_run, mark_tokf_world=True)
        if rows is None:
            continue
        ours = [m for m in dict.fromkeys(rows["method"]) if m not in PUBLISHED_SUITE_ROWS]
        published = [m for m in PUBLISHED_SUITE_ROWS if m in set(rows["method"])]
        panels = [(title, names) for title, names in (("tokf", ours), ("published", published))]
        section_figures[f"{suite_dir.name}_throughput"] = figures.curve_panels(
            rows,
            [(title, names) for title, names in panels if names],
            {m: suite_row_label(m) for m in rows["method"]},
            "throughput",
            "num_agents",
            "robots",
            "throughput (goals reached per step)",
            f"{suite_dir.name}: throughput vs robots",
        )
    return Section(
        "## POGEMA lifelong suites (inside POGEMA 1.4.0)\n\n"
        "`tokf-evaluate suite=pogema_lmapf_*`: the LMAPF track's episodes (`on_target='restart'`: "
        "a robot on its target gets the next one at once); throughput = goals reached per "
        "step, POGEMA's `avg_throughput`, mean over the episodes. Rows marked *tokf world* ran "
        "with `suite.simulator=tokf`: the same episodes (POGEMA's starts and target sequences) "
        "in tokf's lifelong world, which moves as POGEMA does. RHCR, Follower, MATS-LP, "
        "ASwitcher, LSwitcher and MAMBA are the published rows of the same episodes.\n\n"
        + "\n".join(tables),
        files=files,
        figures=section_figures,
    )


def lorr_section(inputs: Inputs) -> Section | None:
    """The League of Robot Runners 2023 suite (:mod:`tokf.report.lorr`): the runs under
    ``eval_dir`` with the committed rows."""
    text = lorr.lorr_markdown(lorr.merged_rows(inputs.eval_dir, inputs.lorr_csv), level=2)
    return None if text is None else Section(text)


def crowd_rows(inputs: Inputs, eval_data: str, splits: str = "*") -> pd.DataFrame | None:
    """Per split folder of ``<eval_dir>/<eval_data>`` and planner: success rate, flowtime over
    its lower bound, seconds per step and peak memory (``sweeps/scale.yaml``,
    ``sweeps/dense.yaml``), or None without evaluations."""
    rows = []
    pattern = f"{splits}/*/summary.json"
    for summary_path in sorted(Path(inputs.eval_dir, eval_data).glob(pattern)):
        summary = json.loads(summary_path.read_text())
        results_csv = pd.read_csv(summary_path.with_name("results.csv"))
        execution = results.ran_with(results_csv, summary_path)
        rows.append(
            {
                "robots": int(results_csv["num_agents"].iloc[0]),
                "map": f"{results_csv['height'].iloc[0]}x{results_csv['width'].iloc[0]}",
                "split": summary_path.parent.parent.name,
                "planner": summary_path.parent.name,
                "execution": execution,
                "method": results.method_label(summary_path.parent.name, execution),
                "cases": summary["cases"],
                "success_rate": summary["success_rate"],
                "flowtime / lower bound": summary.get("flowtime_over_lower_bound"),
                "s / step": summary.get("seconds_per_step"),
                "peak RSS MB": summary.get("peak_rss_mb"),
            }
        )
    if not rows:
        return None
    return pd.DataFrame(rows).sort_values(["robots", "map", "method"], ignore_index=True)


def _crowd_table(inputs: Inputs, eval_data: str, splits: str = "*") -> pd.DataFrame | None:
    """:func:`crowd_rows` indexed by the number of robots (each planner by its label)."""
    rows = crowd_rows(inputs, eval_data, splits)
    if rows is None:
        return None
    return rows.drop(columns=["split", "planner", "execution"]).set_index("robots")


def scale_section(inputs: Inputs) -> Section | None:
    """The many-robots table (``sweeps/scale.yaml``): per setting and planner, success rate,
    flowtime over its lower bound, seconds per step and peak memory."""
    table = _crowd_table(inputs, inputs.scale_data)
    if table is None:
        return None
    return Section(
        "## Many robots\n\n"
        f"`tokf-evaluate --config-dir sweeps --config-name scale` on `data={inputs.scale_data}` "
        "(random maps, 10% obstacles; LaCAM plans the horizons, 3x its makespan). Flowtime is "
        "over the sum of shortest-path lengths (the lower bound), successful cases only; "
        "`expert` is LaCAM's own plan; seconds per step of one case; peak RSS of the "
        "evaluating process, imports included.\n\n" + frame_markdown(table, ".3f") + "\n",
        files=table_files(table, "scale", ".3f"),
    )


def dense_section(inputs: Inputs) -> Section | None:
    """The dense-crowds table (``sweeps/dense.yaml``, issue 19): the test splits of
    ``data=dense``, each planner beside the same execution without learning and LaCAM's plan."""
    table = _crowd_table(inputs, inputs.dense_data, splits="test_*")
    if table is None:
        return None
    return Section(
        "## Dense crowds\n\n"
        f"`tokf-evaluate --config-dir sweeps --config-name dense` on `data={inputs.dense_data}`'s "
        "test splits (random maps, 10% obstacles: 500 robots on 50x50, 150 on 32x32; nothing "
        "chosen on them, the valid_* splits choose). Flowtime is over the sum of shortest-path "
        "lengths, successful cases only; `expert` is LaCAM's own plan (centralized); "
        "`no_learning` is the best planner's execution fed PIBT's distances (the paired "
        'differences: "Learning vs no learning").\n\n' + frame_markdown(table, ".3f") + "\n",
        files=table_files(table, "dense", ".3f"),
    )


PAGE = Page(
    "suites.md",
    "Suites in full",
    "every suite's runs in full: POGEMA one-shot and lifelong beside the published rows, the "
    "League of Robot Runners by instance, many robots, dense crowds",
    (
        (pogema_section, None),
        (lifelong_section, None),
        (lorr_section, None),
        (scale_section, None),
        (dense_section, None),
    ),
)
