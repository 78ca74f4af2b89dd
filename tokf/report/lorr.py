"""The League of Robot Runners page: errands by instance and planner beside the best-known scores.

Rows come from the suite's runs (``<eval_dir>/lorr2023/<run>/results.csv``, one row an instance,
``tokf-evaluate suite=lorr2023``) and from the committed ``docs/data/lorr2023.csv``; a run's
rows replace the committed rows of the same planner, action model and instance, and
``tokf-report docs_dir=docs`` writes the merged rows back there. One table per action model:
turning robots (the competition's, comparable with the best-known scores) and four-connected
robots (the literature without turning: not comparable). Only runs of an instance's whole
simulation time are tabled.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from tokf.io import atomic_write_text, markdown_table

SUITE = "lorr2023"
KEY = ["planner", "action_model", "instance"]
COLUMNS = [
    *KEY,
    "map",
    "num_agents",
    "steps",
    "errands",
    "best_known",
    "best_known_ratio",
    "step_time_median_s",
    "step_time_p99_s",
    "steps_over_limit",
    "invalid_steps",
    "peak_rss_mb",
]


def planner_name(row: pd.Series) -> str:
    """``pibt (argmax, pibt, distance x2)``: the policy and the execution it ran."""
    execution = row.get("execution")
    if isinstance(execution, str) and execution:
        return f"{row['policy']} ({execution})"
    return row["policy"]


def run_rows(eval_dir: str | Path) -> pd.DataFrame:
    """Every finished instance of every run under ``<eval_dir>/lorr2023/``."""
    frames = []
    for path in sorted(Path(eval_dir).glob(f"{SUITE}/*/results.csv")):
        table = pd.read_csv(path)
        if table.empty:
            continue
        table["planner"] = table.apply(planner_name, axis=1)
        frames.append(table)
    if not frames:
        return pd.DataFrame(columns=COLUMNS)
    rows = pd.concat(frames, ignore_index=True)
    # a run of an instance's whole simulation time has its ratio; a floor of one's own none
    full = rows["best_known_ratio"].notna() | rows["best_known"].isna()
    return rows.loc[full, [column for column in COLUMNS if column in rows]]


def committed_rows(committed_csv: str | Path | None) -> pd.DataFrame:
    """The committed rows (none where there is no file)."""
    if committed_csv is None or not Path(committed_csv).is_file():
        return pd.DataFrame(columns=COLUMNS)
    return pd.read_csv(committed_csv)


def merged_rows(eval_dir: str | Path, committed_csv: str | Path | None) -> pd.DataFrame:
    """The committed rows, those of the runs under ``eval_dir`` replacing theirs."""
    runs = run_rows(eval_dir)
    committed = committed_rows(committed_csv)
    if committed.empty:
        return runs
    if runs.empty:
        return committed
    kept = committed.merge(runs[KEY], on=KEY, how="left", indicator=True)
    kept = committed[(kept["_merge"] == "left_only").to_numpy()]
    return pd.concat([kept, runs], ignore_index=True)


def write_rows(rows: pd.DataFrame, path: str | Path) -> None:
    """The merged rows, sorted, as the committed CSV."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    ordered = rows.sort_values(KEY, kind="stable")[[c for c in COLUMNS if c in rows]]
    atomic_write_text(path, ordered.to_csv(index=False))


def _number(value, digits: int = 0) -> str:
    if pd.isna(value) or value == "":
        return ""
    return f"{float(value):,.{digits}f}"


def lorr_markdown(rows: pd.DataFrame, level: int = 2) -> str | None:
    """The page's tables (module docstring), or None without rows."""
    if rows.empty:
        return None
    hashes = "#" * level
    text = [
        f"{hashes} League of Robot Runners 2023 (main round)\n",
        "`tokf-evaluate suite=lorr2023 policy=... execution=...`: the nine instances for their "
        "simulation times, 1 s a step (a decision over it has every robot wait); errands = "
        "tasks finished. Best known: the competition archive's table (centralized C++ planners "
        "on the evaluation machine's cores); ratio: the best tokf planner's errands over it; "
        "p99: that planner's 99th-percentile planning time a step on one core of this machine.",
    ]
    for model, title in (
        ("turning", "turning robots (MAPF_T, the competition's)"),
        ("four_connected", "four-connected robots: not comparable with the best-known scores"),
    ):
        subset = rows[rows["action_model"] == model]
        if subset.empty:
            continue
        planners = list(dict.fromkeys(subset.sort_values("planner")["planner"]))
        header = ["instance", "map", "robots", "steps", *planners, "best known", "ratio", "p99 s"]
        body = []
        for instance, group in subset.groupby("instance", sort=True):
            by_planner = group.set_index("planner")
            best = by_planner["errands"].astype(float).idxmax()
            first = group.iloc[0]
            known = first.get("best_known")
            errands = by_planner.loc[best, "errands"]
            ratio = "" if pd.isna(known) else f"{errands / float(known):.3f}"
            body.append(
                [
                    instance,
                    first["map"],
                    _number(first["num_agents"]),
                    _number(first["steps"]),
                    *[
                        _number(by_planner.loc[name, "errands"]) if name in by_planner.index else ""
                        for name in planners
                    ],
                    _number(known),
                    ratio,
                    f"{float(by_planner.loc[best, 'step_time_p99_s']):.3f}",
                ]
            )
        text.append(f"\n{hashes}# {title}\n")
        text.append(markdown_table(header, body))
    return "\n".join(text) + "\n"
