"""The League of Robot Runners 2023 main round (``suite=lorr2023``): lifelong floors at 100 to
10,000 robots, turning robots, one second a step, scored on errands against the best-known
results (``../shared/lorr/README.md``).

Each problem (:mod:`tokf.world.lorr`) runs for its simulation time (``suite.steps`` fewer)
under the suite's action model (``turning`` by default, the competition's; ``four_connected``
for the literature without turning, whose scores the best-known table does not compare with).
A step is the competition's: the planner is given every robot's state and current task and
returns a joint action; a decision that takes longer than ``step_time_limit`` seconds has every
robot wait that step (the competition's simulator goes further: it keeps stepping with waits
while a late planner computes, so a step over the limit costs at least this much there); a
joint action that breaks a rule has every robot wait too, and is reported (tokf's planners
must never produce one). A robot standing on its task's cell finishes it and is given its next
one the step after (round robin).

Per instance it writes ``<instance>.output.json`` in the competition's format (the start kit's
evaluation mode, or :func:`tokf.world.lorr.replay_output`, replays it), a row of
``results.csv`` (errands, throughput, the ratio to the best-known score, planning time per
step: median, p99, max; steps over the limit; invalid steps; peak memory) and a line of
``rollouts.jsonl``; ``summary.json`` and ``suite.md`` gather them. Instances are the unit of
resumption: ``resume=true`` (or ``auto``) keeps the instances an earlier run of the same
settings finished (each one's record is written last, atomically, after its output file) and
runs the rest, so a killed 10,000-robot run restarts at the instance it was on.
"""

from __future__ import annotations

import csv
import io
import json
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from tokf.io import atomic_write_text, markdown_table
from tokf.suites import suite_from_config
from tokf.world.grid import IDLE
from tokf.world.lifelong import TaskStream
from tokf.world.lorr import (
    LorrProblem,
    joint_as_turning,
    output_document,
    read_problem,
)
from tokf.world.turning import WAIT, check_action_model, invalid_robots, turning_step

log = logging.getLogger(__name__)

RESULT_COLUMNS = (
    "instance",
    "map",
    "height",
    "width",
    "num_agents",
    "steps",
    "action_model",
    "errands",
    "throughput",
    "best_known",
    "best_known_ratio",
    "step_time_median_s",
    "step_time_p99_s",
    "step_time_max_s",
    "step_time_limit_s",
    "steps_over_limit",
    "invalid_steps",
    "setup_s",
    "runtime_s",
    "peak_rss_mb",
    "policy",
)
# What a finished instance must share with this run to be kept by a resumed one.
RESUMED = ("policy", "execution", "action_model", "steps", "step_time_limit_s")


@dataclass
class LorrSuite:
    """A LoRR suite as declared in ``conf/suite/lorr2023.yaml``."""

    name: str
    root: str  # the round's folder: <domain>/MR23-I-NN.json and simulation_time.json
    instances: list[str] | None = None  # e.g. [I-03, I-04]; None: every problem under root
    problems: list[str] | None = None  # problem JSON files of one's own, instead of root's
    steps: int | None = None  # None: each instance's simulation time
    step_time_limit: float | None = 1.0  # seconds; None: no limit
    action_model: str = "turning"
    default_steps: int = 1000  # a problem of one's own with no simulation time
    best_known: dict[str, int] = field(default_factory=dict)  # instance -> errands

    @classmethod
    def from_config(cls, config: dict) -> LorrSuite:
        spec = suite_from_config(cls, config)
        check_action_model(spec.action_model)
        if spec.steps is not None and spec.steps < 1:
            raise ValueError(f"suite {spec.name}: steps must be >= 1, got {spec.steps}")
        if spec.step_time_limit is not None and not spec.step_time_limit > 0:
            raise ValueError(
                f"suite {spec.name}: step_time_limit must be > 0 seconds or null, "
                f"got {spec.step_time_limit}"
            )
        return spec

    def problem_files(self) -> list[Path]:
        """The problem JSONs to run, in order: ``problems`` where given, else the round's
        (``instances`` of them where given; unknown names are an error naming the known)."""
        if self.problems:
            return [Path(path) for path in self.problems]
        root = Path(self.root)
        if not root.is_dir():
            raise FileNotFoundError(f"suite {self.name}: no folder {root}")
        found = {instance_name(path): path for path in sorted(root.glob("*/*.json"))}
        if not found:
            raise FileNotFoundError(f"suite {self.name}: no problem JSON under {root}/*/")
        if not self.instances:
            return sorted(found.values(), key=instance_name)
        unknown = [name for name in self.instances if name not in found]
        if unknown:
            raise ValueError(
                f"suite {self.name}: no instance {unknown} under {root} (there are {sorted(found)})"
            )
        return [found[name] for name in self.instances]

    def simulation_times(self) -> dict[str, int]:
        path = Path(self.root) / "simulation_time.json"
        return json.loads(path.read_text()) if path.is_file() else {}


