"""Communication at density (issue 19 §3, ``sweeps/comm_dense.yaml`` in open crowds,
``sweeps/comm_mazes.yaml`` in crowded mazes): the GNN families (and attention, GATv2) against
CNN-only, trained alike with several seeds and deployed under one execution, on crowded cases.

Each run is measured on its own (success rate, flowtime over the lower bound on the cases it
solved) and against the same execution without learning on the same cases (the per-case
flowtime ratio - 1 on the cases both solved). Over seeds, a family's mean is compared with
CNN-only's: the difference counts only beyond :data:`BEYOND` standard errors of the difference
of two seed means, sqrt(sd_a^2 / n_a + sd_b^2 / n_b).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import pandas as pd

from tokf.report import results
from tokf.report.learning import BEYOND, NO_LEARNING
from tokf.report.results import seed_mean_difference
from tokf.report.tables import rows_not_in

GRAPHS = {
    "tokf_sage": "TOKF-GraphSAGE",
    "sage": "GraphSAGE",
    "gso": "GNN-GSO",
    "gat": "GATv2",
    "none": "CNN-only",
}
# A family's variants: the suffix of a run name's graph, the words after the family's name, and
# what the variant changes, in words: the second round of neighbours' intents and a larger field
# of view. A variant is judged against the same family without it.
VARIANTS = {
    "_intent": (
        " + intents",
        "a second communication round, its neighbours' tentative moves and where they stand "
        "(`model.intent_round=true`)",
    ),
    "_fov15": (
        " + 15×15 view",
        "a field of view of 15 × 15 cells instead of 11 × 11 (`world.obs_radius=7 model.fov=15`)",
    ),
}
# Each family, and after it each of its variants.
FAMILIES = {
    key + suffix: name + words
    for key, name in GRAPHS.items()
    for suffix, words in (("", ""), *((suffix, words) for suffix, (words, _) in VARIANTS.items()))
}
# <study>-<graph>[<variant>]-k<K>-seed<S>-<execution preset>: sweeps/comm_*_eval.yaml's folders.
RUN = re.compile(
    rf"(?P<study>comm_[a-z]+)-(?P<graph>(?:{'|'.join(GRAPHS)})(?:{'|'.join(VARIANTS)})?)"
    r"-k(?P<hops>\d+)-seed(?P<seed>\d+)-(?P<preset>[A-Za-z0-9_]+)"
)
BASELINE = "CNN-only"  # the family without communication


def _reference(key: str) -> str:
    """What family ``key`` (a run name's graph) is judged against: a variant against its family
    without it, every other family against CNN-only."""
    for suffix in VARIANTS:
        if key.endswith(suffix):
            return FAMILIES[key.removesuffix(suffix)]
    return BASELINE


REFERENCE = {name: _reference(key) for key, name in FAMILIES.items()}


def variant_sentences(families: pd.Series) -> list[str]:
    """A sentence for each variant among ``families`` (family names): what it changes."""
    return [
        f"A family `{words.strip()}` adds {change}, and is judged against the same family "
        "without it."
        for words, change in VARIANTS.values()
        if families.str.endswith(words).any()
    ]


PER_RUN_COLUMNS = [
    "split",
    "robots",
    "family",
    "hops",
    "seed",
    "execution",
    "cases",
    "success_rate",
    "flowtime_over_lower_bound",
    "flowtime_vs_no_learning",
    "success_vs_no_learning",
]


def _over_bound(cases: pd.DataFrame) -> pd.Series:
    """Flowtime over the sum of shortest-path lengths, per solved case."""
    solved = cases[cases["success"] & (cases["flowtime_lower_bound"] > 0)]
    return solved["flowtime"] / solved["flowtime_lower_bound"]


def _no_learning(counterparts: pd.DataFrame, split: str, execution: str) -> pd.DataFrame | None:
    """The evaluation of PIBT's distances under ``execution`` on ``split`` (folders named
    ``<policy>-<execution>``, as sweeps/dense.yaml writes them), indexed by case, or None."""
    if counterparts.empty:
        return None
    policy = counterparts["method"].str.split("-", n=1).str[0]
    found = counterparts[
        policy.isin(NO_LEARNING)
        & (counterparts["split"] == split)
        & (counterparts["execution"] == execution)
    ]
    return None if found.empty else found.set_index("case_id")


def per_run(runs: pd.DataFrame, counterparts: pd.DataFrame) -> pd.DataFrame:
    """A row per run, split and number of robots (:data:`PER_RUN_COLUMNS`) of ``runs``
    (results.load_evaluations of the study's folder; a suite's run holds several team sizes);
    ``counterparts``: evaluations holding the no-learning rows of the same splits and execution
    (NaN changes where none is found): the flowtime's per case on the cases both solved, the
    success's per case on the cases both ran."""
    parsed = runs["method"].str.extract(RUN)
    runs = runs.assign(**parsed).dropna(subset=["graph"])
    rows = []
    keys = ["split", "num_agents", "graph", "hops", "seed", "execution"]
    for (split, robots, graph, hops, seed, execution), cases in runs.groupby(keys):
        cases = cases.set_index("case_id")
        over_bound = _over_bound(cases)
        change = success_change = math.nan
        baseline = _no_learning(counterparts, split, execution)
        if baseline is not None:
            both = over_bound.index.intersection(baseline.index[baseline["success"]])
            if len(both):
                ratios = cases.loc[both, "flowtime"] / baseline.loc[both, "flowtime"] - 1
                change = float(ratios.mean())
            ran = cases.index.intersection(baseline.index)
            if len(ran):
                success = cases.loc[ran, "success"].astype(float)
                success_change = float((success - baseline.loc[ran, "success"]).mean())
        rows.append(
            {
                "split": split,
                "robots": int(robots),
                "family": FAMILIES[graph],
                "hops": int(hops),
                "seed": int(seed),
                "execution": execution,
                "cases": len(cases),
                "success_rate": float(cases["success"].mean()),
                "flowtime_over_lower_bound": float(over_bound.mean()) if len(over_bound) else None,
                "flowtime_vs_no_learning": change,
                "success_vs_no_learning": success_change,
            }
        )
    return pd.DataFrame(rows, columns=PER_RUN_COLUMNS)


