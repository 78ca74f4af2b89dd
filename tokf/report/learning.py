"""Learning against no learning: each learned planner beside the same execution fed PIBT's
distances (its *no-learning* counterpart, ``policy=pibt execution=<the planner's>``) and beside
its *network alone* (the same model under argmax and the naive shield, ``execution=paper``),
on the same cases.

Counterparts are found by what ran, never by folder name: the same cases (a split's
``instances``, or a suite with its episodes' seeds and world), the same number of robots, the
same execution (equal :meth:`Execution.label`: every setting that changes a move; the seed only
picks among equals) and policy ``pibt`` or ``no_learning`` (the same distances). The difference
is paired over the cases both ran: per case, learned success (CSR; throughput on the lifelong
track) minus no-learning success; its mean, and its standard error sd / sqrt(n). The cost
(flowtime, or POGEMA's sum of costs) is compared on the cases both solved, per case as
learned / no learning - 1.
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from tokf.io import markdown_table
from tokf.report.results import METHODS, method_label
from tokf.report.tables import cell_text
from tokf.rollout.execution import PRESETS, Execution, preset, preset_names

log = logging.getLogger(__name__)

# As tokf.rollout.policy names them (not imported: it needs torch, the report does not).
NO_LEARNING = ("pibt", "no_learning")  # PIBT's BFS distances as the ranking, any execution
NETWORK_ALONE = Execution()  # argmax + the naive shield: conf/execution/paper.yaml
NETWORK_ALONE_PRESET = "paper"
BEYOND = 2.0  # standard errors a difference must pass to count
LISTED = 4  # planners named in one note, at most


@dataclass(frozen=True)
class Evaluation:
    """One finished evaluation (a folder with ``results.csv``), as the comparison reads it."""

    folder: Path
    policy: str  # as summary.json records it: a name or a policy file
    setting: str  # the set of cases, in words
    arguments: str  # the tokf-evaluate arguments that choose the same cases
    suite: bool  # a benchmark suite (its team sizes are chosen with suite.num_agents)
    measure: str  # what ``value`` is: success, CSR (a suite's), throughput (lifelong)
    cost_name: str  # what ``cost`` is: flowtime, SoC (POGEMA's sum of costs), "" (none)
    execution: Execution | None  # None: a planner of its own moves (expert, ORCA)
    cases: pd.DataFrame  # indexed by case_id: num_agents, value, solved, cost
    instances: str | None = None  # a split's folder (not a suite)
    latched: bool = False  # Li et al.'s protocol

    @property
    def split(self) -> str | None:
        """The split's name where the evaluation lies as the sweeps lay them out
        (``<eval root>/<split>/<folder>``, instances ``<data>/<split>``), else None."""
        if not self.instances or "*" in self.instances:
            return None
        name = Path(self.instances).name
        return name if self.folder.parent.name == name else None

    @property
    def model(self) -> str:
        """The model's name: a shipped name, else the evaluation folder's."""
        stem = Path(self.policy).stem
        return stem if stem in METHODS else self.folder.name

    @property
    def label(self) -> str:
        return "" if self.execution is None else self.execution.label()

    @property
    def learned(self) -> bool:
        return self.execution is not None and Path(self.policy).stem not in NO_LEARNING

    @property
    def no_learning(self) -> bool:
        return Path(self.policy).stem in NO_LEARNING

    @property
    def name(self) -> str:
        """The planner as every table names it: its model and its execution."""
        return method_label(self.model, self.label)

    def at(self, num_agents: int) -> pd.DataFrame:
        return self.cases[self.cases["num_agents"] == num_agents]


def recorded_execution(results: pd.DataFrame, summary: dict) -> Execution | None:
    """The execution an evaluation ran with: its ``summary.json``'s, else the settings its
    ``results.csv`` columns hold (``Execution.columns``); None for the expert and ORCA."""
    if summary.get("execution"):
        return Execution.from_dict(summary["execution"])
    if "execution" not in results or results["execution"].isna().all():
        return None
    first = results.iloc[0]
    names = {**{key: key for key in Execution.__dataclass_fields__}, "execution_seed": "seed"}
    settings = {
        key: value.item() if hasattr(value, "item") else value
        for column, key in names.items()
        if column in results and column != "seed" and pd.notna(value := first[column])
    }
    return Execution.from_dict(settings)


def _truth(values: pd.Series) -> pd.Series:
    return values.astype(str).str.lower().isin(["true", "1", "1.0"])


def _seed_words(seeds: list[int]) -> str:
    """``seed 1``, ``seeds 0, 3`` or, for a run of them, ``seeds 0-127``."""
    if len(seeds) == 1:
        return f"seed {seeds[0]}"
    if len(seeds) > 2 and seeds == list(range(seeds[0], seeds[-1] + 1)):
        return f"seeds {seeds[0]}-{seeds[-1]}"
    return "seeds " + ", ".join(map(str, seeds))


def _suite_seeds(suite: str) -> list[int] | None:
    """The episode seeds ``conf/suite/<suite>.yaml`` runs by default (None: no such file)."""
    path = PRESETS.parent / "suite" / f"{suite}.yaml"
    return yaml.safe_load(path.read_text()).get("seeds") if path.is_file() else None


def read_evaluation(folder: Path, eval_dir: Path) -> Evaluation:
    """The evaluation in ``folder`` (``results.csv``, and ``summary.json`` where written)."""
    results = pd.read_csv(folder / "results.csv")
    summary_file = folder / "summary.json"
    summary = json.loads(summary_file.read_text()) if summary_file.is_file() else {}
    protocol = summary.get("protocol") or (
        str(results["protocol"].iloc[0]) if "protocol" in results and len(results) else "tokf"
    )
    latched = protocol == "li"
    suite = summary.get("suite")
    if suite:
        seeds = sorted(int(s) for s in results["seed"].unique()) if "seed" in results else []
        simulator = summary.get("simulator", "pogema")
        where = "" if simulator == "pogema" else ", tokf's world"
        setting = f"{suite}, {_seed_words(seeds)}{where}"
        arguments = f"suite={suite}"
        if seeds and seeds != _suite_seeds(suite):
            arguments += f" 'suite.seeds=[{','.join(map(str, seeds))}]'"
        if simulator != "pogema":
            arguments += f" suite.simulator={simulator}"
    else:
        instances = summary.get("instances")
        if instances:
            setting = Path(instances).as_posix()
            arguments = f"instances={setting}"
        else:  # an evaluation that did not record its cases: its folder's set
            setting = folder.parent.relative_to(eval_dir).as_posix()
            arguments = f"instances=<the cases of {setting}>"
        if latched:
            setting, arguments = f"{setting} (protocol li)", f"{arguments} protocol=li"
        if summary.get("mode") == "lifelong":  # the same cases lifelong are another setting
            steps, seed = summary.get("max_steps"), summary.get("tasks_seed")
            setting = f"{setting} (lifelong, {steps} steps, tasks seed {seed})"
            arguments = f"mode=lifelong {arguments} max_steps={steps} tasks.seed={seed}"
    success = "success_latched" if latched else "success"
    solved = _truth(results[success]) if success in results else pd.Series(False, results.index)
    if "throughput" in results:  # lifelong: goals reached per step; no episode is "solved"
        measure, cost_name = "throughput", ""
        value, solved, cost = results["throughput"].astype(float), solved & False, np.nan
    else:
        measure, cost_name = ("CSR", "SoC") if "SoC" in results else ("success", "flowtime")
        cost_column = "flowtime_latched" if latched and not suite else cost_name
        value, cost = solved.astype(float), results[cost_column].astype(float)
    cases = pd.DataFrame(
        {
            "case_id": results["case_id"].astype(str),
            "num_agents": results["num_agents"].astype(int),
            "value": value,
            "solved": solved,
            "cost": cost,
        }
    ).drop_duplicates("case_id")
    return Evaluation(
        folder=folder,
        policy=str(summary.get("policy") or folder.name),
        setting=setting,
        arguments=arguments,
        suite=bool(suite),
        measure=measure,
        cost_name=cost_name,
        execution=recorded_execution(results, summary),
        cases=cases.set_index("case_id"),
        instances=None if suite else summary.get("instances"),
        latched=latched,
    )


def load_evaluations(eval_dir: str | Path) -> list[Evaluation]:
    """Every evaluation under ``eval_dir``, at any depth, in path order; a ``results.csv``
    without a case and team size per row (not an evaluation's) is left out, with a warning."""
    eval_dir = Path(eval_dir)
    found = []
    for path in sorted(eval_dir.rglob("results.csv")):
        if not {"case_id", "num_agents"} <= set(pd.read_csv(path, nrows=0).columns):
            log.warning("learning vs no learning: %s has no case_id / num_agents, left out", path)
            continue
        found.append(read_evaluation(path.parent, eval_dir))
    return found


@dataclass(frozen=True)
class Paired:
    """A paired comparison of two planners on ``cases`` common cases: their means, the mean
    per-case difference and its standard error (sd / sqrt(n); NaN for one case)."""

    cases: int
    first: float
    second: float
    difference: float
    error: float


def paired(first: pd.Series, second: pd.Series) -> Paired:
    """``first`` - ``second`` per case, over the cases (index) both have."""
    common = first.index.intersection(second.index)
    a, b = first.loc[common].astype(float), second.loc[common].astype(float)
    differences = a - b
    n = len(common)
    error = float(differences.std(ddof=1)) / math.sqrt(n) if n > 1 else float("nan")
    return Paired(n, float(a.mean()), float(b.mean()), float(differences.mean()), error)


def judged(comparison: Paired) -> str:
    """Whether a paired difference is beyond :data:`BEYOND` standard errors, either way."""
    if comparison.cases < 2:
        return "one case: no spread to judge by"
    if comparison.difference > BEYOND * comparison.error:
        return "higher, beyond 2 SE"
    if comparison.difference < -BEYOND * comparison.error:
        return "lower, beyond 2 SE"
    return "within noise"


def cost_change(learned: pd.DataFrame, baseline: pd.DataFrame) -> tuple[float, float, int]:
    """Mean per-case cost ratio - 1 (learned over no learning) on the cases both solved, its
    standard error and the number of those cases."""
    common = learned.index.intersection(baseline.index)
    solved = common[learned.loc[common, "solved"] & baseline.loc[common, "solved"]]
    solved = solved[baseline.loc[solved, "cost"] > 0]
    ratios = learned.loc[solved, "cost"] / baseline.loc[solved, "cost"] - 1
    n = len(ratios)
    error = float(ratios.std(ddof=1)) / math.sqrt(n) if n > 1 else float("nan")
    return (float(ratios.mean()) if n else float("nan")), error, n


def preset_of(execution: Execution) -> str | None:
    """The preset (``conf/execution``) that is ``execution``, if one is."""
    for name in preset_names():
        if name != "default" and Execution.from_dict(preset(name)).label() == execution.label():
            return name
    return None


def _override_text(value: object) -> str:
    return str(value).lower() if isinstance(value, bool) else str(value)


def execution_arguments(execution: Execution) -> str:
    """``execution=<preset>``, or ``execution=paper`` and each setting that differs from it."""
    name = preset_of(execution)
    if name is not None:
        return f"execution={name}"
    base, wanted = NETWORK_ALONE.to_dict(), execution.to_dict()
    changed = [
        f"execution.{key}={_override_text(value)}"
        for key, value in wanted.items()
        if key != "seed" and value != base[key]
    ]
    return " ".join([f"execution={NETWORK_ALONE_PRESET}", *changed])


def _best_match(candidates: list[Evaluation], ours: pd.DataFrame, num_agents: int):
    """The candidate sharing the most cases with ``ours`` at ``num_agents`` (None: none)."""
    shared = [(len(ours.index.intersection(c.at(num_agents).index)), c) for c in candidates]
    shared = [(count, c) for count, c in shared if count]
    return max(shared, key=lambda pair: pair[0])[1] if shared else None


def comparison(evaluations: list[Evaluation]) -> tuple[pd.DataFrame, list[str]]:
    """A row per learned evaluation and number of robots: its measure (success, CSR or
    throughput), its no-learning counterpart's on the same cases, the paired difference, its
    standard error and verdict, the cost change where both solved, and its network alone's
    measure; and a note per counterpart not run, with the command that runs it."""
    rows, missing = [], {}
    alone_label = NETWORK_ALONE.label()
    for learned in (e for e in evaluations if e.learned):
        same_cases = [e for e in evaluations if e.setting == learned.setting]
        baselines = [e for e in same_cases if e.no_learning and e.label == learned.label]
        alone = (
            [learned]
            if learned.label == alone_label
            else [e for e in same_cases if e.policy == learned.policy and e.label == alone_label]
        )
        for num_agents in sorted(learned.cases["num_agents"].unique()):
            ours = learned.at(num_agents)
            baseline = _best_match(baselines, ours, num_agents)
            network = _best_match(alone, ours, num_agents)
            row = {
                "setting": learned.setting,
                "robots": int(num_agents),
                "planner": learned.name,
                "cases": len(ours),
                "learned": float(ours["value"].mean()),
                "no_learning": np.nan,
                "difference": np.nan,
                "error": np.nan,
                "verdict": "no counterpart",
                "cost_change": np.nan,
                "cost_error": np.nan,
                "cost_cases": 0,
                "network_alone": np.nan,
                "measure": learned.measure,
                "cost": learned.cost_name,
                "learned_dir": learned.folder.as_posix(),
                "no_learning_dir": "",
                "network_alone_dir": "",
            }
            if baseline is not None:
                theirs = baseline.at(num_agents)
                found = paired(ours["value"], theirs["value"])
                change, change_error, solved = cost_change(ours, theirs)
                row.update(
                    cases=found.cases,
                    learned=found.first,
                    no_learning=found.second,
                    difference=found.difference,
                    error=found.error,
                    verdict=judged(found),
                    cost_change=change,
                    cost_error=change_error,
                    cost_cases=solved,
                    no_learning_dir=baseline.folder.as_posix(),
                )
            else:
                _note(missing, learned, num_agents, "pibt", learned.execution, "no learning")
            if network is not None:
                common = ours.index.intersection(network.at(num_agents).index)
                row.update(
                    network_alone=float(network.cases.loc[common, "value"].mean()),
                    network_alone_dir=network.folder.as_posix(),
                )
            else:
                _note(missing, learned, num_agents, learned.policy, NETWORK_ALONE, "alone")
            rows.append(row)
    table = pd.DataFrame(rows)
    if not table.empty:
        table = table.sort_values(["setting", "robots", "planner"], ignore_index=True)
    return table, [note.text() for note in missing.values()]


@dataclass
class _Missing:
    """The evaluations that would give learned planners one kind of counterpart (``what``:
    "no learning" or "alone"), one per set of cases; the splits of one dataset evaluated into
    one folder are run by one command."""

    what: str
    policy: str
    execution: Execution
    planners: list[str] = field(default_factory=list)
    robots: dict[str, list[int]] = field(default_factory=dict)  # by setting
    learned: dict[str, Evaluation] = field(default_factory=dict)  # one there, by setting

    def add(self, learned: Evaluation, num_agents: int) -> None:
        if learned.name not in self.planners:
            self.planners.append(learned.name)
        robots = self.robots.setdefault(learned.setting, [])
        if int(num_agents) not in robots:
            robots.append(int(num_agents))
            robots.sort()
        self.learned.setdefault(learned.setting, learned)

    def out_name(self, learned: Evaluation) -> str:
        if self.what == "alone":
            return f"{learned.model}-{NETWORK_ALONE_PRESET}"
        return f"pibt-{preset_of(self.execution) or 'execution_of_' + learned.folder.name}"

    def command(self) -> str:
        """One ``tokf-evaluate``; over several splits a multirun over ``+split``."""
        head = f"tokf-evaluate policy={self.policy} {execution_arguments(self.execution)}"
        settings = sorted(self.learned)
        first = self.learned[settings[0]]
        if len(settings) > 1:  # the group's key makes these splits of one dataset, one folder
            splits = ",".join(self.learned[s].split for s in settings)
            data = Path(first.instances).parent.as_posix()
            eval_root = first.folder.parent.parent.as_posix()
            protocol = " protocol=li" if first.latched else ""
            return (
                f"{head.replace('tokf-evaluate', 'tokf-evaluate -m')} +split={splits} "
                f"'instances={data}/${{split}}'{protocol} "
                f"'out_dir={eval_root}/${{split}}/{self.out_name(first)}'"
            )
        robots = ",".join(map(str, self.robots[settings[0]]))
        teams = f" 'suite.num_agents=[{robots}]'" if first.suite else ""
        out_dir = (first.folder.parent / self.out_name(first)).as_posix()
        return f"{head} {first.arguments}{teams} out_dir={out_dir}"

    def text(self) -> str:
        named = self.planners[:LISTED] + (
            [f"{len(self.planners) - LISTED} more"] if len(self.planners) > LISTED else []
        )
        where = "; ".join(
            f"{setting} ({', '.join(map(str, robots))} robots)"
            for setting, robots in sorted(self.robots.items())
        )
        if self.what == "no learning":
            head = f"no run of PIBT's distances under `{self.execution.label()}`"
        else:
            head = "no network alone (argmax, naive)"
        return (
            f"learning vs no learning: {head} on {where}, for {', '.join(named)}: "
            f"`{self.command()}`"
        )


def _note(
    missing: dict[tuple, _Missing],
    learned: Evaluation,
    num_agents: int,
    policy: str,
    execution: Execution,
    what: str,
) -> None:
    """Records the evaluation that would give ``learned`` its counterpart at ``num_agents``:
    splits of one dataset evaluated into one folder share a note, anything else has its own."""
    group: tuple = (learned.setting,)
    if learned.split is not None:
        group = (Path(learned.instances).parent, learned.folder.parent.parent, learned.latched)
    key = (what, policy, execution.label(), *group)
    missing.setdefault(key, _Missing(what, policy, execution)).add(learned, num_agents)


def _signed(value: float, error: float, scale: float = 1.0, unit: str = "") -> str:
    if pd.isna(value):
        return ""
    text = f"{value * scale + 0.0:+.3f}" if not unit else f"{value * scale + 0.0:+.1f}{unit}"
    if pd.isna(error):
        return text
    return text + (f" ± {error * scale:.3f}" if not unit else f" ± {error * scale:.1f}{unit}")


def markdown(table: pd.DataFrame) -> str:
    """A Markdown table per setting (set of cases): a row per number of robots and learned
    planner."""
    parts = []
    for setting, rows in table.groupby("setting", sort=True):
        success, cost = rows["measure"].iloc[0], rows["cost"].iloc[0] or "cost"
        header = [
            "robots",
            "learned planner · execution",
            "cases",
            success,
            "no learning",
            "learned − no learning",
            "verdict",
            f"{cost} vs no learning (both solved)",
            "network alone",
        ]
        cells = [
            [
                str(row.robots),
                row.planner,
                str(row.cases),
                cell_text(row.learned),
                cell_text(row.no_learning),
                _signed(row.difference, row.error),
                row.verdict,
                _signed(row.cost_change, row.cost_error, 100, " %")
                + (f" ({row.cost_cases})" if row.cost_cases else ""),
                cell_text(row.network_alone),
            ]
            for row in rows.itertuples()
        ]
        align = ["right", "left", "right", "right", "right", "right", "left", "right", "right"]
        parts.append(f"### {setting}\n\n" + markdown_table(header, cells, align))
    return "\n\n".join(parts)
