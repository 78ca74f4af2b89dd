"""Evaluation: roll a policy out on a dataset split or MovingAI files; write the metrics.

Outputs (SPEC §7): ``results.csv`` (a row per case), ``rollouts.jsonl`` (a line per case with
its map and every agent's path) and ``summary.json``. Files are written to temporary names
and renamed at the end, so an interrupted run leaves earlier results as they were.
"""

from __future__ import annotations

import contextlib
import csv
import functools
import glob
import io
import json
import logging
import math
from collections import defaultdict
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from tokf.data.dataset import CaseSet, load_split
from tokf.io import atomic_write_text
from tokf.rollout.execution import Execution
from tokf.rollout.policy import ExpertPolicy, plan_key
from tokf.rollout.rollout import BatchPolicy, CaseOutcome, rollout
from tokf.world import check_paths, read_scen
from tokf.world.grid import shortest_path_lengths

log = logging.getLogger(__name__)

RESULT_COLUMNS = (
    "case_id",
    "map",
    "num_agents",
    "success",
    "flowtime",
    "flowtime_opt",
    "makespan",
    "makespan_opt",
    "shielded_moves",
    "runtime_s",
    "agents_on_goal",
    "deadlock",
    "max_steps",
    "expert_solved",
    "height",  # the map's size (Table 2 groups by it); SPEC's columns come first
    "width",
    "success_latched",  # Li et al.'s success: every agent has stood on its goal at some step
    "flowtime_latched",  # sum of first arrival times (never arrived: max_steps)
    "protocol",
    # the execution that ran, its label and every setting (blank for ORCA and the expert)
    *Execution().columns(),
    "reference_solver",  # who planned flowtime_opt / makespan_opt: cbs (optimal), ecbs, lacam
    "flowtime_lower_bound",  # sum of each agent's shortest-path length, others ignored
    # Whether flowtime_opt is proved optimal (CBS's, or a plan meeting a proved lower bound),
    # and the ratio to the optimum it is proved within: 1.0 where optimal, else the least of
    # the solver's guarantee (ECBS's weight) and flowtime_opt over the best lower bound proved
    # (CBS's where it gave up, else flowtime_lower_bound). Both blank where there is none.
    "reference_optimal",
    "reference_bound",
)
HORIZON_FACTOR = 3  # T_max = 3 T*
AUTO_SOLVER = "auto"  # the reference solver that fits the instance (solve_fitting)
PROTOCOLS = ("tokf", "li")


def horizon(makespan: int, num_agents: int, protocol: str = "tokf") -> int:
    """The step limit of a case: ``3 T*`` (SPEC §5), or Li et al.'s ``rate x (T* + 1)`` with
    rate 2 below 20 robots and 3 from 20 on (``protocol="li"``)."""
    if protocol == "tokf":
        return HORIZON_FACTOR * max(makespan, 1)
    if protocol == "li":
        return (2 if num_agents < 20 else 3) * (makespan + 1)
    raise ValueError(f"protocol must be one of {PROTOCOLS}, got {protocol!r}")


@dataclass
class EvalCase:
    """One instance to evaluate, with the expert's reference where it is known."""

    case_id: str
    map_name: str
    map_file: str
    obstacles: np.ndarray
    starts: np.ndarray
    goals: np.ndarray
    makespan_opt: int | None  # None: the expert did not solve it
    flowtime_opt: int | None
    max_steps: int
    expert_plan: np.ndarray | None = None  # T x N x 2
    reference_solver: str = ""  # the solver of the reference plan ("": none solved it)
    # The ratio to the optimum the reference's solver proved (1.0: optimal; ECBS: its weight or
    # better; inf: none, as LaCAM's); see reference_bound.
    reference_guarantee: float = math.inf

    @property
    def num_agents(self) -> int:
        return len(self.starts)

    @functools.cached_property
    def flowtime_lower_bound(self) -> int:
        """The sum of the agents' shortest-path lengths, the others ignored; computed when
        first asked (results rows), not for every case a training run loads."""
        return int(shortest_path_lengths(self.obstacles, self.starts, self.goals).sum())

    @property
    def reference_bound(self) -> float | None:
        """The ratio to the optimal sum of costs the reference ``flowtime_opt`` is proved
        within: the least of its solver's guarantee and ``flowtime_opt`` over the
        shortest-path lower bound (1.0: proved optimal); None without a reference."""
        if self.flowtime_opt is None:
            return None
        if self.reference_guarantee <= 1.0 or self.flowtime_opt == 0:
            return 1.0
        lower = self.flowtime_lower_bound
        ratio = self.flowtime_opt / lower if lower > 0 else math.inf
        return max(1.0, min(float(self.reference_guarantee), ratio))

    @property
    def reference_optimal(self) -> bool | None:
        """Whether the reference is proved optimal; None without a reference."""
        bound = self.reference_bound
        return None if bound is None else bound == 1.0