def joined(measured: pd.DataFrame, committed: pd.DataFrame | None) -> pd.DataFrame:
    """``measured`` runs, then the ``committed`` rows of runs not measured here (a study longer
    than a session is carried on in committed per-run rows)."""
    if committed is None or committed.empty:
        return measured
    key = ["split", "robots", "family", "hops", "seed", "execution"]
    # Rows committed before a column was added have it empty.
    kept = rows_not_in(committed.reindex(columns=PER_RUN_COLUMNS), measured, key)
    return pd.concat([measured, kept], ignore_index=True)


def over_seeds(runs: pd.DataFrame) -> pd.DataFrame:
    """Per split, family and execution: :func:`results.over_seeds` of the success rate, the
    flowtime over the lower bound and the flowtime's and success's changes against no learning."""
    measures = [
        "success_rate",
        "flowtime_over_lower_bound",
        "flowtime_vs_no_learning",
        "success_vs_no_learning",
    ]
    return results.over_seeds(runs, ["split", "robots", "family", "execution"], measures)


def _judged(value: float, error: float, lower: str, higher: str) -> str:
    if value < -BEYOND * error:
        return lower
    if value > BEYOND * error:
        return higher
    return "within seed noise"


def verdict_lines(summary: pd.DataFrame) -> list[str]:
    """For each split and execution, each family against its :data:`REFERENCE` (flowtime over
    the lower bound, and success where it differs), and each family against no learning."""
    lines = []
    several = summary["execution"].nunique() > 1  # else the section names the one
    for (split, robots, execution), rows in summary.groupby(["split", "robots", "execution"]):
        rows = rows.set_index("family")
        where = f"{robots} robots (`{split}`)" + (f", {execution}" if several else "")
        for family, row in rows.iterrows():
            reference = REFERENCE[family]
            if family == reference or reference not in rows.index:
                continue
            baseline = rows.loc[reference]
            if row["seeds"] < 2 or baseline["seeds"] < 2:
                lines.append(f"- {where}: {family} vs {reference}: one seed, no spread")
                continue
            value, error = seed_mean_difference(row, baseline, "flowtime_over_lower_bound")
            judged = _judged(value, error, "shorter paths", "longer paths")
            text = f"{judged} (flowtime / lower bound {value:+.3f} ± {error:.3f})"
            success, success_error = seed_mean_difference(row, baseline, "success_rate")
            if success != 0:
                text += (
                    f"; success {_judged(success, success_error, 'lower', 'higher')} "
                    f"({success:+.3f} ± {success_error:.3f})"
                )
            lines.append(f"- {where}: {family} vs {reference}: {text}")
        for family, row in rows.iterrows():
            mean, spread = row["flowtime_vs_no_learning_mean"], row["flowtime_vs_no_learning_std"]
            if pd.isna(mean) or row["seeds"] < 2:
                continue
            error = spread / math.sqrt(row["seeds"])
            judged = _judged(mean, error, "shorter paths", "longer paths")
            text = f"{judged} ({100 * mean:+.1f} ± {100 * error:.1f} % flowtime)"
            success = row.get("success_vs_no_learning_mean", math.nan)
            if pd.notna(success) and success != 0:
                success_error = row["success_vs_no_learning_std"] / math.sqrt(row["seeds"])
                text += (
                    f"; success {_judged(success, success_error, 'lower', 'higher')} "
                    f"({success:+.3f} ± {success_error:.3f})"
                )
            lines.append(f"- {where}: {family} vs no learning: {text}")
    return lines


