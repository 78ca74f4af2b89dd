"""Finished evaluations and training runs as pandas tables: what the figures and tables plot.

Evaluations are read from ``<eval_dir>/<eval_data>/<split>/<method>/results.csv`` (the layout
the sweeps write), training histories from run folders (``<runs_dir>/<run>/csv/metrics.csv``)
or, on a machine that trained nothing, from the shipped models' cards (``tokf/zoo/*.json``).
"""

from __future__ import annotations

import json
import logging
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from tokf.rollout.execution import Execution

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Method:
    """How a method is named and drawn in the paper's figures."""

    label: str
    family: str  # reference | baseline | gso | sage | tokf_sage
    hops: int = 0


METHODS: dict[str, Method] = {
    "expert": Method("Expert (CBS; ECBS beyond its budget)", "reference"),
    "orca": Method("discrete-ORCA", "baseline"),
    "pibt": Method("PIBT (greedy, nothing learned)", "baseline"),
    # Centralized, lifelong (variants with other settings are named rhcr-<setting><value>).
    "rhcr": Method("tokf's RHCR (windowed PBS, centralized)", "reference"),
    # PIBT's distances as the ranking: what a learned ranking must beat under the same execution
    # (policy=no_learning runs the best model's unless told; every table names the one it ran).
    "no_learning": Method("no learning (PIBT's distances)", "baseline"),
    "cnn_only": Method("CNN-only", "baseline"),
    "gso_k3": Method("GNN-GSO (K=3)", "gso", 3),
    **{f"sage_k{k}": Method(f"GraphSAGE (K={k})", "sage", k) for k in (1, 2, 3)},
    **{f"tokf_sage_k{k}": Method(f"TOKF-GraphSAGE (K={k})", "tokf_sage", k) for k in (1, 2, 3)},
    # The paper's recipe at the paper's data size (experiment=cpu_long), chosen by sampled runs.
    "tokf_sage_k3_long": Method("TOKF-GraphSAGE (K=3), 30,000 cases", "tokf_sage", 3),
    # The new planners (recipe=ctg): cost-to-go channel, sampled PIBT execution, DAgger.
    "cnn_only_ctg": Method("CNN-only + cost-to-go", "baseline"),
    "sage_k3_ctg": Method("GraphSAGE (K=3) + cost-to-go", "sage", 3),
    "tokf_sage_k3_ctg": Method("TOKF-GraphSAGE (K=3) + cost-to-go", "tokf_sage", 3),
    "cnn_only_ctg_long": Method("CNN-only + cost-to-go, 30,000 cases", "baseline"),
    "tokf_sage_k3_ctg_long": Method(
        "TOKF-GraphSAGE (K=3) + cost-to-go, 30,000 cases", "tokf_sage", 3
    ),
    "tokf_sage_k3_ctg_mixed": Method(
        "TOKF-GraphSAGE (K=3) + cost-to-go, fine-tuned on crowds", "tokf_sage", 3
    ),
    # recipe=dense: the mixed model fine-tuned on RHCR-labelled dense crowds (issue 19).
    "tokf_sage_k3_ctg_dense": Method(
        "TOKF-GraphSAGE (K=3) + cost-to-go, fine-tuned on dense crowds (RHCR's labels)",
        "tokf_sage",
        3,
    ),
    "tokf_sage_k3_ctg_dense_all": Method(
        "TOKF-GraphSAGE (K=3) + cost-to-go, dense crowds, + 2 epochs on all RHCR's labels",
        "tokf_sage",
        3,
    ),
}
# The paper's comparison (its figures' methods), apart from the planners added since.
PAPER_METHODS = (
    "expert",
    "orca",
    "cnn_only",
    "gso_k3",
    *(f"sage_k{k}" for k in (1, 2, 3)),
    *(f"tokf_sage_k{k}" for k in (1, 2, 3)),
)
LEARNED = [name for name, m in METHODS.items() if m.family not in ("reference", "baseline")]
LEARNED[:0] = ["cnn_only", "cnn_only_ctg", "cnn_only_ctg_long"]
THETA_TOWARDS = "theta/layer0/theta_towards"
THETA_BACKWARDS = "theta/layer0/theta_backwards"


def method_order(names) -> list[str]:
    """Known methods in the paper's order, then any others alphabetically."""
    names = set(names)
    return [m for m in METHODS if m in names] + sorted(names - set(METHODS))