def cases_from_split(
    split_dir: str | Path, num_agents: int | None = None, protocol: str = "tokf"
) -> list[EvalCase]:
    """Every case of a dataset split folder (``outputs/data/NAME/SPLIT``)."""
    split_dir = Path(split_dir)
    cases = load_split(split_dir.parent, split_dir.name)
    if num_agents is not None and num_agents != cases.num_agents:
        raise ValueError(
            f"{split_dir}: its cases have {cases.num_agents} agents, not num_agents={num_agents}"
        )
    return eval_cases(cases, protocol)


def eval_cases(cases: CaseSet, protocol: str = "tokf") -> list[EvalCase]:
    """A dataset's cases with their expert plans as the reference."""
    return [
        EvalCase(
            case_id=cases.case_id(case),
            map_name=cases.map_id(case),
            map_file="",
            obstacles=cases.obstacles(case),
            starts=cases.starts[case],
            goals=cases.goals[case],
            makespan_opt=int(cases.makespan[case]),
            flowtime_opt=int(cases.sum_of_costs[case]),
            max_steps=horizon(int(cases.makespan[case]), cases.num_agents, protocol),
            expert_plan=cases.joint_path(case),
            reference_solver=cases.solver_name(case),
            reference_guarantee=dataset_guarantee(cases, case),
        )
        for case in range(len(cases))
    ]


def dataset_guarantee(cases: CaseSet, case: int) -> float:
    """The ratio to the optimum a dataset case's plan is proved within by its solver: 1.0 where
    the dataset marks it optimal (CBS's), else the bound its shard records (ECBS's weight; inf
    for LaCAM, RHCR)."""
    if cases.optimal[case]:
        return 1.0
    if cases.suboptimality_bound is None:
        return math.inf
    return float(cases.suboptimality_bound[case])


def cases_from_scen(
    pattern: str,
    num_agents: int,
    solver: str = "cbs",
    time_limit: float = 30.0,
    progress: bool = True,
    protocol: str = "tokf",
    map_file: str | None = None,
    fallback: str | None = None,
) -> list[EvalCase]:
    """Every ``.scen`` matching a glob; the expert solves each (time-limited) for T* and FT*.

    An instance the expert cannot solve keeps ``makespan_opt = None``: it counts for success
    rate, is left out of flowtime increase, and its horizon is the protocol's with the largest
    shortest-path distance (the makespan's lower bound) for T*. ``map_file`` replaces the map
    each scenario names (by default the ``.map`` beside it); ``fallback`` (e.g. ``ecbs``) is
    tried where ``solver`` gives up. ``solver="auto"`` fits the instance
    (:func:`tokf.expert.solve_fitting`: CBS's optimum where CBS can finish within a budget
    scaled to the team, ECBS's bounded plan beyond, else LaCAM's shortened by LNS). Each case
    records what is proved of its reference (``reference_optimal``, ``reference_bound``).
    """
    from tokf.expert import SolverError, proven, solve_fitting, solve_with_fallback
    from tokf.world import pad_paths

    paths = sorted(glob.glob(pattern, recursive=True))
    if not paths:
        raise FileNotFoundError(f"no .scen file matches {pattern!r}")
    result = []
    for path in tqdm(paths, desc="expert", disable=not progress):
        instance = read_scen(path, num_agents, map_path=map_file)
        makespan = flowtime = plan = None
        reference_solver = ""
        guarantee = math.inf
        try:
            if solver == AUTO_SOLVER:
                solution = solve_fitting(instance, time_limit=time_limit)
            else:
                solvers = [solver] + ([fallback] if fallback else [])
                solution = solve_with_fallback(instance, solvers, time_limit=time_limit)
        except SolverError as error:
            log.warning("%s with %d agents: no reference plan (%s)", path, num_agents, error)
        else:
            makespan, flowtime = solution.makespan, solution.sum_of_costs
            plan = pad_paths(solution.paths)
            reference_solver = solution.solver
            guarantee = proven(solution).suboptimality_bound
        lengths = shortest_path_lengths(instance.grid.obstacles, instance.starts, instance.goals)
        reference = makespan if makespan is not None else int(lengths.max())
        result.append(
            EvalCase(
                case_id=f"{Path(path).stem}-{num_agents}",
                map_name=Path(instance.map_file).stem,
                map_file=instance.map_file,
                obstacles=instance.grid.obstacles,
                starts=instance.starts,
                goals=instance.goals,
                makespan_opt=makespan,
                flowtime_opt=flowtime,
                max_steps=horizon(reference, num_agents, protocol),
                expert_plan=plan,
                reference_solver=reference_solver,
                reference_guarantee=guarantee,
            )
        )
    return result