def table(summary: pd.DataFrame) -> pd.DataFrame:
    """Families (rows, in :data:`FAMILIES`' order) x robots (and execution, where several) of
    ``success / flowtime over the lower bound ± sd / change vs no learning ± sd (seeds)``
    cells."""

    def spread(mean: float, std: float, percent: bool = False) -> str:
        if pd.isna(mean):
            return "-"
        if percent:  # one seed: no sd
            return f"{100 * mean:+.1f}" + (f" ± {100 * std:.1f}" if pd.notna(std) else "") + " %"
        return f"{mean:.3f}" + (f" ± {std:.3f}" if pd.notna(std) else "")

    several = summary["execution"].nunique() > 1  # else the section names the one
    cells = summary.assign(
        cell=[
            f"{row.success_rate_mean:.2f} / "
            f"{spread(row.flowtime_over_lower_bound_mean, row.flowtime_over_lower_bound_std)} / "
            f"{spread(row.flowtime_vs_no_learning_mean, row.flowtime_vs_no_learning_std, True)}"
            f" ({row.seeds})"
            for row in summary.itertuples()
        ],
        column=[
            f"{row.robots} robots" + (f", {row.execution}" if several else "")
            for row in summary.itertuples()
        ],
    )
    grid = cells.pivot(index="family", columns="column", values="cell")
    order = [name for name in FAMILIES.values() if name in grid.index]
    grid = grid.loc[order]
    grid.index.name = "family"
    grid.columns.name = None
    return grid


@dataclass(frozen=True)
class CommunicationStudy:
    """One communication study (issue 19 §3): ``sweeps/<name>.yaml`` trains the runs
    ``<name>-<graph>-k<K>-seed<S>``, ``sweeps/<name>_eval.yaml`` evaluates them into
    ``<eval_dir>/<name>``."""

    name: str
    heading: str
    setting: str  # what the families share and where they are measured, in words


DENSE_STUDY = CommunicationStudy(
    "comm_dense",
    "Communication at density",
    "with the same observation (the cost-to-go channel), data (`data=dense_train`, RHCR's "
    "plans), training (from scratch, supervised) and execution, on `data=dense`'s test splits",
)


MAZES_STUDY = CommunicationStudy(
    "comm_mazes",
    "Communication in crowded mazes",
    "with the same observation (the cost-to-go channel), data (`data=maze_crowds_lns`: "
    "LaCAM's plans refined by LNS, 32 and 48 robots in tokf's 20x20 mazes), training (from "
    "scratch, supervised) and execution, on POGEMA's mazes with start/goal seeds other "
    "than the test episodes' (tokf's world, every team size a column)",
)


COMMUNICATION_STUDIES = [DENSE_STUDY, MAZES_STUDY]