def method_label(name: str, execution: str = "") -> str:
    """The one name of a method in every figure and table: its model, and the execution it ran
    with (``Execution.label()``) where it ran with one, e.g. ``TOKF-GraphSAGE (K=3) · argmax,
    naive``. An evaluation folder ``<model>-<rest>`` (the sweeps' ``<policy>-<execution>``)
    is named by its model and, where its execution is not known, by ``<rest>``; the expert
    and ORCA plan their own moves, so by their model alone."""
    model, rest = name, ""
    if name not in METHODS and name.split("-", 1)[0] in METHODS:
        model, rest = name.split("-", 1)
    if model in ("expert", "orca"):
        rest = ""
    words = METHODS[model].label if model in METHODS else model
    execution = execution or rest
    return f"{words} · {execution}" if execution else words


def execution_label(settings: dict | None) -> str:
    """An execution's words from its settings (a ``summary.json``'s ``execution``, a card's),
    blank where there are none; settings this version does not know are an error."""
    if not settings:
        return ""
    return Execution.from_dict({k: v for k, v in settings.items() if v is not None}).label()


def executions(cases: pd.DataFrame) -> dict[str, str]:
    """The execution each method of ``cases`` ran with (``load_evaluations``' ``execution``),
    by method; a method that ran with several has them all, joined by `` | ``."""
    if cases.empty or "execution" not in cases:
        return {}
    found = cases.groupby("method")["execution"].agg(lambda e: " | ".join(sorted(set(e) - {""})))
    return found.to_dict()


def labels(names, executions_by_method: dict[str, str] | None = None) -> dict[str, str]:
    """:func:`method_label` of each name, with its execution where known; two names that
    would read the same (one model and execution in two folders) keep their names beside."""
    executions_by_method = executions_by_method or {}
    found = {name: method_label(name, executions_by_method.get(name, "")) for name in names}
    counts = pd.Series(list(found.values()), dtype=object).value_counts()
    return {name: f"{text} [{name}]" if counts[text] > 1 else text for name, text in found.items()}


def ran_with(results: pd.DataFrame, summary_file: Path) -> str:
    """The execution an evaluation ran with, in words (blank for ORCA and the expert): its
    ``results.csv``'s ``execution`` column, else its ``summary.json``'s ``execution``, else
    (evaluations older than both) the ``action_selection`` and ``shield`` it recorded."""
    if "execution" in results:
        written = results["execution"].dropna().astype(str)
        if not written.empty:
            return written.iloc[0]
    summary = json.loads(summary_file.read_text()) if summary_file.is_file() else {}
    if summary.get("execution"):
        return execution_label(summary["execution"])
    recorded = {
        key: results[key].dropna().astype(str).iloc[0]
        for key in ("action_selection", "shield")
        if key in results and results[key].notna().any()
    }
    return execution_label(recorded)


def load_evaluations(eval_dir: str | Path, eval_data: str) -> pd.DataFrame:
    """Every case of every method evaluated on ``eval_data``: results.csv rows + split, method
    and ``execution`` (:func:`ran_with`)."""
    root = Path(eval_dir) / eval_data
    frames = []
    for results in sorted(root.glob("*/*/results.csv")):
        frame = pd.read_csv(results)
        frame["split"] = results.parent.parent.name
        frame["method"] = results.parent.name
        frame["execution"] = ran_with(frame, results.with_name("summary.json"))
        frames.append(frame)
    if not frames:
        return pd.DataFrame()
    cases = pd.concat(frames, ignore_index=True)
    cases["success"] = cases["success"].astype(str).str.lower().isin(["true", "1"])
    if "protocol" in cases:
        # Li et al.'s protocol: success latches, flowtime sums first arrivals.
        li = cases["protocol"] == "li"
        latched = cases["success_latched"].astype(str).str.lower().isin(["true", "1"])
        cases.loc[li, "success"] = latched[li]
        cases.loc[li, "flowtime"] = cases.loc[li, "flowtime_latched"]
    return cases