def names_scen_files(instances: str, num_agents: int | None) -> bool:
    """Whether ``instances`` is a ``.scen`` file or glob (else a dataset split folder); with
    ``.scen`` files ``num_agents`` is required (a scenario lists more robots than it runs)."""
    if not (instances.endswith(".scen") or any(ch in instances for ch in "*?[")):
        return False
    if num_agents is None:
        raise ValueError("num_agents is required with .scen instances")
    return True


def load_cases(
    instances: str,
    num_agents: int | None = None,
    solver: str = "cbs",
    time_limit: float = 30.0,
    progress: bool = True,
    protocol: str = "tokf",
    fallback: str | None = None,
) -> list[EvalCase]:
    """A split folder, or a glob of ``.scen`` files (then ``num_agents`` is required and the
    expert's ``solver`` / ``time_limit`` give the references, ``fallback`` where it gives up)."""
    horizon(1, 1, protocol)  # an unknown protocol fails before any work
    if names_scen_files(instances, num_agents):
        return cases_from_scen(
            instances, num_agents, solver, time_limit, progress, protocol, fallback=fallback
        )
    return cases_from_split(instances, num_agents, protocol)


def expert_for(cases: list[EvalCase]) -> ExpertPolicy:
    """The expert policy, primed with the reference plans so it replays exactly those."""
    # Unsolved cases are known too (None): the expert already gave up on them, its agents idle.
    return ExpertPolicy(
        known_plans={plan_key(c.obstacles, c.starts, c.goals): c.expert_plan for c in cases}
    )


def run_cases(
    policy: BatchPolicy,
    cases: list[EvalCase],
    batch_size: int = 64,
    seed: int = 0,
    progress: bool = True,
    desc: str = "rollout",
    latched: bool = False,
) -> list[CaseOutcome]:
    """Roll out every case, batching cases of equal agent count and map size; ``latched``:
    Li et al.'s success (see :func:`tokf.rollout.rollout.rollout`)."""
    groups: dict[tuple, list[int]] = defaultdict(list)
    for index, case in enumerate(cases):
        groups[(case.num_agents, case.obstacles.shape)].append(index)
    outcomes: list[CaseOutcome | None] = [None] * len(cases)
    bar = tqdm(total=len(cases), desc=desc, unit="case", disable=not progress)
    for members in groups.values():
        for first in range(0, len(members), batch_size):
            chunk = members[first : first + batch_size]
            results = rollout(
                policy,
                np.stack([cases[i].obstacles for i in chunk]),
                np.stack([cases[i].starts for i in chunk]),
                np.stack([cases[i].goals for i in chunk]),
                np.array([cases[i].max_steps for i in chunk]),
                seed=seed + first,
                latched=latched,
            )
            for i, outcome in zip(chunk, results):
                outcomes[i] = outcome
            bar.update(len(chunk))
    bar.close()
    return outcomes  # type: ignore[return-value]


def result_rows(
    cases: list[EvalCase], outcomes: list[CaseOutcome], constants: dict | None = None
) -> list[dict]:
    """A ``results.csv`` row per case; ``constants`` (protocol, execution) repeat on each."""
    rows = []
    for case, outcome in zip(cases, outcomes):
        rows.append(
            {
                **case_columns(case),
                "success": outcome.success,
                "flowtime": outcome.flowtime,
                "flowtime_opt": case.flowtime_opt,
                "makespan": outcome.steps,
                "makespan_opt": case.makespan_opt,
                "shielded_moves": outcome.shielded_moves,
                "runtime_s": round(outcome.runtime_s, 6),
                "agents_on_goal": outcome.agents_on_goal,
                "deadlock": outcome.deadlock,
                "max_steps": case.max_steps,
                "expert_solved": case.makespan_opt is not None,
                "success_latched": outcome.success_latched,
                "flowtime_latched": outcome.flowtime_latched,
                "reference_solver": case.reference_solver,
                "flowtime_lower_bound": case.flowtime_lower_bound,
                **reference_columns(case),
                **(constants or {}),
            }
        )
    return rows