def instance_name(path: str | Path) -> str:
    """``MR23-I-03.json`` -> ``I-03``; a problem of one's own keeps its file's stem."""
    stem = Path(path).stem
    return stem.split("-", 1)[1] if stem.startswith("MR23-") else stem


@dataclass
class LorrRun:
    """One instance's run: ``executed`` / ``planned`` ``T x N`` action codes of the action
    model, ``late`` ``T`` bool, ``step_seconds`` the planner's time per step."""

    errands: int
    executed: np.ndarray
    planned: np.ndarray
    late: np.ndarray
    invalid_steps: int
    step_seconds: np.ndarray
    setup_seconds: float
    events: list[list[list]]
    tasks: list[list[int]]
    errors: list[list]
    goals_reached: np.ndarray


def run_problem(
    policy,
    problem: LorrProblem,
    steps: int,
    action_model: str = "turning",
    step_time_limit: float | None = 1.0,
    progress: bool = False,
) -> LorrRun:
    """Run one problem for ``steps`` steps under the competition's rules (module docstring).

    ``policy``: any tokf planner (``reset(obstacles, goals)``, ``act(positions, goals[,
    orientations])``); one that knows tasks in advance (RHCR) is handed the task stream."""
    from tokf.rollout.lifelong import hand_tasks

    turning = action_model == "turning"
    wait = WAIT if turning else IDLE
    num = problem.team_size
    positions = problem.starts[None].copy()
    orientations = np.zeros((1, num), dtype=np.int64)  # every robot starts facing east
    tasks = TaskStream.round_robin(problem.pool, num)
    goals = tasks.reset()
    started = time.perf_counter()
    policy.reset(problem.obstacles, goals)
    hand_tasks(policy, tasks)
    warm_up = getattr(policy, "warm_up", None)
    if warm_up is not None:  # the competition's preprocessing: before the first step's clock
        warm_up(positions)
    setup = time.perf_counter() - started
    # The competition's task ids count assignments in the order they are made.
    task_ids = np.arange(num, dtype=np.int64)
    next_id = num
    task_cells = [[i, *cell] for i, cell in enumerate(goals[0].tolist())]
    events: list[list[list]] = [[[i, 0, "assigned"]] for i in range(num)]
    executed = np.full((steps, num), wait, dtype=np.int8)
    planned = np.full((steps, num), wait, dtype=np.int8)
    late = np.zeros(steps, dtype=bool)
    seconds = np.zeros(steps)
    errors: list[list] = []
    invalid = 0
    reached = np.zeros(num, dtype=np.int64)
    bar = tqdm(range(steps), desc=problem.name, disable=not progress, unit="step", leave=False)
    for step in bar:
        started = time.perf_counter()
        if turning:
            actions = policy.act(positions, tasks.goals, orientations)[0]
        else:
            actions = policy.act(positions, tasks.goals)[0]
        seconds[step] = time.perf_counter() - started
        actions = np.asarray(actions, dtype=np.int64)
        planned[step] = actions
        if step_time_limit is not None and seconds[step] > step_time_limit:
            late[step] = True
            actions = np.full(num, wait, dtype=np.int64)
        facing, turning_actions = joint_as_turning(action_model, orientations[0], actions)
        broken = invalid_robots(problem.obstacles, positions[0], facing, turning_actions)
        if broken.any():
            invalid += 1
            robots = np.flatnonzero(broken)
            errors.append(
                [
                    int(robots[0]),
                    int(robots[1]) if len(robots) > 1 else -1,
                    step + 1,
                    "invalid joint action",
                ]
            )
            actions = np.full(num, wait, dtype=np.int64)
            facing, turning_actions = joint_as_turning(action_model, orientations[0], actions)
        executed[step] = actions
        moved, turned = turning_step(positions[0], facing, turning_actions)
        positions = moved[None]
        if turning:
            orientations = turned[None]
        arrived = tasks.update(positions)[0]
        if arrived.any():
            reached += arrived
            for robot in np.flatnonzero(arrived).tolist():
                events[robot].append([int(task_ids[robot]), step + 1, "finished"])
                task_ids[robot] = next_id
                events[robot].append([next_id, step + 1, "assigned"])
                task_cells.append([next_id, *tasks.goals[0, robot].tolist()])
                next_id += 1
        if progress and step % 50 == 0:
            bar.set_postfix(errands=int(reached.sum()), refresh=False)
    bar.close()
    return LorrRun(
        int(reached.sum()),
        executed,
        planned,
        late,
        invalid,
        seconds,
        setup,
        events,
        task_cells,
        errors,
        reached,
    )