def summarize_cases(cases: pd.DataFrame, by: list[str]) -> pd.DataFrame:
    """SPEC §5 per group: success rate; flowtime increase over successful cases (and all,
    failed robots charged T_max); and the fraction of robots on their goal at the end, which
    still ranks methods where every one fails some robot in every case.

    ``flowtime_increase_optimal`` is the increase over the successful cases whose reference is
    proved optimal (``reference_optimal``), ``flowtime_increase_bounded`` over the others with a
    reference (bounded-suboptimal: the increase understates the planner's), and
    ``reference_optimal_share`` the share of cases with a reference whose reference is optimal.
    Results older than the ``reference_optimal`` column say it through ``reference_solver``
    (``cbs``: optimal, another solver: not); older than both, it is unknown: such cases count in
    neither split nor the share (NaN where a group has none)."""
    cases = cases.copy()
    cases["on_goal"] = cases["agents_on_goal"] / cases["num_agents"]
    has_reference = cases["flowtime_opt"].fillna(0) > 0
    increase = (cases["flowtime"] - cases["flowtime_opt"]) / cases["flowtime_opt"]
    cases["increase"] = increase.where(has_reference & cases["success"])
    cases["increase_all"] = increase.where(has_reference)
    # 1.0 / 0.0 per case, NaN where unknown: reference_optimal where written, else cbs in
    # reference_solver (CBS returns proved optima only; another solver's plan is not one).
    optimal = pd.Series(np.nan, index=cases.index)
    if "reference_solver" in cases:
        solver = cases["reference_solver"].astype("string").fillna("").str.strip()
        optimal[solver != ""] = (solver[solver != ""] == "cbs").astype(float)
    if "reference_optimal" in cases:
        words = {"true": 1.0, "1": 1.0, "1.0": 1.0, "false": 0.0, "0": 0.0, "0.0": 0.0}
        written = cases["reference_optimal"].map(lambda v: words.get(str(v).strip().lower()))
        optimal = written.astype(float).where(written.notna(), optimal)
    optimal = optimal.where(has_reference)
    cases["increase_optimal"] = cases["increase"].where(optimal == 1.0)
    cases["increase_bounded"] = cases["increase"].where(optimal == 0.0)
    cases["reference_is_optimal"] = optimal
    grouped = cases.groupby(by)
    return pd.DataFrame(
        {
            "success_rate": grouped["success"].mean(),
            "flowtime_increase": grouped["increase"].mean(),
            "flowtime_increase_all": grouped["increase_all"].mean(),
            "flowtime_increase_optimal": grouped["increase_optimal"].mean(),
            "flowtime_increase_bounded": grouped["increase_bounded"].mean(),
            "reference_optimal_share": grouped["reference_is_optimal"].mean(),
            "robots_on_goal": grouped["on_goal"].mean(),
            "cases": grouped.size(),
        }
    ).reset_index()


SEEDED_RUN = re.compile(r"(?P<run>.+-k\d+(?:-ctg)?)-seed(?P<seed>\d+)-(?P<execution>[A-Za-z0-9_]+)")


def by_seed(cases: pd.DataFrame) -> pd.DataFrame:
    """The seeds study (``sweeps/seeds_eval.yaml``): one row per method, execution and training
    seed, from evaluation folders named ``<run>-seed<S>-<execution>`` (e.g.
    ``cpu-tokf_sage-k3-seed1-sampled``)."""
    parsed = cases["method"].str.extract(SEEDED_RUN)
    cases = cases.assign(
        method=[
            run_method(run, run.split("-", 1)[0]) if isinstance(run, str) else None
            for run in parsed["run"]
        ],
        seed=pd.to_numeric(parsed["seed"]),
        execution=parsed["execution"],
    ).dropna(subset=["method"])
    return summarize_cases(cases, ["method", "execution", "seed"])


def over_seeds(
    per_seed: pd.DataFrame,
    by: list[str] | None = None,
    measures: list[str] | None = None,
) -> pd.DataFrame:
    """Mean, standard deviation (over seeds, ddof 1) and seed count of each of ``measures``
    (default: the success rate and flowtime increase), per group of ``by`` (default: method
    and execution); columns ``<measure>_mean``, ``<measure>_std`` and ``seeds``."""
    grouped = per_seed.groupby(by or ["method", "execution"])
    table = grouped[measures or ["success_rate", "flowtime_increase"]].agg(["mean", "std"])
    table.columns = [f"{metric}_{stat}" for metric, stat in table.columns]
    table["seeds"] = grouped.size()
    return table.reset_index()


