"""Lifelong rollout: robots that get their next goal on arrival, judged on throughput.

:func:`lifelong_rollout` steps ``B`` cases of ``N`` robots for ``max_steps`` steps under the
world's rules of :mod:`tokf.world.lifelong` (POGEMA 1.4.0's ``on_target='restart'``): at every
step the policy acts on the positions and the robots' current goals
(``policy.act(positions, goals)``), the world's SPEC §1 shield makes the joint move, and every
robot then on its goal counts one goal reached and gets its next goal from the
:class:`~tokf.world.lifelong.TaskStream` at once. Throughput is POGEMA's ``avg_throughput``.

:func:`evaluate_lifelong` is what ``tokf-evaluate`` runs in lifelong mode, on either

- a **dataset split** folder: each case's starts, its goals as the first goals, then goals
  drawn by the seeded generator (``tasks_seed``; POGEMA's ``generate_new_target``); or
- a glob of MovingAI **``.scen``** files (``num_agents`` = N): robot ``i`` starts at line
  ``i``'s start and its goals are the goals of lines ``i, i + N, i + 2N, ...`` of the file (the
  scenario's tasks dealt round-robin, in order), cycled when exhausted.

It writes the usual three files: ``results.csv`` (a row per case: throughput, goals reached,
the execution's columns), ``rollouts.jsonl`` (each robot's path and every goal it was given,
with the step) and ``summary.json`` (mean throughput, overall and by number of robots).
"""

from __future__ import annotations

import csv
import glob
import io
import json
import time
from collections import defaultdict
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from tokf.world import check_paths
from tokf.world.instance import check_task_stream, read_scen_lines
from tokf.world.lifelong import TaskStream, throughput
from tokf.world.simulator import Simulator

RESULT_COLUMNS = (
    "case_id",
    "map",
    "height",
    "width",
    "num_agents",
    "max_steps",
    "throughput",
    "goals_reached",
    "shielded_moves",
    "runtime_s",
    "tasks",  # where the goals came from: "generated" (tasks_seed) or "scen"
    "tasks_seed",
)


@dataclass
class LifelongOutcome:
    """What happened in one case of a lifelong rollout."""

    throughput: float  # goals reached per step (POGEMA's avg_throughput)
    goals_reached: np.ndarray  # N: each robot's arrivals
    paths: np.ndarray  # T+1 x N x 2: every robot's cell from t = 0 to max_steps
    goals: list[np.ndarray]  # per robot, M x 3 rows (t, row, col): its goal from step t on
    runtime_s: float  # the policy's and the world's time over the episode, per case
    shielded_moves: int  # moves the world's shield or the policy's own (PIBT) overrode


def hand_tasks(policy, tasks: TaskStream) -> None:
    """Give the robots' task stream to a policy that plans with it (``know_tasks``: a
    centralized planner that knows the tasks in advance, as the benchmark's RHCR); a
    decentralized policy is told nothing. Call it after ``policy.reset``."""
    know_tasks = getattr(policy, "know_tasks", None)
    if know_tasks is not None:
        know_tasks(tasks)


def lifelong_rollout(
    policy,
    obstacles: np.ndarray,
    starts: np.ndarray,
    tasks: TaskStream,
    max_steps: int,
    seed: int = 0,
    progress: bool = False,
) -> list[LifelongOutcome]:
    """Run ``B`` cases of ``N`` robots for ``max_steps`` steps, new goals on arrival.

    ``obstacles`` ``B x H x W`` (or one ``H x W`` map), ``starts`` ``B x N x 2``, ``tasks``
    the robots' goals (restarted here). ``policy`` is any with ``reset(obstacles, goals)`` and
    ``act(positions, goals)``; ``seed`` the world shield's tie-breaks. A policy with
    ``know_tasks(tasks)`` (a centralized planner that plans with the robots' task sequences,
    as the benchmark's RHCR does) is handed the stream after ``reset``. Every joint move is
    checked against SPEC §1 (a broken rule is a ``RuntimeError``: a bug, not a result).
    """
    starts = np.asarray(starts, dtype=np.int64)
    batch, num_agents = starts.shape[:2]
    goals = tasks.reset()
    if goals.shape != starts.shape:
        raise ValueError(f"tasks for goals of shape {goals.shape}, starts are {starts.shape}")
    simulator = Simulator(obstacles, starts, goals, seed=seed)
    given = [[[(0, *goal)] for goal in case.tolist()] for case in goals]
    reached = np.zeros((batch, num_agents), dtype=np.int64)
    policy_overridden = np.zeros((batch, num_agents), dtype=np.int64)
    policy.reset(simulator.obstacles, goals)
    hand_tasks(policy, tasks)
    started = time.perf_counter()
    for t in tqdm(range(max_steps), disable=not progress, desc="lifelong", leave=False):
        actions = policy.act(simulator.positions, tasks.goals)
        overridden = getattr(policy, "overridden", None)
        if overridden is not None:
            policy_overridden += overridden
        simulator.step(actions)
        arrived = tasks.update(simulator.positions)
        simulator.goals = tasks.goals.copy()
        reached += arrived
        for case, robot in np.argwhere(arrived).tolist():
            given[case][robot].append((t + 1, *tasks.goals[case, robot].tolist()))
    runtime = (time.perf_counter() - started) / batch
    trajectory = simulator.trajectory()  # T+1 x B x N x 2
    shielded = simulator.shielded_moves.sum(1) + policy_overridden.sum(1)
    rates = throughput(reached, max_steps)
    outcomes = []
    for case in range(batch):
        paths = trajectory[:, case]
        robots = list(paths.swapaxes(0, 1))
        problems = check_paths(simulator.obstacles[case], starts[case], None, robots)
        if problems:  # the world's shield guarantees validity: anything else is a bug
            raise RuntimeError(f"case {case}: lifelong rollout breaks the rules: {problems[:3]}")
        outcomes.append(
            LifelongOutcome(
                throughput=float(rates[case]),
                goals_reached=reached[case].copy(),
                paths=paths,
                goals=[np.array(robot, dtype=np.int64) for robot in given[case]],
                runtime_s=runtime,
                shielded_moves=int(shielded[case]),
            )
        )
    return outcomes