def reference_columns(case: EvalCase) -> dict:
    """``reference_optimal`` and ``reference_bound`` of a case (blank without a reference)."""
    bound = case.reference_bound
    if bound is None:
        return {"reference_optimal": "", "reference_bound": ""}
    return {"reference_optimal": bound == 1.0, "reference_bound": round(bound, 6)}


def reference_is_optimal(row: dict) -> bool | None:
    """A row's ``reference_optimal`` as a bool (as written, or read back from a CSV); None
    where unknown (blank, or a row older than the column)."""
    value = row.get("reference_optimal", "")
    if isinstance(value, bool | np.bool_):
        return bool(value)
    text = str(value).strip().lower()
    return {"true": True, "1": True, "false": False, "0": False}.get(text)


def summarize(rows: list[dict], protocol: str = "tokf") -> dict:
    """Success rate and flowtime increase (SPEC §5), overall and per agent count.

    Under ``protocol="li"`` they are Li et al.'s: latched success, first-arrival flowtime.
    Both success rates are given either way (``success_rate_strict``, ``success_rate_latched``).
    ``flowtime_increase`` is over every successful case with a reference; it splits into
    ``flowtime_increase_optimal`` (references proved optimal) and ``flowtime_increase_bounded``
    (the others: an increase over a longer plan than the optimum understates the planner's);
    ``reference_optimal_share`` is the share of cases with a reference whose reference is
    optimal, ``reference_bound_max`` the largest ratio to the optimum a reference is proved
    within (1.0: all optimal). Rows that do not say (older than the columns) count in neither.
    """
    success = "success_latched" if protocol == "li" else "success"
    flowtime = "flowtime_latched" if protocol == "li" else "flowtime"

    def summary_of(subset: list[dict]) -> dict:
        with_reference = [r for r in subset if r["flowtime_opt"]]
        successful = [r for r in with_reference if r[success]]
        increase = [(r[flowtime] - r["flowtime_opt"]) / r["flowtime_opt"] for r in successful]
        known = [(r, reference_is_optimal(r)) for r in with_reference]
        known = [(r, optimal) for r, optimal in known if optimal is not None]
        increase_optimal = [
            (r[flowtime] - r["flowtime_opt"]) / r["flowtime_opt"]
            for r, optimal in known
            if optimal and r[success]
        ]
        increase_bounded = [
            (r[flowtime] - r["flowtime_opt"]) / r["flowtime_opt"]
            for r, optimal in known
            if not optimal and r[success]
        ]
        bounds = [float(r["reference_bound"]) for r, _ in known if r.get("reference_bound") != ""]
        increase_all = [
            (r[flowtime] - r["flowtime_opt"]) / r["flowtime_opt"] for r in with_reference
        ]
        failed = [r for r in subset if not r[success]]
        over_bound = [
            r[flowtime] / r["flowtime_lower_bound"]
            for r in subset
            if r[success] and r.get("flowtime_lower_bound")
        ]
        return {
            "success_rate": float(np.mean([r[success] for r in subset])) if subset else 0.0,
            "success_rate_strict": float(np.mean([r["success"] for r in subset]))
            if subset
            else 0.0,
            "success_rate_latched": float(np.mean([r["success_latched"] for r in subset]))
            if subset
            else 0.0,
            "flowtime_increase": float(np.mean(increase)) if increase else None,
            "flowtime_increase_all": float(np.mean(increase_all)) if increase_all else None,
            "flowtime_increase_optimal": float(np.mean(increase_optimal))
            if increase_optimal
            else None,
            "flowtime_increase_bounded": float(np.mean(increase_bounded))
            if increase_bounded
            else None,
            "reference_optimal_share": float(np.mean([optimal for _, optimal in known]))
            if known
            else None,
            "reference_bound_max": max(bounds) if bounds else None,
            # Beyond CBS's reach the reference is not optimal: flowtime over the lower bound.
            "flowtime_over_lower_bound": float(np.mean(over_bound)) if over_bound else None,
            "cases": len(subset),
            "successes": int(sum(r[success] for r in subset)),
            "deadlocks": int(sum(r["deadlock"] for r in failed)),
            "agents_on_goal_in_failures": (
                float(np.mean([r["agents_on_goal"] / r["num_agents"] for r in failed]))
                if failed
                else None
            ),
            "shielded_moves_per_case": float(np.mean([r["shielded_moves"] for r in subset]))
            if subset
            else 0.0,
        }

    summary = summary_of(rows)
    agent_counts = sorted({r["num_agents"] for r in rows})
    if len(agent_counts) > 1:
        summary["by_num_agents"] = {
            str(n): summary_of([r for r in rows if r["num_agents"] == n]) for n in agent_counts
        }
    summary["protocol"] = protocol
    return summary