def seed_mean_difference(first: pd.Series, second: pd.Series, measure: str) -> tuple[float, float]:
    """The difference of two :func:`over_seeds` rows' means of ``measure`` and its standard
    error, sqrt(sd_a^2 / n_a + sd_b^2 / n_b) (a one-seed row adds no spread)."""
    variance = sum(
        (row[f"{measure}_std"] if pd.notna(row[f"{measure}_std"]) else 0.0) ** 2 / row["seeds"]
        for row in (first, second)
    )
    return float(first[f"{measure}_mean"] - second[f"{measure}_mean"]), variance**0.5


def by_num_agents(cases: pd.DataFrame) -> pd.DataFrame:
    """Figs 5-6: one row per (method, number of agents)."""
    return summarize_cases(cases, ["method", "num_agents"])


def by_map_size(cases: pd.DataFrame) -> pd.DataFrame:
    """Table 2's input: one row per (method, map height)."""
    return summarize_cases(cases, ["method", "height"])


def decrease_rate(summary: pd.DataFrame, column: str, train_setting) -> pd.DataFrame:
    """``DR = (SR_train - SR_test) / SR_train`` in percent, per method (rows) and setting."""
    table = summary.pivot(index="method", columns=column, values="success_rate")
    if train_setting not in table.columns:
        return pd.DataFrame()
    reference = table[train_setting].replace(0, np.nan)
    rates = table.sub(reference, axis=0).mul(-100).div(reference, axis=0)
    return rates.loc[method_order(rates.index)]


COMPARED = {
    "success_rate": "SR",
    "flowtime_increase": "FI",
    "flowtime_increase_optimal": "FI opt",  # over the references proved optimal alone
    "robots_on_goal": "on goal",
}


def comparison_table(summary: pd.DataFrame) -> pd.DataFrame:
    """SR, flowtime increase and robots on goal per method (rows) and robot count (columns)."""
    table = summary.pivot(index="method", columns="num_agents", values=list(COMPARED))
    table = table.loc[method_order(table.index)]
    table.columns = [f"{COMPARED[metric]} {n}" for metric, n in table.columns]
    order = list(COMPARED.values())
    return table[
        sorted(table.columns, key=lambda c: (order.index(c.rsplit(" ", 1)[0]), int(c.split()[-1])))
    ]


def load_cards(zoo_dir: str | Path) -> dict[Path, dict]:
    """Every model card (``<name>.json``) of a zoo folder, by file, in name order."""
    return {path: json.loads(path.read_text()) for path in sorted(Path(zoo_dir).glob("*.json"))}


def card_execution(card: dict) -> str:
    """The execution a card's test metrics were measured with, in words: the card's ``test``
    records it, else its training config's (argmax + naive where that has none)."""
    settings = card.get("test", {}).get("execution") or card.get("config", {}).get("execution")
    return execution_label(settings) or Execution().label()


def zoo_test_table(zoo_dir: str | Path) -> pd.DataFrame:
    """The shipped models' metrics on their own test split (from the cards)."""
    rows = []
    for card_file, card in load_cards(zoo_dir).items():
        if "test" not in card:
            continue
        rows.append(
            {
                "method": card.get("name", card_file.stem),
                "SR": card["test"]["success_rate"],
                "FI": card["test"]["flowtime_increase"],
                "FI all": card["test"]["flowtime_increase_all"],
                "deadlocks": card["test"]["deadlocks"],
                "cases": card["test"]["cases"],
                "best val SR": card["training"].get("best_val_success_rate"),
            }
        )
    if not rows:
        return pd.DataFrame()
    table = pd.DataFrame(rows).set_index("method")
    return table.loc[method_order(table.index)]


# ----- training runs -----------------------------------------------------------------------


def run_method(run_name: str, experiment: str) -> str | None:
    """``cpu-tokf_sage-k3`` -> ``tokf_sage_k3``; ``cpu-none-k1`` -> ``cnn_only``;
    ``cpu-sage-k3-ctg`` -> ``sage_k3_ctg``; else None."""
    pattern = rf"{re.escape(experiment)}-(none|gso|sage|tokf_sage|gat)-k(\d+)(-ctg)?"
    match = re.fullmatch(pattern, run_name)
    if not match:
        return None
    graph, hops, ctg = match.groups()
    return ("cnn_only" if graph == "none" else f"{graph}_k{hops}") + ("_ctg" if ctg else "")