@dataclass
class LifelongCase:
    """One lifelong instance: a map, the robots' starts and where their goals come from
    (``sequences``: given, ``N`` arrays ``K x 2``; None: generated after ``first_goals``)."""

    case_id: str
    map_name: str
    map_file: str
    obstacles: np.ndarray
    starts: np.ndarray
    first_goals: np.ndarray
    sequences: list[np.ndarray] | None = None

    @property
    def num_agents(self) -> int:
        return len(self.starts)


def cases_from_scen_tasks(pattern: str, num_agents: int) -> list[LifelongCase]:
    """Every ``.scen`` matching a glob as a lifelong case of ``num_agents`` robots: robot
    ``i`` starts at line ``i``'s start; its goals are those of lines ``i, i + N, ...``."""
    paths = sorted(glob.glob(pattern, recursive=True))
    if not paths:
        raise FileNotFoundError(f"no .scen file matches {pattern!r}")
    cases = []
    for path in paths:
        grid, starts, goals, map_file = read_scen_lines(path)
        if len(starts) < num_agents:
            raise ValueError(
                f"{path}: asked for {num_agents} robots, the scenario has {len(starts)}"
            )
        # A task stream comes back to its cells: only the robots' starts must be distinct.
        check_task_stream(grid, starts[:num_agents], goals, source=str(path))
        sequences = [goals[robot::num_agents] for robot in range(num_agents)]
        cases.append(
            LifelongCase(
                case_id=f"{Path(path).stem}-{num_agents}",
                map_name=Path(map_file).stem,
                map_file=str(map_file),
                obstacles=grid.obstacles,
                starts=starts[:num_agents],
                first_goals=np.stack([goals[0] for goals in sequences]),
                sequences=sequences,
            )
        )
    return cases


def load_lifelong_cases(instances: str, num_agents: int | None = None) -> list[LifelongCase]:
    """A dataset split folder (generated goals after each case's own), or a glob of ``.scen``
    files (``num_agents`` required; the scenario's goals dealt round-robin)."""
    from tokf.rollout.evaluate import cases_from_split, names_scen_files

    if names_scen_files(instances, num_agents):
        return cases_from_scen_tasks(instances, num_agents)

    return [
        LifelongCase(c.case_id, c.map_name, c.map_file, c.obstacles, c.starts, c.goals)
        for c in cases_from_split(instances, num_agents)
    ]


def case_tasks(cases: list[LifelongCase], seed: int) -> TaskStream:
    """The task stream of a batch of cases of one kind (all given or all generated)."""
    if cases[0].sequences is not None:
        return TaskStream.from_sequences([case.sequences for case in cases])
    obstacles = np.stack([case.obstacles for case in cases])
    return TaskStream.generated(obstacles, np.stack([case.first_goals for case in cases]), seed)


def run_lifelong_cases(
    policy,
    cases: list[LifelongCase],
    max_steps: int,
    tasks_seed: int = 0,
    batch_size: int = 64,
    seed: int = 0,
    progress: bool = True,
    desc: str = "lifelong",
) -> list[LifelongOutcome]:
    """Roll out every case, batching cases of equal robot count and map size."""
    groups: dict[tuple, list[int]] = defaultdict(list)
    for index, case in enumerate(cases):
        groups[(case.num_agents, case.obstacles.shape, case.sequences is None)].append(index)
    outcomes: list[LifelongOutcome | None] = [None] * len(cases)
    bar = tqdm(total=len(cases), desc=desc, unit="case", disable=not progress)
    for members in groups.values():
        for first in range(0, len(members), batch_size):
            chunk = members[first : first + batch_size]
            batch = [cases[i] for i in chunk]
            results = lifelong_rollout(
                policy,
                np.stack([case.obstacles for case in batch]),
                np.stack([case.starts for case in batch]),
                case_tasks(batch, tasks_seed),
                max_steps,
                seed=seed + first,
            )
            for i, outcome in zip(chunk, results):
                outcomes[i] = outcome
            bar.update(len(chunk))
    bar.close()
    return outcomes  # type: ignore[return-value]