def write_outputs(
    out_dir: str | Path,
    cases: list[EvalCase],
    outcomes: list[CaseOutcome],
    extra_summary: dict | None = None,
    constants: dict | None = None,
    extra_columns: list[dict] | None = None,
    protocol: str = "tokf",
) -> dict:
    """Check every rollout against the rules, then write the three files atomically.

    ``constants`` go in every row of ``results.csv`` (protocol, execution); ``extra_columns``
    (one dict per case, e.g. a suite's own metrics) are appended after SPEC's columns.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    for case, outcome in zip(cases, outcomes):
        problems = check_paths(case.obstacles, case.starts, None, outcome.paths)
        if problems:  # shielding guarantees validity; anything else is a bug to stop on
            raise RuntimeError(f"{case.case_id}: rollout breaks the rules: {problems[:3]}")
    rows = result_rows(cases, outcomes, {"protocol": protocol, **(constants or {})})
    columns = list(RESULT_COLUMNS)
    if extra_columns:
        for row, extra in zip(rows, extra_columns):
            row.update(extra)
        columns += [key for key in extra_columns[0] if key not in columns]
    table = io.StringIO()
    writer = csv.DictWriter(table, fieldnames=columns, lineterminator="\n", restval="")
    writer.writeheader()
    writer.writerows(rows)
    lines = []
    for case, outcome in zip(cases, outcomes):
        lines.append(
            json.dumps(
                {
                    "case_id": case.case_id,
                    "map_file": case.map_file,
                    "map_rows": ["".join("@" if b else "." for b in row) for row in case.obstacles],
                    "starts": case.starts.tolist(),
                    "goals": case.goals.tolist(),
                    "paths": [p.tolist() for p in outcome.paths],
                }
            )
        )
    summary = {**summarize(rows, protocol), **(extra_summary or {})}
    write_evaluation_files(out_dir, table.getvalue(), lines, summary)
    return summary


def case_columns(case) -> dict:
    """What names a case in every ``results.csv`` (one-shot and lifelong): id, map, its size
    and the number of robots."""
    return {
        "case_id": case.case_id,
        "map": case.map_name,
        "height": case.obstacles.shape[0],
        "width": case.obstacles.shape[1],
        "num_agents": case.num_agents,
    }


def write_evaluation_files(
    out_dir: str | Path, results_csv: str, rollouts: list[str], summary: dict
) -> None:
    """An evaluation's three files, each atomically: ``results.csv``, ``rollouts.jsonl`` (a
    JSON line per case) and ``summary.json``. The summary is serialized first, so that a
    summary that cannot be written leaves the folder as it was."""
    summary_text = json.dumps(summary, indent=2) + "\n"
    out_dir = Path(out_dir)
    atomic_write_text(out_dir / "results.csv", results_csv)
    atomic_write_text(out_dir / "rollouts.jsonl", "\n".join(rollouts) + "\n")
    atomic_write_text(out_dir / "summary.json", summary_text)


def execution_columns(policy) -> dict:
    """The execution a policy ran with, as ``results.csv`` columns (blank where it has none:
    the expert and ORCA plan their own moves)."""
    execution = getattr(policy, "execution", None)
    if execution is None:
        return {key: "" for key in Execution().columns()}
    return execution.columns()


def method_label(policy: str, runner) -> str:
    """A policy's name with the execution it ran, e.g. ``tokf_sage_k3 (sample, pibt)``."""
    name = Path(str(policy)).stem
    execution = getattr(runner, "execution", None)
    return name if execution is None else f"{name} ({execution.label()})"