def run_history(run_dir: str | Path) -> pd.DataFrame:
    """One row per epoch from a run's CSV log (Lightning writes each epoch over several rows)."""
    metrics = pd.read_csv(Path(run_dir) / "csv" / "metrics.csv")
    metrics = metrics.dropna(subset=["epoch"]).groupby("epoch", as_index=False).first()
    return metrics.drop(columns=["step"], errors="ignore")


def load_training(runs_dir: str | Path, zoo_dir: str | Path, experiment: str) -> dict[str, dict]:
    """Per learned method: ``history`` (a row per epoch), ``init`` thetas, ``train_time_s``.

    Run folders of ``experiment`` come first; a method without one falls back to its card in
    ``zoo_dir`` (so a fresh machine can draw Figs 7-8 and Table 1 from the shipped models).
    """
    found: dict[str, dict] = {}
    for run_dir in sorted(Path(runs_dir).glob("*/")):
        name = run_method(run_dir.name, experiment)
        if name is None or not (run_dir / "csv" / "metrics.csv").is_file():
            continue
        hparams = yaml.safe_load((run_dir / "csv" / "hparams.yaml").read_text()) or {}
        summary_file = run_dir / "run.json"
        summary = json.loads(summary_file.read_text()) if summary_file.is_file() else {}
        found[name] = {
            "history": run_history(run_dir),
            "model": hparams.get("model", {}),
            "train_time_s": summary.get("train_time_s"),
            "source": str(run_dir),
        }
    for card_file, card in load_cards(zoo_dir).items():
        name = card.get("name", card_file.stem)
        if name in found or "history" not in card:
            continue
        found[name] = {
            "history": pd.DataFrame(card["history"]),
            "model": card["config"]["model"],
            "train_time_s": card["training"].get("train_time_s"),
            "source": str(card_file),
        }
    return found


def load_ablations(runs_dir: str | Path, experiment: str) -> pd.DataFrame:
    """Every ``<experiment>-ablation-<what>-<value>`` run: its best validation success rate."""
    rows = []
    for run_dir in sorted(Path(runs_dir).glob(f"{experiment}-ablation-*/")):
        summary_file = run_dir / "run.json"
        if not summary_file.is_file():
            continue
        summary = json.loads(summary_file.read_text())
        what, _, value = run_dir.name.removeprefix(f"{experiment}-ablation-").partition("-")
        rows.append(
            {
                "ablation": what,
                "value": value,
                "best_val_success_rate": summary.get("best_val_success_rate"),
                "epochs": summary.get("epochs"),
                "train_time_s": summary.get("train_time_s"),
                **{f"end {k}": v for k, v in (summary.get("thetas") or {}).items()},
            }
        )
    return pd.DataFrame(rows)


def theta_table(training: dict[str, dict]) -> pd.DataFrame:
    """Table 1: theta_towards / theta_backwards at init, mid-training and the last epoch."""
    rows = []
    for name in method_order(training):
        run = training[name]
        history = run["history"]
        if THETA_TOWARDS not in history.columns or history[THETA_TOWARDS].isna().all():
            continue
        history = history.dropna(subset=[THETA_TOWARDS])
        middle = history.iloc[(len(history) - 1) // 2]
        last = history.iloc[-1]
        rows.append(
            {
                "method": name,
                "init towards": run["model"].get("theta_towards"),
                "init backwards": run["model"].get("theta_backwards"),
                "mid epoch": int(middle["epoch"]) + 1,
                "mid towards": middle[THETA_TOWARDS],
                "mid backwards": middle[THETA_BACKWARDS],
                "end epoch": int(last["epoch"]) + 1,
                "end towards": last[THETA_TOWARDS],
                "end backwards": last[THETA_BACKWARDS],
            }
        )
    return pd.DataFrame(rows)


def epoch_times(training: dict[str, dict]) -> pd.DataFrame:
    """Fig 8: median wall time per training epoch and the run's total, per method."""
    rows = []
    for name in method_order(training):
        history = training[name]["history"]
        if "time/epoch_s" not in history.columns:
            continue
        rows.append(
            {
                "method": name,
                "median_epoch_s": float(history["time/epoch_s"].median()),
                "epochs": int(history["time/epoch_s"].notna().sum()),
                "train_time_s": training[name]["train_time_s"],
            }
        )
    return pd.DataFrame(rows)