def lifelong_summary(rows: list[dict]) -> dict:
    """Mean throughput and goals reached, overall and by number of robots."""

    def summary_of(subset: list[dict]) -> dict:
        return {
            "throughput": float(np.mean([r["throughput"] for r in subset])) if subset else 0.0,
            "goals_reached_per_case": float(np.mean([r["goals_reached"] for r in subset]))
            if subset
            else 0.0,
            "shielded_moves_per_case": float(np.mean([r["shielded_moves"] for r in subset]))
            if subset
            else 0.0,
            "cases": len(subset),
        }

    summary = summary_of(rows)
    counts = sorted({r["num_agents"] for r in rows})
    summary["by_num_agents"] = {
        str(n): summary_of([r for r in rows if r["num_agents"] == n]) for n in counts
    }
    return summary


def write_lifelong_outputs(
    out_dir: str | Path,
    cases: list[LifelongCase],
    outcomes: list[LifelongOutcome],
    max_steps: int,
    tasks_seed: int,
    constants: dict | None = None,
    extra_summary: dict | None = None,
) -> dict:
    """Write ``results.csv``, ``rollouts.jsonl`` and ``summary.json`` atomically (all or
    nothing); ``constants`` (the execution's columns) go in every row."""
    from tokf.rollout.evaluate import case_columns, write_evaluation_files

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = []
    for case, outcome in zip(cases, outcomes):
        generated = case.sequences is None
        rows.append(
            {
                **case_columns(case),
                "max_steps": max_steps,
                "throughput": outcome.throughput,
                "goals_reached": int(outcome.goals_reached.sum()),
                "shielded_moves": outcome.shielded_moves,
                "runtime_s": round(outcome.runtime_s, 6),
                "tasks": "generated" if generated else "scen",
                "tasks_seed": tasks_seed if generated else "",
                **(constants or {}),
            }
        )
    columns = list(RESULT_COLUMNS) + [key for key in (constants or {}) if key not in RESULT_COLUMNS]
    table = io.StringIO()
    writer = csv.DictWriter(table, fieldnames=columns, lineterminator="\n", restval="")
    writer.writeheader()
    writer.writerows(rows)
    lines = [
        json.dumps(
            {
                "case_id": case.case_id,
                "map_file": case.map_file,
                "map_rows": ["".join("@" if b else "." for b in row) for row in case.obstacles],
                "starts": case.starts.tolist(),
                "goals": [goals.tolist() for goals in outcome.goals],  # [t, row, col] rows
                "goals_reached": outcome.goals_reached.tolist(),
                "paths": outcome.paths.swapaxes(0, 1).tolist(),
            }
        )
        for case, outcome in zip(cases, outcomes)
    ]
    summary = {
        "mode": "lifelong",
        "max_steps": max_steps,
        **lifelong_summary(rows),
        **(extra_summary or {}),
    }
    write_evaluation_files(out_dir, table.getvalue(), lines, summary)
    return summary


def evaluate_lifelong(
    policy: str,
    instances: str,
    out_dir: str | Path,
    max_steps: int,
    tasks_seed: int = 0,
    num_agents: int | None = None,
    batch_size: int = 64,
    seed: int = 0,
    device: str = "cpu",
    progress: bool = True,
    eval_sampling: str | None = None,
    zoo_dir: str | Path | None = None,
    execution: Mapping | str | None = None,
    planner: Mapping | None = None,
) -> dict:
    """``tokf-evaluate mode=lifelong``: load the policy and the cases (module docstring), roll
    out for ``max_steps`` steps each, write the three files; returns the summary. ``planner``:
    ``policy=rhcr``'s settings."""
    from tokf.rollout.evaluate import execution_columns, open_policy, resident_memory_mb

    if not instances:
        raise ValueError("instances= is required (a split folder or a .scen glob)")
    if max_steps < 1:
        raise ValueError(f"max_steps must be >= 1, got {max_steps}")
    name, loaded = open_policy(policy, execution, seed, device, eval_sampling, zoo_dir, planner)
    if loaded is None:
        raise ValueError(
            "policy=expert replays one plan to fixed goals: for lifelong MAPF, use policy=rhcr"
        )
    resident_memory_mb(reset_peak=True)
    cases = load_lifelong_cases(instances, num_agents)
    desc = f"{Path(str(name)).stem} lifelong on {Path(instances).name}"
    outcomes = run_lifelong_cases(
        loaded, cases, max_steps, tasks_seed, batch_size, seed, progress, desc
    )
    return write_lifelong_outputs(
        out_dir,
        cases,
        outcomes,
        max_steps,
        tasks_seed,
        constants=execution_columns(loaded),
        extra_summary={
            "policy": str(name),
            "instances": str(instances),
            "tasks_seed": tasks_seed,
            "eval_sampling": eval_sampling,
            "execution": getattr(loaded, "execution", None) and loaded.execution.to_dict(),
            "seconds_per_step": float(np.median([o.runtime_s / max_steps for o in outcomes])),
            "peak_rss_mb": resident_memory_mb(peak=True),
        },
    )