def instance_row(
    problem: LorrProblem,
    run: LorrRun,
    spec: LorrSuite,
    best_known: int | None,
    full_time: bool,
    policy: str,
) -> dict:
    """The ``results.csv`` row of one instance's run; the ratio to ``best_known`` only for a
    run of the whole simulation time (``full_time``)."""
    steps = len(run.executed)
    seconds = run.step_seconds
    return {
        "instance": instance_name(problem.path),
        "map": problem.map_name,
        "height": problem.obstacles.shape[0],
        "width": problem.obstacles.shape[1],
        "num_agents": problem.team_size,
        "steps": steps,
        "action_model": spec.action_model,
        "errands": run.errands,
        "throughput": round(run.errands / steps, 6),
        "best_known": "" if best_known is None else best_known,
        "best_known_ratio": round(run.errands / best_known, 4) if best_known and full_time else "",
        "step_time_median_s": round(float(np.median(seconds)), 6),
        "step_time_p99_s": round(float(np.percentile(seconds, 99)), 6),
        "step_time_max_s": round(float(seconds.max()), 6),
        "step_time_limit_s": "" if spec.step_time_limit is None else spec.step_time_limit,
        "steps_over_limit": int(run.late.sum()),
        "invalid_steps": run.invalid_steps,
        "setup_s": round(run.setup_seconds, 3),
        "runtime_s": round(float(seconds.sum()), 3),
        "policy": policy,
    }


def evaluate_lorr(
    policy: str,
    loaded,
    suite: dict,
    out_dir: str | Path,
    resume: list | None = None,
    progress: bool = True,
    **_: object,
) -> dict:
    """``tokf-evaluate suite=lorr2023 policy=...``: every instance in turn (module docstring);
    returns the summary. Every problem is read and checked before anything is run or written."""
    from tokf.rollout.evaluate import execution_columns, resident_memory_mb

    spec = LorrSuite.from_config(suite)
    if loaded is None:
        raise ValueError(f"suite {spec.name}: policy=expert plans one-shot MAPF; use policy=rhcr")
    files = spec.problem_files()
    problems = [read_problem(path) for path in files]
    times = spec.simulation_times()
    out_dir = Path(out_dir)
    records_dir = out_dir / "instances"
    constants = execution_columns(loaded)
    identity = {
        "policy": str(policy),
        "execution": constants,
        "action_model": spec.action_model,
        "step_time_limit_s": spec.step_time_limit,
    }
    resumed = bool(resume)
    for problem in problems:
        name = instance_name(problem.path)
        steps = spec.steps or times.get(name, spec.default_steps)
        record_file = records_dir / f"{problem.name}.json"
        if resumed and record_file.is_file():
            record = json.loads(record_file.read_text())
            if record["identity"] == {**identity, "steps": steps}:
                log.info("%s: finished by an earlier run, kept", name)
                continue
        log.info("%s: %d robots, %d steps, %s", name, problem.team_size, steps, spec.action_model)
        resident_memory_mb(reset_peak=True)
        run = run_problem(loaded, problem, steps, spec.action_model, spec.step_time_limit, progress)
        # the best-known score holds for the whole simulation time only
        full_time = steps == times.get(name)
        row = instance_row(problem, run, spec, spec.best_known.get(name), full_time, str(policy))
        row["peak_rss_mb"] = round(resident_memory_mb(peak=True), 1)
        row.update(constants)
        document = output_document(
            problem,
            spec.action_model,
            run.executed,
            run.planned,
            run.late,
            run.step_seconds.tolist(),
            run.events,
            run.tasks,
            run.errors,
        )
        out_dir.mkdir(parents=True, exist_ok=True)
        records_dir.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out_dir / f"{problem.name}.output.json", json.dumps(document))
        rollout = {
            "case_id": name,
            "problem": problem.path,
            "map_file": problem.map_file,
            "action_model": spec.action_model,
            "starts": problem.starts.tolist(),
            "actions": document["actualPaths"],
            "events": run.events,
            "goals_reached": run.goals_reached.tolist(),
        }
        atomic_write_text(records_dir / f"{problem.name}.rollout.json", json.dumps(rollout))
        record = {"identity": {**identity, "steps": steps}, "row": row}
        atomic_write_text(record_file, json.dumps(record, indent=1))  # last: the instance is done
        write_suite_files(out_dir, spec, problems, policy)  # what is finished so far
        log.info(
            "%s: %d errands (%s of the best known), p99 step %.3f s, %d over the limit",
            name,
            row["errands"],
            row["best_known_ratio"] or "n/a",
            row["step_time_p99_s"],
            row["steps_over_limit"],
        )
    return write_suite_files(out_dir, spec, problems, policy)