def open_policy(
    policy: str,
    execution: Execution | Mapping | str | None = None,
    seed: int = 0,
    device: str = "cpu",
    eval_sampling: str | None = None,
    zoo_dir: str | Path | None = None,
    planner: Mapping | None = None,
):
    """``(name, policy)``: :func:`tokf.rollout.policy.load_policy` with the evaluation's
    ``seed`` as the execution's (sampling and PIBT's tie-breaks follow it); ``None`` for the
    expert, whose plans the evaluation primes with the cases' references. ``planner``:
    ``policy=rhcr``'s settings (``None`` values: the default's); the name then says them."""
    from tokf.rollout.policy import BUILTIN_POLICIES, PLANNERS, load_policy, policy_path

    if zoo_dir is not None and policy not in BUILTIN_POLICIES:
        policy = str(policy_path(policy, zoo_dir))  # record which file the name found
    if policy == "expert":
        load_policy(policy, execution)  # refuses an execution it cannot have
        return policy, None
    changes = Execution.changes(execution)
    if policy not in PLANNERS:
        changes["seed"] = seed
    loaded = load_policy(policy, changes, device, eval_sampling, planner=planner)
    return (loaded.name if policy == "rhcr" else policy), loaded


def evaluate_policy(
    policy: str,
    instances: str | None,
    out_dir: str | Path,
    num_agents: int | None = None,
    batch_size: int = 64,
    seed: int = 0,
    device: str = "cpu",
    expert_solver: str = AUTO_SOLVER,
    expert_time_limit: float = 30.0,
    expert_fallback: str | None = None,
    progress: bool = True,
    eval_sampling: str | None = None,
    zoo_dir: str | Path | None = None,
    execution: Execution | Mapping | str | None = None,
    protocol: str = "tokf",
    planner: Mapping | None = None,
) -> dict:
    """``tokf-evaluate``: load the policy and the cases, roll out, check, write.

    ``zoo_dir``: a folder of ``<name>.pt`` policies (e.g. ``tokf-zoo`` output of a fresh
    reproduction) where a plain name is looked up before the shipped zoo. ``execution``: how
    scores become moves, over the policy file's own (:meth:`Execution.changes`).
    ``protocol``: ``tokf`` (SPEC §5) or ``li`` (latched success, Li's horizon).
    ``expert_fallback``: the solver tried on ``.scen`` instances the expert gives up on (e.g.
    ``lacam`` for hundreds of robots; its plans then set the horizon and the reference).
    ``planner``: ``policy=rhcr``'s settings.
    """
    if not instances:
        raise ValueError("instances= is required (a split folder or a .scen glob), or suite=")
    # Load the policy first: a bad name or checkpoint fails before any expert work.
    policy, loaded = open_policy(policy, execution, seed, device, eval_sampling, zoo_dir, planner)
    resident_memory_mb(reset_peak=True)
    cases = load_cases(
        instances, num_agents, expert_solver, expert_time_limit, progress, protocol, expert_fallback
    )
    runner = expert_for(cases) if loaded is None else loaded
    # name the bar: a sweep runs many evaluations side by side
    desc = f"{Path(str(policy)).stem} on {Path(instances).name}"
    outcomes = run_cases(runner, cases, batch_size, seed, progress, desc, latched=protocol == "li")
    columns = execution_columns(loaded)
    return write_outputs(
        out_dir,
        cases,
        outcomes,
        {
            "policy": str(policy),
            "instances": str(instances),
            "eval_sampling": eval_sampling,
            "execution": getattr(loaded, "execution", None) and loaded.execution.to_dict(),
            # The rollout's cost: seconds per step of a case (batch_size=1 for one case's own),
            # and the process's peak resident memory during the evaluation, imports included
            # (a process reused by a launcher starts from what it already holds).
            "seconds_per_step": float(np.median([o.runtime_s / max(o.steps, 1) for o in outcomes])),
            "peak_rss_mb": resident_memory_mb(peak=True),
        },
        constants=columns,
        protocol=protocol,
    )


def resident_memory_mb(peak: bool = False, reset_peak: bool = False) -> float:
    """This process's resident memory (``peak``: its high-water mark) in MB, from Linux's
    ``/proc/self/status``; ``reset_peak`` first resets the mark to the current size. NaN
    where there is no ``/proc``."""
    status = Path("/proc/self/status")
    if not status.exists():
        return float("nan")
    if reset_peak:
        with contextlib.suppress(OSError):  # not every kernel lets a process reset it
            Path("/proc/self/clear_refs").write_text("5")
    field = "VmHWM:" if peak else "VmRSS:"
    for line in status.read_text().splitlines():
        if line.startswith(field):
            return int(line.split()[1]) / 1024
    return float("nan")