def write_suite_files(out_dir: Path, spec: LorrSuite, problems: list, policy: str) -> dict:
    """``results.csv``, ``rollouts.jsonl``, ``summary.json`` and ``suite.md`` from the
    instances' records (those finished, in the suite's order)."""
    from tokf.rollout.evaluate import write_evaluation_files

    rows, lines = [], []
    for problem in problems:
        record_file = out_dir / "instances" / f"{problem.name}.json"
        if record_file.is_file():
            rows.append(json.loads(record_file.read_text())["row"])
            lines.append((out_dir / "instances" / f"{problem.name}.rollout.json").read_text())
    columns = list(RESULT_COLUMNS) + [
        key for key in (rows[0] if rows else {}) if key not in RESULT_COLUMNS
    ]
    table = io.StringIO()
    writer = csv.DictWriter(table, fieldnames=columns, lineterminator="\n", restval="")
    writer.writeheader()
    writer.writerows(rows)
    ratios = [row["best_known_ratio"] for row in rows if row["best_known_ratio"] != ""]
    summary = {
        "mode": "lifelong",
        "suite": spec.name,
        "policy": str(policy),
        "action_model": spec.action_model,
        "step_time_limit_s": spec.step_time_limit,
        "cases": len(rows),
        "errands": int(sum(row["errands"] for row in rows)),
        "throughput": float(np.mean([row["throughput"] for row in rows])) if rows else 0.0,
        "best_known_ratio_mean": float(np.mean(ratios)) if ratios else None,
        "instances": {row["instance"]: row for row in rows},
    }
    write_evaluation_files(out_dir, table.getvalue(), lines, summary)
    atomic_write_text(out_dir / "suite.md", suite_table(spec, rows, policy) + "\n")
    return summary


def suite_table(spec: LorrSuite, rows: list[dict], policy: str) -> str:
    """The suite's Markdown table: instance, robots, steps, errands, the best known, the ratio,
    the p99 step time and the steps over the limit."""
    note = (
        ""
        if spec.action_model == "turning"
        else " Four-connected robots: not comparable with the best-known (turning) scores."
    )
    header = [
        "instance",
        "map",
        "robots",
        "steps",
        "errands",
        "best known",
        "ratio",
        "p99 step (s)",
        "over limit",
        "invalid",
    ]
    body = [
        [
            row["instance"],
            row["map"],
            row["num_agents"],
            row["steps"],
            row["errands"],
            row["best_known"],
            row["best_known_ratio"],
            f"{row['step_time_p99_s']:.3f}",
            row["steps_over_limit"],
            row["invalid_steps"],
        ]
        for row in rows
    ]
    title = (
        f"## {spec.name}: {policy}, {spec.action_model} robots, "
        f"{spec.step_time_limit or 'no'} s a step\n\n"
        f"Errands (tasks finished) per instance; ratio: errands over the best-known score.{note}\n"
    )
    return title + "\n" + markdown_table(header, body)
